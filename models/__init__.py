"""The models roverbt ships (package data): the road-object detector's ONNX file and its model card. The
training script beside them makes the detector (it needs the ``train`` extra)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def model_path(name: str) -> Path:
    """The path of a shipped model file, e.g. ``model_path("road_detector.onnx")``."""
    return Path(str(resources.files(__name__) / name))
