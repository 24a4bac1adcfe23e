"""The dashboard's web server: one page (the camera with perception drawn on it, the tree, the blackboard, the
command, a top-down map and a STOP button), served by aiohttp from its own thread and event loop.

The tick thread's part is two calls: :meth:`Dashboard.wants_update` (is an update due? at most ``frame_hz``) and
:meth:`Dashboard.publish` (stores references, no system call: the server thread looks for a new snapshot every
:data:`POLL_S`). Everything costly happens in the server thread: the overlay, the JPEG, the JSON, the sending. Only
the newest update is kept: a slow page skips updates, nothing queues up.

Endpoints: ``/`` and ``/static/*`` (the page: nothing of the run in them), ``/api/info`` (whether a token is needed),
and, behind the token when one is set, ``/ws`` (the page's websocket: JSON messages, each update's JPEG as a binary
message after it), ``/state`` (the latest update's JSON), ``/frame.jpg`` (the latest frame) and ``POST /stop``.
The token comes in the ``X-Dashboard-Token`` header or the ``token`` query parameter.

If the server thread fails, the error is logged once, the dashboard stops serving and its failure listeners are
called (:class:`roverbt.dashboard.observer.DashboardObserver` then stops the run, the chassis stopped: the page's
STOP button no longer reaches the car). An error while making one update (drawing, encoding) is logged once and
that update goes out without its overlay, or not at all; the server goes on.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import ipaddress
import logging
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any
from urllib.parse import urlsplit

import cv2
import numpy as np
from aiohttp import WSCloseCode, web

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap
from roverbt.dashboard.overlay import draw_overlay
from roverbt.dashboard.state import PathTrace, Snapshot, to_json, update_message
from roverbt.dashboard.tree_capture import TreeCapture
from roverbt.dashboard.world_map import map_geometry

LOG = logging.getLogger("roverbt.dashboard")

STOP_REASON = "dashboard: stop pressed"
# How often the server thread looks for a newly published snapshot. Waking it from the tick thread instead would
# cost a system call there, during which the other threads take the GIL: a real-time tick then waits for it.
POLL_S = 0.01
TOKEN_HEADER = "X-Dashboard-Token"
_ASSETS = {"/": ("index.html", "text/html"), "/static/app.js": ("app.js", "text/javascript"),
           "/static/style.css": ("style.css", "text/css")}
_PUBLIC = frozenset(_ASSETS) | {"/api/info"}
_LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
_HEADERS = {"Cache-Control": "no-store", "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer",
            "Content-Security-Policy": "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; "
                                       "style-src 'self'; script-src 'self'; frame-ancestors 'none'"}


class DashboardError(ValueError):
    """The dashboard cannot be served as asked (an address that needs a token, a port in use); one line."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (``127.0.0.0/8``, ``::1`` or ``localhost``)."""
    if host.lower() in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_bind(host: str, token: str | None) -> None:
    """Refuses to listen beyond this machine without a token.

    Raises:
        DashboardError: ``host`` is not a loopback address and ``token`` is empty.
    """
    if not is_loopback(host) and not token:
        raise DashboardError(f"the dashboard listens on {host or 'every address'} only with --dashboard-token "
                             "(anyone who reaches it could watch the run; 127.0.0.1 needs none)")


@dataclass(eq=False)
class _Client:
    ws: web.WebSocketResponse
    wake: asyncio.Event = field(default_factory=asyncio.Event)


@dataclass(frozen=True)
class _Update:
    seq: int
    text: str
    snapshot: Snapshot


class Dashboard:
    """The live page of one run.

    Args:
        host: the address to listen on; anything but loopback needs ``token``.
        port: the TCP port; 0 picks a free one (see :attr:`url` after :meth:`start`).
        token: a shared secret the page asks for and every endpoint with data checks (None: no token).
        frame_hz: the most updates a second :meth:`wants_update` lets through.
        jpeg_quality: JPEG quality of the camera image, 1..100.
        on_stop: called with :data:`STOP_REASON`, from the server thread, when the page's STOP is pressed.
        title: the page's title.

    Raises:
        DashboardError: a non-loopback ``host`` without a token, or a bad ``frame_hz`` / ``jpeg_quality``.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, token: str | None = None, frame_hz: float = 5.0,
                 jpeg_quality: int = 70, on_stop: Callable[[str], None] | None = None, title: str = "roverbt") -> None:
        check_bind(host, token)
        if not frame_hz > 0:
            raise DashboardError(f"dashboard frame rate must be positive, not {frame_hz}")
        if not 1 <= int(jpeg_quality) <= 100:
            raise DashboardError(f"dashboard JPEG quality must be 1..100, not {jpeg_quality}")
        self.host = host
        self.port = int(port)
        self.token = token or None
        self.frame_hz = float(frame_hz)
        self.jpeg_quality = int(jpeg_quality)
        self.title = title
        self.url: str | None = None
        self.stop_requested = threading.Event()
        self.stop_requested_at: float | None = None  # time.monotonic() when the stop request arrived
        self.failed: str | None = None  # why the server thread stopped, if it failed
        self.published = 0  # snapshots handed over by the tick thread
        self.updates = 0  # updates made of them (the rest were replaced before the server took them)
        self.frames_encoded = 0
        self._period = 1.0 / self.frame_hz
        self._next_due: float | None = None
        self._stop_listeners: list[Callable[[str], None]] = [on_stop] if on_stop is not None else []
        self._failure_listeners: list[Callable[[str], None]] = []
        self._listener_lock = threading.Lock()
        # The newest snapshot: written by the tick thread, read by the server thread, one reference each way (atomic
        # in Python), so neither takes a lock; the server knows a new one from the one it took last.
        self._pending: Snapshot | None = None
        self._taken: Snapshot | None = None
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._closing: asyncio.Event | None = None
        # Server-thread state (touched only in the event loop).
        self._clients: set[_Client] = set()
        self._update: _Update | None = None
        self._jpeg: tuple[int, bytes] | None = None
        self._world: CourseMap | None = None
        self._map_text: str | None = None
        self._map_version = 0
        self._path = PathTrace()
        self._notices: list[str] = []
        self._logged: set[str] = set()
        self._assets = {path: (resources.files("roverbt.dashboard").joinpath("static", name).read_bytes(), kind)
                        for path, (name, kind) in _ASSETS.items()}

    # ----- the run's side (any thread) ---------------------------------------------------------------------------

    def start(self) -> str:
        """Starts serving in a thread of its own; returns the page's URL.

        Raises:
            DashboardError: the address cannot be listened on (a port in use, an unknown host), in one line.
        """
        if self._thread is not None:
            raise DashboardError("the dashboard is already started")
        ready = threading.Event()
        problems: list[str] = []
        self._thread = threading.Thread(target=self._serve, args=(ready, problems), name="dashboard", daemon=True)
        self._thread.start()
        ready.wait()
        if problems:
            self._thread.join(timeout=5.0)
            raise DashboardError(problems[0])
        assert self.url is not None
        return self.url

    def close(self) -> None:
        """Closes the pages' connections and stops the server (safe to call twice, or before :meth:`start`)."""
        loop, thread = self._loop, self._thread
        if loop is not None and self._closing is not None:
            with contextlib.suppress(RuntimeError):  # the loop has already ended
                loop.call_soon_threadsafe(self._closing.set)
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=5.0)

    def __enter__(self) -> Dashboard:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def wants_update(self, now: float | None = None) -> bool:
        """Whether an update is due (at most ``frame_hz`` a second, on ``now``, default ``time.monotonic()``); the
        tick thread asks before it builds a snapshot. False once the server has failed."""
        if self.failed is not None:
            return False
        now = time.monotonic() if now is None else now
        if self._next_due is not None and now < self._next_due - 1e-6:
            return False
        nxt = now + self._period if self._next_due is None else self._next_due + self._period
        self._next_due = nxt if nxt > now else now + self._period  # fell behind: no burst to catch up
        return True

    def publish(self, record: Mapping[str, Any], tree: Mapping[str, Any] | TreeCapture | None, frame: np.ndarray | None,
                world: CourseMap | None = None, *, blackboard: Mapping[str, Any] | None = None,
                camera: CameraModel | None = None) -> None:
        """Hands the server the newest tick; returns at once (references are stored, nothing is encoded here).

        The caller must not change ``record``, ``tree``, ``frame`` or the ``blackboard`` mapping afterwards (a copy
        of the storage will do: the runners' frames and the blackboard's stamped values are never changed in place).

        Args:
            record: the tick record (:func:`roverbt.telemetry.tick_record`); a live run may leave out ``statuses``
                and ``blackboard`` and give ``tree`` and ``blackboard`` instead (the server summarises them).
            tree: the tree snapshot (:func:`roverbt.telemetry.tree_snapshot`), or its statuses over the tree's
                shape (:class:`~roverbt.dashboard.tree_capture.TreeCapture`, cheaper); None: the page lists the
                record's statuses.
            frame: the camera frame (RGB uint8), or None.
            world: the course (drawn once as the map), or None.
            blackboard: the blackboard's entries (``Stamped`` values) by key path: perception drawn on the frame
                (:data:`roverbt.dashboard.overlay.OVERLAY_KEYS`), and the table when the record has no summary.
            camera: the camera model the lane worker projects with.
        """
        self._pending = Snapshot(record, tree, frame, world, blackboard, camera)
        self.published += 1

    def add_stop_listener(self, listener: Callable[[str], None]) -> None:
        """Calls ``listener(STOP_REASON)`` when STOP is pressed (from the server thread), or now if it was."""
        with self._listener_lock:
            self._stop_listeners.append(listener)
            pressed = self.stop_requested.is_set()
        if pressed:
            self._call(listener, STOP_REASON)

    def add_failure_listener(self, listener: Callable[[str], None]) -> None:
        """Calls ``listener(message)`` if the server thread fails (from that thread), or now if it has."""
        with self._listener_lock:
            self._failure_listeners.append(listener)
            failed = self.failed
        if failed is not None:
            self._call(listener, failed)

    def request_stop(self) -> bool:
        """What STOP does: records when, sets :attr:`stop_requested` and calls the stop listeners (any thread).

        Returns:
            True the first time, False when a stop was already requested.
        """
        with self._listener_lock:
            if self.stop_requested.is_set():
                return False
            self.stop_requested_at = time.monotonic()
            self.stop_requested.set()
            listeners = list(self._stop_listeners)
        for listener in listeners:
            self._call(listener, STOP_REASON)
        self._notify(to_json({"type": "stopped", "reason": STOP_REASON}))
        return True

    def ended(self, text: str) -> None:
        """Tells the pages that the run is over (``text``, e.g. who stopped it); the page keeps its last state."""
        self._notify(to_json({"type": "ended", "text": text}))

    # ----- the server thread -------------------------------------------------------------------------------------

    def _notify(self, text: str) -> None:
        loop = self._loop
        if loop is None:
            self._notices.append(text)
            return
        with contextlib.suppress(RuntimeError):
            loop.call_soon_threadsafe(self._add_notice, text)

    def _add_notice(self, text: str) -> None:
        self._notices.append(text)
        for client in self._clients:
            client.wake.set()

    def _call(self, listener: Callable[[str], None], text: str) -> None:
        try:
            listener(text)
        except Exception as exc:  # noqa: BLE001 - a listener's failure must not take the server down
            self._log_once(f"listener {listener!r}", exc)

    def _log_once(self, what: str, exc: BaseException) -> None:
        if what not in self._logged:
            self._logged.add(what)
            LOG.error("dashboard: %s failed: %s: %s (logged once)", what, type(exc).__name__, exc)

    def _serve(self, ready: threading.Event, problems: list[str]) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        runner: web.AppRunner | None = None
        try:
            try:
                runner = loop.run_until_complete(self._open())
            except Exception as exc:  # noqa: BLE001 - start() reports it in one line
                problems.append(_bind_message(self.host, self.port, exc))
                return
            finally:
                ready.set()
            loop.run_until_complete(self._main())
        except Exception as exc:  # noqa: BLE001 - the server must never take the run down with it
            self._fail(exc)
        finally:
            try:
                if runner is not None:
                    loop.run_until_complete(self._shutdown(runner))
            except Exception as exc:  # noqa: BLE001
                self._log_once("shutdown", exc)
            finally:
                self._loop = None
                loop.close()

    async def _open(self) -> web.AppRunner:
        self._closing = asyncio.Event()
        app = web.Application(middlewares=[self._guard], client_max_size=4096)
        app.router.add_get("/", self._asset)
        app.router.add_get("/static/{name}", self._asset)
        app.router.add_get("/api/info", self._info)
        app.router.add_get("/ws", self._websocket)
        app.router.add_get("/state", self._state)
        app.router.add_get("/frame.jpg", self._frame)
        app.router.add_post("/stop", self._stop)
        runner = web.AppRunner(app, access_log=None, handle_signals=False, shutdown_timeout=1.0)
        await runner.setup()
        sock = _listen(self.host, self.port)
        try:
            site = web.SockSite(runner, sock)
            await site.start()
        except BaseException:
            sock.close()
            await runner.cleanup()
            raise
        port = sock.getsockname()[1]
        shown = f"[{self.host}]" if ":" in self.host else self.host
        self.url = f"http://{shown}:{port}/"
        self.port = port
        self._loop = asyncio.get_running_loop()
        return runner

    async def _main(self) -> None:
        assert self._closing is not None
        while not self._closing.is_set():
            await asyncio.sleep(POLL_S)  # closing is noticed within a poll too
            if self._pending is not self._taken and not self._closing.is_set():
                self._take()

    def _take(self) -> None:
        """Makes the update of the newest snapshot and wakes every page's sender."""
        snapshot = self._pending
        if snapshot is None or snapshot is self._taken:
            return
        self._taken = snapshot
        try:
            if snapshot.world is not None and snapshot.world is not self._world:
                self._world = snapshot.world
                self._map_text = to_json({"type": "map", "map": map_geometry(snapshot.world)})
                self._map_version += 1
            seq = (self._update.seq if self._update is not None else 0) + 1
            message = update_message(snapshot, seq, seq if snapshot.frame is not None else None)
            if message["pose"] is not None:
                self._path.add(message["pose"][0], message["pose"][1])
            self._update = _Update(seq, to_json(message), snapshot)
            self.updates += 1
        except Exception as exc:  # noqa: BLE001 - one bad update is skipped, the server goes on
            self._log_once("making an update", exc)
            return
        for client in self._clients:
            client.wake.set()

    def _jpeg_for(self, update: _Update) -> bytes | None:
        """The update's frame with its overlay as JPEG, encoded once whoever asks (None: no frame)."""
        snapshot = update.snapshot
        if snapshot.frame is None:
            return None
        if self._jpeg is not None and self._jpeg[0] == update.seq:
            return self._jpeg[1]
        try:
            bgr = draw_overlay(snapshot.frame, snapshot.blackboard or {}, snapshot.camera)
        except Exception as exc:  # noqa: BLE001 - the frame goes out without its overlay
            self._log_once("drawing the overlay", exc)
            bgr = cv2.cvtColor(np.ascontiguousarray(snapshot.frame), cv2.COLOR_RGB2BGR)
        ok, data = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:
            raise ValueError("OpenCV could not encode the frame as JPEG")
        self.frames_encoded += 1
        self._jpeg = (update.seq, data.tobytes())
        return self._jpeg[1]

    async def _shutdown(self, runner: web.AppRunner) -> None:
        if self._clients and self._notices:
            await asyncio.sleep(0.05)  # the senders' last notices (the run ended) go out before the sockets close
        for client in list(self._clients):
            with contextlib.suppress(Exception):
                await client.ws.close(code=WSCloseCode.GOING_AWAY, message=b"dashboard closed")
        await runner.cleanup()

    def _fail(self, exc: BaseException) -> None:
        message = f"dashboard server failed: {type(exc).__name__}: {exc}"
        with self._listener_lock:
            self.failed = message
            listeners = list(self._failure_listeners)
        LOG.error("%s; the dashboard has stopped", message)
        for listener in listeners:
            self._call(listener, message)

    # ----- HTTP ----------------------------------------------------------------------------------------------------

    def _token_ok(self, request: web.Request) -> bool:
        if self.token is None:
            return True
        given = request.headers.get(TOKEN_HEADER) or request.query.get("token") or ""
        return hmac.compare_digest(given.encode(), self.token.encode())

    def _host_ok(self, request: web.Request) -> bool:
        """On loopback, only a loopback Host header (a page of another site rebinding its name here is refused)."""
        if not is_loopback(self.host):
            return True
        host = (request.host or "").lower()
        name = host[1:host.index("]")] if host.startswith("[") and "]" in host else host.rsplit(":", 1)[0]
        return name in _LOOPBACK_NAMES

    @web.middleware
    async def _guard(self, request: web.Request, handler: Callable[[web.Request], Any]) -> web.StreamResponse:
        if not self._host_ok(request):
            return web.json_response({"error": "host not allowed"}, status=403)
        if request.path not in _PUBLIC and not request.path.startswith("/static/") and not self._token_ok(request):
            return web.json_response({"error": "token required", "token_required": True}, status=401)
        origin = request.headers.get("Origin")
        if request.path in ("/ws", "/stop") and origin and urlsplit(origin).netloc.lower() != request.host.lower():
            return web.json_response({"error": "cross-origin request refused"}, status=403)
        response = await handler(request)
        for name, value in _HEADERS.items():
            response.headers.setdefault(name, value)
        return response

    async def _asset(self, request: web.Request) -> web.Response:
        path = request.path if request.path in self._assets else None
        if path is None:
            raise web.HTTPNotFound()
        body, kind = self._assets[path]
        return web.Response(body=body, content_type=kind, charset="utf-8")

    async def _info(self, request: web.Request) -> web.Response:
        return web.json_response({"token_required": self.token is not None, "title": self.title,
                                  "frame_hz": self.frame_hz})

    async def _state(self, request: web.Request) -> web.Response:
        update = self._update
        text = update.text if update is not None else to_json({"type": "none"})
        return web.Response(text=text, content_type="application/json")

    async def _frame(self, request: web.Request) -> web.Response:
        update = self._update
        jpeg = self._jpeg_for(update) if update is not None else None
        if jpeg is None:
            return web.json_response({"error": "no frame yet"}, status=404)
        return web.Response(body=jpeg, content_type="image/jpeg", headers={"X-Frame-Seq": str(update.seq)})

    async def _stop(self, request: web.Request) -> web.Response:
        first = self.request_stop()
        return web.json_response({"stopped": True, "first": first})

    async def _websocket(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(compress=False, max_msg_size=4096, heartbeat=10.0)
        await ws.prepare(request)
        client = _Client(ws)
        hello = {"type": "hello", "title": self.title, "frame_hz": self.frame_hz, "path": self._path.points,
                 "stopped": self.stop_requested.is_set()}
        await ws.send_str(to_json(hello))
        self._clients.add(client)
        client.wake.set()
        sender = asyncio.ensure_future(self._send_loop(client))
        try:
            async for _ in ws:  # the page sends nothing that matters; reading keeps the connection's pings going
                pass
        finally:
            sender.cancel()
            self._clients.discard(client)
        return ws

    async def _send_loop(self, client: _Client) -> None:
        """Sends one page what changed since it last heard: the map, notices, then the newest update and its
        frame. A slow page misses updates; it is never queued for."""
        sent_map, sent_notices, sent_seq = 0, 0, -1
        ws = client.ws
        try:
            while not ws.closed:
                await client.wake.wait()
                client.wake.clear()
                if self._map_text is not None and sent_map != self._map_version:
                    sent_map = self._map_version
                    await ws.send_str(self._map_text)
                while sent_notices < len(self._notices):
                    sent_notices += 1
                    await ws.send_str(self._notices[sent_notices - 1])
                update = self._update
                if update is not None and update.seq != sent_seq:
                    sent_seq = update.seq
                    await ws.send_str(update.text)
                    try:
                        jpeg = self._jpeg_for(update)
                    except Exception as exc:  # noqa: BLE001 - this update goes without its frame
                        self._log_once("encoding the frame", exc)
                        jpeg = None
                    if jpeg is not None:
                        await ws.send_bytes(jpeg)
        except (ConnectionError, RuntimeError, asyncio.CancelledError):
            pass  # the page went away, or the server is closing


def _listen(host: str, port: int) -> socket.socket:
    infos = socket.getaddrinfo(host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
        sock.setblocking(False)
    except BaseException:
        sock.close()
        raise
    return sock


def _bind_message(host: str, port: int, exc: BaseException) -> str:
    import errno

    if isinstance(exc, OSError) and exc.errno == errno.EADDRINUSE:
        return f"dashboard: port {port} on {host} is in use (give another with --dashboard-port, or 0 for any free one)"
    if isinstance(exc, socket.gaierror):
        return f"dashboard: cannot listen on {host!r}: unknown address"
    reason = getattr(exc, "strerror", None) or str(exc)
    return f"dashboard: cannot listen on {host}:{port}: {reason}"
