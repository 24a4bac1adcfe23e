"""An example mode, ``creep``: creep forward while the lane line is in view; stop and beep once when it is lost.

A whole mode is this one module plus one entry-point line in the package that ships it::

    [project.entry-points."roverbt.modes"]
    creep = "creep_mode:MODE"

After ``pip install`` of that package, ``roverbt modes`` lists it, ``roverbt config`` shows its ``creep``
section and ``roverbt run creep`` runs it in the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from roverbt.conditions.lane import LaneVisible
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext, ModeSpec


@dataclass(frozen=True)
class CreepConfig:
    """The ``creep`` section.

    Attributes:
        speed_m_s: forward speed while the line is in view.
        beep_hz: the buzzer's pitch when the line is lost.
        stale_after_s: a lane observation older than this counts as none.
    """

    speed_m_s: float = 0.08
    beep_hz: float = 1000.0
    stale_after_s: float = 0.25


class Creep(py_trees.behaviour.Behaviour):
    """Drives straight ahead slowly; a preempted creep stops the car."""

    def __init__(self, robot: Robot, speed_m_s: float) -> None:
        super().__init__("Creep forward")
        self.robot, self.speed = robot, speed_m_s

    def update(self) -> Status:
        self.robot.drive(self, self.speed, 0.0, 0.0)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        self.robot.release(self)


class StopAndBeep(py_trees.behaviour.Behaviour):
    """Holds the car stopped and beeps once each time it starts."""

    def __init__(self, robot: Robot, frequency_hz: float) -> None:
        super().__init__("Stop and beep")
        self.robot, self.frequency_hz = robot, frequency_hz

    def initialise(self) -> None:
        self.robot.sound(self, self.frequency_hz, 0.1)

    def update(self) -> Status:
        self.robot.stop(self)
        return Status.RUNNING


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    cfg: CreepConfig = ctx.config.creep
    line_seen = py_trees.composites.Sequence("Line in view", memory=False, children=[
        LaneVisible(ctx.clock, cfg.stale_after_s), Creep(ctx.robot, cfg.speed_m_s)])
    return py_trees.composites.Selector("Creep", memory=False, children=[
        line_seen, StopAndBeep(ctx.robot, cfg.beep_hz)])


MODE = ModeSpec(
    name="creep",
    description="creep forward while the lane line is in view; stop and beep when it is lost",
    build=build,
    config=CreepConfig,
    workers=("lane",),
    devices=("chassis", "camera", "buzzer"),
)
