"""Real-time runs: a camera thread, one thread per perception worker (newest frame only, at the worker's rate),
sensors read before each tick, a fixed-rate tick loop.

Whatever ends the run (the duration, Ctrl-C / SIGTERM, a dead worker, a frozen camera, a backend thread's
failure, an exception in the tick loop), the chassis is stopped before :meth:`RealtimeRunner.run` returns or
raises. A watchdog thread also stops it if the tick loop stalls and commands stop coming.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from roverbt.hardware.backends import ChassisUnreachableError
from roverbt.hardware.protocols import Camera
from roverbt.session import TreeSession
from roverbt.watchdog import ChassisWatchdog, WatchdogThread


class WorkerDiedError(RuntimeError):
    """A camera or perception thread stopped with an error, or the camera froze; the run was ended and the
    chassis stopped."""


class LatestFrame:
    """A one-slot mailbox: ``put`` replaces any frame not yet taken (the oldest is dropped)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._item: tuple[np.ndarray, float] | None = None
        self.dropped = 0

    def put(self, frame: np.ndarray, stamp: float) -> None:
        with self._cond:
            if self._item is not None:
                self.dropped += 1
            self._item = (frame, stamp)
            self._cond.notify()

    def take(self, timeout: float) -> tuple[np.ndarray, float] | None:
        with self._cond:
            if self._item is None:
                self._cond.wait(timeout)
            item, self._item = self._item, None
            return item


class RealtimeRunner:
    """Ticks ``session``'s tree at ``tick_hz`` on wall time while threads feed it camera frames.

    Args:
        session: the tree with its workers and inbox; its robot's chassis must be ``watchdog``.
        camera: frame source.
        watchdog: the chassis watchdog wrapping the real chassis.
        tick_hz: tick rate.
        now: the clock the session's behaviours use (wall time).
        camera_timeout_s: end the run when the camera, once it delivered, gives no frame for this long (None: never).
        watchdog_period_s: how often the watchdog thread looks.
    """

    def __init__(self, session: TreeSession, camera: Camera, watchdog: ChassisWatchdog, tick_hz: float,
                 now: Callable[[], float], camera_timeout_s: float | None = None,
                 watchdog_period_s: float = 0.01) -> None:
        self.session = session
        self.camera = camera
        self.watchdog = watchdog
        self.period = 1.0 / tick_hz
        self.now = now
        self.camera_timeout_s = camera_timeout_s
        self.watchdog_period_s = watchdog_period_s
        self.stop_event = threading.Event()
        self.errors: list[str] = []
        self.unreachable: ChassisUnreachableError | None = None
        self.last_frame_at: float | None = None
        self.last_frame: np.ndarray | None = None  # the camera's newest frame
        self.stop_reason: str | None = None
        self.ticks = 0
        self.frames = 0
        self.worker_results = 0
        self.skipped_frames = 0
        self._slots = [LatestFrame() for _ in session.workers]
        self._threads: list[threading.Thread] = []

    def _guard(self, name: str, body: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            try:
                body()
            except Exception as exc:  # noqa: BLE001 - any failure must end the run with the chassis stopped
                if isinstance(exc, ChassisUnreachableError):
                    self.unreachable = exc
                self._fail(f"{name}: {type(exc).__name__}: {exc}")
        return run

    def _camera_loop(self) -> None:
        while not self.stop_event.is_set():
            frame, stamp = self.camera.read()
            if frame is None:
                if getattr(self.camera, "ended", False):
                    self.stop_event.set()  # a video file has run out: the run is over
                self.stop_event.wait(0.005)
                continue
            if not _valid_frame(frame):
                self.skipped_frames += 1
                continue
            self.frames += 1
            self.last_frame_at = time.monotonic()
            self.last_frame = frame
            for slot in self._slots:
                slot.put(frame, stamp)

    def _worker_loop(self, index: int) -> None:
        scheduled = self.session.workers[index]
        slot = self._slots[index]
        next_run = time.monotonic()
        while not self.stop_event.is_set():
            if scheduled.period is not None:
                # A worker with a rate sleeps until it is due, then takes the newest frame.
                delay = next_run - time.monotonic()
                if delay > 0 and self.stop_event.wait(delay):
                    break
                next_run = max(next_run + scheduled.period, time.monotonic() - scheduled.period)
            item = slot.take(timeout=0.05)
            if item is None:
                continue
            frame, stamp = item
            self.session.run_worker(scheduled, frame, stamp)
            self.worker_results += 1

    def start_threads(self) -> None:
        specs = [("camera", self._camera_loop)]
        specs += [(f"worker {w.name}", lambda i=i: self._worker_loop(i)) for i, w in enumerate(self.session.workers)]
        for name, body in specs:
            t = threading.Thread(target=self._guard(name, body), name=name, daemon=True)
            t.start()
            self._threads.append(t)
        wd = WatchdogThread(self.watchdog, self.stop_event, self.watchdog_period_s)
        wd.start()
        self._threads.append(wd)

    def run(self, duration_s: float | None = None, on_tick: Callable[[RealtimeRunner], None] | None = None,
            extra_threads: tuple[threading.Thread, ...] = ()) -> dict[str, Any]:
        """Runs until ``duration_s`` (None: until interrupted). Raises WorkerDiedError if a thread failed."""
        started = time.monotonic()
        try:
            self.start_threads()
            for t in extra_threads:  # a backend's threads (its close() ends them): one that dies ends the run
                threading.Thread(target=self._guard(t.name, t.run), name=t.name, daemon=True).start()
            next_tick = time.monotonic()
            while not self.stop_event.is_set():
                if duration_s is not None and time.monotonic() - started >= duration_s:
                    break
                if self._camera_frozen():
                    break
                latch = getattr(self.session.clock, "latch", None)
                stamp = latch() if latch is not None else self.now()
                self.session.sense(stamp)
                self.session.tick()
                self.ticks += 1
                if on_tick is not None:
                    on_tick(self)
                next_tick += self.period
                delay = next_tick - time.monotonic()
                if delay > 0:
                    self.stop_event.wait(delay)
                else:
                    next_tick = time.monotonic()  # running late: do not try to catch up in a burst
        finally:
            self.stop_event.set()
            try:
                self.session.shutdown()
            finally:
                self.watchdog.stop()
                for t in self._threads:
                    t.join(timeout=1.0)
                self.camera.close()
                self.wall_seconds = time.monotonic() - started
        if self.unreachable is not None:
            raise self.unreachable
        if self.errors:
            raise WorkerDiedError("; ".join(self.errors))
        return {"ticks": self.ticks, "frames": self.frames, "worker_results": self.worker_results,
                "skipped_frames": self.skipped_frames, "wall_seconds": round(self.wall_seconds, 3),
                "watchdog_trips": self.watchdog.trips, "stopped_by": self.stop_reason}


    def _fail(self, message: str) -> None:
        """Ends the run on a failure: the chassis stopped at once, ``message`` raised by :meth:`run`."""
        self.errors.append(message)
        self.watchdog.stop()
        self.stop_event.set()

    def stop(self, reason: str) -> None:
        """Ends the run with the chassis stopped, the way a failure does (any thread; e.g. a stop button).

        The run returns normally; ``reason`` is kept in :attr:`stop_reason` and the summary.
        """
        self.stop_reason = reason
        self.watchdog.stop()
        self.stop_event.set()

    def _camera_frozen(self) -> bool:
        """Stops the chassis and records why when the camera has given no frame for too long."""
        last = self.last_frame_at
        if self.camera_timeout_s is None or last is None:
            return False
        silent = time.monotonic() - last
        if silent <= self.camera_timeout_s:
            return False
        self._fail(f"camera: no new frame for {silent:.2f} s (frozen or unplugged?)")
        return True


def _valid_frame(frame: Any) -> bool:
    return isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
