"""The robot as the trees see it: a chassis plus who currently owns its motion."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from roverbt.hardware.protocols import Chassis


@dataclass
class Robot:
    """What actions command.

    Attributes:
        chassis: the velocity interface (already wrapped by the watchdog in real runs).
        kind: chassis type, ``mecanum``, ``ackermann`` or ``tank``; controllers adapt their law to it.
        last_command: the latest (vx, vy, wz) a behaviour sent.
        last_motion: the latest non-zero command (what a braking behaviour slows down from).
        motion_owner: the behaviour that sent the latest drive command. A behaviour that is
            terminated stops the chassis only if it still owns the motion, so a preempting
            behaviour's command in the same tick is not undone.
    """

    chassis: Chassis
    kind: str = "mecanum"
    motion_owner: Any = None
    last_command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    last_motion: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def drive(self, owner: Any, vx: float, vy: float, wz: float) -> None:
        self.motion_owner = owner
        self.last_command = (float(vx), float(vy), float(wz))
        if any(self.last_command):
            self.last_motion = self.last_command
        self.chassis.drive(vx, vy, wz)

    def stop(self, owner: Any) -> None:
        self.motion_owner = owner
        self.last_command = (0.0, 0.0, 0.0)
        self.chassis.stop()

    def release(self, owner: Any) -> None:
        """Stops the chassis if ``owner`` sent the latest command (a terminated behaviour cancels its motion)."""
        if self.motion_owner is owner:
            self.stop(None)
