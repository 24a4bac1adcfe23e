"""Body features on hand-built MediaPipe Pose landmark arrays: fall, posture, akimbo, clothing colour, distance.

Standing and lying people are built from 3-D joints in the car frame (x forward, y left, z up) and projected with
the camera model, so the geometry is exact and no MediaPipe is needed.
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roverbt.common.camera_model import CameraModel
from roverbt.perception.body import akimbo as ak
from roverbt.perception.body import landmarks as lm
from roverbt.perception.body.clothing import (
    colour_distance,
    colour_match,
    torso_colour,
    vendor_colour_match,
    vendor_torso_colour,
)
from roverbt.perception.body.distance import (
    CONTACT_HEIGHTS_M,
    FEET_CUT_OFF_PX,
    STILL_FRAMES,
    PersonDistance,
    bearing_rad,
    feet_distance_m,
)
from roverbt.perception.body.fall import (
    VENDOR_FALL_MARGIN_PX,
    body_axis_deg,
    hip_height_m,
    ours_fallen,
    vendor_fallen,
)
from roverbt.perception.body.posture import LIMBS, limb_ratios, raised_limbs
from roverbt.perception.human.results import PoseLandmarks

CAMERA = replace(CameraModel(), pitch_deg=-13.9)  # raised to watch people: about 14 degrees up
SHOULDER_Z, HIP_Z = 1.385, 0.90  # a 1.7 m person's (the simulator's proportions)


# --- building people ------------------------------------------------------------------------------------------

def standing_joints(x: float, y: float, shoulder_z: float = SHOULDER_Z) -> np.ndarray:
    """(33, 3) car-frame joints of a 1.7 m person standing at (x, y), facing the car, arms hanging (shoulders at
    ``shoulder_z``).

    The person's left is the car's right (-y): a person facing the camera shows their left on the image's right.
    """
    j = np.zeros((33, 3))

    def both(left: int, dx: float, half: float, z: float) -> None:
        j[left] = (x + dx, y - half, z)
        j[lm.MIRROR[left]] = (x + dx, y + half, z)

    j[lm.NOSE] = (x - 0.1, y, 1.60)
    for i, half in ((lm.LEFT_EYE_INNER, 0.015), (lm.LEFT_EYE, 0.03), (lm.LEFT_EYE_OUTER, 0.045)):
        both(i, -0.08, half, 1.63)
    both(lm.LEFT_EAR, 0.0, 0.07, 1.62)
    both(lm.MOUTH_LEFT, -0.09, 0.025, 1.56)
    both(lm.LEFT_SHOULDER, 0.0, 0.17, shoulder_z)
    both(lm.LEFT_ELBOW, 0.0, 0.19, 1.10)
    both(lm.LEFT_WRIST, 0.0, 0.20, 0.85)
    for i in (lm.LEFT_PINKY, lm.LEFT_INDEX, lm.LEFT_THUMB):
        both(i, -0.02, 0.20, 0.78)
    both(lm.LEFT_HIP, 0.0, 0.085, HIP_Z)
    both(lm.LEFT_KNEE, 0.0, 0.09, 0.48)
    both(lm.LEFT_ANKLE, 0.0, 0.09, 0.095)
    both(lm.LEFT_HEEL, 0.04, 0.09, 0.05)
    # The toes where MediaPipe places those of a person facing the camera: on the ray that meets the plane
    # CONTACT_HEIGHTS_M up at the ankles' distance (the drawn person's toes are 15 cm nearer and 2 cm up).
    both(lm.LEFT_FOOT_INDEX, 0.0, 0.10, CONTACT_HEIGHTS_M[lm.LEFT_FOOT_INDEX])
    return j


# Heights above the floor of a person lying on the back (joint centres; 0.1 m where not listed).
_LYING_Z = {lm.NOSE: 0.2, lm.LEFT_EYE: 0.18, lm.RIGHT_EYE: 0.18, lm.MOUTH_LEFT: 0.17, lm.MOUTH_RIGHT: 0.17,
            lm.LEFT_WRIST: 0.05, lm.RIGHT_WRIST: 0.05, lm.LEFT_ANKLE: 0.07, lm.RIGHT_ANKLE: 0.07,
            lm.LEFT_HEEL: 0.03, lm.RIGHT_HEEL: 0.03, lm.LEFT_FOOT_INDEX: 0.12, lm.RIGHT_FOOT_INDEX: 0.12}


def lying_joints(x: float, y: float) -> np.ndarray:
    """(33, 3) a person lying on the back across the view, hips at (x, y) 0.1 m up, head to the car's left."""
    j = standing_joints(0.0, 0.0)
    z = np.array([_LYING_Z.get(i, 0.1) for i in range(33)])
    return np.column_stack([x + j[:, 1], y + (j[:, 2] - HIP_Z), z])


def mediapipe_world(joints: np.ndarray) -> np.ndarray:
    """MediaPipe's world landmarks for car-frame joints seen from the car: metres from the hips' midpoint, x to
    the image's right (car -y), y down (car -z), z away from the camera (car x)."""
    rel = joints - (joints[lm.LEFT_HIP] + joints[lm.RIGHT_HIP]) / 2.0
    return np.column_stack([-rel[:, 1], -rel[:, 2], rel[:, 0]])


def pose_of(joints: np.ndarray, camera: CameraModel = CAMERA, visibility: np.ndarray | None = None,
            scale: float = 1.0) -> PoseLandmarks:
    """The PoseLandmarks a perfect detector would give for the joints, in a frame ``scale`` times the camera's."""
    px, _ = camera.points_to_pixels(joints)
    size = (round(camera.width * scale), round(camera.height * scale))
    vis = np.ones(33) if visibility is None else visibility
    norm = np.column_stack([px / [camera.width, camera.height], np.zeros(33)])
    return PoseLandmarks(size, px * scale, norm, vis, mediapipe_world(joints))


def rotated_world(axis_deg: float) -> np.ndarray:
    """World landmarks whose hips-to-shoulders axis leans ``axis_deg`` from up (towards the image's right)."""
    w = np.zeros((33, 3))
    a = math.radians(axis_deg)
    for shoulder, side in ((lm.LEFT_SHOULDER, 1.0), (lm.RIGHT_SHOULDER, -1.0)):
        w[shoulder] = (0.5 * math.sin(a) + side * 0.17 * math.cos(a), -0.5 * math.cos(a) + side * 0.17 * math.sin(a),
                       0.0)
    w[lm.LEFT_HIP], w[lm.RIGHT_HIP] = (0.085, 0.0, 0.0), (-0.085, 0.0, 0.0)
    return w


# --- landmarks ------------------------------------------------------------------------------------------------

def test_mirror_swaps_each_left_landmark_with_its_right_twin():
    assert len(lm.MIRROR) == 33
    assert all(lm.MIRROR[lm.MIRROR[i]] == i for i in range(33))
    assert lm.MIRROR[lm.NOSE] == lm.NOSE
    pairs = [(1, 4), (2, 5), (3, 6), (7, 8), (9, 10), (11, 12), (13, 14), (15, 16), (17, 18), (19, 20), (21, 22),
             (23, 24), (25, 26), (27, 28), (29, 30), (31, 32)]
    for left, right in pairs:
        assert (lm.MIRROR[left], lm.MIRROR[right]) == (right, left)
    points = np.arange(66.0).reshape(33, 2)
    swapped = lm.mirrored(points)
    assert np.array_equal(swapped[lm.LEFT_WRIST], points[lm.RIGHT_WRIST])
    assert np.array_equal(swapped[lm.NOSE], points[lm.NOSE])
    assert np.array_equal(lm.mirrored(swapped), points)


# --- posture (vendor joint_distance) -----------------------------------------------------------------------------

def _limbs(arm_ratio: float = 4.0, leg_ratio: float = 4.0) -> np.ndarray:
    """A 2-D body whose four limbs have the given vendor ratios (before rounding)."""
    p = np.zeros((33, 2))
    for shoulder, elbow, wrist, hip, knee, ankle, x in (
            (lm.LEFT_SHOULDER, lm.LEFT_ELBOW, lm.LEFT_WRIST, lm.LEFT_HIP, lm.LEFT_KNEE, lm.LEFT_ANKLE, 360.0),
            (lm.RIGHT_SHOULDER, lm.RIGHT_ELBOW, lm.RIGHT_WRIST, lm.RIGHT_HIP, lm.RIGHT_KNEE, lm.RIGHT_ANKLE, 280.0)):
        p[hip] = (x, 250.0)
        p[shoulder] = (x, 150.0)  # 100 px above the hip
        p[wrist] = (x + 100.0 / math.sqrt(arm_ratio), 250.0)  # |hip - wrist|^2 = 100^2 / ratio
        p[elbow] = (x + 20.0, 200.0)
        p[knee] = (x, 350.0)
        p[ankle] = (x, 350.0 + 100.0 / (math.sqrt(leg_ratio) - 1.0))  # |hip - ankle| = sqrt(ratio) |ankle - knee|
    return p


def test_limb_ratios_are_the_vendors_rounded_to_a_tenth():
    assert limb_ratios(_limbs(4.0, 4.0)) == (4.0, 4.0, 4.0, 4.0)
    assert limb_ratios(_limbs(0.96, 2.26)) == (1.0, 1.0, 2.3, 2.3)
    assert limb_ratios(_limbs(0.94, 1.94)) == (0.9, 0.9, 1.9, 1.9)


@pytest.mark.parametrize(("arm_ratio", "raised"), [(4.0, False), (1.0, False), (0.96, False), (0.94, True),
                                                   (0.2, True)])
def test_an_arm_is_raised_below_a_rounded_ratio_of_one(arm_ratio, raised):
    assert raised_limbs(_limbs(arm_ratio=arm_ratio))[:2] == (raised, raised)


@pytest.mark.parametrize(("leg_ratio", "raised"), [(4.0, False), (2.0, False), (1.96, False), (1.94, True),
                                                   (1.3, True)])
def test_a_leg_is_raised_below_a_rounded_ratio_of_two(leg_ratio, raised):
    assert raised_limbs(_limbs(leg_ratio=leg_ratio))[2:] == (raised, raised)


def test_each_limb_is_judged_on_its_own():
    p = _limbs()
    p[lm.RIGHT_WRIST] = (280.0, 20.0)  # the right arm up
    p[lm.LEFT_ANKLE] = p[lm.LEFT_KNEE] + (40.0, -60.0)  # the left foot drawn up beside the knee
    assert dict(zip(LIMBS, raised_limbs(p), strict=True)) == {
        "left_arm": False, "right_arm": True, "left_leg": True, "right_leg": False}


def test_zero_denominators_give_inf_and_nothing_raised():
    p = _limbs()
    p[lm.LEFT_WRIST] = p[lm.LEFT_HIP]
    p[lm.RIGHT_ANKLE] = p[lm.RIGHT_KNEE]
    r = limb_ratios(p)
    assert r[0] == math.inf and r[3] == math.inf
    assert raised_limbs(p) == (False, False, False, False)
    assert raised_limbs(np.zeros((33, 2))) == (False, False, False, False)
    p = _limbs()
    p[lm.LEFT_ANKLE] = p[lm.LEFT_HIP]  # ratio 0: the vendor's 0 < r excludes it
    assert limb_ratios(p)[2] == 0.0 and not raised_limbs(p)[2]


# --- akimbo ---------------------------------------------------------------------------------------------------

def _arms(left_elbow, left_wrist, right_elbow, right_wrist) -> np.ndarray:
    """A person facing the camera (their left on the image's right), shoulders at rows 100, hips at 250."""
    p = np.zeros((33, 2))
    p[lm.LEFT_SHOULDER], p[lm.RIGHT_SHOULDER] = (360.0, 100.0), (280.0, 100.0)
    p[lm.LEFT_HIP], p[lm.RIGHT_HIP] = (345.0, 250.0), (295.0, 250.0)
    p[lm.LEFT_ELBOW], p[lm.LEFT_WRIST] = left_elbow, left_wrist
    p[lm.RIGHT_ELBOW], p[lm.RIGHT_WRIST] = right_elbow, right_wrist
    return p


def _mirror_x(point: tuple[float, float]) -> tuple[float, float]:
    return 640.0 - point[0], point[1]


AKIMBO_ELBOW, AKIMBO_WRIST = (430.0, 160.0), (393.0, 231.0)
HANGING_ELBOW, HANGING_WRIST = (368.0, 175.0), (372.0, 245.0)
RAISED_ELBOW, RAISED_WRIST = (395.0, 40.0), (415.0, -25.0)
AKIMBO = _arms(AKIMBO_ELBOW, AKIMBO_WRIST, _mirror_x(AKIMBO_ELBOW), _mirror_x(AKIMBO_WRIST))


def _side_view_elbow_across() -> np.ndarray:
    """Shoulders almost overlapping (the body side-on), the left one on the image's left, the left arm bent out
    to the image's right: every other condition holds, but the elbow is on the other side of the centre line."""
    p = AKIMBO.copy()
    p[lm.LEFT_SHOULDER], p[lm.RIGHT_SHOULDER] = (314.0, 98.0), (317.0, 97.0)
    p[lm.LEFT_ELBOW], p[lm.LEFT_WRIST] = (431.0, 135.0), (379.0, 235.0)
    return p


def test_arm_angles_are_the_vendors_signed_truncated_angles():
    a0, a1, a2, a3 = ak.arm_angles(AKIMBO)
    assert (a0, a1, a2, a3) == (-103, -19, 103, 19)
    assert all(isinstance(a, int) for a in (a0, a1, a2, a3))
    # int() truncates towards zero: -103.1 is -103, not -104.
    v1 = AKIMBO[lm.LEFT_SHOULDER] - AKIMBO[lm.LEFT_ELBOW]
    v2 = AKIMBO[lm.LEFT_WRIST] - AKIMBO[lm.LEFT_ELBOW]
    assert -104.0 < ak.signed_angle_deg(v1, v2) < -103.0
    assert ak.signed_angle_deg(np.array([1.0, 0.0]), np.array([0.0, 1.0])) == pytest.approx(90.0)  # y down
    assert ak.arm_angles(np.zeros((33, 2))) == (0, 0, 0, 0)  # the vendor's int(nan) would raise


def test_vendor_akimbo_holds_facing_the_camera_and_fails_on_the_mirrored_array():
    assert ak.vendor_akimbo(AKIMBO)
    assert not ak.vendor_akimbo(lm.mirrored(AKIMBO))  # MediaPipe swapped the sides: the signs flip
    assert ak.akimbo(AKIMBO) and ak.akimbo(lm.mirrored(AKIMBO))


def test_vendor_akimbo_bounds_are_exclusive():
    # Shoulder angle 10.x truncates to 10, outside 10 < a1 < 30: rotate the left wrist about the shoulder.
    shoulder, hip = AKIMBO[lm.LEFT_SHOULDER], AKIMBO[lm.LEFT_HIP]
    down = (hip - shoulder) / np.linalg.norm(hip - shoulder)
    for deg, expected in ((10.5, False), (11.5, True)):
        a = math.radians(deg)
        out = np.array([down[0] * math.cos(a) + down[1] * math.sin(a), -down[0] * math.sin(a) + down[1] * math.cos(a)])
        p = AKIMBO.copy()
        p[lm.LEFT_ELBOW] = (410.0, 175.0)  # keeps the elbow's angle clear of its bounds
        p[lm.LEFT_WRIST] = shoulder + 130.0 * out
        assert ak.arm_angles(p)[1] == -int(deg)
        assert ak.vendor_akimbo(p) is expected


@pytest.mark.parametrize(("name", "points"), [
    ("arms hanging", _arms(HANGING_ELBOW, HANGING_WRIST, _mirror_x(HANGING_ELBOW), _mirror_x(HANGING_WRIST))),
    ("arms raised", _arms(RAISED_ELBOW, RAISED_WRIST, _mirror_x(RAISED_ELBOW), _mirror_x(RAISED_WRIST))),
    ("left hand on the hip only", _arms(AKIMBO_ELBOW, AKIMBO_WRIST, _mirror_x(HANGING_ELBOW),
                                        _mirror_x(HANGING_WRIST))),
    ("right hand on the hip only", _arms(HANGING_ELBOW, HANGING_WRIST, _mirror_x(AKIMBO_ELBOW),
                                         _mirror_x(AKIMBO_WRIST))),
    ("hands on the belly, elbows in", _arms((350.0, 180.0), (330.0, 225.0), (290.0, 180.0), (310.0, 225.0))),
    ("wrists far below the hips", _arms((430.0, 230.0), (405.0, 330.0), (210.0, 230.0), (235.0, 330.0))),
    ("wrists in front of the hips, inside the trunk's sides", _arms(AKIMBO_ELBOW, (330.0, 232.0),
                                                                    _mirror_x(AKIMBO_ELBOW), (310.0, 232.0))),
    ("side view, the left elbow across the body's centre line", _side_view_elbow_across()),
    ("elbows bent inwards, hands flicked out", _arms((362.0, 165.0), (400.0, 221.0), (278.0, 165.0),
                                                     (240.0, 221.0))),
])
def test_ours_rejects_other_postures(name, points):
    assert not ak.akimbo(points), name
    assert not ak.akimbo(lm.mirrored(points)), name


def _jittered(seed: int, spread: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = AKIMBO + rng.uniform(-spread, spread, AKIMBO.shape)
    if rng.random() < 0.3:
        p = rng.uniform(-100.0, 700.0, AKIMBO.shape)  # anything at all
    return p


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), spread=st.floats(0.0, 40.0))
def test_ours_does_not_care_which_side_is_called_left(seed, spread):
    p = _jittered(seed, spread)
    assert ak.akimbo(p) == ak.akimbo(lm.mirrored(p))
    flipped = p * [-1.0, 1.0] + [640.0, 0.0]  # the same body in a mirrored image
    assert ak.akimbo(flipped) == ak.akimbo(p)


def test_jittered_akimbo_arrays_cover_both_answers_and_the_vendor_is_not_mirror_safe():
    arrays = [_jittered(seed, 20.0) for seed in range(300)]
    ours = [ak.akimbo(p) for p in arrays]
    assert 30 < sum(ours) < 270  # the property test above sees both answers
    vendor = [(ak.vendor_akimbo(p), ak.vendor_akimbo(lm.mirrored(p))) for p in arrays]
    assert any(a != b for a, b in vendor)


# --- clothing -------------------------------------------------------------------------------------------------

RED, BLUE, GREEN = (196, 48, 40), (40, 70, 180), (50, 140, 60)
GREY, WHITE, BLACK = (120, 120, 120), (230, 230, 230), (30, 30, 30)
SHIRTS = (RED, BLUE, GREEN, GREY, WHITE, BLACK)


def _gain(frame: np.ndarray, gain: float) -> np.ndarray:
    return np.clip(np.round(frame.astype(float) * gain), 0, 255).astype(np.uint8)


def _shirt_frame(shirt: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """A 480x640 frame with a torso quadrilateral in ``shirt`` (with a dark button strip and shading noise), arms
    in skin over its sides and a busy background; and the landmark pixels."""
    rng = np.random.default_rng(sum(shirt))
    frame = rng.integers(0, 256, (480, 640, 3)).astype(np.uint8)
    p = np.zeros((33, 2))
    p[lm.LEFT_SHOULDER], p[lm.RIGHT_SHOULDER] = (380.0, 150.0), (260.0, 150.0)
    p[lm.LEFT_HIP], p[lm.RIGHT_HIP] = (360.0, 330.0), (280.0, 330.0)
    mask = np.zeros((480, 640), dtype=np.uint8)
    cv2.fillPoly(mask, [p[[lm.LEFT_SHOULDER, lm.RIGHT_SHOULDER, lm.RIGHT_HIP, lm.LEFT_HIP]].astype(np.int32)], 1)
    noise = rng.normal(0.0, 6.0, (480, 640, 1))
    torso = np.clip(np.array(shirt, dtype=float) + noise, 0, 255).astype(np.uint8)
    frame[mask.astype(bool)] = torso[mask.astype(bool)]
    frame[150:330, 318:322] = (20, 20, 20)  # buttons down the middle, through the vendor's 2x2 patch
    frame[150:330, 250:275] = (222, 170, 135)  # the arms over the torso's sides
    frame[150:330, 365:390] = (222, 170, 135)
    return frame, p


def test_vendor_patch_is_the_mean_of_a_2x2_patch_at_the_truncated_centre():
    frame = np.zeros((480, 640, 3), dtype=np.uint8)
    p = np.zeros((33, 2))
    p[lm.LEFT_SHOULDER], p[lm.RIGHT_SHOULDER] = (361.0, 101.0), (281.0, 101.0)
    p[lm.LEFT_HIP], p[lm.RIGHT_HIP] = (361.0, 202.0), (280.0, 202.0)  # centre (320.75, 151.5) -> (320, 151)
    frame[150:152, 319:321] = [[(10, 20, 30), (30, 40, 50)], [(50, 60, 70), (70, 80, 90)]]
    assert np.array_equal(vendor_torso_colour(frame, p), [40.0, 50.0, 60.0])


def test_vendor_match_is_a_strict_sum_of_channel_differences():
    assert vendor_colour_match((100, 100, 100), (120, 110, 119))  # 49
    assert not vendor_colour_match((100, 100, 100), (120, 110, 120))  # 50
    assert not vendor_colour_match((100, 100, 100), (100, 100, 100, 0))  # different lengths: 765
    assert vendor_colour_match((100, 100, 100), (130, 100, 100), tolerance=31.0)


@pytest.mark.parametrize("shirt", SHIRTS)
def test_torso_colour_is_the_shirt_not_the_arms_buttons_or_background(shirt):
    frame, p = _shirt_frame(shirt)
    colour = torso_colour(frame, p)
    assert colour is not None
    assert np.abs(colour - shirt).max() <= 3.0
    assert colour_match(colour, shirt)


@pytest.mark.parametrize("shirt", SHIRTS)
@pytest.mark.parametrize("gain", [0.6, 0.8, 1.25, 1.5])
def test_the_same_shirt_matches_under_a_brightness_gain(shirt, gain):
    frame, p = _shirt_frame(shirt)
    reference = torso_colour(frame, p)
    seen = torso_colour(_gain(frame, gain), p)
    assert colour_match(reference, seen), colour_distance(reference, seen)


def test_the_vendor_colour_fails_under_the_same_gain():
    frame, p = _shirt_frame(RED)
    frame[150:330, 318:322] = RED  # no buttons under the vendor's patch
    assert not vendor_colour_match(vendor_torso_colour(frame, p), vendor_torso_colour(_gain(frame, 0.6), p))


def test_different_shirts_do_not_match():
    colours = {shirt: torso_colour(*_shirt_frame(shirt)) for shirt in SHIRTS}
    for a in SHIRTS:
        for b in SHIRTS:
            assert colour_match(colours[a], colours[b]) is (a == b), (a, b, colour_distance(colours[a], colours[b]))
    assert colour_distance(GREY, WHITE) > 1.5 and colour_distance(GREY, BLACK) > 5.0


def test_torso_colour_is_none_for_a_degenerate_or_outside_torso():
    frame, p = _shirt_frame(RED)
    crossed = p.copy()
    crossed[[lm.LEFT_HIP, lm.RIGHT_HIP]] = crossed[[lm.RIGHT_HIP, lm.LEFT_HIP]]
    assert torso_colour(frame, crossed) is None
    flat = p.copy()
    flat[:, 1] = 200.0
    assert torso_colour(frame, flat) is None
    assert torso_colour(frame, p + [1000.0, 0.0]) is None
    assert torso_colour(frame, p + [0.0, 250.0]) is None  # mostly below the frame
    nan = p.copy()
    nan[lm.LEFT_HIP] = np.nan
    assert torso_colour(frame, nan) is None


# --- fall -----------------------------------------------------------------------------------------------------

def test_vendor_fall_is_a_mean_row_strictly_below_the_margin():
    p = np.zeros((33, 2))
    p[:, 1] = 480 - VENDOR_FALL_MARGIN_PX
    assert not vendor_fallen(p, 480)
    p[0, 1] += 0.1 * 33
    assert vendor_fallen(p, 480)
    p[:, 1] = 240.0
    assert not vendor_fallen(p, 360) and vendor_fallen(p + [0.0, 0.5], 360)  # the vendor's row 240 of 360
    assert vendor_fallen(p, 480, margin_px=241.0) and not vendor_fallen(p, 480, margin_px=240.0)


@pytest.mark.parametrize("axis_deg", [0.0, 20.0, 45.0, 90.0, 135.0, 180.0])
def test_body_axis_is_the_torsos_angle_from_up(axis_deg):
    assert body_axis_deg(rotated_world(axis_deg), 0.0) == pytest.approx(axis_deg, abs=1e-6)


def test_body_axis_ignores_the_camera_pitch_and_the_depth_direction():
    # MediaPipe's world landmarks were measured not to turn with the camera: the pitch changes nothing.
    w = rotated_world(30.0)
    assert body_axis_deg(w, -25.0) == pytest.approx(body_axis_deg(w, 25.0)) == pytest.approx(30.0)
    towards = mediapipe_world(lying_joints(2.0, 0.0))
    assert body_axis_deg(towards, -13.9) == pytest.approx(90.0, abs=5.0)
    assert math.isnan(body_axis_deg(np.zeros((33, 3)), 0.0))


def test_hip_height_of_standing_and_lying_people():
    for x, y in ((1.8, 0.0), (2.5, 0.4), (3.2, -0.5)):
        standing = pose_of(standing_joints(x, y))
        assert hip_height_m(standing.points_px, standing.visibility, CAMERA) == pytest.approx(HIP_Z, abs=0.05)
        lying = pose_of(lying_joints(x, y))
        assert hip_height_m(lying.points_px, lying.visibility, CAMERA) == pytest.approx(0.1, abs=0.05)


def test_hip_height_is_none_without_a_ground_contact_in_the_frame():
    close = pose_of(standing_joints(1.1, 0.0))  # the feet below the frame
    assert close.points_px[:, 1].max() > CAMERA.height
    assert hip_height_m(close.points_px, close.visibility, CAMERA) is None
    # Seated, the feet below the frame and unseen: the knees, lowest of the visible landmarks and below the
    # horizon, do not touch the floor (MediaPipe still places the feet, below the frame).
    seated = np.array(pose_of(standing_joints(2.5, 0.0)).points_px)
    seated[[lm.LEFT_KNEE, lm.RIGHT_KNEE], 1] = 470.0
    feet = [lm.LEFT_ANKLE, lm.RIGHT_ANKLE, lm.LEFT_HEEL, lm.RIGHT_HEEL, lm.LEFT_FOOT_INDEX, lm.RIGHT_FOOT_INDEX]
    seated[feet, 1] = 500.0
    vis = np.ones(33)
    vis[feet] = 0.1
    assert CAMERA.horizon_row() < 470.0
    assert hip_height_m(seated, vis, CAMERA) is None
    seated[feet, 1] = 470.0  # the same with the feet beside the knees, in the frame: the knees count as contact
    assert hip_height_m(seated, vis, CAMERA) is not None
    p = pose_of(standing_joints(2.5, 0.0))
    px = np.array(p.points_px)
    lowest = int(np.argmax(px[:, 1]))
    px[lowest, 1] = CAMERA.height - 2.5  # within 3 px of the bottom
    assert hip_height_m(px, p.visibility, CAMERA) is None
    px[lowest, 1] = CAMERA.height - 3.5
    assert hip_height_m(px, p.visibility, CAMERA) is not None
    vis = np.zeros(33)
    assert hip_height_m(p.points_px, vis, CAMERA) is None  # nothing seen
    vis[lm.NOSE] = 1.0  # only the head, above the horizon of a camera looking up
    assert p.points_px[lm.NOSE, 1] < CAMERA.horizon_row()
    assert hip_height_m(p.points_px, vis, CAMERA) is None


def test_ours_fallen_wherever_the_person_is_in_the_image():
    level, up = replace(CAMERA, pitch_deg=0.0), replace(CAMERA, pitch_deg=-25.0)
    vendor_wrong = []
    for x in (1.6, 2.2, 2.8, 3.4, 4.0):
        for y in (-0.6, 0.0, 0.6):
            for camera, postures in ((CAMERA, ("lying", "standing")), (level, ("lying", "standing")),
                                     (up, ("standing",))):  # the up camera sees lying people below its frame
                for posture in postures:
                    fallen = posture == "lying"
                    pose = pose_of((lying_joints if fallen else standing_joints)(x, y), camera)
                    assert ours_fallen(pose, camera) is fallen, (posture, x, y, camera.pitch_deg)
                    if vendor_fallen(pose.points_px, camera.height) is not fallen:
                        vendor_wrong.append((posture, x, camera.pitch_deg))
    # The vendor's rule depends on the row the person is at: it misses falls far away with a level camera and
    # calls people standing far away fallen with the camera raised further.
    assert ("lying", 4.0, 0.0) in vendor_wrong and ("standing", 4.0, -25.0) in vendor_wrong


def test_ours_fallen_needs_a_tilted_torso_and_low_hips():
    joints = standing_joints(2.5, 0.0)
    bent = joints.copy()  # bending forward 90 degrees at the hips: the torso level, the hips still high
    upper = [i for i in range(33) if joints[i, 2] > HIP_Z]
    bent[upper, 0] = joints[upper, 0] - (joints[upper, 2] - HIP_Z)
    bent[upper, 2] = HIP_Z
    pose = pose_of(bent)
    assert body_axis_deg(pose.world, CAMERA.pitch_deg) > 60.0
    assert not ours_fallen(pose, CAMERA)
    assert ours_fallen(pose, CAMERA, max_hip_height_m=1.0)
    lying = pose_of(lying_joints(2.5, 0.0))
    assert not ours_fallen(lying, CAMERA, axis_deg=95.0)


def test_ours_fallen_with_the_body_cut_off_by_the_frame_uses_the_axis_alone():
    lying = pose_of(lying_joints(1.0, 0.0))  # so close that the body runs out of the frame's bottom
    assert hip_height_m(lying.points_px, lying.visibility, CAMERA) is None
    assert ours_fallen(lying, CAMERA)


# --- distance -------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("distance", [1.9, 2.0, 2.5])
@pytest.mark.parametrize("lateral", [0.0, 0.5])
def test_feet_distance_of_a_standing_person(distance, lateral):
    pose = pose_of(standing_joints(distance, lateral))
    assert feet_distance_m(pose, CAMERA) == pytest.approx(distance, abs=0.03)


def test_feet_distance_is_the_same_in_a_smaller_frame():
    pose = pose_of(standing_joints(2.5, 0.3), scale=0.5)
    assert pose.image_size == (320, 240)
    assert feet_distance_m(pose, CAMERA) == pytest.approx(2.5, abs=0.03)


def test_feet_distance_uses_the_heel_of_a_person_facing_away():
    joints = standing_joints(2.2, 0.0)
    for heel, toe in ((lm.LEFT_HEEL, lm.LEFT_FOOT_INDEX), (lm.RIGHT_HEEL, lm.RIGHT_FOOT_INDEX)):
        joints[toe] = (2.2 + 0.2, joints[toe][1], 0.02)  # toes pointing away, beyond the ankles
        joints[heel] = (2.2, joints[heel][1], CONTACT_HEIGHTS_M[heel])  # the heel: the foot's lower end in the image
    assert feet_distance_m(pose_of(joints), CAMERA) == pytest.approx(2.2, abs=0.03)


def test_feet_distance_needs_both_feet_on_the_floor_side_by_side():
    joints = standing_joints(2.0, 0.0)
    vis = np.ones(33)
    vis[[lm.LEFT_HEEL, lm.LEFT_FOOT_INDEX]] = 0.2
    assert feet_distance_m(pose_of(joints, visibility=vis), CAMERA) is None  # one foot unseen
    vis[lm.LEFT_FOOT_INDEX] = 0.5
    assert feet_distance_m(pose_of(joints, visibility=vis), CAMERA) == pytest.approx(2.0, abs=0.03)
    stride = joints.copy()
    for i in (lm.LEFT_ANKLE, lm.LEFT_HEEL, lm.LEFT_FOOT_INDEX):
        stride[i, 0] += 0.4  # mid-stride: the left foot 40 cm further on
    assert feet_distance_m(pose_of(stride), CAMERA) is None

    def toe_row(x: float) -> float:
        return float(CAMERA.points_to_pixels(standing_joints(x, 0.0)[lm.LEFT_FOOT_INDEX])[0][0, 1])

    # A foot landmark within FEET_CUT_OFF_PX of the frame's bottom is not trusted: walk the person in until it is.
    near = 2.5
    while toe_row(near) < CAMERA.height - FEET_CUT_OFF_PX + 1.0:
        near -= 0.005
    assert toe_row(near) > CAMERA.height - FEET_CUT_OFF_PX
    assert feet_distance_m(pose_of(standing_joints(near, 0.0)), CAMERA) is None
    assert feet_distance_m(pose_of(standing_joints(near + 0.1, 0.0)), CAMERA) is not None


@pytest.mark.parametrize(("x", "y"), [(2.5, 0.0), (2.0, 0.6), (3.0, -0.8), (1.6, 0.3)])
def test_bearing_is_the_horizontal_angle_to_the_body_positive_left(x, y):
    expected = math.atan2(y, x - CAMERA.mount_x_m)
    assert bearing_rad(pose_of(standing_joints(x, y)), CAMERA) == pytest.approx(expected, abs=1e-3)


def register(ranger: PersonDistance, joints: np.ndarray, frames: int, camera: CameraModel = CAMERA) -> int:
    """Feeds the same frame ``frames`` times to ``ranger.register``; how many it measured."""
    return sum(ranger.register(pose_of(joints, camera), camera) is None for _ in range(frames))


def test_registering_measures_the_torso_of_a_person_standing_still_and_the_torso_ranges_after():
    ranger = PersonDistance(register_frames=10)
    assert ranger.update(pose_of(standing_joints(2.0, 0.1)), CAMERA) is None  # nothing to range by yet
    assert register(ranger, standing_joints(2.0, 0.1), STILL_FRAMES - 1) == 0  # not still for long enough yet
    register(ranger, standing_joints(2.0, 0.1), 10)
    assert ranger.registered and len(ranger.samples) == 10
    assert ranger.torso_m == pytest.approx(SHOULDER_Z - HIP_Z, rel=0.03)
    raised = replace(CAMERA, pitch_deg=-23.0)  # following: the camera higher, the feet out of view
    for x, y in ((1.2, 0.0), (1.5, 0.2), (2.5, -0.3)):
        pose = pose_of(standing_joints(x, y), raised)
        assert ranger.update(pose, raised) == pytest.approx(x, rel=0.03)
    ranger.reset()
    assert ranger.torso_m is None and not ranger.registered


def test_registering_skips_a_person_who_moves_whose_head_is_cut_or_whose_feet_are_hidden():
    walking = PersonDistance(register_frames=1)
    reasons = {walking.register(pose_of(standing_joints(2.0 + 0.05 * i, 0.0)), CAMERA) for i in range(12)}
    assert reasons == {"moving"}
    cut = PersonDistance(register_frames=1)
    tall = standing_joints(1.9, 0.0)
    tall[:, 2] *= 1.25  # 2.1 m tall at 1.9 m: the nose above the frame's top
    assert {cut.register(pose_of(tall), CAMERA) for _ in range(12)} == {"head out of view"}
    hidden = PersonDistance(register_frames=1)
    vis = np.ones(33)
    vis[[lm.LEFT_HEEL, lm.LEFT_FOOT_INDEX, lm.RIGHT_HEEL, lm.RIGHT_FOOT_INDEX]] = 0.0
    assert {hidden.register(pose_of(standing_joints(2.0, 0.0), visibility=vis), CAMERA)
            for _ in range(12)} == {"feet out of view"}
    assert register(hidden, standing_joints(2.0, 0.0), STILL_FRAMES) == 1  # the feet back in view, still
    stride = standing_joints(2.0, 0.0)
    stride[[lm.LEFT_ANKLE, lm.LEFT_HEEL, lm.LEFT_FOOT_INDEX], 0] += 0.4
    assert PersonDistance().register(pose_of(stride), CAMERA) == "mid-stride"


def test_the_registered_torso_is_the_median_of_its_measurements():
    ranger = PersonDistance(register_frames=3)
    register(ranger, standing_joints(2.2, 0.0, shoulder_z=HIP_Z + 0.45), STILL_FRAMES)
    register(ranger, standing_joints(2.2, 0.0, shoulder_z=HIP_Z + 0.50), 1)
    register(ranger, standing_joints(2.2, 0.0, shoulder_z=HIP_Z + 0.80), 1)  # one bad frame of three
    assert ranger.registered and ranger.samples[0] == pytest.approx(0.45, rel=0.03)
    assert ranger.samples[2] == pytest.approx(0.80, rel=0.03)
    assert ranger.torso_m == pytest.approx(0.50, rel=0.03)


def test_person_distance_is_none_without_shoulders_or_hips():
    ranger = PersonDistance(register_frames=1)
    register(ranger, standing_joints(2.0, 0.0), STILL_FRAMES)
    vis = np.ones(33)
    vis[[lm.LEFT_HIP, lm.RIGHT_HIP]] = 0.1
    assert ranger.update(pose_of(standing_joints(2.0, 0.0), visibility=vis), CAMERA) is None
    vis[lm.RIGHT_HIP] = 0.9  # one hip is enough
    assert ranger.update(pose_of(standing_joints(2.0, 0.0), visibility=vis), CAMERA) == pytest.approx(2.0, rel=0.03)
