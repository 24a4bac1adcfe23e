"""``--backend serial``: the JetRover controller board on a serial port (or ``roverbt board emulate``'s pty).

The chassis, odometry (the commanded velocity, integrated), buzzer, bus servos, battery and IMU go over one
:class:`~roverbt.hardware.serial.link.SerialLink`. The camera is ``--camera`` when given; otherwise the
simulator's, on a simulated car that moves by the wheel speeds sent to the board (so a run against the
emulator sees the road its commands would have driven).

The board holds its last motor set-point forever, so a stop frame is sent when the backend opens (a run
that died before may have left one), whenever the host watchdog or a failure stops the chassis, and when it
closes. A serial error or a board that stops reporting ends the run (a backend thread raises); the link never
reconnects by itself, so motion cannot resume without a new run.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from roverbt.hardware.backends import (
    BackendRequest,
    BackendSpec,
    ChassisUnreachableError,
    OpenBackend,
)
from roverbt.hardware.protocols import Camera
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.devices import (
    CommandedOdometry,
    SerialBattery,
    SerialBuzzer,
    SerialChassis,
    SerialImu,
    SerialServos,
)
from roverbt.hardware.serial.link import BoardOpenError, SerialLink, open_port
from roverbt.hardware.serial.wheels import chassis_velocity


class BoardLinkError(RuntimeError):
    """The board stopped answering during a run (the port is still there: the stop frame was sent)."""


def connect(path: str, config: Any) -> SerialLink:
    """Opens the board's port, starts the link and waits for the board's first report.

    Args:
        config: the ``serial`` section.

    Raises:
        BoardOpenError: the port cannot be opened, or nothing (or nothing the board would send) comes back.
    """
    port = open_port(path, config.baud, config.write_timeout_s)
    link = SerialLink(port, path, queue_limit=config.queue_limit).start()
    link.send("motors", p.stop_motors_frame())  # a run that died before may have left a set-point
    link.flush(config.answer_timeout_s)
    if not link.wait_for_report(config.answer_timeout_s):
        error = link.error
        link.close()
        if error is not None:
            raise BoardOpenError(f"{error}: check the cable and the port")
        if link.bytes_read:
            raise BoardOpenError(f"{path} sends data, but not the board's frames ({link.bytes_read} bytes in "
                                 f"{config.answer_timeout_s:g} s): is this the controller board's port, at "
                                 f"{config.baud} baud?")
        raise BoardOpenError(f"the board on {path} does not answer (no report in {config.answer_timeout_s:g} s): "
                             "is it switched on, and is this its port?")
    return link


class BoardMonitor(threading.Thread):
    """Ends the run (raises from :meth:`run`) on a serial error or when the board stops reporting."""

    def __init__(self, link: SerialLink, silence_s: float, period_s: float = 0.01) -> None:
        super().__init__(name="board-link", daemon=True)
        self.link, self.silence_s, self.period_s = link, silence_s, period_s
        self.stop_event = threading.Event()

    def run(self) -> None:
        while not self.stop_event.wait(self.period_s):
            if self.link.error is not None:
                raise ChassisUnreachableError(f"{self.link.error}; the stop could not be sent, so the wheels may "
                                              "still turn: switch the board off, check the cable")
            silent = self.link.silent_for(time.monotonic())
            if silent > self.silence_s:
                raise BoardLinkError(f"the board on {self.link.name} stopped answering (no report for "
                                     f"{silent:.2f} s); the stop frame was sent")


def open_serial(request: BackendRequest) -> OpenBackend:
    config = request.config
    path = request.port or config.serial.port
    camera: Camera | None = None
    car = None
    threads: list[threading.Thread] = []
    if request.camera is not None:
        from roverbt.hardware.video_camera import VideoCamera

        camera = VideoCamera(request.camera)
    link = connect(path, config.serial)
    on_wheels = None
    if camera is None:
        from roverbt.hardware.sim.backend import SimCamera, SimCar, SimStepper

        car = SimCar.from_config(config, request.chassis, request.seed)
        camera = SimCamera(car, request.now)
        stepper = SimStepper(car, threading.Event())
        threads.append(stepper)

        def on_wheels(rps: dict[int, float], steering: int | None) -> None:
            car.chassis.drive(*chassis_velocity(request.chassis, rps, steering))

    odometry = CommandedOdometry(request.now)
    chassis = SerialChassis(link, request.chassis, odometry, config.serial.steering_duration_ms, on_wheels)
    monitor = BoardMonitor(link, config.serial.silence_s)
    threads.append(monitor)
    devices = {"chassis": chassis, "odometry": odometry, "buzzer": SerialBuzzer(link), "servos": SerialServos(link),
               "battery": SerialBattery(link), "imu": SerialImu(link)}

    def close() -> None:
        monitor.stop_event.set()
        for t in threads:
            stop = getattr(t, "stop_event", None)
            if stop is not None:
                stop.set()
        link.close(p.stop_motors_frame())
        camera.close()

    def summary() -> dict[str, Any]:
        out: dict[str, Any] = {"port": path, "frames_sent": link.frames_written, "reports": link.reports,
                               "battery_v": None if link.battery_mv is None else link.battery_mv / 1000,
                               "crc_errors": link.parser.crc_errors, "dropped_frames": link.dropped}
        if car is not None:
            out["sim_distance_m"] = round(car.metrics.distance_m, 3)
            out["sim_departures"] = car.metrics.departures
        return out

    return OpenBackend(devices, camera, tuple(threads), close, summary)


BACKEND = BackendSpec("serial", "the JetRover controller board on a serial port (--port, default /dev/rrc)",
                      open_serial)

__all__ = ["BACKEND", "BoardLinkError", "BoardMonitor", "BoardOpenError", "connect", "open_serial"]
