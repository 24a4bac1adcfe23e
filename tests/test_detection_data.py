"""Labelled simulator frames: boxes fit the rendered props, hidden props are not labels, YOLO files round-trip."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.hardware.sim.prop_boxes import prop_boxes
from roverbt.hardware.sim.renderer import Renderer
from roverbt.perception.letterbox import letterbox
from roverbt.perception.yolo_dataset import iter_split, read_names, write_data_yaml, write_split
from roverbt.perception.yolo_decode import iou_matrix
from roverbt.tools.detection_frames import DetectionFrames, split_labels


def _pose_before(world: CourseMap, prop: dict, distance: float, lateral: float = -0.18) -> tuple[float, float, float]:
    """``distance`` straight back from the lane point abreast of the prop, facing the road's direction there."""
    x, y, h = world.track.pose_at(prop["s"], lateral)
    return x - distance * math.cos(h), y - distance * math.sin(h), h


def _prop(world: CourseMap, **match) -> dict:
    return next(p for p in world.props if all(p.get(k) == v for k, v in match.items()))


def _mask_box(mask: np.ndarray, near: tuple[float, ...], margin: int = 15) -> tuple[int, int, int, int]:
    """Bounding box of the mask's pixels within ``margin`` of the box ``near`` (other props stay out)."""
    keep = np.zeros_like(mask)
    x1, y1 = max(0, int(near[0]) - margin), max(0, int(near[1]) - margin)
    keep[y1:int(near[3]) + margin, x1:int(near[2]) + margin] = True
    ys, xs = np.nonzero(mask & keep)
    return xs.min(), ys.min(), xs.max() + 1, ys.max() + 1


def _iou(a, b) -> float:
    return float(iou_matrix(np.array([a], float), np.array([b], float))[0, 0])


@pytest.mark.parametrize("distance", [0.9, 1.4, 2.2])
def test_sign_label_is_the_rendered_face(world: CourseMap, renderer: Renderer, distance: float) -> None:
    sign = _prop(world, kind="park")
    pose = _pose_before(world, sign, distance)
    frame = renderer.render(pose, "red")
    (box,) = [b for b in prop_boxes(renderer, pose, "red") if b.name == "park"]
    blue = (frame[:, :, 2] > 150) & (frame[:, :, 0] < 60)
    assert _iou(_mask_box(blue, box.box), box.box) > 0.8
    assert box.visible == pytest.approx(1.0)
    # The sign's foot is `distance` along the road ahead, the car facing down the road.
    assert box.distance_m == pytest.approx(distance, abs=0.03)


def test_traffic_light_label_carries_the_lit_lamp(world: CourseMap, renderer: Renderer) -> None:
    light = _prop(world, type="traffic_light")
    pose = _pose_before(world, light, 1.0)
    for state in ("red", "green"):
        (box,) = [b for b in prop_boxes(renderer, pose, state) if b.name in ("red", "green")]
        assert box.name == state
        frame = renderer.render(pose, state)
        dark = (frame.max(axis=2) < 45)  # the housing
        assert _iou(_mask_box(dark, box.box), box.box) > 0.7


def test_crosswalk_label_covers_its_stripes(world: CourseMap, renderer: Renderer) -> None:
    xw = world.props_of("crosswalk")[0]
    pose = _pose_before(world, xw, 0.9)
    (box,) = [b for b in prop_boxes(renderer, pose, "red") if b.name == "crosswalk"]
    frame = renderer.render(pose, "red")
    x1, y1, x2, y2 = (int(round(v)) for v in box.box)
    white = frame.min(axis=2) > 200
    inside = white[y1:y2, x1:x2].sum()
    band = white[y1:y2].sum()  # white in the same rows: the stripes and, outside the box, nothing but edge lines
    assert inside > 0.8 * band
    assert box.distance_m == pytest.approx(0.9, abs=0.05)


def test_props_mostly_out_of_frame_or_tiny_are_ignored_not_labels(world: CourseMap, renderer: Renderer) -> None:
    sign = _prop(world, kind="go")
    x, y, h = _pose_before(world, sign, 0.8)
    # Turned right until the sign is cut by the frame's left edge.
    turned = None
    for deg in range(0, 60, 2):
        boxes = [b for b in prop_boxes(renderer, (x, y, h - math.radians(deg)), "red") if b.name == "go"]
        if boxes and 0.05 < boxes[0].visible < 0.5:
            turned = boxes
            break
    assert turned is not None
    labels, ignored = split_labels(turned)
    assert not labels and ignored[0].name == "go"
    far = [b for b in prop_boxes(renderer, _pose_before(world, sign, 6.0), "red") if b.name == "go"]
    assert far and split_labels(far)[0] == []


def test_frames_are_deterministic_per_seed_and_cover_every_class_and_empty_views(world: CourseMap) -> None:
    a = [f for f in itertools.islice(DetectionFrames(world, seed=3), 120)]
    b = [f for f in itertools.islice(DetectionFrames(world, seed=3), 5)]
    c = next(iter(DetectionFrames(world, seed=4)))
    assert all(np.array_equal(x.image, y.image) and x.labels == y.labels for x, y in zip(a, b, strict=False))
    assert not np.array_equal(a[0].image, c.image)
    names = {lab.name for f in a for lab in f.labels}
    assert names == set(ROAD_CLASSES)
    empty = sum(1 for f in a if not f.labels and not f.ignored)
    assert 5 <= empty <= 45


def test_yolo_layout_round_trip(tmp_path: Path, world: CourseMap) -> None:
    frames = list(itertools.islice(DetectionFrames(world, seed=5), 12))
    assert write_split(tmp_path, "val", frames, ROAD_CLASSES) == 12
    data = yaml.safe_load(write_data_yaml(tmp_path, ROAD_CLASSES, ["val"]).read_text())
    assert data["names"] == dict(enumerate(ROAD_CLASSES)) and data["val"] == "images/val"
    assert read_names(tmp_path) == ROAD_CLASSES
    rows = list(iter_split(tmp_path, "val", len(ROAD_CLASSES)))
    assert len(rows) == 12
    for (image_path, labels), frame in zip(rows, frames, strict=True):
        image = cv2.imread(str(image_path))
        assert image.shape == frame.image.shape
        assert len(labels) == len(frame.labels)
        for row, lab in zip(labels, frame.labels, strict=True):
            assert ROAD_CLASSES[int(row[0])] == lab.name
            x1, y1, x2, y2 = lab.box
            assert row[1:] == pytest.approx([(x1 + x2) / 1280, (y1 + y2) / 960, (x2 - x1) / 640, (y2 - y1) / 480],
                                            abs=1e-5)


def test_letterbox_places_and_maps_back(world: CourseMap) -> None:
    image = np.random.default_rng(0).integers(0, 255, (480, 640, 3), np.uint8)
    out, place = letterbox(image, (256, 320))
    assert out.shape == (256, 320, 3) and (place.scale, place.pad_x, place.pad_y) == (0.5, 0.0, 8.0)
    assert (out[:8] == 114).all() and (out[-8:] == 114).all()
    boxes = np.array([[10.0, 20.0, 300.0, 400.0]])
    assert place.to_image(place.to_input(boxes)) == pytest.approx(boxes)
    tall, place = letterbox(image, (640, 320))
    assert place.pad_x == 0 and place.pad_y == 200.0 and tall.shape == (640, 320, 3)


def test_a_different_camera_mount_moves_the_labels_with_the_picture(world: CourseMap) -> None:
    cam = CameraModel(pitch_deg=30.0)
    r = Renderer(world, cam)
    sign = _prop(world, kind="right")
    pose = _pose_before(world, sign, 1.0)
    (box,) = [b for b in prop_boxes(r, pose, "red") if b.name == "right"]
    frame = r.render(pose, "red")
    blue = (frame[:, :, 2] > 150) & (frame[:, :, 0] < 60)
    assert _iou(_mask_box(blue, box.box), box.box) > 0.8


def test_traffic_light_can_be_scripted_and_the_detector_sees_each_state(world: CourseMap, camera: CameraModel) -> None:
    from roverbt.common.course import CourseError
    from roverbt.hardware.sim.backend import SimCar
    from roverbt.perception.object_detector import ObjectDetector

    light = _prop(world, type="traffic_light")
    car = SimCar(world, "mecanum", camera, start=_pose_before(world, light, 1.0))
    car.script_light([(0.0, "green"), (2.0, "red"), (5.0, "green")])
    detector = ObjectDetector()
    seen = []
    for t in (0.5, 3.0, 6.0):
        car.time = t
        seen.append(detector.process(car.render(), t).traffic_light)
    assert seen == ["green", "red", "green"]
    with pytest.raises(CourseError, match="states must be one of"):
        car.script_light([(0.0, "amber")])
    with pytest.raises(CourseError, match="times must rise"):
        car.script_light([(3.0, "red"), (1.0, "green")])


def test_a_world_file_can_script_the_light(tmp_path: Path) -> None:
    from roverbt.common.course import default_course_path, load_course

    data = yaml.safe_load(default_course_path().read_text())
    data["traffic_light"]["script"] = [[0, "green"], [12.5, "red"]]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data))
    w = load_course(path)
    assert [w.light_state(t) for t in (0.0, 12.4, 12.5, 100.0)] == ["green", "green", "red", "red"]
