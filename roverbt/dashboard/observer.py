"""Glue between a runner and its :class:`~roverbt.dashboard.server.Dashboard`: an ``on_tick`` observer that
publishes the tick when an update is due, and the STOP button wired to the runner's own stop.

What the tick thread does per update is kept to references (a few microseconds): the tick record's own fields,
every behaviour's status and feedback over the tree's shape walked once (:mod:`roverbt.dashboard.tree_capture`) and
a shallow copy of the blackboard's storage (its stamped values are never changed in place); the server thread makes
the nested tree, summarises the blackboard (as :func:`~roverbt.telemetry.tick_record` does) and draws what
perception found. Building the whole tick record and tree snapshot in the tick thread measured +20 % on a real-time
lane-keeping tick (``benchmarks/dashboard_overhead.py``).

Lockstep: STOP (or a failed server) ends the run on the next tick, from the tick thread. Real time: the server
thread calls ``runner.stop`` at once (thread-safe: the chassis is stopped there and then, as any failure does).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import py_trees

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap
from roverbt.dashboard.server import Dashboard
from roverbt.dashboard.tree_capture import TreeShape
from roverbt.lockstep import LockstepRunner
from roverbt.realtime import RealtimeRunner
from roverbt.session import TreeSession

SHAPE_CHECK_S = 1.0  # how often the observer checks that the tree still has the shape it walked


def _failure_reason(message: str) -> str:
    return f"dashboard: server failed, the run was stopped ({message})"


def blackboard_entries() -> dict[str, Any]:
    """A shallow copy of the blackboard's storage: the stamped values by key path, as references (tick thread)."""
    return dict(py_trees.blackboard.Blackboard.storage)


def light_record(tick: int, t: float, session: TreeSession, command: tuple[float, float, float],
                 truth: Mapping[str, Any] | None) -> dict[str, Any]:
    """:func:`roverbt.telemetry.tick_record` less ``statuses`` and ``blackboard`` (the tree's capture and the
    blackboard's entries stand in for them) and unrounded (the server thread rounds). ``truth`` is kept as given:
    pass a fresh mapping (``SimCar.truth()`` makes one)."""
    record = {"tick": tick, "t": t, "tip": session.tip_name(), "command": command}
    if truth is not None:
        record["truth"] = truth
    return record


class DashboardObserver:
    """Publishes a run's ticks to ``dashboard`` (when :meth:`Dashboard.wants_update` says so); callable as the
    runner's ``on_tick``. Build one with :meth:`for_lockstep` or :meth:`for_realtime`.

    Args:
        dashboard: the dashboard.
        session: the run's tree session.
        record: makes the tick's record from the runner (:func:`light_record`).
        world: the course, drawn as the map (None: the map shows the path alone).
        camera: the camera model the lane worker projects with (for the overlay).
        pace: lockstep only: keep sim time from running ahead of wall time times ``pace`` (1.0: real speed, so the
            page can be watched); None: as fast as it goes.
        clock: the sim clock's ``now`` for ``pace``.
    """

    def __init__(self, dashboard: Dashboard, session: TreeSession, record: Callable[[Any], dict[str, Any]],
                 world: CourseMap | None, camera: CameraModel | None, pace: float | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        if pace is not None and not pace > 0:
            raise ValueError(f"pace must be positive, not {pace}")
        self.dashboard = dashboard
        self.session = session
        self.record = record
        self.world = world
        self.camera = camera
        self.pace = pace
        self.clock = clock
        self._stop_reason: str | None = None  # lockstep: a stop to carry out on the next tick
        self._lock = threading.Lock()
        self._wall0: float | None = None
        self._shape = TreeShape(session.root)
        self._shape_checked = time.monotonic()

    @classmethod
    def for_lockstep(cls, runner: LockstepRunner, dashboard: Dashboard, pace: float | None = None
                     ) -> DashboardObserver:
        """The observer of a lockstep run: the simulator's world and true pose; STOP ends the run on the next tick.

        Args:
            runner: the run.
            dashboard: its dashboard.
            pace: see :class:`DashboardObserver` (None: unpaced).

        Returns:
            the observer; pass it (or a callback that calls it) as ``runner.run``'s ``on_tick``.
        """
        observer = cls(dashboard, runner.session,
                       lambda r: light_record(r.ticks, r.clock.now(), r.session, r.robot.last_command, r.car.truth()),
                       runner.car.world, runner.config.camera, pace, runner.clock.now)
        dashboard.add_stop_listener(observer._defer_stop)
        dashboard.add_failure_listener(lambda message: observer._defer_stop(_failure_reason(message)))
        return observer

    @classmethod
    def for_realtime(cls, runner: RealtimeRunner, dashboard: Dashboard, world: CourseMap | None = None,
                     truth: Callable[[], Mapping[str, Any]] | None = None) -> DashboardObserver:
        """The observer of a real-time run; STOP calls ``runner.stop`` at once from the server thread.

        Args:
            runner: the run.
            dashboard: its dashboard.
            world: the course (the simulator backend's ``car.world``); None on a robot.
            truth: the simulator's true pose (``car.truth``), else the map follows ``/robot/odometry``.

        Returns:
            the observer; pass it (or a callback that calls it) as ``runner.run``'s ``on_tick``.
        """
        t0 = runner.now()
        robot = runner.session.robot
        observer = cls(dashboard, runner.session,
                       lambda r: light_record(r.ticks, r.now() - t0, r.session, robot.last_command,
                                              None if truth is None else truth()),
                       world, runner.session.config.camera)
        dashboard.add_stop_listener(runner.stop)
        dashboard.add_failure_listener(lambda message: runner.stop(_failure_reason(message)))
        return observer

    def _defer_stop(self, reason: str) -> None:
        with self._lock:
            if self._stop_reason is None:
                self._stop_reason = reason

    def __call__(self, runner: Any) -> None:
        """The per-tick callback (tick thread): a deferred stop first, then an update if one is due."""
        reason = self._stop_reason  # one reference read: no lock on the tick's path
        if reason is not None and isinstance(runner, LockstepRunner) and not runner.finished:
            runner.stop(reason)
        if self.dashboard.wants_update():
            self.publish(runner)
        if self.pace is not None and self.clock is not None:
            self._wait_for_wall_time()

    def publish(self, runner: Any) -> None:
        """Publishes the runner's state now (e.g. once more after the run, to show how the tree ended)."""
        now = time.monotonic()
        if now - self._shape_checked >= SHAPE_CHECK_S:  # a tree that changed its shape is walked again
            self._shape_checked = now
            if self._shape.root is not self.session.root or not self._shape.unchanged():
                self._shape = TreeShape(self.session.root)
        self.dashboard.publish(self.record(runner), self._shape.capture(),
                               getattr(runner, "last_frame", None), self.world, blackboard=blackboard_entries(),
                               camera=self.camera)

    def _wait_for_wall_time(self) -> None:
        assert self.clock is not None and self.pace is not None
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = now - self.clock() / self.pace
        ahead = self._wall0 + self.clock() / self.pace - now
        if ahead > 0:
            self.dashboard.stop_requested.wait(ahead)  # STOP cuts the wait short
