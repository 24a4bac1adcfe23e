"""Every failure ends with a stop frame on the wire: the board emulator records what reached it.

The tree stalls, a worker raises, the camera freezes (in-process runs on the serial devices); SIGTERM, the
board stops answering and the pty vanishes (``roverbt run --backend serial`` in a subprocess). The board holds
its last set-point forever, so the last motor frame it received must be a stop, within 0.1 s of the last tick
that drove (where the wire is still there), and the run must say what happened in one line.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import numpy as np
import py_trees
import pytest

from roverbt.common import keys
from roverbt.common.clock import WallClock
from roverbt.common.workers import WorkerSpec
from roverbt.config import Config
from roverbt.hardware.robot import Robot
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.backend import BoardMonitor, connect
from roverbt.hardware.serial.config import SerialConfig
from roverbt.hardware.serial.devices import SerialChassis
from roverbt.hardware.serial.emulator import BoardEmulator, WireEntry
from roverbt.modes import ModeSpec
from roverbt.realtime import RealtimeRunner, WorkerDiedError
from roverbt.session import TreeSession
from roverbt.watchdog import ChassisWatchdog

MOVING = (0.2, 0.0, 0.1)
STOP_WITHIN_S = 0.1


def _moving(entry: WireEntry) -> bool:
    return isinstance(entry.command, p.MotorSpeeds) and any(entry.command.rps.values())


def _stop_delay(frames: list[WireEntry]) -> float:
    """Seconds from the last moving motor frame to the stop after it; asserts the last frame is a stop."""
    assert frames and not _moving(frames[-1]), "the last motor frame on the wire is not a stop"
    last_moving = max(i for i, e in enumerate(frames) if _moving(e))
    return frames[last_moving + 1].time - frames[last_moving].time


class _Camera:
    def __init__(self, freeze_after: int | None = None) -> None:
        self.n = 0
        self.freeze_after = freeze_after

    def read(self):
        time.sleep(1 / 30)
        self.n += 1
        if self.freeze_after is not None and self.n > self.freeze_after:
            return None, time.monotonic()  # a camera that stopped delivering
        return np.full((48, 64, 3), 70, np.uint8), time.monotonic()

    def close(self) -> None:
        pass


class _Drive(py_trees.behaviour.Behaviour):
    """Drives every tick; after ``stall_after`` ticks it blocks (a tree that hangs) and records the wire."""

    def __init__(self, robot: Robot, board: BoardEmulator, stall_after: int | None = None) -> None:
        super().__init__("drive")
        self.robot, self.board, self.stall_after = robot, board, stall_after
        self.n = 0
        self.seen_during_stall: list[WireEntry] | None = None
        self.runner: RealtimeRunner | None = None

    def update(self):
        self.n += 1
        if self.stall_after is not None and self.n > self.stall_after and self.seen_during_stall is None:
            time.sleep(0.4)
            self.seen_during_stall = self.board.motor_frames()
            self.runner.stop_event.set()
            return py_trees.common.Status.RUNNING
        self.robot.drive(self, *MOVING)
        return py_trees.common.Status.RUNNING


class _Worker:
    keys = (keys.LANE,)
    rate_hz = None
    input_size = None

    def __init__(self, fail_after: int | None) -> None:
        self.n, self.fail_after = 0, fail_after

    def process(self, frame, stamp):
        self.n += 1
        if self.fail_after is not None and self.n > self.fail_after:
            raise ValueError("perception bug")
        return {}


@pytest.fixture
def board():
    with BoardEmulator("mecanum") as emulator:
        yield emulator


def _run_on_board(board: BoardEmulator, stall_after: int | None = None, worker_fail_after: int | None = None,
                  camera: _Camera | None = None, duration_s: float = 5.0) -> _Drive:
    config = Config()
    clock = WallClock()
    link = connect(board.port, SerialConfig())
    watchdog = ChassisWatchdog(SerialChassis(link, "mecanum"), clock.now, config.safety.watchdog_timeout_s)
    robot = Robot(watchdog)
    drive = _Drive(robot, board, stall_after)
    worker = _Worker(worker_fail_after)
    mode = ModeSpec("test", "test", lambda ctx: drive, workers=(WorkerSpec("test-worker", "test", lambda c: worker),))
    session = TreeSession(mode, robot, config, clock)
    runner = RealtimeRunner(session, camera or _Camera(), watchdog, 30.0, clock.now,
                            config.safety.camera_timeout_s, config.safety.watchdog_period_s)
    drive.runner = runner
    monitor = BoardMonitor(link, config.serial.silence_s)
    try:
        runner.run(duration_s, extra_threads=(monitor,))
    finally:
        monitor.stop_event.set()
        link.close(p.stop_motors_frame())
    return drive


def test_a_stalled_tree_is_stopped_on_the_wire_within_a_tenth_of_a_second(board):
    drive = _run_on_board(board, stall_after=20)
    frames = drive.seen_during_stall
    assert frames is not None and any(_moving(e) for e in frames)
    assert _stop_delay(frames) <= STOP_WITHIN_S


def test_a_worker_that_raises_ends_the_run_with_a_stop_on_the_wire(board):
    with pytest.raises(WorkerDiedError, match="worker test-worker: ValueError: perception bug"):
        _run_on_board(board, worker_fail_after=15)
    frames = board.motor_frames()
    assert _stop_delay(frames) <= STOP_WITHIN_S


def test_a_frozen_camera_ends_the_run_with_a_stop_on_the_wire(board):
    with pytest.raises(WorkerDiedError, match="camera: no new frame for 0.2[5-9] s"):
        _run_on_board(board, camera=_Camera(freeze_after=20))
    assert _stop_delay(board.motor_frames()) <= STOP_WITHIN_S


# -- the real command line in a subprocess ---------------------------------------------------------------------
def _start_run(board: BoardEmulator) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "roverbt.cli", "run", "lane-keeping", "--backend", "serial",
                             "--port", board.port, "--duration", "30", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not sum(_moving(e) for e in board.motor_frames()) >= 10:  # the car is on its way
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never drove"
        time.sleep(0.02)
    return proc


def _finish(proc: subprocess.Popen) -> tuple[int, str]:
    try:
        _, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return proc.returncode, err


def test_sigterm_sends_the_stop_frame_and_exits_130(board):
    proc = _start_run(board)
    signalled = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    code, err = _finish(proc)
    assert code == 130 and err.strip().splitlines()[-1] == "roverbt: interrupted; the chassis was stopped"
    frames = board.motor_frames()
    assert not _moving(frames[-1])
    first_stop = next(e for e in frames if e.time >= signalled and not _moving(e))
    assert first_stop.time - signalled <= STOP_WITHIN_S


def test_a_board_that_stops_answering_ends_the_run_with_a_stop_on_the_wire(board):
    proc = _start_run(board)
    silenced = time.monotonic()
    board.set_fault("silent")
    code, err = _finish(proc)
    line = err.strip().splitlines()[-1]
    assert code == 1 and "stopped answering" in line and "the stop frame was sent" in line
    frames = board.motor_frames()
    assert not _moving(frames[-1])
    first_stop = next(e for e in frames if e.time >= silenced and not _moving(e))
    assert first_stop.time - silenced <= SerialConfig().silence_s + STOP_WITHIN_S


def test_a_vanished_port_ends_the_run_at_once_and_says_the_stop_could_not_be_sent(board):
    proc = _start_run(board)
    vanished = time.monotonic()
    board.set_fault("vanish")
    code, err = _finish(proc)
    ended = time.monotonic()
    line = err.strip().splitlines()[-1]
    assert code == 1 and line.startswith("roverbt: run failed: lost the board on ")
    assert "the stop could not be sent" in line and "switch the board off" in line
    assert ended - vanished < 5.0


def test_the_emulator_fault_switch_refuses_an_unknown_fault(board):
    with pytest.raises(ValueError, match="unknown fault 'melt'"):
        board.set_fault("melt")
    assert threading.active_count() >= 1
