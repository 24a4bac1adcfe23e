"""From lane pixels to metres: the line's ground position and direction in the car frame.

The detector's band centres are projected onto the ground with the camera model, and a straight
line is fitted through them (weighted by the ROI weights). Controllers then reason in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.lane import LaneDetector, LaneResult


@dataclass(frozen=True)
class LaneEstimate:
    """The lane line in one frame, in pixels (vendor outputs) and on the ground (car frame, metres).

    Attributes:
        detection: the detector's raw result (vendor angle, band centres).
        points_m: ground points (x forward, y left) of the band centres that saw the line.
        line_y_m: fitted lateral position of the line at the car centre (x = 0), None when not found.
        heading_rad: direction of the line relative to the car's heading (positive: line turns left).
        last_seen: stamp of the latest frame in which the line was found (this one if found), or None.
        candidates_m: per ROI band, the ground points of every line blob it saw, left first (y falling);
            more than one where a branch's line leaves or joins the road's. The fields above follow the
            vendor's choice (each band's largest blob); :meth:`through` fits another choice.
    """

    detection: LaneResult
    points_m: tuple[tuple[float, float], ...]
    line_y_m: float | None
    heading_rad: float | None
    last_seen: float | None
    candidates_m: tuple[tuple[tuple[float, float], ...], ...] = ()

    @property
    def forked(self) -> bool:
        """Whether some band saw more than one line."""
        return any(len(c) > 1 for c in self.candidates_m)

    def through(self, points: list[tuple[float, float] | None]) -> LaneEstimate:
        """The same observation with the line fitted through one chosen point per band (None: none there).

        Args:
            points: per band, in the order of ``candidates_m``, the chosen ground point or None.
        """
        chosen = [(p, w) for p, w in zip(points, self.detection.weights, strict=True) if p is not None]
        if not chosen:
            return LaneEstimate(self.detection, (), None, None, self.last_seen, self.candidates_m)
        pts = np.array([p for p, _ in chosen])
        a, b = fit_line(pts, np.array([w for _, w in chosen]))
        return LaneEstimate(self.detection, tuple((float(x), float(y)) for x, y in pts), a, math.atan(b),
                            self.last_seen, self.candidates_m)

    @property
    def found(self) -> bool:
        return self.line_y_m is not None

    @property
    def strength(self) -> float:
        return self.detection.strength

    def offset_from_centre(self, line_offset_m: float) -> float | None:
        """Lateral offset of the car centre from the lane centre (positive: car left of it), in metres."""
        if self.line_y_m is None or self.heading_rad is None:
            return None
        return (line_offset_m - self.line_y_m) * math.cos(self.heading_rad)

    def centre_point(self, x: float, line_offset_m: float) -> tuple[float, float] | None:
        """The lane-centre point at forward distance ``x`` (car frame), ``line_offset_m`` right of the line."""
        if self.line_y_m is None or self.heading_rad is None:
            return None
        t = math.tan(self.heading_rad)
        return x, self.line_y_m + t * x - line_offset_m / math.cos(self.heading_rad)

    def summary(self) -> dict[str, object]:
        """A small JSON-ready view for the terminal and the recorder."""
        return {
            "found": self.found,
            "angle_deg": None if self.detection.angle is None else round(self.detection.angle, 2),
            "max_center_x": self.detection.max_center_x,
            "bands": sum(c is not None for c in self.detection.centers),
            "line_y_m": None if self.line_y_m is None else round(self.line_y_m, 4),
            "heading_deg": None if self.heading_rad is None else round(math.degrees(self.heading_rad), 2),
        }


def fit_line(points: np.ndarray, weights: np.ndarray) -> tuple[float, float]:
    """Weighted least-squares line y = a + b x through ground points; one point gives b = 0.

    Returns:
        (a, b): the lateral position at x = 0 and the slope.
    """
    if len(points) == 1:
        return float(points[0, 1]), 0.0
    x, y = points[:, 0], points[:, 1]
    w = weights / weights.sum()
    mx, my = float(w @ x), float(w @ y)
    sxx = float(w @ (x - mx) ** 2)
    if sxx < 1e-9:
        return my, 0.0
    b = float(w @ ((x - mx) * (y - my))) / sxx
    return my - b * mx, b


class LaneEstimator:
    """Perception worker for the lane: detector plus ground geometry. ``process(frame, stamp)`` -> LaneEstimate.

    Args:
        detector: the lane line detector.
        camera: camera model used to project band centres onto the ground.
    """

    def __init__(self, detector: LaneDetector, camera: CameraModel) -> None:
        self.detector = detector
        self.camera = camera
        self._last_seen: float | None = None

    def process(self, frame: np.ndarray, stamp: float) -> LaneEstimate:
        det = self.detector(frame)
        candidates = self._candidates(det)
        found = [(c, w) for c, w in zip(det.centers, det.weights, strict=True) if c is not None]
        if not found:
            return LaneEstimate(det, (), None, None, self._last_seen, candidates)
        ground = self.camera.pixels_to_ground(np.array([c for c, _ in found]))
        ok = np.isfinite(ground).all(axis=1)
        if not ok.any():
            return LaneEstimate(det, (), None, None, self._last_seen, candidates)
        pts = ground[ok]
        a, b = fit_line(pts, np.array([w for _, w in found])[ok])
        self._last_seen = stamp
        return LaneEstimate(det, tuple((float(x), float(y)) for x, y in pts), a, math.atan(b), stamp, candidates)

    def _candidates(self, det: LaneResult) -> tuple[tuple[tuple[float, float], ...], ...]:
        flat = [c for band in det.candidates for c in band]
        if not flat:
            return tuple(() for _ in det.candidates)
        ground = self.camera.pixels_to_ground(np.array(flat))
        out, i = [], 0
        for band in det.candidates:
            pts = [(float(x), float(y)) for x, y in ground[i:i + len(band)] if math.isfinite(x) and math.isfinite(y)]
            out.append(tuple(sorted(pts, key=lambda p: -p[1])))
            i += len(band)
        return tuple(out)
