"""Pinhole camera on the car: intrinsics plus a mount (forward offset, height, pitch).

Frames: the car's body frame has x forward, y left, z up, origin at the chassis centre on the ground.
The camera uses OpenCV's convention (x right, y down, z along the optical axis).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics and mount of the car's RGB camera.

    Defaults approximate the JetRover depth camera's RGB stream at 640x480 with the arm in its
    driving posture (looking down at the road ahead).
    """

    width: int = 640
    height: int = 480
    fx: float = 480.0
    fy: float = 480.0
    cx: float = 320.0
    cy: float = 240.0
    mount_x_m: float = 0.10
    mount_height_m: float = 0.32
    pitch_deg: float = 25.0

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the usual name of the intrinsic matrix
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def rotation_car_to_camera(self) -> np.ndarray:
        """Rows are the camera axes expressed in the car frame."""
        p = math.radians(self.pitch_deg)
        s, c = math.sin(p), math.cos(p)
        return np.array([[0.0, -1.0, 0.0], [-s, 0.0, -c], [c, 0.0, -s]])

    def ground_to_image(self) -> np.ndarray:
        """Homography mapping ground points (x, y, 1) in the car frame to pixels (u, v, 1)."""
        r = self.rotation_car_to_camera()
        t = -r @ np.array([self.mount_x_m, 0.0, self.mount_height_m])
        return self.K @ np.column_stack([r[:, 0], r[:, 1], t])

    def image_to_ground(self) -> np.ndarray:
        """Homography mapping pixels (u, v, 1) to ground points (x, y, 1) in the car frame."""
        return self._image_to_ground.copy()

    @functools.cached_property
    def _image_to_ground(self) -> np.ndarray:
        # Computed once per camera: every lane frame projects through it (a frozen dataclass's fields never change).
        return np.linalg.inv(self.ground_to_image())

    def horizon_row(self) -> float:
        """Image row of the horizon (negative when the horizon is above the frame)."""
        return self.cy - self.fy * math.tan(math.radians(self.pitch_deg))

    def pixels_to_ground(self, uv: np.ndarray) -> np.ndarray:
        """Projects pixels onto the ground plane.

        Args:
            uv: array of shape (N, 2) of pixel coordinates.

        Returns:
            (N, 2) car-frame ground points; rows at or above the horizon come back as NaN.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        h = np.column_stack([uv, np.ones(len(uv))]) @ self._image_to_ground.T
        out = np.full((len(uv), 2), np.nan)
        ok = uv[:, 1] > self.horizon_row() + 1.0
        out[ok] = h[ok, :2] / h[ok, 2:3]
        return out

    def pixels_to_plane(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Intersects the rays through pixels (N, 2) with the horizontal plane at height ``z`` (car frame).

        Returns:
            (N, 2) car-frame points; rays that never reach the plane ahead come back as NaN.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        rays_cam = np.column_stack([(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy, np.ones(len(uv))])
        rays = rays_cam @ self.rotation_car_to_camera()  # camera -> car frame (rows are camera axes)
        dz = rays[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (z - self.mount_height_m) / dz
        out = np.full((len(uv), 2), np.nan)
        ok = np.isfinite(t) & (t > 0)
        out[ok, 0] = self.mount_x_m + t[ok] * rays[ok, 0]
        out[ok, 1] = t[ok] * rays[ok, 1]
        return out

    def ground_to_pixels(self, xy: np.ndarray) -> np.ndarray:
        """Projects car-frame ground points (N, 2) to pixels (N, 2); points behind the camera are NaN."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        h = np.column_stack([xy, np.ones(len(xy))]) @ self.ground_to_image().T
        out = np.full((len(xy), 2), np.nan)
        ok = h[:, 2] > 1e-9
        out[ok] = h[ok, :2] / h[ok, 2:3]
        return out

    def points_to_pixels(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Projects 3-D car-frame points (N, 3).

        Returns:
            (pixels (N, 2), depth along the optical axis (N,)).
        """
        pts = np.asarray(pts, dtype=float).reshape(-1, 3)
        cam = (pts - np.array([self.mount_x_m, 0.0, self.mount_height_m])) @ self.rotation_car_to_camera().T
        z = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * cam[:, 0] / z + self.cx
            v = self.fy * cam[:, 1] / z + self.cy
        return np.column_stack([u, v]), z
