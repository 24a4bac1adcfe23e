"""Clocks behaviours read time from: simulated (advanced by the runner or a test) or wall time."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...


class SimClock:
    """A clock that only moves when told to; lockstep runs and tests use it."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)

    def now(self) -> float:
        return self._t

    def advance(self, dt: float) -> None:
        if dt < 0:
            raise ValueError("time cannot go backwards")
        self._t += dt


class WallClock:
    """Monotonic wall time in seconds."""

    def now(self) -> float:
        return time.monotonic()


class TickClock:
    """Wall time read once per tick: every behaviour in a tick sees the same instant (so a recorded run replays
    exactly); threads that must see time move (the watchdog, the camera) read ``source`` instead.

    Args:
        source: the clock latched by :meth:`latch` (default: wall time).
    """

    def __init__(self, source: Clock | None = None) -> None:
        self.source = source or WallClock()
        self._t = self.source.now()

    def latch(self) -> float:
        """Takes the time for the tick about to run; returns it."""
        self._t = self.source.now()
        return self._t

    def now(self) -> float:
        return self._t
