"""Undoing the pose model's left/right swaps for a person who faces the camera.

MediaPipe Pose names landmarks as the person's own left and right, so for a person facing the camera (frames not
mirrored) the left shoulder and hip lie to the right in the image. Now and then the model takes the person for one
seen from behind and swaps the sides (seen on the simulator's drawn person); a rule that reads "left arm" then
reads the right one. The modes a person controls face the person to the car, so a frame whose left side lies to
the image's left is swapped back. A person seen side-on (shoulders and hips nearly one above the other) is left as
it is.
"""

from __future__ import annotations

import numpy as np

from roverbt.perception.body.landmarks import LEFT_HIP, LEFT_SHOULDER, RIGHT_HIP, RIGHT_SHOULDER, mirrored

SIDE_ON_PX = 4.0  # the shoulders' and hips' spans together shorter than this: side-on, no verdict


def swapped(points_px: np.ndarray) -> bool:
    """The landmarks' left side lies to the image's left (a person facing the camera seen with sides swapped)."""
    p = np.asarray(points_px, dtype=float)
    span = (p[LEFT_SHOULDER, 0] - p[RIGHT_SHOULDER, 0]) + (p[LEFT_HIP, 0] - p[RIGHT_HIP, 0])
    return bool(span < -SIDE_ON_PX)


def facing_camera(points_px: np.ndarray) -> np.ndarray:
    """The landmarks with the sides swapped back when :func:`swapped` (else unchanged)."""
    return mirrored(points_px) if swapped(points_px) else np.asarray(points_px)
