"""ROS 2 messages as CDR bytes, on rosbags' type store (Humble's definitions): the one message layer for the
backend, the stand-in robot, remote workers and anything that writes ROS 2 messages (recordings).

The payloads are what ROS 2 puts on the wire and ``zenoh-bridge-ros2dds`` carries: the 4-byte encapsulation
header (``00 01 00 00``, little-endian CDR) then the fields. Images decode straight into numpy (RGB, uint8):
raw ``rgb8`` / ``bgr8`` Images (rows padded to ``step`` or not) and JPEG / PNG CompressedImages.

Raises :class:`MessageError` (a ValueError) for bytes that are not the message they should be.
"""

from __future__ import annotations

import functools
import math
import struct
from typing import Any

import cv2
import numpy as np

TWIST = "geometry_msgs/msg/Twist"
IMAGE = "sensor_msgs/msg/Image"
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
ODOMETRY = "nav_msgs/msg/Odometry"
RAW_ENCODINGS = ("rgb8", "bgr8")
COMPRESSED_FORMATS = ("jpeg", "png")
_HEADER = struct.Struct("<iI")  # builtin_interfaces/Time after the encapsulation header: sec, nanosec


class MessageError(ValueError):
    """Bytes that do not decode to the message expected, or a message roverbt cannot use (say why)."""


@functools.cache
def typestore() -> Any:
    """rosbags' type store with ROS 2 Humble's message definitions (custom ``.msg`` types: :func:`register`)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def register(msg_text: str, typename: str) -> None:
    """Adds a custom message type (``.msg`` text, e.g. ``float64 x``) to the type store as ``typename``
    (``pkg/msg/Name``), so it encodes and decodes like the built-in ones."""
    from rosbags.typesys import get_types_from_msg

    typestore().register(get_types_from_msg(msg_text, typename))


def message_class(typename: str) -> Any:
    """The rosbags dataclass of ``typename`` (``geometry_msgs/msg/Twist``)."""
    try:
        return typestore().types[typename]
    except KeyError:
        raise MessageError(f"unknown ROS 2 message type {typename!r}") from None


def encode(message: Any, typename: str | None = None) -> bytes:
    """A message object (rosbags' dataclass) as CDR bytes, little-endian, with its encapsulation header."""
    return bytes(typestore().serialize_cdr(message, typename or message.__msgtype__))


def decode(data: bytes | memoryview, typename: str) -> Any:
    """CDR bytes as a message object of ``typename`` (arrays are views into ``data``: keep it alive)."""
    if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
        raise MessageError(f"not a CDR payload of {typename} ({len(data)} bytes, header {bytes(data[:4]).hex()})")
    try:
        return typestore().deserialize_cdr(data, typename)
    except Exception as exc:  # noqa: BLE001 - rosbags raises assorted errors for short or malformed bytes
        raise MessageError(f"malformed {typename} ({len(data)} bytes): {exc}") from None


# ---- time ---------------------------------------------------------------------------------------------------

def ros_time(seconds: float) -> Any:
    """builtin_interfaces/Time of ``seconds`` (since the epoch, as ROS stamps are)."""
    sec = math.floor(seconds)
    nanosec = min(int(round((seconds - sec) * 1e9)), 999_999_999)
    return message_class("builtin_interfaces/msg/Time")(sec=int(sec), nanosec=nanosec)


def seconds(stamp: Any) -> float:
    """A builtin_interfaces/Time as seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def header(stamp_s: float, frame_id: str = "") -> Any:
    """std_msgs/Header at ``stamp_s``."""
    return message_class("std_msgs/msg/Header")(stamp=ros_time(stamp_s), frame_id=frame_id)


def header_stamp(data: bytes | memoryview) -> float:
    """The header stamp of a message whose first field is a std_msgs/Header (Image, CompressedImage, Odometry),
    read without decoding the rest.

    Raises:
        MessageError: too short, or not CDR.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise MessageError(f"not a stamped CDR message ({len(data)} bytes)")
    fmt = "<iI" if data[1] == 1 else ">iI"
    sec, nanosec = struct.unpack_from(fmt, data, 4)
    return sec + nanosec * 1e-9


# ---- geometry_msgs/Twist --------------------------------------------------------------------------------------

def twist(vx: float, vy: float, wz: float) -> bytes:
    """The chassis command (body frame: +x forward, +y left, +wz counter-clockwise) as a Twist's CDR."""
    types = typestore().types
    vector3 = types["geometry_msgs/msg/Vector3"]
    message = types[TWIST](linear=vector3(x=float(vx), y=float(vy), z=0.0),
                           angular=vector3(x=0.0, y=0.0, z=float(wz)))
    return encode(message, TWIST)


def twist_velocity(data: bytes | memoryview) -> tuple[float, float, float]:
    """(vx, vy, wz) of a Twist's CDR."""
    message = decode(data, TWIST)
    return float(message.linear.x), float(message.linear.y), float(message.angular.z)


# ---- sensor_msgs/Image, CompressedImage ----------------------------------------------------------------------

def image(frame: np.ndarray, stamp_s: float, frame_id: str = "camera", encoding: str = "rgb8") -> bytes:
    """An RGB uint8 frame (H, W, 3) as an Image's CDR, in ``encoding`` (``rgb8`` or ``bgr8``)."""
    _check_frame(frame)
    if encoding not in RAW_ENCODINGS:
        raise MessageError(f"image encoding {encoding!r}: roverbt writes {' or '.join(RAW_ENCODINGS)}")
    pixels = frame if encoding == "rgb8" else frame[:, :, ::-1]
    height, width = frame.shape[:2]
    message = message_class(IMAGE)(header=header(stamp_s, frame_id), height=height, width=width, encoding=encoding,
                                   is_bigendian=0, step=width * 3,
                                   data=np.ascontiguousarray(pixels).reshape(-1))
    return encode(message, IMAGE)


def compressed_image(frame: np.ndarray, stamp_s: float, frame_id: str = "camera", fmt: str = "jpeg",
                     quality: int = 85) -> bytes:
    """An RGB uint8 frame as a CompressedImage's CDR (``jpeg`` at ``quality``, or ``png``)."""
    _check_frame(frame)
    if fmt not in COMPRESSED_FORMATS:
        raise MessageError(f"compressed image format {fmt!r}: roverbt writes {' or '.join(COMPRESSED_FORMATS)}")
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality)] if fmt == "jpeg" else []
    ok, buffer = cv2.imencode(".jpg" if fmt == "jpeg" else ".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR), params)
    if not ok:
        raise MessageError(f"the frame could not be encoded as {fmt}")
    message = message_class(COMPRESSED_IMAGE)(header=header(stamp_s, frame_id), format=fmt,
                                              data=buffer.reshape(-1))
    return encode(message, COMPRESSED_IMAGE)


def image_frame(data: bytes | memoryview) -> tuple[np.ndarray, float]:
    """An Image's CDR as (RGB uint8 frame (H, W, 3), header stamp in seconds).

    Raises:
        MessageError: an encoding other than rgb8 / bgr8, or data shorter than its rows.
    """
    message = decode(data, IMAGE)
    encoding = str(message.encoding).lower()
    if encoding not in RAW_ENCODINGS:
        raise MessageError(f"image encoding {message.encoding!r}: roverbt reads {' or '.join(RAW_ENCODINGS)} "
                           "(or the compressed topic: ros2.image_transport: compressed)")
    height, width, step = int(message.height), int(message.width), int(message.step)
    raw = np.asarray(message.data, dtype=np.uint8)
    if height <= 0 or width <= 0 or step < width * 3 or raw.size < step * height:
        raise MessageError(f"image {width}x{height}, step {step}: {raw.size} bytes of data do not hold it")
    pixels = raw[:step * height].reshape(height, step)[:, :width * 3].reshape(height, width, 3)
    frame = pixels[:, :, ::-1] if encoding == "bgr8" else pixels
    return np.ascontiguousarray(frame), seconds(message.header.stamp)


def compressed_frame(data: bytes | memoryview) -> tuple[np.ndarray, float]:
    """A CompressedImage's CDR as (RGB uint8 frame, header stamp in seconds).

    Raises:
        MessageError: data that OpenCV cannot decode as an image (a ``compressedDepth`` stream, say).
    """
    message = decode(data, COMPRESSED_IMAGE)
    buffer = np.asarray(message.data, dtype=np.uint8)
    bgr = cv2.imdecode(buffer, cv2.IMREAD_COLOR) if buffer.size else None
    if bgr is None:
        raise MessageError(f"compressed image of format {message.format!r} ({buffer.size} bytes) does not decode "
                           "as JPEG or PNG")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), seconds(message.header.stamp)


def _check_frame(frame: np.ndarray) -> None:
    if not (isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8):
        raise MessageError("a frame is an (H, W, 3) uint8 RGB array")


# ---- nav_msgs/Odometry ---------------------------------------------------------------------------------------

def odometry(pose: tuple[float, float, float], velocity: tuple[float, float, float], stamp_s: float,
             frame_id: str = "odom", child_frame_id: str = "base_footprint") -> bytes:
    """A planar pose (x, y, yaw) and body velocity (vx, vy, wz) as an Odometry's CDR (covariances zero)."""
    types = typestore().types
    x, y, yaw = (float(v) for v in pose)
    vx, vy, wz = (float(v) for v in velocity)
    vector3, point = types["geometry_msgs/msg/Vector3"], types["geometry_msgs/msg/Point"]
    quaternion = types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    zeros = np.zeros(36, dtype=np.float64)
    message = types[ODOMETRY](
        header=header(stamp_s, frame_id), child_frame_id=child_frame_id,
        pose=types["geometry_msgs/msg/PoseWithCovariance"](
            pose=types["geometry_msgs/msg/Pose"](position=point(x=x, y=y, z=0.0), orientation=quaternion),
            covariance=zeros),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](
            twist=types[TWIST](linear=vector3(x=vx, y=vy, z=0.0), angular=vector3(x=0.0, y=0.0, z=wz)),
            covariance=zeros.copy()))
    return encode(message, ODOMETRY)


def odometry_pose(data: bytes | memoryview) -> tuple[tuple[float, float, float], float]:
    """An Odometry's CDR as ((x, y, yaw) in its frame, header stamp in seconds)."""
    message = decode(data, ODOMETRY)
    p, q = message.pose.pose.position, message.pose.pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return (float(p.x), float(p.y), yaw), seconds(message.header.stamp)
