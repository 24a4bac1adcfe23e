"""Person-following trials: ``roverbt run person-following --trials N`` plays N walks of about 60 s.

Each walk (drawn from the seed; in the car's start frame): the person stands facing the car 1.6 to 2.6 m
(``REGISTER_AT_M``) from its camera until the car beeps (registered; at most ``REGISTER_WAIT_S``; nearer than
about 2 m the car first backs away to see them whole), waits while the car comes to within ``READY_M`` of the
set-point (at most ``AFTER_REGISTER_S``), then walks a chain of legs for 60 s: straight on,
turning (30 to 80 degrees to a side over the leg), stopping (2 to 4 s), and walking back towards the car (0.6 to
1.0 m, then a stop), at 0.25 to 0.4 m/s, facing the way they walk; at the end they step aside and through a door
(out of view at once).

Scores, from the start of the walk: ``distance_error_rms_m`` (the true horizontal distance from the camera to the
person minus the set-point, while the person is in view), ``min_distance_m``, ``lost_s`` (time the tree had lost
the person before they left), ``collisions`` (the car's body within 0.2 m of the person's feet),
``stop_after_leaving_s`` (from the person's step through the door to the car's standstill; the worst walk),
``registration_s`` (from the start to the registration beep; the worst walk; None: a walk never registered).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from roverbt.actions.body import keys as body_keys
from roverbt.common.chassis_geometry import geometry
from roverbt.common.geometry import compose, relative
from roverbt.config import Config
from roverbt.hardware.sim.people import ScriptedPerson
from roverbt.lockstep import LockstepRunner
from roverbt.modes import TrialReport, TrialRequest
from roverbt.tools.body_trials.scenarios import people_world, play, start_pose

CLEARANCE_M = 1.0  # a walker coming towards the car waits while the camera is nearer than this ...
MAX_WAIT_S = 3.0  # ... for at most this long at a time (then walks on, into the car if it has not moved)
WALK_S = 60.0
REGISTER_AT_M = (1.6, 2.6)  # where the person stands to be registered (from the camera)
REGISTER_WAIT_S = 15.0  # the person waits for the registration beep this long at most ...
AFTER_REGISTER_S = 6.0  # ... and then this long at most, while the car comes to the set-point ...
READY_M = 0.15  # ... to within this
PERSON_RADIUS_M = 0.2
STILL_M_S = 0.01
WAIT_LIMIT_S = 60.0  # how much longer than scripted a walk may take with the walker waiting for the car


class CourteousWalker(ScriptedPerson):
    """A scripted walker who, like anyone walking up to a robot, waits instead of walking into it: while its next
    step would bring it nearer than ``CLEARANCE_M`` to the car's camera (and nearer than now), its script's clock
    stands still, for up to ``MAX_WAIT_S`` at a time; it also stands still while ``hold()`` says so (waiting to be
    registered). ``script_t`` is where the script has got to."""

    def __init__(self, script: ScriptedPerson, car: Callable[[], tuple[float, float, float]], camera_x: float,
                 hold: Callable[[float], bool] = lambda t: False) -> None:
        super().__init__(script.path, script.poses, script.person, script.walk)
        self._car, self._camera_x, self._hold = car, camera_x, hold
        self.script_t = 0.0
        self._t: float | None = None
        self._inside = False
        self._waited = 0.0

    def _gap(self, script_t: float) -> float:
        x, y, *_ = super().place(script_t)
        cam = compose(self._car(), (self._camera_x, 0.0, 0.0))
        return math.hypot(x - cam[0], y - cam[1])

    def _advance(self, t: float) -> float:
        if self._t is None or t < self._t:
            self._t, self.script_t = t, 0.0
            return self.script_t
        step = t - self._t
        self._t = t
        if step > 0 and self._hold(t):
            return self.script_t
        if step > 0:
            ahead = self.script_t + step
            blocked = self._gap(ahead) < CLEARANCE_M and self._gap(ahead) < self._gap(self.script_t)
            if blocked and self._waited < MAX_WAIT_S:
                self._waited += step
            else:
                self.script_t = ahead
                self._waited = 0.0 if not blocked else self._waited
        return self.script_t

    def place(self, t: float) -> tuple[float, float, float, float, float]:
        return super().place(t if self._inside else self._advance(t))

    def at(self, t: float):  # noqa: ANN201 - a PosedPerson, as the base class's
        script_t = self._advance(t)
        self._inside = True  # the base class's at() calls place() with the script's time
        try:
            return super().at(script_t)
        finally:
            self._inside = False


@dataclass(frozen=True)
class Walk:
    person: dict[str, Any]
    leave_s: float  # when the person goes through the door
    duration_s: float


def walks(config: Config, n: int, seed: int) -> list[Walk]:
    rng = np.random.default_rng(seed)
    world = people_world(config)
    car = start_pose(world)
    out = []
    for _ in range(n):
        # The walk in the car's start frame: x ahead, y left; the camera is mount_x ahead of the car's centre.
        x, y, heading = config.camera.mount_x_m + float(rng.uniform(*REGISTER_AT_M)), 0.0, 0.0
        path = [[0.0, x, y, 180.0]]
        t = 0.0
        while t < WALK_S:
            kind = rng.choice(["straight", "turn", "stop", "towards"], p=[0.3, 0.35, 0.15, 0.2])
            speed = float(rng.uniform(0.25, 0.4))
            if kind == "stop":
                t += float(rng.uniform(2.0, 4.0))
                path.append([t, x, y])
                continue
            if kind == "towards":
                back = float(rng.uniform(0.6, 1.0))
                heading_back = heading + math.pi
                x, y = x + back * math.cos(heading_back), y + back * math.sin(heading_back)
                t += back / speed
                path.append([t, x, y, math.degrees(heading_back)])
                t += float(rng.uniform(1.5, 3.0))
                path.append([t, x, y, math.degrees(heading_back)])
                continue
            length = float(rng.uniform(1.0, 2.0))
            turn = math.radians(float(rng.uniform(30, 80))) * (1 if rng.random() < 0.5 else -1) if kind == "turn" else 0
            steps = 4 if turn else 1
            for _ in range(steps):
                heading += turn / steps
                x, y = x + length / steps * math.cos(heading), y + length / steps * math.sin(heading)
                t += length / steps / speed
                path.append([t, x, y])
        # Aside and through a door: two steps to the side, then gone.
        side = heading + math.pi / 2 * (1 if rng.random() < 0.5 else -1)
        x, y = x + 0.4 * math.cos(side), y + 0.4 * math.sin(side)
        t += 1.0
        path.append([t, x, y])
        leave = t  # then gone in 0.05 s (through a door 30 m on: out of view or too far to see)
        path.append([leave + 0.05, x + 30.0 * math.cos(side), y + 30.0 * math.sin(side)])
        world_path = []
        for point in path:
            wx, wy, _ = compose(car, (point[1], point[2], 0.0))
            world_path.append([point[0], wx, wy] + ([point[3] + math.degrees(car[2])] if len(point) > 3 else []))
        look = {"height": float(rng.uniform(1.6, 1.9)), "shirt": [int(v) for v in rng.integers(30, 230, size=3)]}
        out.append(Walk({**look, "path": world_path}, leave, leave + 3.05))
    return out


@dataclass
class FollowResult:
    walk: Walk
    errors: list[float]
    min_distance_m: float
    lost_s: float
    collisions: int
    stop_after_leaving_s: float | None
    registered_at_s: float | None
    wall_s: float


def _in_view(runner: LockstepRunner) -> tuple[bool, float | None]:
    """Whether the person is in the camera's view (most of their landmarks in the frame) and their true horizontal
    distance from the camera."""
    people = runner.car.people_at()
    if not people:
        return False, None
    person = people[0]
    camera, pose = runner.car.camera, runner.car.vehicle.pose
    px, depth = person.project(camera, pose)
    inside = [0 <= p[0] < camera.width and 0 <= p[1] < camera.height and depth[k] > 0 for k, p in px.items()]
    feet = (person.joints["left_ankle"] + person.joints["right_ankle"]) / 2
    cam = compose(pose, (camera.mount_x_m, 0.0, 0.0))
    return sum(inside) >= 0.6 * len(inside), math.hypot(feet[0] - cam[0], feet[1] - cam[1])


def run_walk(config: Config, chassis: str, walk: Walk, seed: int) -> FollowResult:
    started = time.perf_counter()
    set_point = config.person_following.set_point_m
    g = geometry(chassis)
    rec: dict[str, Any] = {"errors": [], "min": math.inf, "lost": 0.0, "collisions": 0, "left_at": None,
                           "stopped": None, "touching": False, "registered_at": None, "walk_from": None}

    def hold(t: float) -> bool:
        return rec["walk_from"] is None  # set by on_tick

    def start_walking(r: LockstepRunner, now: float, distance: float | None) -> None:
        """The walker stands until the registration beep (or REGISTER_WAIT_S), then until the car is within READY_M
        of the set-point (or AFTER_REGISTER_S)."""
        if rec["registered_at"] is None and r.car.buzzer.beeps:
            rec["registered_at"] = now
        waited = now - (rec["registered_at"] if rec["registered_at"] is not None else REGISTER_WAIT_S)
        ready = distance is not None and abs(distance - set_point) < READY_M
        if waited >= 0.0 and (ready or waited >= AFTER_REGISTER_S):
            rec["walk_from"] = now

    def on_tick(r: LockstepRunner) -> None:
        now = r.clock.now()
        seen, distance = _in_view(r)
        if rec["walk_from"] is None:
            start_walking(r, now, distance)
        person = r.car.people_at()[0].joints
        feet = (person["left_ankle"] + person["right_ankle"]) / 2
        near = relative(r.car.vehicle.pose, (float(feet[0]), float(feet[1]), 0.0))
        touching = abs(near[0]) < g.length_m / 2 + PERSON_RADIUS_M and abs(near[1]) < g.width_m / 2 + PERSON_RADIUS_M
        if touching and not rec["touching"]:
            rec["collisions"] += 1
        rec["touching"] = touching
        if walker["person"] is not None and walker["person"].script_t > walk.leave_s and rec["left_at"] is None:
            rec["left_at"] = now
        if rec["left_at"] is None and seen and distance is not None:
            rec["min"] = min(rec["min"], distance)
            if rec["walk_from"] is not None and now > rec["walk_from"]:
                rec["errors"].append(distance - set_point)
        if rec["left_at"] is not None and now >= rec["left_at"] + 3.0:
            r.finished = True
        still = r.car.vehicle.speed < STILL_M_S and abs(r.car.vehicle.wz) < 0.02
        if rec["left_at"] is not None and rec["stopped"] is None and still:
            rec["stopped"] = now

    walker: dict[str, CourteousWalker | None] = {"person": None}

    def courteous(runner: LockstepRunner) -> list[CourteousWalker]:
        walker["person"] = CourteousWalker(ScriptedPerson.from_dict(walk.person), lambda: runner.car.vehicle.pose,
                                           runner.config.camera.mount_x_m, hold)
        return [walker["person"]]

    longest = walk.duration_s + WAIT_LIMIT_S + REGISTER_WAIT_S + AFTER_REGISTER_S
    played = play("person-following", config, chassis, courteous, longest, seed, watch=(body_keys.FOLLOW,),
                  on_tick=on_tick)
    lost = 0.0
    dt = played.runner.config.sim.dt_s
    for sample in played.samples:
        follow = sample.states.get(body_keys.FOLLOW.path)
        left = rec["left_at"] if rec["left_at"] is not None else math.inf
        start = rec["walk_from"] if rec["walk_from"] is not None else math.inf
        if start <= sample.t < left and follow is not None and follow.status in ("lost", "waiting"):
            lost += dt
    stop = None if rec["stopped"] is None else rec["stopped"] - rec["left_at"]
    return FollowResult(walk, rec["errors"], rec["min"], lost, rec["collisions"], stop, rec["registered_at"],
                        time.perf_counter() - started)


def summarise(results: list[FollowResult]) -> dict[str, Any]:
    errors = np.array([e for r in results for e in r.errors])
    stops = [r.stop_after_leaving_s for r in results]
    registrations = [r.registered_at_s for r in results]
    return {
        "walks": len(results),
        "distance_error_rms_m": round(float(np.sqrt(np.mean(errors ** 2))), 4) if len(errors) else None,
        "distance_error_mean_m": round(float(errors.mean()), 4) if len(errors) else None,
        "min_distance_m": round(min(r.min_distance_m for r in results), 3),
        "lost_s": round(sum(r.lost_s for r in results), 2),
        "collisions": sum(r.collisions for r in results),
        "stop_after_leaving_s": None if None in stops else round(max(stops), 3),
        "registration_s": None if None in registrations else round(max(registrations), 2),
        "wall_s": round(sum(r.wall_s for r in results), 1),
    }


def run_trials(config: Config, chassis: str, n: int, seed: int) -> tuple[dict[str, Any], list[FollowResult]]:
    results = [run_walk(config, chassis, w, seed * 1000 + i) for i, w in enumerate(walks(config, n, seed))]
    return {"mode": "person-following", "rule": config.person_following.rule, "chassis": chassis, "seed": seed,
            "set_point_m": config.person_following.set_point_m, **summarise(results)}, results


def run(request: TrialRequest) -> TrialReport:
    """The person-following mode's trial runner: ``--trials N`` walks of about 60 s."""
    summary, _ = run_trials(request.config, request.chassis, request.trials, request.seed)
    return TrialReport(summary, "\n".join(f"{k:<22} {v}" for k, v in summary.items()))
