"""What the dashboard keeps of a run between ticks, and the messages the page gets: the tick thread's snapshot (held
by reference), the car's path, and the JSON the server thread makes of them (the blackboard summarised there too)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from roverbt.common import keys
from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap
from roverbt.dashboard.tree_capture import TreeCapture
from roverbt.session import blackboard_snapshot


class Snapshot(NamedTuple):
    """One published tick, as the tick thread handed it over: references only, nothing encoded yet (a tuple: made
    in a fraction of a microsecond).

    Attributes:
        record: the tick record (:func:`roverbt.telemetry.tick_record`'s shape; ``statuses`` and ``blackboard`` may be
            left out where ``tree`` and ``blackboard`` stand in for them).
        tree: the tree snapshot (:func:`roverbt.telemetry.tree_snapshot`), or its statuses over the tree's shape
            (:class:`~roverbt.dashboard.tree_capture.TreeCapture`), or None (the page lists ``statuses``).
        frame: the camera frame (RGB uint8), or None.
        world: the course the car drives on, or None (a robot: the map shows the odometry path alone).
        blackboard: the blackboard's entries (``Stamped`` values) by key path, as the tick left them: drawn on the
            frame, and summarised for the page when the record has no ``blackboard``.
        camera: the camera model the lane worker projects with.
    """

    record: Mapping[str, Any]
    tree: Mapping[str, Any] | TreeCapture | None
    frame: np.ndarray | None
    world: CourseMap | None
    blackboard: Mapping[str, Any] | None
    camera: CameraModel | None


def summarise_blackboard(entries: Mapping[str, Any]) -> dict[str, Any]:
    """The blackboard as :func:`roverbt.session.blackboard_snapshot` shows it, made of entries copied by the tick
    thread: the server thread does the work. An entry whose summary fails shows its error instead."""
    out: dict[str, Any] = {}
    for path, item in sorted(entries.items()):
        try:
            out.update(blackboard_snapshot({path: item}))
        except Exception as exc:  # noqa: BLE001 - one odd value must not cost the page its update
            stamp = getattr(item, "stamp", None)
            out[path] = {"stamp": None if stamp is None else round(stamp, 4),
                         "value": f"<{type(exc).__name__}: {exc}>"}
    return out


def pose_of(record: Mapping[str, Any]) -> tuple[list[float] | None, str | None]:
    """The car's pose for the map: the simulator's truth when the record has it, else the wheel odometry.

    Returns:
        ``([x, y, yaw], "truth" | "odometry")``, or ``(None, None)`` when the record has neither.
    """
    truth = record.get("truth")
    if isinstance(truth, Mapping) and all(k in truth for k in ("x", "y", "yaw")):
        return [float(truth["x"]), float(truth["y"]), float(truth["yaw"])], "truth"
    odometry = (record.get("blackboard") or {}).get(keys.ODOMETRY.path)
    value = odometry.get("value") if isinstance(odometry, Mapping) else None
    if isinstance(value, list | tuple) and len(value) >= 3:
        return [float(value[0]), float(value[1]), float(value[2])], "odometry"
    return None, None


class PathTrace:
    """The car's path as it goes: a point once the car has moved ``min_step_m``; past ``max_points`` every second
    point is dropped, so a long run keeps its whole path at a coarser spacing and memory stays bounded.

    Args:
        max_points: the most points kept.
        min_step_m: the least distance between kept points.
    """

    def __init__(self, max_points: int = 4000, min_step_m: float = 0.01) -> None:
        self.max_points = max_points
        self.min_step_m = min_step_m
        self.points: list[list[float]] = []

    def add(self, x: float, y: float) -> bool:
        """Adds the pose's position if the car moved far enough; returns whether it did."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        if self.points:
            last = self.points[-1]
            if math.hypot(x - last[0], y - last[1]) < self.min_step_m:
                return False
        self.points.append([round(x, 4), round(y, 4)])
        if len(self.points) > self.max_points:
            self.points = self.points[::2] if len(self.points) % 2 else self.points[::2] + [self.points[-1]]
        return True


def update_message(snapshot: Snapshot, seq: int, frame_seq: int | None) -> dict[str, Any]:
    """The page's per-update message (the blackboard summarised here when the record has none).

    Args:
        snapshot: the published tick.
        seq: the update's number (1, 2, ... in the order published and sent).
        frame_seq: the number of the JPEG that follows this message on the websocket (None: no frame with it).

    Returns:
        ``{"type": "update", "seq", "frame_seq", "tick", "t", "tip", "tree", "statuses", "blackboard", "command",
        "pose", "pose_source"}``.
    """
    record = snapshot.record
    blackboard = record.get("blackboard")
    if blackboard is None and snapshot.blackboard is not None:
        blackboard = summarise_blackboard(snapshot.blackboard)
    pose, source = pose_of({"truth": record.get("truth"), "blackboard": blackboard})
    tree = snapshot.tree.to_dict() if isinstance(snapshot.tree, TreeCapture) else snapshot.tree
    t, command = record.get("t"), record.get("command")
    return {"type": "update", "seq": seq, "frame_seq": frame_seq, "tick": record.get("tick"),
            "t": None if t is None else round(float(t), 4), "tip": record.get("tip"), "tree": tree,
            "statuses": record.get("statuses"), "blackboard": blackboard,
            "command": None if command is None else [round(float(c), 4) for c in command], "pose": pose,
            "pose_source": source}


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _fallback(value: Any) -> Any:
    return _finite(value.tolist()) if hasattr(value, "tolist") else repr(value)  # as the recorder writes them


def to_json(message: Mapping[str, Any]) -> str:
    """Compact JSON the browser can parse: NaN and infinities become null, arrays lists, anything else its repr."""
    try:
        return json.dumps(message, separators=(",", ":"), allow_nan=False, default=_fallback)
    except ValueError:
        return json.dumps(_finite(message), separators=(",", ":"), allow_nan=False, default=_fallback)
