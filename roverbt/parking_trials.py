"""Parking trials in the simulator: random start poses before the park sign, scored against ground truth."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import py_trees

from roverbt.common import keys
from roverbt.common.geometry import Rect, compose, relative
from roverbt.config import Config
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import get_mode
from roverbt.planning.parking_scenes import default_scene

TRIAL_LIMIT_S = 90.0
POSITION_TOLERANCE_M = 0.03
HEADING_TOLERANCE_DEG = 3.0


@dataclasses.dataclass
class TrialResult:
    start: tuple[float, float, float]
    result: str
    position_error_m: float
    heading_error_deg: float
    contacts: int
    plan_ms: list[float]
    planned_paths: list[np.ndarray]
    executed_path: np.ndarray

    @property
    def success(self) -> bool:
        return (self.result.startswith("parked") and self.contacts == 0
                and self.position_error_m <= POSITION_TOLERANCE_M and self.heading_error_deg <= HEADING_TOLERANCE_DEG)


def world_obstacles(slot_frame: tuple[float, float, float], obstacles: tuple[Rect, ...]) -> list[Rect]:
    out = []
    for o in obstacles:
        x, y, yaw = compose(slot_frame, (o.cx, o.cy, o.yaw))
        out.append(Rect(x, y, o.half_length, o.half_width, yaw))
    return out


def trial_starts(world, n: int, seed: int) -> list[tuple[float, float, float]]:
    """Start poses around the world's trial start: +-20 cm along the road, +-10 cm across, +-8 deg."""
    rng = np.random.default_rng(seed)
    s0 = float(world.parking.get("trial_start_s", world.start_s))
    starts = []
    for _ in range(n):
        s, lateral = s0 + rng.uniform(-0.2, 0.2), world.lane_centre_offset() + rng.uniform(-0.1, 0.1)
        x, y, yaw = world.track.pose_at(s, lateral)
        starts.append((x, y, yaw + math.radians(rng.uniform(-8.0, 8.0))))
    return starts


def run_trial(config: Config, chassis: str, start: tuple[float, float, float], seed: int, world,
              baseline: str | None = None) -> TrialResult:
    slot = config.parking.slot
    scene = default_scene(slot)
    frame = world.slot_frame(slot)
    runner = LockstepRunner(get_mode("parking"), config, chassis, seed, start=start, world=world,
                            baseline=baseline, wait_for_plan=True)
    runner.car.obstacles = world_obstacles(frame, scene.obstacles)
    reader = py_trees.blackboard.Client(name="trial")
    reader.register_key(key=keys.PARKING_RESULT.path, access=py_trees.common.Access.READ)
    state: dict[str, Any] = {"result": None, "done_at": None}

    def watch(r: LockstepRunner) -> None:
        if state["result"] is None and reader.exists(keys.PARKING_RESULT.path):
            state["result"] = reader.get(keys.PARKING_RESULT.path).value
            state["done_at"] = r.ticks
        if state["done_at"] is not None and r.ticks - state["done_at"] >= 15:
            r.finished = True  # the car has been held still for half a second

    runner.run(StopAfter(duration_s=TRIAL_LIMIT_S), watch)
    executor = next((b for b in runner.session.root.iterate() if b.name == "Execute parking"), None)
    plans = executor.plans if executor is not None else []
    err = relative(compose(frame, scene.goal), runner.car.vehicle.pose)
    return TrialResult(
        start=start, result=state["result"] or "failed: did not finish",
        position_error_m=math.hypot(err[0], err[1]), heading_error_deg=abs(math.degrees(err[2])),
        contacts=runner.car.contacts, plan_ms=[p.solve_ms for p in plans],
        planned_paths=[np.array([compose(frame, p.trajectory.centre_pose(s))[:2] for s in p.trajectory.states])
                       for p in plans],
        executed_path=np.array([p[:2] for p in runner.poses]))


def summarise(results: list[TrialResult]) -> dict[str, Any]:
    pos = np.array([r.position_error_m for r in results])
    head = np.array([r.heading_error_deg for r in results])
    plan_ms = [ms for r in results for ms in r.plan_ms]
    outcomes: dict[str, int] = {}
    for r in results:
        key = "success" if r.success else (r.result if not r.result.startswith("parked") else
                                            "parked outside the tolerance" if r.contacts == 0 else "contact")
        outcomes[key] = outcomes.get(key, 0) + 1
    return {
        "trials": len(results),
        "success_rate": round(sum(r.success for r in results) / len(results), 4),
        "position_error_m_p95": round(float(np.percentile(pos, 95)), 4),
        "position_error_m_median": round(float(np.median(pos)), 4),
        "heading_error_deg_p95": round(float(np.percentile(head, 95)), 3),
        "collisions": int(sum(r.contacts for r in results)),
        "plan_ms_median": round(float(np.median(plan_ms)), 1) if plan_ms else None,
        "outcomes": outcomes,
    }


def run_trials(config: Config, chassis: str, trials: int, seed: int, baseline: str | None = None,
               world=None) -> tuple[dict[str, Any], list[TrialResult], list[TrialResult] | None]:
    """Runs ``trials`` parking trials (and the vendor baseline from the same starts when asked).

    Returns:
        (summary, our trials, baseline trials or None).
    """
    from roverbt.common.course import load_course

    world = world or load_course(config.sim.world)
    starts = trial_starts(world, trials, seed)
    ours = [run_trial(config, chassis, s, seed * 1000 + i, world) for i, s in enumerate(starts)]
    summary = {"mode": "parking", "chassis": chassis, "slot": config.parking.slot, "seed": seed, **summarise(ours)}
    theirs = None
    if baseline == "vendor":
        theirs = [run_trial(config, chassis, s, seed * 1000 + i, world, baseline="vendor")
                  for i, s in enumerate(starts)]
        summary["baseline"] = {"name": "vendor timed manoeuvre", **summarise(theirs)}
    return summary, ours, theirs
