"""The park-sign finder on the simulator's frames: the foot it measures against the world's sign."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roverbt.common.course import load_course
from roverbt.common.geometry import relative
from roverbt.config import Config
from roverbt.hardware.sim.renderer import Renderer
from roverbt.perception.park_sign import ParkSignFinder


@pytest.fixture(scope="module")
def scene():
    config = Config()
    world = load_course(None)
    renderer = Renderer(world, config.camera, config.sim.texture_m_per_px)
    finder = ParkSignFinder(config.camera, config.park_sign.face_bottom_m)
    sign = next(p for p in world.props_of("sign") if p["kind"] == "park")
    return world, renderer, finder, world.track.pose_at(sign["s"], sign["lateral"])


# Where the parking trials first see the sign: 0.6 to 0.9 m before it, off the lane centre and turned either way
# (the face is then seen at an angle, its lower edge tilted in the image).
@pytest.mark.parametrize("s, lateral, yaw_deg", [(3.75, -0.18, 0.0), (3.75, -0.08, 8.0), (3.95, -0.28, -8.0),
                                                 (3.85, -0.18, 8.0), (4.05, -0.08, -8.0)])
def test_the_foot_is_measured_to_the_millimetre(scene, s, lateral, yaw_deg):
    world, renderer, finder, sign = scene
    x, y, yaw = world.track.pose_at(s, lateral)
    pose = (x, y, yaw + math.radians(yaw_deg))
    sighting = finder.process(renderer.render(pose, "red"), 0.0)
    assert sighting is not None
    truth = relative(pose, (sign[0], sign[1], 0.0))
    assert math.hypot(sighting.x_m - truth[0], sighting.y_m - truth[1]) < 0.003


def test_a_face_cut_by_the_frame_border_is_not_measured(scene):
    world, renderer, finder, _ = scene
    x, y, yaw = world.track.pose_at(3.95, -0.28)
    frame = renderer.render((x, y, yaw + math.radians(-8.0)), "red")
    assert finder.measure(frame, (60, 100, 160, 215)) is not None  # the face spans columns 72 to 143
    cut = np.ascontiguousarray(frame[:, 100:])  # the face's lower left corner falls outside
    assert finder.measure(cut, (0, 100, 60, 215)) is None
    assert finder.measure(frame, (90, 100, 160, 215), pad=0) is None  # ... or outside the box
