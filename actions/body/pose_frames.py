"""Reading each new pose frame once."""

from __future__ import annotations

from typing import Any

from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped


class NewFrames:
    """Gives back each new value of a key once (a new stamp), through a blackboard client with READ access to it.

    Values observed before the first call are never given back: the modes first raise the camera, and frames taken
    while it moved do not fit the camera model of the raised posture.

    Args:
        client: the behaviour's blackboard client.
        key: the key to read (e.g. ``/perception/pose``).
        clock: the run's clock.
    """

    def __init__(self, client: Any, key: keys.Key, clock: Clock) -> None:
        self.client, self.key, self.clock = client, key, clock
        self.stamp: float | None = None
        self.since: float | None = None

    def next(self) -> Stamped | None:
        """The key's value when its stamp is new since the last call (and not older than the first call), else None."""
        if self.since is None:
            self.since = self.clock.now()
        obs = keys.read(self.client, self.key)
        if obs is None or obs.stamp == self.stamp or obs.stamp < self.since - 1e-9:
            return None
        self.stamp = obs.stamp
        return obs
