"""Parking in the lockstep simulator: the real tree, perception of the sign, odometry with drift."""

from __future__ import annotations

import json

import pytest

from roverbt.cli import main
from roverbt.config import Config
from roverbt.trees.parking.trials import run_trials

pytestmark = pytest.mark.scenario


@pytest.mark.parametrize("chassis, slot", [("mecanum", "parallel"), ("ackermann", "parallel"),
                                           ("tank", "perpendicular")])
def test_parks_inside_the_slot(chassis, slot):
    config = Config().with_overrides({"parking": {"slot": slot}})
    summary, ours, _ = run_trials(config, chassis, 2, seed=11)
    for trial in ours:
        assert trial.result == "parked"
        assert trial.contacts == 0
        assert trial.position_error_m <= 0.03 and trial.heading_error_deg <= 3.0
    assert summary["success_rate"] == 1.0 and summary["collisions"] == 0


def test_vendor_baseline_runs_from_the_same_starts():
    config = Config().with_overrides({"parking": {"slot": "parallel"}})
    summary, ours, theirs = run_trials(config, "mecanum", 1, seed=5, baseline="vendor")
    assert theirs is not None and theirs[0].start == ours[0].start
    assert summary["baseline"]["trials"] == 1
    assert theirs[0].result == "parked (timed script)" and not theirs[0].plan_ms


def test_cli_parking_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "park.png"
    code = main(["run", "parking", "--chassis", "mecanum", "--slot", "perpendicular", "--trials", "1",
                 "--json", "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == 0
    summary = json.loads(out)
    for key in ("trials", "success_rate", "position_error_m_p95", "heading_error_deg_p95", "collisions",
                "plan_ms_median"):
        assert key in summary
    assert plot.stat().st_size > 1000


@pytest.mark.parametrize("argv, message", [
    (["run", "lane-keeping", "--slot", "parallel"], "option of the parking mode"),
    (["run", "parking", "--slot", "diagonal"], "invalid choice"),
    (["run", "parking", "--plot", "/no/such/dir/p.png"], "does not exist"),
    (["run", "parking", "--plot", "p.jpg"], "give a .png"),
    (["run", "parking", "--trials", "2", "--realtime"], "--trials runs in the lockstep simulator"),
    (["run", "lane-keeping", "--trials", "2"], "has no trials"),
    (["run", "parking", "--trials", "2", "--record", "r.jsonl"], "--record and --dashboard watch one run, not trials"),
])
def test_parking_usage_errors(capsys, argv, message):
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(argv))
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
