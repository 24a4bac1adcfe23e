"""Plain chassis actions."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from roverbt.hardware.robot import Robot


class StopChassis(py_trees.behaviour.Behaviour):
    """Holds the chassis stopped: sends a zero command every tick and stays RUNNING."""

    def __init__(self, robot: Robot, name: str = "Stop chassis") -> None:
        super().__init__(name)
        self.robot = robot

    def update(self) -> Status:
        self.robot.stop(self)
        return Status.RUNNING
