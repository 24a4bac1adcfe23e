"""Real photos with a usable licence, read where the installed packages keep them (never copied into the repo):
scikit-image's ``astronaut.png`` (public domain) and ``camera.png`` (CC0), matplotlib's ``grace_hopper.jpg``
(public domain; mediapipe depends on matplotlib)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import cv2
import numpy as np
import pytest


def _package_dir(name: str) -> Path:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        pytest.skip(f"{name} is not installed")
    return Path(next(iter(spec.submodule_search_locations)))


def photo(name: str) -> Path:
    """The path of ``astronaut``, ``camera`` or ``grace_hopper``."""
    if name == "grace_hopper":
        path = _package_dir("matplotlib") / "mpl-data" / "sample_data" / "grace_hopper.jpg"
    else:
        path = _package_dir("skimage") / "data" / f"{name}.png"
    if not path.is_file():
        pytest.skip(f"{path} is not installed")
    return path


def rgb(name: str) -> np.ndarray:
    """The photo as an RGB uint8 array (camera.png, a grey photo, with three equal channels)."""
    bgr = cv2.imread(str(photo(name)), cv2.IMREAD_COLOR)
    assert bgr is not None
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
