"""Lane line detector: the vendor's LAB-threshold, weighted-ROI algorithm, doing only the work the ROIs need.

The vendor pipeline converts, blurs, thresholds, erodes and dilates the whole 640x480 frame and
then reads three thin bands of its left half. This detector runs the same operations on just the
row bands (and columns) the ROIs read, padded by the three pixels the 3x3 blur, erosion and dilation
reach, so every ROI pixel of the binary image is identical to the vendor's and so is the angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from roverbt.perception.lab_config import lab_thresholds, load_lab_config

Roi = tuple[int, int, int, int, float]
"""(row_min, row_max, col_min, col_max, weight), as in the vendor code."""

# The course's ROIs for a 640x480 frame: three bands in the left half, nearest weighted most.
DEFAULT_ROIS: tuple[Roi, ...] = ((450, 480, 0, 320, 0.7), (390, 420, 0, 320, 0.2), (330, 360, 0, 320, 0.1))
MIN_CONTOUR_AREA = 30.0
_KERNEL = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))
_PAD = 3  # rows/cols reached by blur (1) + erode (1) + dilate (1)


@dataclass(frozen=True)
class LaneResult:
    """What the detector saw in one frame.

    Attributes:
        angle: vendor steering angle in degrees (positive: line left of centre), None when no line.
        max_center_x: the right-most band centre x in pixels, -1 when no line.
        centers: per ROI, the line centre (x, y) in full-frame pixels, or None where the band saw none.
        areas: per ROI, the largest contour's area in pixels (0 where none).
        weights: the ROI weights, in the same order.
        candidates: per ROI, the centres (x, y) of every line blob in the band, left to right (the vendor
            follows the largest; where a branch leaves or joins the road a band holds two).
    """

    angle: float | None
    max_center_x: float
    centers: tuple[tuple[float, float] | None, ...]
    areas: tuple[float, ...]
    weights: tuple[float, ...]
    candidates: tuple[tuple[tuple[float, float], ...], ...] = ()

    @property
    def found(self) -> bool:
        return self.angle is not None

    @property
    def strength(self) -> float:
        """Fraction of the total ROI weight whose band saw the line (0..1)."""
        total = sum(self.weights)
        seen = sum(w for w, c in zip(self.weights, self.centers, strict=True) if c is not None)
        return seen / total if total > 0 else 0.0


def _merge_spans(spans: list[tuple[int, int]]) -> list[tuple[int, int]]:
    merged: list[tuple[int, int]] = []
    for lo, hi in sorted(spans):
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged


def contours_above(binary: np.ndarray, min_area: float = MIN_CONTOUR_AREA) -> list[tuple[np.ndarray, float]]:
    """The external contours of area above ``min_area``, with their areas, in OpenCV's order."""
    contours = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_TC89_L1)[-2]
    scored = [(c, math.fabs(cv2.contourArea(c))) for c in contours]
    return [(c, a) for c, a in scored if a > min_area]


def largest_contour(binary: np.ndarray, min_area: float = MIN_CONTOUR_AREA) -> tuple[np.ndarray, float] | None:
    """The external contour of largest area above ``min_area``, with its area; None if there is none."""
    best, best_area = None, min_area
    for c, area in contours_above(binary, min_area):
        if area > best_area:
            best, best_area = c, area
    return None if best is None else (best, best_area)


def _box_centre(contour: np.ndarray, x0: int, y0: int) -> tuple[float, float]:
    """The vendor's centre of a blob: the midpoint of two opposite corners of its rotated bounding box."""
    box = np.intp(cv2.boxPoints(cv2.minAreaRect(contour)))
    return (box[0, 0] + box[2, 0]) / 2 + x0, (box[0, 1] + box[2, 1]) / 2 + y0


class LaneDetector:
    """Finds the lane line of one colour in RGB frames.

    Args:
        color: the colour entry to use from the thresholds (``yellow`` for the road's edge line).
        lab_config: path to a vendor-format ``lab_config.yaml``, or the loaded mapping; None for the
            shipped defaults, tuned for the simulator.
        rois: ROI bands ``(row_min, row_max, col_min, col_max, weight)``.
        camera: thresholds section, ``Stereo`` for the depth camera's RGB stream.
    """

    def __init__(self, color: str = "yellow", lab_config: str | Path | dict[str, Any] | None = None,
                 rois: tuple[Roi, ...] | list[Roi] = DEFAULT_ROIS, camera: str = "Stereo") -> None:
        self.color = color
        self.lo, self.hi = lab_thresholds(load_lab_config(lab_config), color, camera)
        self.rois: tuple[Roi, ...] = tuple((int(a), int(b), int(c), int(d), float(w)) for a, b, c, d, w in rois)
        for y0, y1, x0, x1, _ in self.rois:
            if not (0 <= y0 < y1 and 0 <= x0 < x1):
                raise ValueError(f"ROI {(y0, y1, x0, x1)} must have 0 <= min < max on both axes")
        self.weight_sum = 1.0  # the vendor divides by a fixed 1.0, not by the weights found

    def binary_rows(self, rgb: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
        """Thresholded, eroded and dilated binary image of each merged ROI row span, keyed by (row0, row1).

        Each array covers rows row0..row1 and columns 0 up to the widest ROI of that span; the values
        equal the vendor's full-frame binary image there.
        """
        h, w = rgb.shape[:2]
        out = {}
        for r0, r1 in _merge_spans([(min(y0, h), min(y1, h)) for y0, y1, *_ in self.rois]):
            if r1 <= r0:
                continue
            # Only as many columns as the ROIs in this row span read.
            c1 = min(w, max(x1 for y0, y1, _, x1, _ in self.rois if y0 < r1 and min(y1, h) > r0))
            c_end = min(w, c1 + _PAD)
            p0, p1 = max(0, r0 - _PAD), min(h, r1 + _PAD)
            # A contiguous copy first: cvtColor on a strided view is about twice as slow as copy + convert.
            slab = np.ascontiguousarray(rgb[p0:p1, :c_end])
            lab = cv2.cvtColor(slab, cv2.COLOR_RGB2LAB)
            blur = cv2.GaussianBlur(lab, (3, 3), 3)
            mask = cv2.inRange(blur, self.lo, self.hi)
            binary = cv2.dilate(cv2.erode(mask, _KERNEL), _KERNEL)
            out[(r0, r1)] = binary[r0 - p0:r1 - p0, :c1]
        return out

    def __call__(self, rgb: np.ndarray) -> LaneResult:
        """Detects the line in an RGB uint8 frame of shape (H, W, 3)."""
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"expected an RGB uint8 frame (H, W, 3), got {rgb.dtype} {rgb.shape}")
        h, w = rgb.shape[:2]
        spans = self.binary_rows(rgb)
        centers: list[tuple[float, float] | None] = []
        areas: list[float] = []
        candidates: list[tuple[tuple[float, float], ...]] = []
        for y0, y1, x0, x1, _ in self.rois:
            span = next(((a, b) for a, b in spans if a <= y0 and min(y1, h) <= b), None)
            blobs = [] if span is None else contours_above(spans[span][y0 - span[0]:min(y1, h) - span[0], x0:x1])
            if not blobs:
                centers.append(None)
                areas.append(0.0)
                candidates.append(())
                continue
            found = max(blobs, key=lambda ca: ca[1])  # the first of equal areas, as the vendor's loop keeps it
            centers.append(_box_centre(found[0], x0, y0))
            areas.append(found[1])
            candidates.append(tuple(sorted(_box_centre(c, x0, y0) for c, _ in blobs)))
        weighted = 0.0
        max_center_x = -1.0
        for c, roi in zip(centers, self.rois, strict=True):
            if c is not None:
                max_center_x = max(max_center_x, c[0])
                weighted += c[0] * roi[4]
        angle = None
        if weighted != 0:
            angle = math.degrees(-math.atan((weighted / self.weight_sum - w / 2.0) / (h / 2.0)))
        return LaneResult(angle, max_center_x, tuple(centers), tuple(areas), tuple(r[4] for r in self.rois),
                          tuple(candidates))

    def process(self, frame: np.ndarray, stamp: float) -> LaneResult:
        """Worker interface: ``stamp`` is carried by the caller; detection does not depend on it."""
        return self(frame)


@dataclass(frozen=True)
class LaneDetectionConfig:
    """Lane line detection (the vendor algorithm's inputs).

    Attributes:
        color: colour entry of the thresholds file to follow.
        lab_config: vendor-format ``lab_config.yaml``; None uses the thresholds shipped for the simulator.
        rois: (row_min, row_max, col_min, col_max, weight) bands, nearest first. The course's, except
            that the nearest band reaches three quarters of the width instead of half: a car that starts
            close to the line and turned towards it sees the line right of the centre, where the
            course's left-half bands miss it. (The far bands stay in the left half, where they cannot
            catch the edge line's far side in a curve.)
    """

    color: str = "yellow"
    lab_config: str | None = None
    rois: tuple[Roi, ...] = ((450, 480, 0, 480, 0.7), *DEFAULT_ROIS[1:])
