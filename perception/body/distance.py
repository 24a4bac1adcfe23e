"""How far ahead a person stands, and at what bearing: for following someone with the camera pitched up.

Two measurements, each where it is good:

- **The feet** (:func:`feet_distance_m`): each foot's sole meets the floor, and the camera's height scales the
  ray through it. MediaPipe's heel and toe landmarks are not at the sole's height, and which end of the foot is
  nearer the camera depends on the way the person faces: the ray through the foot's lower end in the image (the
  toe of a person facing the car, the heel of one walking away) meets the plane :data:`CONTACT_HEIGHTS_M` up at
  the ankle's distance. Measured on the simulator's drawn person standing 1.5-3.5 m away (heights 1.6-1.9 m, the
  camera 0.32 m up, pitched 4-14 degrees up): within about 1.5 cm of height, 2-3 % of the distance at 2 m. It
  needs the person standing on both feet: a walker's lifted heels put it 10-15 % too far, and no pitch of the
  camera's 53 degree field of view shows the feet and the face of a tall person as near as 1.5 m.
- **The torso** (:meth:`PersonDistance.update`): once the torso's length is known, the rays through the shoulders
  and the hips give the distance in every frame, whatever the legs do. The torso is modelled as upright: a
  vertical segment ``torso_m`` long at horizontal distance ``rho`` spans ``rho * (tan e_shoulders - tan e_hips)``
  in height, ``e`` being each ray's angle above the horizontal (the pinhole ``fy * torso_m / torso_px`` with the
  pitched camera's foreshortening corrected exactly, wherever the torso is in the frame).

:class:`PersonDistance` learns the torso from the feet while the person **stands still on both feet** (a
registration: the person-following mode asks for it before it follows). MediaPipe's own torso, measured with the
truth on the drawn person, is about 3 % longer near the frame's top edge than in its middle, so registering
with the camera 14 degrees up about 2 m away and following with it 23 degrees up about 1.5 m away keeps the torso
at the same place in the frame: the two measured lengths agree within 1 %.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.perception.body.geometry import camera_pixels, elevation_tan, rays
from roverbt.perception.body.landmarks import (
    LEFT_FOOT_INDEX,
    LEFT_HEEL,
    LEFT_HIP,
    LEFT_SHOULDER,
    NOSE,
    RIGHT_FOOT_INDEX,
    RIGHT_HEEL,
    RIGHT_HIP,
    RIGHT_SHOULDER,
)
from roverbt.perception.human.results import VISIBLE, PoseLandmarks

# The height (m) of the plane where the ray through a foot's lower end in the image meets the ankle's distance,
# measured on the simulator's drawn person (means over people 1.6-1.9 m tall, 1.5-3.5 m away; sd about 8 mm): the
# toe of a person facing the car, the heel of one facing away.
CONTACT_HEIGHTS_M: dict[int, float] = {LEFT_FOOT_INDEX: 0.0, RIGHT_FOOT_INDEX: 0.0, LEFT_HEEL: 0.013,
                                       RIGHT_HEEL: 0.013}
FEET: tuple[tuple[int, int], ...] = ((LEFT_HEEL, LEFT_FOOT_INDEX), (RIGHT_HEEL, RIGHT_FOOT_INDEX))
FEET_CUT_OFF_PX = 12.0  # a foot landmark this close to the frame's bottom may be cut off, or placed beyond the frame
FEET_APART_M = 0.15  # feet further apart than this in distance from the camera: mid-stride (one may be lifted)
TOP_MARGIN_PX = 10.0  # a nose nearer the frame's top than this: the head is cut, and MediaPipe's fit of the body
# (its feet included) is off by up to 18 %
STILL_PX = 3.0  # registering: each heel and toe within this of its mean place in the image over ...
STILL_FRAMES = 5  # ... this many frames in a row (the car still too)


def feet_points(pose: PoseLandmarks, camera: CameraModel) -> np.ndarray | None:
    """Where each foot stands on the floor: (2, 2) car-frame points, left foot first, each from the ray through the
    foot's lower end in the image (heel or toe, whichever is visible and lower) at its :data:`CONTACT_HEIGHTS_M`.

    Returns:
        None unless both feet show a visible (>= 0.5) heel or toe, none of those within FEET_CUT_OFF_PX of the
        frame's bottom, and each ray meets its plane ahead.
    """
    px = camera_pixels(pose, camera)
    points = []
    for foot in FEET:
        seen = [i for i in foot if pose.visibility[i] >= VISIBLE]
        if not seen or any(px[i, 1] >= camera.height - FEET_CUT_OFF_PX for i in seen):
            return None
        lower = max(seen, key=lambda i: px[i, 1])
        point = camera.pixels_to_plane(px[lower], CONTACT_HEIGHTS_M[lower])[0]
        if not np.all(np.isfinite(point)):
            return None
        points.append(point)
    return np.array(points)


def feet_distance_m(pose: PoseLandmarks, camera: CameraModel) -> float | None:
    """The forward distance (car frame x, metres ahead of the chassis centre) of the person's ankles: the mean of
    :func:`feet_points`; None without both feet, or with one further than the other from the camera by more than
    FEET_APART_M (mid-stride)."""
    return _standing_distance_m(feet_points(pose, camera), camera)


def _standing_distance_m(points: np.ndarray | None, camera: CameraModel) -> float | None:
    """:func:`feet_distance_m` from the :func:`feet_points` already found."""
    if points is None:
        return None
    ranges = np.hypot(points[:, 0] - camera.mount_x_m, points[:, 1])
    if abs(float(ranges[0] - ranges[1])) > FEET_APART_M:
        return None
    return float(points[:, 0].mean())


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


def torso_span(pose: PoseLandmarks, camera: CameraModel) -> tuple[float, float] | None:
    """The torso's height per metre of horizontal distance (``tan e_shoulders - tan e_hips``) and its centre's
    azimuth (radians, positive left).

    Returns:
        None when neither shoulder or neither hip is visible, or the shoulders' ray does not rise above the hips'.
    """
    px = camera_pixels(pose, camera)
    shoulders = _mean_visible(px, pose.visibility, (LEFT_SHOULDER, RIGHT_SHOULDER))
    hips = _mean_visible(px, pose.visibility, (LEFT_HIP, RIGHT_HIP))
    if shoulders is None or hips is None:
        return None
    tan_s, tan_h = elevation_tan(camera, np.stack([shoulders, hips]))
    span = float(tan_s - tan_h)
    if not (span > 0.0 and math.isfinite(span)):
        return None
    centre = rays(camera, (shoulders + hips) / 2.0)[0]
    return span, math.atan2(float(centre[1]), float(centre[0]))


def head_in_frame(pose: PoseLandmarks, camera: CameraModel) -> bool:
    """Whether the nose is visible and at least TOP_MARGIN_PX below the frame's top."""
    return pose.visibility[NOSE] >= VISIBLE and camera_pixels(pose, camera)[NOSE, 1] >= TOP_MARGIN_PX


class PersonDistance:
    """The distance to a followed person from the torso's size, once a registration has measured the torso.

    Attributes:
        torso_m: the person's torso length (shoulders' midpoint to hips' midpoint, upright) as MediaPipe places
            them, metres: the median of the registration's measurements; None before any.
        samples: the registration's torso measurements so far.
    """

    def __init__(self, register_frames: int = 10) -> None:
        self.register_frames = register_frames
        self.torso_m: float | None = None
        self.samples: list[float] = []
        self._feet: deque[np.ndarray | None] = deque(maxlen=STILL_FRAMES)

    @property
    def registered(self) -> bool:
        """Whether ``register_frames`` measurements are in (and the torso ranges)."""
        return len(self.samples) >= self.register_frames

    def reset(self) -> None:
        """Forgets the torso (another person)."""
        self.torso_m = None
        self.samples = []
        self._feet.clear()

    def register(self, pose: PoseLandmarks, camera: CameraModel) -> str | None:
        """Measures the torso in this frame if the person stands still on both feet, the head and the feet well
        inside the frame: each foot within STILL_PX of its mean place in the image over the last STILL_FRAMES
        frames (so the car must be still too) and neither foot further than the other by more than FEET_APART_M.

        Returns:
            None when the frame was measured, else why not (for the person to read), checked in this order:
            ``torso out of view``, ``feet out of view``, ``mid-stride``, ``head out of view``, ``moving`` (so
            every reason after the first means the torso is in view).
        """
        px = camera_pixels(pose, camera)
        points = feet_points(pose, camera)
        self._feet.append(None if points is None else px[[i for foot in FEET for i in foot]])
        torso = torso_span(pose, camera)
        if torso is None:
            return "torso out of view"
        if points is None:
            return "feet out of view"
        distance = _standing_distance_m(points, camera)
        if distance is None:
            return "mid-stride"
        if not head_in_frame(pose, camera):
            return "head out of view"
        if len(self._feet) < STILL_FRAMES or any(p is None for p in self._feet):
            return "moving"
        places = np.array(self._feet)
        if float(np.linalg.norm(places - places.mean(axis=0), axis=2).max()) > STILL_PX:
            return "moving"
        span, azimuth = torso
        rho = (distance - camera.mount_x_m) / math.cos(azimuth)  # horizontal distance from the camera
        self.samples.append(rho * span)
        self.torso_m = float(np.median(self.samples))
        return None

    def update(self, pose: PoseLandmarks, camera: CameraModel) -> float | None:
        """The person's forward distance (car frame x, metres ahead of the chassis centre) in this frame, from the
        torso.

        Returns:
            None before a registration, or without a :func:`torso_span`.
        """
        torso = torso_span(pose, camera)
        if self.torso_m is None or torso is None:
            return None
        span, azimuth = torso
        return camera.mount_x_m + self.torso_m / span * math.cos(azimuth)
