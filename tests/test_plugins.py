"""Modes and workers as plug-ins: the README's example mode registered by entry point, workers at their rates,
devices a mode needs."""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import py_trees
import pytest

from roverbt.common import keys
from roverbt.common.clock import WallClock
from roverbt.common.workers import WorkerSpec
from roverbt.config import Config
from roverbt.hardware.robot import MissingDeviceError, Robot
from roverbt.hardware.sim.backend import SimChassis
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import ModeSpec, available_modes, get_mode, reload_plugins
from roverbt.realtime import RealtimeRunner
from roverbt.session import TreeSession
from roverbt.testing import TreeHarness, lane_estimate
from roverbt.watchdog import ChassisWatchdog

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "creep_mode.py"


@pytest.fixture
def creep_installed(tmp_path: Path) -> Iterator[None]:
    """The example mode installed as a separate distribution would be: its module and an entry point."""
    with _installed(tmp_path, "creep_mode", EXAMPLE.read_text()):
        yield


@contextlib.contextmanager
def _installed(where: Path, module: str, source: str) -> Iterator[None]:
    """``module`` (its ``MODE`` registered by entry point) as a separately installed distribution would be."""
    (where / f"{module}.py").write_text(source)
    info = where / f"{module}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[roverbt.modes]\n{module.removesuffix('_mode')} = {module}:MODE\n")
    sys.path.insert(0, str(where))
    reload_plugins()
    try:
        yield
    finally:
        sys.path.remove(str(where))
        sys.modules.pop(module, None)
        reload_plugins()


def test_the_example_mode_registers_by_entry_point_and_runs_in_the_simulator(creep_installed, capsys) -> None:
    from roverbt.cli import main

    assert "creep" in available_modes()
    assert Config().creep.speed_m_s == pytest.approx(0.08)  # its config section joins the configuration
    assert main(["config"]) == 0 and "creep:" in capsys.readouterr().out
    runner = LockstepRunner(get_mode("creep"), Config(), "mecanum", seed=0)
    summary = runner.run(StopAfter(ticks=60))
    assert summary["distance_m"] == pytest.approx(0.08 * 2.0, rel=0.25)  # two seconds of creeping
    assert summary["departures"] == 0


def test_the_example_mode_with_the_tree_harness(creep_installed) -> None:
    h = TreeHarness("creep", creep={"speed_m_s": 0.05})
    h.tick(n=5, before=lambda h: h.set(keys.LANE, lane_estimate(seen_at=h.now)))
    assert h.last_command == (0.05, 0.0, 0.0) and not h.buzzer.beeps
    h.tick(n=15)  # the line is not seen again: the observation goes stale
    assert h.last_command == (0.0, 0.0, 0.0) and h.tip == "Stop and beep"
    assert [(b.frequency_hz, b.duration_s) for b in h.buzzer.beeps] == [(1000.0, 0.1)]


def test_a_mode_needing_a_device_the_backend_lacks_is_refused_before_its_tree_is_built(creep_installed) -> None:
    built = []
    mode = ModeSpec("needs-buzzer", "test", lambda ctx: built.append(ctx) or py_trees.behaviours.Running(),
                    devices=("chassis", "buzzer"))
    with pytest.raises(MissingDeviceError, match="mode 'needs-buzzer' needs buzzer, which the none backend"):
        TreeSession(mode, Robot(SimChassis()), Config(), WallClock(), backend="none")
    assert not built


class _Counting:
    keys = (keys.LANE,)
    input_size = (160, 120)

    def __init__(self, rate_hz: float | None) -> None:
        self.rate_hz = rate_hz
        self.stamps: list[float] = []
        self.sizes: set[tuple[int, int]] = set()

    def process(self, frame: np.ndarray, stamp: float) -> dict:
        self.stamps.append(stamp)
        self.sizes.add((frame.shape[1], frame.shape[0]))
        return {}


def _counting_mode(worker: _Counting) -> ModeSpec:
    return ModeSpec("counting", "test", lambda ctx: py_trees.behaviours.Running(),
                    workers=("lane", WorkerSpec("counting", "test", lambda config: worker)))


def test_a_10_hz_worker_runs_on_every_third_tick_of_a_30_hz_lockstep_run() -> None:
    worker = _Counting(10.0)
    runner = LockstepRunner(_counting_mode(worker), Config(), "mecanum", seed=0)
    runner.run(StopAfter(ticks=90))
    ticks = [round(s * 30) for s in worker.stamps]
    assert ticks == list(range(0, 90, 3))
    assert worker.sizes == {(160, 120)}  # it gets the input it asked for
    lane = runner.session.workers[0]
    assert lane.name == "lane" and lane.runs == 90  # a worker without a rate runs on every frame


class _FastCamera:
    def __init__(self) -> None:
        self.frame = np.zeros((480, 640, 3), np.uint8)

    def read(self):
        time.sleep(1 / 120)
        return self.frame, time.monotonic()

    def close(self) -> None:
        pass


def test_a_10_hz_worker_keeps_its_rate_in_a_real_time_run() -> None:
    worker = _Counting(10.0)
    clock = WallClock()
    chassis = SimChassis()
    watchdog = ChassisWatchdog(chassis, clock.now, 0.3)
    mode = ModeSpec("counting", "test", lambda ctx: py_trees.behaviours.Running(),
                    workers=(WorkerSpec("counting", "test", lambda config: worker),))
    session = TreeSession(mode, Robot(watchdog), Config(), clock)
    runner = RealtimeRunner(session, _FastCamera(), watchdog, 30.0, clock.now)
    thread = threading.Thread(target=runner.run, args=(2.6,))
    thread.start()
    thread.join(timeout=10)
    stamps = worker.stamps
    assert len(stamps) >= 20
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert 9.0 <= rate <= 11.0


def test_the_command_line_refuses_a_backend_without_the_devices_a_mode_needs(tmp_path: Path, capsys) -> None:
    import cv2

    from roverbt.cli import main

    video = tmp_path / "drive.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10, (640, 480))
    for _ in range(3):
        writer.write(np.zeros((480, 640, 3), np.uint8))
    writer.release()
    code = main(["run", "parking", "--backend", "none", "--camera", str(video), "--duration", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "mode 'parking' needs odometry, which the none backend does not have" in err[0]
    assert main(["run", "lane-keeping", "--backend", "none", "--duration", "1"]) == 2
    assert "give --camera" in capsys.readouterr().err


def test_a_run_reports_the_beeps_of_the_simulated_buzzer(creep_installed) -> None:
    # In the middle of the mat no line is in view: the car beeps at once and stays put.
    runner = LockstepRunner(get_mode("creep"), Config(), "mecanum", seed=0, start=(2.0, 1.5, 0.0))
    summary = runner.run(StopAfter(ticks=30))
    assert summary["beeps"] == [{"t": 0.0, "frequency_hz": 1000.0, "duration_s": 0.1}]
    assert summary["distance_m"] == pytest.approx(0.0, abs=1e-6)


def test_a_plug_in_option_that_clashes_with_roverbt_s_own_is_refused_in_one_line(tmp_path: Path, capsys) -> None:
    from roverbt.cli import main

    source = ("import py_trees\nfrom roverbt.modes import ModeSpec, RunOption\n"
              "MODE = ModeSpec('clashing', 'test', lambda ctx: py_trees.behaviours.Running(),\n"
              "                options=(RunOption('--seed', 'mine'),))\n")
    with _installed(tmp_path, "clashing_mode", source):
        assert main(["modes"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "mode 'clashing' declares --seed" in err[0]
