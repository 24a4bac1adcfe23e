"""Conditions on the lane observation."""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from roverbt.common import keys
from roverbt.common.clock import Clock


class _LaneCondition(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, clock: Clock) -> None:
        super().__init__(name)
        self.clock = clock
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.LANE.path, access=Access.READ)

    def lane(self):  # -> Stamped[LaneEstimate] | None
        return keys.read(self.bb, keys.LANE)


class LaneVisible(_LaneCondition):
    """SUCCESS when a lane observation fresher than ``stale_after_s`` saw the line."""

    def __init__(self, clock: Clock, stale_after_s: float, name: str = "Lane visible?") -> None:
        super().__init__(name, clock)
        self.stale_after_s = stale_after_s

    def update(self) -> Status:
        obs = self.lane()
        if obs is None:
            self.feedback_message = "no lane observation yet"
            return Status.FAILURE
        if not obs.fresh(self.clock.now(), self.stale_after_s):
            self.feedback_message = f"stale ({obs.age(self.clock.now()):.2f} s old)"
            return Status.FAILURE
        if not obs.value.found:
            self.feedback_message = "no line in view"
            return Status.FAILURE
        self.feedback_message = f"{obs.value.strength:.0%} of bands"
        return Status.SUCCESS


class LaneSeenWithin(_LaneCondition):
    """SUCCESS while the line was last seen at most ``window_s`` seconds ago."""

    def __init__(self, clock: Clock, window_s: float, name: str = "Lane seen recently?") -> None:
        super().__init__(name, clock)
        self.window_s = window_s

    def update(self) -> Status:
        obs = self.lane()
        last = None if obs is None else obs.value.last_seen
        if last is None:
            self.feedback_message = "never seen"
            return Status.FAILURE
        age = self.clock.now() - last
        self.feedback_message = f"last seen {age:.2f} s ago"
        return Status.SUCCESS if age <= self.window_s else Status.FAILURE
