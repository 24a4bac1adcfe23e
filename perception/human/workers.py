"""The MediaPipe workers: ``pose``, ``hands``, ``face``, ``face-mesh``, ``segmentation`` and ``objectron``.

Each wraps one MediaPipe ``solutions`` object, fills one key at its own rate and never touches the
blackboard. Frames are RGB uint8, as everywhere in roverbt, and MediaPipe wants RGB: the frame goes in as it
is, never colour-swapped. Before a solution is built, every model file it needs is checked in the installed
package (:mod:`roverbt.perception.human.model_files`), so nothing is downloaded; a missing one raises
:class:`~roverbt.perception.human.model_files.ModelFileError` in one line. MediaPipe is imported only when a
worker is built. Each worker owns its own solution (several may live in one process); ``close()`` releases it
and may be called more than once.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

from roverbt.common import keys
from roverbt.common.workers import WorkerSpec
from roverbt.perception.human import model_files
from roverbt.perception.human.config import (
    FaceConfig,
    FaceMeshConfig,
    HandsConfig,
    ObjectronConfig,
    PoseConfig,
    SegmentationConfig,
)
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

_SWAPPED = {"Left": "Right", "Right": "Left"}


def rgb_input(frame: np.ndarray) -> np.ndarray:
    """The frame as MediaPipe takes it: the same RGB pixels, C-contiguous, as a read-only view (MediaPipe then
    reads it without a copy; the caller's array is not changed).

    Raises:
        ValueError: not an (H, W, 3) uint8 image.
    """
    if not isinstance(frame, np.ndarray) or frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        shape = getattr(frame, "shape", None)
        raise ValueError(f"a MediaPipe worker takes an RGB uint8 frame of shape (H, W, 3), not {shape}")
    view = np.ascontiguousarray(frame).view()
    view.flags.writeable = False
    return view


def _landmarks(landmark_list: Any, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points_px (N, 2), points_norm (N, 3), visibility (N,)) of a NormalizedLandmarkList."""
    raw = np.array([(p.x, p.y, p.z, p.visibility) for p in landmark_list.landmark], np.float32).reshape(-1, 4)
    px = raw[:, :2] * np.array([width, height], np.float32)
    return frozen_array(px), frozen_array(raw[:, :3]), frozen_array(raw[:, 3])


def _world(landmark_list: Any, n: int) -> np.ndarray:
    if landmark_list is None:
        return frozen_array(np.full((n, 3), np.nan))
    return frozen_array([(p.x, p.y, p.z) for p in landmark_list.landmark], shape=(-1, 3))


def pose_from_result(result: Any, width: int, height: int) -> PoseLandmarks | None:
    """MediaPipe Pose's result as a :class:`PoseLandmarks`; None when no person is found."""
    if result.pose_landmarks is None:
        return None
    px, norm, visibility = _landmarks(result.pose_landmarks, width, height)
    return PoseLandmarks((width, height), px, norm, visibility, _world(result.pose_world_landmarks, len(px)))


def hands_from_result(result: Any, width: int, height: int, mirrored: bool = False) -> Hands:
    """MediaPipe Hands' result as :class:`Hands`; handedness swapped unless the frames are ``mirrored``."""
    out = []
    worlds = result.multi_hand_world_landmarks or [None] * len(result.multi_hand_landmarks or ())
    for landmarks, handedness, world in zip(result.multi_hand_landmarks or (), result.multi_handedness or (),
                                            worlds, strict=True):
        best = handedness.classification[0]
        label = best.label if mirrored else _SWAPPED.get(best.label, best.label)
        px, norm, _ = _landmarks(landmarks, width, height)
        out.append(Hand(label, float(best.score), px, norm, _world(world, len(px))))
    return Hands((width, height), tuple(out))


def faces_from_result(result: Any, width: int, height: int, min_score: float = 0.0) -> Faces:
    """MediaPipe Face Detection's result as :class:`Faces`, best first, those scoring under ``min_score`` left
    out; boxes clipped to the frame."""
    out = []
    for d in result.detections or ():
        if float(d.score[0]) < min_score:
            continue
        box = d.location_data.relative_bounding_box
        x1, y1 = max(0.0, box.xmin * width), max(0.0, box.ymin * height)
        x2, y2 = min(float(width), (box.xmin + box.width) * width), min(float(height), (box.ymin + box.height) * height)
        keypoints = frozen_array([(k.x * width, k.y * height) for k in d.location_data.relative_keypoints],
                                 shape=(-1, 2))
        out.append(Face((float(x1), float(y1), float(x2), float(y2)), keypoints, float(d.score[0])))
    out.sort(key=lambda f: -f.score)
    return Faces((width, height), tuple(out))


def face_meshes_from_result(result: Any, width: int, height: int) -> FaceMeshes:
    """MediaPipe Face Mesh's result as :class:`FaceMeshes`."""
    faces = []
    for landmarks in result.multi_face_landmarks or ():
        px, norm, _ = _landmarks(landmarks, width, height)
        faces.append(FaceMesh(px, norm))
    return FaceMeshes((width, height), tuple(faces))


def objects_from_result(result: Any, width: int, height: int, label: str) -> Objects3D:
    """MediaPipe Objectron's result as :class:`Objects3D`."""
    out = []
    for o in result.detected_objects or ():
        px, _, _ = _landmarks(o.landmarks_2d, width, height)
        points_3d = frozen_array([(p.x, p.y, p.z) for p in o.landmarks_3d.landmark], shape=(-1, 3))
        out.append(Object3D(label, px, points_3d, frozen_array(o.rotation, shape=(3, 3)),
                            frozen_array(o.translation, shape=(3,)), frozen_array(o.scale, shape=(3,))))
    return Objects3D((width, height), tuple(out))


class MediaPipeWorker:
    """One MediaPipe solution behind the worker contract: ``process(frame, stamp)`` -> ``{key: value}``.

    Args:
        key: the key it fills (on every run: an empty result is posted too, so "nobody there" is fresh).
        rate_hz: how often it runs.
        solution: the MediaPipe solution object (``process(rgb)``, ``close()``, optionally ``reset()``).
    """

    input_size = None  # the full frame: MediaPipe scales it itself, and pixels stay the camera's

    def __init__(self, key: keys.Key, rate_hz: float, solution: Any) -> None:
        self.keys = (key,)
        self.rate_hz = rate_hz
        self._solution = solution
        self._lock = threading.Lock()  # process (a worker thread) and close (the main thread) never overlap

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[keys.Key, Any]:
        rgb = rgb_input(frame)
        with self._lock:
            if self._solution is None:
                raise RuntimeError(f"{type(self).__name__} is closed")
            result = self._solution.process(rgb)
        return {self.keys[0]: self._convert(result, rgb.shape[1], rgb.shape[0])}

    def _convert(self, result: Any, width: int, height: int) -> Any:
        raise NotImplementedError

    def reset(self) -> None:
        """Forgets what was tracked (before the frames of another video)."""
        with self._lock:
            if self._solution is not None and hasattr(self._solution, "reset"):
                self._solution.reset()

    def close(self) -> None:
        """Releases the MediaPipe graph; later calls do nothing."""
        with self._lock:
            solution, self._solution = self._solution, None
        if solution is not None:
            solution.close()

    @property
    def closed(self) -> bool:
        return self._solution is None

    def __enter__(self) -> MediaPipeWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _solutions() -> Any:
    import mediapipe as mp

    return mp.solutions


class PoseWorker(MediaPipeWorker):
    """``/perception/pose``: the most prominent person's 33 landmarks (:class:`PoseLandmarks`), or None.

    Raises:
        ModelFileError: the pose landmark model of ``model_complexity`` is not installed (0 and 2 are not in the
            wheel); nothing is downloaded.
    """

    def __init__(self, config: PoseConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or PoseConfig()
        if solution is None:
            model_files.require_pose(config.model_complexity)
            solution = _solutions().pose.Pose(
                static_image_mode=config.static_image_mode, model_complexity=config.model_complexity,
                smooth_landmarks=config.smooth_landmarks, enable_segmentation=False,
                min_detection_confidence=config.min_detection_confidence,
                min_tracking_confidence=config.min_tracking_confidence)
        super().__init__(keys.POSE, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> PoseLandmarks | None:
        return pose_from_result(result, width, height)


class HandsWorker(MediaPipeWorker):
    """``/perception/hands``: up to ``max_num_hands`` hands, 21 landmarks each, with handedness (:class:`Hands`)."""

    def __init__(self, config: HandsConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or HandsConfig()
        if solution is None:
            model_files.require_hands(config.model_complexity)
            solution = _solutions().hands.Hands(
                static_image_mode=config.static_image_mode, max_num_hands=config.max_num_hands,
                model_complexity=config.model_complexity, min_detection_confidence=config.min_detection_confidence,
                min_tracking_confidence=config.min_tracking_confidence)
        super().__init__(keys.HANDS, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> Hands:
        return hands_from_result(result, width, height, self.config.mirrored)


class FaceWorker(MediaPipeWorker):
    """``/perception/faces``: face boxes with 6 keypoints, best first (:class:`Faces`)."""

    def __init__(self, config: FaceConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or FaceConfig()
        if solution is None:
            model_files.require_face_detection(config.model_selection)
            solution = _solutions().face_detection.FaceDetection(
                min_detection_confidence=config.min_detection_confidence, model_selection=config.model_selection)
        super().__init__(keys.FACES, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> Faces:
        # MediaPipe 0.10.21's face-detection graph ignores its min_detection_confidence option (measured: the same
        # faces at 0 and at 1, never one under its built-in threshold): the worker applies it.
        return faces_from_result(result, width, height, self.config.min_detection_confidence)


class FaceMeshWorker(MediaPipeWorker):
    """``/perception/face_mesh``: 478 points per face with the irises (468 without refinement) (:class:`FaceMeshes`)."""

    def __init__(self, config: FaceMeshConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or FaceMeshConfig()
        if solution is None:
            model_files.require_face_mesh(config.refine_landmarks)
            solution = _solutions().face_mesh.FaceMesh(
                static_image_mode=config.static_image_mode, max_num_faces=config.max_num_faces,
                refine_landmarks=config.refine_landmarks, min_detection_confidence=config.min_detection_confidence,
                min_tracking_confidence=config.min_tracking_confidence)
        super().__init__(keys.FACE_MESH, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> FaceMeshes:
        return face_meshes_from_result(result, width, height)


class SegmentationWorker(MediaPipeWorker):
    """``/perception/segmentation``: the person mask of the whole frame (:class:`SegmentationMask`)."""

    def __init__(self, config: SegmentationConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or SegmentationConfig()
        if solution is None:
            model_files.require_selfie_segmentation(config.model_selection)
            solution = _solutions().selfie_segmentation.SelfieSegmentation(model_selection=config.model_selection)
        super().__init__(keys.SEGMENTATION, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> SegmentationMask:
        mask = result.segmentation_mask
        mask = np.zeros((height, width), np.float32) if mask is None else np.array(mask, np.float32)
        mask.setflags(write=False)
        return SegmentationMask(mask, self.config.threshold)


class ObjectronWorker(MediaPipeWorker):
    """``/perception/objects_3d``: 3-D boxes of one class (:class:`Objects3D`).

    Raises:
        ModelFileError: the Objectron model files are not installed (the wheel has none); the message names the
            missing files and the folder they go in.
    """

    def __init__(self, config: ObjectronConfig | None = None, *, solution: Any = None) -> None:
        self.config = config = config or ObjectronConfig()
        if solution is None:
            model_files.require_objectron(config.model_name)
            solution = _solutions().objectron.Objectron(
                static_image_mode=config.static_image_mode, max_num_objects=config.max_num_objects,
                min_detection_confidence=config.min_detection_confidence,
                min_tracking_confidence=config.min_tracking_confidence, model_name=config.model_name)
        super().__init__(keys.OBJECTS_3D, config.rate_hz, solution)

    def _convert(self, result: Any, width: int, height: int) -> Objects3D:
        return objects_from_result(result, width, height, self.config.model_name)


def _pose(config: Any) -> PoseWorker:
    return PoseWorker(config.pose)


def _hands(config: Any) -> HandsWorker:
    return HandsWorker(config.hands)


def _face(config: Any) -> FaceWorker:
    return FaceWorker(config.face)


def _face_mesh(config: Any) -> FaceMeshWorker:
    return FaceMeshWorker(config.face_mesh)


def _segmentation(config: Any) -> SegmentationWorker:
    return SegmentationWorker(config.segmentation)


def _objectron(config: Any) -> ObjectronWorker:
    return ObjectronWorker(config.objectron)


POSE = WorkerSpec("pose", "33 body landmarks of the most prominent person (MediaPipe Pose)", _pose,
                  {"pose": PoseConfig})
HANDS = WorkerSpec("hands", "up to two hands: 21 landmarks and handedness each (MediaPipe Hands)", _hands,
                   {"hands": HandsConfig})
FACE = WorkerSpec("face", "face boxes with 6 keypoints (MediaPipe Face Detection)", _face, {"face": FaceConfig})
FACE_MESH = WorkerSpec("face-mesh", "478 face landmarks with the irises (MediaPipe Face Mesh)", _face_mesh,
                       {"face_mesh": FaceMeshConfig})
SEGMENTATION = WorkerSpec("segmentation", "the person's mask (MediaPipe Selfie Segmentation)", _segmentation,
                          {"segmentation": SegmentationConfig})
OBJECTRON = WorkerSpec("objectron", "3-D boxes of cups, shoes, chairs or cameras (MediaPipe Objectron; its model "
                       "files must be installed)", _objectron, {"objectron": ObjectronConfig})
