"""The ros2 backend's devices: the chassis publishes Twists, the camera and odometry take the newest message of
their topics.

The vendor's controller holds the last Twist it got, so a stop is a zero Twist published ``repeats`` times:
the first at once, the others ``interval_s`` apart from a thread (the tick never waits for them), unless a new
command goes out first (a stale zero must not override it). A stop while stopped (a tree holding the car still
stops it every tick) publishes one zero Twist.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from roverbt.common.geometry import relative, wrap
from roverbt.hardware.ros2 import messages as m
from roverbt.hardware.ros2.transport import Publisher


class Ros2Chassis:
    """(vx, vy, wz) -> geometry_msgs/Twist on the command topic.

    Args:
        publisher: the command topic's (reliable) publisher.
        repeats: how many zero Twists a stop publishes.
        interval_s: the time between them.

    Attributes:
        sent: Twists published so far; ``stops``: stops asked for.
    """

    def __init__(self, publisher: Publisher, repeats: int = 3, interval_s: float = 0.01) -> None:
        self.publisher, self.repeats, self.interval_s = publisher, int(repeats), float(interval_s)
        self.sent = 0
        self.stops = 0
        self.last: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._lock = threading.Lock()
        self._generation = 0  # bumped by every command: a stop's repeats end when a newer command went out
        self._pending = 0
        self._stopped = False  # a stop (with its repeats) went out and no command since
        self._wake = threading.Condition(self._lock)
        self._closed = False
        self._repeater = threading.Thread(target=self._repeat_loop, name="ros2-stop-repeats", daemon=True)
        self._repeater.start()

    def drive(self, vx: float, vy: float, wz: float) -> None:
        command = (float(vx), float(vy), float(wz))
        with self._lock:
            self._generation += 1
            self._pending = 0
            self._stopped = False
            self._publish(command)

    def stop(self) -> None:
        with self._lock:
            self.stops += 1
            self._publish((0.0, 0.0, 0.0))
            if self._stopped:
                return  # already stopped, its repeats sent or under way
            self._generation += 1
            self._stopped = True
            self._pending = self.repeats - 1
            self._wake.notify()

    def stop_now(self) -> None:
        """Publishes every repeat of a stop before returning (the run is ending: nothing may come after it)."""
        with self._lock:
            self._stopped = False
        self.stop()
        for _ in range(self.repeats - 1):
            time.sleep(self.interval_s)
            with self._lock:
                self._publish((0.0, 0.0, 0.0))
                self._pending = 0

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._wake.notify()
        self._repeater.join(timeout=1.0)

    def _publish(self, command: tuple[float, float, float]) -> None:  # with the lock held
        self.publisher.put(m.twist(*command))
        self.sent += 1
        self.last = command

    def _repeat_loop(self) -> None:
        with self._lock:
            while not self._closed:
                if self._pending <= 0:
                    self._wake.wait()
                    continue
                generation = self._generation
                self._wake.wait(self.interval_s)
                if self._closed or generation != self._generation or self._pending <= 0:
                    continue  # a newer command (or stop) went out: these repeats are void
                self._publish((0.0, 0.0, 0.0))
                self._pending -= 1


class LatestMessage:
    """A one-slot mailbox for a subscription's callback: the newest payload and when it arrived."""

    def __init__(self, now: Callable[[], float]) -> None:
        self._now = now
        self._cond = threading.Condition()
        self._item: tuple[bytes, float] | None = None
        self.received = 0
        self.dropped = 0

    def put(self, payload: bytes) -> None:
        with self._cond:
            if self._item is not None:
                self.dropped += 1
            self._item = (payload, self._now())
            self.received += 1
            self._cond.notify_all()

    def take(self, timeout: float) -> tuple[bytes, float] | None:
        """The newest payload not yet taken (waits up to ``timeout`` for one), or None."""
        with self._cond:
            if self._item is None:
                self._cond.wait(timeout)
            item, self._item = self._item, None
            return item

    def peek(self) -> bytes | None:
        """The newest payload not yet taken, leaving it there."""
        with self._cond:
            return None if self._item is None else self._item[0]

    def wait(self, timeout: float) -> bool:
        """Whether a message came (waits up to ``timeout``), without taking it."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self.received == 0:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True


class Ros2Camera:
    """The newest frame of the camera topic, decoded to RGB (raw rgb8 / bgr8 Image, or JPEG / PNG
    CompressedImage).

    Args:
        slot: the camera subscription's mailbox.
        compressed: the topic carries CompressedImages.
        now: the run's clock.
        header_offset: None stamps a frame with its arrival on ``now``; a number stamps it with its header stamp
            plus this offset (the robot's clock, moved onto the run's).
        ended: told whether the stream is over (the stand-in robot's course is done); then ``read`` says so.
        timeout_s: the longest ``read`` waits for a frame.

    Attributes:
        ended: the stream is over (a run ends normally at it, as at a video's end).
        bad: messages that did not decode (skipped); ``error``: the last one's reason.
    """

    def __init__(self, slot: LatestMessage, compressed: bool, now: Callable[[], float],
                 header_offset: float | None = None, ended: Callable[[], bool] | None = None,
                 timeout_s: float = 0.05) -> None:
        self.slot, self.compressed, self._now = slot, compressed, now
        self.header_offset = header_offset
        self._ended = ended
        self.timeout_s = timeout_s
        self.ended = False
        self.bad = 0
        self.error: str | None = None

    def read(self) -> tuple[np.ndarray | None, float]:
        if self._ended is not None and self._ended():
            self.ended = True
        if self.ended:
            return None, self._now()
        item = self.slot.take(self.timeout_s)
        if item is None:
            return None, self._now()
        payload, arrived = item
        try:
            frame, header_s = (m.compressed_frame if self.compressed else m.image_frame)(payload)
        except m.MessageError as exc:
            self.bad += 1
            self.error = str(exc)
            return None, arrived
        if self.header_offset is not None:
            return frame, header_s + self.header_offset
        return frame, arrived

    def close(self) -> None:
        pass


class TopicOdometry:
    """The pose of the newest Odometry message in the odom frame of where the run started (the first pose received
    is the origin), its yaw unwrapped (continuous past +-pi, as integrated odometry is); None before the first."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._origin: tuple[float, float, float] | None = None
        self._pose: tuple[float, float, float] | None = None
        self.received = 0
        self.bad = 0

    def put(self, payload: bytes) -> None:
        try:
            pose, _ = m.odometry_pose(payload)
        except m.MessageError:
            self.bad += 1
            return
        with self._lock:
            self.received += 1
            if self._origin is None:
                self._origin = pose
            x, y, yaw = relative(self._origin, pose)
            if self._pose is not None:
                yaw = self._pose[2] + wrap(yaw - self._pose[2])
            self._pose = (x, y, yaw)

    def pose(self) -> tuple[float, float, float] | None:
        with self._lock:
            return self._pose

