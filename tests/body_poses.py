"""Hand-made pose frames for the body-driven modes' tree tests: a person facing the camera, in image pixels.

The person stands in the middle of a 640x480 frame, their left side to the image's right (as MediaPipe names a
person facing the camera); world landmarks are metres with y down, as MediaPipe gives them.
"""

from __future__ import annotations

import numpy as np

from roverbt.perception.body import landmarks as lm
from roverbt.perception.body.landmarks import mirrored
from roverbt.perception.human.results import PoseLandmarks, frozen_array

SIZE = (640, 480)
_STANDING = {
    lm.NOSE: (320, 110), lm.LEFT_SHOULDER: (360, 160), lm.RIGHT_SHOULDER: (280, 160),
    lm.LEFT_ELBOW: (370, 220), lm.RIGHT_ELBOW: (270, 220), lm.LEFT_WRIST: (372, 275), lm.RIGHT_WRIST: (268, 275),
    lm.LEFT_HIP: (345, 280), lm.RIGHT_HIP: (295, 280), lm.LEFT_KNEE: (345, 350), lm.RIGHT_KNEE: (295, 350),
    lm.LEFT_ANKLE: (345, 420), lm.RIGHT_ANKLE: (295, 420), lm.LEFT_HEEL: (343, 428), lm.RIGHT_HEEL: (297, 428),
    lm.LEFT_FOOT_INDEX: (350, 432), lm.RIGHT_FOOT_INDEX: (290, 432),
}
# Hands on the hips: elbows out, wrists on the hips (the vendor's signed angles -129.6, -19.9, 129.6, 19.9).
AKIMBO = {lm.LEFT_ELBOW: (400, 220), lm.LEFT_WRIST: (385, 270), lm.RIGHT_ELBOW: (240, 220),
          lm.RIGHT_WRIST: (255, 270)}
RAISED = {
    "left_arm": {lm.LEFT_ELBOW: (420, 130), lm.LEFT_WRIST: (480, 100)},
    "right_arm": {lm.RIGHT_ELBOW: (220, 130), lm.RIGHT_WRIST: (160, 100)},
    "left_leg": {lm.LEFT_KNEE: (345, 285), lm.LEFT_ANKLE: (345, 350), lm.LEFT_HEEL: (343, 356),
                 lm.LEFT_FOOT_INDEX: (352, 360)},
    "right_leg": {lm.RIGHT_KNEE: (295, 285), lm.RIGHT_ANKLE: (295, 350), lm.RIGHT_HEEL: (297, 356),
                  lm.RIGHT_FOOT_INDEX: (288, 360)},
}


def _points(changes: dict[int, tuple[float, float]]) -> np.ndarray:
    pts = np.zeros((33, 2))
    base = {**_STANDING, **changes}
    for i in range(33):
        # Landmarks not listed sit at their nearest listed neighbour's place (face points at the nose, hand points
        # at the wrists).
        if i in base:
            pts[i] = base[i]
        elif i <= 10:
            pts[i] = base[lm.NOSE]
        else:
            pts[i] = base[lm.LEFT_WRIST if i % 2 else lm.RIGHT_WRIST]
    return pts


def pose(*limbs: str, akimbo: bool = False, shift_y: float = 0.0, shift_x: float = 0.0, scale: float = 1.0,
         swap: bool = False, lying: bool = False, visible: float = 0.99) -> PoseLandmarks:
    """A person standing, with ``limbs`` raised (``left_arm``, ``right_arm``, ``left_leg``, ``right_leg``), hands on
    the hips, moved down the image by ``shift_y`` px, with left and right swapped as the model sometimes does, or
    lying on the floor across the view (row 400, the body's axis level; ``ours`` finds it fallen); ``scale`` grows
    the person about the frame's centre (nearer) before the shifts."""
    changes: dict[int, tuple[float, float]] = {}
    if akimbo:
        changes.update(AKIMBO)
    for limb in limbs:
        changes.update(RAISED[limb])
    pts = (_points(changes) - [320.0, 240.0]) * scale + [320.0 + shift_x, 240.0 + shift_y]
    world = np.zeros((33, 3))
    world[:, 0] = (pts[:, 0] - 320) / 300.0
    world[:, 1] = (pts[:, 1] - 280) / 300.0
    if lying:
        # The body along the image's x at row 400 (feet to the left), metric axis level.
        height = pts[:, 1] - pts[:, 1].min()
        pts = np.column_stack([150 + height * 1.2, 400 + (pts[:, 0] - 320) * 0.15])
        world = np.column_stack([height / 300.0 - 0.6, np.zeros(33), (pts[:, 1] - 400) / 300.0])
    if swap:
        pts, world = mirrored(pts), mirrored(world)
    norm = np.column_stack([pts / np.array(SIZE, dtype=float), np.zeros(33)])
    return PoseLandmarks(SIZE, frozen_array(pts), frozen_array(norm), frozen_array(np.full(33, visible)),
                         frozen_array(world))
