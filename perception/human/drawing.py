"""Annotated views of the MediaPipe workers' results, drawn the way MediaPipe's ``drawing_utils`` draws them
(white connections, red landmarks with a white rim, landmarks under 0.5 visibility and their connections left
out), with OpenCV on a BGR image; and the segmented person over a replaced or blurred background.

The connection lists are MediaPipe's own, imported when first drawn.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from roverbt.perception.human.results import (
    FaceMeshes,
    Faces,
    Hands,
    Objects3D,
    PoseLandmarks,
    SegmentationMask,
)

WHITE = (224, 224, 224)  # MediaPipe's WHITE_COLOR (BGR)
RED = (0, 0, 255)
GREY = (192, 192, 192)  # the face-mesh tessellation, and the vendor's plain background
IRIS = (48, 255, 48)
BLUR_KERNEL = (55, 55)  # the vendor lesson's background blur


def _pixel(point: np.ndarray, width: int, height: int) -> tuple[int, int] | None:
    x, y = float(point[0]), float(point[1])
    if not (0.0 <= x <= width and 0.0 <= y <= height) or not (np.isfinite(x) and np.isfinite(y)):
        return None  # MediaPipe does not draw a landmark outside the image
    return min(int(x), width - 1), min(int(y), height - 1)


def draw_landmarks(bgr: np.ndarray, points_px: np.ndarray, connections: Iterable[tuple[int, int]] = (),
                   shown: np.ndarray | None = None, landmark_colour: tuple[int, int, int] | None = RED,
                   connection_colour: tuple[int, int, int] = WHITE, thickness: int = 2, radius: int = 2) -> None:
    """Draws connections then landmarks in place, as ``mediapipe.solutions.drawing_utils.draw_landmarks`` does.

    Args:
        bgr: the image to draw on (BGR, changed in place).
        points_px: (N, 2) pixel coordinates.
        connections: index pairs to join; a connection is drawn only when both ends are shown.
        shown: (N,) bool, the landmarks to draw (say, visibility >= 0.5); None draws all.
        landmark_colour: the dots' colour; None draws no dots.
        connection_colour, thickness, radius: as MediaPipe's DrawingSpec.
    """
    height, width = bgr.shape[:2]
    at = {}
    for i, p in enumerate(points_px):
        if shown is None or shown[i]:
            xy = _pixel(p, width, height)
            if xy is not None:
                at[i] = xy
    for a, b in connections:
        if a in at and b in at:
            cv2.line(bgr, at[a], at[b], connection_colour, thickness)
    if landmark_colour is None:
        return
    for xy in at.values():
        cv2.circle(bgr, xy, max(radius + 1, int(radius * 1.2)), WHITE, thickness)  # MediaPipe's white rim
        cv2.circle(bgr, xy, radius, landmark_colour, thickness)


def _label(bgr: np.ndarray, text: str, at: Sequence[float], colour: tuple[int, int, int] = WHITE) -> None:
    x, y = int(at[0]), max(14, int(at[1]))
    cv2.putText(bgr, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(bgr, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)


def draw_pose(bgr: np.ndarray, pose: PoseLandmarks | None) -> np.ndarray:
    """The body's landmarks and MediaPipe's POSE_CONNECTIONS; returns ``bgr`` (drawn in place)."""
    if pose is not None:
        from mediapipe.python.solutions.pose_connections import POSE_CONNECTIONS

        draw_landmarks(bgr, pose.points_px, POSE_CONNECTIONS, pose.visible)
    return bgr


def draw_hands(bgr: np.ndarray, hands: Hands, labels: Sequence[str] | None = None) -> np.ndarray:
    """Each hand's landmarks and HAND_CONNECTIONS, labelled with its handedness and ``labels`` (gestures)."""
    from mediapipe.python.solutions.hands_connections import HAND_CONNECTIONS

    for i, hand in enumerate(hands.hands):
        draw_landmarks(bgr, hand.points_px, HAND_CONNECTIONS)
        text = hand.handedness + (f" {labels[i]}" if labels is not None and i < len(labels) else "")
        x1, y1 = hand.points_px.min(axis=0)
        _label(bgr, text, (x1, y1 - 6))
    return bgr


def draw_faces(bgr: np.ndarray, faces: Faces) -> np.ndarray:
    """Each face's box and its 6 keypoints, as MediaPipe's ``draw_detection``, with its score."""
    for face in faces.faces:
        x1, y1, x2, y2 = (int(round(v)) for v in face.box)
        cv2.rectangle(bgr, (x1, y1), (x2, y2), WHITE, 2)
        draw_landmarks(bgr, face.keypoints_px, landmark_colour=RED)
        _label(bgr, f"{face.score:.2f}", (x1, y1 - 6))
    return bgr


def draw_face_meshes(bgr: np.ndarray, meshes: FaceMeshes) -> np.ndarray:
    """The tessellation (grey), the contours (white) and the irises (green), as MediaPipe's face-mesh sample."""
    from mediapipe.python.solutions.face_mesh_connections import (
        FACEMESH_CONTOURS,
        FACEMESH_IRISES,
        FACEMESH_TESSELATION,
    )

    for mesh in meshes.faces:
        draw_landmarks(bgr, mesh.points_px, FACEMESH_TESSELATION, landmark_colour=None, connection_colour=GREY,
                       thickness=1)
        draw_landmarks(bgr, mesh.points_px, FACEMESH_CONTOURS, landmark_colour=None, thickness=1)
        if len(mesh.points_px) >= 478:
            draw_landmarks(bgr, mesh.points_px, FACEMESH_IRISES, landmark_colour=None, connection_colour=IRIS,
                           thickness=1)
    return bgr


def draw_objects(bgr: np.ndarray, objects: Objects3D) -> np.ndarray:
    """Each object's 3-D box (MediaPipe's BOX_CONNECTIONS between the projected corners) and its label."""
    from mediapipe.python.solutions.objectron import BOX_CONNECTIONS

    for obj in objects.objects:
        draw_landmarks(bgr, obj.points_px, BOX_CONNECTIONS)
        _label(bgr, obj.label, obj.points_px[0])
    return bgr


def composite(rgb: np.ndarray, segmentation: SegmentationMask, background: np.ndarray | None = None,
              blur: bool = False) -> np.ndarray:
    """The person over another background, as the vendor's segmentation lesson does it (a hard mask).

    Args:
        rgb: the frame (RGB).
        segmentation: its mask; pixels above the mask's threshold are the person's.
        background: an RGB image, resized to the frame; None with ``blur`` False gives a plain grey one.
        blur: the frame itself, Gaussian-blurred (55 x 55), is the background.

    Returns:
        A new RGB image.
    """
    height, width = rgb.shape[:2]
    if blur:
        back = cv2.GaussianBlur(rgb, BLUR_KERNEL, 0)
    elif background is not None:
        back = background if background.shape[:2] == (height, width) else cv2.resize(
            background, (width, height), interpolation=cv2.INTER_AREA)
    else:
        back = np.empty_like(rgb)
        back[:] = GREY
    person = segmentation.person
    if person.shape != (height, width):
        person = cv2.resize(person.astype(np.uint8), (width, height), interpolation=cv2.INTER_NEAREST) > 0
    return np.where(person[:, :, None], rgb, back)
