"""The parking tree: follow the lane, locate the slot from the park sign, drive to the start, plan and park.

``create_parking_subtree`` is what a mode that parks embeds (the self-driving course will); the ``parking``
mode is that subtree under a selector that holds the car stopped once it has finished, parked or failed. With
``baseline="vendor"`` the planned manoeuvre is replaced by the vendor course's timed script.
"""

from __future__ import annotations

import dataclasses
import functools

import py_trees
from py_trees.common import ParallelPolicy

from roverbt.actions.chassis import StopChassis
from roverbt.actions.lane_following import LaneKeepingConfig, LineChoice
from roverbt.actions.parking.config import ParkingConfig
from roverbt.actions.parking.manoeuvre import RecordParkingResult, create_planned_manoeuvre_subtree
from roverbt.actions.parking.slot import LocateParkSign, ReachManoeuvreStart, SettleStopped
from roverbt.actions.parking.vendor import TimedManoeuvre, vendor_parking_steps
from roverbt.common.clock import Clock
from roverbt.common.course import load_course
from roverbt.conditions.parking import ParkingFinished
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext, ModeOptionError
from roverbt.planning.parking_planner import ParkingPlanner
from roverbt.planning.parking_scenes import planner_for, scene_for
from roverbt.planning.plan_service import PlanService
from roverbt.trees.lane_keeping import create_lane_keeping_subtree


@functools.cache
def shared_planner(chassis: str, slot: str, cap_s: float, course_map: str | None = None) -> ParkingPlanner:
    """One planner per chassis, slot and course for the whole process (building the NLP takes a second)."""
    return planner_for(chassis, scene_for(load_course(course_map).slot_prior(slot)), cap_s)


def _while_following_lane(name: str, robot: Robot, lane: LaneKeepingConfig, clock: Clock, choice: LineChoice,
                          task: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    """Runs ``task`` while the car follows the lane; done when ``task`` is."""
    return py_trees.composites.Parallel(name, policy=ParallelPolicy.SuccessOnSelected([task]), children=[
        create_lane_keeping_subtree(robot, lane, clock, choice), task])


def create_parking_subtree(ctx: BuildContext, baseline: str | None = None,
                           vendor_approach_m: float | None = None) -> py_trees.behaviour.Behaviour:
    """Find the slot, reach the manoeuvre start, stop, park (planned, or the vendor's timed script).

    Args:
        ctx: the build context; its ``parking`` and ``lane_keeping`` sections and the course map are read.
        baseline: ``"vendor"`` for the vendor's timed script instead of the planned manoeuvre.
        vendor_approach_m: where the vendor's script starts, before the slot's centre (its trigger is a pixel
            threshold tuned on the vendor's mat; trials place it where the script lands abreast of the slot).
    """
    robot, clock, pc = ctx.robot, ctx.clock, ctx.config.parking
    course = load_course(ctx.config.course.map)
    prior = course.slot_prior(pc.slot)
    slow = dataclasses.replace(ctx.config.lane_keeping, speed_m_s=pc.search_speed_m_s)
    if baseline == "vendor":
        if vendor_approach_m is None:
            raise ModeOptionError("the vendor baseline needs vendor_approach_m, where its script starts (the trial "
                                  "runner places it from the script's displacement)")
        manoeuvre: py_trees.behaviour.Behaviour = py_trees.composites.Sequence("Vendor manoeuvre", memory=True,
                                                                               children=[
            TimedManoeuvre(robot, clock, vendor_parking_steps(robot.kind), "Timed script"),
            RecordParkingResult(clock, "parked (timed script)")])
        approach = vendor_approach_m
    else:
        scene = scene_for(prior)
        # The planner is built with the tree (about a second), never in a tick.
        service = ctx.services.get(f"plans/{robot.kind}/{pc.slot}", lambda: PlanService(
            shared_planner(robot.kind, pc.slot, pc.plan_cap_s, ctx.config.course.map)))
        manoeuvre = create_planned_manoeuvre_subtree(robot, clock, pc, service, scene,
                                                     pc.plan_wait_s if ctx.lockstep else None)
        approach = None
    # The road's own edge line, where the bay's markings or a branch show a second line beside it.
    choice = LineChoice("left")
    return py_trees.composites.Sequence("Park", memory=True, children=[
        _while_following_lane("Find the park sign", robot, slow, clock, choice, LocateParkSign(pc)),
        _while_following_lane("Drive to the manoeuvre start", robot, slow, clock, choice,
                              ReachManoeuvreStart(pc, prior, clock, approach, choice)),
        SettleStopped(robot, clock),
        manoeuvre,
    ])


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    finished = py_trees.composites.Sequence("Done", memory=False, children=[
        ParkingFinished(), StopChassis(ctx.robot, "Hold stopped")])
    return py_trees.composites.Selector("Parking", memory=False, children=[
        finished, create_parking_subtree(ctx, ctx.options.get("baseline"), ctx.options.get("vendor_approach_m")),
        StopChassis(ctx.robot, "Hold stopped after a failure")])


__all__ = ["ParkingConfig", "build", "create_parking_subtree", "shared_planner"]
