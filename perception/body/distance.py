"""How far ahead a person stands, and at what bearing: for following someone with the camera pitched up.

From the feet when they are in the frame: each visible heel and ankle's ray meets the horizontal plane at that
landmark's height above the floor (:data:`FOOT_HEIGHTS_M`; projecting MediaPipe's ankle, about 9.5 cm up, onto
the floor itself would put it about 40 % too far away from a camera 0.32 m up). When the feet leave the frame
(closer than about 1.5 m with the person-viewing pitch), from the torso's size: :class:`PersonDistance` learns
the person's torso length while the feet are seen and then reads the distance off the rays through the shoulders
and the hips.

The torso fallback models the torso as upright: a vertical segment ``torso_m`` long at horizontal distance
``rho`` from the camera spans ``rho * (tan e_shoulders - tan e_hips)`` in height, ``e`` being each ray's angle
above the horizontal. This is the pinhole ``fy * torso_m / torso_px`` with the pitched camera's foreshortening
corrected exactly, wherever the torso is in the frame.

Measured on the simulator's drawn person (MediaPipe Pose, camera 0.32 m up pitched 13.9 deg up, standing 1.5-3.5
m from the camera, straight ahead or 0.4-0.6 m aside): the feet distance was off by -0.19..+0.41 m (sd 7 %),
MediaPipe's few pixels of error on feet seen at a grazing angle; the torso estimate, calibrated on the farther
frames, by -8..+8 % (+14 % right after a single bad calibration), bearings by under 0.3 deg.
"""

from __future__ import annotations

import math

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.body.geometry import camera_pixels, elevation_tan, rays
from roverbt.perception.body.landmarks import (
    LEFT_ANKLE,
    LEFT_HEEL,
    LEFT_HIP,
    LEFT_SHOULDER,
    RIGHT_ANKLE,
    RIGHT_HEEL,
    RIGHT_HIP,
    RIGHT_SHOULDER,
)
from roverbt.perception.human.results import VISIBLE, PoseLandmarks

# Where MediaPipe puts each foot landmark above the floor, measured on the simulator's drawn person standing 1.75-3.5
# m away (means of 21 frames; sd 1.5 cm): above the joints themselves (its ankle joint is at 0.066 m, 0.039 of
# the height after Drillis and Contini, its heel's back at 0.017).
FOOT_HEIGHTS_M: dict[int, float] = {LEFT_ANKLE: 0.095, RIGHT_ANKLE: 0.095, LEFT_HEEL: 0.05, RIGHT_HEEL: 0.05}
FOOT_OF = {LEFT_ANKLE: "left", LEFT_HEEL: "left", RIGHT_ANKLE: "right", RIGHT_HEEL: "right"}
FEET_CUT_OFF_PX = 24.0  # a foot landmark this close to the frame's bottom may be cut off, or placed by MediaPipe
# beyond the frame and clipped: grazing and unreliable
TORSO_SMOOTHING = 0.05  # the least weight of a new torso measurement (the first 20 are averaged evenly)
PREFER_TORSO_AFTER = 20  # torso measurements after which the torso ranges even with the feet in view: its rows are
# a few pixels steadier than feet seen at a grazing angle (sd about 2 % against about 15 % at 1.5 m on the drawn
# person), and the feet keep calibrating it


def feet_distance_m(pose: PoseLandmarks, camera: CameraModel) -> float | None:
    """The forward distance (car frame x, metres) of the person's feet.

    Each visible (>= 0.5) heel and ankle is placed where its ray meets the plane at its height above the floor
    (the back of the feet, about 3 cm behind the ankles of a person facing the car); each foot's distance is the
    mean of its points, and the nearer foot's is returned (the foot on the floor: one lifted in a step seems
    further away).

    Returns:
        Metres ahead of the chassis centre, or None when no heel or ankle is visible, one of those used lies
        within FEET_CUT_OFF_PX of the frame's bottom edge, or a ray never reaches its plane.
    """
    px = camera_pixels(pose, camera)
    feet: dict[int, list[float]] = {}
    for index, height in FOOT_HEIGHTS_M.items():
        if pose.visibility[index] < VISIBLE:
            continue
        if px[index, 1] >= camera.height - FEET_CUT_OFF_PX:
            return None
        point = camera.pixels_to_plane(px[index], height)[0]
        if not np.all(np.isfinite(point)):
            return None
        feet.setdefault(FOOT_OF[index], []).append(float(point[0]))
    # The nearer foot is the one on the floor: a foot lifted in a step is higher, so its landmarks seem further.
    return min(float(np.mean(xs)) for xs in feet.values()) if feet else None


def _body_centre_px(px: np.ndarray) -> np.ndarray:
    return (px[LEFT_SHOULDER] + px[RIGHT_SHOULDER] + px[LEFT_HIP] + px[RIGHT_HIP]) / 4.0


def bearing_rad(pose: PoseLandmarks, camera: CameraModel) -> float:
    """The horizontal angle of the body's centre (the mean of the shoulders and hips) from the camera's axis,
    positive to the car's left.

    The exact azimuth of the pixel's ray in the car frame; with the camera pitched this differs a little from
    ``atan((cx - u) / fx)`` away from the frame's middle row.
    """
    ray = rays(camera, _body_centre_px(camera_pixels(pose, camera)))[0]
    return math.atan2(float(ray[1]), float(ray[0]))


def _mean_visible(px: np.ndarray, visibility: np.ndarray, pair: tuple[int, int]) -> np.ndarray | None:
    seen = [i for i in pair if visibility[i] >= VISIBLE]
    return px[seen].mean(axis=0) if seen else None


class PersonDistance:
    """The distance to a followed person: from the feet while they are seen, else from the torso's size.

    Attributes:
        torso_m: the person's torso length (shoulders' midpoint to hips' midpoint, upright), metres: the initial
            guess until the first frame with the feet in view, then learnt: the mean of the measurements so far,
            turning into an exponential average with weight :data:`TORSO_SMOOTHING` from the twentieth on (the
            first measurement replaces the guess). Once :data:`PREFER_TORSO_AFTER` measurements are in, the torso
            ranges in every frame (the feet only calibrate it).
    """

    def __init__(self, torso_m: float = 0.5) -> None:
        self._initial_torso_m = float(torso_m)
        self.torso_m = float(torso_m)
        self._measurements = 0

    def reset(self) -> None:
        """Forgets the learnt torso length (another person, or lost track)."""
        self.torso_m = self._initial_torso_m
        self._measurements = 0

    def update(self, pose: PoseLandmarks, camera: CameraModel) -> float | None:
        """The person's forward distance (car frame x, metres) in this frame.

        Returns:
            the torso estimate once the torso is calibrated (:data:`PREFER_TORSO_AFTER`), else
            :func:`feet_distance_m` when it has one (and then, if a shoulder and a hip are visible, the torso
            length is learnt from it), else the torso estimate from the guess; None without feet when neither
            shoulder or neither hip is visible, or the shoulders' ray does not rise above the hips'.
        """
        px = camera_pixels(pose, camera)
        shoulders = _mean_visible(px, pose.visibility, (LEFT_SHOULDER, RIGHT_SHOULDER))
        hips = _mean_visible(px, pose.visibility, (LEFT_HIP, RIGHT_HIP))
        feet = feet_distance_m(pose, camera)
        if shoulders is None or hips is None:
            return feet
        tan_s, tan_h = elevation_tan(camera, np.stack([shoulders, hips]))
        span = float(tan_s - tan_h)  # the torso's height per metre of horizontal distance
        centre = rays(camera, (shoulders + hips) / 2.0)[0]
        azimuth = math.atan2(float(centre[1]), float(centre[0]))
        spanned = span > 0.0 and math.isfinite(span)
        if feet is not None:
            if spanned:
                rho = (feet - camera.mount_x_m) / math.cos(azimuth)  # horizontal distance from the camera
                self._learn(rho * span)
            if not (spanned and self._measurements >= PREFER_TORSO_AFTER):
                return feet
        if not spanned:
            return None
        rho = self.torso_m / span
        return camera.mount_x_m + rho * math.cos(azimuth)

    def _learn(self, torso_m: float) -> None:
        self._measurements += 1
        self.torso_m += max(TORSO_SMOOTHING, 1.0 / self._measurements) * (torso_m - self.torso_m)
