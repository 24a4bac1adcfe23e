"""The body-driven modes' trees on mocked pose blackboards: every rule's edges (block boundaries, priorities, the
latch and its re-arm, a lost person) and that a preempted alarm or move leaves the car stopped."""

from __future__ import annotations

import math

import numpy as np
import py_trees
import pytest
from body_poses import pose

from roverbt.actions.body import keys as body_keys
from roverbt.common import keys
from roverbt.perception.human.body_pose import TorsoColour
from roverbt.perception.human.results import frozen_array
from roverbt.testing import TreeHarness

DT = 1.0 / 30.0
RAISE_S = 0.5  # the modes first raise the camera (0.5 s)


def settle(h: TreeHarness) -> None:
    h.tick(n=round(RAISE_S / DT) + 1)


def frames(h: TreeHarness, poses: list, colour: tuple | None = None) -> None:
    """Posts ``poses`` as consecutive pose frames (15 Hz: one every other tick); None is a frame without a person."""
    for p in poses:
        stamp = h.now
        h.set(keys.POSE, p, stamp)
        if colour is not None:
            patch = frozen_array(colour)
            h.set(keys.TORSO_COLOUR, None if p is None else TorsoColour(patch, patch), stamp)
        h.tick(n=2)


def _read(key: keys.Key):
    client = py_trees.blackboard.Client(name="test reader")
    client.register_key(key=key.path, access=py_trees.common.Access.READ)
    return client.get(key.path).value


UP, DOWN = pose(), pose(lying=True)
LOW = pose(shift_y=160)  # standing low in the image: the vendor's rule takes it for fallen


# --- fall alarm ------------------------------------------------------------------------------------------------

def test_a_block_with_two_fallen_frames_sounds_the_alarm_while_the_car_rocks_five_times():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [LOW, LOW, UP])
    t0 = h.now
    h.tick(n=round(2.5 / DT))
    alarm = [b for b in h.buzzer.beeps if b.frequency_hz == 1000.0]
    assert len(alarm) == 10 and all(b.duration_s == pytest.approx(0.1) for b in alarm)
    assert [round(b.t - alarm[0].t, 3) for b in alarm] == [round(0.2 * i, 3) for i in range(10)]
    assert alarm[0].t == pytest.approx(t0 - DT, abs=DT + 1e-9)
    moving = [c[0] for c in h.commands if c[0] != 0.0]
    flips = [i for i in range(1, len(moving)) if np.sign(moving[i]) != np.sign(moving[i - 1])]
    assert set(np.round(moving, 3)) == {0.2, -0.2} and moving[0] > 0 and len(flips) == 9  # five times forth and back
    assert h.last_command == (0.0, 0.0, 0.0)
    assert _read(body_keys.FALL).alarms == 1 and _read(body_keys.FALL).alarmed


def test_the_alarm_is_latched_until_a_block_with_the_person_up_rearms_it_with_one_beep():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [LOW, LOW, LOW])
    h.tick(n=round(2.2 / DT))
    frames(h, [LOW] * 9)  # still down: no second alarm
    assert _read(body_keys.FALL).alarms == 1
    frames(h, [LOW, UP, UP])  # one fallen frame of three: up again
    rearm = [b for b in h.buzzer.beeps if b.frequency_hz == 1900.0]
    assert len(rearm) == 1 and rearm[0].duration_s == pytest.approx(0.2)
    assert not _read(body_keys.FALL).alarmed
    frames(h, [LOW, LOW, UP])  # a new fall alarms again
    assert _read(body_keys.FALL).alarms == 2


def test_fallen_frames_split_across_two_blocks_do_not_alarm():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [UP, UP, LOW, LOW, UP, UP])
    assert _read(body_keys.FALL).alarms == 0
    assert not [b for b in h.buzzer.beeps if b.frequency_hz == 1000.0]


def test_frames_without_a_person_do_not_count_towards_a_block():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [LOW, None, None, LOW])
    assert _read(body_keys.FALL).block == (2, 2)
    frames(h, [UP])
    assert _read(body_keys.FALL).alarms == 1


def test_frames_during_the_alarm_are_dropped():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [LOW, LOW, LOW])
    frames(h, [UP] * 6)  # while it rocks: would re-arm if they counted
    watch = _read(body_keys.FALL)
    assert watch.rearms == 0 and watch.dropped >= 5


def alarm_beeps(h: TreeHarness) -> int:
    return len([b for b in h.buzzer.beeps if b.frequency_hz == 1000.0])


def test_our_rule_judges_how_the_body_lies_not_where_it_is_in_the_image():
    vendor = TreeHarness("fall-alarm")
    settle(vendor)
    frames(vendor, [LOW, LOW, LOW])
    assert alarm_beeps(vendor) == 10
    ours = TreeHarness("fall-alarm", fall_alarm={"rule": "ours"})  # (a harness clears the blackboard)
    settle(ours)
    frames(ours, [LOW, LOW, LOW])
    assert alarm_beeps(ours) == 0
    frames(ours, [DOWN, DOWN, UP])
    assert alarm_beeps(ours) == 10


def test_stopping_the_tree_during_the_alarm_stops_the_car_and_silences_the_buzzer():
    h = TreeHarness("fall-alarm")
    settle(h)
    frames(h, [LOW, LOW, LOW])
    h.tick(n=5)
    assert h.last_command != (0.0, 0.0, 0.0)
    h.shutdown()
    assert h.last_command == (0.0, 0.0, 0.0)
    assert h.buzzer.sounding(h.now) is None and h.buzzer.sounding(h.now + 0.5) is None


# --- posture control --------------------------------------------------------------------------------------------

MOVES = {
    ("mecanum", "left_arm"): (0.0, -0.3, 0.0), ("mecanum", "right_arm"): (0.0, 0.3, 0.0),
    ("tank", "left_arm"): (0.0, 0.0, -0.5), ("tank", "right_arm"): (0.0, 0.0, 0.5),
    ("mecanum", "left_leg"): (0.3, 0.0, 0.0), ("tank", "right_leg"): (-0.3, 0.0, 0.0),
    ("ackermann", "left_leg"): (0.3, 0.0, 0.0), ("ackermann", "right_leg"): (-0.3, 0.0, 0.0),
}


def moving(h: TreeHarness) -> list[tuple[float, float, float]]:
    return [c for c in h.commands if any(c)]


@pytest.mark.parametrize(("chassis", "limb"), sorted(MOVES))
def test_a_limb_raised_in_three_of_four_frames_moves_the_car_once(chassis, limb):
    h = TreeHarness("posture-control", chassis=chassis)
    settle(h)
    frames(h, [pose(limb), pose(), pose(limb), pose(limb)])
    h.tick(n=round(1.5 / DT))
    commands = moving(h)
    assert set(commands) == {MOVES[chassis, limb]}
    assert len(commands) * DT == pytest.approx(1.0, abs=DT + 1e-9)
    assert h.last_command == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("limb", ["left_arm", "right_arm"])
def test_an_ackermann_car_circles_at_full_lock_for_an_arm(limb):
    h = TreeHarness("posture-control", chassis="ackermann")
    settle(h)
    frames(h, [pose(limb)] * 4)
    h.tick(n=round(12.5 / DT))
    commands = set(moving(h))
    assert len(commands) == 1
    vx, vy, wz = commands.pop()
    assert vx == pytest.approx(0.15) and vy == 0.0
    radius = vx / abs(wz)
    assert radius == pytest.approx(0.213 / math.tan(math.radians(37.0)), rel=1e-3)
    assert (wz < 0) == (limb == "left_arm")  # the left arm to the car's right
    assert len(moving(h)) * DT == pytest.approx(11.9, abs=DT + 1e-9)


def test_two_raised_frames_of_four_or_a_raise_split_across_blocks_move_nothing():
    h = TreeHarness("posture-control")
    settle(h)
    frames(h, [pose("left_arm"), pose(), pose("left_arm"), pose()])
    frames(h, [pose(), pose(), pose("left_arm"), pose("left_arm"), pose("left_arm"), pose()])
    h.tick(n=30)
    assert moving(h) == []
    assert _read(body_keys.POSTURE).phase == "armed"


def test_the_left_arm_comes_first_then_the_right_arm_then_the_legs():
    h = TreeHarness("posture-control")
    settle(h)
    frames(h, [pose("right_arm", "left_leg", "right_leg")] * 4)
    h.tick(n=40)
    assert set(moving(h)) == {(0.0, 0.3, 0.0)}  # the right arm
    everything = TreeHarness("posture-control")
    settle(everything)
    frames(everything, [pose("left_arm", "right_arm", "left_leg", "right_leg")] * 4)
    everything.tick(n=40)
    assert set(moving(everything)) == {(0.0, -0.3, 0.0)}


def test_after_a_move_it_is_latched_until_the_limb_is_down_then_one_beep_rearms_it():
    h = TreeHarness("posture-control")
    settle(h)
    frames(h, [pose("left_arm")] * 4)
    frames(h, [pose("left_arm")] * 16)  # during the move (dropped), then still raised: latched
    assert len(moving(h)) * DT == pytest.approx(1.0, abs=DT + 1e-9)
    assert _read(body_keys.POSTURE).phase == "latched"
    assert not [b for b in h.buzzer.beeps if b.frequency_hz == 1900.0]
    frames(h, [pose("left_arm"), pose("left_arm"), pose(), pose()])  # raised in 2 of 4: not down yet
    assert _read(body_keys.POSTURE).phase == "latched"
    frames(h, [pose("left_arm"), pose(), pose(), pose()])  # at most 1 of 4: down
    beeps = [b for b in h.buzzer.beeps if b.frequency_hz == 1900.0]
    assert len(beeps) == 1 and beeps[0].duration_s == pytest.approx(0.2)
    assert _read(body_keys.POSTURE).phase == "armed"
    frames(h, [pose("right_leg")] * 4)
    h.tick(n=40)
    assert (-0.3, 0.0, 0.0) in moving(h)


def test_a_raise_of_another_limb_while_latched_moves_nothing():
    h = TreeHarness("posture-control")
    settle(h)
    frames(h, [pose("left_arm")] * 4)
    h.tick(n=40)
    frames(h, [pose("left_arm", "right_leg")] * 8)
    h.tick(n=40)
    assert set(moving(h)) == {(0.0, -0.3, 0.0)}


@pytest.mark.parametrize(("rule", "move"), [("vendor", (0.0, 0.3, 0.0)), ("ours", (0.0, -0.3, 0.0))])
def test_our_rule_undoes_the_models_left_right_swap(rule, move):
    h = TreeHarness("posture-control", posture_control={"rule": rule})
    settle(h)
    frames(h, [pose("left_arm", swap=True)] * 4)  # the person's left arm, named right by the model
    h.tick(n=40)
    assert set(moving(h)) == {move}  # the vendor's rule moves the wrong way


def test_stopping_the_tree_during_a_move_stops_the_car():
    h = TreeHarness("posture-control")
    settle(h)
    frames(h, [pose("left_leg")] * 4)
    h.tick(n=3)
    assert h.last_command == (0.3, 0.0, 0.0)
    h.shutdown()
    assert h.last_command == (0.0, 0.0, 0.0)


# --- clothing-colour control ----------------------------------------------------------------------------------

RED, BLUE = (196.0, 48.0, 40.0), (40.0, 70.0, 180.0)


def calibrated(rule: str = "vendor", swap: bool = False) -> TreeHarness:
    h = TreeHarness("clothing-control", clothing_control={"rule": rule})
    settle(h)
    frames(h, [pose(akimbo=True, swap=swap)] * 6, RED)  # more than 5 in a row: locked
    return h


@pytest.mark.parametrize("rule", ["vendor", "ours"])
def test_hands_on_hips_lock_the_colour_with_a_beep_and_lowering_them_starts_control(rule):
    h = calibrated(rule)
    watch = _read(body_keys.CLOTHING)
    assert watch.phase == "calibrating" and watch.colour == pytest.approx(RED) and watch.calibrations == 1
    beeps = [b for b in h.buzzer.beeps if b.frequency_hz == 1900.0]
    assert len(beeps) == 1 and beeps[0].duration_s == pytest.approx(0.2)
    frames(h, [pose()] * 5, RED)
    assert _read(body_keys.CLOTHING).phase == "calibrating"  # five are not more than five
    frames(h, [pose()], RED)
    assert _read(body_keys.CLOTHING).phase == "controlling"


def test_five_hands_on_hips_frames_in_a_row_are_not_enough():
    h = TreeHarness("clothing-control")
    settle(h)
    frames(h, [pose(akimbo=True)] * 5 + [pose()] + [pose(akimbo=True)] * 5, RED)
    assert _read(body_keys.CLOTHING).phase == "uncalibrated" and not h.buzzer.beeps


@pytest.mark.parametrize("rule", ["vendor", "ours"])
def test_only_the_person_in_the_locked_colour_moves_the_car(rule):
    h = calibrated(rule)
    frames(h, [pose()] * 6, RED)
    frames(h, [pose("left_leg")] * 8, BLUE)  # someone else
    h.tick(n=40)
    assert moving(h) == [] and _read(body_keys.CLOTHING).ignored_frames == 8
    frames(h, [pose("left_leg")] * 4, RED)
    h.tick(n=40)
    assert set(moving(h)) == {(0.3, 0.0, 0.0)}


@pytest.mark.parametrize(("rule", "obeyed"), [("vendor", False), ("ours", True)])
def test_our_colour_match_survives_dimmer_light_and_the_vendors_does_not(rule, obeyed):
    h = calibrated(rule)
    frames(h, [pose()] * 6, RED)
    frames(h, [pose("right_leg")] * 4, tuple(0.7 * c for c in RED))
    h.tick(n=40)
    assert bool(moving(h)) is obeyed


def test_the_vendors_signed_angles_miss_hands_on_hips_when_the_model_swaps_sides():
    h = calibrated("vendor", swap=True)
    assert _read(body_keys.CLOTHING).phase == "uncalibrated" and not h.buzzer.beeps


def test_our_rule_calibrates_and_obeys_through_the_models_left_right_swap():
    h = calibrated("ours", swap=True)
    assert len([b for b in h.buzzer.beeps if b.frequency_hz == 1900.0]) == 1
    frames(h, [pose()] * 6, RED)
    frames(h, [pose("left_arm", swap=True)] * 4, RED)
    h.tick(n=40)
    assert set(moving(h)) == {(0.0, -0.3, 0.0)}


# --- person following ---------------------------------------------------------------------------------------------

def follow_state():
    return _read(body_keys.FOLLOW)


def following(registered: bool = True, chassis: str = "mecanum", **settings) -> TreeHarness:
    """The person-following tree with the camera at 412 to register and to follow (the tilt the hand-made poses'
    distances are worked out for; the mode follows with it higher), settled, and with the standing person of
    :func:`pose` registered (2.3 m from the camera) unless ``registered`` is false."""
    h = TreeHarness("person-following", chassis=chassis,
                    person_following={"camera_servo_position": 412, "register_servo_position": 412, **settings})
    settle(h)
    if registered:
        follow(h, pose(), h.config.person_following.register_frames + 6)
        settle(h)  # the camera's second tilt
    return h


def follow(h: TreeHarness, p, n: int) -> None:
    frames(h, [p] * n)


def test_registration_holds_the_car_still_until_the_person_has_stood_still_then_beeps_once():
    h = following(registered=False)
    h.tick(n=10)
    assert moving(h) == [] and follow_state().status == "registering" and not h.buzzer.beeps
    follow(h, pose(), 4)  # not yet still for long enough
    assert follow_state().status == "registering"
    follow(h, pose(), h.config.person_following.register_frames + 2)
    assert follow_state().status == "waiting"
    assert [(b.frequency_hz, b.duration_s) for b in h.buzzer.beeps] == [(1900.0, 0.2)]
    assert moving(h) == []  # the car stood still throughout
    settle(h)
    follow(h, pose(), 20)  # now it follows: 2.3 m from the camera, 0.8 m beyond the set-point
    state = follow_state()
    assert state.status == "following" and state.distance_m == pytest.approx(2.3, abs=0.03)
    assert h.last_command[0] > 0.1 and h.last_command[2] == pytest.approx(0.0, abs=1e-6)
    assert len(h.buzzer.beeps) == 1


def test_registration_backs_away_slowly_from_a_person_too_near_to_see_whole_for_a_while_at_most():
    h = following(registered=False)
    follow(h, pose(shift_y=60), 20)  # the feet below the frame's bottom: nearer than the camera can measure
    assert follow_state().status == "registering" and not h.buzzer.beeps
    assert h.last_command == pytest.approx((-0.1, 0.0, 0.0))
    frames(h, [None] * 3)  # nobody: it stops at once
    assert h.last_command == (0.0, 0.0, 0.0)
    follow(h, pose(shift_y=60), 150)  # 10 s more of a person who never comes whole into view
    backing = [t for t, *c in h.chassis.log if c[0] < 0.0]
    assert backing[-1] - backing[0] <= 8.0 + 0.5 and h.last_command == (0.0, 0.0, 0.0)
    still = following(registered=False, back_off=False)
    follow(still, pose(shift_y=60), 20)
    assert moving(still) == []


def test_following_waits_without_a_person_and_drives_towards_one_beyond_the_set_point():
    h = following()
    frames(h, [None] * 5)  # registered, and then nobody
    h.tick(n=10)
    assert moving(h) == [] and follow_state().status == "waiting"
    follow(h, pose(), 20)
    state = follow_state()
    assert state.status == "following" and state.distance_m == pytest.approx(2.3, abs=0.03)
    assert h.last_command[0] > 0.1 and h.last_command[2] == pytest.approx(0.0, abs=1e-6)


def test_following_turns_towards_a_person_to_the_left():
    h = following()
    follow(h, pose(shift_x=-150, shift_y=20), 10)  # left of the image's centre, near the set-point
    assert follow_state().bearing_rad > 0.2
    assert h.last_command[2] > 0.2


def test_following_holds_still_at_the_set_point_and_never_drives_at_a_person_too_close():
    h = following()
    near_set_point = pose(scale=1.5, shift_y=-10)  # the torso half as tall again: 1.5 m
    follow(h, near_set_point, 30)
    assert follow_state().distance_m == pytest.approx(1.5, abs=0.03)
    assert abs(h.last_command[0]) < 0.05
    near = following(back_off=False)
    follow(near, pose(scale=2.6, shift_y=-40), 20)  # the torso fills the frame: well inside the safety distance
    assert follow_state().distance_m < 0.9 and follow_state().status == "too close"
    assert all(c[0] <= 0.0 for c in near.commands) and near.last_command[0] == 0.0


@pytest.mark.parametrize("chassis", ["mecanum", "ackermann"])
def test_backing_off_from_a_person_to_the_left_turns_the_car_to_face_them(chassis):
    h = following(chassis=chassis)
    follow(h, pose(scale=1.8, shift_x=-120), 20)  # nearer than the set-point, left of the image's centre
    vx, _, wz = h.last_command
    assert vx < 0.0 and wz > 0.1  # the turn rate asked is the same backing up (the base steers for it)


def test_following_backs_off_from_a_person_too_close():
    h = following()
    follow(h, pose(scale=2.6, shift_y=-40), 20)
    assert h.last_command[0] <= -0.1 + 1e-9


def test_following_stops_when_the_person_is_lost():
    h = following()
    follow(h, pose(), 20)
    assert h.last_command[0] > 0.1
    lost_at = h.now
    frames(h, [None] * 10)
    stops = [t for t, *c in h.chassis.log if t > lost_at and not any(c)]
    assert stops and stops[0] - lost_at <= DT + 1e-9  # a frame without the person: stopped at the next tick
    assert h.last_command == (0.0, 0.0, 0.0) and follow_state().status == "lost"


def test_following_stops_when_pose_frames_stop_coming():
    h = following()
    follow(h, pose(), 20)
    assert h.last_command[0] > 0.1
    last_frame = h.now - 2 * DT
    h.tick(n=10)  # the worker has stalled: no new frame
    stops = [t for t, *c in h.chassis.log if t > last_frame and not any(c)]
    lost_s = h.config.person_following.lost_s
    assert stops and lost_s < stops[0] - last_frame <= lost_s + 2 * DT
    assert h.last_command == (0.0, 0.0, 0.0) and follow_state().status == "lost"


def test_the_vendor_law_does_nothing_within_its_dead_band_and_full_speed_outside_it():
    h = following(rule="vendor")
    follow(h, pose(scale=1.55, shift_y=-10), 10)  # 1.45 m: inside 1.5 +- 0.15
    assert h.last_command[0] == 0.0
    follow(h, pose(), 10)  # 2.3 m: 80 cm out -> 8 m/s asked, 0.4 given
    assert h.last_command[0] == pytest.approx(0.4)


def test_stopping_the_tree_while_following_stops_the_car():
    h = following()
    follow(h, pose(), 20)
    assert h.last_command[0] > 0.0
    h.shutdown()
    assert h.last_command == (0.0, 0.0, 0.0)


def test_stopping_the_tree_while_registering_leaves_the_car_stopped():
    h = following(registered=False)
    follow(h, pose(), 6)
    h.shutdown()
    assert h.last_command == (0.0, 0.0, 0.0) and moving(h) == []


def test_our_rule_sees_a_knee_raised_towards_the_camera_that_the_vendors_ratio_misses():
    from body_poses import pose as make

    from roverbt.perception.body import landmarks as lm
    from roverbt.perception.body.posture import lifted_legs, raised_limbs

    raised = make()
    points = np.array(raised.points_px)
    points[lm.LEFT_KNEE], points[lm.LEFT_ANKLE] = (345, 300), (345, 330)  # foreshortened: the shank looks short
    assert raised_limbs(points)[2] is False  # hip-ankle / ankle-knee = 2.8
    assert lifted_legs(points) == (True, False)
    assert lifted_legs(make().points_px) == (False, False)
    points[lm.LEFT_ANKLE] = (345, 380)  # 40 px up on a 120 px torso: not off the floor yet
    assert lifted_legs(points) == (False, False)


def test_our_rule_judges_no_limb_of_a_body_partly_out_of_the_frame():
    from body_poses import pose as make

    from roverbt.perception.body.posture import raised_limbs_ours

    assert raised_limbs_ours(make("left_leg").points_px, 640) == (False, False, True, False)
    at_edge = make("left_leg", shift_x=300)  # the left side past the frame's right edge
    assert raised_limbs_ours(at_edge.points_px, 640) == (False, False, False, False)
    h = TreeHarness("posture-control", posture_control={"rule": "ours"})
    settle(h)
    frames(h, [at_edge] * 8)
    h.tick(n=40)
    assert moving(h) == []
