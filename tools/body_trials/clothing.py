"""Clothing-colour control trials: ``roverbt run clothing-control --trials N`` plays N scenarios with two people
in different clothes.

Each scenario (people, colours, places and the light drawn from the seed): the controller stands alone in front of
the car, puts their hands on their hips for 1.5 s (the colour is locked), lowers them and raises two limbs; then
the controller steps out of view and the other person steps in and raises two limbs (which must be ignored); the
light changes (0.65 to 0.8 or 1.25 to 1.45 times as bright);
the other person steps out and the controller back in and raises two more limbs. Raises are scripted as in the
posture-control trials (:mod:`roverbt.tools.body_trials.postures`), and the person in front steps to stand in
front of the car again after each move. The two are never in view together: the pose model follows one person,
and once it has found one it keeps to them, so with both in view the controller's raises may go unseen (the car
then ignores them, which is safe, but it is not what these trials measure).

Scores: ``gestures``, ``correct``, ``wrong``, ``missed`` for the controller's raises (as posture control's),
``ignored_person_commands`` (the other person's raises that moved nothing) out of ``other_person_gestures``,
``other_person_moves``, ``calibrated`` (scenarios whose colour was locked), ``swapped_frames`` (frames in which the
pose model took the person's left for their right, from the simulator's ground truth).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import py_trees

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import ClothingControlConfig
from roverbt.actions.body.posture import limb_move
from roverbt.common import keys
from roverbt.config import Config
from roverbt.lockstep import LockstepRunner
from roverbt.modes import TrialReport, TrialRequest
from roverbt.perception.body.posture import LIMBS
from roverbt.tools.body_trials.postures import (
    DOWN_S,
    HOLD_S,
    SETTLE_S,
    STEP_S,
    UP_S,
    Raise,
    expected_pose,
    fired_moves,
    raised_pose,
    score_raises,
    spot_in_front,
)
from roverbt.tools.body_trials.scenarios import CAMERA_SETTLE_S, people_world, play, start_pose

SHIRTS = {"red": (196, 48, 40), "blue": (40, 70, 180), "green": (50, 140, 60), "yellow": (230, 200, 60),
          "purple": (110, 50, 140), "orange": (230, 120, 30)}
AKIMBO_S = 1.5
OUT_OF_VIEW_M = 2.5  # this far to a side at 2 m, a person is out of the camera's view


@dataclass(frozen=True)
class ClothingScenario:
    controller: dict[str, Any]
    other: dict[str, Any]
    raises: tuple[Raise, ...]  # the controller's
    other_raises: tuple[Raise, ...]
    light: tuple[float, float]  # (when, brightness)
    duration_s: float


class _Script:
    """A person's path and poses, built in time order."""

    def __init__(self, look: dict[str, Any], where: list[float]) -> None:
        self.look = look
        self.path: list[list[float]] = [[0.0, *where]]
        self.poses: list[list[Any]] = [[0.0, "standing", 0.0]]

    def go(self, t0: float, t1: float, where: list[float]) -> None:
        self.path += [[t0, *self.path[-1][1:]], [t1, *where]]

    def data(self) -> dict[str, Any]:
        return {**self.look, "path": self.path, "poses": self.poses}


def _raises(rng: np.random.Generator, person: _Script, count: int, t: float, car: tuple[float, float, float],
            into: list[Raise], chassis: str, posture: ClothingControlConfig, obeyed: bool,
            forward: float) -> tuple[float, tuple[float, float, float]]:
    """``count`` raises of distinct limbs by ``person`` from ``t``; when they are ``obeyed`` the person steps to
    stand in front of the car again after each move. Returns the time after them and where the car should be."""
    for limb in [LIMBS[i] for i in rng.permutation(len(LIMBS))][:count]:
        person.poses += [[t, raised_pose(limb, rng), UP_S], [t + UP_S + HOLD_S, "standing", DOWN_S]]
        _, move_s = limb_move(limb, chassis, posture)
        walk_at = t + UP_S + HOLD_S + DOWN_S + max(0.0, move_s - 1.0) + 0.5
        into.append(Raise(limb, t, walk_at + STEP_S + SETTLE_S))
        if obeyed:
            car = expected_pose(car, limb, chassis, posture)
            person.go(walk_at, walk_at + STEP_S, spot_in_front(car, forward, 0.0))
        t = walk_at + STEP_S + SETTLE_S
    return t, car


def scenarios(config: Config, chassis: str, n: int, seed: int) -> list[ClothingScenario]:
    """``n`` scenarios drawn from ``seed`` (see the module's docstring)."""
    rng = np.random.default_rng(seed)
    posture = config.clothing_control
    world = people_world(config)
    out = []
    for _ in range(n):
        names = list(SHIRTS)
        a, b = rng.choice(len(names), size=2, replace=False)
        car = start_pose(world)
        near = config.camera.mount_x_m + float(rng.uniform(2.0, 2.4))  # from the car's centre
        side = 1.0 if rng.random() < 0.5 else -1.0
        me = _Script({"height": float(rng.uniform(1.6, 1.9)), "shirt": list(SHIRTS[names[a]])},
                     spot_in_front(car, near, 0.0))
        them = _Script({"height": float(rng.uniform(1.6, 1.9)), "shirt": list(SHIRTS[names[b]])},
                       spot_in_front(car, near, OUT_OF_VIEW_M * side))
        t = CAMERA_SETTLE_S + float(rng.uniform(0.3, 0.8))
        me.poses += [[t, "hands_on_hips", 0.5], [t + 0.5 + AKIMBO_S, "standing", 0.5]]
        t += 0.5 + AKIMBO_S + 0.5 + 1.0
        mine: list[Raise] = []
        theirs: list[Raise] = []
        t, car = _raises(rng, me, 2, t, car, mine, chassis, posture, True, near)
        # The controller steps out of view; the other person steps in front.
        me.go(t, t + 3.0, spot_in_front(car, near, -OUT_OF_VIEW_M * side))
        them.go(t, t + 3.0, spot_in_front(car, near, 0.0))
        t += 4.0
        t, car = _raises(rng, them, 2, t, car, theirs, chassis, posture, False, near)
        light_at = t
        brightness = float(rng.uniform(0.65, 0.8) if rng.random() < 0.5 else rng.uniform(1.25, 1.45))
        them.go(t, t + 3.0, spot_in_front(car, near, OUT_OF_VIEW_M * side))
        me.go(t, t + 3.0, spot_in_front(car, near, 0.0))
        t += 4.0
        t, car = _raises(rng, me, 2, t, car, mine, chassis, posture, True, near)
        out.append(ClothingScenario(me.data(), them.data(), tuple(mine), tuple(theirs), (light_at, brightness), t))
    return out


@dataclass
class ClothingResult:
    scenario: ClothingScenario
    moves: list[tuple[float, str]]
    calibrated: bool
    swapped_frames: int
    wall_s: float

    def score(self) -> dict[str, int]:
        correct, wrong, missed, used = score_raises(self.scenario.raises, self.moves)
        other_moves = ignored = 0
        for r in self.scenario.other_raises:
            answers = [i for i, (t, _) in enumerate(self.moves) if r.t <= t < r.until]
            used.update(answers)
            other_moves += len(answers)
            ignored += not answers
        wrong += len(self.moves) - len(used)
        return {"gestures": len(self.scenario.raises), "correct": correct, "wrong": wrong, "missed": missed,
                "other_person_gestures": len(self.scenario.other_raises), "ignored_person_commands": ignored,
                "other_person_moves": other_moves}


def _swapped(runner: LockstepRunner, pose: Any) -> bool | None:
    """Whether the pose model swapped the sides of the person nearest to its shoulders (ground truth)."""
    people = runner.car.people_at()
    if pose is None or not people:
        return None
    px = pose.points_px
    best = None
    for person in people:
        truth, _ = person.project(runner.car.camera, runner.car.vehicle.pose, ["left_shoulder", "right_shoulder"])
        straight = math.dist(px[11], truth["left_shoulder"]) + math.dist(px[12], truth["right_shoulder"])
        crossed = math.dist(px[11], truth["right_shoulder"]) + math.dist(px[12], truth["left_shoulder"])
        if best is None or min(straight, crossed) < best[0]:
            best = (min(straight, crossed), crossed < straight)
    return None if best is None else best[1]


def run_scenario(config: Config, chassis: str, scenario: ClothingScenario, seed: int) -> ClothingResult:
    started = time.perf_counter()
    light_at, brightness = scenario.light
    reader = py_trees.blackboard.Client(name="clothing trial: swaps")
    reader.register_key(key=keys.POSE.path, access=py_trees.common.Access.READ)
    swaps = {"frames": 0, "stamp": None}

    def on_tick(r: LockstepRunner) -> None:
        if r.clock.now() >= light_at and r.car.render_options.brightness != brightness:
            r.car.render_options = dataclasses.replace(r.car.render_options, brightness=brightness)
        obs = keys.read(reader, keys.POSE)
        if obs is not None and obs.stamp != swaps["stamp"]:
            swaps["stamp"] = obs.stamp
            swaps["frames"] += bool(_swapped(r, obs.value))

    played = play("clothing-control", config, chassis, [scenario.controller, scenario.other], scenario.duration_s,
                  seed, watch=(body_keys.POSTURE, body_keys.CLOTHING), on_tick=on_tick)
    moves = fired_moves(played.states(body_keys.POSTURE))
    calibrated = any(c is not None and c.calibrations > 0 for _, c in played.states(body_keys.CLOTHING))
    return ClothingResult(scenario, moves, calibrated, int(swaps["frames"]), time.perf_counter() - started)


def summarise(results: list[ClothingResult]) -> dict[str, Any]:
    totals: dict[str, int] = {}
    for r in results:
        for k, v in r.score().items():
            totals[k] = totals.get(k, 0) + v
    return {**totals, "calibrated": f"{sum(r.calibrated for r in results)}/{len(results)}",
            "swapped_frames": sum(r.swapped_frames for r in results),
            "wall_s": round(sum(r.wall_s for r in results), 1)}


def run_trials(config: Config, chassis: str, n: int, seed: int) -> tuple[dict[str, Any], list[ClothingResult]]:
    results = [run_scenario(config, chassis, s, seed * 1000 + i)
               for i, s in enumerate(scenarios(config, chassis, n, seed))]
    return {"mode": "clothing-control", "rule": config.clothing_control.rule, "chassis": chassis, "seed": seed,
            **summarise(results)}, results


def run(request: TrialRequest) -> TrialReport:
    """The clothing-control mode's trial runner: ``--trials N`` scenarios with two people."""
    summary, _ = run_trials(request.config, request.chassis, request.trials, request.seed)
    return TrialReport(summary, "\n".join(f"{k:<24} {v}" for k, v in summary.items()))
