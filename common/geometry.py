"""Planar shapes for planning and contact checks: oriented rectangles, footprints, poses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class Rect:
    """An oriented rectangle: centre, half length along ``yaw``, half width across it."""

    cx: float
    cy: float
    half_length: float
    half_width: float
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [self.half_length, self.half_width]
        return local @ np.array([[c, s], [-s, c]]) + [self.cx, self.cy]

    def as_params(self) -> list[float]:
        return [self.cx, self.cy, self.half_length, self.half_width, self.yaw]


def footprint(pose: Pose, length: float, width: float) -> Rect:
    """The body rectangle of a car whose chassis centre is at ``pose``."""
    return Rect(pose[0], pose[1], length / 2, width / 2, pose[2])


def _axes(r: Rect) -> list[np.ndarray]:
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return [np.array([c, s]), np.array([-s, c])]


def overlap(a: Rect, b: Rect, margin: float = 0.0) -> bool:
    """True when the rectangles intersect (or come within ``margin``), by the separating-axis test."""
    ca, cb = a.corners(), b.corners()
    for axis in _axes(a) + _axes(b):
        pa, pb = ca @ axis, cb @ axis
        if pa.max() + margin < pb.min() or pb.max() + margin < pa.min():
            return False
    return True


def compose(base: Pose, rel: Pose) -> Pose:
    """``rel`` expressed in ``base``'s frame, returned in the frame ``base`` is expressed in."""
    c, s = math.cos(base[2]), math.sin(base[2])
    return base[0] + c * rel[0] - s * rel[1], base[1] + s * rel[0] + c * rel[1], base[2] + rel[2]


def relative(base: Pose, pose: Pose) -> Pose:
    """``pose`` expressed in ``base``'s frame (the inverse of :func:`compose`)."""
    c, s = math.cos(base[2]), math.sin(base[2])
    dx, dy = pose[0] - base[0], pose[1] - base[1]
    return c * dx + s * dy, -s * dx + c * dy, wrap(pose[2] - base[2])


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def integrate_twist(pose: Pose, twist: tuple[float, float, float], dt: float) -> Pose:
    """The pose after driving at the constant body twist (vx, vy, wz) for ``dt`` from ``pose``: the exact arc."""
    vx, vy, wz = twist
    x, y, yaw = pose
    if abs(wz) < 1e-9:
        c, s = math.cos(yaw), math.sin(yaw)
        return x + (vx * c - vy * s) * dt, y + (vx * s + vy * c) * dt, yaw
    yaw2 = yaw + wz * dt
    dx = (vx * (math.sin(yaw2) - math.sin(yaw)) + vy * (math.cos(yaw2) - math.cos(yaw))) / wz
    dy = (vx * (math.cos(yaw) - math.cos(yaw2)) + vy * (math.sin(yaw2) - math.sin(yaw))) / wz
    return x + dx, y + dy, yaw2
