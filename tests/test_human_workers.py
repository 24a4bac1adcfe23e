"""The MediaPipe workers: what they post, that they hand MediaPipe the RGB frame as it is, that they refuse a
model the wheel lacks without downloading anything, and that several live and close in one process."""

from __future__ import annotations

import json
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from roverbt.common import keys
from roverbt.common.workers import Worker
from roverbt.config import Config, ConfigError
from roverbt.perception.human import drawing, model_files
from roverbt.perception.human.config import (
    FaceConfig,
    HandsConfig,
    ObjectronConfig,
    PoseConfig,
    SegmentationConfig,
)
from roverbt.perception.human.model_files import ModelFileError
from roverbt.perception.human.results import (
    Face,
    FaceMesh,
    FaceMeshes,
    Faces,
    Hand,
    Hands,
    Object3D,
    Objects3D,
    PoseLandmarks,
    SegmentationMask,
    frozen_array,
)
from roverbt.perception.human.workers import (
    FaceMeshWorker,
    FaceWorker,
    HandsWorker,
    ObjectronWorker,
    PoseWorker,
    SegmentationWorker,
    hands_from_result,
)
from roverbt.perception.object_detector import ModelError
from roverbt.workers import available_workers
from tests.photos import rgb

NAMES = {"pose": keys.POSE, "hands": keys.HANDS, "face": keys.FACES, "face-mesh": keys.FACE_MESH,
         "segmentation": keys.SEGMENTATION}


def modules_snapshot() -> dict[str, tuple[int, int]]:
    """Every file under the installed mediapipe/modules with its size and mtime."""
    root = model_files.mediapipe_dir() / "modules"
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file()}


@pytest.fixture
def no_downloads(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Records (and blocks) any attempt to fetch a URL."""
    calls: list[str] = []

    def refuse(url, *args, **kwargs):
        calls.append(str(url))
        raise OSError("no downloads in the tests")

    monkeypatch.setattr(urllib.request, "urlopen", refuse)
    return calls


class RecordingSolution:
    """Stands in for a MediaPipe solution: keeps every image it is given, returns an empty result."""

    def __init__(self) -> None:
        self.images: list[np.ndarray] = []
        self.closed = 0
        self.resets = 0

    def process(self, image: np.ndarray) -> SimpleNamespace:
        self.images.append(np.array(image, copy=True))
        return SimpleNamespace(pose_landmarks=None, pose_world_landmarks=None, multi_hand_landmarks=None,
                               multi_handedness=None, multi_hand_world_landmarks=None, detections=None,
                               multi_face_landmarks=None, segmentation_mask=None, detected_objects=None)

    def reset(self) -> None:
        self.resets += 1

    def close(self) -> None:
        self.closed += 1


WORKER_CLASSES = (PoseWorker, HandsWorker, FaceWorker, FaceMeshWorker, SegmentationWorker, ObjectronWorker)


@pytest.mark.parametrize("cls", WORKER_CLASSES, ids=lambda c: c.__name__)
def test_the_worker_hands_mediapipe_the_rgb_frame_unswapped(cls) -> None:
    frame = np.zeros((48, 64, 3), np.uint8)
    frame[..., 0], frame[..., 1], frame[..., 2] = 200, 100, 30  # R, G, B all different
    frame[10:20, 5:15] = (10, 250, 120)
    solution = RecordingSolution()
    worker = cls(solution=solution)
    entries = worker.process(frame, 1.5)
    assert set(entries) == set(worker.keys) and len(worker.keys) == 1
    (seen,) = solution.images
    np.testing.assert_array_equal(seen, frame)  # same channel order: no BGR swap anywhere
    assert frame.flags.writeable  # the caller's frame is untouched
    # A strided view (a crop) arrives as the same pixels, contiguous.
    worker.process(frame[::2, ::2], 1.6)
    np.testing.assert_array_equal(solution.images[-1], frame[::2, ::2])
    assert worker.rate_hz == 15.0 and worker.input_size is None
    worker.reset()
    worker.close()
    worker.close()  # a second close does nothing
    assert solution.closed == 1 and solution.resets == 1 and worker.closed
    with pytest.raises(RuntimeError, match="closed"):
        worker.process(frame, 2.0)


def test_a_frame_that_is_not_rgb_uint8_is_refused() -> None:
    worker = PoseWorker(solution=RecordingSolution())
    for bad in (np.zeros((8, 8), np.uint8), np.zeros((8, 8, 4), np.uint8), np.zeros((8, 8, 3), np.float32)):
        with pytest.raises(ValueError, match="RGB uint8"):
            worker.process(bad, 0.0)


def test_empty_results_post_fresh_values() -> None:
    frame = np.zeros((30, 40, 3), np.uint8)
    assert PoseWorker(solution=RecordingSolution()).process(frame, 0.0) == {keys.POSE: None}
    hands = HandsWorker(solution=RecordingSolution()).process(frame, 0.0)[keys.HANDS]
    assert isinstance(hands, Hands) and hands.hands == () and hands.summary() == {"hands": []}
    seg = SegmentationWorker(solution=RecordingSolution()).process(frame, 0.0)[keys.SEGMENTATION]
    assert seg.mask.shape == (30, 40) and seg.person_fraction == 0.0


def test_pose_worker_on_a_photo_matches_mediapipe_on_the_rgb_image() -> None:
    import mediapipe as mp

    image = rgb("astronaut")
    with PoseWorker(PoseConfig(static_image_mode=True)) as worker:
        pose = worker.process(image, 3.0)[keys.POSE]
    with mp.solutions.pose.Pose(static_image_mode=True, model_complexity=1) as reference:
        expected = reference.process(image).pose_landmarks.landmark
    assert isinstance(pose, PoseLandmarks) and pose.image_size == (512, 512)
    assert pose.points_px.shape == (33, 2) and pose.points_norm.shape == (33, 3) and pose.world.shape == (33, 3)
    want = np.array([(p.x * 512, p.y * 512) for p in expected])
    assert np.abs(pose.points_px - want).max() < 0.5  # the same model on the same pixels
    assert pose.visible[0] and pose.visibility.min() >= 0.0 and pose.visibility.max() <= 1.0
    assert not pose.points_px.flags.writeable
    json.dumps(pose.summary())


def test_several_workers_live_and_close_in_one_process() -> None:
    image = rgb("grace_hopper")
    first, second = FaceWorker(), FaceWorker(FaceConfig(model_selection=1))
    a = first.process(image, 0.0)[keys.FACES]
    b = second.process(image, 0.0)[keys.FACES]
    first.close()
    third = FaceWorker()
    c = third.process(image, 0.1)[keys.FACES]
    for w in (second, third, first):
        w.close()
    assert len(a.faces) == len(b.faces) == len(c.faces) == 1
    assert np.allclose(a.faces[0].box, c.faces[0].box, atol=0.5)
    json.dumps(a.summary())


def test_hands_label_the_persons_own_hand_unless_the_frames_are_mirrored() -> None:
    point = SimpleNamespace(x=0.5, y=0.25, z=0.0, visibility=0.0)
    landmarks = SimpleNamespace(landmark=[point] * 21)
    result = SimpleNamespace(multi_hand_landmarks=[landmarks],
                             multi_handedness=[SimpleNamespace(classification=[SimpleNamespace(label="Left",
                                                                                               score=0.9)])],
                             multi_hand_world_landmarks=[landmarks])
    (hand,) = hands_from_result(result, 200, 100).hands  # a robot's camera: MediaPipe's "Left" is the right hand
    assert hand.handedness == "Right" and hand.points_px.shape == (21, 2)
    np.testing.assert_allclose(hand.points_px[0], (100.0, 25.0))
    assert hands_from_result(result, 200, 100, mirrored=True).hands[0].handedness == "Left"
    assert HandsWorker(HandsConfig(mirrored=True), solution=RecordingSolution()).config.mirrored


@pytest.mark.parametrize(("complexity", "missing"), [(0, "pose_landmark_lite.tflite"),
                                                     (2, "pose_landmark_heavy.tflite")])
def test_pose_complexity_the_wheel_lacks_is_refused_without_a_download(no_downloads, complexity: int,
                                                                       missing: str) -> None:
    if not model_files.missing("pose_landmark", [missing]):
        pytest.skip(f"{missing} is installed here")
    before = modules_snapshot()
    with pytest.raises(ModelFileError) as info:
        PoseWorker(PoseConfig(model_complexity=complexity))
    message = str(info.value)
    assert missing in message and str(model_files.module_file("pose_landmark", "")) in message
    assert "model_complexity 1" in message and "\n" not in message
    assert isinstance(info.value, ModelError)  # the CLI's one-line usage errors
    assert no_downloads == [] and modules_snapshot() == before


def test_a_model_file_that_is_there_is_accepted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = tmp_path / "modules" / "pose_landmark"
    folder.mkdir(parents=True)
    for name in ("pose_landmark_cpu.binarypb", "pose_landmark_lite.tflite"):
        (folder / name).write_bytes(b"x")
    (tmp_path / "modules" / "pose_detection").mkdir()
    (tmp_path / "modules" / "pose_detection" / "pose_detection.tflite").write_bytes(b"x")
    monkeypatch.setattr(model_files, "mediapipe_dir", lambda: tmp_path)
    model_files.require_pose(0)
    with pytest.raises(ModelFileError, match="pose_landmark_heavy.tflite"):
        model_files.require_pose(2)


def test_objectron_without_its_files_names_them_and_where_they_go(no_downloads) -> None:
    if not model_files.missing("objectron", [model_files.OBJECTRON_MODELS["Chair"]]):
        pytest.skip("the Objectron chair model is installed here")
    before = modules_snapshot()
    with pytest.raises(ModelFileError) as info:
        ObjectronWorker(ObjectronConfig(model_name="Chair"))
    message = str(info.value)
    assert "object_detection_3d_chair.tflite" in message
    assert str(model_files.module_file("objectron", "")) in message
    if model_files.missing("objectron", [model_files.OBJECTRON_DETECTOR]):
        assert model_files.OBJECTRON_DETECTOR in message
    assert no_downloads == [] and modules_snapshot() == before


def test_registry_names_keys_and_config_sections() -> None:
    workers = available_workers()
    assert {"pose", "hands", "face", "face-mesh", "segmentation", "objectron"} <= set(workers)
    config = Config()
    assert config.pose == PoseConfig() and config.pose.model_complexity == 1 and not config.pose.static_image_mode
    assert config.face_mesh.refine_landmarks and config.segmentation == SegmentationConfig()
    for name, key in NAMES.items():
        worker = workers[name].make(config)
        try:
            assert isinstance(worker, Worker) and worker.keys == (key,) and worker.rate_hz == 15.0
        finally:
            worker.close()
    with pytest.raises(ConfigError, match="model_complexity"):
        config.with_overrides({"pose": {"model_complexity": 3}})
    with pytest.raises(ConfigError, match="between 0 and 1"):
        config.with_overrides({"hands": {"min_detection_confidence": 1.5}})
    with pytest.raises(ConfigError, match="model_name"):
        config.with_overrides({"objectron": {"model_name": "Bottle"}})


def test_segmentation_mask_and_person_fraction() -> None:
    mask = np.zeros((10, 10), np.float32)
    mask[:, :4] = 0.9
    mask[:, 4] = 0.5  # not above the threshold
    seg = SegmentationMask(mask, 0.5)
    assert seg.person_fraction == pytest.approx(0.4) and seg.summary() == {"person_fraction": 0.4}


def test_drawing_marks_every_kind_of_result() -> None:
    rng = np.random.default_rng(5)

    def points(n: int) -> np.ndarray:
        return frozen_array(rng.uniform(20, 180, (n, 2)))

    hand = Hand("Left", 0.9, points(21), frozen_array(np.zeros((21, 3))), frozen_array(np.zeros((21, 3))))
    pose = PoseLandmarks((200, 200), points(33), frozen_array(np.zeros((33, 3))), frozen_array(np.ones(33)),
                         frozen_array(np.zeros((33, 3))))
    box = Object3D("Cup", points(9), frozen_array(np.zeros((9, 3))), frozen_array(np.eye(3)),
                   frozen_array(np.zeros(3)), frozen_array(np.ones(3)))
    mesh = FaceMesh(points(478), frozen_array(np.zeros((478, 3))))
    drawn = {
        "pose": drawing.draw_pose(np.zeros((200, 200, 3), np.uint8), pose),
        "hands": drawing.draw_hands(np.zeros((200, 200, 3), np.uint8), Hands((200, 200), (hand,)), ["open"]),
        "faces": drawing.draw_faces(np.zeros((200, 200, 3), np.uint8),
                                    Faces((200, 200), (Face((40.0, 40.0, 120.0, 130.0), points(6), 0.9),))),
        "mesh": drawing.draw_face_meshes(np.zeros((200, 200, 3), np.uint8), FaceMeshes((200, 200), (mesh,))),
        "objects": drawing.draw_objects(np.zeros((200, 200, 3), np.uint8), Objects3D((200, 200), (box,))),
    }
    for name, image in drawn.items():
        assert (image == drawing.RED).all(axis=2).any() or name == "mesh", name  # MediaPipe's red landmarks
        assert (image == drawing.WHITE).all(axis=2).sum() > 50, name  # and its white connections or boxes
    hidden = PoseLandmarks((200, 200), pose.points_px, pose.points_norm, frozen_array(np.zeros(33)), pose.world)
    assert not drawing.draw_pose(np.zeros((200, 200, 3), np.uint8), hidden).any()  # nothing visible, nothing drawn
    frame = np.full((50, 60, 3), 100, np.uint8)
    mask = np.zeros((50, 60), np.float32)
    mask[:, :30] = 1.0
    grey = drawing.composite(frame, SegmentationMask(mask, 0.5))
    assert (grey[:, :30] == 100).all() and (grey[:, 30:] == drawing.GREY).all()
