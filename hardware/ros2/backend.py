"""``--backend ros2``: the robot's own ROS 2 stack, over zenoh (through ``zenoh-bridge-ros2dds`` on the robot,
or ``roverbt sim serve`` standing in for it) or straight onto DDS.

The chassis publishes geometry_msgs/Twist on ``ros2.cmd_vel_topic``; the camera is the newest message of
``ros2.image_topic`` (raw or compressed); odometry comes from ``ros2.odom_topic`` when it publishes. The vendor's
controller holds the last command it got, so a stop is a zero Twist published ``ros2.stop_repeats`` times, when
the backend opens (a run that died before may have left a command), whenever the watchdog or a failure stops
the chassis, and when it closes. A link that stays down for ``ros2.link_timeout_s`` ends the run: the stop can
no longer reach the robot.

Against the stand-in robot, the backend also reads its status (``roverbt/<robot>/sim/status``): the run's
summary gets the simulator's laps and departures, and the run ends when the stand-in's course is done.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

from roverbt.hardware.backends import BackendError, BackendRequest, BackendSpec, ChassisUnreachableError, OpenBackend
from roverbt.hardware.ros2 import messages as m
from roverbt.hardware.ros2.config import Ros2Config
from roverbt.hardware.ros2.devices import LatestMessage, Ros2Camera, Ros2Chassis, TopicOdometry
from roverbt.hardware.ros2.transport import (
    Subscription,
    Transport,
    ZenohTransport,
    close_transport,
    open_transport,
)

STATUS_KEY = "sim/status"
SUMMARY_FROM_STATUS = ("laps", "lap_fraction", "departures", "cross_track_rms_m", "cross_track_max_m",
                       "distance_m")


class LinkMonitor(threading.Thread):
    """Ends the run (raises from :meth:`run`) when the transport has had no link for ``timeout_s``."""

    def __init__(self, transport: Transport, timeout_s: float, period_s: float = 0.02) -> None:
        super().__init__(name="ros2-link", daemon=True)
        self.transport, self.timeout_s, self.period_s = transport, timeout_s, period_s
        self.stop_event = threading.Event()

    def run(self) -> None:
        down_since: float | None = None
        while not self.stop_event.wait(self.period_s):
            if self.transport.linked():
                down_since = None
                continue
            now = time.monotonic()
            down_since = now if down_since is None else down_since
            if now - down_since > self.timeout_s:
                raise ChassisUnreachableError(
                    f"the link to the robot ({self.transport.description}) is gone for {now - down_since:.2f} s; "
                    "the stop could not be sent, so the vendor's controller may still hold the last command: stop "
                    "the robot, check the network and the bridge")


class StandInStatus:
    """The stand-in robot's newest status (``roverbt sim serve``): its laps, departures and whether its course
    is done; nothing on a real robot."""

    def __init__(self, laps: int | None = None) -> None:
        self._lock = threading.Lock()
        self.laps = laps
        self.latest: dict[str, Any] | None = None

    def put(self, payload: bytes) -> None:
        try:
            status = json.loads(payload)
        except ValueError:
            return
        if isinstance(status, dict):
            with self._lock:
                self.latest = status

    def finished(self) -> bool:
        """The stand-in's course is done, or the car has driven the laps the run asked for."""
        with self._lock:
            status = self.latest or {}
        laps = status.get("laps")
        return bool(status.get("finished")) or (self.laps is not None and isinstance(laps, int) and laps >= self.laps)

    def summary(self) -> dict[str, Any]:
        with self._lock:
            status = dict(self.latest or {})
        return {k: status[k] for k in SUMMARY_FROM_STATUS if k in status}


def open_ros2(request: BackendRequest) -> OpenBackend:
    """Opens the robot's topics; waits for the first camera frame (and odometry) before the tree starts.

    Raises:
        BackendError: ``--camera`` given, the extra missing, no session to the endpoint, no (usable) image on the
            camera topic within ``ros2.first_frame_timeout_s``.
    """
    config: Ros2Config = request.config.ros2
    if request.camera is not None:
        raise BackendError("the ros2 backend takes its camera from the robot's topic (ros2.image_topic): drop "
                           "--camera")
    transport = open_transport(config)
    subscriptions: list[Subscription] = []
    chassis: Ros2Chassis | None = None
    try:
        chassis = Ros2Chassis(transport.publisher(config.cmd_vel_topic, m.TWIST, reliable=True),
                              config.stop_repeats, config.stop_interval_s)
        chassis.stop()  # a run that died before may have left the robot a command
        slot = LatestMessage(request.now)
        compressed = config.image_transport == "compressed"
        subscriptions.append(transport.subscribe(config.camera_topic, m.COMPRESSED_IMAGE if compressed else m.IMAGE,
                                                 slot.put))
        odometry: TopicOdometry | None = None
        if config.odom_topic:
            odometry = TopicOdometry()
            subscriptions.append(transport.subscribe(config.odom_topic, m.ODOMETRY, odometry.put))
        status = StandInStatus(request.laps)
        if isinstance(transport, ZenohTransport):
            subscriptions.append(transport.subscribe_key(config.roverbt_key(STATUS_KEY), status.put))
        _first_frame(slot, compressed, config, transport)
        if odometry is not None and not _wait(lambda: odometry.received > 0, config.odom_wait_s):
            odometry = None  # nothing on the topic: no odometry (a mode that needs it is refused in one line)
        offset = time.time() - request.now() if config.image_stamp == "header" else None
        camera = Ros2Camera(slot, compressed, request.now, offset, ended=status.finished)
    except BaseException:
        _close(chassis, subscriptions, transport)
        raise
    monitor = LinkMonitor(transport, config.link_timeout_s)
    devices: dict[str, Any] = {"chassis": chassis}
    if odometry is not None:
        devices["odometry"] = odometry

    def close() -> None:
        monitor.stop_event.set()
        _close(chassis, subscriptions, transport)

    def summary() -> dict[str, Any]:
        return {"endpoint": transport.description, "twists_sent": chassis.sent, "frames_received": slot.received,
                "frames_dropped": slot.dropped, "bad_frames": camera.bad,
                "odometry": None if odometry is None else config.odom_topic, **status.summary()}

    return OpenBackend(devices, camera, (monitor,), close, summary)


def _first_frame(slot: LatestMessage, compressed: bool, config: Ros2Config, transport: Transport) -> None:
    """Waits for the first camera message and checks that it decodes.

    Raises:
        BackendError: none within the timeout, or one roverbt cannot read.
    """
    if not slot.wait(config.first_frame_timeout_s):
        raise BackendError(f"no image on {config.camera_topic} within {config.first_frame_timeout_s:g} s "
                           f"({transport.description}): is the camera node running, and the topic right "
                           "(ros2.image_topic, ros2.image_transport, ros2.namespace)?")
    payload = slot.peek()
    try:
        (m.compressed_frame if compressed else m.image_frame)(payload)
    except m.MessageError as exc:
        raise BackendError(f"{config.camera_topic}: {exc}") from None


def _wait(condition: Any, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
    return True


def _close(chassis: Ros2Chassis | None, subscriptions: list[Subscription], transport: Transport) -> None:
    """Stops the chassis (every repeat, before anything closes), then lets go of the topics and the session."""
    try:
        if chassis is not None:
            try:
                chassis.stop_now()
            finally:
                chassis.close()
    finally:
        for subscription in subscriptions:
            subscription.close()
        close_transport(transport)


BACKEND = BackendSpec("ros2", "the robot's ROS 2 stack over zenoh (zenoh-bridge-ros2dds, or `roverbt sim serve`): "
                      "Twist commands, the camera topic, /odom", open_ros2)

__all__ = ["BACKEND", "LinkMonitor", "StandInStatus", "open_ros2"]
