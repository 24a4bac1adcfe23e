"""Shared fixtures. The roverbt pytest plugin (blackboard cleared around each test) loads via its entry point."""

from __future__ import annotations

import numpy as np
import pytest

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap, load_course
from roverbt.hardware.sim.renderer import Renderer


@pytest.fixture(scope="session")
def world() -> CourseMap:
    return load_course()


@pytest.fixture(scope="session")
def camera() -> CameraModel:
    return CameraModel()


@pytest.fixture(scope="session")
def renderer(world: CourseMap, camera: CameraModel) -> Renderer:
    return Renderer(world, camera)


def lane_pose(world: CourseMap, s: float, dl: float = 0.0, dyaw: float = 0.0) -> tuple[float, float, float]:
    """A pose on the outer lane centre at arc length ``s``, shifted ``dl`` left and turned ``dyaw`` rad."""
    x, y, h = world.track.pose_at(s, world.lane_centre_offset() + dl)
    return x, y, h + dyaw


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
