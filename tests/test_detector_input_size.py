"""The detector's input size: the graph's static shape, else ``detector.input_size`` / ``--imgsz``, else the
``imgsz`` metadata; a dynamic-shape model with none of them, or a size that contradicts a static shape, is refused."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roverbt.cli import main
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.config import Config, ConfigError, load_config
from roverbt.perception.object_detector import DetectorConfig, ModelError, ObjectDetector
from roverbt.perception.workers import make_road_detector
from tests.onnx_graphs import add_metadata, constant_model, ultralytics_names, yolov5_rows

DYNAMIC = (1, 3, "height", "width")
# A park sign at x 300..340, y 210..270 in network-input pixels.
PARK = yolov5_rows([(320.0, 240.0, 40.0, 60.0, 0.9, ROAD_CLASSES.index("park"), 0.9)])


def _static(tmp_path: Path, shape: tuple = (1, 3, 256, 320)) -> Path:
    return constant_model(tmp_path / "static.onnx", PARK, input_shape=shape, names=ultralytics_names())


def _dynamic(tmp_path: Path, imgsz: object = None) -> Path:
    path = constant_model(tmp_path / "dynamic.onnx", PARK, input_shape=DYNAMIC, names=ultralytics_names())
    return path if imgsz is None else add_metadata(path, imgsz=imgsz)


def _one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_a_static_input_shape_is_read_from_the_graph(tmp_path: Path) -> None:
    path = _static(tmp_path)
    assert ObjectDetector(path).input_size == (256, 320)
    assert ObjectDetector(path, input_size=(256, 320)).input_size == (256, 320)  # agreeing with it is fine


@pytest.mark.parametrize(("imgsz", "expected"),
                         [([480, 640], (480, 640)), ("[384, 512]", (384, 512)), (416, (416, 416))],
                         ids=["list", "list-text", "square"])
def test_a_dynamic_shape_takes_the_imgsz_metadata(tmp_path: Path, imgsz: object, expected: tuple[int, int]) -> None:
    det = ObjectDetector(_dynamic(tmp_path, imgsz))
    assert det.input_size == expected
    blob, _ = det.preprocess(np.zeros((480, 640, 3), np.uint8))
    assert blob.shape == (1, 3, *expected)


def test_a_dynamic_shape_without_imgsz_metadata_is_refused(tmp_path: Path) -> None:
    path = _dynamic(tmp_path)
    with pytest.raises(ModelError) as info:
        ObjectDetector(path)
    assert _one_line(info) == (
        f"{path}: the model's input size is dynamic and it carries no 'imgsz' metadata; give the size it was trained "
        "at with detector.input_size (or --imgsz on detect / eval-detector)")


def test_unreadable_imgsz_metadata_is_refused_too(tmp_path: Path) -> None:
    path = _dynamic(tmp_path, "big")
    with pytest.raises(ModelError, match="'imgsz' metadata 'big' is not a size; give the size it was trained") as info:
        ObjectDetector(path)
    assert str(path) in _one_line(info)


def test_a_dynamic_shape_runs_at_the_given_input_size(tmp_path: Path) -> None:
    det = ObjectDetector(_dynamic(tmp_path), confidence=0.5, input_size=(480, 640))
    assert det.input_size == (480, 640)
    frame = np.full((240, 320, 3), 90, np.uint8)  # scaled by 2 into 480 x 640, no padding
    assert det.preprocess(frame)[0].shape == (1, 3, 480, 640)
    (found,) = det.detect(frame)
    assert found.name == "park" and [round(v, 1) for v in found.box] == [150.0, 105.0, 170.0, 135.0]


def test_the_given_input_size_wins_over_the_metadata_of_a_dynamic_shape(tmp_path: Path) -> None:
    assert ObjectDetector(_dynamic(tmp_path, [640, 640]), input_size=[480, 640]).input_size == (480, 640)


def test_an_input_size_that_contradicts_a_static_shape_is_refused(tmp_path: Path) -> None:
    path = _static(tmp_path)
    with pytest.raises(ModelError) as info:
        ObjectDetector(path, input_size=(480, 640))
    text = _one_line(info)
    assert text.startswith(f"{path}: the model's input is fixed at 256x320 and the configured input size 480x640 "
                           "differs")
    assert "drop detector.input_size / --imgsz" in text and "export" in text


def test_the_road_detector_takes_the_config_input_size(tmp_path: Path) -> None:
    config = Config().with_overrides({"detector": {"model": str(_dynamic(tmp_path)), "input_size": "480x640"}})
    assert config.detector.input_size == (480, 640)
    assert make_road_detector(config).input_size == (480, 640)


@pytest.mark.parametrize("value", [[480, 640], (480, 640), "480x640", " 480 X 640 "])
def test_the_config_normalises_the_input_size_to_a_tuple_of_ints(value: object) -> None:
    assert DetectorConfig(input_size=value).input_size == (480, 640)
    assert DetectorConfig(input_size="640").input_size == (640, 640)
    assert DetectorConfig().input_size is None


@pytest.mark.parametrize("value", [[0, 640], [480], [480, 640, 3], [480.0, 640], [True, 640], [-32, 640], "480x",
                                   "0", "big"])
def test_the_config_rejects_an_input_size_that_is_not_two_positive_ints(value: object) -> None:
    with pytest.raises(ValueError, match="detector.input_size .* is not an input size: give two positive whole"):
        DetectorConfig(input_size=value)


def test_a_config_file_with_input_size_0_640_is_refused_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("detector:\n  input_size: [0, 640]\n")
    with pytest.raises(ConfigError, match="detector.input_size") as info:
        load_config(path)
    assert str(path) in _one_line(info)


def test_a_config_file_may_give_the_input_size_as_a_list(tmp_path: Path) -> None:
    path = tmp_path / "size.yaml"
    path.write_text("detector:\n  input_size: [480, 640]\n")
    assert load_config(path).detector.input_size == (480, 640)


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _image(tmp_path: Path) -> Path:
    path = tmp_path / "frame.png"
    cv2.imwrite(str(path), np.full((240, 320, 3), 90, np.uint8))
    return path


def test_detect_with_imgsz_runs_a_dynamic_shape_model(tmp_path: Path, capsys) -> None:
    model, image = _dynamic(tmp_path), _image(tmp_path)
    code, out, err = _run(capsys, "detect", str(image), "--model", str(model), "--imgsz", "480x640", "--json")
    assert code == 0, err
    (result,) = [json.loads(line) for line in out.splitlines()]
    assert [(d["class"], d["box"]) for d in result["detections"]] == [("park", [150.0, 105.0, 170.0, 135.0])]
    code, out, err = _run(capsys, "detect", str(image), "--model", str(model))  # no size anywhere: refused
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "carries no 'imgsz' metadata" in err and "--imgsz on detect / eval-detector" in err


def test_imgsz_overrides_the_config_input_size(tmp_path: Path, capsys) -> None:
    model, image = _dynamic(tmp_path), _image(tmp_path)
    config = tmp_path / "config.yaml"
    config.write_text(f"detector:\n  model: {model}\n  input_size: 320x320\n")
    code, out, err = _run(capsys, "detect", str(image), "--config", str(config), "--imgsz", "480x640", "--json")
    assert code == 0, err
    (result,) = [json.loads(line) for line in out.splitlines()]
    assert result["detections"][0]["box"] == [150.0, 105.0, 170.0, 135.0]  # 480 x 640, not 320 x 320


def test_eval_detector_takes_imgsz(tmp_path: Path, capsys) -> None:
    code, out, err = _run(capsys, "eval-detector", "--model", str(_dynamic(tmp_path)), "--imgsz", "256x320",
                          "--frames", "3", "--json")
    assert code == 0, err
    assert json.loads(out)["frames"] == 3


def test_imgsz_contradicting_a_static_shape_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    code, out, err = _run(capsys, "detect", str(_image(tmp_path)), "--model", str(_static(tmp_path)),
                          "--imgsz", "640")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "fixed at 256x320 and the configured input size 640x640 differs" in err


@pytest.mark.parametrize("value", ["0", "480x", "x640", "480x640x3", "-480", "big", "480.5"])
@pytest.mark.parametrize("command", ["detect", "eval-detector"])
def test_a_bad_imgsz_is_a_usage_error(tmp_path: Path, capsys, command: str, value: str) -> None:
    args = [command, str(_image(tmp_path))] if command == "detect" else [command]
    with pytest.raises(SystemExit) as info:
        main([*args, "--model", str(_dynamic(tmp_path)), f"--imgsz={value}"])
    out, err = capsys.readouterr()
    assert info.value.code == 2 and out == "" and err.count("\n") == 1
    assert f"argument --imgsz: {value!r} is not an input size: give N (square) or HxW such as 480x640" in err
