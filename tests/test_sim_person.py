"""The simulator's drawn people: geometry, occlusion, scripts, and what MediaPipe Pose makes of them."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest

from conftest import lane_pose
from roverbt.common.camera_model import CameraModel
from roverbt.hardware.sim.backend import SimCar
from roverbt.hardware.sim.devices import CAMERA_TILT_SERVO
from roverbt.hardware.sim.people import (
    PERSON_VIEW_PITCH_DEG,
    PERSON_VIEW_POSITION,
    PeopleScriptError,
    PoseChange,
    ScriptedPerson,
    Waypoint,
    load_people,
)
from roverbt.hardware.sim.person import LANDMARKS, POSES, JointAngles, Person, pose_angles
from roverbt.hardware.sim.renderer import Renderer

H = 1.7
CAR = (0.3, 1.5, 0.0)  # on the default mat's left side, looking along +x across it
RAISED = replace(CameraModel(), pitch_deg=PERSON_VIEW_PITCH_DEG)
# MediaPipe Pose indices of the landmarks compared, and the same with left and right swapped.
COMPARED = [0, 11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28]
MIRROR = {0: 0, 11: 12, 12: 11, 13: 14, 14: 13, 15: 16, 16: 15, 23: 24, 24: 23, 25: 26, 26: 25, 27: 28, 28: 27}
NAMES = {v: k for k, v in LANDMARKS.items()}


@pytest.fixture(scope="module")
def raised(world, renderer) -> Renderer:
    """The default camera raised by servo 4 to the person-viewing posture."""
    return Renderer(world, RAISED, ground=renderer.ground)


def in_front(d: float, lateral: float = 0.0) -> tuple[float, float]:
    """World (x, y) ``d`` m ahead of the camera (along the car's x) and ``lateral`` m to its left."""
    return CAR[0] + RAISED.mount_x_m + d, CAR[1] + lateral


def drawn(renderer: Renderer, pose, people) -> np.ndarray:
    """The pixels the people change."""
    return np.any(renderer.render(pose) != renderer.render(pose, people=people), axis=2)


# --- geometry ---------------------------------------------------------------------------------------------------

# A standing person by the anthropometric table (Drillis & Contini; fractions of the height above the sole):
# hip joints 0.530, knees 0.285, ankles 0.039, shoulders 0.815; the model puts the hip joints 0.05 H and the
# shoulder joints 0.102 H either side of the body's mid-line.
STANDING = {"hip": (0.05, 0.53), "knee": (0.05, 0.285), "ankle": (0.05, 0.039), "shoulder": (0.102, 0.815)}


@pytest.mark.parametrize("d", [2.0, 3.0])
def test_a_standing_person_is_where_the_camera_model_says(raised, d):
    x, y = in_front(d)
    person = Person(height=H).posed("standing", x, y, math.pi)  # facing the car
    px, depth = person.project(RAISED, CAR)
    for joint, (half, height) in STANDING.items():
        for side, sign in (("left", -1.0), ("right", 1.0)):  # facing the car, the person's left is the car's right
            want, z = RAISED.points_to_pixels(np.array([[RAISED.mount_x_m + d, sign * half * H, height * H]]))
            np.testing.assert_allclose(px[f"{side}_{joint}"], want[0], atol=0.5)
            assert depth[f"{side}_{joint}"] == pytest.approx(z[0], abs=1e-3)
    mask = drawn(raised, CAR, [person])
    rows = np.flatnonzero(mask.any(axis=1))
    # The head is an ellipsoid 0.116 H deep, 0.094 H wide and 0.136 H tall, its crown at H, 0.008 H ahead of the
    # mid-line: the top of its outline (seen from below, the back of the skull) is the topmost drawn row.
    theta, phi = np.meshgrid(np.linspace(0, np.pi, 181), np.linspace(0, 2 * np.pi, 361))
    unit = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1).reshape(-1, 3)
    head = unit * np.array([0.058, 0.047, 0.068]) * H + [RAISED.mount_x_m + d - 0.008 * H, 0.0, H - 0.068 * H]
    outline, _ = RAISED.points_to_pixels(head)
    assert abs(rows[0] - outline[:, 1].min()) <= 1.0, (rows[0], outline[:, 1].min())
    # The lowest drawn pixel is on the floor, at the toes: up to a foot's length in front of the ankles.
    cols = np.flatnonzero(mask[rows[-1]])
    ground = RAISED.pixels_to_ground(np.array([[cols.mean(), rows[-1] + 0.5]]))[0]
    ahead_of_ankles = RAISED.mount_x_m + d - ground[0]
    assert 0.05 * H < ahead_of_ankles < 0.16 * H, ahead_of_ankles
    # Width: the shoulders' image distance is their 0.204 H at this depth.
    width = px["left_shoulder"][0] - px["right_shoulder"][0]
    assert width == pytest.approx(RAISED.fx * 0.204 * H / depth["left_shoulder"], rel=1e-6)


def test_the_body_stands_and_lies_on_the_floor():
    standing = Person(height=H).posed("standing", 0.0, 0.0, 0.0)
    assert standing.joints["head_top"][2] == pytest.approx(H, abs=1e-3)
    assert standing.joints["left_ankle"][2] == pytest.approx(0.039 * H, abs=1e-3)
    for name, top in (("lying", 0.25 * H), ("lying_side", 0.3 * H)):  # on the back / on the side: shoulders up
        lying = Person(height=H).posed(name, 0.0, 0.0, 0.0)
        heights = np.array([p[2] for p in lying.joints.values()])
        assert heights.min() > 0.0 and heights.max() < top, name
    sitting = Person(height=H).posed("sitting", 0.0, 0.0, 0.0)
    assert sitting.joints["left_ankle"][2] == pytest.approx(0.039 * H, abs=0.01)  # feet on the floor
    assert sitting.joints["mid_hip"][2] == pytest.approx(sitting.joints["left_knee"][2], abs=0.02)  # thighs level


def test_the_face_shows_only_towards_the_camera(raised):
    def eye_whites(heading: float) -> int:
        person = Person().posed("standing", *in_front(1.8), heading)
        frame = raised.render(CAR, people=[person])
        mask = drawn(raised, CAR, [person])
        px, _ = person.project(RAISED, CAR, ["head_centre"])
        u, v = px["head_centre"].astype(int)
        patch, here = frame[v - 40:v + 40, u - 40:u + 40].astype(int), mask[v - 40:v + 40, u - 40:u + 40]
        grey = (patch.max(axis=2) - patch.min(axis=2) < 12) & (patch.min(axis=2) > 150)
        return int((grey & here).sum())

    assert eye_whites(math.pi) > 10  # facing the car: two eyes
    assert eye_whites(0.0) == 0  # its back to the car: hair and neck only


def test_body_parts_hide_each_other_by_depth(raised):
    reach = {"l_shoulder_flex": 40, "l_shoulder_rot": 90, "l_elbow": 100}  # the left forearm across the chest

    def at_wrist(heading: float) -> np.ndarray:
        person = Person().posed(reach, *in_front(2.0), heading)
        px, _ = person.project(RAISED, CAR, ["left_wrist"])
        u, v = px["left_wrist"].round().astype(int)
        return raised.render(CAR, people=[person])[v - 1:v + 2, u - 1:u + 2].reshape(-1, 3).mean(axis=0)

    front = at_wrist(math.pi)  # the forearm in front of the shirt: skin
    back = at_wrist(0.0)  # seen from behind the torso hides it: shirt
    assert front[1] / front[0] > 0.6, front
    assert back[1] / back[0] < 0.4, back


def test_people_and_signs_hide_each_other_by_depth(world, renderer, camera):
    sign = next(p for p in world.props_of("sign") if p["kind"] == "go")
    pose = lane_pose(world, sign["s"] - 1.2)
    corners = renderer.prop_pixels(sign, pose)
    plate = np.zeros((camera.height, camera.width), np.uint8)  # inside the round plate
    centre = corners.mean(axis=0)
    cv2.circle(plate, tuple(centre.round().astype(int)), int(0.4 * (corners[1, 0] - corners[0, 0])), 1, -1)
    plate = plate.astype(bool)
    sx, sy, _ = world.track.pose_at(sign["s"], float(sign.get("lateral", 0.12)))
    cam = np.array([pose[0] + camera.mount_x_m * math.cos(pose[2]), pose[1] + camera.mount_x_m * math.sin(pose[2])])
    line = np.array([sx, sy]) - cam
    across = math.atan2(line[1], line[0]) + math.pi / 2  # seen side on, the legs cover each other

    def on_line(share: float) -> list:
        x, y = cam + share * line
        return [Person().posed("standing", x, y, across)]

    front = drawn(renderer, pose, on_line(0.55))
    assert front[plate].mean() > 0.95  # the person's legs hide the plate
    behind = on_line(1.6)
    changed = drawn(renderer, pose, behind)
    assert not changed[plate].any()  # the plate hides the person behind it ...
    assert changed.sum() > 500  # ... who shows around it


# --- postures and scripts ---------------------------------------------------------------------------------------

def test_poses_from_presets_and_free_angles():
    assert set(POSES) >= {"standing", "arms_raised", "one_leg_raised", "hands_on_hips", "sitting", "lying"}
    assert pose_angles("sitting") is POSES["sitting"]
    free = pose_angles({"preset": "arms_raised", "l_elbow": 90})
    assert free.l_elbow == 90 and free.r_elbow == POSES["arms_raised"].r_elbow
    assert pose_angles({"r_knee": 30}) == POSES["standing"].with_(r_knee=30)
    half = JointAngles().blend(JointAngles(l_knee=80.0, root_pitch=-90.0), 0.5)
    assert half.l_knee == 40 and half.root_pitch == -45
    mirrored = POSES["one_leg_raised"].mirrored()
    assert mirrored.r_hip_flex == POSES["one_leg_raised"].l_hip_flex and mirrored.l_hip_flex == 0
    with pytest.raises(ValueError, match="unknown pose"):
        pose_angles("dancing")
    with pytest.raises(ValueError, match="unknown joint"):
        pose_angles({"l_tail": 10})
    # Raising the arms puts the wrists above the head; raising a leg lifts its ankle.
    up = Person().posed("arms_raised", 0, 0, 0).joints
    assert min(up["left_wrist"][2], up["right_wrist"][2]) > up["head_top"][2]
    leg = Person().posed("one_leg_raised", 0, 0, 0).joints
    assert leg["left_ankle"][2] - leg["right_ankle"][2] > 0.2 * H


def test_a_scripted_person_walks_its_path_and_changes_pose_on_cue():
    person = ScriptedPerson(
        [Waypoint(0.0, 1.0, 1.0), Waypoint(2.0, 3.0, 1.0), Waypoint(4.0, 3.0, 2.0, math.pi)],
        [PoseChange(0.0, POSES["standing"]), PoseChange(3.0, POSES["arms_raised"], 0.5)])
    x, y, heading, speed, walked = person.place(1.0)
    assert (x, y, speed, walked) == pytest.approx((2.0, 1.0, 1.0, 1.0))
    assert heading == pytest.approx(0.0)  # no heading given: along the path
    assert person.place(-1.0)[:2] == (1.0, 1.0) and person.place(9.0)[:3] == pytest.approx((3.0, 2.0, math.pi))
    assert person.place(3.0)[2] == pytest.approx(math.pi * 3 / 4)  # turns the short way from +90 deg to 180 deg
    assert person.angles_at(2.9) == POSES["standing"]
    stand, up = POSES["standing"], POSES["arms_raised"]
    assert person.angles_at(3.25).l_shoulder_abd == pytest.approx((stand.l_shoulder_abd + up.l_shoulder_abd) / 2)
    assert person.angles_at(3.6) == POSES["arms_raised"]
    # Walking swings the legs; the posed body follows the path.
    posed = person.at(0.5)
    assert posed.angles.l_hip_flex != 0.0
    assert posed.joints["mid_hip"][:2] == pytest.approx((1.5, 1.0))
    still = ScriptedPerson([Waypoint(0.0, 1.0, 1.0), Waypoint(2.0, 3.0, 1.0)], walk=False)
    assert still.at(0.5).angles == POSES["standing"]


def test_people_scripts_load_from_yaml(tmp_path):
    path = tmp_path / "people.yaml"
    path.write_text("""
people:
  - height: 1.6
    shirt: [20, 120, 200]
    path: [[0, 2.0, 1.0, 180], [2, 1.0, 1.0]]
    poses: [[0, standing], [1, {preset: hands_on_hips, neck_turn: 20}, 0.2], [3, lying]]
""")
    (person,) = load_people(path)
    assert person.person.height == 1.6 and person.person.shirt == (20, 120, 200)
    assert person.place(0.0)[2] == pytest.approx(math.pi)
    assert person.angles_at(1.5).neck_turn == 20 and person.angles_at(9).root_pitch == -90
    for bad, message in (({"path": []}, "at least one"), ({"path": [[1, 0, 0], [0, 1, 1]]}, "must rise"),
                         ({"path": [[0, 0, 0]], "poses": [[0, "flying"]]}, "unknown pose"),
                         ({"path": [[0, 0, 0]], "hat": 1}, "unknown key"), ({"path": [[0, 0]]}, "waypoint")):
        with pytest.raises(PeopleScriptError, match=message):
            load_people([bad])


def test_the_sim_car_draws_its_people_at_its_time(world):
    car = SimCar(world, "mecanum", CameraModel(), start=CAR, start_jitter=False)
    car.servos.move({CAMERA_TILT_SERVO: PERSON_VIEW_POSITION}, 0.0)
    assert car.camera.pitch_deg == pytest.approx(PERSON_VIEW_PITCH_DEG, abs=0.05)
    empty = car.render()
    (x0, y0), (x1, y1) = in_front(3.0, 0.5), in_front(2.0, -0.5)
    car.add_person({"path": [[0.0, x0, y0, 180], [1.0, x1, y1, 180]], "poses": [[0.0, "arms_raised"]]})
    for t, (x, y) in ((0.0, (x0, y0)), (0.5, ((x0 + x1) / 2, (y0 + y1) / 2)), (1.0, (x1, y1))):
        car.time = t
        (posed,) = car.people_at()
        assert posed.joints["mid_hip"][:2] == pytest.approx((x, y))
        mask = np.any(car.render() != empty, axis=2)
        px, _ = posed.project(car.camera, car.vehicle.pose, ["mid_hip"])
        assert abs(np.flatnonzero(mask.any(axis=0)).mean() - px["mid_hip"][0]) < 8


def test_the_person_view_posture_shows_a_standing_person_whole(raised):
    for d in (1.7, 2.2, 3.0):
        rows = np.flatnonzero(drawn(raised, CAR, [Person().posed("standing", *in_front(d), math.pi)]).any(axis=1))
        assert rows[0] > 0 and rows[-1] < RAISED.height - 1, (d, rows[0], rows[-1])
    # At 1.5 m the top of the head and the toes leave the frame (seen from 0.32 m up, the face is near the crown).
    close = Person().posed("standing", *in_front(1.5), math.pi)
    px, _ = close.project(RAISED, CAR)
    for name in ("shoulder", "wrist", "hip", "knee", "ankle"):
        for side in ("left", "right"):
            assert 0 <= px[f"{side}_{name}"][1] < RAISED.height, name
    assert px["nose"][1] < 0 and px["left_foot_index"][1] >= RAISED.height


# --- MediaPipe Pose on the drawn people --------------------------------------------------------------------------

def _landmark_errors(result, posed, camera, car_pose) -> tuple[np.ndarray, bool, float]:
    """Pixel errors of the compared landmarks, whether MediaPipe swapped left and right, and the person's size in
    the image (its height, or its length lying)."""
    names = list(LANDMARKS) + ["head_top"]
    px, _ = posed.project(camera, car_pose, names)
    pts = np.array(list(px.values()))
    size = float((pts.max(axis=0) - pts.min(axis=0)).max())
    lm = result.pose_landmarks.landmark
    w, h = camera.width, camera.height
    straight = np.array([math.dist((lm[k].x * w, lm[k].y * h), px[NAMES[k]]) for k in COMPARED])
    swapped = np.array([math.dist((lm[MIRROR[k]].x * w, lm[MIRROR[k]].y * h), px[NAMES[k]]) for k in COMPARED])
    flipped = swapped.mean() < straight.mean()
    return (swapped if flipped else straight), bool(flipped), size


def test_mediapipe_finds_a_person_walking_up_to_the_raised_camera(world):
    mp = pytest.importorskip("mediapipe")
    car = SimCar(world, "mecanum", CameraModel(), start=CAR, start_jitter=False)
    car.servos.move({CAMERA_TILT_SERVO: PERSON_VIEW_POSITION}, 0.0)
    (x0, y0), (x1, y1) = in_front(3.0, -0.2), in_front(1.5, 0.15)
    car.add_person(ScriptedPerson([Waypoint(0.0, x0, y0, math.pi), Waypoint(2.5, x1, y1, math.pi)]))
    frames = 40
    found, errors = 0, []
    with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1) as pose:
        for i in range(frames):
            car.time = 2.5 * i / (frames - 1)
            result = pose.process(car.render())
            if result.pose_landmarks:
                found += 1
                err, _, tall = _landmark_errors(result, car.people_at()[0], car.camera, car.vehicle.pose)
                errors.append(err.mean() / tall)
    assert found >= 0.95 * frames, found
    assert np.median(errors) < 0.03  # about 1.3 % of the person's height measured


POSE_CHECKS = ["standing", "arms_raised", "one_leg_raised", "hands_on_hips", "sitting", "lying", "lying_side"]


@pytest.fixture(scope="module")
def still_pose():
    mp = pytest.importorskip("mediapipe")
    with mp.solutions.pose.Pose(static_image_mode=True, model_complexity=1) as pose:
        yield pose


@pytest.mark.parametrize("name", POSE_CHECKS)
def test_mediapipe_sees_each_pose_for_what_it_is(raised, still_pose, name):
    # Lying on the back, the person lies across the view, its head turned to its left, towards the camera; sitting,
    # it turns 40 degrees from the camera so that its thighs show (end on, MediaPipe puts the knees 20 % too low).
    heading = {"lying": math.pi / 2, "sitting": math.radians(140)}.get(name, math.pi)
    for d in (2.0, 2.6):
        posed = Person().posed(name, *in_front(d), heading)
        result = still_pose.process(raised.render(CAR, people=[posed]))
        assert result.pose_landmarks, (name, d)
        lm = result.pose_landmarks.landmark
        y = {k: lm[k].y * RAISED.height for k in COMPARED}
        x = {k: lm[k].x * RAISED.width for k in COMPARED}
        shoulders = ((x[11] + x[12]) / 2, (y[11] + y[12]) / 2)
        hips = ((x[23] + x[24]) / 2, (y[23] + y[24]) / 2)
        tilt = math.degrees(math.atan2(abs(shoulders[1] - hips[1]), abs(shoulders[0] - hips[0])))  # 90: upright
        err, _, size = _landmark_errors(result, posed, RAISED, CAR)
        if name == "arms_raised":
            assert max(y[15], y[16]) < min(y[11], y[12])
        elif name == "one_leg_raised":
            assert abs(y[27] - y[28]) > 0.1 * size
        elif name.startswith("lying"):
            assert tilt < 30, tilt
        else:
            assert tilt > 75, tilt
        assert err.mean() < 0.05 * size, (name, d, err.mean(), size)  # 1.3 to 3 % measured
