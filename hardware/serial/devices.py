"""The serial backend's devices: chassis, odometry, buzzer, servos, battery and IMU over a :class:`SerialLink`."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping

from roverbt.common.geometry import integrate_twist
from roverbt.hardware.protocols import ImuReading
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.link import MOTORS_CHANNEL, SerialLink
from roverbt.hardware.serial.wheels import STEERING_SERVO, wheel_command

GRAVITY_M_S2 = 9.80665


class CommandedOdometry:
    """The pose from the commanded chassis velocity, integrated exactly between commands (the vendor integrates
    the same at 50 Hz); the odom frame is where the run started.

    Args:
        now: the clock the commands are stamped with.
    """

    def __init__(self, now: Callable[[], float]) -> None:
        self._now = now
        self._lock = threading.Lock()
        self._pose = (0.0, 0.0, 0.0)
        self._velocity = (0.0, 0.0, 0.0)
        self._since = now()

    def command(self, velocity: tuple[float, float, float]) -> None:
        """The chassis drives at ``velocity`` from now on."""
        with self._lock:
            self._advance(self._now())
            self._velocity = velocity

    def pose(self) -> tuple[float, float, float]:
        with self._lock:
            self._advance(self._now())
            return self._pose

    def _advance(self, now: float) -> None:
        dt, self._since = now - self._since, now
        if dt <= 0:
            return
        self._pose = integrate_twist(self._pose, self._velocity, dt)


class SerialChassis:
    """(vx, vy, wz) -> motor speeds (and the Ackermann steering servo) on the wire.

    Args:
        link: the board's link.
        kind: chassis type.
        odometry: told the velocity each command makes.
        steering_ms: the steering servo's move time per new angle.
        on_wheels: called with every (motor speeds, steering position) sent (None: the servo holds).
    """

    def __init__(self, link: SerialLink, kind: str, odometry: CommandedOdometry | None = None,
                 steering_ms: int = 20,
                 on_wheels: Callable[[dict[int, float], int | None], None] | None = None) -> None:
        self.link, self.kind, self.odometry = link, kind, odometry
        self.steering_ms = steering_ms
        self.on_wheels = on_wheels
        self._steering: int | None = None

    def drive(self, vx: float, vy: float, wz: float) -> None:
        command = wheel_command(self.kind, float(vx), float(vy), float(wz))
        if command.steering is not None and command.steering != self._steering:
            self._steering = command.steering
            self.link.send("steering", p.bus_servos_frame(self.steering_ms, {STEERING_SERVO: command.steering}))
        self.link.send(MOTORS_CHANNEL, p.motors_frame(command.rps))
        if self.odometry is not None:
            self.odometry.command(command.velocity)
        if self.on_wheels is not None:
            self.on_wheels(command.rps, self._steering)

    def stop(self) -> None:
        self.link.send(MOTORS_CHANNEL, p.stop_motors_frame())
        if self.odometry is not None:
            self.odometry.command((0.0, 0.0, 0.0))
        if self.on_wheels is not None:
            self.on_wheels({}, self._steering)


class SerialBuzzer:
    def __init__(self, link: SerialLink) -> None:
        self.link = link

    def sound(self, frequency_hz: float, on_s: float, off_s: float = 0.0, repeat: int = 1) -> None:
        self.link.send("buzzer", p.buzzer_frame(round(frequency_hz), round(on_s * 1000), round(off_s * 1000),
                                                int(repeat)))

    def off(self) -> None:
        self.link.send("buzzer", p.buzzer_frame(0, 0, 0, 0))


class SerialServos:
    """Bus servos; the latest commanded position of each is remembered (the board is not asked)."""

    def __init__(self, link: SerialLink) -> None:
        self.link = link
        self._positions: dict[int, int] = {}

    def move(self, positions: Mapping[int, int], duration_s: float) -> None:
        targets = {int(k): int(v) for k, v in positions.items()}
        self._positions.update(targets)
        self.link.send(f"servos:{','.join(map(str, sorted(targets)))}",
                       p.bus_servos_frame(round(duration_s * 1000), targets))

    def positions(self) -> dict[int, int]:
        return dict(self._positions)


class SerialBattery:
    def __init__(self, link: SerialLink) -> None:
        self.link = link

    def voltage(self) -> float | None:
        mv = self.link.battery_mv
        return None if mv is None else mv / 1000.0


class SerialImu:
    """The board's IMU in SI units (its reports are in g and deg/s)."""

    def __init__(self, link: SerialLink) -> None:
        self.link = link

    def reading(self) -> ImuReading | None:
        r = self.link.imu
        if r is None:
            return None
        g, d = GRAVITY_M_S2, math.radians(1.0)
        return ImuReading(r.ax_g * g, r.ay_g * g, r.az_g * g, r.gx_dps * d, r.gy_dps * d, r.gz_dps * d)
