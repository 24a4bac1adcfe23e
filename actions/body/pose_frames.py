"""Reading each new pose frame once."""

from __future__ import annotations

from typing import Any

from roverbt.common import keys
from roverbt.common.stamped import Stamped


class NewFrames:
    """Gives back each new value of a key once (a new stamp), through a blackboard client with READ access to it.

    Args:
        client: the behaviour's blackboard client.
        key: the key to read (e.g. ``/perception/pose``).
    """

    def __init__(self, client: Any, key: keys.Key) -> None:
        self.client, self.key = client, key
        self.stamp: float | None = None

    def next(self) -> Stamped | None:
        """The key's value when its stamp is new since the last call, else None."""
        obs = keys.read(self.client, self.key)
        if obs is None or obs.stamp == self.stamp:
            return None
        self.stamp = obs.stamp
        return obs
