"""A short smoke run of the training script: it learns, and its export is a model the worker accepts."""

from __future__ import annotations

import importlib.util
import itertools
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch", reason="the training smoke run needs the train extra (pip install -e \".[train]\")")
pytest.importorskip("onnx")

from roverbt.common.road_classes import ROAD_CLASSES  # noqa: E402
from roverbt.perception.object_detector import ObjectDetector  # noqa: E402
from roverbt.perception.yolo_dataset import write_data_yaml, write_split  # noqa: E402
from roverbt.tools.detection_frames import DetectionFrames  # noqa: E402

SCRIPT = Path(__file__).resolve().parent.parent / "models" / "train_road_detector.py"


def _load_script():
    spec = importlib.util.spec_from_file_location("train_road_detector", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_training_smoke_run_learns_and_exports_a_usable_model(tmp_path: Path, world, capsys) -> None:
    data = tmp_path / "data"
    frames = DetectionFrames(world, seed=11, empty_share=0.0)
    write_split(data, "train", itertools.islice(frames, 16), ROAD_CLASSES)
    write_split(data, "val", itertools.islice(frames, 4), ROAD_CLASSES)
    write_data_yaml(data, ROAD_CLASSES, ["train", "val"])
    out = tmp_path / "m.onnx"
    train = _load_script()
    assert train.main(["--data", str(data), "--epochs", "4", "--batch", "8", "--lr", "0.01", "--threads", "1",
                       "--out", str(out)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.startswith("{")]
    assert len(rows) == 4 and rows[-1]["loss"] < rows[0]["loss"]
    assert out.with_suffix(".pt").is_file()
    det = ObjectDetector(out, confidence=0.01)
    assert det.names == ROAD_CLASSES and det.layout == "yolov5" and det.input_size == train.INPUT_SIZE
    found = det.detect(np.full((480, 640, 3), 100, np.uint8))
    assert all(d.name in ROAD_CLASSES and 0.01 <= d.score <= 1.0 for d in found)


def test_training_refuses_a_folder_that_is_not_a_dataset(tmp_path: Path, capsys) -> None:
    assert _load_script().main(["--data", str(tmp_path), "--epochs", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "data.yaml" in err and "\n" not in err
