"""``ros2.transport: dds``: the robot's DDS domain directly, through cyclonedds (the ``dds`` extra; x86_64 only,
so on the Jetson the zenoh bridge is the way), behind the same small interface as zenoh.

ROS 2 over DDS: a topic ``/a/b`` is the DDS topic ``rt/a/b`` of type ``pkg::msg::dds_::Name_`` (final types,
XCDR1). The DDS types are built from rosbags' definitions of the same messages, and samples pass through as the
CDR bytes the rest of roverbt reads and writes: nothing is converted twice. Readers are best-effort (they match
both a best-effort camera driver and a reliable writer); command writers are reliable.
"""

from __future__ import annotations

import dataclasses
import threading
import types
from typing import Any

from roverbt.hardware.ros2 import messages as m
from roverbt.hardware.ros2.config import topic_key
from roverbt.hardware.ros2.transport import Callback, TransportError

DDS_HINT = ("ros2.transport: dds needs the dds extra (cyclonedds, x86_64 only): pip install 'roverbt[dds]'; or use "
            "ros2.transport: zenoh through zenoh-bridge-ros2dds")


def _cyclonedds() -> Any:
    try:
        import cyclonedds.core
        import cyclonedds.domain
        import cyclonedds.idl
        import cyclonedds.pub
        import cyclonedds.sub
        import cyclonedds.topic
    except ImportError:
        raise TransportError(DDS_HINT) from None
    return cyclonedds


def dds_type_name(typename: str) -> str:
    """``geometry_msgs/msg/Twist`` -> ``geometry_msgs::msg::dds_::Twist_`` (the type name ROS 2 gives DDS)."""
    package, kind, name = typename.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def dds_topic(topic: str, namespace: str = "") -> str:
    """``/controller/cmd_vel`` -> ``rt/controller/cmd_vel`` (under ``namespace`` when given)."""
    return "rt/" + topic_key(topic, namespace)


class _Types:
    """cyclonedds IDL types built from rosbags' field definitions: nested types as plain structs, the top-level
    type as a pass-through whose samples are CDR bytes."""

    def __init__(self) -> None:
        self.dds = _cyclonedds()
        from cyclonedds.idl import types as t

        self._base = {"float64": t.float64, "float32": t.float32, "int8": t.int8, "uint8": t.uint8,
                      "int16": t.int16, "uint16": t.uint16, "int32": t.int32, "uint32": t.uint32, "int64": t.int64,
                      "uint64": t.uint64, "bool": bool, "string": str, "byte": t.uint8, "char": t.uint8}
        self._t = t
        self._nested: dict[str, Any] = {}
        self._raw: dict[str, Any] = {}
        self._lock = threading.Lock()

    def raw(self, typename: str) -> Any:
        """The pass-through type of ``typename``: ``deserialize`` keeps the bytes, ``serialize`` gives them back."""
        with self._lock:
            if typename not in self._raw:
                def deserialize(cls: Any, data: bytes, has_header: bool = True, use_version_2: Any = None) -> Any:
                    sample = object.__new__(cls)
                    sample.cdr = bytes(data)
                    return sample

                def serialize(self: Any, buffer: Any = None, endianness: Any = None,
                              use_version_2: Any = None) -> bytes:
                    return self.cdr

                self._raw[typename] = self._struct(typename, {"deserialize": classmethod(deserialize),
                                                              "serialize": serialize})
            return self._raw[typename]

    def _nested_type(self, typename: str) -> Any:
        if typename not in self._nested:
            self._nested[typename] = self._struct(typename, {})
        return self._nested[typename]

    def _struct(self, typename: str, methods: dict[str, Any]) -> Any:
        from cyclonedds.idl import IdlStruct
        from cyclonedds.idl import annotations as annotate

        try:
            _, fields = m.typestore().fielddefs[typename]
        except KeyError:
            raise m.MessageError(f"unknown ROS 2 message type {typename!r}") from None
        annotations = {name: self._field(node) for name, node in fields}

        def body(namespace: dict[str, Any]) -> None:
            namespace["__annotations__"] = annotations
            namespace.update(methods)

        cls = types.new_class(typename.split("/")[-1] + "_", (IdlStruct,), {"typename": dds_type_name(typename)},
                              body)
        return annotate.final(dataclasses.dataclass(cls))

    def _field(self, node: Any) -> Any:
        kind, arg = node
        name = getattr(kind, "name", str(kind))
        if name == "BASE":
            return self._base[arg[0]]
        if name == "NAME":
            return self._nested_type(arg)
        if name == "ARRAY":
            return self._t.array[self._field(arg[0]), arg[1]]
        if name == "SEQUENCE":
            return self._t.sequence[self._field(arg[0])]
        raise m.MessageError(f"a field of kind {name} cannot be mapped to DDS")


_TYPES: _Types | None = None


def _types() -> _Types:
    global _TYPES
    if _TYPES is None:
        _TYPES = _Types()
    return _TYPES


class _Writer:
    def __init__(self, writer: Any, sample_type: Any) -> None:
        self._writer, self._type = writer, sample_type

    def put(self, payload: bytes) -> None:
        sample = object.__new__(self._type)
        sample.cdr = payload
        self._writer.write(sample)


class _Reader:
    def __init__(self, reader: Any) -> None:
        self._reader = reader

    def close(self) -> None:
        _delete(self._reader)


class DdsTransport:
    """The DDS domain ``domain_id`` as a transport (a :class:`~roverbt.hardware.ros2.transport.Transport`).

    Raises:
        TransportError: the dds extra is not installed, or the participant cannot be created.
    """

    def __init__(self, domain_id: int = 0, namespace: str = "") -> None:
        dds = _cyclonedds()
        self.types = _types()
        self.namespace = namespace
        self.description = f"DDS domain {domain_id}"
        try:
            self.participant = dds.domain.DomainParticipant(domain_id)
        except dds.core.DDSException as exc:
            raise TransportError(f"cannot join DDS domain {domain_id}: {exc}") from None
        self._topics: dict[str, Any] = {}
        self._held: list[Any] = []  # cyclonedds deletes an entity nobody refers to: the transport holds them
        self._lock = threading.Lock()
        self.closed = False

    def _topic(self, topic: str, typename: str) -> tuple[Any, Any]:
        name = dds_topic(topic, self.namespace)
        sample_type = self.types.raw(typename)
        with self._lock:
            if name not in self._topics:
                self._topics[name] = _cyclonedds().topic.Topic(self.participant, name, sample_type)
            return self._topics[name], sample_type

    def publisher(self, topic: str, typename: str, *, reliable: bool) -> _Writer:
        dds = _cyclonedds()
        from cyclonedds.core import Policy, Qos
        from cyclonedds.util import duration

        dds_topic_, sample_type = self._topic(topic, typename)
        if reliable:
            qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
                      Policy.History.KeepLast(10), Policy.Durability.Volatile)
        else:
            qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1), Policy.Durability.Volatile)
        writer = dds.pub.DataWriter(self.participant, dds_topic_, qos=qos)
        self._held.append(writer)
        return _Writer(writer, sample_type)

    def subscribe(self, topic: str, typename: str, callback: Callback) -> _Reader:
        dds = _cyclonedds()
        from cyclonedds.core import Listener, Policy, Qos

        dds_topic_, _ = self._topic(topic, typename)

        class _OnData(Listener):
            def on_data_available(self, reader: Any) -> None:
                for sample in reader.take(N=16):
                    cdr = getattr(sample, "cdr", None)
                    if cdr is not None:
                        callback(cdr)

        qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1), Policy.Durability.Volatile)
        reader = dds.sub.DataReader(self.participant, dds_topic_, qos=qos, listener=_OnData())
        self._held.append(reader)
        return _Reader(reader)

    def linked(self) -> bool:
        return not self.closed  # DDS has no session to lose: a silent camera ends the run instead

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        _delete(self.participant)
        self._held.clear()


def _delete(entity: Any) -> None:
    """Deletes a cyclonedds entity now (and its children): cyclonedds keeps every entity alive in a registry
    until its ``__del__`` runs, which it would not before the interpreter exits."""
    entity.__del__()


__all__ = ["DDS_HINT", "DdsTransport", "dds_topic", "dds_type_name"]
