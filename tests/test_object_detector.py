"""The onnxruntime detector: both YOLO layouts decode to the right boxes; bad model files are refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from roverbt.common.camera_model import CameraModel
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.perception.object_detector import Detection, ModelError, ObjectDetector
from roverbt.perception.workers import road_object_entries
from tests.onnx_graphs import constant_model, ultralytics_names, yolov5_rows, yolov8_columns

FRAME = np.full((480, 640, 3), 90, np.uint8)  # a 640 x 480 frame sits in a 640 x 640 input with 80 px above


def _boxes(dets: list[Detection]) -> dict[str, list[float]]:
    return {d.name: [round(v, 1) for v in d.box] for d in dets}


def test_yolov5_layout_decodes_boxes_scores_and_suppresses_duplicates(tmp_path: Path) -> None:
    raw = yolov5_rows([
        (320.0, 280.0, 40.0, 60.0, 0.9, ROAD_CLASSES.index("park"), 0.95),   # park: x 300..340, y 250..310 in input
        (322.0, 282.0, 40.0, 60.0, 0.8, ROAD_CLASSES.index("park"), 0.9),    # the same sign again: suppressed
        (322.0, 282.0, 40.0, 60.0, 0.9, ROAD_CLASSES.index("go"), 0.9),      # another class on it: kept
        (100.0, 500.0, 200.0, 40.0, 0.9, ROAD_CLASSES.index("crosswalk"), 0.99),
        (500.0, 200.0, 20.0, 20.0, 0.3, ROAD_CLASSES.index("red"), 0.9),     # 0.27 < threshold
    ])
    model = constant_model(tmp_path / "v5.onnx", raw, names=ultralytics_names())
    det = ObjectDetector(model, confidence=0.5, iou=0.45)
    assert det.layout == "yolov5"
    found = det.detect(FRAME)
    assert [d.name for d in found] == ["crosswalk", "park", "go"]
    assert found[1].score == pytest.approx(0.9 * 0.95, abs=1e-5)
    boxes = _boxes(found)
    assert boxes["park"] == [300.0, 170.0, 340.0, 230.0]  # input y - 80 (letterbox pad), scale 1
    assert boxes["crosswalk"] == [0.0, 400.0, 200.0, 440.0]  # clipped at the frame's left edge


def test_yolov8_layout_decodes_without_objectness_and_maps_back_through_the_letterbox(tmp_path: Path) -> None:
    raw = yolov8_columns([
        (160.0, 160.0, 32.0, 32.0, ROAD_CLASSES.index("green"), 0.8),
        (161.0, 161.0, 32.0, 32.0, ROAD_CLASSES.index("green"), 0.7),  # duplicate
        (50.0, 200.0, 20.0, 20.0, ROAD_CLASSES.index("right"), 0.6),
        (50.0, 200.0, 20.0, 20.0, ROAD_CLASSES.index("right"), 0.2),  # below threshold
    ])
    model = constant_model(tmp_path / "v8.onnx", raw, input_shape=(1, 3, 320, 320),
                           names=ultralytics_names(tuple(reversed(ROAD_CLASSES))))
    det = ObjectDetector(model, confidence=0.5)
    assert det.layout == "yolov8"
    assert det.names == tuple(reversed(ROAD_CLASSES))  # the model's own order is used
    found = det.detect(FRAME)  # 640 x 480 -> scale 0.5 into 320 x 240, 40 px pad above
    assert [(d.name, round(d.score, 3)) for d in found] == [(ROAD_CLASSES[::-1][4], 0.8), (ROAD_CLASSES[::-1][1], 0.6)]
    boxes = _boxes(found)
    assert boxes[ROAD_CLASSES[::-1][4]] == [288.0, 208.0, 352.0, 272.0]
    assert boxes[ROAD_CLASSES[::-1][1]] == [80.0, 300.0, 120.0, 340.0]


def test_ground_distance_from_the_box_bottom_and_the_camera_model(tmp_path: Path) -> None:
    camera = CameraModel()
    foot = np.array([[1.2, 0.3]])  # a crosswalk's near edge 1.2 m ahead, 0.3 m left
    u, v = camera.ground_to_pixels(foot)[0]
    raw = yolov5_rows([(u, v - 20.0 + 80.0, 60.0, 40.0, 0.9, ROAD_CLASSES.index("crosswalk"), 0.9)])
    det = ObjectDetector(constant_model(tmp_path / "m.onnx", raw, names=ultralytics_names()), camera=camera,
                         box_bottom_m={"crosswalk": 0.0})
    (found,) = det.detect(FRAME)
    assert found.ground == pytest.approx((1.2, 0.3), abs=1e-3)
    assert found.distance_m == pytest.approx(1.2, abs=1e-3)
    other = ObjectDetector(det.path, camera=camera).detect(np.zeros((240, 320, 3), np.uint8))
    assert other[0].ground is None  # not the camera's frame size: no ground estimate


def test_names_file_serves_a_model_without_metadata(tmp_path: Path) -> None:
    model = constant_model(tmp_path / "plain.onnx", yolov5_rows([]))
    with pytest.raises(ModelError, match="no 'names'"):
        ObjectDetector(model)
    (tmp_path / "data.yaml").write_text("names:\n" + "".join(f"  {i}: {n}\n" for i, n in enumerate(ROAD_CLASSES)))
    assert ObjectDetector(model, names=tmp_path / "data.yaml").names == ROAD_CLASSES
    (tmp_path / "names.txt").write_text("\n".join(ROAD_CLASSES) + "\n")
    assert ObjectDetector(model, names=tmp_path / "names.txt").names == ROAD_CLASSES


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p, "no such model file"),
        (lambda p: (p.write_bytes(b"\x00not a model"), p)[1], "not a usable ONNX model"),
        (lambda p: constant_model(p, np.zeros((1, 30, 9), np.float32), names=ultralytics_names()),
         "matches neither YOLOv5"),
        (lambda p: constant_model(p, yolov5_rows([]), names={0: "cat", 1: "dog"}), "do not match the six"),
        (lambda p: constant_model(p, yolov5_rows([], classes=6), names=ultralytics_names() | {6: "car"}),
         "do not match the six"),
        (lambda p: constant_model(p, yolov5_rows([]), input_shape=(1, 1, 64, 64), names=ultralytics_names()),
         "is not \\[1, 3, H, W\\]"),
        (lambda p: constant_model(p, yolov5_rows([]), names="not a list"), "'names' is not"),
    ],
    ids=["missing", "corrupt", "wrong-layout", "wrong-classes", "seven-classes", "grey-input", "bad-names"],
)
def test_bad_model_files_name_the_file_and_the_problem(tmp_path: Path, make, message: str) -> None:
    path = make(tmp_path / "model.onnx")
    with pytest.raises(ModelError, match=message) as info:
        ObjectDetector(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_unusable_frames_are_skipped_and_counted(tmp_path: Path) -> None:
    det = ObjectDetector(constant_model(tmp_path / "m.onnx", yolov5_rows([]), names=ultralytics_names()))
    for bad in (None, np.zeros((480, 640), np.uint8), np.zeros((4, 4, 3), np.uint8), np.zeros((480, 640, 3)),
                "frame"):
        result = det.process(bad, 0.0)
        assert result.frame_skipped and road_object_entries(result) == {}
    assert det.skipped_frames == 5
    assert not det.process(FRAME, 0.0).frame_skipped


def test_parking_mode_can_take_the_park_sign_from_the_detector(tmp_path: Path) -> None:
    import py_trees

    from roverbt.common import keys
    from roverbt.common.clock import SimClock
    from roverbt.config import Config, ConfigError
    from roverbt.hardware.none import RecordingChassis
    from roverbt.hardware.robot import Robot
    from roverbt.modes import get_mode
    from roverbt.session import TreeSession

    raw = yolov5_rows([(330.0, 200.0, 30.0, 30.0, 0.9, ROAD_CLASSES.index("park"), 0.9),
                       (500.0, 180.0, 20.0, 40.0, 0.9, ROAD_CLASSES.index("red"), 0.9)])
    model = constant_model(tmp_path / "m.onnx", raw, names=ultralytics_names())
    config = Config().with_overrides({"park_sign": {"finder": "detector"}, "detector": {"model": str(model)}})
    clock = SimClock()
    session = TreeSession(get_mode("parking"), Robot(RecordingChassis(clock.now), odometry=_StillOdometry()), config,
                          clock)
    frame = FRAME.copy()
    frame[106:136, 316:346] = (20, 90, 200)  # the sign's blue face, a pixel off the detector's box
    session.perceive(frame, 1.25)
    session.inbox.commit()
    storage = py_trees.blackboard.Blackboard.storage
    sign = storage[keys.PARK_SIGN.path]
    # The foot comes from the face's lower edge measured in colour (the lower boundary of row 135, the last blue one,
    # is at 135.5: pixel k is centred on k), not from the box; across, it is the middle of that edge (columns 316
    # to 345 span 315.5 to 345.5).
    foot = CameraModel().pixels_to_plane(np.array([[330.5, 135.5]]), config.park_sign.face_bottom_m)[0]
    assert sign.stamp == 1.25 and (sign.value.x_m, sign.value.y_m) == pytest.approx(tuple(foot), abs=1e-6)
    assert storage[keys.TRAFFIC_LIGHT.path].value == "red"
    assert [d.name for d in storage[keys.OBJECTS.path].value] == ["park", "red"]
    session.perceive(FRAME, 1.5)  # a park box with no blue face in it: no sighting
    session.inbox.commit()
    assert storage[keys.PARK_SIGN.path].value is None and storage[keys.PARK_SIGN.path].stamp == 1.5
    session.shutdown()
    with pytest.raises(ConfigError, match="park_sign.finder must be 'colour' or 'detector'"):
        Config().with_overrides({"park_sign": {"finder": "sonar"}})


class _StillOdometry:
    def pose(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)
