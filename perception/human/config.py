"""The MediaPipe workers' configuration sections: ``pose``, ``hands``, ``face``, ``face_mesh``, ``segmentation``
and ``objectron`` (``roverbt config`` prints them with their defaults).

``static_image_mode`` False (the default) tracks from frame to frame, as on a camera or a video: the detector
runs only when tracking is lost. True detects afresh in every frame (``roverbt see`` on still images).
"""

from __future__ import annotations

from dataclasses import dataclass

from roverbt.perception.human.model_files import OBJECTRON_MODELS


def _check_rate(rate_hz: float) -> None:
    if not rate_hz > 0:
        raise ValueError(f"rate_hz {rate_hz} must be greater than 0")


def _check_unit(**values: float) -> None:
    for name, value in values.items():
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{name} {value} must lie between 0 and 1")


def _check_choice(name: str, value: object, choices: tuple) -> None:
    if value not in choices:
        raise ValueError(f"{name} {value!r} must be one of {', '.join(map(str, choices))}")


@dataclass(frozen=True)
class PoseConfig:
    """MediaPipe Pose (BlazePose): 33 body landmarks of the most prominent person.

    Attributes:
        rate_hz: how often the worker runs.
        model_complexity: 0 (lite), 1 (full) or 2 (heavy). The mediapipe wheel ships only 1; 0 and 2 are
            refused unless their model file is already in ``mediapipe/modules/pose_landmark``.
        min_detection_confidence: a person is detected above this.
        min_tracking_confidence: tracking goes on above this, else the detector runs again on the next frame.
        static_image_mode: detect in every frame instead of tracking (still images).
        smooth_landmarks: filter the landmarks across frames to reduce jitter (tracking only).
    """

    rate_hz: float = 15.0
    model_complexity: int = 1
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    static_image_mode: bool = False
    smooth_landmarks: bool = True

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        _check_choice("pose model_complexity", self.model_complexity, (0, 1, 2))
        _check_unit(min_detection_confidence=self.min_detection_confidence,
                    min_tracking_confidence=self.min_tracking_confidence)


@dataclass(frozen=True)
class HandsConfig:
    """MediaPipe Hands: 21 landmarks and the handedness of each hand.

    Attributes:
        rate_hz: how often the worker runs.
        max_num_hands: at most this many hands.
        model_complexity: 0 (lite, faster) or 1 (full); both are in the wheel.
        min_detection_confidence: a palm is detected above this.
        min_tracking_confidence: tracking goes on above this, else the palm detector runs again.
        static_image_mode: detect in every frame instead of tracking (still images).
        mirrored: the frames are mirrored (a selfie view). MediaPipe labels handedness as if they were; for a
            robot's camera (not mirrored, the default) the label is swapped, so ``Right`` is the person's own
            right hand.
    """

    rate_hz: float = 15.0
    max_num_hands: int = 2
    model_complexity: int = 1
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    static_image_mode: bool = False
    mirrored: bool = False

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        _check_choice("hands model_complexity", self.model_complexity, (0, 1))
        if self.max_num_hands < 1:
            raise ValueError(f"max_num_hands {self.max_num_hands} must be at least 1")
        _check_unit(min_detection_confidence=self.min_detection_confidence,
                    min_tracking_confidence=self.min_tracking_confidence)


@dataclass(frozen=True)
class FaceConfig:
    """MediaPipe Face Detection (BlazeFace): boxes and 6 keypoints; it detects in every frame (no tracking).

    Attributes:
        rate_hz: how often the worker runs.
        model_selection: 0, the short-range model (faces within about 2 m), or 1, the full-range model (within
            about 5 m).
        min_detection_confidence: a face is reported from this score up (applied by the worker: MediaPipe
            0.10.21's graph ignores the option and keeps its built-in threshold, so a lower value finds no more).
    """

    rate_hz: float = 15.0
    model_selection: int = 0
    min_detection_confidence: float = 0.5

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        _check_choice("face model_selection", self.model_selection, (0, 1))
        _check_unit(min_detection_confidence=self.min_detection_confidence)


@dataclass(frozen=True)
class FaceMeshConfig:
    """MediaPipe Face Mesh: 468 face landmarks, 478 with the irises.

    Attributes:
        rate_hz: how often the worker runs.
        max_num_faces: at most this many faces.
        refine_landmarks: refine the eyes and lips and add the 10 iris points (478 in all).
        min_detection_confidence: a face is detected above this.
        min_tracking_confidence: tracking goes on above this, else the face detector runs again.
        static_image_mode: detect in every frame instead of tracking (still images).
    """

    rate_hz: float = 15.0
    max_num_faces: int = 1
    refine_landmarks: bool = True
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    static_image_mode: bool = False

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        if self.max_num_faces < 1:
            raise ValueError(f"max_num_faces {self.max_num_faces} must be at least 1")
        _check_unit(min_detection_confidence=self.min_detection_confidence,
                    min_tracking_confidence=self.min_tracking_confidence)


@dataclass(frozen=True)
class SegmentationConfig:
    """MediaPipe Selfie Segmentation: how likely each pixel is a person's.

    Attributes:
        rate_hz: how often the worker runs.
        model_selection: 0, the general model (256x256 input), or 1, the landscape model (144x256, faster).
        threshold: a pixel whose mask value is above this is the person's (person fraction, background
            replacement).
    """

    rate_hz: float = 15.0
    model_selection: int = 0
    threshold: float = 0.5

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        _check_choice("segmentation model_selection", self.model_selection, (0, 1))
        _check_unit(threshold=self.threshold)


@dataclass(frozen=True)
class ObjectronConfig:
    """MediaPipe Objectron: 3-D boxes of one class of object. Its model files are not in the mediapipe wheel:
    they must be put in ``mediapipe/modules/objectron`` (the worker says which are missing).

    Attributes:
        rate_hz: how often the worker runs.
        model_name: the class: ``Cup``, ``Shoe``, ``Chair`` or ``Camera``.
        max_num_objects: at most this many objects.
        min_detection_confidence: an object is detected above this.
        min_tracking_confidence: the box landmarks are tracked above this (MediaPipe's default, 0.99).
        static_image_mode: detect in every frame instead of tracking (still images).
    """

    rate_hz: float = 15.0
    model_name: str = "Cup"
    max_num_objects: int = 5
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.99
    static_image_mode: bool = False

    def __post_init__(self) -> None:
        _check_rate(self.rate_hz)
        _check_choice("objectron model_name", self.model_name, tuple(OBJECTRON_MODELS))
        if self.max_num_objects < 1:
            raise ValueError(f"max_num_objects {self.max_num_objects} must be at least 1")
        _check_unit(min_detection_confidence=self.min_detection_confidence,
                    min_tracking_confidence=self.min_tracking_confidence)
