"""The CasADi parking planner and the trajectory-tracking laws (planning building blocks of the parking mode)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roverbt.actions.trajectory_tracking import track
from roverbt.common.geometry import Rect, footprint, overlap, relative
from roverbt.hardware.sim.kinematics import Vehicle
from roverbt.planning.parking_planner import ParkingPlanner, PlanningError, first_contact
from roverbt.planning.parking_scenes import SLOT_KINDS, default_scene, parking_scene

CASES = [(kind, slot) for kind in ("mecanum", "tank", "ackermann") for slot in SLOT_KINDS]
_PLANNERS: dict[tuple, ParkingPlanner] = {}


def planner(kind: str, slot: str = "parallel", n_obstacles: int = 3) -> ParkingPlanner:
    key = (kind, slot, n_obstacles)
    if key not in _PLANNERS:  # building the NLP takes a second or two: share it across tests
        phases = default_scene(slot).phases_for(kind)
        _PLANNERS[key] = ParkingPlanner(kind, n_obstacles, cap_s=1.0, phases=phases)
    return _PLANNERS[key]


@pytest.mark.parametrize("kind, slot", CASES)
def test_plan_reaches_the_slot_without_contact(kind, slot):
    scene = default_scene(slot)
    pl = planner(kind, slot)
    result = pl.plan(scene.start, scene.goal, list(scene.obstacles),
                     via=scene.via_for(kind, scene.start, pl.n), fallback_via=scene.fallback_via_for(kind))
    traj = result.trajectory
    end = relative(scene.goal, traj.centre_pose(traj.states[-1]))
    assert math.hypot(end[0], end[1]) < 1e-3 and abs(end[2]) < 1e-3
    assert np.abs(traj.states[-1, 3:]).max() < 1e-6, "ends at rest"
    assert first_contact(traj, list(scene.obstacles), pl.length, pl.width, step_s=0.02) is None
    lo, hi, _, _ = pl.model.bounds(pl.limits)
    assert (traj.states[:, 3:] <= np.array(hi[3:]) + 1e-6).all()
    assert (traj.states[:, 3:] >= np.array(lo[3:]) - 1e-6).all()


@pytest.mark.parametrize("kind, slot", CASES)
def test_tracked_in_the_simulator_the_car_ends_in_the_slot(kind, slot):
    scene = default_scene(slot)
    rng = np.random.default_rng(4)
    start = (scene.start[0] + rng.uniform(-0.2, 0.2), scene.start[1] + rng.uniform(-0.1, 0.1),
             scene.start[2] + math.radians(rng.uniform(-8, 8)))
    pl = planner(kind, slot)
    traj = pl.plan(start, scene.goal, list(scene.obstacles), via=scene.via_for(kind, start, pl.n),
                   fallback_via=scene.fallback_via_for(kind)).trajectory
    car = Vehicle(kind, *start)  # with actuation lag and acceleration limits
    dt, t = 1 / 30, 0.0
    while t < traj.duration + 2.0:
        car.step(track(traj, t, car.pose), dt)
        t += dt
        body = footprint(car.pose, car.geom.length_m, car.geom.width_m)
        assert not any(overlap(body, o) for o in scene.obstacles), f"contact at t={t:.2f}"
    err = relative(scene.goal, car.pose)
    assert math.hypot(err[0], err[1]) <= 0.03
    assert abs(math.degrees(err[2])) <= 3.0


def test_ackermann_parallel_plan_reverses_in():
    scene = default_scene("parallel")
    pl = planner("ackermann", "parallel")
    traj = pl.plan(scene.start, scene.goal, list(scene.obstacles),
                   via=scene.via_for("ackermann", scene.start, pl.n)).trajectory
    assert traj.reverses
    steer = traj.states[:, 4]
    assert np.abs(steer).max() <= math.radians(37.0)


def test_warm_replan_starts_from_the_previous_solution():
    scene = default_scene("perpendicular")
    pl = planner("mecanum", "perpendicular")
    cold = pl.plan(scene.start, scene.goal, list(scene.obstacles), via=list(scene.via))
    nudged = (scene.start[0] + 0.02, scene.start[1] - 0.01, scene.start[2])
    warm = pl.plan(nudged, scene.goal, list(scene.obstacles), warm_from=cold, via=list(scene.via))
    assert warm.warm and warm.iterations < cold.iterations


def test_start_inside_an_obstacle_is_refused():
    scene = default_scene("parallel")
    inside = (scene.obstacles[0].cx, scene.obstacles[0].cy, 0.0)
    with pytest.raises(PlanningError, match="start pose is inside an obstacle") as info:
        planner("mecanum").plan(inside, scene.goal, list(scene.obstacles))
    assert info.value.reason == "bad_request"


def test_slot_too_small_is_refused():
    small = parking_scene("parallel", 0.30, 0.32, 0.36)  # shorter than the car
    with pytest.raises(PlanningError, match="too small") as info:
        planner("tank").plan(small.start, small.goal, list(small.obstacles))
    assert info.value.reason == "bad_request"


def test_unreachable_slot_fails_within_the_cap():
    # The goal sits in a closed box: no path exists.
    walls = [Rect(0.0, 0.30, 0.40, 0.03), Rect(0.0, -0.30, 0.40, 0.03), Rect(0.37, 0.0, 0.03, 0.30)]
    boxed = walls + [Rect(-0.37, 0.0, 0.03, 0.30)]
    pl = planner("mecanum", "parallel", n_obstacles=4)
    import time

    t0 = time.perf_counter()
    with pytest.raises(PlanningError) as info:
        pl.plan((-1.0, 0.0, 0.0), (0.0, 0.0, 0.0), boxed)
    assert info.value.reason in ("infeasible", "timed_out")
    assert time.perf_counter() - t0 < 3 * pl.cap_s + 1.5, "never an unbounded solve"


def test_wrong_obstacle_count_is_a_bad_request():
    with pytest.raises(PlanningError, match="expected 3 obstacles"):
        planner("mecanum").plan((0, 0, 0), (1, 0, 0), [])


def test_room_to_the_nearest_obstacle_is_the_largest_clear_margin():
    from roverbt.planning.parking_planner import _room

    rng = np.random.default_rng(7)
    step = 0.0025
    for _ in range(300):
        body = footprint((rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3)), 0.32, 0.2)
        obstacles = [Rect(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(0.02, 0.2),
                          rng.uniform(0.02, 0.2), rng.uniform(-3, 3)) for _ in range(2)]
        room = _room(body, obstacles)
        k = int(round(room / step))
        # Clear at every margin up to the room, and either the cap or an obstacle one step further.
        assert all(not any(overlap(body, o, (j + 1) * step) for o in obstacles) for j in range(k))
        assert k == 40 or any(overlap(body, o, (k + 1) * step) for o in obstacles)


# Manoeuvre starts where the car arrives still turned off the road (slot frame): from these the solver used to settle
# on a U-turn (Ackermann, 15 s) or a spiral (tank, 19 and 29 s) instead of the 9 to 11 s manoeuvre.
@pytest.mark.parametrize("kind, start", [("ackermann", (-1.1914, 0.3532, 0.2205)), ("tank", (-1.1889, 0.3612, 0.1163)),
                                         ("tank", (-1.1893, 0.3437, 0.1615))])
def test_a_parallel_plan_takes_no_detour(kind, start):
    scene = default_scene("parallel")
    pl = planner(kind, "parallel")
    traj = pl.plan(start, scene.goal, list(scene.obstacles), via=scene.via_for(kind, start, pl.n),
                   fallback_via=scene.fallback_via_for(kind, start, pl.n)).trajectory
    assert traj.duration < 12.0
    assert np.degrees(np.abs(traj.states[:, 2])).max() < 60.0
