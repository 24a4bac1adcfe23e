"""``body-pose``: MediaPipe Pose for the modes a person's body drives, with the person's shirt colour.

The vendor's body lessons run Pose at a confidence of 0.7 (``body_pose``'s defaults; ``pose``, for ``roverbt see``,
keeps MediaPipe's 0.5), and clothing-colour control needs the colour of the person's torso, which needs the frame:
this worker posts the landmarks (``/perception/pose``) and the colour sampled from the same frame
(``/perception/torso_colour``), so the two always belong together.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from roverbt.common import keys
from roverbt.common.workers import WorkerSpec
from roverbt.perception.body.clothing import torso_colour, vendor_torso_colour
from roverbt.perception.human.config import PoseConfig
from roverbt.perception.human.results import frozen_array
from roverbt.perception.human.workers import PoseWorker, rgb_input


@dataclass(frozen=True)
class BodyPoseConfig(PoseConfig):
    """MediaPipe Pose for the body-driven modes (the ``pose`` settings, with the vendor's confidences)."""

    min_detection_confidence: float = 0.7
    min_tracking_confidence: float = 0.7


@dataclass(frozen=True, eq=False)
class TorsoColour:
    """The shirt colour of the person found, RGB 0..255 as floats.

    Attributes:
        patch: the vendor's: the mean of a 2x2 patch at the mean of the shoulders and hips.
        median: ours: the per-channel median inside the torso (None when the torso is not in the frame).
    """

    patch: np.ndarray
    median: np.ndarray | None

    def summary(self) -> dict[str, object]:
        return {"patch": [round(float(v)) for v in self.patch],
                "median": None if self.median is None else [round(float(v)) for v in self.median]}


class BodyPoseWorker(PoseWorker):
    """``/perception/pose`` and ``/perception/torso_colour`` from one frame."""

    def __init__(self, config: BodyPoseConfig | None = None, *, solution: Any = None) -> None:
        super().__init__(config or BodyPoseConfig(), solution=solution)
        self.keys = (keys.POSE, keys.TORSO_COLOUR)

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[keys.Key, Any]:
        pose = super().process(frame, stamp)[keys.POSE]
        colour = None
        if pose is not None:
            rgb = rgb_input(frame)
            median = torso_colour(rgb, pose.points_px)
            colour = TorsoColour(frozen_array(vendor_torso_colour(rgb, pose.points_px)),
                                 None if median is None else frozen_array(median))
        return {keys.POSE: pose, keys.TORSO_COLOUR: colour}


def _body_pose(config: Any) -> BodyPoseWorker:
    return BodyPoseWorker(config.body_pose)


BODY_POSE = WorkerSpec("body-pose", "MediaPipe Pose at the body lessons' confidence, with the person's shirt colour",
                       _body_pose, {"body_pose": BodyPoseConfig})
