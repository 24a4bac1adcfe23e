"""The vendor course's way of parking: a timed open-loop script per chassis (the baseline ours is measured against)."""

from __future__ import annotations

import math

import py_trees
from py_trees.common import Status

from roverbt.common.chassis_geometry import geometry
from roverbt.common.clock import Clock
from roverbt.hardware.robot import Robot

Steps = list[tuple[float, tuple[float, float, float]]]


class TimedManoeuvre(py_trees.behaviour.Behaviour):
    """Open-loop steps ``(seconds, (vx, vy, wz))`` in order, then stop: the vendor's way of parking."""

    def __init__(self, robot: Robot, clock: Clock, steps: Steps,
                 name: str = "Timed manoeuvre") -> None:
        super().__init__(name)
        self.robot, self.clock, self.steps = robot, clock, steps
        self._t0 = 0.0

    def initialise(self) -> None:
        self._t0 = self.clock.now()

    def update(self) -> Status:
        t = self.clock.now() - self._t0
        for duration, command in self.steps:
            if t < duration:
                self.robot.drive(self, *command)
                return Status.RUNNING
            t -= duration
        self.robot.stop(self)
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)


def vendor_parking_steps(chassis: str) -> Steps:
    """The vendor course's timed parking script for each chassis (reference/hiwonder-board.md)."""
    if chassis == "mecanum":
        return [(0.38 / 0.2, (0.0, -0.2, 0.0))]
    if chassis == "ackermann":
        # The script steers 0.6 rad at 0.15 m/s; its yaw rate is the bicycle model's on our wheelbase.
        w = 0.15 * math.tan(-0.6) / geometry("ackermann").wheelbase_m
        return [(3.0, (0.15, 0.0, w)), (2.0, (0.15, 0.0, -w)), (1.5, (-0.15, 0.0, -w))]
    return [(1.5, (0.0, 0.0, -1.0)), (0.65 / 0.2, (0.2, 0.0, 0.0)), (1.5, (0.0, 0.0, 1.0))]
