"""Park-sign finder by colour and shape: a stand-in until the object detector provides the sign.

The park sign is a blue square; the go and right signs are blue discs. Blue regions are found in
LAB space (the thresholds file's ``blue`` entry), squares are told from discs by the corners of
their outline, and the sign's foot on the ground comes from its face's lower edge and the
camera model (the face's lower edge is at a known height).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.lab_config import lab_thresholds, load_lab_config

MIN_AREA_PX = 60.0
CORNER_EPS = 0.04  # polygon simplification tolerance, as a share of the outline's length
EDGE_TOLERANCE_PX = 1.0  # a column's bottom this close to the fitted lower edge is on that edge


@dataclass(frozen=True)
class SignSighting:
    """The park sign in one frame.

    Attributes:
        x_m, y_m: the sign's foot on the ground in the car frame (x forward, y left).
        box: (x1, y1, x2, y2) of the face in pixels.
    """

    x_m: float
    y_m: float
    box: tuple[int, int, int, int]

    def summary(self) -> dict[str, object]:
        return {"x_m": round(self.x_m, 3), "y_m": round(self.y_m, 3), "box": list(self.box)}


PARK_SIGN_FINDERS = ("colour", "detector")


@dataclass(frozen=True)
class ParkSignConfig:
    """The park-sign worker.

    Attributes:
        finder: what finds the park sign: ``colour`` (a blue square, by colour and corners) or ``detector``
            (the road-object detector's ``park`` box, see the ``detector`` section). Either way the sign's
            foot comes from the face's lower edge measured in colour, to the pixel.
        face_bottom_m: height of the park sign face's lower edge above the ground.
    """

    finder: str = "colour"
    face_bottom_m: float = 0.12

    def __post_init__(self) -> None:
        if self.finder not in PARK_SIGN_FINDERS:
            raise ValueError(f"park_sign.finder must be 'colour' or 'detector', not {self.finder!r}")


class ParkSignFinder:
    """Perception worker: ``process(frame, stamp)`` -> :class:`SignSighting` or None.

    Args:
        camera: camera model.
        face_bottom_m: height of the face's lower edge above the ground.
        lab_config: thresholds file or mapping (None: shipped defaults); its ``blue`` entry is used.
    """

    def __init__(self, camera: CameraModel, face_bottom_m: float,
                 lab_config: str | Path | dict[str, Any] | None = None) -> None:
        self.camera = camera
        self.face_bottom_m = face_bottom_m
        self.lo, self.hi = lab_thresholds(load_lab_config(lab_config), "blue")

    def _mask(self, rgb: np.ndarray) -> np.ndarray:
        return cv2.inRange(cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB), self.lo, self.hi)

    def process(self, frame: np.ndarray, stamp: float) -> SignSighting | None:
        small = cv2.resize(frame, (frame.shape[1] // 2, frame.shape[0] // 2), interpolation=cv2.INTER_AREA)
        contours = cv2.findContours(self._mask(small), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[-2]
        best = None
        for c in contours:
            area = cv2.contourArea(c)
            x, y, w, h = cv2.boundingRect(c)
            if area * 4 < MIN_AREA_PX or not 0.6 <= w / h <= 1.6:
                continue
            # A square face seen in perspective is still a quadrilateral; a disc simplifies to more corners.
            hull = cv2.convexHull(c)
            corners = cv2.approxPolyDP(hull, CORNER_EPS * cv2.arcLength(hull, True), True)
            if len(corners) == 4 and area >= 0.9 * cv2.contourArea(hull) and (best is None or area > best[0]):
                best = (area, x, y, w, h)
        if best is None:
            return None
        _, x, y, w, h = best
        return self.measure(frame, (2 * x, 2 * y, 2 * (x + w), 2 * (y + h)))

    def measure(self, frame: np.ndarray, box: tuple[float, float, float, float], pad: int = 2) -> SignSighting | None:
        """The sign's foot from its face's lower edge, found in colour inside ``box`` (x1, y1, x2, y2) padded by
        ``pad`` pixels; None when the box holds no blue face or the face's lower edge runs out of the padded box.

        The lower edge is a line through the bottom boundary of the face's middle columns; its two ends (the
        face's lower corners) are placed on the plane of the edge and the foot is their midpoint. The face is
        seen at an angle, so its lower edge is tilted in the image and its corners are not below the box's
        centre; pixel coordinates are those of the camera model (pixel ``k`` spans ``k - 0.5 .. k + 0.5``).
        """
        x1, y1 = max(0, int(box[0]) - pad), max(0, int(box[1]) - pad)
        x2, y2 = min(frame.shape[1], int(np.ceil(box[2])) + pad), min(frame.shape[0], int(np.ceil(box[3])) + pad)
        if x2 - x1 < 3 or y2 - y1 < 3:
            return None
        roi = self._mask(np.ascontiguousarray(frame[y1:y2, x1:x2])) > 0
        cols = np.flatnonzero(roi.any(axis=0))
        if len(cols) < 3:
            return None
        # Bottom boundary of each blue column (frame coordinates): the last blue row's lower edge.
        us = (x1 + cols).astype(float)
        bottoms = np.array([y1 + np.flatnonzero(roi[:, c])[-1] + 0.5 for c in cols])
        n = len(cols)
        mid = slice(n // 3, max(n // 3 + 2, 2 * n // 3))
        slope, offset = np.polyfit(us[mid], bottoms[mid], 1)
        # The lower edge: the run of columns, through the middle, whose bottom lies on the line (off it, the
        # lowest blue pixel is on a side edge, which rises steeply).
        on = np.abs(bottoms - (slope * us + offset)) <= EDGE_TOLERANCE_PX
        left = right = n // 2
        if not on[left]:
            return None
        while left > 0 and on[left - 1] and cols[left - 1] == cols[left] - 1:
            left -= 1
        while right < n - 1 and on[right + 1] and cols[right + 1] == cols[right] + 1:
            right += 1
        if cols[left] == 0 or cols[right] == roi.shape[1] - 1 or roi[-1].any():
            return None  # the face runs out of the box (or the frame): its lower corners are not seen
        ends_u = np.array([us[left] - 0.5, us[right] + 0.5])
        ends = np.column_stack([ends_u, slope * ends_u + offset])
        feet = self.camera.pixels_to_plane(ends, self.face_bottom_m)
        if not np.isfinite(feet).all():
            return None
        foot = feet.mean(axis=0)
        box = (x1 + int(cols[0]), y1, x1 + int(cols[-1]) + 1, int(round(float(ends[:, 1].max()))))
        return SignSighting(float(foot[0]), float(foot[1]), box)
