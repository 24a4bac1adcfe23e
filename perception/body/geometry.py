"""Where body landmarks lie relative to the car: pixels in the camera's frame size, and the rays through them.

The camera model's frame and the frame MediaPipe processed may differ in size (a worker may shrink its input);
:func:`camera_pixels` rescales the landmarks to the camera model's pixels before any ray is cast.
"""

from __future__ import annotations

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.human.results import PoseLandmarks


def camera_pixels(pose: PoseLandmarks, camera: CameraModel) -> np.ndarray:
    """The pose's (33, 2) landmark pixels rescaled from ``pose.image_size`` to the camera model's frame size."""
    width, height = pose.image_size
    scale = np.array([camera.width / width, camera.height / height]) if width and height else np.ones(2)
    return np.asarray(pose.points_px, dtype=float) * scale


def rays(camera: CameraModel, uv: np.ndarray) -> np.ndarray:
    """The directions (N, 3) in the car frame (x forward, y left, z up) of the rays through pixels ``uv`` (N, 2).

    A ray starts at the camera, ``(camera.mount_x_m, 0, camera.mount_height_m)``; its length is that of the
    camera-frame vector ``((u - cx) / fx, (v - cy) / fy, 1)``.
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    cam = np.column_stack([(uv[:, 0] - camera.cx) / camera.fx, (uv[:, 1] - camera.cy) / camera.fy,
                           np.ones(len(uv))])
    return cam @ camera.rotation_car_to_camera()  # the rotation's rows are the camera axes in the car frame


def elevation_tan(camera: CameraModel, uv: np.ndarray) -> np.ndarray:
    """(N,) the tangent of each pixel's ray's angle above the horizontal: the height it climbs per metre of
    horizontal distance from the camera (inf for a ray straight up or down)."""
    r = rays(camera, uv)
    with np.errstate(divide="ignore", invalid="ignore"):
        return r[:, 2] / np.hypot(r[:, 0], r[:, 1])
