"""Runs recorded as MCAP: what ``roverbt run MODE --record run.mcap`` writes and ``roverbt replay`` reads.

Channels (JSON messages, each with a JSON schema; the camera and the true pose with Foxglove's own):

- ``/roverbt/meta``: once, the mode, chassis, backend, seed, options and the whole configuration;
- ``/roverbt/tree``: once, the tree's shape (names and kinds);
- ``/roverbt/tick``: per tick, the tick record (tip, each behaviour's status, the blackboard summarised, the
  command; the true pose in the simulator);
- ``/roverbt/inbox``: per tick, every value committed to the blackboard before it, losslessly
  (:mod:`roverbt.common.codec`): what ``replay --tree`` feeds a tree;
- ``/roverbt/events``: device events as they happen (buzzer tones, servo moves);
- ``/camera/image/compressed``: the camera as JPEG (``foxglove.CompressedImage``) at ``recording.frame_hz``;
- ``/sim/pose``: the car's true pose (``foxglove.PoseInFrame``), simulator runs only.

Chunks are small and written straight to the file, so a run that is killed leaves every complete chunk
readable; :func:`read_recording` reads up to the last one and says the file was cut short.
"""

from __future__ import annotations

import base64
import bisect
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from roverbt.common import codec
from roverbt.common.stamped import Stamped
from roverbt.recorder import RecorderError

PROFILE = "roverbt"
META, TREE, TICK, INBOX, EVENTS, CAMERA, POSE = ("/roverbt/meta", "/roverbt/tree", "/roverbt/tick", "/roverbt/inbox",
                                                 "/roverbt/events", "/camera/image/compressed", "/sim/pose")

_OBJECT = {"type": "object"}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_VECTOR = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUATERNION = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {
    META: ("roverbt.Meta", {**_OBJECT, "properties": {"mode": {"type": "string"}, "chassis": {"type": "string"},
                                                      "config": _OBJECT}}),
    TREE: ("roverbt.Tree", {**_OBJECT, "properties": {"name": {"type": "string"}, "children": {"type": "array"}}}),
    TICK: ("roverbt.Tick", {**_OBJECT, "properties": {"tick": {"type": "integer"}, "t": {"type": "number"},
                                                      "tip": {"type": ["string", "null"]}, "statuses": _OBJECT,
                                                      "blackboard": _OBJECT, "command": {"type": "array"}}}),
    INBOX: ("roverbt.Inbox", {**_OBJECT, "properties": {"tick": {"type": "integer"}, "entries": _OBJECT}}),
    EVENTS: ("roverbt.DeviceEvent", {**_OBJECT, "properties": {"device": {"type": "string"}}}),
    CAMERA: ("foxglove.CompressedImage", {**_OBJECT, "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"}, "format": {"type": "string"}}}),
    POSE: ("foxglove.PoseInFrame", {**_OBJECT, "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "pose": {**_OBJECT, "properties": {"position": _VECTOR, "orientation": _QUATERNION}}}}),
}


class _StraightToFile:
    """The file as the MCAP writer's stream, each write going to the OS at once (a raw file would be wrapped in
    a buffer by the writer, and a killed run would lose what sat in it)."""

    def __init__(self, raw: Any) -> None:
        self.raw = raw

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self.raw.write(view):]
        return len(data)

    def tell(self) -> int:
        return self.raw.tell()

    def flush(self) -> None:
        pass


def _ns(t: float) -> int:
    return max(0, round(t * 1e9))


def _time(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _json(message: Any) -> bytes:
    return json.dumps(message, separators=(",", ":"), allow_nan=False, default=_fallback).encode()


def _fallback(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return repr(value)


class McapRecorder:
    """Writes one run as MCAP, opened at once so a bad path fails before the car moves.

    Args:
        path: the file.
        frame_hz: camera frames recorded per second at most (0: none).
        jpeg_quality: JPEG quality of the recorded frames.
        chunk_bytes: chunk size; a killed run loses at most the chunk being written.
    """

    def __init__(self, path: str | Path, frame_hz: float = 10.0, jpeg_quality: int = 80,
                 chunk_bytes: int = 256 * 1024) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        try:
            # Unbuffered: every chunk the writer finishes is in the file (the OS's) at once.
            self._fh = self.path.open("wb", buffering=0)
        except OSError as exc:
            raise RecorderError(f"cannot write record file {self.path}: {exc.strerror or exc}") from None
        self.frame_period = 1.0 / frame_hz if frame_hz > 0 else math.inf
        self.jpeg_quality = jpeg_quality
        self._writer = Writer(_StraightToFile(self._fh), chunk_size=chunk_bytes, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="roverbt")
        self._channels: dict[str, int] = {}
        for topic, (name, schema) in SCHEMAS.items():
            schema_id = self._writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
            self._channels[topic] = self._writer.register_channel(topic, "json", schema_id)
        self._committed: dict[str, Stamped[Any]] = {}
        self._next_frame = 0.0
        self._t = 0.0
        self.lines = 0  # ticks written (the JSON-lines recorder's name for it)
        self.counts: dict[str, int] = dict.fromkeys(SCHEMAS, 0)
        self._closed = False

    def _add(self, topic: str, t: float, data: bytes) -> None:
        self._writer.add_message(self._channels[topic], _ns(t), data, _ns(t), self.counts[topic])
        self.counts[topic] += 1

    def start(self, meta: dict[str, Any], tree: dict[str, Any]) -> None:
        """The run's description and its tree's shape (at time 0)."""
        self._add(META, 0.0, _json(meta))
        self._add(TREE, 0.0, _json(_shape(tree)))

    def committed(self, entries: dict[str, Stamped[Any]]) -> None:
        """The inbox's commit before a tick (an :class:`~roverbt.inbox.Inbox` ``on_commit`` tap)."""
        self._committed.update(entries)

    def event(self, event: dict[str, Any]) -> None:
        """A device event (a :class:`~roverbt.hardware.robot.Robot` ``on_event`` tap)."""
        self._add(EVENTS, self._t, _json({"t": round(self._t, 4), **event}))

    def write(self, record: dict[str, Any], frame: np.ndarray | None = None) -> None:
        """One tick: its record, the values committed before it, and the frame when one is due."""
        t = float(record["t"])
        self._t = t
        tick = record["tick"]
        entries = {path: {"stamp": item.stamp, "value": codec.encode(item.value)}
                   for path, item in self._committed.items()}
        self._committed = {}
        self._add(INBOX, t, _json({"tick": tick, "t": t, "entries": entries}))
        self._add(TICK, t, _json(record))
        truth = record.get("truth")
        if truth is not None:
            yaw = float(truth["yaw"])
            self._add(POSE, t, _json({"timestamp": _time(t), "frame_id": "world", "pose": {
                "position": {"x": truth["x"], "y": truth["y"], "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}}))
        if frame is not None and t >= self._next_frame:
            self._next_frame = max(self._next_frame + self.frame_period, t)
            ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR),
                                    [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
            if ok:
                self._add(CAMERA, t, _json({"timestamp": _time(t), "frame_id": "camera", "format": "jpeg",
                                            "data": base64.b64encode(jpeg.tobytes()).decode("ascii")}))
        self.lines += 1

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        finally:
            self._fh.close()


def _shape(tree: dict[str, Any]) -> dict[str, Any]:
    return {"name": tree["name"], "kind": tree["kind"], "children": [_shape(c) for c in tree["children"]]}


@dataclass
class Recording:
    """A recording read back.

    Attributes:
        meta: the run's description (mode, chassis, backend, seed, options, config).
        tree: the tree's shape.
        ticks: every tick record, in order.
        inbox: per tick (same order), the values committed before it, decoded.
        events: device events.
        frames: (t, JPEG bytes) of the camera.
        counts: messages per channel.
        cut_short: the file ends before its footer (the run was killed); everything up to the last complete
            chunk was read.
    """

    meta: dict[str, Any]
    tree: dict[str, Any]
    ticks: list[dict[str, Any]] = field(default_factory=list)
    inbox: list[dict[str, Stamped[Any]]] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    frames: list[tuple[float, bytes]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    cut_short: bool = False

    def frame_at(self, t: float) -> bytes | None:
        """The JPEG of the latest frame at or before ``t`` (the frames are in time order)."""
        i = bisect.bisect_right(self.frames, t + 1e-9, key=lambda frame: frame[0])
        return self.frames[i - 1][1] if i else None


def _messages(path: Path) -> Iterator[tuple[str, bytes]]:
    """(topic, data) of every message in file order; a truncated file stops at its last complete chunk."""
    from mcap.reader import NonSeekingReader

    with path.open("rb") as fh:
        reader = NonSeekingReader(fh)
        for _, channel, message in reader.iter_messages(log_time_order=False):
            yield channel.topic, message.data


def read_recording(path: str | Path, frames: bool = True) -> Recording:
    """Reads a recording written by :class:`McapRecorder` (also a cut-short one).

    Raises:
        RecorderError: not a readable MCAP recording of roverbt's (the message says which).
    """
    from mcap.exceptions import McapError

    path = Path(path)
    if not path.is_file():
        raise RecorderError(f"no recording at {path}")
    meta: dict[str, Any] | None = None
    tree: dict[str, Any] = {}
    out = Recording({}, {})
    counts: dict[str, int] = {}
    try:
        for topic, data in _messages(path):
            counts[topic] = counts.get(topic, 0) + 1
            message = json.loads(data)
            if topic == META:
                meta = message
            elif topic == TREE:
                tree = message
            elif topic == TICK:
                out.ticks.append(message)
            elif topic == INBOX:
                out.inbox.append({p: Stamped(codec.decode(e["value"]), float(e["stamp"]))
                                  for p, e in message["entries"].items()})
            elif topic == EVENTS:
                out.events.append(message)
            elif topic == CAMERA and frames:
                out.frames.append((message["timestamp"]["sec"] + message["timestamp"]["nsec"] * 1e-9,
                                   base64.b64decode(message["data"])))
        cut_short = not _has_footer(path)
    except (McapError, EOFError, ValueError, KeyError, OSError) as exc:
        # A record cut in two at the end (a killed run): what came before it stands.
        if meta is None:
            raise RecorderError(f"{path} is not a roverbt MCAP recording ({type(exc).__name__}: {exc})") from None
        cut_short = True
    if meta is None:
        raise RecorderError(f"{path} is not a roverbt MCAP recording (no {META} message)")
    # A tick is complete with both its inbox and its record.
    n = min(len(out.ticks), len(out.inbox))
    out.ticks, out.inbox = out.ticks[:n], out.inbox[:n]
    out.meta, out.tree, out.counts, out.cut_short = meta, tree, counts, cut_short
    return out


def _has_footer(path: Path) -> bool:
    """Whether the file ends with MCAP's footer and closing magic (a finished recording)."""
    magic = b"\x89MCAP0\r\n"
    with path.open("rb") as fh:
        fh.seek(0, 2)
        size = fh.tell()
        if size < 2 * len(magic) + 29:
            return False
        fh.seek(size - len(magic))
        return fh.read(len(magic)) == magic


def is_mcap(path: str | Path) -> bool:
    return str(path).lower().endswith(".mcap")
