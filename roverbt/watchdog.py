"""Host-side watchdog: the board holds a motor set-point forever, so the host must stop a silent chassis."""

from __future__ import annotations

import threading
from collections.abc import Callable

from roverbt.hardware.protocols import Chassis


class ChassisWatchdog:
    """Wraps a chassis; ``check()`` stops it when no command arrived within ``timeout_s``.

    Args:
        chassis: the real or simulated chassis.
        now: clock callable.
        timeout_s: longest silence allowed while moving.
    """

    def __init__(self, chassis: Chassis, now: Callable[[], float], timeout_s: float) -> None:
        self.chassis = chassis
        self._now = now
        self.timeout_s = timeout_s
        self._lock = threading.Lock()
        self._last_time = now()
        self.last_command: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.trips = 0

    def drive(self, vx: float, vy: float, wz: float) -> None:
        with self._lock:
            self._last_time = self._now()
            self.last_command = (float(vx), float(vy), float(wz))
            self.chassis.drive(vx, vy, wz)

    def stop(self) -> None:
        with self._lock:
            self._last_time = self._now()
            self.last_command = (0.0, 0.0, 0.0)
            self.chassis.stop()

    @property
    def moving(self) -> bool:
        return any(abs(c) > 0.0 for c in self.last_command)

    def check(self) -> bool:
        """Stops the chassis if it was told to move and then heard nothing for too long. Returns True if it did."""
        with self._lock:
            silent = self._now() - self._last_time > self.timeout_s
            if not (silent and any(abs(c) > 0.0 for c in self.last_command)):
                return False
            self.last_command = (0.0, 0.0, 0.0)
            self.chassis.stop()
            self.trips += 1
            return True


class WatchdogThread(threading.Thread):
    """Calls ``watchdog.check()`` every ``period_s`` until ``stop_event`` is set (for real-time runs)."""

    def __init__(self, watchdog: ChassisWatchdog, stop_event: threading.Event, period_s: float = 0.05) -> None:
        super().__init__(name="watchdog", daemon=True)
        self.watchdog = watchdog
        self.stop_event = stop_event
        self.period_s = period_s

    def run(self) -> None:
        while not self.stop_event.wait(self.period_s):
            self.watchdog.check()
