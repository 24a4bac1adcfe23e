"""Which limb is raised: the vendor's distance ratios (course 21.3.9, ``joint_distance``).

An arm counts as raised when its wrist is farther from the hip than the shoulder is; a leg when the ankle comes
closer to the hip than twice the shank's length (both compared as squared pixel distances). The ratios are
rounded to 0.1 as the vendor rounds them, so the thresholds act on the rounded values.
"""

from __future__ import annotations

import math

import numpy as np

from roverbt.perception.body.landmarks import (
    LEFT_ANKLE,
    LEFT_HIP,
    LEFT_KNEE,
    LEFT_SHOULDER,
    LEFT_WRIST,
    RIGHT_ANKLE,
    RIGHT_HIP,
    RIGHT_KNEE,
    RIGHT_SHOULDER,
    RIGHT_WRIST,
)

LIMBS: tuple[str, str, str, str] = ("left_arm", "right_arm", "left_leg", "right_leg")  # priority order
ARM_RAISED_BELOW = 1.0  # shoulder-to-hip over wrist-to-hip (squared)
LEG_RAISED_BELOW = 2.0  # ankle-to-hip over ankle-to-knee (squared)


def _squared(points: np.ndarray, a: int, b: int) -> float:
    d = points[a] - points[b]
    return float(d[0]) ** 2 + float(d[1]) ** 2


def _ratio(numerator: float, denominator: float) -> float:
    """The vendor's ``round(n / d, 1)``; a zero denominator gives inf instead of raising."""
    if denominator == 0.0:
        return math.inf
    return round(numerator / denominator, 1)


def limb_ratios(points_px: np.ndarray) -> tuple[float, float, float, float]:
    """The vendor's four ratios, rounded to 0.1, in :data:`LIMBS` order.

    Args:
        points_px: (33, 2) landmark pixels (only their differences matter).

    Returns:
        (left arm, right arm, left leg, right leg): |hip - shoulder|^2 / |hip - wrist|^2 for an arm,
        |hip - ankle|^2 / |ankle - knee|^2 for a leg; inf where the denominator is zero.
    """
    p = np.asarray(points_px, dtype=float)
    return (
        _ratio(_squared(p, LEFT_HIP, LEFT_SHOULDER), _squared(p, LEFT_HIP, LEFT_WRIST)),
        _ratio(_squared(p, RIGHT_HIP, RIGHT_SHOULDER), _squared(p, RIGHT_HIP, RIGHT_WRIST)),
        _ratio(_squared(p, LEFT_HIP, LEFT_ANKLE), _squared(p, LEFT_ANKLE, LEFT_KNEE)),
        _ratio(_squared(p, RIGHT_HIP, RIGHT_ANKLE), _squared(p, RIGHT_ANKLE, RIGHT_KNEE)),
    )


def raised_limbs(points_px: np.ndarray) -> tuple[bool, bool, bool, bool]:
    """Which limbs are raised by the vendor's thresholds, in :data:`LIMBS` order.

    An arm is raised when its rounded ratio is below 1, a leg when its rounded ratio is above 0 and below 2
    (an inf ratio is never raised).
    """
    r = limb_ratios(points_px)
    return (
        r[0] < ARM_RAISED_BELOW,
        r[1] < ARM_RAISED_BELOW,
        0.0 < r[2] < LEG_RAISED_BELOW,
        0.0 < r[3] < LEG_RAISED_BELOW,
    )


LEG_LIFT_TORSO = 0.5  # ours: a foot this many torso lengths above the other one is off the floor
EDGE_SHARE = 0.03  # ours: a body this close to the frame's side (share of its width) is partly out of view


def lifted_legs(points_px: np.ndarray) -> tuple[bool, bool]:
    """Ours: (left, right) leg raised when its ankle is at least :data:`LEG_LIFT_TORSO` torso lengths (the 2-D
    distance from the shoulders' midpoint to the hips') higher in the image than the other ankle.

    The vendor's ratio reads the leg's length in the image, which a knee raised towards the camera foreshortens
    (on the simulator's drawn person it misses most frontal raises); a lifted foot rises in the image whatever the
    direction of the raise. Measured there: raises 0.64 to 1.6 torso lengths; standing and walking within 0.2 in
    the middle of the frame, up to 0.37 at its side edge (where the model's legs are guesses).
    """
    p = np.asarray(points_px, dtype=float)
    torso = float(np.linalg.norm((p[LEFT_SHOULDER] + p[RIGHT_SHOULDER]) / 2 - (p[LEFT_HIP] + p[RIGHT_HIP]) / 2))
    if not torso > 0:
        return False, False
    lift = (p[RIGHT_ANKLE, 1] - p[LEFT_ANKLE, 1]) / torso
    return bool(lift >= LEG_LIFT_TORSO), bool(-lift >= LEG_LIFT_TORSO)


def in_view(points_px: np.ndarray, width: float) -> bool:
    """The shoulders, hips and ankles are all inside the frame, clear of its side edges by :data:`EDGE_SHARE`."""
    xs = np.asarray(points_px, dtype=float)[[LEFT_SHOULDER, RIGHT_SHOULDER, LEFT_HIP, RIGHT_HIP, LEFT_ANKLE,
                                             RIGHT_ANKLE], 0]
    margin = EDGE_SHARE * width
    return bool(xs.min() >= margin and xs.max() <= width - margin)


def raised_limbs_ours(points_px: np.ndarray, width: float | None = None) -> tuple[bool, bool, bool, bool]:
    """Ours: the arms by the vendor's ratio, the legs by :func:`lifted_legs`, in :data:`LIMBS` order; nothing is
    raised for a body partly out of the frame (when ``width``, the frame's, is given)."""
    if width is not None and not in_view(points_px, width):
        return False, False, False, False
    arms = raised_limbs(points_px)[:2]
    return (*arms, *lifted_legs(points_px))
