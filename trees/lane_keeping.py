"""``lane-keeping``: follow the road's yellow edge line; brake when it is lost, stop when it stays lost."""

from __future__ import annotations

import py_trees

from roverbt.actions.chassis import StopChassis
from roverbt.actions.lane_following import BrakeToStop, FollowLane
from roverbt.common.clock import Clock
from roverbt.conditions.lane import LaneSeenWithin, LaneVisible
from roverbt.config import Config
from roverbt.hardware.robot import Robot

DESCRIPTION = "follow the yellow edge line around the road; brake and stop when the line is lost"


def create_lane_keeping_subtree(robot: Robot, config: Config, clock: Clock) -> py_trees.behaviour.Behaviour:
    """Follow the lane while it is seen; brake during a short loss; otherwise hold the car stopped."""
    lk = config.lane_keeping
    follow = py_trees.composites.Sequence("Lane in view", memory=False, children=[
        LaneVisible(clock, lk.stale_after_s), FollowLane(robot, clock, lk)])
    brake = py_trees.composites.Sequence("Lane just lost", memory=False, children=[
        LaneSeenWithin(clock, lk.lost_timeout_s), BrakeToStop(robot, clock, lk)])
    return py_trees.composites.Selector("Lane keeping", memory=False, children=[
        follow, brake, StopChassis(robot, "Hold stopped")])


def build(robot: Robot, config: Config, clock: Clock) -> py_trees.behaviour.Behaviour:
    return create_lane_keeping_subtree(robot, config, clock)
