"""Clothing-colour control: hands on the hips lock the person's shirt colour; then only a person in that colour
moves the car, by posture control's rules.

For each new pose frame with a person (see :class:`~roverbt.actions.body.config.ClothingControlConfig`): more
than ``calibrate_frames`` hands-on-hips frames in a row start a calibration (the colour is locked: the mean of the
last ``colour_samples`` samples; the tree beeps); during it, more than ``end_frames`` frames in a row without the
posture end it and control starts. In control, a frame whose person's shirt matches the locked colour goes to the
posture rules (:class:`~roverbt.actions.body.posture.PostureLatch`); another person's frames are ignored.
Holding hands on the hips again calibrates afresh (that is how control is handed to someone else).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Access, Status

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import ClothingControlConfig
from roverbt.actions.body.pose_frames import NewFrames
from roverbt.actions.body.posture import PostureLatch, limbs_raised, moves_done
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.perception.body.akimbo import akimbo, vendor_akimbo
from roverbt.perception.body.clothing import colour_distance, vendor_colour_match
from roverbt.perception.human.results import PoseLandmarks

CLOTHING_PHASES = ("uncalibrated", "calibrating", "controlling")


@dataclass(frozen=True)
class ClothingWatch:
    """Clothing-colour control's state.

    Attributes:
        rule: ``vendor`` or ``ours``.
        phase: ``uncalibrated``, ``calibrating`` (the colour is locked; waiting for the hands to come down) or
            ``controlling``.
        colour: the locked colour (RGB), None before the first calibration.
        calibrations: calibrations so far.
        matched: whether the latest frame's person wore the locked colour (None: not judged).
        ignored_frames: frames of a person in another colour while controlling.
    """

    rule: str
    phase: str = "uncalibrated"
    colour: tuple[float, float, float] | None = None
    calibrations: int = 0
    matched: bool | None = None
    ignored_frames: int = 0

    def summary(self) -> dict[str, object]:
        return {"rule": self.rule, "phase": self.phase,
                "colour": None if self.colour is None else [round(c) for c in self.colour],
                "calibrations": self.calibrations, "matched": self.matched, "ignored_frames": self.ignored_frames}


def hands_on_hips(points_px: np.ndarray, rule: str) -> bool:
    return vendor_akimbo(points_px) if rule == "vendor" else akimbo(points_px)


def same_clothes(sample: np.ndarray, locked: np.ndarray, config: ClothingControlConfig) -> bool:
    if config.rule == "vendor":
        return vendor_colour_match(sample, locked, config.vendor_tolerance)
    return colour_distance(sample, locked) < config.tolerance


class JudgeClothing(py_trees.behaviour.Behaviour):
    """Calibrates and filters by the shirt's colour, feeds the calibrated person's frames to the posture rules;
    writes ``/body/clothing`` and ``/body/posture`` every tick; always SUCCESS (it moves nothing)."""

    def __init__(self, config: ClothingControlConfig, clock: Clock, name: str = "Judge clothes and postures") -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.POSE, keys.TORSO_COLOUR, body_keys.MOVES_DONE):
            self.bb.register_key(key=key.path, access=Access.READ)
        for key in (body_keys.CLOTHING, body_keys.POSTURE):
            self.bb.register_key(key=key.path, access=Access.WRITE)
        self.frames = NewFrames(self.bb, keys.POSE, clock)
        self.latch = PostureLatch(config)
        self.watch = ClothingWatch(config.rule)
        self._samples: deque[np.ndarray] = deque(maxlen=config.colour_samples)
        self._akimbo = self._not_akimbo = 0

    def update(self) -> Status:
        if self.latch.phase == "moving" and moves_done(self.bb) >= self.latch.moves:
            self.latch.move_done()
        obs = self.frames.next()
        if obs is not None and obs.value is not None:
            colour = keys.read(self.bb, keys.TORSO_COLOUR)
            sample = None
            if colour is not None and colour.stamp == obs.stamp and colour.value is not None:
                sample = colour.value.patch if self.config.rule == "vendor" else colour.value.median
            self._frame(obs.value, sample)
        stamp = self.frames.stamp or 0.0
        self.bb.set(body_keys.CLOTHING.path, Stamped(self.watch, stamp), overwrite=True)
        self.bb.set(body_keys.POSTURE.path, Stamped(self.latch.watch(), stamp), overwrite=True)
        w = self.watch
        self.feedback_message = f"{w.phase}; posture {self.latch.phase}; {w.ignored_frames} frame(s) of others"
        return Status.SUCCESS

    def _frame(self, pose: PoseLandmarks, sample: np.ndarray | None) -> None:
        c, w = self.config, self.watch
        if hands_on_hips(pose.points_px, c.rule):
            self._akimbo, self._not_akimbo = self._akimbo + 1, 0
        else:
            self._akimbo, self._not_akimbo = 0, self._not_akimbo + 1
        if sample is not None:
            self._samples.append(np.asarray(sample, dtype=float))
        phase, colour, calibrations, matched, ignored = w.phase, w.colour, w.calibrations, None, w.ignored_frames
        if self._akimbo > c.calibrate_frames and phase != "calibrating" and self._samples:
            phase, calibrations = "calibrating", calibrations + 1
            colour = tuple(float(v) for v in np.mean(np.array(self._samples), axis=0))
        elif phase == "calibrating" and self._not_akimbo > c.end_frames:
            phase = "controlling"
            self.latch.block.reset()
        elif phase == "controlling" and self.latch.phase != "moving":
            matched = sample is not None and same_clothes(sample, np.array(colour), c)
            if matched:
                self.latch.frame(limbs_raised(pose, c.rule))
            else:
                ignored += 1
        self.watch = ClothingWatch(w.rule, phase, colour, calibrations, matched, ignored)
