"""Parking behaviours and tree on a mocked blackboard (TreeHarness), with odometry from a kinematic model."""

from __future__ import annotations

import math

import py_trees
import pytest

from roverbt.actions.parking import keys as parking_keys
from roverbt.actions.parking.manoeuvre import create_planned_manoeuvre_subtree
from roverbt.actions.parking.slot import LocateParkSign
from roverbt.common import keys
from roverbt.common.geometry import compose, relative
from roverbt.common.stamped import Stamped
from roverbt.hardware.sim.kinematics import Vehicle
from roverbt.modes import ModeSpec
from roverbt.perception.park_sign import SignSighting
from roverbt.planning.parking_scenes import default_scene
from roverbt.planning.plan_service import PlanRequest, PlanService
from roverbt.testing import TreeHarness
from roverbt.trees.parking.tree import shared_planner

STOP = (0.0, 0.0, 0.0)


def _executor_mode(slot: str = "perpendicular") -> ModeSpec:
    def build(ctx):
        service = ctx.services.get("plans", lambda: PlanService(shared_planner(ctx.robot.kind, slot, 1.0)))
        return create_planned_manoeuvre_subtree(ctx.robot, ctx.clock, ctx.config.parking, service,
                                                default_scene(slot), wait_s=10.0)
    return ModeSpec("execute-parking", "test", build)


def _read(key: keys.Key):
    client = py_trees.blackboard.Client(name="test-reader")
    client.register_key(key=key.path, access=py_trees.common.Access.READ)
    return client.get(key.path) if client.exists(key.path) else None


def test_locates_the_sign_from_several_sightings():
    mode = ModeSpec("locate", "test", lambda ctx: LocateParkSign(ctx.config.parking))
    h = TreeHarness(mode)
    odom = [0.0]

    def post(h: TreeHarness) -> None:
        odom[0] += 0.01
        # The car moves 1 cm a tick along x; the sign stands at (1.0, 0.4) in the odom frame.
        h.set(keys.ODOMETRY, (odom[0], 0.0, 0.0))
        h.set(keys.PARK_SIGN, SignSighting(1.0 - odom[0], 0.4, (0, 0, 1, 1)))

    status = h.tick(n=5, before=post)
    assert status == py_trees.common.Status.RUNNING
    status = h.tick(n=1, before=post)
    assert status == py_trees.common.Status.SUCCESS
    foot = _read(parking_keys.PARKING_SIGN).value
    assert foot == pytest.approx((1.0, 0.4), abs=1e-9)


def test_unplannable_request_fails_with_the_car_stopped():
    h = TreeHarness(_executor_mode())
    # The slot is placed so that the car stands inside the parked car beside it.
    scene = default_scene("perpendicular")
    inside = scene.obstacles[0]
    slot_in_odom = relative((inside.cx, inside.cy, 0.0), (0.0, 0.0, 0.0))
    h.set(parking_keys.PARKING_SLOT, slot_in_odom)
    h.set(keys.ODOMETRY, (0.0, 0.0, 0.0))
    h.tick(n=2)
    assert h.status == py_trees.common.Status.FAILURE
    assert h.last_command == STOP and all(c == STOP for c in h.commands)
    assert _read(parking_keys.PARKING_RESULT).value.startswith("failed: bad_request")


@pytest.mark.parametrize("chassis", ["mecanum", "ackermann"])
def test_plans_and_parks_on_odometry(chassis):
    h = TreeHarness(_executor_mode(), chassis=chassis)
    scene = default_scene("perpendicular")
    slot = (2.0, -1.0, 0.3)  # the slot somewhere in the odom frame
    start = compose(slot, scene.start)
    car = Vehicle(chassis, *start)
    h.set(parking_keys.PARKING_SLOT, slot)
    dt = 1 / 30

    def move(h: TreeHarness) -> None:
        if h.last_command is not None:
            car.step(h.last_command, dt)
        h.set(keys.ODOMETRY, car.pose)

    for _ in range(900):
        h.tick(dt=dt, before=move)
        if h.status != py_trees.common.Status.RUNNING:
            break
    assert h.status == py_trees.common.Status.SUCCESS
    assert _read(parking_keys.PARKING_RESULT).value == "parked"
    assert h.last_command == STOP
    err = relative(compose(slot, scene.goal), car.pose)
    assert math.hypot(err[0], err[1]) < 0.02 and abs(math.degrees(err[2])) < 2.0


def test_interrupting_the_manoeuvre_stops_the_car():
    h = TreeHarness(_executor_mode())
    scene = default_scene("perpendicular")
    car = Vehicle("mecanum", *scene.start)
    h.set(parking_keys.PARKING_SLOT, (0.0, 0.0, 0.0))
    dt = 1 / 30

    def move(h: TreeHarness) -> None:
        if h.last_command is not None:
            car.step(h.last_command, dt)
        h.set(keys.ODOMETRY, car.pose)

    h.tick(n=30, dt=dt, before=move)
    assert h.status == py_trees.common.Status.RUNNING and h.last_command != STOP
    h.shutdown()
    assert h.last_command == STOP


def test_parking_tree_holds_stopped_once_finished():
    h = TreeHarness("parking")
    h.set(parking_keys.PARKING_RESULT, Stamped("parked", 0.0))
    h.tick(n=3)
    assert h.tip == "Hold stopped" and h.last_command == STOP


def test_parking_tree_searches_along_the_lane():
    from roverbt.testing import lane_estimate

    h = TreeHarness("parking", parking={"search_speed_m_s": 0.12})
    h.tick(n=3, before=lambda h: (h.set(keys.LANE, lane_estimate(seen_at=h.now)),
                                  h.set(keys.ODOMETRY, (0.0, 0.0, 0.0))))
    assert h.last_command[0] == pytest.approx(0.12)
    assert "Locate park sign" in [b.name for b in h.root.iterate() if b.status == py_trees.common.Status.RUNNING]


def test_the_slot_prior_and_its_obstacles_come_from_the_course_map(tmp_path):
    """One course map: moving a slot in it moves where the controller looks for it and what the planner avoids."""
    from roverbt.common.course import default_course_path, load_course

    course = load_course()
    prior = course.slot_prior("parallel")
    assert prior.from_sign == pytest.approx((1.15, -0.66)) and prior.lane_offset == pytest.approx(0.36)
    text = default_course_path().read_text().replace("parallel: {s: 5.75, lateral: -0.54, length: 0.90",
                                                     "parallel: {s: 5.95, lateral: -0.54, length: 1.10")
    moved = tmp_path / "course.yaml"
    moved.write_text(text)
    other = load_course(moved)
    assert other.slot_prior("parallel").from_sign == pytest.approx((1.35, -0.66))
    ahead = max(o.cx for o in default_scene("parallel", other).obstacles)
    assert ahead == pytest.approx(max(o.cx for o in default_scene("parallel", course).obstacles) + 0.10)


def test_a_plan_in_flight_is_cancelled_when_the_manoeuvre_is_interrupted():
    """Real time: the tick never waits for the planner; interrupting drops the request, and the next plan is
    solved from scratch (nothing of a dropped solve carries over)."""
    slot = "perpendicular"
    service = PlanService(shared_planner("mecanum", slot, 1.0))
    scene = default_scene(slot)

    def build(ctx):
        return create_planned_manoeuvre_subtree(ctx.robot, ctx.clock, ctx.config.parking, service, scene, None)

    h = TreeHarness(ModeSpec("plan-in-real-time", "test", build), lockstep=False)
    h.set(parking_keys.PARKING_SLOT, (0.0, 0.0, 0.0))
    h.set(keys.ODOMETRY, scene.start)
    h.tick()
    assert h.tip == "Plan the manoeuvre" and h.last_command == STOP  # held still while the plan is computed
    generation = service.generation
    h.shutdown()
    assert service.generation == generation + 1 and h.last_command == STOP
    ticket = service.request(PlanRequest(
        scene.start, scene.goal, scene.obstacles, None, tuple(scene.via)))
    assert ticket.wait(10.0) and not ticket.cancelled and not ticket.result().warm
    service.close()


class _OffPlanTracker(py_trees.behaviour.Behaviour):
    def __init__(self) -> None:
        super().__init__("Track the plan")
        self.off_plan = False

    def update(self):
        self.off_plan = True
        return py_trees.common.Status.FAILURE


class _ScriptedPlanner(py_trees.behaviour.Behaviour):
    def __init__(self, outcomes: list[py_trees.common.Status]) -> None:
        super().__init__("Plan the manoeuvre")
        self.outcomes = outcomes

    def update(self):
        return self.outcomes.pop(0)


def test_a_replan_that_fails_to_plan_ends_with_its_own_failure_not_another_replan():
    from roverbt.actions.parking.manoeuvre import ReplanOnDivergence

    ok, failed = py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE
    tracker = _OffPlanTracker()
    planner = _ScriptedPlanner([ok, failed])
    mode = ModeSpec("replan", "test", lambda ctx: ReplanOnDivergence(
        py_trees.composites.Sequence("Plan and track", memory=True, children=[planner, tracker]), tracker,
        ctx.robot, ctx.clock, max_replans=3))
    h = TreeHarness(mode)
    assert h.tick() == py_trees.common.Status.RUNNING  # off the plan: re-plan
    assert h.tick() == py_trees.common.Status.FAILURE  # the re-plan's own failure passes through
    assert h.root.replans == 1 and _read(parking_keys.PARKING_RESULT) is None


def test_the_drive_to_the_manoeuvre_start_gives_up_when_the_car_makes_no_progress():
    from roverbt.actions.parking.slot import ReachManoeuvreStart
    from roverbt.common.course import load_course
    from roverbt.testing import lane_estimate

    prior = load_course(None).slot_prior("parallel")
    mode = ModeSpec("reach", "test", lambda ctx: ReachManoeuvreStart(ctx.config.parking, prior, ctx.clock))
    h = TreeHarness(mode)
    h.set(parking_keys.PARKING_SIGN, (0.5, 0.4))
    # The lane is seen for a second, then lost; the car (held stopped by the lane follower) never moves.
    h.tick(n=30, before=lambda h: (h.set(keys.LANE, lane_estimate(seen_at=h.now)), h.set(keys.ODOMETRY, STOP)))
    assert h.status == py_trees.common.Status.RUNNING
    while h.status == py_trees.common.Status.RUNNING and h.now < 30.0:
        h.tick(before=lambda h: (h.set(keys.LANE, lane_estimate(None, seen_at=1.0)), h.set(keys.ODOMETRY, STOP)))
    assert h.status == py_trees.common.Status.FAILURE
    assert h.now == pytest.approx(h.config.parking.approach_stall_s, abs=0.1)
    assert "no progress" in h.root.feedback_message


def test_parking_follows_the_road_edge_where_a_bay_marking_shows_a_second_line():
    import dataclasses

    from roverbt.testing import lane_estimate

    h = TreeHarness("parking")
    road = lane_estimate(0.18, 0.0, seen_at=0.0)
    marking = lane_estimate(-0.6, 60.0, seen_at=0.0)
    # Each band sees the road's edge (left) and a bay marking (right); the marking is the larger blob.
    bands = zip(road.candidates_m, marking.candidates_m, strict=True)
    both = dataclasses.replace(marking, candidates_m=tuple((r[0], m[0]) for r, m in bands))
    h.tick(n=5, before=lambda h: (h.set(keys.LANE, dataclasses.replace(both, last_seen=h.now)),
                                  h.set(keys.ODOMETRY, STOP)))
    v, _, wz = h.last_command
    assert v > 0 and abs(wz) < 0.1, "the car drives on along the road instead of turning onto the marking"
