"""The body-driven modes in the lockstep simulator through the real pose model, on drawn, scripted people: what the
buzzer and the chassis did, from the simulator's own records."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roverbt.actions.body import keys as body_keys
from roverbt.config import Config
from roverbt.tools.body_trials import clothing, falls, following, postures
from roverbt.tools.body_trials.scenarios import facing_car, people_world, place, play

pytestmark = pytest.mark.scenario
CONFIG = Config()


def test_a_fall_sounds_the_alarm_pattern_while_the_car_rocks_and_getting_up_rearms_it():
    world = people_world(CONFIG)
    x, y = place(world, CONFIG, 2.2, 0.1)
    facing = facing_car(world)
    person = {"path": [[0.0, x, y, facing], [1.6, x, y, facing], [2.4, x, y, facing + 90.0]],
              "poses": [[0.0, "standing", 0.0], [1.6, "lying", 0.8], [5.5, "standing", 1.0]]}
    played = play("fall-alarm", CONFIG.replace(fall_alarm=CONFIG.fall_alarm.__class__(rule="ours")), "mecanum",
                  [person], 8.5, seed=1, watch=(body_keys.FALL,))
    alarm = [b for b in played.beeps if b.frequency_hz == 1000.0]
    assert len(alarm) == 10
    start = alarm[0].t
    assert 2.0 < start < 2.9  # the person is down at 2.4 s
    assert [round(b.t - start, 3) for b in alarm] == [round(0.2 * i, 3) for i in range(10)]
    assert all(b.duration_s == pytest.approx(0.1) for b in alarm)
    # The car rocked: 0.2 m/s forward and back in 0.2 s halves, five times, during the alarm, then stood.
    during = [s for s in played.samples if start - 0.05 <= s.t <= start + 2.05]
    signs = [np.sign(s.command[0]) for s in during if s.command[0] != 0.0]
    assert {abs(s.command[0]) for s in during if s.command[0]} == {0.2}
    assert sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b) == 9
    xs = [s.car[0] for s in played.samples]
    assert max(xs) - min(xs) < 0.08  # rocking in place: a few centimetres at most
    assert played.samples[-1].command == (0.0, 0.0, 0.0)
    rearm = [b for b in played.beeps if b.frequency_hz == 1900.0]
    assert len(rearm) == 1 and rearm[0].t > 5.5 and rearm[0].duration_s == pytest.approx(0.2)
    assert played.states(body_keys.FALL)[-1][1].alarms == 1


def test_fall_trials_score_falls_and_things_that_are_not(tmp_path):
    ours = CONFIG.replace(fall_alarm=CONFIG.fall_alarm.__class__(rule="ours"))
    chosen = [s for s in falls.scenarios(ours, 3, seed=5) if s.kind in ("sideways", "sits down", "bends forward")]
    results = [falls.run_scenario(ours, "tank", s, seed=i) for i, s in enumerate(chosen[:2])]
    summary = falls.summarise(results)
    assert summary["false_alarms"] == 0
    assert summary["detected"] == sum(r.scenario.fall for r in results)


def test_raises_move_the_car_once_each_and_each_move_is_rearmed_with_a_beep():
    scenario = postures.scenarios(CONFIG.replace(posture_control=CONFIG.posture_control.__class__(rule="ours")),
                                  "mecanum", 2, seed=3)[0]
    config = CONFIG.replace(posture_control=CONFIG.posture_control.__class__(rule="ours"))
    result = postures.run_scenario(config, "mecanum", scenario, seed=3)
    assert result.score() == {"gestures": 2, "correct": 2, "wrong": 0, "missed": 0}
    assert result.rearm_beeps == 2
    assert [limb for _, limb in result.moves] == [r.limb for r in scenario.raises]


def test_person_following_keeps_its_distance_and_stops_when_the_person_leaves():
    walk = following.walks(CONFIG, 1, seed=2)[0]
    path = [p for p in walk.person["path"] if p[0] <= 14.0]  # the first legs, then through a door
    last = path[-1]
    short = following.Walk({**walk.person, "path": path}, last[0], last[0] + 3.05)
    side = math.atan2(last[2] - path[-2][2], last[1] - path[-2][1]) + math.pi / 2
    path.append([last[0] + 0.05, last[1] + 30 * math.cos(side), last[2] + 30 * math.sin(side)])
    result = following.run_walk(CONFIG, "mecanum", short, seed=2)
    errors = np.array(result.errors)
    assert np.sqrt(np.mean(errors ** 2)) < 0.3  # the first legs, with the car catching up (60 s walks: <= 0.15)
    assert result.min_distance_m > 0.8 and result.collisions == 0
    assert result.stop_after_leaving_s is not None and result.stop_after_leaving_s <= 0.5


def test_clothing_scenarios_alternate_the_two_people_and_change_the_light():
    scenario = clothing.scenarios(CONFIG, "mecanum", 1, seed=4)[0]
    assert len(scenario.raises) == 4 and len(scenario.other_raises) == 2
    assert scenario.controller["shirt"] != scenario.other["shirt"]
    assert scenario.light[1] < 0.85 or scenario.light[1] > 1.2
    assert all(r.t < scenario.light[0] for r in scenario.other_raises)


def test_fall_alarm_on_a_video_with_no_robot_prints_the_alarm(tmp_path):
    """``roverbt run fall-alarm --camera VIDEO --backend none``: the buzzer and chassis commands are printed."""
    import subprocess
    import sys

    import cv2

    from roverbt.common.camera_model import CameraModel
    from roverbt.common.camera_tilt import CAMERA_TILT_SERVO, PERSON_VIEW_POSITION
    from roverbt.hardware.sim.backend import SimCar

    world = people_world(CONFIG)
    car = SimCar(world, "mecanum", CameraModel(), start_jitter=False)
    car.servos.move({CAMERA_TILT_SERVO: PERSON_VIEW_POSITION}, 0.0)
    x, y = place(world, CONFIG, 2.2)
    car.add_person({"path": [[0.0, x, y, facing_car(world)], [0.8, x, y, facing_car(world)],
                             [1.6, x, y, facing_car(world) + 90.0]],
                    "poses": [[0.0, "standing", 0.0], [0.8, "lying", 0.8]]})
    path = tmp_path / "fall.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 15, (640, 480))
    if not writer.isOpened():
        pytest.skip("OpenCV here cannot write MJPG video")
    for i in range(60):
        car.time = i / 15
        writer.write(cv2.cvtColor(car.render(), cv2.COLOR_RGB2BGR))
    writer.release()
    run = subprocess.run([sys.executable, "-m", "roverbt.cli", "run", "fall-alarm", "--camera", str(path),
                          "--backend", "none", "--rule", "ours", "--no-view"], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "buzzer 1000 Hz 0.10 s on, 0.10 s off, x10" in run.stderr
    assert "drive vx=+0.200" in run.stderr and "drive vx=-0.200" in run.stderr
