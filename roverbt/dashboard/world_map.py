"""The course seen from above, as plain polylines in world metres: what the dashboard's map draws once per run."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from roverbt.common.course import CourseMap
from roverbt.common.track import Track

_ROAD_GREY = (72, 72, 78)


def _points(track: Track, lateral: float, step_m: float) -> list[list[float]]:
    return [[round(float(x), 3), round(float(y), 3)] for x, y in track.sample(step_m, lateral)]


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*(int(c) for c in rgb))


def _line(track: Track, lateral: float, width: float, colour: str, step_m: float,
          dash: tuple[float, float] | None = None) -> dict[str, Any]:
    return {"points": _points(track, lateral, step_m), "width": round(width, 4), "colour": colour,
            "closed": track.closed, "dash": None if dash is None else [round(d, 3) for d in dash]}


def _along(track: Track, s0: float, s1: float, lateral: float, step_m: float) -> list[list[float]]:
    n = max(2, int(math.ceil(abs(s1 - s0) / step_m)) + 1)
    return [[round(p[0], 3), round(p[1], 3)] for p in (track.pose_at(s, lateral) for s in np.linspace(s0, s1, n))]


def _rectangle(pose: tuple[float, float, float], length: float, width: float) -> list[list[float]]:
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    corners = ((length / 2, width / 2), (-length / 2, width / 2), (-length / 2, -width / 2), (length / 2, -width / 2))
    return [[round(x + c * a - s * b, 3), round(y + s * a + c * b, 3)] for a, b in corners]


def map_geometry(world: CourseMap, step_m: float = 0.03) -> dict[str, Any]:
    """The course as the page's SVG draws it: road bands, painted lines, props and parking slots, in world metres.

    Args:
        world: the course.
        step_m: spacing of the polylines' points along the road.

    Returns:
        ``{"name", "bounds": [x0, y0, x1, y1], "roads": [line], "lines": [line], "props": [{"kind", "label", "x",
        "y"}], "slots": [{"kind", "corners"}], "start": [x, y, yaw]}``, where a line is ``{"points": [[x, y], ...],
        "width" (m), "colour" ("#rrggbb"), "closed", "dash": [on, off] or None}``; crosswalks are white bands in
        ``roads`` after the asphalt. Everything is JSON-ready.
    """
    colours = {name: _hex(rgb) for name, rgb in world.colors.items()}
    asphalt = colours.get("asphalt", _hex(_ROAD_GREY))
    yellow, white = colours.get("yellow", "#ecc41c"), colours.get("white", "#ececec")
    outer, inner = world.road_outer_edge, world.road_inner_edge
    dash = (world.centre_line.get("dash", 0.1), world.centre_line.get("gap", 0.1))
    roads = [_line(world.track, (outer + inner) / 2, outer - inner, asphalt, step_m)]
    lines = [_line(world.track, 0.0, world.yellow_width, yellow, step_m),
             _line(world.track, -world.lanes * world.lane_width, world.inner_edge_width, white, step_m)]
    lines += [_line(world.track, -k * world.lane_width, world.centre_line.get("width", 0.02), white, step_m, dash)
              for k in range(1, world.lanes)]
    for branch in world.branches:
        b_inner = -branch.lanes * world.lane_width - world.inner_margin
        roads.append(_line(branch.path, (outer + b_inner) / 2, outer - b_inner, asphalt, step_m))
        lines.append(_line(branch.path, 0.0, world.yellow_width, yellow, step_m))
        lines.append(_line(branch.path, -branch.lanes * world.lane_width, world.inner_edge_width, white, step_m))
    props = []
    for prop in world.props:
        s = float(prop["s"])
        if prop["type"] == "crosswalk":
            length = float(prop.get("length", 0.3))
            roads.append({"points": _along(world.track, s, s + length, (outer + inner) / 2, step_m),
                          "width": round(outer - inner, 4), "colour": white, "closed": False,
                          "dash": [float(prop.get("stripe", 0.05)), float(prop.get("gap", 0.05))]})
            continue
        x, y, _ = world.track.pose_at(s, float(prop.get("lateral", 0.0)))
        label = str(prop.get("kind", prop["type"]))
        props.append({"kind": str(prop["type"]), "label": label, "x": round(x, 3), "y": round(y, 3)})
    slots = [{"kind": kind, "corners": _rectangle(world.slot_frame(kind), *world.slot_size(kind))}
             for kind in ("parallel", "perpendicular") if world.parking.get(kind)]
    start = world.track.pose_at(world.start_s, world.lane_centre_offset(world.start_lane))
    w, h = world.mat_size
    return {"name": world.name, "bounds": [0.0, 0.0, float(w), float(h)], "roads": roads, "lines": lines,
            "props": props, "slots": slots, "start": [round(v, 4) for v in start]}
