"""Paints the world's ground (mat, road, lines, crosswalks, slots) into a top-down texture, once."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from roverbt.common.course import Branch, CourseMap
from roverbt.common.track import Track

_SHIFT = 4  # fixed-point bits for sub-pixel polygon drawing


@dataclass(frozen=True)
class GroundTexture:
    """A top-down RGB image of the ground and the matrix mapping texture pixels to world metres."""

    image: np.ndarray
    resolution_m: float
    world_from_tex: np.ndarray


class _Painter:
    def __init__(self, world: CourseMap, resolution_m: float) -> None:
        self.world = world
        self.res = resolution_m
        w, h = world.mat_size
        self.image = np.empty((int(round(h / resolution_m)), int(round(w / resolution_m)), 3), np.uint8)
        self.image[:] = world.colors["mat"]

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        col = xy[:, 0] / self.res - 0.5
        row = (self.world.mat_size[1] - xy[:, 1]) / self.res - 0.5
        return np.round(np.column_stack([col, row]) * (1 << _SHIFT)).astype(np.int32)

    def fill(self, polygon_xy: np.ndarray, color: tuple[int, int, int]) -> None:
        cv2.fillPoly(self.image, [self.to_px(polygon_xy)], color, lineType=cv2.LINE_AA, shift=_SHIFT)

    def strip(self, s0: float, s1: float, lat0: float, lat1: float, color: tuple[int, int, int],
              step: float = 0.01, path: Track | None = None) -> None:
        """Fills the band between two lateral offsets over the arc-length range [s0, s1] of ``path`` (the loop's
        yellow line unless given)."""
        n = max(2, int(np.ceil((s1 - s0) / step)) + 1)
        ss = np.linspace(s0, s1, n)
        track = path or self.world.track
        a = np.array([track.pose_at(s, lat0)[:2] for s in ss])
        b = np.array([track.pose_at(s, lat1)[:2] for s in ss[::-1]])
        self.fill(np.vstack([a, b]), color)

    def ring(self, lat0: float, lat1: float, color: tuple[int, int, int]) -> None:
        self.strip(0.0, self.world.track.length, lat0, lat1, color)


def paint_ground(world: CourseMap, resolution_m: float = 0.002) -> GroundTexture:
    """Renders the world's ground markings into a texture.

    Args:
        world: the loaded world.
        resolution_m: metres per texture pixel.
    """
    p = _Painter(world, resolution_m)
    c = world.colors
    lw = world.lane_width
    p.ring(world.road_outer_edge, world.road_inner_edge, c["asphalt"])
    if world.inner_edge_width > 0:
        edge = -world.lanes * lw
        p.ring(edge + world.inner_edge_width / 2, edge - world.inner_edge_width / 2, c["white"])
    _paint_parking(p, world)
    for xw in world.props_of("crosswalk"):
        _paint_crosswalk(p, world, xw)
    cl = world.centre_line
    period = cl["dash"] + cl["gap"]
    for lane in range(1, world.lanes):
        s = 0.0
        while s + cl["dash"] <= world.track.length:
            p.strip(s, s + cl["dash"], -lane * lw + cl["width"] / 2, -lane * lw - cl["width"] / 2, c["white"])
            s += period
    # A branch's asphalt goes over the loop's white lines where it crosses them (the junction's mouth).
    for branch in world.branches:
        _paint_branch(p, world, branch)
    p.ring(world.yellow_width / 2, -world.yellow_width / 2, c["yellow"])
    for branch in world.branches:
        p.strip(0.0, branch.path.length, world.yellow_width / 2, -world.yellow_width / 2, c["yellow"],
                path=branch.path)
    h = world.mat_size[1]
    world_from_tex = np.array([[resolution_m, 0.0, 0.5 * resolution_m],
                               [0.0, -resolution_m, h - 0.5 * resolution_m],
                               [0.0, 0.0, 1.0]])
    return GroundTexture(p.image, resolution_m,
                         world_from_tex)


def _paint_branch(p: _Painter, world: CourseMap, branch: Branch) -> None:
    c, path, width = world.colors, branch.path, branch.lanes * world.lane_width
    p.strip(0.0, path.length, world.outer_margin, -width - world.inner_margin, c["asphalt"], path=path)
    if world.inner_edge_width > 0:
        half = world.inner_edge_width / 2
        p.strip(0.0, path.length, -width + half, -width - half, c["white"], path=path)


def _paint_crosswalk(p: _Painter, world: CourseMap, xw: dict) -> None:
    white = world.colors["white"]
    s0 = xw["s"]
    length = float(xw.get("length", 0.3))
    stripe, gap = float(xw.get("stripe", 0.05)), float(xw.get("gap", 0.05))
    lat = -0.5 * stripe - 0.5 * gap
    while lat - stripe / 2 > -world.lanes * world.lane_width:
        p.strip(s0, s0 + length, lat + stripe / 2, lat - stripe / 2, white)
        lat -= stripe + gap
    stop = xw.get("stop_line")
    if stop:
        s_line = s0 - float(stop["distance"])
        width = float(stop["width"])
        p.strip(s_line - width, s_line, -world.yellow_width / 2, -world.lane_width, white)


def _paint_parking(p: _Painter, world: CourseMap) -> None:
    white = world.colors["white"]
    line = 0.015
    for kind in ("parallel", "perpendicular"):
        slot = world.parking.get(kind)
        if not slot:
            continue
        s_mid, lat = float(slot["s"]), float(slot["lateral"])
        along, across = (float(slot["length"]), float(slot["width"])) if kind == "parallel" else (
            float(slot["width"]), float(slot["length"]))
        s0, s1 = s_mid - along / 2, s_mid + along / 2
        outer, inner = lat + across / 2, lat - across / 2
        if kind == "perpendicular":
            p.strip(s0, s1, outer, inner, world.colors["asphalt"])
        p.strip(s0, s1, inner + line, inner, white)
        p.strip(s0, s0 + line, outer, inner, white)
        p.strip(s1 - line, s1, outer, inner, white)
        if kind == "parallel":
            p.strip(s0, s1, outer, outer - line, white)
