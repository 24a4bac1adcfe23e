"""A road path made of straight and circular segments, with arc-length queries.

The path is a road's reference line (its continuous yellow edge line): closed for the course's loop, open
for a branch that leaves the loop and joins it again. Lateral offsets are positive to the left of the
direction of travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Segment:
    """One piece of the path: a straight (``radius`` 0) or an arc turning by ``angle`` rad (negative = right)."""

    x: float
    y: float
    heading: float
    length: float
    radius: float = 0.0
    angle: float = 0.0
    s0: float = 0.0

    @property
    def is_arc(self) -> bool:
        return self.radius > 0.0

    def end(self) -> tuple[float, float, float]:
        if not self.is_arc:
            return (self.x + self.length * math.cos(self.heading), self.y + self.length * math.sin(self.heading),
                    self.heading)
        cx, cy = self.centre()
        side = 1.0 if self.angle > 0 else -1.0
        h1 = self.heading + self.angle
        return cx + side * self.radius * math.sin(h1), cy - side * self.radius * math.cos(h1), h1

    def centre(self) -> tuple[float, float]:
        side = 1.0 if self.angle > 0 else -1.0
        return (self.x - side * self.radius * math.sin(self.heading),
                self.y + side * self.radius * math.cos(self.heading))


class Track:
    """A path built from ``("line", length)`` and ``("arc", radius, degrees)`` pieces.

    Args:
        start: the first piece's start pose (x, y, heading).
        pieces: the pieces in order.
        closed: the path must end where it starts (a loop; arc lengths wrap round); False for an open path,
            whose arc lengths are clamped to its ends.
    """

    def __init__(self, start: tuple[float, float, float], pieces: list[tuple], closed: bool = True) -> None:
        x, y, h = start
        s = 0.0
        segs: list[Segment] = []
        for piece in pieces:
            if piece[0] == "line":
                seg = Segment(x, y, h, float(piece[1]), s0=s)
            elif piece[0] == "arc":
                radius, angle = float(piece[1]), math.radians(float(piece[2]))
                seg = Segment(x, y, h, radius * abs(angle), radius=radius, angle=angle, s0=s)
            else:
                raise ValueError(f"unknown track piece {piece[0]!r}: use 'line' or 'arc'")
            segs.append(seg)
            x, y, h = seg.end()
            s += seg.length
        if closed and math.hypot(x - start[0], y - start[1]) > 1e-6:
            raise ValueError(f"track does not close: ends {math.hypot(x - start[0], y - start[1]):.3f} m from start")
        if not segs:
            raise ValueError("a path needs at least one piece")
        self.segments = segs
        self.length = s
        self.closed = closed

    @classmethod
    def rounded_rectangle(cls, centre: tuple[float, float], size: tuple[float, float], corner_radius: float,
                          clockwise: bool = True) -> Track:
        """A rounded rectangle starting at the middle of its bottom edge."""
        w, h = size
        r = corner_radius
        if r <= 0 or 2 * r > min(w, h):
            raise ValueError("corner radius must be positive and at most half the shorter side")
        sign = -1.0 if clockwise else 1.0
        heading = math.pi if clockwise else 0.0
        start = (centre[0], centre[1] - h / 2, heading)
        half_w, sh = w / 2 - r, h - 2 * r
        pieces = [("line", half_w), ("arc", r, 90 * sign), ("line", sh), ("arc", r, 90 * sign),
                  ("line", 2 * half_w), ("arc", r, 90 * sign), ("line", sh), ("arc", r, 90 * sign),
                  ("line", half_w)]
        pieces = [p for p in pieces if p[0] == "arc" or p[1] > 1e-9]
        return cls(start, pieces)

    def pose_at(self, s: float, lateral: float = 0.0) -> tuple[float, float, float]:
        """World pose (x, y, heading) at arc length ``s``, shifted ``lateral`` metres to the left."""
        s = s % self.length if self.closed else min(max(s, 0.0), self.length)
        seg = self.segments[-1]
        for candidate in self.segments:
            if s < candidate.s0 + candidate.length:
                seg = candidate
                break
        d = s - seg.s0
        if not seg.is_arc:
            x = seg.x + d * math.cos(seg.heading)
            y = seg.y + d * math.sin(seg.heading)
            h = seg.heading
        else:
            cx, cy = seg.centre()
            side = 1.0 if seg.angle > 0 else -1.0
            h = seg.heading + side * d / seg.radius
            x = cx + side * seg.radius * math.sin(h)
            y = cy - side * seg.radius * math.cos(h)
        return x - lateral * math.sin(h), y + lateral * math.cos(h), h

    def sample(self, step: float, lateral: float = 0.0) -> np.ndarray:
        """Points (N, 2) along the path every ``step`` metres, offset ``lateral`` to the left (an open path's
        end included)."""
        n = max(8, int(math.ceil(self.length / step)))
        count = n if self.closed else n + 1
        return np.array([self.pose_at(i * self.length / n, lateral)[:2] for i in range(count)])

    def project(self, points: np.ndarray, near_s: float | None = None,
                window: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
        """Closest-point projection of world points.

        Args:
            points: (N, 2) world coordinates.
            near_s: when the points are known to lie near this arc length, only the segments within
                ``window`` metres of it are searched (much cheaper on long tracks).

        Returns:
            (s, lateral): arc length of the closest path point and signed offset (left positive), each (N,).
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        best_d = np.full(len(p), np.inf)
        best_s = np.zeros(len(p))
        best_l = np.zeros(len(p))
        for seg in self._segments_near(near_s, window):
            if not seg.is_arc:
                t = np.array([math.cos(seg.heading), math.sin(seg.heading)])
                n = np.array([-t[1], t[0]])
                d = p - np.array([seg.x, seg.y])
                along = np.clip(d @ t, 0.0, seg.length)
                lat = d @ n
                dist = np.hypot(*(d - along[:, None] * t).T)
                s = seg.s0 + along
            else:
                cx, cy = seg.centre()
                side = 1.0 if seg.angle > 0 else -1.0
                v = p - np.array([cx, cy])
                rho = np.hypot(v[:, 0], v[:, 1])
                # Angle of the radius vector measured from the start radius, in the direction of travel.
                a0 = math.atan2(seg.y - cy, seg.x - cx)
                ang = np.arctan2(v[:, 1], v[:, 0]) - a0
                ang = (side * ang) % (2 * math.pi)
                span = abs(seg.angle)
                inside = ang <= span
                # Outside the span: snap to the nearer end.
                ang_c = np.where(inside, ang, np.where(ang - span < 2 * math.pi - ang, span, 0.0))
                ex = cx + seg.radius * np.cos(a0 + side * ang_c)
                ey = cy + seg.radius * np.sin(a0 + side * ang_c)
                dist = np.hypot(p[:, 0] - ex, p[:, 1] - ey)
                lat = side * (seg.radius - rho)
                s = seg.s0 + seg.radius * ang_c
            better = dist < best_d - 1e-12
            best_d = np.where(better, dist, best_d)
            best_s = np.where(better, s, best_s)
            best_l = np.where(better, lat, best_l)
        return (best_s % self.length if self.closed else best_s), best_l

    def _segments_near(self, near_s: float | None, window: float) -> list[Segment]:
        if near_s is None or not self.closed:
            return self.segments
        out = []
        for seg in self.segments:
            # Distance along the loop from near_s to the segment's span, both ways round.
            a = (seg.s0 - near_s) % self.length
            b = (near_s - (seg.s0 + seg.length)) % self.length
            inside = a + seg.length >= self.length or b + seg.length >= self.length
            if inside or a <= window or b <= window:
                out.append(seg)
        return out or self.segments
