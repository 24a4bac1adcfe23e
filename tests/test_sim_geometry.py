"""Track geometry, camera model, renderer and ground-truth metrics of the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import lane_pose
from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseError, load_course
from roverbt.common.track import Track
from roverbt.hardware.sim.kinematics import Vehicle
from roverbt.hardware.sim.metrics import LaneMetrics
from roverbt.hardware.sim.renderer import RenderOptions, world_to_car

TRACK = Track.rounded_rectangle((2.0, 1.5), (3.6, 2.6), 0.9)


def test_default_world_fits_the_vendor_mat(world):
    assert world.mat_size == (4.0, 3.0)
    pts = world.track.sample(0.05, world.road_inner_edge)
    outer = world.track.sample(0.05, world.road_outer_edge)
    for p in (pts, outer):
        assert p[:, 0].min() > 0 and p[:, 0].max() < 4.0 and p[:, 1].min() > 0 and p[:, 1].max() < 3.0
    assert {p["type"] for p in world.props} == {"crosswalk", "traffic_light", "sign"}
    assert {p["kind"] for p in world.props_of("sign")} == {"go", "right", "park"}
    for kind in ("parallel", "perpendicular"):
        x, y, _ = world.slot_frame(kind)
        assert 0 < x < 4.0 and 0 < y < 3.0


@settings(max_examples=200, deadline=None)
@given(s=st.floats(0, TRACK.length, allow_nan=False), lat=st.floats(-0.8, 0.15))
def test_project_inverts_pose_at(s, lat):
    x, y, _ = TRACK.pose_at(s, lat)
    ss, ll = TRACK.project(np.array([[x, y]]))
    assert ll[0] == pytest.approx(lat, abs=1e-9)
    gap = (ss[0] - s + TRACK.length / 2) % TRACK.length - TRACK.length / 2
    assert abs(gap) < 1e-6 or abs(lat) > 0.85  # beyond the arc centre the projection is ambiguous


def test_track_must_close():
    with pytest.raises(ValueError, match="does not close"):
        Track((0, 0, 0), [("line", 1.0), ("arc", 0.5, 90)])


def test_world_file_errors(tmp_path):
    bad = tmp_path / "w.yaml"
    bad.write_text("name: x\n")
    with pytest.raises(CourseError, match="malformed"):
        load_course(bad)
    with pytest.raises(CourseError, match="cannot read"):
        load_course(tmp_path / "none.yaml")


def test_camera_ground_roundtrip():
    cam = CameraModel()
    pts = np.array([[0.4, 0.1], [0.8, -0.2], [1.5, 0.3]])
    back = cam.pixels_to_ground(cam.ground_to_pixels(pts))
    np.testing.assert_allclose(back, pts, atol=1e-9)
    assert np.isnan(cam.pixels_to_ground(np.array([[320.0, 0.0]]))).all()  # above the horizon


def test_rendered_yellow_line_is_where_the_camera_model_says(world, renderer, camera):
    pose = lane_pose(world, 0.3)
    frame = renderer.render(pose)
    # Sample points on the yellow line ahead, project them into the image, expect yellow pixels there.
    to_car = world_to_car(pose)
    for ahead in (0.45, 0.6, 0.8):
        wx, wy, _ = world.track.pose_at(0.3 + ahead, 0.0)
        cx, cy = to_car[:2, :2] @ [wx, wy] + to_car[:2, 2]
        u, v = camera.ground_to_pixels(np.array([[cx, cy]]))[0]
        r, g, b = frame[int(round(v)), int(round(u))].astype(int)
        assert r > 180 and g > 150 and b < 90, (ahead, (r, g, b))


def test_traffic_light_state_is_rendered(world, renderer):
    light = world.props_of("traffic_light")[0]
    pose = lane_pose(world, light["s"] - 0.9)
    corners = renderer.prop_pixels(light, pose)
    assert corners is not None
    x0, y0 = corners.min(axis=0).astype(int)
    x1, y1 = corners.max(axis=0).astype(int)
    for state, channel in (("red", 0), ("green", 1)):
        patch = renderer.render(pose, state)[y0:y1, x0:x1].astype(int)
        lit = (patch[:, :, channel] > 200) & (patch.sum(axis=2) - patch[:, :, channel] < 200)
        assert lit.sum() > 20, state


def test_degradations_are_seeded_and_change_the_image(world, renderer):
    pose = lane_pose(world, 2.0)
    opts = RenderOptions(noise_std=8.0, blur_sigma=1.0, brightness=0.7, color_cast=(1.1, 1.0, 0.9))
    a = renderer.render(pose, options=opts, rng=np.random.default_rng(5))
    b = renderer.render(pose, options=opts, rng=np.random.default_rng(5))
    clean = renderer.render(pose)
    np.testing.assert_array_equal(a, b)
    assert a.mean() < clean.mean()  # darker lighting


@pytest.mark.parametrize("kind", ["mecanum", "ackermann", "tank"])
def test_straight_drive_reaches_commanded_speed(kind):
    car = Vehicle(kind)
    for _ in range(100):
        car.step((0.3, 0.0, 0.0), 0.01)
    assert car.vx == pytest.approx(0.3, abs=1e-6)
    assert car.x == pytest.approx(0.3 * 1.0, abs=0.04)  # lag and acceleration limit cost a little
    assert abs(car.y) < 1e-9


def test_acceleration_is_limited():
    car = Vehicle("mecanum")
    car.step((0.6, 0.0, 0.0), 0.1)
    assert car.vx <= car.limits.max_accel * 0.1 + 1e-9


def test_mecanum_strafes_and_tank_cannot():
    m, t = Vehicle("mecanum"), Vehicle("tank")
    for _ in range(100):
        m.step((0.0, 0.2, 0.0), 0.01)
        t.step((0.0, 0.2, 0.0), 0.01)
    assert m.y > 0.15 and abs(m.x) < 1e-9
    assert t.y == 0.0 and t.x == 0.0


def test_ackermann_steering_is_limited_in_both_directions():
    for sign in (1.0, -1.0):
        car = Vehicle("ackermann")
        for _ in range(300):
            car.step((0.2, 0.0, sign * 5.0), 0.01)
        assert car.steer == pytest.approx(sign * car.geom.max_steer_rad)
        radius = car.vx / abs(car.wz)
        assert radius == pytest.approx(car.geom.wheelbase_m / math.tan(car.geom.max_steer_rad), rel=1e-6)


def test_ackermann_cannot_turn_in_place():
    car = Vehicle("ackermann")
    for _ in range(100):
        car.step((0.0, 0.0, 1.0), 0.01)
    assert car.yaw == 0.0 and car.x == 0.0


def test_metrics_count_departure_and_laps(world):
    x, y, h = lane_pose(world, 1.0)
    car = Vehicle("mecanum", x, y, h)
    m = LaneMetrics(world)
    m.update(car)
    assert m.departures == 0 and abs(m.cross_track) < 1e-9
    x, y, h = lane_pose(world, 1.0, dl=0.08)  # wheels on the yellow line
    car.x, car.y = x, y
    m.update(car)
    assert m.departures == 1 and m.cross_track == pytest.approx(0.08, abs=1e-6)
    m.update(car)
    assert m.departures == 1  # still over the line: the same departure
    s = 1.0
    while s < 1.0 + world.track.length + 0.2:
        s += 0.05
        car.x, car.y, car.yaw = lane_pose(world, s)
        m.update(car)
    assert m.laps == 1
