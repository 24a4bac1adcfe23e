"""``lane-keeping``: follow the road's yellow edge line; brake when it is lost, stop when it stays lost."""

from __future__ import annotations

import py_trees

from roverbt.actions.chassis import StopChassis
from roverbt.actions.lane_following import BrakeToStop, FollowLane, LaneKeepingConfig, LineChoice
from roverbt.common.clock import Clock
from roverbt.conditions.lane import LaneSeenWithin, LaneVisible
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext, ModeSpec, RunOption


def create_lane_keeping_subtree(robot: Robot, config: LaneKeepingConfig, clock: Clock,
                                choice: LineChoice | None = None) -> py_trees.behaviour.Behaviour:
    """Follow the lane while it is seen; brake during a short loss; otherwise hold the car stopped.

    Args:
        choice: which line to follow where a band sees several (None: the vendor's, each band's largest blob).
    """
    follow = py_trees.composites.Sequence("Lane in view", memory=False, children=[
        LaneVisible(clock, config.stale_after_s), FollowLane(robot, clock, config, choice=choice)])
    brake = py_trees.composites.Sequence("Lane just lost", memory=False, children=[
        LaneSeenWithin(clock, config.lost_timeout_s), BrakeToStop(robot, clock, config)])
    return py_trees.composites.Selector("Lane keeping", memory=False, children=[
        follow, brake, StopChassis(robot, "Hold stopped")])


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    return create_lane_keeping_subtree(ctx.robot, ctx.config.lane_keeping, ctx.clock)


MODE = ModeSpec(
    name="lane-keeping",
    description="follow the yellow edge line around the road; brake and stop when the line is lost",
    build=build,
    config=LaneKeepingConfig,
    workers=("lane",),
    devices=("chassis", "camera"),
    options=(RunOption("--speed", "cruising speed in m/s, up to the chassis limit (default from the config)",
                       type=float, metavar="M_PER_S", config_field="speed_m_s"),),
)
