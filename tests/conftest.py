"""Shared fixtures. The roverbt pytest plugin (blackboard cleared around each test) loads via its entry point."""

from __future__ import annotations

import numpy as np
import pytest

from roverbt.hardware.camera_model import CameraModel
from roverbt.hardware.sim.renderer import Renderer
from roverbt.hardware.sim.world import World, load_world


@pytest.fixture(scope="session")
def world() -> World:
    return load_world()


@pytest.fixture(scope="session")
def camera() -> CameraModel:
    return CameraModel()


@pytest.fixture(scope="session")
def renderer(world: World, camera: CameraModel) -> Renderer:
    return Renderer(world, camera)


def lane_pose(world: World, s: float, dl: float = 0.0, dyaw: float = 0.0) -> tuple[float, float, float]:
    """A pose on the outer lane centre at arc length ``s``, shifted ``dl`` left and turned ``dyaw`` rad."""
    x, y, h = world.track.pose_at(s, world.lane_centre_offset() + dl)
    return x, y, h + dyaw


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
