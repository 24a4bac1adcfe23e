"""``parking``: follow the lane, locate the slot from the park sign, drive to the start, plan and park.

With ``baseline="vendor"`` the planned manoeuvre is replaced by the vendor course's timed script.
"""

from __future__ import annotations

import dataclasses
import functools

import py_trees
from py_trees.common import ParallelPolicy

from roverbt.actions.chassis import StopChassis
from roverbt.actions.parking import (
    ExecuteParking,
    LocateParkSign,
    ReachManoeuvreStart,
    RecordParkingResult,
    SettleStopped,
    TimedManoeuvre,
    script_displacement,
    vendor_parking_steps,
)
from roverbt.common.clock import Clock
from roverbt.conditions.parking import ParkingFinished
from roverbt.config import Config
from roverbt.hardware.robot import Robot
from roverbt.planning.parking_planner import ParkingPlanner
from roverbt.planning.parking_scenes import default_scene, planner_for
from roverbt.trees.lane_keeping import create_lane_keeping_subtree

DESCRIPTION = "find the park sign while following the lane, then plan (CasADi) and park in the slot"


@functools.cache
def shared_planner(chassis: str, slot: str, cap_s: float) -> ParkingPlanner:
    """One planner per chassis and slot type for the whole process (building the NLP takes a second)."""
    return planner_for(chassis, default_scene(slot), cap_s)


def _while_following_lane(name: str, robot: Robot, config: Config, clock: Clock,
                          task: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    """Runs ``task`` while the car follows the lane at search speed; done when ``task`` is."""
    slow = dataclasses.replace(config, lane_keeping=dataclasses.replace(
        config.lane_keeping, speed_m_s=config.parking.search_speed_m_s))
    return py_trees.composites.Parallel(name, policy=ParallelPolicy.SuccessOnSelected([task]), children=[
        create_lane_keeping_subtree(robot, slow, clock), task])


def create_parking_subtree(robot: Robot, config: Config, clock: Clock, baseline: str | None = None,
                           wait_for_plan: bool = False) -> py_trees.behaviour.Behaviour:
    """Find the slot, reach the manoeuvre start, stop, park (planned or the vendor's timed script)."""
    pc = config.parking
    approach = None
    if baseline == "vendor":
        # The vendor's trigger is a pixel threshold tuned on its mat; here it is placed so that the script
        # lands abreast of the slot from the nominal approach (the fairest reading of "the same starts").
        approach = script_displacement(robot.kind, vendor_parking_steps(robot.kind))[0]
        manoeuvre: py_trees.behaviour.Behaviour = py_trees.composites.Sequence("Vendor manoeuvre", memory=True,
                                                                               children=[
            TimedManoeuvre(robot, clock, vendor_parking_steps(robot.kind), "Timed script"),
            RecordParkingResult(clock, "parked (timed script)")])
    else:
        manoeuvre = ExecuteParking(robot, clock, pc, shared_planner(robot.kind, pc.slot, pc.plan_cap_s),
                                   default_scene(pc.slot), wait=wait_for_plan)
    return py_trees.composites.Sequence("Park", memory=True, children=[
        _while_following_lane("Find the park sign", robot, config, clock, LocateParkSign(pc)),
        _while_following_lane("Drive to the manoeuvre start", robot, config, clock,
                              ReachManoeuvreStart(pc, pc.slot, approach)),
        SettleStopped(robot, clock),
        manoeuvre,
    ])


def build(robot: Robot, config: Config, clock: Clock, baseline: str | None = None,
          wait_for_plan: bool = False) -> py_trees.behaviour.Behaviour:
    finished = py_trees.composites.Sequence("Done", memory=False, children=[
        ParkingFinished(), StopChassis(robot, "Hold stopped")])
    return py_trees.composites.Selector("Parking", memory=False, children=[
        finished, create_parking_subtree(robot, config, clock, baseline, wait_for_plan),
        StopChassis(robot, "Hold stopped after a failure")])
