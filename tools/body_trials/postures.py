"""Posture-control trials: ``roverbt run posture-control --trials N`` plays N scripted raises of a limb.

The raises come in scenarios of four, one per limb in an order drawn from the seed, each by a person drawn from
the seed (height, shirt, 2.0 to 2.6 m in front of the camera, up to 0.3 m to a side). A raise: the limb goes up
(0.4 s), is held for 1.5 s, comes down (0.4 s); the person waits while the car moves, then steps to stand in front
of the car again where the move should have left it (a person controlling a robot keeps in front of it), and
raises the next limb 1 s later.

Scores: ``gestures`` (raises), ``correct`` (a raise answered by the move of its limb, once), ``wrong`` (moves of
another limb, second moves, moves with no raise), ``missed`` (raises no move answered), ``rearm_beeps`` (one is
expected after each move once the limb is down).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import PostureControlConfig
from roverbt.actions.body.posture import PostureWatch, limb_move
from roverbt.common.geometry import compose
from roverbt.config import Config
from roverbt.modes import TrialReport, TrialRequest
from roverbt.perception.body.posture import LIMBS
from roverbt.tools.body_trials.scenarios import CAMERA_SETTLE_S, people_world, play, start_pose

UP_S, HOLD_S, DOWN_S = 0.4, 1.5, 0.4
STEP_S, SETTLE_S = 2.0, 1.0
SHIRTS = ((196, 48, 40), (40, 70, 180), (50, 140, 60), (120, 120, 120), (230, 200, 60), (90, 60, 120))


def raised_pose(limb: str, rng: np.random.Generator) -> dict[str, Any]:
    """The posture of a raised ``limb`` (a preset with joint angles drawn from ``rng``)."""
    side = "l" if limb.startswith("left") else "r"
    if limb.endswith("arm"):
        return {"preset": "standing", f"{side}_shoulder_abd": float(rng.uniform(100, 160)),
                f"{side}_elbow": float(rng.uniform(0, 25)), f"{side}_forearm_rot": 0.0}
    other = "r" if side == "l" else "l"
    return {"preset": "standing", f"{side}_hip_flex": float(rng.uniform(65, 90)),
            f"{side}_knee": float(rng.uniform(70, 95)), f"{side}_hip_abd": float(rng.uniform(5, 20)),
            f"{side}_ankle": 20.0,            f"{other}_shoulder_abd": 30.0, f"{side}_shoulder_abd": 30.0}


@dataclass(frozen=True)
class Raise:
    limb: str
    t: float  # when the limb starts going up
    until: float  # when the next raise starts (or the scenario ends)


@dataclass(frozen=True)
class PostureScenario:
    person: dict[str, Any]
    raises: tuple[Raise, ...]
    duration_s: float


def expected_pose(pose: tuple[float, float, float], limb: str, kind: str,
                  config: PostureControlConfig) -> tuple[float, float, float]:
    """Where the move of ``limb`` should leave a car at ``pose`` (the nominal twist for its time)."""
    (vx, vy, wz), seconds = limb_move(limb, kind, config)
    if abs(wz) < 1e-9:
        return compose(pose, (vx * seconds, vy * seconds, 0.0))
    turn = wz * seconds
    radius = vx / wz
    return compose(pose, (radius * math.sin(turn), radius * (1 - math.cos(turn)), turn))


def spot_in_front(car: tuple[float, float, float], forward: float, side: float) -> list[float]:
    """[x, y, heading] of a person ``forward`` m ahead of the car's centre and ``side`` m to its left, facing it."""
    x, y, yaw = compose(car, (forward, side, 0.0))
    return [x, y, math.degrees(yaw) + 180.0]


def scenarios(config: Config, chassis: str, n: int, seed: int,
              posture: PostureControlConfig | None = None) -> list[PostureScenario]:
    """Scenarios holding ``n`` raises in all (four per scenario; the last may hold fewer)."""
    rng = np.random.default_rng(seed)
    posture = posture or config.posture_control
    world = people_world(config)
    out = []
    left = n
    while left > 0:
        limbs = [LIMBS[i] for i in rng.permutation(len(LIMBS))][:min(4, left)]
        left -= len(limbs)
        ahead, side = float(rng.uniform(2.0, 2.6)), float(rng.uniform(-0.3, 0.3))
        car = start_pose(world)
        forward = config.camera.mount_x_m + ahead


        t = CAMERA_SETTLE_S + float(rng.uniform(0.3, 1.0))
        path = [[0.0, *spot_in_front(car, forward, side)]]
        poses: list[list[Any]] = [[0.0, "standing", 0.0]]
        raises: list[tuple[str, float]] = []
        for limb in limbs:
            raises.append((limb, t))
            poses += [[t, raised_pose(limb, rng), UP_S], [t + UP_S + HOLD_S, "standing", DOWN_S]]
            _, move_s = limb_move(limb, chassis, posture)
            walk_at = t + UP_S + HOLD_S + DOWN_S + max(0.0, move_s - 1.0) + 0.5
            car = expected_pose(car, limb, chassis, posture)
            path += [[walk_at, *path[-1][1:]], [walk_at + STEP_S, *spot_in_front(car, forward, side)]]
            t = walk_at + STEP_S + SETTLE_S
        look = {"height": float(rng.uniform(1.55, 1.9)), "shirt": list(SHIRTS[int(rng.integers(len(SHIRTS)))])}
        ends = [r[1] for r in raises[1:]] + [t]
        script = tuple(Raise(limb, at, end) for (limb, at), end in zip(raises, ends, strict=True))
        out.append(PostureScenario({**look, "path": path, "poses": poses}, script, t))
    return out


def score_raises(raises: tuple[Raise, ...], moves: list[tuple[float, str]]) -> tuple[int, int, int, set[int]]:
    """Matches ``moves`` ((when fired, limb)) to the ``raises`` they answer (fired in a raise's window).

    Returns:
        (correct: raises answered by a move of their limb, wrong: further or other moves in their windows,
        missed: raises no move of their limb answered, the indices of the moves in some raise's window).
    """
    correct = wrong = missed = 0
    used: set[int] = set()
    for r in raises:
        answers = [i for i, (t, _) in enumerate(moves) if r.t <= t < r.until]
        used.update(answers)
        right = [i for i in answers if moves[i][1] == r.limb]
        correct += bool(right)
        missed += not right
        wrong += len(answers) - min(1, len(right))
    return correct, wrong, missed, used


def fired_moves(states: list[tuple[float, PostureWatch | None]]) -> list[tuple[float, str]]:
    """(when, limb) of each move fired, from the ``/body/posture`` states recorded per tick."""
    moves, last = [], 0
    for t, watch in states:
        if watch is not None and watch.moves > last:
            moves.append((t, watch.limb))
            last = watch.moves
    return moves


@dataclass
class PostureResult:
    scenario: PostureScenario
    moves: list[tuple[float, str]]  # (when it fired, limb)
    rearm_beeps: int
    wall_s: float

    def score(self) -> dict[str, int]:
        correct, wrong, missed, used = score_raises(self.scenario.raises, self.moves)
        wrong += len(self.moves) - len(used)
        return {"gestures": len(self.scenario.raises), "correct": correct, "wrong": wrong, "missed": missed}


def run_scenario(config: Config, chassis: str, scenario: PostureScenario, seed: int,
                 mode: str = "posture-control") -> PostureResult:
    started = time.perf_counter()
    played = play(mode, config, chassis, [scenario.person], scenario.duration_s, seed, watch=(body_keys.POSTURE,))
    moves = fired_moves(played.states(body_keys.POSTURE))
    section = getattr(played.runner.config, mode.replace("-", "_"))
    beeps = [b for b in played.beeps
             if b.frequency_hz == section.rearm_hz and abs(b.duration_s - section.rearm_s) < 1e-6]
    return PostureResult(scenario, moves, len(beeps), time.perf_counter() - started)


def summarise(results: list[PostureResult]) -> dict[str, Any]:
    totals = {"gestures": 0, "correct": 0, "wrong": 0, "missed": 0}
    for r in results:
        for k, v in r.score().items():
            totals[k] += v
    moves = sum(len(r.moves) for r in results)
    return {**totals, "moves": moves, "rearm_beeps": sum(r.rearm_beeps for r in results),
            "wall_s": round(sum(r.wall_s for r in results), 1)}


def run_trials(config: Config, chassis: str, n: int, seed: int) -> tuple[dict[str, Any], list[PostureResult]]:
    results = [run_scenario(config, chassis, s, seed * 1000 + i)
               for i, s in enumerate(scenarios(config, chassis, n, seed))]
    return {"mode": "posture-control", "rule": config.posture_control.rule, "chassis": chassis, "seed": seed,
            **summarise(results)}, results


def run(request: TrialRequest) -> TrialReport:
    """The posture-control mode's trial runner: ``--trials N`` scripted raises."""
    summary, _ = run_trials(request.config, request.chassis, request.trials, request.seed)
    return TrialReport(summary, "\n".join(f"{k:<14} {v}" for k, v in summary.items()))
