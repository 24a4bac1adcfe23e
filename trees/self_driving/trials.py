"""Self-driving trials in the simulator: the whole course from varied starts, lights, signs and lighting.

What ``roverbt run self-driving --trials N`` runs (the mode's trial runner, :func:`run`). A simulator tool: it
scores each drive from the simulator's ground truth (where the stop line, the crosswalk and the branch really
are, what the light really shows); the tree knows none of it.

Each trial draws from its seed: the start (+-20 cm along the road, +-3 cm across, +-5 degrees), the junction's
sign (right 50 %, go 35 %, none 15 %), the light's phase and its red and green times, and the lighting
(brightness 0.8..1.15, pixel noise 0..3, blur 0..0.6 px).

A red-light violation is the front bumper crossing the stop line while the light has been red for at least
``AMBER_S`` (1 s: the course's light turns from green to red with no amber, and a car at the line needs time to see
the change through the debounce and decide); a crossing within that time of the change is an amber crossing,
counted apart (``amber_crossings``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
import py_trees

from roverbt.actions.parking import keys as parking_keys
from roverbt.actions.parking.vendor import vendor_parking_steps
from roverbt.common.chassis_geometry import geometry
from roverbt.common.course import CourseMap, load_course
from roverbt.common.geometry import compose, relative
from roverbt.config import Config
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import TrialReport, TrialRequest, get_mode
from roverbt.planning.parking_scenes import default_scene
from roverbt.trees.parking.trials import (
    HEADING_TOLERANCE_DEG,
    POSITION_TOLERANCE_M,
    script_displacement,
    world_obstacles,
)

TRIAL_LIMIT_S = 240.0
STALL_S = 20.0  # longer than any red phase: a car that stands this long has given up
OFF_ROAD_S = 5.0  # a car with a wheel off the road this long, before any parking, has left the course
JUNCTION_SIGNS = (("right", 0.5), ("go", 0.35), (None, 0.15))
AMBER_S = 1.0  # a crossing within this long of the light turning red is an amber crossing (the course's light has no
# amber phase; this is the time a car at the line, seeing the change late by the debounce, needs to decide and stop)
RED_STOP_RANGE_M = 0.5  # a standstill on red with the bumper at most this far before the line is a red stop
STOP_SETTLE_S = 0.3  # ... once it has lasted this long


@dataclasses.dataclass(frozen=True)
class TrialSetup:
    """What one trial varies."""

    start: tuple[float, float, float]
    junction_sign: str | None
    light_script: tuple[tuple[float, str], ...]
    brightness: float
    noise_std: float
    blur_sigma: float


@dataclasses.dataclass
class TrialResult:
    setup: TrialSetup
    result: str
    parked: bool
    took_branch: bool
    red_light_violations: int
    amber_crossings: int
    red_stops_m: list[float]
    crosswalk_speed_max: float
    departures: int
    manoeuvre_departures: int
    collisions: int
    course_time_s: float | None
    watchdog_trips: int
    ticks: int
    wall_s: float

    @property
    def right_turn_missed(self) -> bool:
        return self.setup.junction_sign == "right" and not self.took_branch

    @property
    def wrong_turn(self) -> bool:
        return self.setup.junction_sign != "right" and self.took_branch


def junction_sign_prop(world: CourseMap) -> dict[str, Any]:
    """The sign before the first branch: the one trials vary."""
    if not world.branches:
        raise ValueError(f"course {world.name!r} has no junction")
    at = world.branches[0].from_s
    signs = [p for p in world.props if p["type"] == "sign" and p["kind"] in ("right", "go")]
    if not signs:
        raise ValueError(f"course {world.name!r} has no sign before its junction")
    return min(signs, key=lambda p: (at - p["s"]) % world.track.length)


def trial_setups(world: CourseMap, n: int, seed: int) -> list[TrialSetup]:
    rng = np.random.default_rng(seed)
    red, green = world.light_cycle
    out = []
    for _ in range(n):
        s = world.start_s + rng.uniform(-0.2, 0.2)
        x, y, yaw = world.track.pose_at(s, world.lane_centre_offset(world.start_lane) + rng.uniform(-0.03, 0.03))
        kinds, weights = zip(*JUNCTION_SIGNS, strict=True)
        sign = kinds[int(rng.choice(len(kinds), p=np.array(weights)))]
        red_s, green_s = red * rng.uniform(0.7, 1.3), green * rng.uniform(0.7, 1.3)
        t, state = -rng.uniform(0.0, red_s + green_s), "red"
        script = []
        while t < TRIAL_LIMIT_S:
            script.append((max(0.0, t), state))
            t += red_s if state == "red" else green_s
            state = "green" if state == "red" else "red"
        script = [e for i, e in enumerate(script) if i + 1 == len(script) or script[i + 1][0] > 0.0]
        start = (x, y, yaw + math.radians(rng.uniform(-5.0, 5.0)))
        out.append(TrialSetup(start, sign, tuple(script), float(rng.uniform(0.8, 1.15)), float(rng.uniform(0.0, 3.0)),
                              float(rng.uniform(0.0, 0.6))))
    return out


def world_for(world: CourseMap, sign: str | None) -> CourseMap:
    """The course with its junction's sign made ``sign`` (None: taken away)."""
    junction = junction_sign_prop(world)
    props = [p for p in world.props if p is not junction]
    if sign is not None:
        props.append({**junction, "kind": sign})
    return dataclasses.replace(world, props=props)


class _Referee:
    """Scores one drive from ground truth, one call per tick."""

    def __init__(self, world: CourseMap, half_length: float) -> None:
        crossing = world.props_of("crosswalk")[0]
        prior = world.crosswalk_prior()
        self.track, self.half = world.track, half_length
        self.line_s = crossing["s"] - prior.stop_line_before
        self.zebra = (crossing["s"], crossing["s"] + prior.length)
        self.violations = 0
        self.amber_crossings = 0
        self.red_stops: list[float] = []
        self._red_since: float | None = None
        self.crosswalk_speed = 0.0
        self._front_s: float | None = None
        self._still_since: float | None = None
        self._counted = False

    def _along(self, point: tuple[float, float]) -> float | None:
        """Arc length of a point near the crosswalk measured from the stop line (None: not near it)."""
        (s,), (lat,) = self.track.project(np.array([point]), self.line_s, window=1.5)
        d = (float(s) - self.line_s + self.track.length / 2) % self.track.length - self.track.length / 2
        return d if abs(d) < 1.5 and -0.8 < float(lat) < 0.1 else None

    def update(self, run: LockstepRunner) -> None:
        v = run.car.vehicle
        front = self._along(compose(v.pose, (self.half, 0.0, 0.0))[:2])
        rear = self._along(compose(v.pose, (-self.half, 0.0, 0.0))[:2])
        red = run.car.light_state() == "red"
        now = run.clock.now()
        self._red_since = (now if self._red_since is None else self._red_since) if red else None
        if front is not None and self._front_s is not None and self._front_s < 0.0 <= front and red:
            # Over the line on red: a violation, unless the light changed as the car reached the line (within the
            # time anyone needs to stop: an amber crossing, counted apart).
            if now - self._red_since >= AMBER_S:
                self.violations += 1
            else:
                self.amber_crossings += 1
        self._front_s = front
        if front is not None and rear is not None:
            zebra0, zebra1 = (z - self.line_s for z in self.zebra)
            if front >= zebra0 and rear <= zebra1:
                self.crosswalk_speed = max(self.crosswalk_speed, v.speed)
        if v.speed > 0.01:
            self._still_since, self._counted = None, False
        elif v.speed < 1e-3 and self._still_since is None:
            self._still_since = now
        # A red stop: the car has stood for a moment near the line (counted once per standstill).
        if (self._still_since is not None and now - self._still_since >= STOP_SETTLE_S and not self._counted and red
                and front is not None and -RED_STOP_RANGE_M <= front <= 0.05):
            self.red_stops.append(-front)
            self._counted = True


def run_trial(config: Config, chassis: str, world: CourseMap, setup: TrialSetup, seed: int,
              baseline: str | None = None) -> TrialResult:
    """One drive of the course from ``setup``; ``baseline="vendor"`` drives the vendor's rules instead."""
    sim = dataclasses.replace(config.sim, brightness=setup.brightness, noise_std=setup.noise_std,
                              blur_sigma=setup.blur_sigma)
    config = config.replace(sim=sim)
    options: dict[str, Any] = {"baseline": baseline}
    if baseline == "vendor":
        from roverbt.trees.self_driving.vendor import vendor_config

        config = vendor_config(config)
        options["vendor_approach_m"] = script_displacement(chassis, vendor_parking_steps(chassis))[0]
    trial_world = world_for(world, setup.junction_sign)
    runner = LockstepRunner(get_mode("self-driving"), config, chassis, seed, start=setup.start, world=trial_world,
                            options=options, stall_s=STALL_S)
    runner.car.script_light(list(setup.light_script))
    slot = config.parking.slot
    scene = default_scene(slot, trial_world)
    frame = trial_world.slot_frame(slot)
    runner.car.obstacles = world_obstacles(frame, scene.obstacles)
    reader = py_trees.blackboard.Client(name="self-driving trial")
    for key in (parking_keys.PARKING_RESULT, parking_keys.PARKING_SLOT):
        reader.register_key(key=key.path, access=py_trees.common.Access.READ)
    referee = _Referee(trial_world, geometry(chassis).length_m / 2)
    state: dict[str, Any] = {"result": None, "done_at": None, "t": None, "departures": None, "off_since": None}

    def watch(r: LockstepRunner) -> None:
        referee.update(r)
        if r.car.metrics.off_road and state["departures"] is None:
            state["off_since"] = r.clock.now() if state["off_since"] is None else state["off_since"]
            if r.clock.now() - state["off_since"] >= OFF_ROAD_S:
                state["result"] = "failed: left the road"
                r.finished = True
                return
        else:
            state["off_since"] = None
        if state["departures"] is None and reader.exists(parking_keys.PARKING_SLOT.path):
            state["departures"] = r.car.metrics.departures  # the manoeuvre starts: its bounds are parking's own
        if state["result"] is None and reader.exists(parking_keys.PARKING_RESULT.path):
            state["result"] = reader.get(parking_keys.PARKING_RESULT.path).value
            state["done_at"], state["t"] = r.ticks, r.clock.now()
        if state["done_at"] is not None and r.ticks - state["done_at"] >= 15:
            r.finished = True

    started = time.perf_counter()
    runner.run(StopAfter(duration_s=TRIAL_LIMIT_S), watch)
    wall = time.perf_counter() - started
    err = relative(compose(frame, scene.goal), runner.car.vehicle.pose)
    result = state["result"] or ("failed: stalled" if runner.stalled else "failed: did not finish in time")
    parked = (result.startswith("parked") and runner.car.contacts == 0 and math.hypot(err[0], err[1])
              <= POSITION_TOLERANCE_M and abs(math.degrees(err[2])) <= HEADING_TOLERANCE_DEG)
    total = runner.car.metrics.departures
    before = total if state["departures"] is None else state["departures"]
    return TrialResult(setup, result, parked, runner.car.metrics.took_branch(trial_world.branches[0].name),
                       referee.violations, referee.amber_crossings, referee.red_stops, referee.crosswalk_speed, before,
                       total - before,
                       runner.car.contacts, state["t"] if result.startswith("parked") else None,
                       runner.watchdog.trips, runner.ticks, wall)


def summarise(results: list[TrialResult]) -> dict[str, Any]:
    stops = [d for r in results for d in r.red_stops_m]
    times = [r.course_time_s for r in results if r.course_time_s is not None]
    wall = sum(r.wall_s for r in results)
    outcomes: dict[str, int] = {}
    for r in results:
        key = "parked" if r.parked else ("parked outside the tolerance" if r.result.startswith("parked") else r.result)
        outcomes[key] = outcomes.get(key, 0) + 1
    return {
        "trials": len(results),
        "completed": sum(r.result.startswith("parked") for r in results),
        "parked_rate": round(sum(r.parked for r in results) / len(results), 4),
        "red_light_violations": sum(r.red_light_violations for r in results),
        "amber_crossings": sum(r.amber_crossings for r in results),
        "red_stops": len(stops),
        "stop_distance_m_min": round(min(stops), 4) if stops else None,
        "stop_distance_m_max": round(max(stops), 4) if stops else None,
        "crosswalk_speed_max": round(max(r.crosswalk_speed_max for r in results), 4),
        "right_signs": sum(r.setup.junction_sign == "right" for r in results),
        "right_turns_missed": sum(r.right_turn_missed for r in results),
        "wrong_turns": sum(r.wrong_turn for r in results),
        "departures": sum(r.departures for r in results),
        "manoeuvre_departures": sum(r.manoeuvre_departures for r in results),
        "collisions": sum(r.collisions for r in results),
        "watchdog_trips": sum(r.watchdog_trips for r in results),
        "course_time_s_median": round(float(np.median(times)), 2) if times else None,
        "ticks_per_second": round(sum(r.ticks for r in results) / wall, 1) if wall > 0 else None,
        "outcomes": outcomes,
    }


def run_trials(config: Config, chassis: str, trials: int, seed: int, baseline: str | None = None,
               world: CourseMap | None = None) -> tuple[dict[str, Any], list[TrialResult], list[TrialResult] | None]:
    """Runs ``trials`` drives (and the vendor's rules from the same setups when asked).

    Returns:
        (summary, our trials, baseline trials or None).
    """
    world = world or load_course(config.course.map)
    setups = trial_setups(world, trials, seed)
    ours = [run_trial(config, chassis, world, s, seed * 1000 + i) for i, s in enumerate(setups)]
    summary: dict[str, Any] = {"mode": "self-driving", "chassis": chassis, "seed": seed,
                               "cruise_speed_m_s": config.self_driving.cruise_speed_m_s, **summarise(ours)}
    theirs = None
    if baseline == "vendor":
        theirs = [run_trial(config, chassis, world, s, seed * 1000 + i, "vendor") for i, s in enumerate(setups)]
        summary["vendor"] = {"name": "the vendor's rules", **summarise(theirs)}
    return summary, ours, theirs


def summary_text(summary: dict[str, Any]) -> str:
    if "vendor" not in summary:
        return "\n".join(f"{k:<24} {v}" for k, v in summary.items())
    vendor = summary["vendor"]
    lines = [f"{'':<24} {'roverbt':<28} vendor rules"]
    for key, value in summary.items():
        if key != "vendor":
            lines.append(f"{key:<24} {str(value):<28} {vendor.get(key, '')}")
    return "\n".join(lines)


def run(request: TrialRequest) -> TrialReport:
    """The self-driving mode's trial runner: ``--trials N`` drives of the course, ``--baseline vendor``."""
    world = load_course(request.config.course.map)
    summary, _, _ = run_trials(request.config, request.chassis, request.trials, request.seed,
                               request.options.get("baseline"), world)
    return TrialReport(summary, summary_text(summary))
