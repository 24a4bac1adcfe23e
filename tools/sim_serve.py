"""The simulator as if it were the robot (``roverbt sim serve``): a simulated car that publishes its camera as
ROS 2 Images over zenoh and moves by the Twists it receives, on the vendor's topic names, so that
``roverbt run MODE --backend ros2`` closes the loop across processes (or machines) without a robot.

Like the vendor's controller, the stand-in holds the last command it got for as long as no other comes: a
controller that dies without a stop leaves the car driving, and its record shows it. It publishes:

- the camera, raw (``ros2.image_topic``, rgb8) and compressed (its ``/compressed``, JPEG), each only while
  someone subscribes, at ``fps``, stamped with the wall clock as ROS stamps are;
- wheel odometry (``ros2.odom_topic``, the simulator's, with its drift) at 50 Hz;
- its status (``roverbt/<robot>/sim/status``, JSON) at 10 Hz: laps, departures, speed, whether it is done.

With ``laps``, the course is done after that many laps: the status says so (a ros2 run then ends, stopping
the car), and the stand-in exits once the car has been stopped, or ``linger_s`` later, stopping it itself
(the summary says who stopped it).
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from roverbt.hardware.backends import BackendError
from roverbt.hardware.ros2 import messages as m
from roverbt.hardware.ros2.backend import STATUS_KEY
from roverbt.hardware.ros2.transport import ZenohTransport
from roverbt.hardware.sim.backend import SimCar, SimStepper

ODOM_HZ = 50.0
STATUS_HZ = 10.0
RECORD_TRUTH_HZ = 10.0
STOPPED_SPEED_M_S = 1e-3


@dataclass(frozen=True)
class ServeOptions:
    """How the stand-in robot runs.

    Attributes:
        endpoint: where it listens (``listen``) or the router it joins (``connect``).
        mode: ``listen`` (it is the router, as the bridge on a robot is) or ``connect``.
        chassis: chassis type.
        seed: the simulator's seed (start pose, noise).
        fps: camera frames per second.
        laps: the course is done after this many laps (None: never).
        duration_s: exit after this long (None: at Ctrl-C / SIGTERM, or when the course is done).
        linger_s: after the course is done, how long to wait for the controller's stop before stopping the car.
        record: a JSON-lines file of every Twist received (with its arrival time) and the true pose at 10 Hz.
    """

    endpoint: str
    mode: str = "listen"
    chassis: str = "mecanum"
    seed: int = 0
    fps: float = 30.0
    laps: int | None = None
    duration_s: float | None = None
    linger_s: float = 3.0
    record: str | None = None


@dataclass
class _Commands:
    """The Twists received: count, the latest, when it came (wall clock)."""

    received: int = 0
    bad: int = 0
    last: tuple[float, float, float] = (0.0, 0.0, 0.0)
    last_at: float | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)


class StandInRobot:
    """A simulated car served over zenoh with the robot's topics.

    Args:
        config: the whole configuration (its ``ros2``, ``camera``, ``sim`` and ``course`` sections).
        options: how it runs.

    Raises:
        TransportError: the endpoint cannot be listened on (or joined).
        CourseError: the course map cannot be used.
    """

    def __init__(self, config: Any, options: ServeOptions) -> None:
        self.config, self.options = config, options
        ros2 = config.ros2
        self.car = SimCar.from_config(config, options.chassis, options.seed)
        self._record: IO[str] | None = None
        if options.record is not None:
            try:
                self._record = Path(options.record).open("w")  # noqa: SIM115 - open for the stand-in's life
            except OSError as exc:
                raise BackendError(f"cannot write the record {options.record}: {exc.strerror or exc}") from None
        self._record_lock = threading.Lock()
        self.commands = _Commands()
        self.stop_event = threading.Event()
        self.finished_at: float | None = None
        self.stopped_by: str | None = None
        self.frames_sent = {"raw": 0, "compressed": 0}
        try:
            self.transport = ZenohTransport(options.endpoint, options.mode, ros2.namespace)
        except BaseException:
            if self._record is not None:
                self._record.close()
            raise
        t = self.transport
        self._raw = t.publisher(ros2.image_topic, m.IMAGE, reliable=False)
        self._compressed = t.publisher(ros2.image_topic.rstrip("/") + "/compressed", m.COMPRESSED_IMAGE, reliable=False)
        self._odom = t.publisher(ros2.odom_topic, m.ODOMETRY, reliable=False) if ros2.odom_topic else None
        self._status = t.key_publisher(ros2.roverbt_key(STATUS_KEY), reliable=True)
        self._cmd = t.subscribe(ros2.cmd_vel_topic, m.TWIST, self._on_twist)
        self._stepper = SimStepper(self.car, self.stop_event, period_s=0.005)

    # ---- inputs ------------------------------------------------------------------------------------------------

    def _on_twist(self, payload: bytes) -> None:
        arrived = time.time()
        try:
            command = m.twist_velocity(payload)
        except m.MessageError:
            with self.commands.lock:
                self.commands.bad += 1
            return
        self.car.chassis.drive(*command)
        with self.commands.lock:
            self.commands.received += 1
            self.commands.last, self.commands.last_at = command, arrived
        self._write({"t": round(arrived, 6), "command": [round(c, 5) for c in command]})

    # ---- outputs -----------------------------------------------------------------------------------------------

    def _camera_loop(self) -> None:
        period = 1.0 / self.options.fps
        quality = self.config.ros2.jpeg_quality
        next_at = time.monotonic()
        while not self.stop_event.is_set():
            delay = next_at - time.monotonic()
            if delay > 0 and self.stop_event.wait(delay):
                break
            next_at = max(next_at + period, time.monotonic() - period)
            want_raw, want_jpeg = self._raw.matching, self._compressed.matching
            if not (want_raw or want_jpeg):
                continue
            frame = self.car.render()
            stamp = time.time()
            if want_raw:
                self._raw.put(m.image(frame, stamp, "depth_cam_rgb"))
                self.frames_sent["raw"] += 1
            if want_jpeg:
                self._compressed.put(m.compressed_image(frame, stamp, "depth_cam_rgb", "jpeg", quality))
                self.frames_sent["compressed"] += 1

    def _telemetry_loop(self) -> None:
        """Odometry at 50 Hz, the status at 10 Hz, the true pose into the record at 10 Hz; the course's end."""
        tick = 0
        per_status = round(ODOM_HZ / STATUS_HZ)
        per_truth = round(ODOM_HZ / RECORD_TRUTH_HZ)
        while not self.stop_event.wait(1.0 / ODOM_HZ):
            tick += 1
            v = self.car.vehicle
            if self._odom is not None:
                self._odom.put(m.odometry(self.car.odometry, (v.vx, v.vy, v.wz), time.time()))
            laps = self.options.laps
            if laps is not None and self.finished_at is None and self.car.metrics.laps >= laps:
                self.finished_at = time.monotonic()
            if tick % per_status == 0 or (self.finished_at is not None and tick % 5 == 0):
                self._status.put(json.dumps(self.status()).encode())
            if tick % per_truth == 0:
                self._write({"t": round(time.time(), 6), "truth": self.car.truth()})

    def status(self) -> dict[str, Any]:
        """What the stand-in publishes on its status key (and its summary starts from)."""
        metrics = self.car.metrics
        with self.commands.lock:
            command = self.commands.last
        return {"t": round(time.time(), 3), "sim_time_s": round(self.car.time, 3), "laps": metrics.laps,
                "lap_fraction": round(metrics.lap_fraction, 4), "departures": metrics.departures,
                "cross_track_rms_m": round(metrics.cross_track_rms, 4),
                "cross_track_max_m": round(metrics.cross_track_max, 4), "distance_m": round(metrics.distance_m, 3),
                "speed_m_s": round(self.car.vehicle.speed, 4), "command": list(command),
                "finished": self.finished_at is not None}

    # ---- running -----------------------------------------------------------------------------------------------

    def serve(self) -> dict[str, Any]:
        """Serves until the duration, the course's end (and the car stopped), or Ctrl-C / SIGTERM; returns the
        summary. The car keeps its last command all along, as the robot's controller does."""
        threads = [self._stepper, threading.Thread(target=self._camera_loop, name="sim-camera", daemon=True),
                   threading.Thread(target=self._telemetry_loop, name="sim-telemetry", daemon=True)]
        for t in threads:
            t.start()
        started = time.monotonic()
        try:
            while not self.stop_event.wait(0.02):
                now = time.monotonic()
                if self.options.duration_s is not None and now - started >= self.options.duration_s:
                    break
                if self.finished_at is not None:
                    if self._stopped():
                        self.stopped_by = "the controller"
                        break
                    if now - self.finished_at > self.options.linger_s:
                        self.car.chassis.stop()
                        self.stopped_by = f"the stand-in ({self.options.linger_s:g} s after the course was done)"
                        break
        except KeyboardInterrupt:
            pass
        finally:
            self.stop_event.set()
            for t in threads:
                t.join(timeout=1.0)
        return self.summary()

    def _stopped(self) -> bool:
        with self.commands.lock:
            last = self.commands.last
        return not any(last) and self.car.vehicle.speed < STOPPED_SPEED_M_S

    def summary(self) -> dict[str, Any]:
        out = self.status()
        out.pop("t")
        with self.commands.lock:
            out.update({"twists_received": self.commands.received, "bad_twists": self.commands.bad})
        out.update({"frames_sent": dict(self.frames_sent), "stopped": self._stopped(), "stopped_by": self.stopped_by,
                    "truth": self.car.truth()})
        return out

    def close(self) -> None:
        self.stop_event.set()
        self._cmd.close()
        self.transport.close()
        summary = self.summary()
        self._write({"t": round(time.time(), 6), "summary": summary})
        with self._record_lock:
            if self._record is not None:
                self._record.close()
                self._record = None

    def _write(self, line: dict[str, Any]) -> None:
        with self._record_lock:
            if self._record is not None:
                self._record.write(json.dumps(line) + "\n")
                self._record.flush()

    def __enter__(self) -> StandInRobot:
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()
