"""``ros2.transport: dds``: straight onto the DDS domain through cyclonedds (the ``dds`` extra, x86_64 only).

The samples are the CDR bytes the rest of roverbt reads and writes, on ROS 2's DDS names (``rt/<topic>``,
``pkg::msg::dds_::Type_``). Every participant is in this process, on a domain of its own: cyclonedds delivers
between them locally, so nothing here needs the network.
"""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the dds extra is not installed: pip install 'roverbt[dds]' (x86_64)")
pytest.importorskip("rosbags", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")

from roverbt.config import Config  # noqa: E402
from roverbt.hardware.backends import BackendRequest  # noqa: E402
from roverbt.hardware.ros2 import messages as m  # noqa: E402
from roverbt.hardware.ros2.backend import open_ros2  # noqa: E402
from roverbt.hardware.ros2.dds import DdsTransport, dds_topic, dds_type_name  # noqa: E402

DOMAIN = 100 + os.getpid() % 100  # a domain of this test run's own


def _wait(condition, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_ros2_names_on_dds() -> None:
    assert dds_topic("/controller/cmd_vel") == "rt/controller/cmd_vel"
    assert dds_topic("/odom", "jetrover1") == "rt/jetrover1/odom"
    assert dds_type_name("sensor_msgs/msg/Image") == "sensor_msgs::msg::dds_::Image_"


def test_cdr_bytes_pass_through_dds_unchanged() -> None:
    a, b = DdsTransport(DOMAIN), DdsTransport(DOMAIN)
    try:
        got: list[bytes] = []
        b.subscribe("/depth_cam/rgb/image_raw", m.IMAGE, got.append)
        twists: list[bytes] = []
        b.subscribe("/controller/cmd_vel", m.TWIST, twists.append)
        image = a.publisher("/depth_cam/rgb/image_raw", m.IMAGE, reliable=False)
        cmd = a.publisher("/controller/cmd_vel", m.TWIST, reliable=True)
        frame = np.random.default_rng(1).integers(0, 256, (480, 640, 3), dtype=np.uint8)
        payload = m.image(frame, 1_765_000_000.5)
        assert _wait(lambda: (image.put(payload), cmd.put(m.twist(0.2, 0.0, 0.5)), bool(got and twists))[-1])
        assert got[-1] == payload and np.array_equal(m.image_frame(got[-1])[0], frame)
        assert twists[-1] == m.twist(0.2, 0.0, 0.5)
    finally:
        a.close()
        b.close()


def test_the_backend_over_dds_reads_the_camera_and_stops_on_close() -> None:
    robot = DdsTransport(DOMAIN + 1)
    twists: list[tuple[float, float, float]] = []
    robot.subscribe("/controller/cmd_vel", m.TWIST, lambda p: twists.append(m.twist_velocity(p)))
    camera = robot.publisher("/depth_cam/rgb/image_raw", m.IMAGE, reliable=False)
    stop = threading.Event()

    def publish() -> None:
        while not stop.wait(1 / 30):
            camera.put(m.image(np.full((48, 64, 3), 40, np.uint8), time.time()))

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    config = Config().with_overrides({"ros2": {"transport": "dds", "domain_id": DOMAIN + 1, "odom_wait_s": 0.1}})
    try:
        opened = open_ros2(BackendRequest("mecanum", config, 0, None, time.monotonic))
        frame = None
        for _ in range(40):
            frame, _ = opened.camera.read()
            if frame is not None:
                break
        assert frame is not None and (frame == 40).all()
        opened.devices["chassis"].drive(0.1, 0.0, 0.0)
        opened.close()
        assert _wait(lambda: len(twists) >= 5)
        assert (0.1, 0.0, 0.0) in twists and twists[-3:] == [(0.0, 0.0, 0.0)] * 3
    finally:
        stop.set()
        thread.join(timeout=1)
        robot.close()
