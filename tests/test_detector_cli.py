"""``roverbt detect``, ``eval-detector`` and ``dataset`` on rendered frames; bad input exits 2 with one line."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roverbt.cli import main
from roverbt.common.course import CourseMap
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.hardware.sim.prop_boxes import prop_boxes
from roverbt.hardware.sim.renderer import Renderer
from roverbt.models import model_path
from roverbt.tools.detection_frames import split_labels
from tests.onnx_graphs import constant_model, ultralytics_names, yolov5_rows


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _write_view(path: Path, renderer: Renderer, world: CourseMap, s: float, light: str = "red") -> list[str]:
    """Renders the view from the outer lane at arc length ``s``; returns the classes of the labels in it."""
    pose = world.track.pose_at(s, -0.18)
    cv2.imwrite(str(path), cv2.cvtColor(renderer.render(pose, light), cv2.COLOR_RGB2BGR))
    labels, _ = split_labels(prop_boxes(renderer, pose, light))
    return sorted({b.name for b in labels})


def test_detect_lists_the_props_in_a_rendered_frame(tmp_path: Path, capsys, renderer: Renderer,
                                                    world: CourseMap) -> None:
    light = next(p for p in world.props if p["type"] == "traffic_light")
    frame = tmp_path / "approach.png"
    expected = _write_view(frame, renderer, world, light["s"] - 0.9, "green")
    assert expected == ["crosswalk", "green"]  # and, too small to be a label, the go sign far ahead
    code, out, err = _run(capsys, "detect", str(frame), "--json", "--save", str(tmp_path / "annotated"))
    assert code == 0, err
    (result,) = [json.loads(line) for line in out.splitlines()]
    assert result["input"] == str(frame) and (result["width"], result["height"]) == (640, 480)
    assert sorted({d["class"] for d in result["detections"]}) == expected
    for d in result["detections"]:
        x1, y1, x2, y2 = d["box"]
        assert 0 <= x1 < x2 <= 640 and 0 <= y1 < y2 <= 480 and 0 < d["score"] <= 1
    crosswalk = next(d for d in result["detections"] if d["class"] == "crosswalk")
    # The near edge of the crosswalk lies ahead by the arc-length difference (a straight piece of road).
    near_edge = world.props_of("crosswalk")[0]["s"] - (light["s"] - 0.9)
    assert crosswalk["ground_m"][0] == pytest.approx(near_edge, abs=0.08)
    assert (tmp_path / "annotated" / "approach.jpg").is_file()


def test_detect_text_output_and_unreadable_inputs(tmp_path: Path, capsys, renderer: Renderer, world: CourseMap) -> None:
    sign = next(p for p in world.props if p.get("kind") == "park")
    good = tmp_path / "park.png"
    _write_view(good, renderer, world, sign["s"] - 1.0)
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"not an image")
    code, out, err = _run(capsys, "detect", str(good), str(bad))
    assert code == 0
    assert out.startswith(f"{good}: park ") and " m" in out
    assert "skipped" in err and "1 input(s) skipped, 1 processed" in err
    code, _, err = _run(capsys, "detect", str(bad))
    assert code == 2 and "no input could be read" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["detect", "/no/such/picture.png"], "/no/such/picture.png: no such file"),
        (["detect", "{frame}", "--model", "{tmp}/missing.onnx"], "missing.onnx: no such model file"),
        (["detect", "{frame}", "--model", "{tmp}/garbage.onnx"], "garbage.onnx: not a usable ONNX model"),
        (["detect", "{frame}", "--model", "{tmp}/cats.onnx"], "do not match the six"),
        (["detect", "{frame}", "--conf", "1.5"], "--conf 1.5 must lie between 0 and 1"),
        (["eval-detector", "--model", "{tmp}/wrong_layout.onnx"], "matches neither YOLOv5"),
    ],
    ids=["no-input", "no-model", "corrupt-model", "wrong-classes", "bad-conf", "wrong-layout"],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys, args: list[str], message: str) -> None:
    frame = tmp_path / "f.png"
    cv2.imwrite(str(frame), np.zeros((480, 640, 3), np.uint8))
    (tmp_path / "garbage.onnx").write_bytes(b"\x08\x01garbage")
    constant_model(tmp_path / "cats.onnx", yolov5_rows([]), names={0: "cat", 1: "dog"})
    constant_model(tmp_path / "wrong_layout.onnx", np.zeros((1, 8, 100), np.float32), names=ultralytics_names())
    argv = [a.format(tmp=tmp_path, frame=frame) for a in args]
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_eval_detector_scores_a_model_that_finds_nothing(tmp_path: Path, capsys) -> None:
    blind = constant_model(tmp_path / "blind.onnx", yolov5_rows([]), names=ultralytics_names())
    code, out, _ = _run(capsys, "eval-detector", "--model", str(blind), "--frames", "40", "--json")
    assert code == 0
    r = json.loads(out)
    assert r["frames"] == 40 and r["map50"] == 0.0 and r["false_positive_rate_empty"] == 0.0
    assert set(r["ap50_per_class"]) == set(ROAD_CLASSES) and r["latency_ms_median"] > 0
    assert r["recall"] == 0.0


def test_shipped_model_scores_well_on_a_short_evaluation(capsys) -> None:
    code, out, _ = _run(capsys, "eval-detector", "--frames", "150", "--seed", "2024", "--json")
    assert code == 0
    r = json.loads(out)
    assert r["model"] == str(model_path("road_detector.onnx"))
    assert r["map50"] >= 0.9 and r["false_positive_rate_empty"] <= 0.05
    assert r["matched_iou_mean"] >= 0.85 and r["bottom_edge_error_px_median"] <= 2.0


def test_dataset_writes_the_yolo_layout(tmp_path: Path, capsys) -> None:
    code, out, _ = _run(capsys, "dataset", str(tmp_path / "d"), "--train", "6", "--val", "2", "--test", "0")
    assert code == 0 and "train: 6 frames" in out
    assert len(list((tmp_path / "d" / "images" / "train").glob("*.jpg"))) == 6
    assert len(list((tmp_path / "d" / "labels" / "val").glob("*.txt"))) == 2
    assert not (tmp_path / "d" / "images" / "test").exists()
    assert "test:" not in (tmp_path / "d" / "data.yaml").read_text()


def test_detect_reads_every_frame_of_a_video(tmp_path: Path, capsys, renderer: Renderer, world: CourseMap) -> None:
    light = next(p for p in world.props if p["type"] == "traffic_light")
    video = tmp_path / "drive.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10, (640, 480))
    distances = (1.2, 1.0, 0.8)
    for d in distances:
        frame = renderer.render(world.track.pose_at(light["s"] - d, -0.18), "red")
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    code, out, _ = _run(capsys, "detect", str(video), "--json")
    assert code == 0
    results = [json.loads(line) for line in out.splitlines()]
    assert [r["input"] for r in results] == [f"{video}#{i}" for i in range(3)]
    for r, d in zip(results, distances, strict=True):
        red = next(x for x in r["detections"] if x["class"] == "red")
        assert red["ground_m"][0] == pytest.approx(d, abs=0.06)  # the light's foot, from its housing's lower edge
