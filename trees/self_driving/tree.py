"""The self-driving course's tree: read the road, then decide by priority, safety first.

``Read the road`` turns this tick's perception and odometry into what the decisions need (the light's
debounced state, the crosswalk and stop line ahead, confirmed signs); ``Decide`` is a priority selector:
perception gone stale -> brake; red light and the stop line within reach -> stop before the line and hold;
park sign near -> the parking subtree; crosswalk zone -> slow; confirmed right sign -> take the right branch;
otherwise follow the lane at cruise speed.
"""

from __future__ import annotations

import dataclasses

import py_trees

from roverbt.actions.chassis import RampToStop, StopChassis
from roverbt.actions.driving.config import SelfDrivingConfig
from roverbt.actions.driving.crosswalk import StopBeforeLine, TrackCrosswalk
from roverbt.actions.driving.decision import Announce
from roverbt.actions.driving.junction import TakeRightBranch
from roverbt.actions.driving.light import DebounceLight
from roverbt.actions.driving.signs import WatchParkSign, WatchRightSign
from roverbt.actions.lane_following import BrakeToStop, FollowLane, LineChoice
from roverbt.actions.parking.manoeuvre import RecordParkingResult
from roverbt.common import keys
from roverbt.common.chassis_geometry import geometry
from roverbt.common.course import load_course
from roverbt.conditions.driving import (
    InCrosswalkZone,
    LightIs,
    ParkSignNear,
    PerceptionStale,
    RightTurnConfirmed,
    StopLineWithinReach,
)
from roverbt.conditions.lane import LaneSeenWithin, LaneVisible
from roverbt.conditions.parking import ParkingFinished
from roverbt.modes import BuildContext
from roverbt.trees.parking.tree import create_parking_subtree


def _branch(name: str, *children: py_trees.behaviour.Behaviour) -> py_trees.composites.Sequence:
    return py_trees.composites.Sequence(name, memory=False, children=list(children))


def create_road_reading_subtree(ctx: BuildContext, config: SelfDrivingConfig) -> py_trees.behaviour.Behaviour:
    """The behaviours that turn perception and odometry into the decisions' inputs; all succeed every tick."""
    course = load_course(ctx.config.course.map)
    half = geometry(ctx.robot.kind).length_m / 2
    return py_trees.composites.Sequence("Read the road", memory=False, children=[
        DebounceLight(ctx.clock, config.light_window, config.light_votes, config.light_memory_s),
        TrackCrosswalk(config, course.crosswalk_prior(), half, ctx.config.camera.height),
        WatchRightSign(config.sign_window, config.sign_votes, config.right_sign_trigger_m),
        WatchParkSign(config.sign_window, config.sign_votes, config.park_trigger_m + half),
    ])


def create_self_driving_subtree(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    """The whole course: read the road, then the priority of decisions.

    Args:
        ctx: the build context; the ``self_driving``, ``lane_keeping`` and ``parking`` sections and the course
            map are read.
    """
    robot, clock, config = ctx.robot, ctx.clock, ctx.config.self_driving
    lane = ctx.config.lane_keeping
    cruise = dataclasses.replace(lane, speed_m_s=config.cruise_speed_m_s)
    slow = dataclasses.replace(lane, speed_m_s=config.slow_speed_m_s)
    choice = LineChoice()
    decide = py_trees.composites.Selector("Decide", memory=False, children=[
        _branch("Course done", ParkingFinished(), Announce(clock, "parked: hold"), StopChassis(robot, "Hold stopped")),
        _branch("Perception stale", PerceptionStale(clock, (keys.LANE, keys.OBJECTS), config.stale_after_s),
                Announce(clock, "perception stale: brake"), RampToStop(robot, clock)),
        _branch("Red light ahead", LightIs("red"), StopLineWithinReach(config.stop_reach_m),
                Announce(clock, "red light: stop before the line"),
                StopBeforeLine(robot, clock, slow, config, choice)),
        _branch("Park", ParkSignNear(), Announce(clock, "park sign: park"), py_trees.composites.Selector(
            "Park or hold", memory=False, children=[
                create_parking_subtree(ctx),
                _branch("Parking failed", RecordParkingResult(clock, "failed: the parking subtree gave up"),
                        StopChassis(robot, "Hold stopped after a failure"))])),
        _branch("Crosswalk zone", InCrosswalkZone(config.crosswalk_slow_before_m, config.crosswalk_clear_after_m),
                Announce(clock, "crosswalk: slow"), FollowLane(robot, clock, slow, "Follow lane slowly", choice)),
        _branch("Right turn", RightTurnConfirmed(), Announce(clock, "right sign: take the right branch"),
                TakeRightBranch(robot, clock, cruise, config, choice)),
        _branch("Cruise", LaneVisible(clock, lane.stale_after_s), Announce(clock, "follow the lane"),
                FollowLane(robot, clock, cruise, "Follow lane", choice)),
        _branch("Lane just lost", LaneSeenWithin(clock, lane.lost_timeout_s), Announce(clock, "lane lost: brake"),
                BrakeToStop(robot, clock, lane)),
        _branch("Nothing to follow", Announce(clock, "no lane: hold stopped"), StopChassis(robot, "Hold stopped")),
    ])
    return py_trees.composites.Sequence("Self-driving", memory=False, children=[
        create_road_reading_subtree(ctx, config), decide])
