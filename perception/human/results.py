"""What the MediaPipe workers post: small frozen value types, coordinates in the pixels of the frame processed.

Every array is read-only. ``summary()`` is the short JSON-ready form the live view and the recorder show.
Normalised coordinates are MediaPipe's: x and y as fractions of the image's width and height, z a relative
depth on the scale of x. World coordinates are metres with the origin between the hips (pose) or at the
hand's approximate geometric centre (hands).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

VISIBLE = 0.5  # a landmark at least this visible counts as seen (MediaPipe's drawing threshold)


def frozen_array(values, dtype=np.float32, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """A read-only float array (a copy), reshaped to ``shape`` when given (an empty input becomes that shape)."""
    arr = np.array(values, dtype=dtype)
    if shape is not None:
        arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


def _xy(point: np.ndarray) -> list[float]:
    return [round(float(point[0]), 1), round(float(point[1]), 1)]


def _box(points_px: np.ndarray) -> list[float]:
    if len(points_px) == 0:
        return []
    (x1, y1), (x2, y2) = points_px.min(axis=0), points_px.max(axis=0)
    return [round(float(v), 1) for v in (x1, y1, x2, y2)]


@dataclass(frozen=True, eq=False)
class PoseLandmarks:
    """The most prominent person's 33 body landmarks (MediaPipe Pose's order: 0 nose ... 32 right foot index).

    Attributes:
        image_size: (width, height) of the frame.
        points_px: (33, 2) x, y in pixels.
        points_norm: (33, 3) normalised x, y, z.
        visibility: (33,) likelihood 0..1 that each landmark is visible (not occluded, inside the frame).
        world: (33, 3) metres, origin at the centre between the hips.
    """

    image_size: tuple[int, int]
    points_px: np.ndarray
    points_norm: np.ndarray
    visibility: np.ndarray
    world: np.ndarray

    @property
    def visible(self) -> np.ndarray:
        """(33,) bool: the landmarks at least 0.5 visible."""
        return self.visibility >= VISIBLE

    def summary(self) -> dict[str, object]:
        seen = self.points_px[self.visible]
        return {"visible": int(self.visible.sum()), "nose_px": _xy(self.points_px[0]), "box_px": _box(seen)}


@dataclass(frozen=True, eq=False)
class Hand:
    """One hand's 21 landmarks (0 wrist, 4 thumb tip, 8 index tip, 12 middle tip, 16 ring tip, 20 pinky tip).

    Attributes:
        handedness: ``"Left"`` or ``"Right"``: the person's own hand (see ``hands.mirrored``).
        score: confidence of the handedness, 0..1.
        points_px: (21, 2) x, y in pixels.
        points_norm: (21, 3) normalised x, y, z.
        world: (21, 3) metres, origin at the hand's approximate centre.
    """

    handedness: str
    score: float
    points_px: np.ndarray
    points_norm: np.ndarray
    world: np.ndarray


@dataclass(frozen=True, eq=False)
class Hands:
    """The hands in one frame (empty when none), as MediaPipe Hands returns them."""

    image_size: tuple[int, int]
    hands: tuple[Hand, ...]

    def summary(self) -> dict[str, object]:
        return {"hands": [{"handedness": h.handedness, "score": round(h.score, 3), "wrist_px": _xy(h.points_px[0])}
                          for h in self.hands]}


@dataclass(frozen=True, eq=False)
class Face:
    """One face from MediaPipe Face Detection (BlazeFace).

    Attributes:
        box: (x1, y1, x2, y2) in pixels, clipped to the frame.
        keypoints_px: (6, 2): right eye, left eye, nose tip, mouth centre, right ear tragion, left ear tragion
            (the person's right and left).
        score: detection confidence, 0..1.
    """

    box: tuple[float, float, float, float]
    keypoints_px: np.ndarray
    score: float


@dataclass(frozen=True, eq=False)
class Faces:
    """The faces in one frame, best first (empty when none)."""

    image_size: tuple[int, int]
    faces: tuple[Face, ...]

    def summary(self) -> dict[str, object]:
        return {"faces": [{"box": [round(v, 1) for v in f.box], "score": round(f.score, 3)} for f in self.faces]}


@dataclass(frozen=True, eq=False)
class FaceMesh:
    """One face's mesh: 468 points, plus 10 iris points (468-472 and 473-477) with refined landmarks.

    Attributes:
        points_px: (N, 2) x, y in pixels; N is 478 with ``face_mesh.refine_landmarks``, else 468.
        points_norm: (N, 3) normalised x, y, z.
    """

    points_px: np.ndarray
    points_norm: np.ndarray

    @property
    def iris_centres_px(self) -> np.ndarray | None:
        """(2, 2): the centres of the irises (points 468 and 473), None without refined landmarks."""
        return None if len(self.points_px) < 478 else self.points_px[[468, 473]]


@dataclass(frozen=True, eq=False)
class FaceMeshes:
    """The face meshes in one frame (empty when none)."""

    image_size: tuple[int, int]
    faces: tuple[FaceMesh, ...]

    def summary(self) -> dict[str, object]:
        return {"faces": [{"points": len(f.points_px), "box_px": _box(f.points_px)} for f in self.faces]}


@dataclass(frozen=True, eq=False)
class SegmentationMask:
    """MediaPipe Selfie Segmentation's mask for one frame.

    Attributes:
        mask: (height, width) float32, 0..1: how likely each pixel belongs to a person.
        threshold: a pixel above this is the person's (``segmentation.threshold``).
    """

    mask: np.ndarray
    threshold: float

    @property
    def person(self) -> np.ndarray:
        """(height, width) bool: the person's pixels."""
        return self.mask > self.threshold

    @property
    def person_fraction(self) -> float:
        """The share of the frame that is the person's, 0..1."""
        return float(self.person.mean()) if self.mask.size else 0.0

    def summary(self) -> dict[str, object]:
        return {"person_fraction": round(self.person_fraction, 4)}


@dataclass(frozen=True, eq=False)
class Object3D:
    """One object from MediaPipe Objectron: its 3-D bounding box.

    Attributes:
        label: the model's class (``Cup``, ``Shoe``, ``Chair`` or ``Camera``).
        points_px: (9, 2) the box's centre then its 8 corners, projected, in pixels.
        points_3d: (9, 3) the same in the camera frame (Objectron's units: the box's scale is relative).
        rotation: (3, 3) the box's rotation in the camera frame.
        translation: (3,) the box centre in the camera frame.
        scale: (3,) the box's relative size along its axes.
    """

    label: str
    points_px: np.ndarray
    points_3d: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    scale: np.ndarray


@dataclass(frozen=True, eq=False)
class Objects3D:
    """The objects Objectron found in one frame (empty when none)."""

    image_size: tuple[int, int]
    objects: tuple[Object3D, ...]

    def summary(self) -> dict[str, object]:
        return {"objects": [{"label": o.label, "centre_px": _xy(o.points_px[0]),
                             "translation": [round(float(v), 3) for v in o.translation]} for o in self.objects]}
