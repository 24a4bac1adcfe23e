"""Hands on the hips (akimbo): the vendor's signed-angle test (course 21.3.11, ``joint_angle``) and ours.

The vendor measures two signed 2-D angles per arm in the image (x right, y down): at the elbow, from the upper
arm to the forearm, and at the shoulder, from the trunk's side (shoulder to hip) to the wrist. Its ranges only
hold for a person facing the camera whose left and right MediaPipe got right: the signs flip when the model
swaps the sides (or the person turns their back), and the test fails.

Ours asks the same of each arm in the body's own terms, so that swapping every left landmark with its right twin
cannot change the answer: the elbow and the wrist stick out on the arm's own side (away from the body's centre,
where the vendor's signs put them), the elbow is farther from the body's vertical centre line than its shoulder,
the wrist is near its hip, and the unsigned angles lie in ranges wider than the vendor's (:data:`ELBOW_DEG`,
:data:`SHOULDER_DEG`), which the other conditions make safe. On the simulator's drawn person (MediaPipe Pose,
2-3.6 m, camera pitched 4 down to 25 up) its hands-on-hips posture measures 86-96 deg at the elbows and 8-15 at
the shoulders, on the vendor's very edges: the vendor's test passed 3 of 33 frames (MediaPipe swapped the sides
at 1.5 m, and a back view swaps them too), ours 30 of 33 (the misses turned 30-60 deg away), with no false
positive in 151 frames of other postures (standing, sitting, lying, arms raised, one leg raised, bending, one hand
on a hip), where the vendor's fired once, on a person lying on their side.
"""

from __future__ import annotations

import math

import numpy as np

from roverbt.perception.body.landmarks import (
    LEFT_ELBOW,
    LEFT_HIP,
    LEFT_SHOULDER,
    LEFT_WRIST,
    RIGHT_ELBOW,
    RIGHT_HIP,
    RIGHT_SHOULDER,
    RIGHT_WRIST,
)
from roverbt.perception.hand_gesture import vector_angle_deg

ELBOW_DEG = (60.0, 150.0)  # ours: the unsigned elbow angle (exclusive)
SHOULDER_DEG = (3.0, 35.0)  # ours: the unsigned trunk-side-to-wrist angle (exclusive)
WRIST_NEAR_HIP = 0.5  # ours: a wrist within this share of the torso's length from its hip


def signed_angle_deg(v1: np.ndarray, v2: np.ndarray) -> float:
    """The vendor's ``vector_2d_angle``: the signed angle from ``v1`` to ``v2``, -180..180 degrees.

    Positive when ``cross(v1, v2) > 0``, i.e. clockwise on screen (the image's y axis points down). NaN when
    either vector has zero length.
    """
    cross = float(v1[0]) * float(v2[1]) - float(v1[1]) * float(v2[0])
    return math.copysign(vector_angle_deg(v1, v2), cross)


def arm_angles(points_px: np.ndarray) -> tuple[int, int, int, int]:
    """The vendor's four arm angles, truncated to whole degrees with ``int()`` as the vendor does.

    Args:
        points_px: (33, 2) landmark pixels.

    Returns:
        (left elbow, left shoulder, right elbow, right shoulder): the signed angle at the elbow from
        ``shoulder - elbow`` to ``wrist - elbow``, then at the shoulder from ``hip - shoulder`` to
        ``wrist - shoulder``. An angle the vendor's code could not compute (a zero-length vector: the vendor's
        ``int(nan)`` raises) is 0, which none of the akimbo ranges admits.
    """
    p = np.asarray(points_px, dtype=float)

    def angle(v1: np.ndarray, v2: np.ndarray) -> int:
        a = signed_angle_deg(v1, v2)
        return 0 if math.isnan(a) else int(a)

    return (
        angle(p[LEFT_SHOULDER] - p[LEFT_ELBOW], p[LEFT_WRIST] - p[LEFT_ELBOW]),
        angle(p[LEFT_HIP] - p[LEFT_SHOULDER], p[LEFT_WRIST] - p[LEFT_SHOULDER]),
        angle(p[RIGHT_SHOULDER] - p[RIGHT_ELBOW], p[RIGHT_WRIST] - p[RIGHT_ELBOW]),
        angle(p[RIGHT_HIP] - p[RIGHT_SHOULDER], p[RIGHT_WRIST] - p[RIGHT_SHOULDER]),
    )


def vendor_akimbo(points_px: np.ndarray) -> bool:
    """The vendor's test: ``-150 < a0 < -90 and -30 < a1 < -10 and 90 < a2 < 150 and 10 < a3 < 30`` on
    :func:`arm_angles`."""
    a0, a1, a2, a3 = arm_angles(points_px)
    return -150 < a0 < -90 and -30 < a1 < -10 and 90 < a2 < 150 and 10 < a3 < 30


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0]) * float(b[1]) - float(a[1]) * float(b[0])


def _outside(point: np.ndarray, start: np.ndarray, end: np.ndarray, inner: np.ndarray) -> bool:
    """Whether ``point`` lies strictly on the other side of the line ``start``-``end`` than ``inner``."""
    line = end - start
    return _cross(line, point - start) * _cross(line, inner - start) < 0.0


def _in(value: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] < value < bounds[1]


def _arm_akimbo(shoulder: np.ndarray, elbow: np.ndarray, wrist: np.ndarray, hip: np.ndarray,
                centre: np.ndarray, axis_top: np.ndarray, axis_bottom: np.ndarray) -> bool:
    """One arm's hand on its hip, judged against the body's centre and its vertical centre line."""
    axis = axis_top - axis_bottom
    torso = float(np.hypot(axis[0], axis[1]))
    if torso == 0.0:
        return False
    # Signed distances from the centre line, positive on this arm's side.
    side = math.copysign(1.0, _cross(axis, shoulder - axis_bottom))
    shoulder_out = side * _cross(axis, shoulder - axis_bottom) / torso
    elbow_out = side * _cross(axis, elbow - axis_bottom) / torso
    return (
        shoulder_out > 0.0
        and elbow_out > shoulder_out
        and _outside(elbow, shoulder, wrist, centre)
        and _outside(wrist, shoulder, hip, centre)
        and _in(vector_angle_deg(shoulder - elbow, wrist - elbow), ELBOW_DEG)
        and _in(vector_angle_deg(hip - shoulder, wrist - shoulder), SHOULDER_DEG)
        and float(np.hypot(*(wrist - hip))) < WRIST_NEAR_HIP * torso
    )


def akimbo(points_px: np.ndarray) -> bool:
    """Ours: both hands on the hips, whichever side MediaPipe calls left (``akimbo(p) == akimbo(mirrored(p))``).

    Each arm: the elbow outside the shoulder-to-wrist line and the wrist outside the shoulder-to-hip line (away
    from the body's centre), the unsigned elbow angle in 60..150 and shoulder angle in 3..35 (the vendor's
    90..150 and 10..30, widened), the elbow farther from the body's centre line (shoulders' midpoint to hips'
    midpoint) than its shoulder, and the wrist within half the torso's length of its hip.

    Args:
        points_px: (33, 2) landmark pixels.
    """
    p = np.asarray(points_px, dtype=float)
    if not np.all(np.isfinite(p[[LEFT_SHOULDER, RIGHT_SHOULDER, LEFT_ELBOW, RIGHT_ELBOW, LEFT_WRIST, RIGHT_WRIST,
                                 LEFT_HIP, RIGHT_HIP]])):
        return False
    # Summed pairwise so that the mirrored array gives bit-identical values.
    top = (p[LEFT_SHOULDER] + p[RIGHT_SHOULDER]) / 2.0
    bottom = (p[LEFT_HIP] + p[RIGHT_HIP]) / 2.0
    centre = (top + bottom) / 2.0
    return (_arm_akimbo(p[LEFT_SHOULDER], p[LEFT_ELBOW], p[LEFT_WRIST], p[LEFT_HIP], centre, top, bottom)
            and _arm_akimbo(p[RIGHT_SHOULDER], p[RIGHT_ELBOW], p[RIGHT_WRIST], p[RIGHT_HIP], centre, top, bottom))
