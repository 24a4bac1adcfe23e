"""The ROS 2 message layer: our Twist, Image, CompressedImage and Odometry bytes are what ROS 2 puts on the wire
(rosbags' CDR of the same message, and the 52-byte Twist measured on the robot's stack), and they decode back
into what the backend needs (RGB numpy frames, (vx, vy, wz), the planar pose)."""

from __future__ import annotations

import math
import struct

import cv2
import numpy as np
import pytest

pytest.importorskip("rosbags", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")

from roverbt.hardware.ros2 import messages as m  # noqa: E402

STAMP = 1_765_000_000.25  # seconds since the epoch, as ROS stamps are; .25 is exact in binary


def _frame(h: int = 6, w: int = 8) -> np.ndarray:
    return np.random.default_rng(3).integers(0, 256, (h, w, 3), dtype=np.uint8)


def _rosbags(typename: str, **fields):
    return m.message_class(typename)(**fields)


def _header(frame_id: str):
    return _rosbags("std_msgs/msg/Header", stamp=_rosbags("builtin_interfaces/msg/Time", sec=1_765_000_000,
                                                          nanosec=250_000_000), frame_id=frame_id)


def _cdr_string(text: str, offset: int) -> tuple[bytes, int]:
    """A CDR string at body offset ``offset`` (after 4-byte alignment): length with its NUL, bytes, NUL."""
    pad = b"\0" * (-offset % 4)
    raw = text.encode() + b"\0"
    out = pad + struct.pack("<I", len(raw)) + raw
    return out, offset + len(out)


def test_the_twist_is_the_52_bytes_ros2_sends() -> None:
    expected = bytes([0, 1, 0, 0]) + struct.pack("<6d", 0.2, 0.0, 0.0, 0.0, 0.0, 0.5)
    ours = m.twist(0.2, 0.0, 0.5)
    vector3 = m.message_class("geometry_msgs/msg/Vector3")
    theirs = m.encode(_rosbags(m.TWIST, linear=vector3(x=0.2, y=0.0, z=0.0), angular=vector3(x=0.0, y=0.0, z=0.5)))
    assert len(ours) == 52
    assert ours == expected == theirs
    assert m.twist_velocity(ours) == (0.2, 0.0, 0.5)
    assert m.twist(0.0, 0.0, 0.0) == bytes([0, 1, 0, 0]) + bytes(48)  # the stop


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8"])
def test_a_raw_image_is_rosbags_cdr_and_the_wire_layout(encoding: str) -> None:
    frame = _frame()
    ours = m.image(frame, STAMP, "depth_cam_rgb", encoding)
    pixels = frame if encoding == "rgb8" else frame[:, :, ::-1]
    theirs = m.encode(_rosbags(m.IMAGE, header=_header("depth_cam_rgb"), height=6, width=8, encoding=encoding,
                               is_bigendian=0, step=24, data=np.ascontiguousarray(pixels).reshape(-1)))
    assert ours == theirs
    # The layout itself: stamp, frame_id, height, width, encoding, is_bigendian, step, data.
    body = struct.pack("<iI", 1_765_000_000, 250_000_000)
    frame_id, at = _cdr_string("depth_cam_rgb", len(body))
    body += frame_id
    body += b"\0" * (-at % 4) + struct.pack("<II", 6, 8)
    enc, at = _cdr_string(encoding, len(body))
    body += enc + struct.pack("<B", 0)
    at += 1
    body += b"\0" * (-at % 4) + struct.pack("<II", 24, frame.size) + pixels.tobytes()
    assert ours == bytes([0, 1, 0, 0]) + body
    decoded, stamp = m.image_frame(ours)
    assert np.array_equal(decoded, frame) and stamp == STAMP


def test_rows_padded_to_the_step_decode_to_the_frame() -> None:
    frame = _frame(4, 5)
    padded = np.zeros((4, 20), np.uint8)
    padded[:, :15] = frame.reshape(4, 15)
    data = m.encode(_rosbags(m.IMAGE, header=_header("cam"), height=4, width=5, encoding="rgb8", is_bigendian=0,
                             step=20, data=padded.reshape(-1)))
    decoded, _ = m.image_frame(data)
    assert np.array_equal(decoded, frame)


def test_images_roverbt_cannot_read_are_refused_saying_why() -> None:
    mono = m.encode(_rosbags(m.IMAGE, header=_header("cam"), height=2, width=2, encoding="mono8", is_bigendian=0,
                             step=2, data=np.zeros(4, np.uint8)))
    with pytest.raises(m.MessageError, match="mono8.*rgb8 or bgr8"):
        m.image_frame(mono)
    short = m.encode(_rosbags(m.IMAGE, header=_header("cam"), height=4, width=4, encoding="rgb8", is_bigendian=0,
                              step=12, data=np.zeros(10, np.uint8)))
    with pytest.raises(m.MessageError, match="do not hold it"):
        m.image_frame(short)
    with pytest.raises(m.MessageError, match="not a CDR payload"):
        m.image_frame(b"\x89PNG....")
    with pytest.raises(m.MessageError, match="does not decode"):
        m.compressed_frame(m.encode(_rosbags(m.COMPRESSED_IMAGE, header=_header("cam"), format="jpeg",
                                             data=np.frombuffer(b"not a jpeg", np.uint8))))


def test_a_compressed_image_is_rosbags_cdr_and_decodes_to_rgb() -> None:
    frame = _frame(32, 48)
    ours = m.compressed_image(frame, STAMP, "cam", "png")
    ok, png = cv2.imencode(".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    theirs = m.encode(_rosbags(m.COMPRESSED_IMAGE, header=_header("cam"), format="png", data=png.reshape(-1)))
    assert ok and ours == theirs
    decoded, stamp = m.compressed_frame(ours)
    assert np.array_equal(decoded, frame) and stamp == STAMP
    smooth = cv2.GaussianBlur(frame, (0, 0), 3)
    jpeg, _ = m.compressed_frame(m.compressed_image(smooth, STAMP, "cam", "jpeg", 95))
    assert jpeg.shape == smooth.shape and np.abs(jpeg.astype(int) - smooth.astype(int)).mean() < 3


def test_odometry_round_trips_the_planar_pose() -> None:
    data = m.odometry((1.5, -0.25, 2.5), (0.2, 0.0, 0.4), STAMP)
    (x, y, yaw), stamp = m.odometry_pose(data)
    assert (x, y) == (1.5, -0.25) and yaw == pytest.approx(2.5) and stamp == STAMP
    message = m.decode(data, m.ODOMETRY)
    assert message.twist.twist.linear.x == 0.2 and message.twist.twist.angular.z == 0.4
    assert message.header.frame_id == "odom" and message.child_frame_id == "base_footprint"
    assert m.encode(message) == data


def test_the_header_stamp_is_read_without_decoding() -> None:
    frame = _frame()
    for data in (m.image(frame, STAMP), m.compressed_image(frame, STAMP), m.odometry((0, 0, 0), (0, 0, 0), STAMP)):
        assert m.header_stamp(data) == STAMP
    assert math.isclose(m.seconds(m.ros_time(12.999999999)), 12.999999999, abs_tol=1e-9)


def test_a_custom_message_registers_in_the_type_store() -> None:
    m.register("float64 speed\nstring label\n", "roverbt_test_msgs/msg/Probe")
    probe = m.message_class("roverbt_test_msgs/msg/Probe")(speed=0.5, label="ok")
    data = m.encode(probe)
    assert m.decode(data, "roverbt_test_msgs/msg/Probe").label == "ok"
