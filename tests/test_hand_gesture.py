"""The vendor's hand-gesture rules (roverbt.perception.hand_gesture) on synthetic and realistic hands.

The thresholds below are written out as numbers (65, 53, 49 and the "one" rule's 5), not imported, so that a
changed constant in the module fails these tests.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from roverbt.perception.hand_gesture import GESTURES, classify_gesture, finger_angles, gesture_from_angles

WRIST = np.array([320.0, 420.0])
# Per finger: (landmark whose offset from the wrist gives the first vector's direction, the joint and the tip
# landmarks of the second vector, the direction of the finger from the wrist in degrees, image y down).
# Thumb: vectors L3 - L4 and L0 - L2; the others: L0 - Lk and L(k+1) - L(k+2) for k = 6, 10, 14, 18.
_FINGER_DIRECTIONS_DEG = (-150.0, -105.0, -90.0, -75.0, -60.0)


def _unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


def make_hand(angles: tuple[float, float, float, float, float], turn: float = 1.0) -> np.ndarray:
    """A (21, 2) hand whose five finger angles are exactly ``angles`` (degrees, 0 to 180).

    Each finger points away from the wrist along its direction u. The landmark that pairs with the wrist
    (L2 for the thumb, L6/L10/L14/L18) lies on u, so that vector is -u; the finger's last segment
    (L4 from L3, L8 from L7, ...) points along u turned by the wanted angle, so the other vector is that,
    negated. The two vectors of different fingers share only L0, so the angles are independent.
    ``turn`` (+1 or -1) picks which way the last segment turns (the angle is unsigned).
    """
    hand = np.zeros((21, 2))
    hand[0] = WRIST
    for finger, (angle, direction) in enumerate(zip(angles, _FINGER_DIRECTIONS_DEG, strict=True)):
        u = _unit(direction)
        tip_dir = _unit(direction + turn * angle)
        base = 1 + 4 * finger  # 1, 5, 9, 13, 17: the finger's first landmark, which no angle uses
        hand[base] = WRIST + 40.0 * _unit(direction + 20.0)  # off the finger's line, so a mixed-up index shows
        if finger == 0:
            hand[2] = WRIST + 70.0 * u  # L0 - L2 = -70 u
            hand[3] = WRIST + 100.0 * u
            hand[4] = hand[3] + 30.0 * tip_dir  # L3 - L4 = -30 tip_dir
        else:
            hand[base + 1] = WRIST + 110.0 * u  # L0 - L(base+1) = -110 u
            hand[base + 2] = WRIST + 140.0 * u
            hand[base + 3] = hand[base + 2] + 25.0 * tip_dir  # L(base+2) - L(base+3) = -25 tip_dir
    return hand


BENT, STRAIGHT = 90.0, 10.0
EPS = 0.1

# A hand for each rule, well inside its conditions.
RULE_HANDS: dict[str, tuple[float, float, float, float, float]] = {
    "fist": (90.0, BENT, BENT, BENT, BENT),
    "hand_heart": (STRAIGHT, STRAIGHT, BENT, BENT, BENT),
    "nico-nico-ni": (STRAIGHT, STRAIGHT, BENT, BENT, STRAIGHT),
    "thumb_up": (STRAIGHT, BENT, BENT, BENT, BENT),
    "one": (60.0, STRAIGHT, BENT, BENT, BENT),
    "two": (60.0, STRAIGHT, STRAIGHT, BENT, BENT),
    "three": (60.0, STRAIGHT, STRAIGHT, STRAIGHT, BENT),
    "OK": (60.0, BENT, STRAIGHT, STRAIGHT, STRAIGHT),
    "four": (60.0, STRAIGHT, STRAIGHT, STRAIGHT, STRAIGHT),
    "five": (STRAIGHT, STRAIGHT, STRAIGHT, STRAIGHT, STRAIGHT),
    "six": (STRAIGHT, BENT, BENT, BENT, STRAIGHT),
}

# Each rule's condition per finger (thumb, index, middle, ring, pinky): ">65", "<49", ">53" or ">5".
RULE_CONDITIONS: dict[str, tuple[str, str, str, str, str]] = {
    "fist": (">53", ">65", ">65", ">65", ">65"),
    "hand_heart": ("<49", "<49", ">65", ">65", ">65"),
    "nico-nico-ni": ("<49", "<49", ">65", ">65", "<49"),
    "thumb_up": ("<49", ">65", ">65", ">65", ">65"),
    "one": (">5", "<49", ">65", ">65", ">65"),
    "two": (">53", "<49", "<49", ">65", ">65"),
    "three": (">53", "<49", "<49", "<49", ">65"),
    "OK": (">53", ">65", "<49", "<49", "<49"),
    "four": (">53", "<49", "<49", "<49", "<49"),
    "five": ("<49", "<49", "<49", "<49", "<49"),
    "six": ("<49", ">65", ">65", ">65", "<49"),
}

# Where the value just outside a condition meets an earlier or later rule instead of none:
# hand_heart with the thumb just above 49 is "one" (whose thumb test is > 5).
OUTSIDE_LABEL = {("hand_heart", 0): "one"}
FINGER_NAMES = ("thumb", "index", "middle", "ring", "pinky")


def _boundary_cases() -> list[pytest.param]:
    """Each rule, each finger: the angle just inside and just outside the threshold that finger's condition uses."""
    cases = []
    for label, conditions in RULE_CONDITIONS.items():
        for finger, condition in enumerate(conditions):
            if label == "one" and finger == 0:
                continue  # the "> 5" thumb test never decides: see test_one_thumb_threshold_is_shadowed
            threshold = float(condition[1:])
            if condition[0] == ">":
                inside, outside = threshold + EPS, threshold - EPS
            else:
                inside, outside = threshold - EPS, threshold + EPS
            for side, value, expected in (
                ("inside", inside, label),
                ("outside", outside, OUTSIDE_LABEL.get((label, finger), "none")),
            ):
                angles = list(RULE_HANDS[label])
                angles[finger] = value
                cases.append(pytest.param(tuple(angles), expected, id=f"{label}-{FINGER_NAMES[finger]}-{side}"))
    return cases


# Named cases: rule order, the thresholds' exact values, the renamed rule.
NAMED_CASES = [
    # Rule order: this hand meets rule 2 (hand_heart) and rule 5 (one); the earlier wins.
    pytest.param((20.0, STRAIGHT, BENT, BENT, BENT), "hand_heart", id="order-hand_heart-before-one"),
    # The renamed rule 4: the vendor returns hand_heart here; we return thumb_up.
    pytest.param((STRAIGHT, BENT, BENT, BENT, BENT), "thumb_up", id="renamed-thumb_up"),
    # A thumb-up hand whose thumb bends past 53 is a fist; in the band 49..53 it is nothing.
    pytest.param((53.0 + EPS, BENT, BENT, BENT, BENT), "fist", id="thumb_up-thumb-past-53-is-fist"),
    pytest.param((51.0, BENT, BENT, BENT, BENT), "none", id="thumb-in-49-53-band-with-bent-fingers"),
    # "one" is reachable only with the thumb at 49 or more (below, hand_heart comes first).
    pytest.param((49.0 - EPS, STRAIGHT, BENT, BENT, BENT), "hand_heart", id="one-thumb-below-49"),
    pytest.param((49.0 + EPS, STRAIGHT, BENT, BENT, BENT), "one", id="one-thumb-above-49"),
    pytest.param((51.0, STRAIGHT, BENT, BENT, BENT), "one", id="one-thumb-in-49-53-band"),
    # A finger in the dead band between 49 and 65 matches no rule.
    pytest.param((STRAIGHT, 57.0, STRAIGHT, STRAIGHT, STRAIGHT), "none", id="index-half-bent"),
    pytest.param((180.0, 180.0, 180.0, 180.0, 180.0), "fist", id="all-fully-folded"),
    pytest.param((0.0, 0.0, 0.0, 0.0, 0.0), "five", id="all-perfectly-straight"),
]


@pytest.mark.parametrize(
    "angles", [*RULE_HANDS.values(), (0.0, 49.0, 53.0, 65.0, 180.0), (5.0, 0.1, 179.9, 48.9, 65.1)]
)
@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_make_hand_gives_the_wanted_angles(angles, turn):
    assert finger_angles(make_hand(angles, turn)) == pytest.approx(angles, abs=1e-6)


def test_make_hand_fingers_are_independent():
    base = (10.0, 20.0, 30.0, 40.0, 50.0)
    for finger in range(5):
        changed = list(base)
        changed[finger] = 170.0
        got = finger_angles(make_hand(tuple(changed)))
        assert got == pytest.approx(tuple(changed), abs=1e-6)


@pytest.mark.parametrize("label", list(RULE_HANDS))
def test_each_rule(label):
    assert classify_gesture(make_hand(RULE_HANDS[label])) == label


@pytest.mark.parametrize(("angles", "expected"), _boundary_cases())
def test_threshold_both_sides(angles, expected):
    assert classify_gesture(make_hand(angles)) == expected


@pytest.mark.parametrize(("angles", "expected"), NAMED_CASES)
def test_named_cases(angles, expected):
    assert classify_gesture(make_hand(angles)) == expected


# Comparisons are strict: an angle exactly at a threshold meets neither side. Exact angles such as 53.0 cannot be
# built from landmarks without rounding, so these go to gesture_from_angles, which classify_gesture uses.
@pytest.mark.parametrize(
    ("angles", "expected"),
    [
        pytest.param((90.0, 65.0, 90.0, 90.0, 90.0), "none", id="index-exactly-65"),
        pytest.param((90.0, 65.0 + 1e-9, 90.0, 90.0, 90.0), "fist", id="index-just-over-65"),
        pytest.param((53.0, 90.0, 90.0, 90.0, 90.0), "none", id="thumb-exactly-53"),
        pytest.param((53.0 + 1e-9, 90.0, 90.0, 90.0, 90.0), "fist", id="thumb-just-over-53"),
        pytest.param((10.0, 10.0, 10.0, 10.0, 49.0), "none", id="pinky-exactly-49"),
        pytest.param((10.0, 10.0, 10.0, 10.0, 49.0 - 1e-9), "five", id="pinky-just-under-49"),
        pytest.param((49.0, 10.0, 90.0, 90.0, 90.0), "one", id="thumb-exactly-49-not-hand_heart"),
        pytest.param((5.0, 10.0, 90.0, 90.0, 90.0), "hand_heart", id="thumb-exactly-5"),
        pytest.param((math.nan, 10.0, 90.0, 90.0, 90.0), "none", id="nan-thumb"),
        pytest.param((90.0, 90.0, 90.0, 90.0, math.nan), "none", id="nan-pinky"),
    ],
)
def test_exact_thresholds_and_nan(angles, expected):
    assert gesture_from_angles(angles) == expected


def test_gesture_from_angles_wants_five_angles():
    with pytest.raises(ValueError, match="5 finger angles"):
        gesture_from_angles((10.0, 10.0, 10.0, 10.0))


@pytest.mark.parametrize("thumb", [5.0 - EPS, 5.0, 5.0 + EPS])
def test_one_thumb_threshold_is_shadowed(thumb):
    # The vendor's "one" wants thumb > 5, but any thumb below 49 already met hand_heart (rule 2), on either side of 5.
    assert classify_gesture(make_hand((thumb, STRAIGHT, BENT, BENT, BENT))) == "hand_heart"


def test_gestures_lists_every_label_once():
    assert GESTURES == (
        "fist", "hand_heart", "nico-nico-ni", "thumb_up", "one", "two", "three", "OK", "four", "five", "six", "none",
    )
    reached = {classify_gesture(make_hand(angles)) for angles in RULE_HANDS.values()}
    reached.add(classify_gesture(make_hand((STRAIGHT, 57.0, STRAIGHT, STRAIGHT, STRAIGHT))))
    assert reached == set(GESTURES)


# Realistic hands: pixel coordinates of a right hand, palm to the camera, in a 640 x 480 image.
OPEN_HAND = [
    (320, 420),
    (270, 390), (240, 350), (220, 315), (205, 285),  # thumb
    (280, 300), (272, 250), (267, 218), (263, 190),  # index
    (320, 295), (320, 240), (320, 205), (320, 175),  # middle
    (355, 302), (362, 252), (367, 220), (371, 193),  # ring
    (385, 318), (398, 278), (406, 253), (412, 230),  # pinky
]
FIST_HAND = [
    (320, 420),
    (280, 395), (255, 360), (270, 330), (295, 315),  # thumb folded across the fingers
    (285, 320), (280, 285), (283, 305), (287, 325),  # index: the tip curls back down to the palm
    (320, 315), (320, 280), (321, 300), (322, 320),  # middle
    (352, 320), (356, 287), (354, 306), (352, 324),  # ring
    (380, 332), (386, 305), (383, 320), (380, 334),  # pinky
]


def test_realistic_open_hand_is_five():
    angles = finger_angles(np.array(OPEN_HAND, dtype=float))
    assert all(a < 49 for a in angles), angles
    assert classify_gesture(OPEN_HAND) == "five"  # a list of tuples is accepted too


def test_realistic_fist_is_fist():
    thumb, *fingers = finger_angles(np.array(FIST_HAND, dtype=float))
    assert thumb > 53 and all(a > 65 for a in fingers), (thumb, fingers)
    assert classify_gesture(np.array(FIST_HAND, dtype=np.int32)) == "fist"


def test_realistic_hand_angle_by_hand():
    # Index of the open hand: L0 - L6 = (48, 170), L7 - L8 = (4, 28).
    expected = abs(math.degrees(math.atan2(170, 48) - math.atan2(28, 4)))
    assert finger_angles(OPEN_HAND)[1] == pytest.approx(expected, abs=1e-9)


def test_turning_the_hand_keeps_the_gesture():
    for label, angles in RULE_HANDS.items():
        hand = make_hand(angles)
        c, s = math.cos(math.radians(37.0)), math.sin(math.radians(37.0))
        turned = (hand - WRIST) @ np.array([[c, s], [-s, c]]) + WRIST
        mirrored = hand * np.array([-1.0, 1.0]) + np.array([640.0, 0.0])
        assert classify_gesture(turned) == label
        assert classify_gesture(mirrored) == label


def test_zero_length_vector_gives_nan_and_none():
    hand = make_hand(RULE_HANDS["five"])
    hand[6] = hand[0]  # index: L0 - L6 has zero length
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        angles = finger_angles(hand)
        label = classify_gesture(hand)
    assert math.isnan(angles[1])
    assert angles[0] == pytest.approx(STRAIGHT, abs=1e-6) and angles[2] == pytest.approx(STRAIGHT, abs=1e-6)
    assert label == "none"


def test_all_landmarks_on_one_point_is_none():
    hand = np.full((21, 2), 100.0)
    assert all(math.isnan(a) for a in finger_angles(hand))
    assert classify_gesture(hand) == "none"


@pytest.mark.parametrize("shape", [(20, 2), (21, 3), (21,), (42,), (2, 21), (1, 21, 2)])
def test_wrong_shape_raises(shape):
    with pytest.raises(ValueError, match=r"shape \(21, 2\)"):
        classify_gesture(np.zeros(shape))
    with pytest.raises(ValueError, match=r"shape \(21, 2\)"):
        finger_angles(np.zeros(shape))
