"""The small protocols actions and runners talk to, whatever the backend.

A backend offers the chassis and any of the other devices; a mode names the devices it needs
(``chassis``, ``odometry``, ``buzzer``, ``servos``, ``battery``, ``imu``, ``camera``) and a backend that
lacks one is refused before the tree starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

DEVICE_NAMES = ("chassis", "odometry", "buzzer", "servos", "battery", "imu", "camera")


@runtime_checkable
class Chassis(Protocol):
    """Body-frame velocity interface: +x forward, +y left, +wz counter-clockwise (rad/s)."""

    def drive(self, vx: float, vy: float, wz: float) -> None: ...

    def stop(self) -> None: ...


@runtime_checkable
class Camera(Protocol):
    """A source of RGB uint8 frames."""

    def read(self) -> tuple[np.ndarray | None, float]:
        """Returns the newest frame (or None when there is none) and its capture time in seconds."""
        ...

    def close(self) -> None: ...


@runtime_checkable
class Odometry(Protocol):
    """Wheel odometry: the pose (x, y, yaw) in the odom frame, where the run started."""

    def pose(self) -> tuple[float, float, float]: ...


@runtime_checkable
class Buzzer(Protocol):
    """The board's buzzer: ``repeat`` times ``on_s`` of ``frequency_hz`` then ``off_s`` of silence.

    A new call replaces a pattern still sounding; ``off`` silences it.
    """

    def sound(self, frequency_hz: float, on_s: float, off_s: float = 0.0, repeat: int = 1) -> None: ...

    def off(self) -> None: ...


@runtime_checkable
class Servos(Protocol):
    """Bus servos (arm and camera posture, Ackermann steering): positions 0..1000, centre 500."""

    def move(self, positions: Mapping[int, int], duration_s: float) -> None:
        """Moves each servo id to its position over ``duration_s``."""
        ...

    def positions(self) -> dict[int, int]:
        """The latest commanded position of every servo moved so far."""
        ...


@dataclass(frozen=True)
class ImuReading:
    """Accelerations in m/s^2 and angular rates in rad/s, body frame (x forward, y left, z up)."""

    ax: float
    ay: float
    az: float
    gx: float
    gy: float
    gz: float


@runtime_checkable
class Battery(Protocol):
    def voltage(self) -> float | None:
        """The latest battery voltage, V (None before the first report)."""
        ...


@runtime_checkable
class Imu(Protocol):
    def reading(self) -> ImuReading | None:
        """The latest IMU reading (None before the first report)."""
        ...
