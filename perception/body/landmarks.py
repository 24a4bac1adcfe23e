"""MediaPipe Pose's landmark indices and the left/right mirror.

LEFT and RIGHT are the person's own sides, as MediaPipe names them. A model that confuses the person's front and
back (or a mirrored image) swaps every left landmark with its right twin: :func:`mirrored` makes that swap, so
a feature can be checked for indifference to it.
"""

from __future__ import annotations

import numpy as np

N_LANDMARKS = 33

NOSE = 0
LEFT_EYE_INNER, LEFT_EYE, LEFT_EYE_OUTER = 1, 2, 3
RIGHT_EYE_INNER, RIGHT_EYE, RIGHT_EYE_OUTER = 4, 5, 6
LEFT_EAR, RIGHT_EAR = 7, 8
MOUTH_LEFT, MOUTH_RIGHT = 9, 10
LEFT_SHOULDER, RIGHT_SHOULDER = 11, 12
LEFT_ELBOW, RIGHT_ELBOW = 13, 14
LEFT_WRIST, RIGHT_WRIST = 15, 16
LEFT_PINKY, RIGHT_PINKY = 17, 18
LEFT_INDEX, RIGHT_INDEX = 19, 20
LEFT_THUMB, RIGHT_THUMB = 21, 22
LEFT_HIP, RIGHT_HIP = 23, 24
LEFT_KNEE, RIGHT_KNEE = 25, 26
LEFT_ANKLE, RIGHT_ANKLE = 27, 28
LEFT_HEEL, RIGHT_HEEL = 29, 30
LEFT_FOOT_INDEX, RIGHT_FOOT_INDEX = 31, 32

# (left, right) twins; every other landmark (the nose) is its own.
_PAIRS: tuple[tuple[int, int], ...] = (
    (LEFT_EYE_INNER, RIGHT_EYE_INNER), (LEFT_EYE, RIGHT_EYE), (LEFT_EYE_OUTER, RIGHT_EYE_OUTER),
    (LEFT_EAR, RIGHT_EAR), (MOUTH_LEFT, MOUTH_RIGHT), (LEFT_SHOULDER, RIGHT_SHOULDER), (LEFT_ELBOW, RIGHT_ELBOW),
    (LEFT_WRIST, RIGHT_WRIST), (LEFT_PINKY, RIGHT_PINKY), (LEFT_INDEX, RIGHT_INDEX), (LEFT_THUMB, RIGHT_THUMB),
    (LEFT_HIP, RIGHT_HIP), (LEFT_KNEE, RIGHT_KNEE), (LEFT_ANKLE, RIGHT_ANKLE), (LEFT_HEEL, RIGHT_HEEL),
    (LEFT_FOOT_INDEX, RIGHT_FOOT_INDEX),
)


def _mirror_table() -> tuple[int, ...]:
    table = list(range(N_LANDMARKS))
    for left, right in _PAIRS:
        table[left], table[right] = right, left
    return tuple(table)


MIRROR: tuple[int, ...] = _mirror_table()  # MIRROR[i]: the index of landmark i's other-side twin (i for the nose)


def mirrored(points: np.ndarray) -> np.ndarray:
    """The landmarks with every left one swapped for its right twin (rows permuted by :data:`MIRROR`).

    Args:
        points: (33, ...) per-landmark values (pixels, world points, visibilities).

    Returns:
        A new array of the same shape: row i holds the input's row ``MIRROR[i]``.
    """
    return np.asarray(points)[list(MIRROR)]
