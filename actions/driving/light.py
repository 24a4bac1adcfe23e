"""The traffic light's state, decided on several frames: one odd frame neither stops nor releases the car."""

from __future__ import annotations

from collections import deque

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped


class DebounceLight(py_trees.behaviour.Behaviour):
    """Decides the light's state from the detector's per-frame state: ``votes`` of the last ``window`` frames.

    A decided state stands until another gathers its votes; it is forgotten when no light has been seen for
    ``memory_s``. Writes ``/driving/light`` every tick; always SUCCESS (it moves nothing).
    """

    def __init__(self, clock: Clock, window: int, votes: int, memory_s: float, name: str = "Debounce light") -> None:
        super().__init__(name)
        self.clock, self.votes, self.memory_s = clock, votes, memory_s
        self.window: deque[str | None] = deque(maxlen=window)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.TRAFFIC_LIGHT.path, access=Access.READ)
        self.bb.register_key(key=driving_keys.LIGHT.path, access=Access.WRITE)
        self.state: str | None = None
        self._last_stamp: float | None = None
        self._seen_at: float | None = None

    def update(self) -> Status:
        obs = keys.read(self.bb, keys.TRAFFIC_LIGHT)
        if obs is not None and obs.stamp != self._last_stamp:
            self._last_stamp = obs.stamp
            self.window.append(obs.value)
            if obs.value is not None:
                self._seen_at = obs.stamp
            for state in ("red", "green"):
                if self.window.count(state) >= self.votes:
                    self.state = state
        if self._seen_at is None or self.clock.now() - self._seen_at > self.memory_s:
            self.state = None
        self.bb.set(driving_keys.LIGHT.path, Stamped(self.state, self.clock.now()), overwrite=True)
        self.feedback_message = f"{self.state or 'none'} ({' '.join((s or '-')[0] for s in self.window)})"
        return Status.SUCCESS
