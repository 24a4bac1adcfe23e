"""Scenario tests: the real lane-keeping tree driving the simulated car in lockstep."""

from __future__ import annotations

import pytest

from roverbt.config import Config
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import get_mode

pytestmark = pytest.mark.scenario


@pytest.mark.parametrize("chassis", ["mecanum", "ackermann", "tank"])
def test_three_laps_in_lane(chassis):
    config = Config()
    assert config.lane_keeping.speed_m_s >= 0.2
    summary = LockstepRunner(get_mode("lane-keeping"), config, chassis, seed=0).run(StopAfter(laps=3))
    assert summary["laps"] == 3
    assert summary["departures"] == 0
    assert summary["cross_track_rms_m"] <= 0.02
    assert not summary["stalled"] and summary["watchdog_trips"] == 0


def test_same_seed_same_run():
    mode = get_mode("lane-keeping")
    a = LockstepRunner(mode, Config(), "ackermann", seed=7).run(StopAfter(ticks=200))
    b = LockstepRunner(mode, Config(), "ackermann", seed=7).run(StopAfter(ticks=200))
    c = LockstepRunner(mode, Config(), "ackermann", seed=8).run(StopAfter(ticks=200))
    drop = ("wall_seconds", "ticks_per_second")
    assert {k: v for k, v in a.items() if k not in drop} == {k: v for k, v in b.items() if k not in drop}
    assert a["cross_track_max_m"] != c["cross_track_max_m"]


def test_keeps_the_lane_with_a_noisy_dim_camera():
    config = Config().with_overrides({"sim": {"noise_std": 8.0, "blur_sigma": 0.8, "brightness": 0.7}})
    summary = LockstepRunner(get_mode("lane-keeping"), config, "mecanum", seed=3).run(StopAfter(laps=1))
    assert summary["laps"] == 1 and summary["departures"] == 0
    assert summary["cross_track_rms_m"] <= 0.02


def test_stops_when_the_thresholds_see_nothing(tmp_path):
    # Thresholds no pixel can meet: the car must never start, and the run ends as stalled.
    never = tmp_path / "lab_config.yaml"
    never.write_text("lab:\n  Stereo:\n    yellow: {min: [255, 255, 255], max: [255, 255, 255]}\n")
    config = Config().with_overrides({"lane": {"lab_config": str(never)}})
    runner = LockstepRunner(get_mode("lane-keeping"), config, "tank", seed=0)
    summary = runner.run(StopAfter(duration_s=10.0))
    assert summary["distance_m"] < 0.01
    assert summary["stalled"]
    assert runner.car.chassis.command == (0.0, 0.0, 0.0)
