"""Bus servo actions: a posture of the arm or the camera, set once."""

from __future__ import annotations

from collections.abc import Mapping

import py_trees
from py_trees.common import Status

from roverbt.common.clock import Clock
from roverbt.hardware.robot import Robot


class MoveServos(py_trees.behaviour.Behaviour):
    """Moves servos to ``positions`` over ``duration_s`` once: RUNNING until the move's duration has passed, then
    SUCCESS, and on every later tick SUCCESS at once without moving them again (a posture set at the start of a
    mode, such as the camera raised to look at people).

    Interrupted before the move has finished, it cancels: it gives the servos up (they hold where they are; the
    protocol has no way to stop a move half-way) and sends the move again when it next runs.

    Args:
        robot: the robot; it must have servos.
        clock: the run's clock.
        positions: servo id -> position (0..1000).
        duration_s: how long the move takes.
    """

    def __init__(self, robot: Robot, clock: Clock, positions: Mapping[int, int], duration_s: float,
                 name: str = "Move servos") -> None:
        super().__init__(name)
        self.robot, self.clock = robot, clock
        self.positions = dict(positions)
        self.duration_s = float(duration_s)
        self._since: float | None = None  # when the move was sent (None: not sent)
        self.done = False

    def initialise(self) -> None:
        if not self.done and self._since is None:
            self.robot.move_servos(self, self.positions, self.duration_s)
            self._since = self.clock.now()

    def update(self) -> Status:
        if self.done:
            return Status.SUCCESS
        elapsed = 0.0 if self._since is None else self.clock.now() - self._since
        if elapsed < self.duration_s - 1e-9:
            self.feedback_message = f"moving {self.positions} ({elapsed:.1f}/{self.duration_s:.1f} s)"
            return Status.RUNNING
        self.done = True
        self.feedback_message = f"at {self.positions}"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and not self.done and self._since is not None:
            self.robot.release(self)
            self._since = None
            self.feedback_message = "cancelled"


def with_camera_raised(robot: Robot, clock: Clock, servo: int, position: int, duration_s: float,
                       tree: py_trees.behaviour.Behaviour, name: str) -> py_trees.behaviour.Behaviour:
    """``tree`` once the camera's tilt servo has been moved to ``position`` (when the robot has servos; without,
    ``tree`` alone under ``name``)."""
    children: list[py_trees.behaviour.Behaviour] = [tree]
    if robot.servos is not None:
        children.insert(0, MoveServos(robot, clock, {servo: position}, duration_s, "Raise the camera"))
    return py_trees.composites.Sequence(name, memory=False, children=children)
