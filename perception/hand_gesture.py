"""Hand-gesture classifier from the 21 MediaPipe hand landmarks: the vendor course's rule set.

This is the rule set of the vendor course's MediaPipe fingertip-trajectory lesson (``hand_gesture.py``:
``hand_angle``, ``vector_2d_angle`` and ``h_gesture``; see ``shared/reference/course-ros2-machine-learning.md``),
as pure functions on an array of landmark pixel coordinates, so that it can be used and tested without
MediaPipe or a camera.

Each finger gets one angle: the vendor's absolute signed 2-D angle, in degrees (0 to 180), between two
vectors built from the landmarks (``a - b`` below is "landmark a minus landmark b", as the vendor writes it):

========  ===================  ===================
finger    first vector         second vector
========  ===================  ===================
thumb     ``L3 - L4``          ``L0 - L2``
index     ``L0 - L6``          ``L7 - L8``
middle    ``L0 - L10``         ``L11 - L12``
ring      ``L0 - L14``         ``L15 - L16``
pinky     ``L0 - L18``         ``L19 - L20``
========  ===================  ===================

A small angle is a straight finger, a large one a bent finger. The gesture is the first of the rules
below whose five conditions all hold (``B``: angle > 65, ``S``: angle < 49, ``T``: thumb angle > 53,
``>5``: thumb angle > 5; all comparisons strict, so an angle equal to a threshold meets neither side):

=====  ================  =====  =====  ======  ====  =====
rule   label             thumb  index  middle  ring  pinky
=====  ================  =====  =====  ======  ====  =====
1      ``fist``          T      B      B       B     B
2      ``hand_heart``    S      S      B       B     B
3      ``nico-nico-ni``  S      S      B       B     S
4      ``thumb_up``      S      B      B       B     B
5      ``one``           >5     S      B       B     B
6      ``two``           T      S      S       B     B
7      ``three``         T      S      S       S     B
8      ``OK``            T      B      S       S     S
9      ``four``          T      S      S       S     S
10     ``five``          S      S      S       S     S
11     ``six``           S      B      B       B     S
=====  ================  =====  =====  ======  ====  =====

otherwise ``none``.

Deliberate change from the vendor: rule 4 returns ``thumb_up``; the vendor returns ``hand_heart`` there a
second time. Everything else (vectors, rule order, thresholds, strict comparisons) is the vendor's.

Consequence of the order, kept as the vendor has it: rules 2 and 5 differ only in the thumb, so for a thumb
below 49 rule 2 wins, and ``one`` is only returned for a thumb angle of 49 or more; the ``> 5`` thumb test of
rule 5 never decides the outcome.

Undefined angles: where one of a finger's two vectors has zero length (two landmarks at the same pixel), the
vendor's ``vector_2d_angle`` divides 0 by 0 and its angle is NaN. So is ours (without numpy's warning): NaN
fails every comparison, so such a hand is ``none`` -- no sentinel value such as 65535 is used.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

N_LANDMARKS = 21

# The vendor's thresholds (h_gesture's thr_angle, thr_angle_thumb, thr_angle_s, and the literal 5 in "one"), degrees.
BENT_DEG = 65.0  # a finger (thumb included, where the rule says so) is bent above this
THUMB_BENT_DEG = 53.0  # the thumb is bent above this
STRAIGHT_DEG = 49.0  # a finger is straight below this
ONE_THUMB_MIN_DEG = 5.0  # rule "one" wants the thumb angle above this

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")

# Per finger, the two vectors whose angle is the finger's angle: ((a, b), (c, d)) means (L[a] - L[b], L[c] - L[d]).
FINGER_VECTORS: tuple[tuple[tuple[int, int], tuple[int, int]], ...] = (
    ((3, 4), (0, 2)),  # thumb
    ((0, 6), (7, 8)),  # index
    ((0, 10), (11, 12)),  # middle
    ((0, 14), (15, 16)),  # ring
    ((0, 18), (19, 20)),  # pinky
)

NO_GESTURE = "none"


def _bent(angle: float) -> bool:
    return angle > BENT_DEG


def _straight(angle: float) -> bool:
    return angle < STRAIGHT_DEG


def _thumb_bent(angle: float) -> bool:
    return angle > THUMB_BENT_DEG


def _thumb_above_one_min(angle: float) -> bool:
    return angle > ONE_THUMB_MIN_DEG


_Test = Callable[[float], bool]

# The vendor's rules in its order: (label, conditions on thumb, index, middle, ring, pinky).
RULES: tuple[tuple[str, tuple[_Test, _Test, _Test, _Test, _Test]], ...] = (
    ("fist", (_thumb_bent, _bent, _bent, _bent, _bent)),
    ("hand_heart", (_straight, _straight, _bent, _bent, _bent)),
    ("nico-nico-ni", (_straight, _straight, _bent, _bent, _straight)),
    ("thumb_up", (_straight, _bent, _bent, _bent, _bent)),  # the vendor returns "hand_heart" here
    ("one", (_thumb_above_one_min, _straight, _bent, _bent, _bent)),
    ("two", (_thumb_bent, _straight, _straight, _bent, _bent)),
    ("three", (_thumb_bent, _straight, _straight, _straight, _bent)),
    ("OK", (_thumb_bent, _bent, _straight, _straight, _straight)),
    ("four", (_thumb_bent, _straight, _straight, _straight, _straight)),
    ("five", (_straight, _straight, _straight, _straight, _straight)),
    ("six", (_straight, _bent, _bent, _bent, _straight)),
)

# Every label classify_gesture can return, in rule order, then "none".
GESTURES: tuple[str, ...] = (*(label for label, _ in RULES), NO_GESTURE)


def _as_landmarks(landmarks_px: ArrayLike) -> np.ndarray:
    """The landmarks as a float (21, 2) array, or ValueError."""
    points = np.asarray(landmarks_px, dtype=float)
    if points.shape != (N_LANDMARKS, 2):
        raise ValueError(
            f"hand landmarks must be an array of shape ({N_LANDMARKS}, 2) (x, y pixel coordinates of the "
            f"{N_LANDMARKS} MediaPipe hand landmarks), got shape {points.shape}"
        )
    return points


def vector_angle_deg(v1: np.ndarray, v2: np.ndarray) -> float:
    """The vendor's ``vector_2d_angle``, made absolute: the angle between two 2-D vectors.

    As the vendor computes it: ``degrees(arctan2(cross / (|v1| |v2|), dot / (|v1| |v2|)))``, a signed angle in
    [-180, 180], whose absolute value the vendor's ``hand_angle`` keeps.

    Args:
        v1: the first vector, shape (2,).
        v2: the second vector, shape (2,).

    Returns:
        The angle in degrees, 0 to 180; NaN where either vector has zero length (the vendor's 0 / 0).
    """
    norm = float(np.linalg.norm(v1)) * float(np.linalg.norm(v2))
    if norm == 0.0:
        return math.nan
    cos = (float(v1[0]) * float(v2[0]) + float(v1[1]) * float(v2[1])) / norm
    sin = (float(v1[0]) * float(v2[1]) - float(v1[1]) * float(v2[0])) / norm
    return abs(math.degrees(math.atan2(sin, cos)))


def finger_angles(landmarks_px: ArrayLike) -> tuple[float, float, float, float, float]:
    """The five finger angles of a hand, as the vendor's ``hand_angle`` computes them.

    Args:
        landmarks_px: the 21 MediaPipe hand landmarks as (x, y) pixel coordinates: a (21, 2) array or
            anything array-like of that shape.

    Returns:
        (thumb, index, middle, ring, pinky) angles in degrees, each 0 to 180 (small: straight, large: bent);
        NaN for a finger whose vectors include one of zero length.

    Raises:
        ValueError: the landmarks are not of shape (21, 2).
    """
    points = _as_landmarks(landmarks_px)
    thumb, index, middle, ring, pinky = (
        vector_angle_deg(points[a] - points[b], points[c] - points[d]) for (a, b), (c, d) in FINGER_VECTORS
    )
    return thumb, index, middle, ring, pinky


def gesture_from_angles(angles: tuple[float, float, float, float, float]) -> str:
    """The vendor's ``h_gesture``: the label of the first rule the five finger angles meet.

    Args:
        angles: (thumb, index, middle, ring, pinky) finger angles in degrees, as from ``finger_angles``.

    Returns:
        One of ``GESTURES``: the first matching rule's label, or ``none`` if no rule matches (a NaN angle
        matches no condition).
    """
    if len(angles) != len(FINGERS):
        raise ValueError(f"expected {len(FINGERS)} finger angles ({', '.join(FINGERS)}), got {len(angles)}")
    for label, tests in RULES:
        if all(test(angle) for test, angle in zip(tests, angles, strict=True)):
            return label
    return NO_GESTURE


def classify_gesture(landmarks_px: ArrayLike) -> str:
    """The gesture a hand shows, by the vendor's rules.

    Args:
        landmarks_px: the 21 MediaPipe hand landmarks as (x, y) pixel coordinates: a (21, 2) array or
            anything array-like of that shape.

    Returns:
        One of ``GESTURES``: ``fist``, ``hand_heart``, ``nico-nico-ni``, ``thumb_up``, ``one``, ``two``,
        ``three``, ``OK``, ``four``, ``five``, ``six``, or ``none``.

    Raises:
        ValueError: the landmarks are not of shape (21, 2).
    """
    return gesture_from_angles(finger_angles(landmarks_px))
