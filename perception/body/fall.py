"""Has the person fallen: the vendor's mean-height rule (course 21.3.12) and ours.

The vendor calls a person fallen when the mean row of all 33 landmarks lies below row 240 of its 360-row camera,
i.e. within :data:`VENDOR_FALL_MARGIN_PX` of the bottom: a person lying near the car is low in the image. The
rule depends on where the person is: someone standing close enough shows low in the frame, and someone lying far
away shows high.

Ours asks two questions that do not depend on the person's place in the image:

- Is the torso far from upright? :func:`body_axis_deg` measures the hips-to-shoulders axis of MediaPipe's world
  landmarks against gravity. Measured on the simulator's drawn person (MediaPipe Pose 0.10.21, complexity 1; 184
  frames, camera 0.32 m up pitched from 25 deg up to 4 deg down, people 1.5-3.6 m away), the world landmarks do
  *not* turn with the camera: a standing person's torso leans 3-19 deg towards the camera whatever the pitch (a
  least-squares slope of 0.1 deg per degree of pitch, where 1 would mean the world frame is the camera's), and
  correcting for the pitch made upright people worse: standing 3-19 deg uncorrected against 3-34 corrected
  (means 9 and 19), sitting 0-21 against 2-34, arms raised 16-22 against 30-36. :data:`WORLD_FOLLOWS_PITCH` is
  therefore 0. Lying people (on the back or side, across or along the view) give 65-110 deg, bending forward
  70 deg at the spine 4-35 (MediaPipe's depth is shallow), so the default threshold of 60 deg separates them.
- Are the hips near the floor? :func:`hip_height_m` puts the body's lowest visible point on the floor and reads
  the hips' height off the camera geometry at that distance. It needs the ground contact in the frame, so it
  is None when the body runs out of the frame's bottom; then the axis alone decides. On the same frames:
  standing and other upright postures 0.81-0.96 m (true 0.90), seated 0.48-0.58 (0.48), lying on the back
  0.00-0.15 (0.11), on the side 0.01-0.24 (0.22).

Together (:func:`ours_fallen`) they were right on all 184 frames; the vendor's rule on 165 (it missed falls with
the camera raised less than 10 deg or lowered, and called people standing or seated 3 m off fallen with the
camera raised 20-25 deg).
"""

from __future__ import annotations

import math

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.body.geometry import camera_pixels, rays
from roverbt.perception.body.landmarks import LEFT_HIP, LEFT_SHOULDER, RIGHT_HIP, RIGHT_SHOULDER
from roverbt.perception.human.results import VISIBLE, PoseLandmarks

VENDOR_FALL_MARGIN_PX = 120  # the vendor's row 240 of 360
WORLD_FOLLOWS_PITCH = 0.0  # share of the camera's pitch that MediaPipe's world frame turns with (measured: ~0.1)
CUT_OFF_PX = 3.0  # a lowest landmark this close to the frame's bottom may be cut off: no ground contact
FALL_AXIS_DEG = 60.0
FALL_MAX_HIP_HEIGHT_M = 0.45


def vendor_fallen(points_px: np.ndarray, image_height: int, margin_px: float = VENDOR_FALL_MARGIN_PX) -> bool:
    """The vendor's rule: the mean row of all the landmarks lies lower than ``margin_px`` above the frame's bottom.

    Args:
        points_px: (33, 2) landmark pixels (every landmark counts, seen or not, as the vendor counts them).
        image_height: rows of the frame the pixels belong to.
        margin_px: the band at the bottom of the frame; the vendor's 120 (row 240 of 360).

    Returns:
        True when the mean y is strictly greater than ``image_height - margin_px``.
    """
    return float(np.mean(np.asarray(points_px, dtype=float)[:, 1])) > image_height - margin_px


def body_axis_deg(world: np.ndarray, camera_pitch_deg: float) -> float:
    """The angle between the torso's axis (hips' midpoint to shoulders' midpoint) and gravity's up.

    Args:
        world: (33, 3) MediaPipe world landmarks (metres; x right, y down, z away from the camera).
        camera_pitch_deg: the camera's pitch, degrees down from level (negative: looking up). Up is taken as
            MediaPipe's -y turned by :data:`WORLD_FOLLOWS_PITCH` times the pitch; with the measured share, 0,
            the pitch has no effect (see the module's notes).

    Returns:
        Degrees, 0 (upright) to 180 (upside down); 90 lying flat. NaN when the axis has no length.
    """
    w = np.asarray(world, dtype=float)
    axis = (w[LEFT_SHOULDER] + w[RIGHT_SHOULDER]) / 2.0 - (w[LEFT_HIP] + w[RIGHT_HIP]) / 2.0
    norm = float(np.linalg.norm(axis))
    if norm == 0.0 or not math.isfinite(norm):
        return math.nan
    # With a camera looking down (pitch > 0), up in a camera-aligned frame tilts towards the camera (-z).
    p = math.radians(WORLD_FOLLOWS_PITCH * camera_pitch_deg)
    up = np.array([0.0, -math.cos(p), -math.sin(p)])
    return math.degrees(math.acos(max(-1.0, min(1.0, float(axis @ up) / norm))))


def hip_height_m(points_px: np.ndarray, visibility: np.ndarray, camera: CameraModel) -> float | None:
    """The height of the hips' midpoint above the floor, from the camera geometry.

    The visible landmark lowest in the image (visibility >= 0.5) is taken to touch the floor; its ground point
    gives the body's horizontal distance from the camera, and the hips are read where their pixel's ray reaches
    that distance. Accurate for a person standing or lying across the view; a body lying along the line of sight
    gets hips a little too high (they lie beyond the nearest point).

    Args:
        points_px: (33, 2) landmark pixels in the camera model's frame (see ``geometry.camera_pixels``).
        visibility: (33,) MediaPipe visibilities.
        camera: the camera that took the frame.

    Returns:
        Metres above the floor (negative when the hips' ray passes below the floor there), or None: no visible
        landmark; the lowest one, or any landmark seen or not, within 3 px of the frame's bottom or below it (the
        body may go on below the frame: a seated person's knees would pass for the contact); the lowest visible
        one at or above the horizon; or a hips' ray that never gets that far out.
    """
    p = np.asarray(points_px, dtype=float)
    seen = np.flatnonzero(np.asarray(visibility) >= VISIBLE)
    if len(seen) == 0:
        return None
    lowest = p[seen[np.argmax(p[seen, 1])]]
    # MediaPipe places unseen landmarks beyond the frame too: one down there means the body goes on below it.
    if max(lowest[1], float(np.max(p[:, 1]))) >= camera.height - CUT_OFF_PX:
        return None
    ground = camera.pixels_to_ground(lowest)[0]
    if not np.all(np.isfinite(ground)):
        return None
    distance = math.hypot(ground[0] - camera.mount_x_m, ground[1])
    hips = rays(camera, (p[LEFT_HIP] + p[RIGHT_HIP]) / 2.0)[0]
    reach = math.hypot(hips[0], hips[1])
    if reach == 0.0:
        return None
    return camera.mount_height_m + distance / reach * float(hips[2])


def ours_fallen(pose: PoseLandmarks, camera: CameraModel, axis_deg: float = FALL_AXIS_DEG,
                max_hip_height_m: float = FALL_MAX_HIP_HEIGHT_M) -> bool:
    """Ours: fallen when the torso is more than ``axis_deg`` from upright and the hips are lower than
    ``max_hip_height_m`` (or their height cannot be told, the body running out of the frame).

    Args:
        pose: the landmarks, in the pixels of the frame processed (rescaled to the camera's frame here).
        camera: the camera that took the frame, with its current pitch.
        axis_deg: the torso's tilt from upright beyond which a person may have fallen.
        max_hip_height_m: hips at least this high above the floor are not fallen (kneeling, crouching).
    """
    axis = body_axis_deg(pose.world, camera.pitch_deg)
    if not axis > axis_deg:  # NaN (no axis) is not a fall
        return False
    hips = hip_height_m(camera_pixels(pose, camera), pose.visibility, camera)
    return hips is None or hips < max_hip_height_m
