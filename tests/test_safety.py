"""Every failure path ends with the chassis stopped: watchdog, dead workers, a crashing tick, SIGTERM."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import py_trees
import pytest

from roverbt.cli import _terminate
from roverbt.common import keys
from roverbt.common.clock import SimClock, WallClock
from roverbt.common.workers import WorkerSpec
from roverbt.config import Config
from roverbt.hardware.robot import Robot
from roverbt.hardware.sim.backend import SimChassis
from roverbt.modes import ModeSpec, get_mode
from roverbt.realtime import LatestFrame, RealtimeRunner, WorkerDiedError
from roverbt.session import TreeSession
from roverbt.watchdog import ChassisWatchdog

MOVING = (0.2, 0.0, 0.1)


class _Camera:
    def __init__(self, bad_every: int = 0) -> None:
        self.n = 0
        self.bad_every = bad_every

    def read(self):
        time.sleep(0.005)
        self.n += 1
        if self.bad_every and self.n % self.bad_every == 0:
            return np.zeros((5, 5), np.uint8), time.monotonic()  # corrupt frame
        return np.full((480, 640, 3), 70, np.uint8), time.monotonic()

    def close(self) -> None:
        pass


class _Drive(py_trees.behaviour.Behaviour):
    """Drives every tick; optionally raises after some ticks or goes silent."""

    def __init__(self, robot: Robot, fail_after: int | None = None, silent_after: int | None = None) -> None:
        super().__init__("drive")
        self.robot = robot
        self.n = 0
        self.fail_after = fail_after
        self.silent_after = silent_after

    def update(self):
        self.n += 1
        if self.fail_after is not None and self.n > self.fail_after:
            raise RuntimeError("behaviour bug")
        if self.silent_after is None or self.n <= self.silent_after:
            self.robot.drive(self, *MOVING)
        return py_trees.common.Status.RUNNING


class _Worker:
    keys = (keys.LANE,)
    rate_hz = None
    input_size = None

    def __init__(self, fail_after: int | None = None) -> None:
        self.n = 0
        self.fail_after = fail_after

    def process(self, frame, stamp):
        self.n += 1
        if self.fail_after is not None and self.n > self.fail_after:
            raise ValueError("perception bug")
        return {}


def _realtime(behaviour_args=None, worker_fail_after=None, camera=None):
    clock = WallClock()
    chassis = SimChassis()
    watchdog = ChassisWatchdog(chassis, clock.now, 0.2)
    robot = Robot(watchdog)
    worker = _Worker(worker_fail_after)
    mode = ModeSpec("test", "test", lambda ctx: _Drive(ctx.robot, **(behaviour_args or {})),
                    workers=(WorkerSpec("test-worker", "test", lambda c: worker),))
    session = TreeSession(mode, robot, Config(), clock)
    return RealtimeRunner(session, camera or _Camera(), watchdog, 50.0, clock.now), chassis


def test_watchdog_stops_a_silent_chassis():
    clock = SimClock()
    chassis = SimChassis()
    wd = ChassisWatchdog(chassis, clock.now, 0.3)
    wd.drive(*MOVING)
    clock.advance(0.2)
    assert not wd.check() and chassis.command == MOVING
    clock.advance(0.2)
    assert wd.check() and chassis.command == (0.0, 0.0, 0.0)
    assert wd.trips == 1
    clock.advance(5.0)
    assert not wd.check()  # a stopped chassis needs no more stopping


def test_realtime_run_ends_stopped():
    runner, chassis = _realtime()
    summary = runner.run(duration_s=0.3)
    assert summary["ticks"] > 5 and summary["worker_results"] > 5
    assert chassis.command == (0.0, 0.0, 0.0)


def test_dead_worker_stops_the_chassis():
    runner, chassis = _realtime(worker_fail_after=3)
    with pytest.raises(WorkerDiedError, match="perception bug"):
        runner.run(duration_s=5.0)
    assert chassis.command == (0.0, 0.0, 0.0)


def test_crashing_tick_stops_the_chassis():
    runner, chassis = _realtime({"fail_after": 5})
    with pytest.raises(RuntimeError, match="behaviour bug"):
        runner.run(duration_s=5.0)
    assert chassis.command == (0.0, 0.0, 0.0)


def test_watchdog_thread_stops_a_tree_that_goes_silent():
    runner, chassis = _realtime({"silent_after": 3})
    seen = []
    runner.run(duration_s=0.6, on_tick=lambda r: seen.append(chassis.command))
    assert MOVING in seen
    assert seen[-1] == (0.0, 0.0, 0.0), "the watchdog stopped the car while the run was still going"
    assert runner.watchdog.trips >= 1


def test_corrupt_frames_are_skipped_and_counted():
    runner, chassis = _realtime(camera=_Camera(bad_every=3))
    summary = runner.run(duration_s=0.3)
    assert summary["skipped_frames"] > 0 and summary["frames"] > 0
    assert chassis.command == (0.0, 0.0, 0.0)


def test_sigterm_stops_the_chassis():
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        runner, chassis = _realtime()
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
        with pytest.raises(KeyboardInterrupt):
            runner.run(duration_s=10.0)
        assert chassis.command == (0.0, 0.0, 0.0)
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_latest_frame_keeps_only_the_newest():
    slot = LatestFrame()
    a, b = np.zeros((1, 1, 3), np.uint8), np.ones((1, 1, 3), np.uint8)
    slot.put(a, 1.0)
    slot.put(b, 2.0)
    frame, stamp = slot.take(0.01)
    assert stamp == 2.0 and frame is b and slot.dropped == 1
    assert slot.take(0.01) is None


def test_lockstep_exception_stops_the_chassis():
    from roverbt.lockstep import LockstepRunner, StopAfter

    runner = LockstepRunner(get_mode("lane-keeping"), Config(), "mecanum")
    calls = {"n": 0}
    real_step = runner.car.step

    def failing_step(dt, substeps=1):
        calls["n"] += 1
        if calls["n"] > 20:
            raise RuntimeError("simulator bug")
        real_step(dt, substeps)

    runner.car.step = failing_step
    with pytest.raises(RuntimeError, match="simulator bug"):
        runner.run(StopAfter(ticks=100))
    assert runner.car.chassis.command == (0.0, 0.0, 0.0)
