"""What perception found, drawn on a copy of the camera frame: the lane's band centres and its fitted line, the road
objects' boxes with their class names, and the people's landmarks (pose, hands, faces) where they are present.

A pure function of the frame and the blackboard's values; the dashboard's server thread calls it, never the tick.
The people's drawings are :mod:`roverbt.perception.human.drawing`'s own (MediaPipe's style).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np

from roverbt.common import keys
from roverbt.common.camera_model import CameraModel

# The blackboard keys the overlay draws (any others in the mapping it is given are left alone).
OVERLAY_KEYS: tuple[str, ...] = (keys.LANE.path, keys.OBJECTS.path, keys.POSE.path, keys.HANDS.path,
                                 keys.FACES.path)

LANE_POINT = (255, 0, 255)  # BGR magenta: the band centres the lane detector chose
LANE_CANDIDATE = (200, 200, 200)  # every blob a band saw (two where a branch's line leaves)
LANE_LINE = (0, 255, 255)  # BGR yellow: the line fitted on the ground, projected back
CLASS_COLOURS = {"go": (255, 160, 0), "right": (255, 80, 200), "park": (200, 60, 0), "red": (0, 0, 255),
                 "green": (0, 200, 0), "crosswalk": (0, 220, 255)}  # BGR, as `roverbt detect --save` draws them
OTHER_CLASS = (255, 255, 255)
_LINE_BEYOND_M = (0.05, 0.25)  # the fitted line is drawn this far behind the nearest point and beyond the farthest


def _value(item: Any) -> Any:
    """The value of a blackboard entry (a ``Stamped``) or the value itself."""
    return getattr(item, "value", item)


def _xy(point: Any) -> tuple[int, int]:
    return int(round(float(point[0]))), int(round(float(point[1])))


def _clip(uv: np.ndarray, width: int, height: int) -> np.ndarray:
    """Finite pixel rows only, held within a margin of the frame (cv2 takes int32 points)."""
    uv = uv[np.isfinite(uv).all(axis=1)]
    return np.clip(uv, [-4 * width, -4 * height], [5 * width, 5 * height]).round().astype(np.int32)


def draw_lane(bgr: np.ndarray, lane: Any, camera: CameraModel | None) -> None:
    """The lane estimate's band centres (full-frame pixels), every blob's ground point and the fitted line (both
    projected with ``camera``, scaled to the frame), in place."""
    height, width = bgr.shape[:2]
    detection = getattr(lane, "detection", None)
    for centre in getattr(detection, "centers", ()) or ():
        if centre is not None:
            cv2.circle(bgr, _xy(centre), 5, LANE_POINT, -1, cv2.LINE_AA)
    if camera is None:
        return
    scale = np.array([width / camera.width, height / camera.height])
    blobs = [p for band in getattr(lane, "candidates_m", ()) for p in band]
    if blobs:
        for u, v in _clip(camera.ground_to_pixels(np.array(blobs)) * scale, width, height):
            cv2.circle(bgr, (int(u), int(v)), 4, LANE_CANDIDATE, 1, cv2.LINE_AA)
    if lane.line_y_m is None or lane.heading_rad is None:
        return
    near = min((p[0] for p in lane.points_m), default=0.3) - _LINE_BEYOND_M[0]
    far = max((p[0] for p in lane.points_m), default=0.6) + _LINE_BEYOND_M[1]
    x = np.linspace(max(near, camera.mount_x_m + 0.05), far, 12)
    ground = np.column_stack([x, lane.line_y_m + np.tan(lane.heading_rad) * x])
    line = _clip(camera.ground_to_pixels(ground) * scale, width, height)
    if len(line) >= 2:
        cv2.polylines(bgr, [line], False, LANE_LINE, 2, cv2.LINE_AA)


def draw_detections(bgr: np.ndarray, detections: Any) -> None:
    """Each detection's box with its class name, score and ground distance when known, in place."""
    for d in detections or ():
        x1, y1, x2, y2 = (int(round(float(v))) for v in d.box)
        colour = CLASS_COLOURS.get(d.name, OTHER_CLASS)
        cv2.rectangle(bgr, (x1, y1), (x2, y2), colour, 2)
        distance = getattr(d, "distance_m", None)
        text = f"{d.name} {d.score:.2f}" + (f" {distance:.2f}m" if distance is not None else "")
        at = (x1, max(12, y1 - 4))
        cv2.putText(bgr, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(bgr, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)


def draw_overlay(frame: np.ndarray, values: Mapping[str, Any], camera: CameraModel | None = None) -> np.ndarray:
    """A BGR copy of the RGB ``frame`` with what the blackboard's perception values say is in it.

    Args:
        frame: the camera frame (H, W, 3) RGB uint8; never changed.
        values: blackboard entries by key path (``Stamped`` or bare values); the keys in :data:`OVERLAY_KEYS` are
            drawn, a missing or None one is skipped.
        camera: the camera model the lane worker projects with, to draw the fitted line and the blobs (None: the
            band centres only).

    Returns:
        A new BGR uint8 image of the frame's size, ready for ``cv2.imencode``.
    """
    bgr = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
    lane = _value(values.get(keys.LANE.path))
    if lane is not None:
        draw_lane(bgr, lane, camera)
    objects = _value(values.get(keys.OBJECTS.path))
    if objects:
        draw_detections(bgr, objects)
    pose, hands, faces = (_value(values.get(k)) for k in (keys.POSE.path, keys.HANDS.path, keys.FACES.path))
    if pose is not None or getattr(hands, "hands", None) or getattr(faces, "faces", None):
        from roverbt.perception.human import drawing  # MediaPipe's connection lists: only where people are seen

        if pose is not None:
            drawing.draw_pose(bgr, pose)
        if getattr(hands, "hands", None):
            drawing.draw_hands(bgr, hands)
        if getattr(faces, "faces", None):
            drawing.draw_faces(bgr, faces)
    return bgr
