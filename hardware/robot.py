"""The robot as the trees see it: its devices, and who owns each actuator now."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from roverbt.hardware.protocols import Battery, Buzzer, Chassis, Imu, Odometry, Servos


class MissingDeviceError(ValueError):
    """A mode needs a device the backend does not have."""


class Robot:
    """What actions command: the chassis and whichever other devices the backend has.

    Ownership is per actuator: the behaviour that commanded an actuator last owns it. A behaviour that
    is terminated releases what it still owns (the chassis stops, the buzzer falls silent, servos hold),
    so a preempting behaviour's command in the same tick is not undone.

    Args:
        chassis: the velocity interface (already wrapped by the watchdog in real runs).
        kind: chassis type, ``mecanum``, ``ackermann`` or ``tank``; controllers adapt their law to it.
        odometry, buzzer, servos, battery, imu: the other devices, None where the backend has none.
        has_camera: the backend delivers camera frames.

    Attributes:
        last_command: the latest (vx, vy, wz) a behaviour sent.
        last_motion: the latest non-zero command (what a braking behaviour slows down from).
        on_event: called with each buzzer and servo command as a dict (``device`` and its arguments): a
            recorder's tap, or None.
    """

    def __init__(self, chassis: Chassis, kind: str = "mecanum", *, odometry: Odometry | None = None,
                 buzzer: Buzzer | None = None, servos: Servos | None = None, battery: Battery | None = None,
                 imu: Imu | None = None, has_camera: bool = True) -> None:
        self.chassis = chassis
        self.kind = kind
        self.odometry = odometry
        self.buzzer = buzzer
        self.servos = servos
        self.battery = battery
        self.imu = imu
        self.has_camera = has_camera
        self.owners: dict[str, Any] = {}
        self.last_command: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.last_motion: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.on_event: Callable[[dict[str, Any]], None] | None = None

    @classmethod
    def from_devices(cls, chassis: Chassis, kind: str, devices: Mapping[str, Any], has_camera: bool = True) -> Robot:
        """A robot on ``chassis`` (e.g. the watchdog over the backend's) with a backend's other devices by name."""
        return cls(chassis, kind, odometry=devices.get("odometry"), buzzer=devices.get("buzzer"),
                   servos=devices.get("servos"), battery=devices.get("battery"), imu=devices.get("imu"),
                   has_camera=has_camera)

    @property
    def devices(self) -> frozenset[str]:
        """The names of the devices this robot has."""
        present = {"chassis": True, "odometry": self.odometry, "buzzer": self.buzzer, "servos": self.servos,
                   "battery": self.battery, "imu": self.imu, "camera": self.has_camera}
        return frozenset(name for name, device in present.items() if device)

    def require(self, devices: tuple[str, ...], who: str, backend: str) -> None:
        """Raises MissingDeviceError naming every one of ``devices`` this robot lacks."""
        missing = [d for d in devices if d not in self.devices]
        if missing:
            raise MissingDeviceError(f"{who} needs {', '.join(missing)}, which the {backend} backend does not have "
                                     f"(it has {', '.join(sorted(self.devices))})")

    def drive(self, owner: Any, vx: float, vy: float, wz: float) -> None:
        self.owners["chassis"] = owner
        self.last_command = (float(vx), float(vy), float(wz))
        if any(self.last_command):
            self.last_motion = self.last_command
        self.chassis.drive(vx, vy, wz)

    def stop(self, owner: Any) -> None:
        self.owners["chassis"] = owner
        self.last_command = (0.0, 0.0, 0.0)
        self.chassis.stop()

    def sound(self, owner: Any, frequency_hz: float, on_s: float, off_s: float = 0.0, repeat: int = 1) -> None:
        """Sounds the buzzer (see :class:`roverbt.hardware.protocols.Buzzer`)."""
        self.owners["buzzer"] = owner
        self._need(self.buzzer, "buzzer").sound(frequency_hz, on_s, off_s, repeat)
        self._event({"device": "buzzer", "frequency_hz": frequency_hz, "on_s": on_s, "off_s": off_s,
                     "repeat": repeat})

    def silence(self, owner: Any) -> None:
        self.owners["buzzer"] = owner
        self._need(self.buzzer, "buzzer").off()
        self._event({"device": "buzzer", "off": True})

    def move_servos(self, owner: Any, positions: Mapping[int, int], duration_s: float) -> None:
        self.owners["servos"] = owner
        self._need(self.servos, "servos").move(positions, duration_s)
        self._event({"device": "servos", "positions": {str(k): int(v) for k, v in positions.items()},
                     "duration_s": duration_s})

    def _event(self, event: dict[str, Any]) -> None:
        if self.on_event is not None:
            self.on_event(event)

    def release(self, owner: Any) -> None:
        """Cancels what ``owner`` still owns: the chassis stops, the buzzer falls silent (servos hold)."""
        if self.owners.get("chassis") is owner:
            self.stop(None)
        if self.owners.get("buzzer") is owner and self.buzzer is not None:
            self.silence(None)
        if self.owners.get("servos") is owner:
            self.owners["servos"] = None

    @staticmethod
    def _need(device: Any, name: str) -> Any:
        if device is None:
            raise MissingDeviceError(f"this robot has no {name}")
        return device
