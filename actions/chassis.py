"""Plain chassis actions."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from roverbt.common.clock import Clock
from roverbt.hardware.robot import Robot


class StopChassis(py_trees.behaviour.Behaviour):
    """Holds the chassis stopped: sends a zero command every tick and stays RUNNING."""

    def __init__(self, robot: Robot, name: str = "Stop chassis") -> None:
        super().__init__(name)
        self.robot = robot

    def update(self) -> Status:
        self.robot.stop(self)
        return Status.RUNNING


class RampToStop(py_trees.behaviour.Behaviour):
    """Brings the last motion down to zero over ``duration_s`` from when it starts, then holds the chassis stopped
    (RUNNING throughout): a brake that does not throw the car."""

    def __init__(self, robot: Robot, clock: Clock, duration_s: float = 0.3, name: str = "Brake to a stop") -> None:
        super().__init__(name)
        self.robot, self.clock, self.duration_s = robot, clock, duration_s
        self._start: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._t0 = 0.0

    def initialise(self) -> None:
        # Not last_command: a preempted behaviour has just released (zeroed) it in this same tick.
        self._start = self.robot.last_motion
        self._t0 = self.clock.now()

    def update(self) -> Status:
        k = 1.0 - (self.clock.now() - self._t0) / self.duration_s
        if k <= 0.0 or max(abs(c) for c in self._start) < 1e-3:
            self.robot.stop(self)
            self.feedback_message = "stopped"
        else:
            self.robot.drive(self, *(c * k for c in self._start))
            self.feedback_message = f"{k:.0%} of the last speed"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)
