"""The self-driving course in the lockstep simulator: the real tree and detector, scored from ground truth."""

from __future__ import annotations

import dataclasses

import pytest

from roverbt.cli import main
from roverbt.common.course import load_course
from roverbt.config import Config
from roverbt.modes import get_mode
from roverbt.trees.self_driving.trials import TrialSetup, run_trial, summarise, trial_setups

pytestmark = pytest.mark.scenario

CONFIG = get_mode("self-driving").configured(Config())
WORLD = load_course(CONFIG.course.map)


@pytest.fixture(scope="module")
def red_then_right() -> TrialSetup:
    """The world's start, red when the car arrives at the stop line, a right sign before the junction."""
    start = WORLD.track.pose_at(WORLD.start_s, WORLD.lane_centre_offset())
    return TrialSetup(start, "right", ((0.0, "green"), (10.0, "red"), (22.0, "green")), 1.0, 1.0, 0.0)


@pytest.fixture(scope="module")
def ours(red_then_right):
    return run_trial(CONFIG, "mecanum", WORLD, red_then_right, seed=3)


def test_stops_on_red_turns_at_the_right_sign_and_parks(ours):
    assert ours.parked, ours.result
    assert ours.red_light_violations == 0
    assert len(ours.red_stops_m) == 1 and 0.03 <= ours.red_stops_m[0] <= 0.15
    assert ours.crosswalk_speed_max <= CONFIG.self_driving.slow_speed_m_s + 0.02
    assert ours.took_branch and not ours.right_turn_missed
    assert ours.departures == 0 and ours.collisions == 0
    summary = summarise([ours])
    for key in ("trials", "completed", "red_light_violations", "stop_distance_m_min", "stop_distance_m_max",
                "crosswalk_speed_max", "right_turns_missed", "wrong_turns", "parked_rate", "departures",
                "collisions", "course_time_s_median", "ticks_per_second"):
        assert key in summary
    assert summary["parked_rate"] == 1.0 and summary["completed"] == 1


def test_without_a_right_sign_the_car_goes_straight_on(red_then_right):
    setup = dataclasses.replace(red_then_right, junction_sign="go", light_script=((0.0, "green"),))
    result = run_trial(CONFIG, "tank", WORLD, setup, seed=4)
    assert not result.took_branch and not result.wrong_turn
    assert result.parked and result.departures == 0
    assert result.red_stops_m == []


def test_trials_vary_from_their_seed():
    a, b = trial_setups(WORLD, 12, seed=1), trial_setups(WORLD, 12, seed=1)
    assert a == b
    assert {s.junction_sign for s in a} == {"right", "go", None}
    assert len({s.light_script[0] for s in a}) > 1
    assert trial_setups(WORLD, 12, seed=2) != a


def test_the_baseline_goes_with_trials(capsys):
    assert main(["run", "self-driving", "--ticks", "5", "--baseline", "vendor"]) == 2
    assert "--baseline goes with --trials N" in capsys.readouterr().err
