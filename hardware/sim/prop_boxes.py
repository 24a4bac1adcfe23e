"""Ground-truth image boxes of the world's props as seen from a pose: the labels of rendered frames.

Upright props (signs, the traffic light) are boxed by their face, the part a detector sees (for a
round sign, its disc's projected rim: a square face's corners splay under the camera's pitch); the
traffic light's class is its lit lamp. A crosswalk is boxed by the part of its stripes in view.
Each box comes with the share of the prop that lies inside the frame, so callers can drop props
that are mostly hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roverbt.common.course import CourseMap
from roverbt.common.road_classes import CROSSWALK
from roverbt.hardware.sim.renderer import Billboard, Renderer, world_to_car
from roverbt.hardware.sim.sprites import DISC_FILL, DISC_SIGNS

_GRID = 16  # samples per side of a crosswalk's ground rectangle


@dataclass(frozen=True)
class PropBox:
    """One prop in one frame.

    Attributes:
        name: class name (one of ``ROAD_CLASSES``).
        box: (x1, y1, x2, y2) in pixels, clipped to the frame.
        visible: share of the prop inside the frame (0..1).
        distance_m: forward distance from the car's centre to the prop's foot (nearest edge for a crosswalk).
    """

    name: str
    box: tuple[float, float, float, float]
    visible: float
    distance_m: float

    @property
    def size(self) -> tuple[float, float]:
        return self.box[2] - self.box[0], self.box[3] - self.box[1]


def _clip(px: np.ndarray, w: int, h: int) -> tuple[tuple[float, float, float, float], float]:
    """Clipped bounding box of pixel points and the share of the unclipped box's area inside the frame."""
    x1, y1 = px.min(axis=0)
    x2, y2 = px.max(axis=0)
    full = max(1e-9, (x2 - x1) * (y2 - y1))
    cx1, cy1, cx2, cy2 = max(0.0, x1), max(0.0, y1), min(float(w), x2), min(float(h), y2)
    inside = max(0.0, cx2 - cx1) * max(0.0, cy2 - cy1)
    return (float(cx1), float(cy1), float(cx2), float(cy2)), float(inside / full)


def disc_outline(face: Billboard, points: int = 32) -> np.ndarray:
    """World points (points, 3) on the rim of a round sign's plate (the disc inscribed in its face)."""
    rx, ry = -np.sin(face.yaw), np.cos(face.yaw)
    r = face.width / 2 * DISC_FILL
    t = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
    centre_z = face.bottom + face.height / 2
    return np.column_stack([face.x + rx * r * np.cos(t), face.y + ry * r * np.cos(t), centre_z + r * np.sin(t)])


def upright_boxes(renderer: Renderer, pose: tuple[float, float, float], light_state: str) -> list[PropBox]:
    """Boxes of the signs and traffic lights whose face is in front of the camera."""
    cam = renderer.camera
    to_car = world_to_car(pose)
    out = []
    for prop in renderer.world.props:
        face = renderer.prop_face(prop)
        if face is None:
            continue
        outline = face.corners() if prop.get("kind") not in DISC_SIGNS else disc_outline(face)
        px, depth = renderer.project(outline, pose)
        if depth.min() < 0.05:
            continue
        box, visible = _clip(px, cam.width, cam.height)
        if visible <= 0:
            continue
        forward = float(to_car[0] @ np.array([face.x, face.y, 1.0]))
        name = prop["kind"] if prop["type"] == "sign" else light_state
        out.append(PropBox(name, box, visible, forward))
    return out


def _crosswalk_samples(world: CourseMap) -> list[np.ndarray]:
    """World points (N, 2) sampled over each crosswalk's striped area (computed once per world)."""
    key = id(world)
    if key not in _SAMPLES:
        grids = []
        for xw in world.props_of("crosswalk"):
            s0, length = float(xw["s"]), float(xw.get("length", 0.3))
            stripe = float(xw.get("stripe", 0.05))
            ss = np.linspace(s0, s0 + length, _GRID)
            lats = np.linspace(0.0, -world.lanes * world.lane_width + stripe / 2, _GRID)
            grids.append(np.array([world.track.pose_at(s, lat)[:2] for s in ss for lat in lats]))
        _SAMPLES[key] = grids
    return _SAMPLES[key]


_SAMPLES: dict[int, list[np.ndarray]] = {}


def crosswalk_boxes(renderer: Renderer, pose: tuple[float, float, float]) -> list[PropBox]:
    """Boxes of the crosswalks' striped areas; ``visible`` is the share of the area's samples in view."""
    cam = renderer.camera
    to_car = world_to_car(pose)
    out = []
    for ground in _crosswalk_samples(renderer.world):
        car_xy = ground @ to_car[:2, :2].T + to_car[:2, 2]
        px, depth = cam.points_to_pixels(np.column_stack([car_xy, np.zeros(len(car_xy))]))
        seen = (depth > 0.05) & (px[:, 0] >= 0) & (px[:, 0] < cam.width) & (px[:, 1] >= 0) & (px[:, 1] < cam.height)
        if not seen.any():
            continue
        box, _ = _clip(px[seen], cam.width, cam.height)
        out.append(PropBox(CROSSWALK, box, float(seen.mean()), float(car_xy[seen, 0].min())))
    return out


def prop_boxes(renderer: Renderer, pose: tuple[float, float, float], light_state: str) -> list[PropBox]:
    """Every prop at least partly in view from ``pose``, with the traffic light showing ``light_state``."""
    return upright_boxes(renderer, pose, light_state) + crosswalk_boxes(renderer, pose)
