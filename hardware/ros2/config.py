"""The ROS 2 backend's settings (the ``ros2`` section of the configuration).

Nothing here imports zenoh or rosbags: ``roverbt config`` shows the section on the core install too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

MODES = ("connect", "listen")
TRANSPORTS = ("zenoh", "dds")
IMAGE_TRANSPORTS = ("raw", "compressed")
IMAGE_STAMPS = ("arrival", "header")
ENDPOINT_PATTERN = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/\S+$")
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


def topic_key(topic: str, namespace: str = "") -> str:
    """The zenoh key of a ROS 2 topic as ``zenoh-bridge-ros2dds`` maps it: ``/a/b`` -> ``a/b``, under
    ``namespace`` when one is given (the bridge's ``--namespace``).

    Raises:
        ValueError: an empty topic, or one with characters a zenoh key cannot hold.
    """
    key = "/".join(part for part in (namespace.strip("/"), topic.strip("/")) if part)
    if not topic.strip("/") or any(c in key for c in "*$?#") or "//" in key:
        raise ValueError(f"{topic!r} (namespace {namespace!r}) is not a ROS 2 topic name")
    return key


@dataclass(frozen=True)
class Ros2Config:
    """The robot's ROS 2 stack over zenoh (``--backend ros2``), the stand-in robot (``roverbt sim serve``) and
    remote workers (``roverbt worker serve``).

    Attributes:
        endpoint: the zenoh endpoint: the ``zenoh-bridge-ros2dds`` (or zenoh router) on the robot that the
            controller connects to, or where ``roverbt sim serve`` listens. Its default port is 7447.
        mode: ``connect`` (a client of the router at ``endpoint``: the bridge on the robot) or ``listen`` (this
            process is the router, at ``endpoint``: the stand-in robot, a worker others connect to).
        transport: ``zenoh`` (through the bridge; works everywhere) or ``dds`` (cyclonedds straight onto the DDS
            domain, the ``dds`` extra, x86_64 only; remote workers still need zenoh).
        domain_id: the DDS domain for ``transport: dds`` (the robot's ``ROS_DOMAIN_ID``).
        namespace: the bridge's ``--namespace``, put before every topic's key (empty: none).
        robot: this robot's name in roverbt's own keys (``roverbt/<robot>/perception/<worker>``, the stand-in's
            ``roverbt/<robot>/sim/status``): one name per robot sharing a zenoh network.
        cmd_vel_topic: the chassis's velocity topic (geometry_msgs/msg/Twist), as the vendor's controller reads it.
        image_topic: the camera's raw image topic (sensor_msgs/msg/Image, ``rgb8`` or ``bgr8``).
        image_transport: ``raw`` subscribes to ``image_topic``; ``compressed`` to ``image_topic`` + ``/compressed``
            (sensor_msgs/msg/CompressedImage, JPEG or PNG): a tenth of the bandwidth over Wi-Fi.
        image_stamp: the frame's time on the run's clock: ``arrival`` (when it arrived; right whatever the robot's
            clock says) or ``header`` (its header stamp; the robot's clock must agree with this one's).
        odom_topic: wheel odometry (nav_msgs/msg/Odometry); empty: none. The backend offers odometry when a message
            comes within ``odom_wait_s`` of the first frame.
        odom_wait_s: how long after the first frame to wait for the first odometry message.
        first_frame_timeout_s: on open, how long to wait for the first camera frame before giving up.
        stop_repeats: how many times a stop is published (a zero Twist): the vendor's controller holds the last
            command it got, and a bridge may drop one.
        stop_interval_s: the time between a stop's repeats (from a thread: the tick never waits for them).
        link_timeout_s: during a run, the link counts as lost when the session has had no router for this long
            (the run then ends: the stop cannot reach the robot).
        jpeg_quality: the stand-in robot's JPEG quality for ``image_transport: compressed``.
        remote_workers: workers (by registry name) that run in ``roverbt worker serve`` processes: a mode that
            needs one subscribes to its results instead of running it (``--backend ros2`` only).
    """

    endpoint: str = "tcp/127.0.0.1:7447"
    mode: str = "connect"
    transport: str = "zenoh"
    domain_id: int = 0
    namespace: str = ""
    robot: str = "jetrover"
    cmd_vel_topic: str = "/controller/cmd_vel"
    image_topic: str = "/depth_cam/rgb/image_raw"
    image_transport: str = "raw"
    image_stamp: str = "arrival"
    odom_topic: str = "/odom"
    odom_wait_s: float = 0.5
    first_frame_timeout_s: float = 3.0
    stop_repeats: int = 3
    stop_interval_s: float = 0.01
    link_timeout_s: float = 0.5
    jpeg_quality: int = 85
    remote_workers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not ENDPOINT_PATTERN.match(self.endpoint):
            raise ValueError(f"ros2.endpoint {self.endpoint!r} is not a zenoh endpoint such as tcp/192.168.149.1:7447")
        for name, value, choices in (("mode", self.mode, MODES), ("transport", self.transport, TRANSPORTS),
                                     ("image_transport", self.image_transport, IMAGE_TRANSPORTS),
                                     ("image_stamp", self.image_stamp, IMAGE_STAMPS)):
            if value not in choices:
                raise ValueError(f"ros2.{name} must be one of {', '.join(choices)}, not {value!r}")
        if not _NAME.match(self.robot):
            raise ValueError(f"ros2.robot {self.robot!r} must be letters, digits, '_' or '-'")
        for name in ("cmd_vel_topic", "image_topic"):
            topic_key(getattr(self, name), self.namespace)
        if self.odom_topic:
            topic_key(self.odom_topic, self.namespace)
        for name in ("first_frame_timeout_s", "link_timeout_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ros2.{name} must be positive, not {getattr(self, name)}")
        if self.odom_wait_s < 0 or self.stop_interval_s < 0:
            raise ValueError("ros2.odom_wait_s and ros2.stop_interval_s must not be negative")
        if not 1 <= self.stop_repeats <= 20:
            raise ValueError(f"ros2.stop_repeats must be 1..20, not {self.stop_repeats}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"ros2.jpeg_quality must be 1..100, not {self.jpeg_quality}")
        if not 0 <= self.domain_id <= 232:
            raise ValueError(f"ros2.domain_id must be 0..232, not {self.domain_id}")
        if not all(isinstance(w, str) and w for w in self.remote_workers):
            raise ValueError("ros2.remote_workers must be a list of worker names")

    def key(self, topic: str) -> str:
        """The zenoh key of ``topic`` under this namespace."""
        return topic_key(topic, self.namespace)

    @property
    def camera_topic(self) -> str:
        """The topic the camera comes on: ``image_topic``, or its ``/compressed`` form."""
        if self.image_transport == "compressed":
            return self.image_topic.rstrip("/") + "/compressed"
        return self.image_topic

    def roverbt_key(self, *parts: str) -> str:
        """One of roverbt's own keys: ``roverbt/<robot>/<parts...>``."""
        return "/".join(("roverbt", self.robot, *parts))
