"""Parking trials in the simulator: random start poses before the park sign, scored against ground truth.

What ``roverbt run parking --trials N`` runs (the mode's trial runner, :func:`run`). A simulator tool: it
reads what the tree published on the blackboard and the simulator's true pose; the tree knows nothing of it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import py_trees

from roverbt.actions.parking import keys as parking_keys
from roverbt.actions.parking.vendor import Steps, vendor_parking_steps
from roverbt.common.course import CourseMap, load_course
from roverbt.common.geometry import Pose, Rect, compose, relative
from roverbt.config import Config
from roverbt.hardware.sim.kinematics import Vehicle
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import TrialReport, TrialRequest, get_mode
from roverbt.planning.parking_planner import PlanResult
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


def script_displacement(chassis: str, steps: Steps) -> Pose:
    """Where a timed script takes an ideal car of ``chassis`` from (0, 0, 0): (x forward, y left, yaw)."""
    car, dt = Vehicle(chassis), 0.01
    for duration, command in steps:
        for _ in range(int(round(duration / dt))):
            car.step(command, dt)
    for _ in range(100):
        car.step((0.0, 0.0, 0.0), dt)
    return car.pose


def run_trial(config: Config, chassis: str, start: tuple[float, float, float], seed: int, world: CourseMap,
              baseline: str | None = None, keep_paths: bool = False) -> TrialResult:
    """One trial from ``start``; ``keep_paths`` keeps the planned and driven paths (for a plot)."""
    slot = config.parking.slot
    scene = default_scene(slot, world)
    frame = world.slot_frame(slot)
    options: dict[str, Any] = {"baseline": baseline}
    if baseline == "vendor":
        # The vendor's trigger is a pixel threshold tuned on its mat; here it is placed so that the script
        # lands abreast of the slot from the nominal approach (the fairest reading of "the same starts").
        options["vendor_approach_m"] = script_displacement(chassis, vendor_parking_steps(chassis))[0]
    runner = LockstepRunner(get_mode("parking"), config, chassis, seed, start=start, world=world, options=options)
    runner.car.obstacles = world_obstacles(frame, scene.obstacles)
    reader = py_trees.blackboard.Client(name="trial")
    for key in (parking_keys.PARKING_RESULT, parking_keys.PARKING_PLAN):
        reader.register_key(key=key.path, access=py_trees.common.Access.READ)
    state: dict[str, Any] = {"result": None, "done_at": None}
    plans: list[PlanResult] = []
    driven: list[tuple[float, float]] = []

    def watch(r: LockstepRunner) -> None:
        if reader.exists(parking_keys.PARKING_PLAN.path):
            plan = reader.get(parking_keys.PARKING_PLAN.path).value
            if not plans or plans[-1] is not plan:
                plans.append(plan)
        if keep_paths:
            driven.append(r.car.vehicle.pose[:2])
        if state["result"] is None and reader.exists(parking_keys.PARKING_RESULT.path):
            state["result"] = reader.get(parking_keys.PARKING_RESULT.path).value
            state["done_at"] = r.ticks
        if state["done_at"] is not None and r.ticks - state["done_at"] >= 15:
            r.finished = True  # the car has been held still for half a second

    runner.run(StopAfter(duration_s=TRIAL_LIMIT_S), watch)
    err = relative(compose(frame, scene.goal), runner.car.vehicle.pose)
    return TrialResult(
        start=start, result=state["result"] or "failed: did not finish",
        position_error_m=math.hypot(err[0], err[1]), heading_error_deg=abs(math.degrees(err[2])),
        contacts=runner.car.contacts, plan_ms=[p.solve_ms for p in plans],
        planned_paths=[np.array([compose(frame, p.trajectory.centre_pose(s))[:2] for s in p.trajectory.states])
                       for p in plans] if keep_paths else [],
        executed_path=np.array(driven))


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
               world: CourseMap | None = None, keep_paths: bool = False,
               ) -> tuple[dict[str, Any], list[TrialResult], list[TrialResult] | None]:
    """Runs ``trials`` parking trials (and the vendor baseline from the same starts when asked).

    Returns:
        (summary, our trials, baseline trials or None).
    """
    world = world or load_course(config.course.map)
    starts = trial_starts(world, trials, seed)
    ours = [run_trial(config, chassis, s, seed * 1000 + i, world, keep_paths=keep_paths)
            for i, s in enumerate(starts)]
    summary = {"mode": "parking", "chassis": chassis, "slot": config.parking.slot, "seed": seed, **summarise(ours)}
    theirs = None
    if baseline == "vendor":
        theirs = [run_trial(config, chassis, s, seed * 1000 + i, world, baseline="vendor", keep_paths=keep_paths)
                  for i, s in enumerate(starts)]
        summary["baseline"] = {"name": "vendor timed manoeuvre", **summarise(theirs)}
    return summary, ours, theirs


def summary_text(summary: dict[str, Any]) -> str:
    lines = [f"{k:<24} {v}" for k, v in summary.items() if k != "baseline"]
    if "baseline" in summary:
        lines.append("baseline (vendor timed manoeuvre, same starts):")
        lines += [f"  {k:<22} {v}" for k, v in summary["baseline"].items() if k != "name"]
    return "\n".join(lines)


def run(request: TrialRequest) -> TrialReport:
    """The parking mode's trial runner: ``--trials N`` from random starts, ``--baseline vendor``, ``--plot FILE``."""
    from roverbt.trees.parking.plot import check_writable, save_plot

    plot = request.options.get("plot")
    if plot:
        check_writable(plot)  # before the trials run
    world = load_course(request.config.course.map)
    summary, ours, theirs = run_trials(request.config, request.chassis, request.trials, request.seed,
                                       request.options.get("baseline"), world, keep_paths=bool(plot))
    if plot:
        save_plot(plot, world, request.config.parking.slot, request.chassis, ours, theirs)
    return TrialReport(summary, summary_text(summary))
