"""The trail of the index fingertip, driven by the hand's gesture each hand frame.

The rules (the vendor's fingertip trajectory lesson): "one" held for more than ``start_frames`` consecutive
frames starts a drawing (cleared); while drawing, the index fingertip (landmark 8) is added once it has moved at
least ``min_move_px``; "two" lifts the pen (the drawing stays; "one" held again puts it down for a new stroke);
"five" clears the drawing and stops. A frame without a hand changes nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Access, Status

from roverbt.actions.drawing import keys as drawing_keys
from roverbt.actions.drawing.config import FingertipDrawingConfig
from roverbt.common import keys
from roverbt.common.stamped import Stamped
from roverbt.perception.hand_gesture import classify_gesture

INDEX_TIP = 8
STATES = ("idle", "drawing", "lifted")


@dataclass(frozen=True)
class Trail:
    """The drawing at one moment.

    Attributes:
        state: ``idle`` (no pen), ``drawing`` (the fingertip is being traced) or ``lifted`` (after "two").
        strokes: the strokes, each a tuple of (x, y) pixel points in the hand frames' pixels.
        gesture: the gesture of the latest hand frame (``none`` without one yet).
        image_size: (width, height) of the hand frames, (0, 0) before the first.
    """

    state: str = "idle"
    strokes: tuple[tuple[tuple[float, float], ...], ...] = ()
    gesture: str = "none"
    image_size: tuple[int, int] = (0, 0)

    @property
    def points(self) -> int:
        return sum(len(s) for s in self.strokes)

    def summary(self) -> dict[str, Any]:
        last = self.strokes[-1][-1] if self.strokes and self.strokes[-1] else None
        return {"state": self.state, "gesture": self.gesture, "strokes": len(self.strokes), "points": self.points,
                "last_px": None if last is None else [round(last[0], 1), round(last[1], 1)]}


def draw_trail(trail: Trail, canvas: np.ndarray | None = None, line_px: int = 4,
               colour: tuple[int, int, int] = (255, 64, 32)) -> np.ndarray:
    """The trail's strokes drawn onto ``canvas`` (RGB; default: white at the hand frames' size), anti-aliased."""
    import cv2

    if canvas is None:
        w, h = trail.image_size if trail.image_size != (0, 0) else (640, 480)
        canvas = np.full((h, w, 3), 255, np.uint8)
    for stroke in trail.strokes:
        pts = np.round(np.array(stroke, np.float64) * 16).astype(np.int32)
        if len(pts) == 1:
            cv2.circle(canvas, tuple(int(v) for v in pts[0]), line_px * 8, colour, -1, cv2.LINE_AA, shift=4)
        elif len(pts) > 1:
            cv2.polylines(canvas, [pts.reshape(-1, 1, 2)], False, colour, line_px, cv2.LINE_AA, shift=4)
    return canvas


@dataclass
class _Pen:
    state: str = "idle"
    strokes: list[list[tuple[float, float]]] = field(default_factory=list)
    ones: int = 0


class TraceFingertip(py_trees.behaviour.Behaviour):
    """Reads each new hand frame, classifies the first hand's gesture and updates the trail; writes
    ``/drawing/trail`` every tick. Always SUCCESS (it moves nothing)."""

    def __init__(self, config: FingertipDrawingConfig, name: str = "Trace the fingertip") -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.HANDS.path, access=Access.READ)
        self.bb.register_key(key=drawing_keys.TRAIL.path, access=Access.WRITE)
        self.pen = _Pen()
        self.trail = Trail()
        self._stamp: float | None = None

    def update(self) -> Status:
        obs = keys.read(self.bb, keys.HANDS)
        if obs is not None and obs.stamp != self._stamp:
            self._stamp = obs.stamp
            hands = obs.value
            if hands is not None and hands.hands:
                gesture = classify_gesture(hands.hands[0].points_px)
                self._step(gesture, hands.hands[0].points_px[INDEX_TIP])
                self.trail = Trail(self.pen.state, tuple(tuple(s) for s in self.pen.strokes), gesture,
                                   hands.image_size)
        self.bb.set(drawing_keys.TRAIL.path, Stamped(self.trail, self._stamp or 0.0), overwrite=True)
        self.feedback_message = f"{self.trail.state}, {self.trail.points} points ({self.trail.gesture})"
        return Status.SUCCESS

    def _step(self, gesture: str, tip: np.ndarray) -> None:
        pen, cfg = self.pen, self.config
        pen.ones = pen.ones + 1 if gesture == "one" else 0
        if gesture == "five":
            pen.state, pen.strokes, pen.ones = "idle", [], 0
            return
        if pen.state == "drawing" and gesture == "two":
            pen.state = "lifted"
            return
        if pen.state != "drawing" and pen.ones > cfg.start_frames:
            if pen.state == "idle":
                pen.strokes = []
            pen.strokes.append([])
            pen.state = "drawing"
        if pen.state == "drawing":
            point = (float(tip[0]), float(tip[1]))
            stroke = pen.strokes[-1]
            if not stroke or math.dist(stroke[-1], point) >= cfg.min_move_px:
                stroke.append(point)
