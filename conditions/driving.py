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
    """SUCCESS while the stop line is at most ``reach_m`` ahead of the front bumper, and not more than
    ``overrun_m`` behind it (a car that stopped a little over the line stays stopped; one well over it goes on)."""

    def __init__(self, reach_m: float, overrun_m: float = 0.05, name: str = "Stop line within reach?") -> None:
        super().__init__(name, driving_keys.CROSSWALK, lambda a: -overrun_m < a.stop_line_m <= reach_m,
                         lambda a: f"stop line {a.stop_line_m:+.2f} m")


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
