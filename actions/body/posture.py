"""Posture control: raised limbs voted in blocks of pose frames, one move per raise, latched until the limb is
down again.

The rules (the vendor's posture control lesson, see :class:`~roverbt.actions.body.config.PostureControlConfig`):
each frame with a person gives the four limbs' raised flags (:func:`roverbt.perception.body.posture.raised_limbs`);
in each block of ``block_frames`` frames the first limb in the order left arm, right arm, left leg, right leg
raised in at least ``raised_frames`` of them fires one move. Frames that come during the move are dropped. After
the move the mode is latched until a block in which that limb is raised in at most ``down_frames`` frames; then it
is re-armed (the tree beeps once).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import PostureControlConfig
from roverbt.actions.body.pose_frames import NewFrames
from roverbt.common import keys
from roverbt.common.chassis_geometry import geometry
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot
from roverbt.perception.body.blocks import BlockCounter
from roverbt.perception.body.facing import facing_camera
from roverbt.perception.body.posture import LIMBS, raised_limbs, raised_limbs_ours
from roverbt.perception.human.results import PoseLandmarks

PHASES = ("armed", "moving", "latched")


@dataclass(frozen=True)
class PostureWatch:
    """Posture control's state.

    Attributes:
        phase: ``armed`` (a raise fires a move), ``moving`` (a move is being driven; frames are dropped) or
            ``latched`` (waiting for the limb that fired to come down).
        limb: the limb that fired last (None before the first move).
        block: the block so far: frames in it and, per limb, frames it was raised in.
        moves: moves fired so far.
        rearms: re-arms so far.
    """

    phase: str = "armed"
    limb: str | None = None
    block: tuple[int, tuple[int, ...]] = (0, (0, 0, 0, 0))
    moves: int = 0
    rearms: int = 0

    def summary(self) -> dict[str, object]:
        return {"phase": self.phase, "limb": self.limb, "block": [self.block[0], list(self.block[1])],
                "moves": self.moves, "rearms": self.rearms}


class PostureLatch:
    """The rules above on a stream of frames' raised flags (no blackboard: the judging behaviours feed it)."""

    def __init__(self, config: PostureControlConfig) -> None:
        self.config = config
        self.block = BlockCounter(config.block_frames, len(LIMBS))
        self.phase, self.limb, self.moves, self.rearms = "armed", None, 0, 0

    def frame(self, raised: Sequence[bool]) -> None:
        """One frame with a person (dropped while a move is being driven)."""
        if self.phase == "moving":
            return
        counts = self.block.add(raised)
        if counts is None:
            return
        if self.phase == "armed":
            fired = next((limb for limb, n in zip(LIMBS, counts, strict=True) if n >= self.config.raised_frames), None)
            if fired is not None:
                self.phase, self.limb, self.moves = "moving", fired, self.moves + 1
        elif counts[LIMBS.index(self.limb)] <= self.config.down_frames:
            self.phase, self.rearms = "armed", self.rearms + 1

    def move_done(self) -> None:
        """The move has been driven: latched, with a new block."""
        if self.phase == "moving":
            self.phase = "latched"
            self.block.reset()

    def watch(self) -> PostureWatch:
        return PostureWatch(self.phase, self.limb, (self.block.frames, self.block.counts), self.moves, self.rearms)


def limbs_raised(pose: PoseLandmarks, rule: str) -> tuple[bool, bool, bool, bool]:
    """The four limbs' raised flags by ``rule`` (``ours`` undoes the model's left/right swaps first, reads a leg as
    raised when its foot is off the floor, and judges no limb of a body partly out of the frame)."""
    if rule == "ours":
        return raised_limbs_ours(facing_camera(pose.points_px), pose.image_size[0])
    return raised_limbs(pose.points_px)


def moves_done(client: py_trees.blackboard.Client) -> int:
    """How many moves have been driven to the end (through a client with READ access to ``/body/moves_done``)."""
    done = keys.read(client, body_keys.MOVES_DONE)
    return 0 if done is None else int(done.value)


class JudgePostures(py_trees.behaviour.Behaviour):
    """Feeds each new pose frame with a person to a :class:`PostureLatch`, tells it when a move is done, and writes
    ``/body/posture`` every tick; always SUCCESS (it moves nothing)."""

    def __init__(self, config: PostureControlConfig, clock: Clock, name: str = "Judge postures") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.POSE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.MOVES_DONE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.POSTURE.path, access=Access.WRITE)
        self.frames = NewFrames(self.bb, keys.POSE, clock)
        self.latch = PostureLatch(config)

    def update(self) -> Status:
        if self.latch.phase == "moving" and moves_done(self.bb) >= self.latch.moves:
            self.latch.move_done()
        obs = self.frames.next()
        if obs is not None and obs.value is not None:
            self.latch.frame(limbs_raised(obs.value, self.latch.config.rule))
        watch = self.latch.watch()
        self.bb.set(body_keys.POSTURE.path, Stamped(watch, self.frames.stamp or 0.0), overwrite=True)
        self.feedback_message = f"{watch.phase}" + (f" (last: {watch.limb})" if watch.limb else "")
        return Status.SUCCESS


def limb_move(limb: str, kind: str, config: PostureControlConfig) -> tuple[tuple[float, float, float], float]:
    """The move a raised ``limb`` asks of a ``kind`` chassis: ((vx, vy, wz), seconds).

    Arms: Mecanum strafes (the left arm to the car's right), a tank turns (the left arm clockwise), an Ackermann car
    drives at full lock (the left arm to the right). Legs: forwards (left) or backwards (right) on every chassis.
    """
    if limb not in LIMBS:
        raise ValueError(f"unknown limb {limb!r}; limbs are {', '.join(LIMBS)}")
    sign = -1.0 if limb.startswith("left") else 1.0
    if limb.endswith("leg"):
        return (-sign * config.leg_m_s, 0.0, 0.0), config.leg_s
    if kind == "mecanum":
        return (0.0, sign * config.strafe_m_s, 0.0), config.strafe_s
    if kind == "ackermann":
        g = geometry(kind)
        v = config.ackermann_turn_m_s
        return (v, 0.0, sign * v * math.tan(g.max_steer_rad) / g.wheelbase_m), config.ackermann_turn_s
    return (0.0, 0.0, sign * config.turn_rad_s), config.turn_s


class DriveLimbMove(py_trees.behaviour.Behaviour):
    """Drives the move the limb that fired asks for (:func:`limb_move`), RUNNING for its time; then stops the car,
    counts it in ``/body/moves_done`` and answers SUCCESS. Preempted, it stops the car."""

    def __init__(self, robot: Robot, clock: Clock, config: PostureControlConfig, name: str = "Drive the move") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config = robot, clock, config
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=body_keys.POSTURE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.MOVES_DONE.path, access=Access.WRITE)
        self._t0 = 0.0
        self._move: tuple[tuple[float, float, float], float] = ((0.0, 0.0, 0.0), 0.0)
        self._number = 0

    def initialise(self) -> None:
        watch: PostureWatch = self.bb.get(body_keys.POSTURE.path).value
        self._t0 = self.clock.now()
        self._move = limb_move(watch.limb, self.robot.kind, self.config)
        self._number = watch.moves

    def update(self) -> Status:
        (vx, vy, wz), seconds = self._move
        elapsed = self.clock.now() - self._t0
        if elapsed < seconds - 1e-9:
            self.robot.drive(self, vx, vy, wz)
            self.feedback_message = f"({vx:+.2f}, {vy:+.2f}, {wz:+.2f}) {elapsed:.1f}/{seconds:.1f} s"
            return Status.RUNNING
        self.robot.stop(self)
        self.bb.set(body_keys.MOVES_DONE.path, Stamped(self._number, self.clock.now()), overwrite=True)
        self.feedback_message = "done"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)
