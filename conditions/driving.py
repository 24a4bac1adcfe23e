"""Conditions of the self-driving course, on what its tree concluded (``/driving/...``) and on perception's age."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.common import keys
from roverbt.common.clock import Clock


class _Reads(py_trees.behaviour.Behaviour):
    """SUCCESS when ``test`` holds for the key's value (a missing key or a None value fails)."""

    def __init__(self, name: str, key: keys.Key, test: Callable[[Any], bool], describe: Callable[[Any], str]) -> None:
        super().__init__(name)
        self.key, self.test, self.describe = key, test, describe
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=key.path, access=Access.READ)

    def update(self) -> Status:
        obs = keys.read(self.bb, self.key)
        if obs is None or obs.value is None:
            self.feedback_message = "none"
            return Status.FAILURE
        self.feedback_message = self.describe(obs.value)
        return Status.SUCCESS if self.test(obs.value) else Status.FAILURE


class LightIs(_Reads):
    """SUCCESS while the debounced light shows ``state``."""

    def __init__(self, state: str, name: str | None = None) -> None:
        super().__init__(name or f"Light {state}?", driving_keys.LIGHT, lambda s: s == state, str)


class StopLineWithinReach(_Reads):
    """SUCCESS while the stop line is at most ``reach_m`` ahead of the front bumper: from when it is first seen
    there at least ``commit_m`` ahead (the car can still stop before it), and then until it is more than
    ``overrun_m`` behind the bumper (a car that stopped a little over the line stays stopped; one well over it
    goes on). A red that comes when the line is already nearer than ``commit_m`` is passed through, as at an
    amber light: braking then would leave the car standing on the line."""

    def __init__(self, reach_m: float, commit_m: float = 0.03, overrun_m: float = 0.05,
                 name: str = "Stop line within reach?") -> None:
        super().__init__(name, driving_keys.CROSSWALK, self._within, lambda a: f"stop line {a.stop_line_m:+.2f} m")
        self.reach_m, self.commit_m, self.overrun_m = reach_m, commit_m, overrun_m
        self.engaged = False

    def _within(self, ahead: Any) -> bool:
        low = -self.overrun_m if self.engaged else self.commit_m
        self.engaged = low < ahead.stop_line_m <= self.reach_m
        return self.engaged

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.engaged = False  # the red is over (or another branch took over): the next red starts afresh


class InCrosswalkZone(_Reads):
    """SUCCESS from ``before_m`` before the crosswalk's near edge until the rear bumper is ``after_m`` past its far
    edge (a margin for the estimate's error)."""

    def __init__(self, before_m: float, after_m: float = 0.0, name: str = "In the crosswalk zone?") -> None:
        super().__init__(name, driving_keys.CROSSWALK, lambda a: a.near_edge_m <= before_m and a.clear_m > -after_m,
                         lambda a: f"zebra {a.near_edge_m:+.2f} m, clear in {a.clear_m:.2f} m")


class RightTurnConfirmed(_Reads):
    """SUCCESS while a confirmed right-turn sign waits to be acted on."""

    def __init__(self, name: str = "Right turn confirmed?") -> None:
        super().__init__(name, driving_keys.RIGHT_TURN, lambda _: True, lambda t: "confirmed")


class ParkSignNear(_Reads):
    """SUCCESS once the park sign has been confirmed close ahead."""

    def __init__(self, name: str = "Park sign near?") -> None:
        super().__init__(name, driving_keys.PARK_SIGN_NEAR, bool, lambda v: "yes" if v else "no")


class PerceptionStale(py_trees.behaviour.Behaviour):
    """SUCCESS when any of ``watched`` is missing or older than ``max_age_s``: a worker has stopped."""

    def __init__(self, clock: Clock, watched: tuple[keys.Key, ...], max_age_s: float,
                 name: str = "Perception stale?") -> None:
        super().__init__(name)
        self.clock, self.watched, self.max_age_s = clock, watched, max_age_s
        self.bb = self.attach_blackboard_client(name=name)
        for key in watched:
            self.bb.register_key(key=key.path, access=Access.READ)

    def update(self) -> Status:
        now = self.clock.now()
        for key in self.watched:
            obs = keys.read(self.bb, key)
            if obs is None:
                self.feedback_message = f"no {key.path} yet"
                return Status.SUCCESS
            if not obs.fresh(now, self.max_age_s):
                self.feedback_message = f"{key.path} {obs.age(now):.2f} s old"
                return Status.SUCCESS
        self.feedback_message = "fresh"
        return Status.FAILURE
