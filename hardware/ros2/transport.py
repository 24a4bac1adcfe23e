"""The wire under the ROS 2 backend: a zenoh session opened by endpoint (or DDS, see
:mod:`roverbt.hardware.ros2.dds`), behind one small interface: publish bytes on a topic, call back with the
bytes that arrive on one.

Zenoh: ``connect`` makes this process a client of the router at the endpoint (``zenoh-bridge-ros2dds`` on the
robot is one, ``roverbt sim serve`` another); ``listen`` makes it the router, at the endpoint. Multicast
scouting is off: every session says where it connects, so nothing needs multicast and tests run on loopback.
ROS 2 topics map to keys as the bridge maps them (:func:`~roverbt.hardware.ros2.config.topic_key`); roverbt's
own keys (``roverbt/<robot>/...``) are zenoh-only.

One session serves a process (:func:`acquire` counts its users): the camera's images and a remote worker's
frame stamps come once over the network however many subscribers want them. A session that is not closed
can hang the interpreter at exit, so every session is also closed at exit.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import threading
from collections.abc import Callable
from typing import Any, Protocol

from roverbt.hardware.backends import BackendError
from roverbt.hardware.ros2.config import ENDPOINT_PATTERN, Ros2Config, topic_key

Callback = Callable[[bytes], None]
EXTRA_HINT = "pip install 'roverbt[ros2]'"


class TransportError(BackendError):
    """A session that cannot be opened as asked (the message says which endpoint and what to do)."""


class Publisher(Protocol):
    def put(self, payload: bytes) -> None: ...


class Subscription(Protocol):
    def close(self) -> None: ...


class Transport(Protocol):
    """What the backend and the stand-in robot need of a wire."""

    description: str

    def publisher(self, topic: str, typename: str, *, reliable: bool) -> Publisher:
        """Publishes CDR bytes on ROS 2 ``topic`` (``/controller/cmd_vel``) of ``typename``; ``reliable``
        for commands (never dropped, sent at once), else newest-first (dropped under congestion: images)."""
        ...

    def subscribe(self, topic: str, typename: str, callback: Callback) -> Subscription:
        """Calls ``callback(payload)`` (from the transport's thread) with every message on ``topic``."""
        ...

    def linked(self) -> bool:
        """Whether the session has a link to anyone now (a router, a peer, a client)."""
        ...

    def close(self) -> None: ...


def import_zenoh(who: str = "the ros2 backend") -> Any:
    """The zenoh module, once the ros2 extra (zenoh and rosbags) is known to be there.

    Raises:
        TransportError: the ros2 extra is not installed.
    """
    try:
        import rosbags.typesys  # noqa: F401 - the message layer's; checked here so a missing one says the same
        import zenoh
    except ImportError:
        raise TransportError(f"{who} needs the ros2 extra: {EXTRA_HINT}") from None
    return zenoh


def zenoh_config(endpoint: str, mode: str) -> Any:
    """A zenoh config for ``connect`` (client of the router at ``endpoint``) or ``listen`` (router at it),
    with multicast scouting off."""
    zenoh = import_zenoh()
    config = zenoh.Config()
    config.insert_json5("scouting/multicast/enabled", "false")
    if mode == "listen":
        config.insert_json5("mode", json.dumps("router"))
        config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    elif mode == "connect":
        config.insert_json5("mode", json.dumps("client"))
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("listen/endpoints", "[]")
    else:
        raise TransportError(f"zenoh mode {mode!r}: connect or listen")
    return config


class _ZenohPublisher:
    def __init__(self, publisher: Any) -> None:
        self._publisher = publisher

    def put(self, payload: bytes) -> None:
        self._publisher.put(payload)

    @property
    def matching(self) -> bool:
        """Whether anyone subscribes to this key now (a publisher of images renders only then)."""
        return bool(self._publisher.matching_status.matching)


class _ZenohSubscription:
    def __init__(self, transport: ZenohTransport, subscriber: Any) -> None:
        self._transport, self._subscriber = transport, subscriber

    def close(self) -> None:
        if not self._transport.closed:
            with contextlib.suppress(Exception):  # already undeclared, or the session went first
                self._subscriber.undeclare()


class _Answerer:
    """A queryable answered from the caller's own loop (no callback into Python from zenoh's threads)."""

    def __init__(self, queryable: Any, key: str, reply: Callable[[], bytes]) -> None:
        self._queryable, self.key, self._reply = queryable, key, reply

    def serve_queries(self) -> int:
        """Answers every query waiting; returns how many."""
        n = 0
        while (query := self._queryable.try_recv()) is not None:
            with query:
                query.reply(self.key, self._reply())
            n += 1
        return n


class ZenohTransport:
    """A zenoh session as a :class:`Transport`, plus roverbt's own keys (:meth:`put`, :meth:`subscribe_key`).

    Args:
        endpoint: ``tcp/HOST:PORT`` (or any zenoh locator).
        mode: ``connect`` or ``listen``.
        namespace: put before every ROS 2 topic's key (the bridge's ``--namespace``).

    Raises:
        TransportError: the extra is missing, nothing answers at ``endpoint`` (connect) or it cannot be bound
            (listen).
    """

    def __init__(self, endpoint: str, mode: str = "connect", namespace: str = "") -> None:
        zenoh = import_zenoh()
        if not ENDPOINT_PATTERN.match(endpoint):
            raise TransportError(f"{endpoint!r} is not a zenoh endpoint such as tcp/192.168.149.1:7447")
        self.zenoh = zenoh
        self.endpoint, self.mode, self.namespace = endpoint, mode, namespace
        self.description = f"zenoh {mode} {endpoint}"
        self.closed = False
        self._lock = threading.Lock()
        try:
            self.session = zenoh.open(zenoh_config(endpoint, mode))
        except zenoh.ZError as exc:
            if mode == "connect":
                raise TransportError(f"nothing answers on {endpoint}: start zenoh-bridge-ros2dds on the robot (or "
                                     f"`roverbt sim serve`), or set ros2.endpoint to where it listens") from None
            if "in use" in str(exc):
                raise TransportError(f"cannot listen on {endpoint}: the address is in use (a stand-in robot or a "
                                     "bridge there already?)") from None
            raise TransportError(f"cannot listen on {endpoint} ({_first_line(exc)}): is the address this "
                                 "machine's?") from None
        _OPEN.add(self)

    def key(self, topic: str) -> str:
        return topic_key(topic, self.namespace)

    def publisher(self, topic: str, typename: str = "", *, reliable: bool) -> _ZenohPublisher:
        return self.key_publisher(self.key(topic), reliable=reliable)

    def key_publisher(self, key: str, *, reliable: bool) -> _ZenohPublisher:
        """A publisher on a zenoh key (roverbt's own keys)."""
        z = self.zenoh
        if reliable:
            publisher = self.session.declare_publisher(key, congestion_control=z.CongestionControl.BLOCK,
                                                       priority=z.Priority.INTERACTIVE_HIGH, express=True,
                                                       reliability=z.Reliability.RELIABLE)
        else:
            publisher = self.session.declare_publisher(key, congestion_control=z.CongestionControl.DROP,
                                                       priority=z.Priority.DATA, express=True,
                                                       reliability=z.Reliability.BEST_EFFORT)
        return _ZenohPublisher(publisher)

    def subscribe(self, topic: str, typename: str, callback: Callback) -> Subscription:
        return self.subscribe_key(self.key(topic), callback)

    def subscribe_key(self, key: str, callback: Callback) -> Subscription:
        """Calls ``callback(payload)`` with every sample on ``key`` (a key expression: ``*`` and ``**`` work)."""
        def on_sample(sample: Any) -> None:
            callback(sample.payload.to_bytes())

        return _ZenohSubscription(self, self.session.declare_subscriber(key, on_sample))

    def answer(self, key: str, reply: Callable[[], bytes]) -> Any:
        """Declares a queryable on ``key``; :meth:`serve_queries` on the returned handle answers what came."""
        return _Answerer(self.session.declare_queryable(key), key, reply)

    def ask(self, key: str, timeout_s: float) -> list[bytes]:
        """The answers of every queryable on ``key`` within ``timeout_s`` (none: an empty list)."""
        out = []
        for reply in self.session.get(key, timeout=timeout_s):
            if reply.ok is not None:
                out.append(reply.ok.payload.to_bytes())
        return out

    def linked(self) -> bool:
        if self.closed:
            return False
        try:
            return bool(self.session.info.transports())
        except Exception:  # noqa: BLE001 - a closing session
            return False

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
        _OPEN.discard(self)
        with contextlib.suppress(Exception):  # closing twice, or at exit
            self.session.close()


def _first_line(exc: BaseException) -> str:
    return str(exc).strip().splitlines()[0].split(" at ")[0] if str(exc).strip() else type(exc).__name__


# ---- one session per process -----------------------------------------------------------------------------------

_OPEN: set[ZenohTransport] = set()
_SHARED: dict[tuple[str, str, str], tuple[ZenohTransport, int]] = {}
_SHARED_LOCK = threading.Lock()


def acquire(endpoint: str, mode: str = "connect", namespace: str = "") -> ZenohTransport:
    """This process's session to ``endpoint`` (opened by the first caller); give it back with :func:`release`."""
    key = (endpoint, mode, namespace)
    with _SHARED_LOCK:
        entry = _SHARED.get(key)
        if entry is not None and not entry[0].closed:
            _SHARED[key] = (entry[0], entry[1] + 1)
            return entry[0]
        transport = ZenohTransport(endpoint, mode, namespace)
        _SHARED[key] = (transport, 1)
        return transport


def release(transport: ZenohTransport) -> None:
    """One user of an :func:`acquire`\\ d session is done; the last one closes it."""
    with _SHARED_LOCK:
        for key, (shared, users) in list(_SHARED.items()):
            if shared is transport:
                if users > 1:
                    _SHARED[key] = (shared, users - 1)
                    return
                del _SHARED[key]
                break
    transport.close()


def acquire_for(config: Ros2Config) -> ZenohTransport:
    """The process's zenoh session as the ``ros2`` section describes it."""
    return acquire(config.endpoint, config.mode, config.namespace)


def open_transport(config: Ros2Config) -> Transport:
    """The wire the ``ros2`` section asks for: the shared zenoh session, or DDS (``transport: dds``).

    Raises:
        TransportError: the extra that transport needs is missing, or the session cannot be opened.
    """
    if config.transport == "dds":
        from roverbt.hardware.ros2.dds import DdsTransport

        return DdsTransport(config.domain_id, config.namespace)
    return acquire_for(config)


def close_transport(transport: Transport) -> None:
    """Gives back what :func:`open_transport` opened."""
    if isinstance(transport, ZenohTransport):
        release(transport)
    else:
        transport.close()


@atexit.register
def _close_all() -> None:  # a zenoh session with live callbacks left open can hang the interpreter at exit
    for transport in list(_OPEN):
        transport.close()
