"""A top-down picture of a parking run: slot lines, obstacles, planned and executed paths (PNG, OpenCV)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from roverbt.common.chassis_geometry import geometry
from roverbt.common.geometry import Rect, compose, footprint
from roverbt.modes import ModeOptionError
from roverbt.planning.parking_scenes import default_scene

PX_PER_M = 300
_COLORS = {"obstacle": (60, 60, 200), "slot": (40, 160, 40), "planned": (200, 120, 0), "ours": (0, 0, 0),
           "vendor": (0, 140, 255), "goal": (40, 160, 40)}  # BGR


class PlotError(ModeOptionError):
    """The picture cannot be written."""


def check_writable(path: str) -> Path:
    """Fails early (before trials run) if ``path`` cannot be written as a PNG."""
    p = Path(path)
    if p.suffix.lower() != ".png":
        raise PlotError(f"--plot {path}: give a .png file name")
    if not p.parent.exists():
        raise PlotError(f"--plot {path}: folder {p.parent} does not exist")
    return p


def save_plot(path: str, world, slot: str, chassis: str, ours, theirs=None) -> None:
    """Draws every trial's executed path (ours black, the vendor's orange) and our planned paths (blue)."""
    geom = geometry(chassis)
    scene = default_scene(slot, world)
    frame = world.slot_frame(slot)
    pts = [np.array([compose(frame, (o.cx, o.cy, 0.0))[:2] for o in scene.obstacles])]
    pts += [r.executed_path for r in (ours + (theirs or [])) if len(r.executed_path)]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0) - 0.4, allp.max(axis=0) + 0.4
    w, h = (int((hi - lo)[0] * PX_PER_M), int((hi - lo)[1] * PX_PER_M))
    img = np.full((h, w, 3), 255, np.uint8)

    def px(xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(xy)
        return np.column_stack([(xy[:, 0] - lo[0]) * PX_PER_M, (hi[1] - xy[:, 1]) * PX_PER_M]).astype(np.int32)

    for o in scene.obstacles:
        x, y, yaw = compose(frame, (o.cx, o.cy, o.yaw))
        cv2.fillPoly(img, [px(Rect(x, y, o.half_length, o.half_width, yaw).corners())], _COLORS["obstacle"])
    goal = compose(frame, scene.goal)
    length, width = world.slot_size(slot)
    along, across = (length, width) if slot == "parallel" else (width, length)
    cv2.polylines(img, [px(footprint(frame, along, across).corners())], True, _COLORS["slot"], 2)
    cv2.polylines(img, [px(footprint(goal, geom.length_m, geom.width_m).corners())], True, _COLORS["goal"], 1)
    for results, color in ((theirs or [], _COLORS["vendor"]), (ours, _COLORS["ours"])):
        for r in results:
            for plan in r.planned_paths if color == _COLORS["ours"] else []:
                cv2.polylines(img, [px(plan)], False, _COLORS["planned"], 1, cv2.LINE_AA)
            if len(r.executed_path) > 1:
                cv2.polylines(img, [px(r.executed_path)], False, color, 1, cv2.LINE_AA)
    legend = [("obstacles", "obstacle"), ("slot / target", "slot"), ("planned", "planned"), ("executed (ours)", "ours")]
    if theirs:
        legend.append(("executed (vendor timed)", "vendor"))
    for i, (text, key) in enumerate(legend):
        cv2.putText(img, text, (10, 20 + 18 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.5, _COLORS[key], 1, cv2.LINE_AA)
    if not cv2.imwrite(str(path), img):
        raise PlotError(f"cannot write {path}")
