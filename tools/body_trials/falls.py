"""Fall-alarm trials: ``roverbt run fall-alarm --trials N`` plays N scripted falls and N things that are not falls.

Every scenario draws from its seed where the person stands (1.6 to 3.0 m in front of the camera, up to 0.4 m to
either side; a standing person nearer than about 1.6 m is not seen whole by the raised camera), their height and
clothes, and when things happen.

Falls: the person stands, then falls (0.6 to 1.0 s from standing to lying) backwards away from the car, to the
side (lying across the view), or over onto their side, lies for 3 s, and in half of them gets up again (the alarm
should then re-arm with one beep). Not falls: sitting down on a stool, squatting, bending forward, kneeling, a
short person (a child, 1.0 to 1.3 m) standing, and a person walking across the view.

Scores: ``detected`` (falls with an alarm after the fall began), ``false_alarms`` (alarms in the not-falls, and
alarms before a fall began), ``latency_s_median`` (from the moment the person is down to the alarm; negative when
the alarm came before the fall was over), ``beeps`` (re-arm beeps, and how many of the get-ups got one).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from roverbt.actions.body import keys as body_keys
from roverbt.config import Config
from roverbt.modes import TrialReport, TrialRequest
from roverbt.tools.body_trials.scenarios import CAMERA_SETTLE_S, facing_car, people_world, place, play

FALLS = ("backwards", "sideways", "over on the side")
NOT_FALLS = ("sits down", "squats", "bends forward", "kneels", "child standing", "walks across")
LIE_S = 3.0
UP_S = 2.5
SHIRTS = ((196, 48, 40), (40, 70, 180), (50, 140, 60), (120, 120, 120), (230, 200, 60), (90, 60, 120))

_POSTURES: dict[str, Any] = {
    "sits down": "sitting",
    "squats": {"preset": "standing", "l_hip_flex": 115, "r_hip_flex": 115, "l_knee": 130, "r_knee": 130,
               "l_ankle": -25, "r_ankle": -25, "spine_flex": 25, "l_shoulder_flex": 40, "r_shoulder_flex": 40,
               "l_elbow": 30, "r_elbow": 30},
    "bends forward": {"preset": "standing", "spine_flex": 80, "neck_flex": -30, "l_hip_flex": 10, "r_hip_flex": 10,
                      "l_shoulder_flex": 70, "r_shoulder_flex": 70},
    "kneels": {"preset": "standing", "l_hip_flex": 0, "l_knee": 90, "r_hip_flex": 90, "r_knee": 90, "l_ankle": 40,
               "r_ankle": 0},
}


@dataclass(frozen=True)
class FallScenario:
    """One scenario: a fall (``fall`` True) or a thing that is not one, and its script."""

    fall: bool
    kind: str
    person: dict[str, Any]
    event_s: float  # when the fall (or the thing) starts
    down_s: float | None  # when the person is down (falls)
    gets_up: bool
    duration_s: float


def scenarios(config: Config, n: int, seed: int) -> list[FallScenario]:
    """``n`` falls then ``n`` not-falls drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    world = people_world(config)
    out = []
    for i in range(2 * n):
        fall = i < n
        kinds = FALLS if fall else NOT_FALLS
        kind = kinds[int(rng.integers(len(kinds)))]
        ahead, left = float(rng.uniform(1.6, 3.0)), float(rng.uniform(-0.4, 0.4))
        x, y = place(world, config, ahead, left)
        facing = facing_car(world)
        event = CAMERA_SETTLE_S + float(rng.uniform(0.5, 1.5))
        look = {"height": float(rng.uniform(1.55, 1.9)), "shirt": list(SHIRTS[int(rng.integers(len(SHIRTS)))])}
        path = [[0.0, x, y, facing]]
        poses: list[list[Any]] = [[0.0, "standing", 0.0]]
        down = None
        gets_up = False
        duration = event + 4.0
        if fall:
            transition = float(rng.uniform(0.6, 1.0))
            side = 1.0 if rng.random() < 0.5 else -1.0
            if kind == "backwards":
                lying: Any = "lying"
            elif kind == "sideways":
                lying = "lying"  # turning a quarter as it falls: it lies across the view
                path = [[0.0, x, y, facing], [event, x, y, facing], [event + transition, x, y, facing + 90.0 * side]]
            else:
                lying = "lying_side" if side > 0 else {"preset": "lying_side", "root_roll": -90}
            poses.append([event, lying, transition])
            down = event + transition
            gets_up = bool(rng.random() < 0.5)
            duration = down + LIE_S
            if gets_up:
                poses.append([duration, "standing", 1.0])
                duration += 1.0 + UP_S
        elif kind == "child standing":
            look["height"] = float(rng.uniform(1.0, 1.3))
            ahead = float(rng.uniform(1.6, 2.4))
            x, y = place(world, config, ahead, left)
            path = [[0.0, x, y, facing]]
            duration = event + 3.0
        elif kind == "walks across":
            y0, y1 = (-1.0, 1.0) if rng.random() < 0.5 else (1.0, -1.0)
            start, end = place(world, config, ahead, y0), place(world, config, ahead, y1)
            path = [[0.0, *start], [event, *start], [event + 2.0 / float(rng.uniform(0.6, 1.1)), *end]]
            duration = path[-1][0] + 1.0
        else:
            transition = float(rng.uniform(0.6, 1.2))
            poses.append([event, _POSTURES[kind], transition])
            poses.append([event + transition + 2.5, "standing", transition])
            duration = event + 2 * transition + 4.0
        out.append(FallScenario(fall, kind, {**look, "path": path, "poses": poses}, event, down, gets_up,
                                duration))
    return out


@dataclass
class FallResult:
    scenario: FallScenario
    alarms: list[float]  # when each alarm was raised
    rearm_beeps: int
    rocked: bool
    wall_s: float

    @property
    def detected(self) -> bool:
        return self.scenario.fall and any(t >= self.scenario.event_s for t in self.alarms)

    @property
    def false_alarms(self) -> int:
        if not self.scenario.fall:
            return len(self.alarms)
        return sum(t < self.scenario.event_s for t in self.alarms)

    @property
    def latency_s(self) -> float | None:
        s = self.scenario
        after = [t for t in self.alarms if t >= s.event_s]
        return None if not after or s.down_s is None else after[0] - s.down_s


def run_scenario(config: Config, chassis: str, scenario: FallScenario, seed: int) -> FallResult:
    started = time.perf_counter()
    played = play("fall-alarm", config, chassis, [scenario.person], scenario.duration_s, seed, watch=(body_keys.FALL,))
    alarms, last = [], 0
    for t, watch in played.states(body_keys.FALL):
        if watch is not None and watch.alarms > last:
            alarms.append(t)
            last = watch.alarms
    c = played.runner.config.fall_alarm
    rearm = [b for b in played.beeps if b.frequency_hz == c.rearm_hz]
    rocked = any(s.command[0] > 0 for s in played.samples) and any(s.command[0] < 0 for s in played.samples)
    return FallResult(scenario, alarms, len(rearm), rocked, time.perf_counter() - started)


def summarise(results: list[FallResult]) -> dict[str, Any]:
    falls = [r for r in results if r.scenario.fall]
    latencies = [r.latency_s for r in falls if r.latency_s is not None]
    ups = [r for r in falls if r.detected and r.scenario.gets_up]
    by_kind: dict[str, list[int]] = {}
    for r in results:
        hit = r.detected if r.scenario.fall else r.false_alarms > 0
        by_kind.setdefault(r.scenario.kind, [0, 0])
        by_kind[r.scenario.kind][0] += int(hit)
        by_kind[r.scenario.kind][1] += 1
    wall = sum(r.wall_s for r in results)
    return {
        "falls": len(falls),
        "not_falls": len(results) - len(falls),
        "detected": sum(r.detected for r in falls),
        "false_alarms": sum(r.false_alarms for r in results),
        "latency_s_median": round(float(np.median(latencies)), 3) if latencies else None,
        "latency_s_max": round(float(max(latencies)), 3) if latencies else None,
        "beeps": sum(r.rearm_beeps for r in results),
        "get_ups_rearmed": f"{sum(r.rearm_beeps > 0 for r in ups)}/{len(ups)}",
        "alarms_by_kind": {k: f"{v[0]}/{v[1]}" for k, v in by_kind.items()},
        "wall_s": round(wall, 1),
    }


def run_trials(config: Config, chassis: str, n: int, seed: int) -> tuple[dict[str, Any], list[FallResult]]:
    results = [run_scenario(config, chassis, s, seed * 1000 + i) for i, s in enumerate(scenarios(config, n, seed))]
    return {"mode": "fall-alarm", "rule": config.fall_alarm.rule, "chassis": chassis, "seed": seed,
            **summarise(results)}, results


def run(request: TrialRequest) -> TrialReport:
    """The fall-alarm mode's trial runner: ``--trials N`` falls and N not-falls, by the configured rule."""
    summary, _ = run_trials(request.config, request.chassis, request.trials, request.seed)
    return TrialReport(summary, "\n".join(f"{k:<18} {v}" for k, v in summary.items()))
