"""Perception workers in another process or on another machine, over zenoh.

``roverbt worker serve NAME`` (:class:`WorkerServer`) runs a registered worker on the camera topic's newest
frames and publishes each frame's entries under ``roverbt/<robot>/perception/<NAME>``, stamped with the frame's
header stamp. A mode whose worker is listed in ``ros2.remote_workers`` gets a :class:`RemoteWorker` instead of the
worker: a Worker whose ``process`` returns the newest remote entries as :class:`Stamped` values, stamped with the
time that frame reached this process (its own subscription to the camera topic maps header stamps to this run's
clock, whatever the two machines' clocks say). So staleness is measured from the frame's time, and results
that stop coming (the worker killed, the network gone) go stale like any other: the tree stops the car.

Results travel as JSON through :mod:`roverbt.common.codec` (roverbt's own dataclasses, tuples, numpy arrays;
never pickle). Stamps of recent frames inside the values (a lane's ``last_seen``) are carried as frame stamps and
land on this run's clock too.
"""

from __future__ import annotations

import contextlib
import json
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from roverbt.common import codec, keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.common.workers import Worker, WorkerSpec, worker_input
from roverbt.config import ConfigError
from roverbt.hardware.ros2.config import Ros2Config

FORMAT_VERSION = 1
FRAME_STAMP_TAG = "__frame_stamp__"
RECENT_FRAMES = 300  # frame stamps remembered (10 s at 30 fps) to map header stamps onto this run's clock
KEYS_TIMEOUT_S = 1.0


class RemoteWorkerError(ConfigError):
    """A remote worker that cannot be set up as configured (the message says what to do)."""


def results_key(config: Ros2Config, worker: str) -> str:
    """Where worker ``worker``'s results are published: ``roverbt/<robot>/perception/<worker>``."""
    return config.roverbt_key("perception", worker)


def info_key(config: Ros2Config, worker: str) -> str:
    """Where a serving worker answers what it is (its keys, its rate): ``roverbt/<robot>/workers/<worker>``."""
    return config.roverbt_key("workers", worker)


# ---- the payload ----------------------------------------------------------------------------------------------

def encode_result(worker: str, seq: int, frame_stamp: float, entries: Mapping[keys.Key, Any],
                  recent_stamps: Iterable[float] = (), process_ms: float | None = None) -> bytes:
    """One frame's entries as the bytes a worker server publishes.

    Args:
        worker: the worker's registry name.
        seq: the result's number (from 1).
        frame_stamp: the frame's header stamp (seconds).
        entries: the worker's entries for that frame.
        recent_stamps: header stamps of recent frames: a float inside a value equal to one is sent as a frame
            stamp, so it lands on the receiver's clock.
        process_ms: how long the worker took.

    Raises:
        CodecError: a value the codec cannot carry.
    """
    stamps = {float(frame_stamp), *map(float, recent_stamps)}
    body = {"v": FORMAT_VERSION, "worker": worker, "seq": int(seq), "frame_stamp": float(frame_stamp),
            "process_ms": None if process_ms is None else round(process_ms, 3),
            "entries": {str(key): _tag_stamps(codec.encode(value), stamps) for key, value in entries.items()}}
    return json.dumps(body, separators=(",", ":")).encode()


def decode_result(payload: bytes, to_local: Callable[[float], float | None],
                  known: Mapping[str, keys.Key]) -> tuple[dict[str, Any], dict[keys.Key, Any]]:
    """A worker server's bytes as (its header fields, {key: value}) with frame stamps on this run's clock.

    Args:
        payload: the published bytes.
        to_local: a header stamp -> this run's time (None: unknown).
        known: the keys the worker may fill, by path.

    Raises:
        CodecError: malformed bytes, another format version, a key the worker does not declare, or a value that
            does not decode.
    """
    try:
        body = json.loads(payload)
        if not isinstance(body, dict) or body.get("v") != FORMAT_VERSION:
            raise codec.CodecError(f"not a roverbt worker result of format {FORMAT_VERSION}")
        entries = body["entries"]
        frame_stamp = float(body["frame_stamp"])
    except (ValueError, KeyError, TypeError) as exc:
        raise codec.CodecError(f"malformed worker result: {exc}") from None
    out: dict[keys.Key, Any] = {}
    for path, data in entries.items():
        key = known.get(path)
        if key is None:
            raise codec.CodecError(f"worker {body.get('worker')!r} sent {path}, which it does not declare")
        out[key] = codec.decode(_untag_stamps(data, to_local))
    header = {k: body.get(k) for k in ("worker", "seq", "process_ms")}
    header["frame_stamp"] = frame_stamp
    return header, out


def _tag_stamps(data: Any, stamps: set[float]) -> Any:
    if isinstance(data, float):
        return {FRAME_STAMP_TAG: data} if data in stamps else data
    if isinstance(data, list):
        return [_tag_stamps(v, stamps) for v in data]
    if isinstance(data, dict):
        if "__ndarray__" in data:
            return data
        return {k: _tag_stamps(v, stamps) for k, v in data.items()}
    return data


def _untag_stamps(data: Any, to_local: Callable[[float], float | None]) -> Any:
    if isinstance(data, list):
        return [_untag_stamps(v, to_local) for v in data]
    if isinstance(data, dict):
        if FRAME_STAMP_TAG in data and len(data) == 1:
            header = float(data[FRAME_STAMP_TAG])
            local = to_local(header)
            return header if local is None else local
        if "__ndarray__" in data:
            return data
        return {k: _untag_stamps(v, to_local) for k, v in data.items()}
    return data


class FrameStamps:
    """Header stamps of the camera's frames -> when each reached this process, on the run's clock.

    A header stamp seen gives its own arrival time; one not seen (yet) is placed by the latest offset between
    the two clocks. With ``header_offset`` (``ros2.image_stamp: header``) a stamp is moved by that offset instead,
    as the camera stamps its frames.
    """

    def __init__(self, now: Callable[[], float], header_offset: float | None = None,
                 capacity: int = RECENT_FRAMES) -> None:
        self._now, self.header_offset, self.capacity = now, header_offset, capacity
        self._lock = threading.Lock()
        self._arrivals: OrderedDict[int, float] = OrderedDict()
        self._offset: float | None = None

    def seen(self, header_s: float) -> None:
        arrived = self._now()
        with self._lock:
            self._arrivals[_micros(header_s)] = arrived
            while len(self._arrivals) > self.capacity:
                self._arrivals.popitem(last=False)
            self._offset = arrived - header_s

    def on_camera(self, payload: bytes) -> None:
        """A camera message's callback: notes its header stamp (the rest is not decoded)."""
        from roverbt.hardware.ros2.messages import MessageError, header_stamp

        with contextlib.suppress(MessageError):  # not a stamped message: nothing to note
            self.seen(header_stamp(payload))

    def local(self, header_s: float) -> float | None:
        """``header_s`` on the run's clock (None before any frame was seen)."""
        if self.header_offset is not None:
            return header_s + self.header_offset
        with self._lock:
            arrived = self._arrivals.get(_micros(header_s))
            if arrived is not None:
                return arrived
            return None if self._offset is None else header_s + self._offset


def _micros(seconds: float) -> int:
    return round(seconds * 1e6)


# ---- the controller's side ------------------------------------------------------------------------------------

class RemoteWorker:
    """A worker whose entries come from a ``roverbt worker serve`` process (the :class:`Worker` contract).

    ``process(frame, stamp)`` ignores the frame: it waits up to ``wait_s`` for a result newer than the last it
    returned and gives its entries as :class:`Stamped` values at that frame's time on this run's clock (the
    session posts them with their own stamp). Nothing new: an empty mapping (the earlier values go stale).

    Args:
        name: the worker's registry name.
        worker_keys: the keys it fills.
        config: the ``ros2`` section.
        now: the run's (moving) clock.
        wait_s: the longest ``process`` waits for a result.

    Attributes:
        received, posted, bad: results that came, that were returned, that did not decode; ``error``: the last
            bad one's reason; ``process_ms``: the remote worker's time on the newest result.
    """

    rate_hz = None
    input_size = None

    def __init__(self, name: str, worker_keys: Sequence[keys.Key], config: Ros2Config, now: Callable[[], float],
                 wait_s: float = 0.1) -> None:
        from roverbt.hardware.ros2 import transport as t

        self.name, self.keys, self.config = name, tuple(worker_keys), config
        self.wait_s = wait_s
        self._known = {k.path: k for k in self.keys}
        offset = time.time() - now() if config.image_stamp == "header" else None
        self.stamps = FrameStamps(now, offset)
        self._cond = threading.Condition()
        self._latest: bytes | None = None
        self.received = self.posted = self.bad = 0
        self.error: str | None = None
        self.process_ms: float | None = None
        self.transport = t.acquire_for(config)
        try:
            self._subscriptions = [self.transport.subscribe(config.camera_topic, "", self.stamps.on_camera),
                                   self.transport.subscribe_key(results_key(config, name), self._on_result)]
        except BaseException:
            t.release(self.transport)
            raise

    def _on_result(self, payload: bytes) -> None:
        with self._cond:
            self._latest = payload
            self.received += 1
            self._cond.notify_all()

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[keys.Key, Any]:
        with self._cond:
            if self._latest is None:
                self._cond.wait(self.wait_s)
            payload, self._latest = self._latest, None
        if payload is None:
            return {}
        try:
            header, entries = decode_result(payload, self.stamps.local, self._known)
        except codec.CodecError as exc:
            self.bad += 1
            self.error = str(exc)
            return {}
        local = self.stamps.local(header["frame_stamp"])
        if local is None:
            return {}  # no camera frame seen yet: its age cannot be told
        self.process_ms = header.get("process_ms")
        self.posted += 1
        return {key: Stamped(value, local) for key, value in entries.items()}

    def close(self) -> None:
        from roverbt.hardware.ros2 import transport as t

        for subscription in self._subscriptions:
            subscription.close()
        t.release(self.transport)


def remote_keys(spec: WorkerSpec, config: Any, timeout_s: float = KEYS_TIMEOUT_S) -> tuple[keys.Key, ...]:
    """The keys remote worker ``spec`` fills: as its server answers, else as the worker built here declares.

    Raises:
        RemoteWorkerError: no server answers and the worker cannot be built here either.
    """
    from roverbt.hardware.ros2 import transport as t

    ros2 = config.ros2
    transport = t.acquire_for(ros2)
    try:
        answers = transport.ask(info_key(ros2, spec.name), timeout_s)
    finally:
        t.release(transport)
    known = {k.path: k for k in keys.registered()}
    for answer in answers:
        try:
            paths = json.loads(answer)["keys"]
            return tuple(known[p] for p in paths)
        except (ValueError, KeyError, TypeError):
            continue
    try:
        worker = spec.make(config)
    except Exception as exc:  # noqa: BLE001 - say what to do, in one line
        raise RemoteWorkerError(f"remote worker {spec.name!r} does not answer on {info_key(ros2, spec.name)} and "
                                f"cannot be built here to learn its keys ({exc}): start `roverbt worker serve "
                                f"{spec.name} --connect ENDPOINT` first") from None
    try:
        return tuple(worker.keys)
    finally:
        close = getattr(worker, "close", None)
        if callable(close):
            close()


def build_workers(specs: Sequence[WorkerSpec], config: Any, clock: Clock, backend: str) -> list[Worker]:
    """The session's workers: each spec's own, or a :class:`RemoteWorker` where ``ros2.remote_workers`` names it
    (``--backend ros2`` only). A failure closes the ones already built.

    Raises:
        RemoteWorkerError: a remote worker on another backend, or one whose keys cannot be learnt.
    """
    ros2 = getattr(config, "ros2", None)
    remote = set(ros2.remote_workers) if ros2 is not None else set()
    built: list[Worker] = []
    try:
        for spec in specs:
            if spec.name not in remote:
                built.append(spec.make(config))
                continue
            if backend != "ros2":
                raise RemoteWorkerError(f"worker {spec.name!r} is remote (ros2.remote_workers): it needs --backend "
                                        f"ros2, where the camera topic it works on is (this run's backend: {backend})")
            source = getattr(clock, "source", clock)  # the moving clock under a per-tick one
            built.append(RemoteWorker(spec.name, remote_keys(spec, config), config.ros2, source.now))
    except BaseException:
        for worker in built:
            close = getattr(worker, "close", None)
            if callable(close):
                close()
        raise
    return built


# ---- the worker's side ----------------------------------------------------------------------------------------

class WorkerServer:
    """Runs worker ``spec`` on the newest frames of the camera topic and publishes each frame's entries.

    Args:
        spec: the registered worker.
        config: the whole configuration (the worker's sections, ``ros2``).
        transport: the zenoh session.

    Raises:
        whatever building the worker raises (a missing model file, say).
    """

    def __init__(self, spec: WorkerSpec, config: Any, transport: Any) -> None:
        from roverbt.hardware.ros2 import messages as m
        from roverbt.hardware.ros2.devices import LatestMessage

        self.spec, self.config, self.transport = spec, config, transport
        ros2 = config.ros2
        self.worker = spec.make(config)
        self.compressed = ros2.image_transport == "compressed"
        self._decode = m.compressed_frame if self.compressed else m.image_frame
        self.slot = LatestMessage(time.monotonic)
        self.stop_event = threading.Event()
        self._recent: list[float] = []
        self.results = 0
        self.frames = 0
        self.bad_frames = 0
        self.errors = 0
        self.process_ms: list[float] = []
        self._subscription = transport.subscribe(ros2.camera_topic, "", self.slot.put)
        self._publisher = transport.key_publisher(results_key(ros2, spec.name), reliable=True)
        self._answerer = transport.answer(info_key(ros2, spec.name), self._info)

    def _info(self) -> bytes:
        return json.dumps({"worker": self.spec.name, "keys": [str(k) for k in self.worker.keys],
                           "rate_hz": getattr(self.worker, "rate_hz", None)}).encode()

    def step(self, timeout_s: float = 0.05) -> bool:
        """Answers queries, then runs the worker on the newest frame if one came; True if it published."""
        from roverbt.hardware.ros2.messages import MessageError

        self._answerer.serve_queries()
        item = self.slot.take(timeout_s)
        if item is None:
            return False
        try:
            frame, header_s = self._decode(item[0])
        except MessageError:
            self.bad_frames += 1
            return False
        self.frames += 1
        t0 = time.perf_counter()
        entries = self.worker.process(worker_input(self.worker, frame), header_s)
        elapsed_ms = (time.perf_counter() - t0) * 1e3
        self.results += 1
        self._publisher.put(encode_result(self.spec.name, self.results, header_s, entries, self._recent, elapsed_ms))
        self.process_ms.append(elapsed_ms)
        self._recent = [*self._recent[-(RECENT_FRAMES - 1):], header_s]
        return True

    def serve(self, duration_s: float | None = None) -> dict[str, Any]:
        """Serves until ``duration_s`` or Ctrl-C / SIGTERM, at the worker's rate at most; returns the summary."""
        rate = getattr(self.worker, "rate_hz", None)
        period = None if rate is None else 1.0 / float(rate)
        started = next_at = time.monotonic()
        try:
            while not self.stop_event.is_set():
                now = time.monotonic()
                if duration_s is not None and now - started >= duration_s:
                    break
                if period is not None and now < next_at:
                    self._answerer.serve_queries()
                    self.stop_event.wait(min(next_at - now, 0.05))
                    continue
                if self.step() and period is not None:
                    next_at = max(next_at + period, time.monotonic() - period)
        except KeyboardInterrupt:
            pass
        return self.summary(time.monotonic() - started)

    def summary(self, wall_s: float) -> dict[str, Any]:
        ms = sorted(self.process_ms)
        return {"worker": self.spec.name, "frames": self.frames, "results": self.results,
                "bad_frames": self.bad_frames, "frames_dropped": self.slot.dropped, "wall_seconds": round(wall_s, 3),
                "process_ms_median": round(ms[len(ms) // 2], 3) if ms else None,
                "process_ms_p95": round(ms[min(len(ms) - 1, math.ceil(0.95 * len(ms)) - 1)], 3) if ms else None}

    def close(self) -> None:
        self._subscription.close()
        close = getattr(self.worker, "close", None)
        if callable(close):
            close()
