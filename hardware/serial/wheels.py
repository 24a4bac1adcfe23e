"""Chassis velocity <-> the board's motor speeds (and the Ackermann steering servo), with the vendor geometry.

Motors on the wire are 0-based: index 0 front-left, 1 rear-left, 2 front-right, 3 rear-right; the right-side
motors turn the other way for the same travel, so their speeds are negated. Speeds are output-shaft
revolutions per second: ``rps = v / (pi * wheel_diameter)``.

- Mecanum: ``a = vx -+ vy -+ wz * k`` per wheel with ``k = (wheelbase + track) / 2``.
- Tank: the same with ``vy = 0`` (the track's sprocket diameter scales the speeds).
- Ackermann: the steering angle ``atan(L * wz / v)`` clamped to the limit *keeping its sign* (the vendor's
  clamp turns a hard right into a left), sent to bus servo 9 as ``500 + 1000 * deg / 240``; only the rear
  motors drive, left ``v - wz * track / 2`` and right ``v + wz * track / 2`` at the clamped turn rate.

:func:`wheel_command` maps a command to the wire; :func:`chassis_velocity` is its inverse (what the board's
wheels do with what they were given: the emulator and the simulator's camera run on it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from roverbt.common.chassis_geometry import geometry

MOTORS = (0, 1, 2, 3)
STEERING_SERVO = 9
SERVO_CENTRE = 500
SERVO_UNITS_PER_DEG = 1000.0 / 240.0
MIN_DRIVE_M_S = 1e-4  # below this the Ackermann car stands: the steering servo keeps its angle


@dataclass(frozen=True)
class WheelCommand:
    """What one chassis command becomes on the wire.

    Attributes:
        rps: every motor's speed by wire index.
        steering: the steering servo's position (Ackermann), or None to leave it where it is.
        velocity: the (vx, vy, wz) the chassis will actually do (the Ackermann turn rate after the steering
            limit; vy dropped on a chassis that cannot strafe).
    """

    rps: dict[int, float]
    steering: int | None
    velocity: tuple[float, float, float]


def steering_position(angle_rad: float) -> int:
    """The steering servo's position for a steering angle (positive: to the left)."""
    return round(SERVO_CENTRE + math.degrees(angle_rad) * SERVO_UNITS_PER_DEG)


def steering_angle(position: int) -> float:
    """The steering angle (rad, positive: to the left) of a steering servo position."""
    return math.radians((position - SERVO_CENTRE) / SERVO_UNITS_PER_DEG)


def _rps(speed_m_s: float, diameter_m: float) -> float:
    return speed_m_s / (math.pi * diameter_m)


def wheel_command(kind: str, vx: float, vy: float, wz: float) -> WheelCommand:
    """The motor speeds (and steering) that make chassis ``kind`` drive at (vx, vy, wz).

    Raises:
        ValueError: an unknown chassis type.
    """
    g = geometry(kind)
    if kind == "ackermann":
        if abs(vx) < MIN_DRIVE_M_S:
            return WheelCommand(dict.fromkeys(MOTORS, 0.0), None, (0.0, 0.0, 0.0))
        steer = math.atan(g.wheelbase_m * wz / vx)
        steer = max(-g.max_steer_rad, min(g.max_steer_rad, steer))
        wz = vx * math.tan(steer) / g.wheelbase_m
        left, right = vx - wz * g.track_m / 2, vx + wz * g.track_m / 2
        d = g.wheel_diameter_m
        return WheelCommand({0: 0.0, 1: _rps(left, d), 2: 0.0, 3: -_rps(right, d)}, steering_position(steer),
                            (vx, 0.0, wz))
    if kind == "tank":
        vy = 0.0
    k = (g.wheelbase_m + g.track_m) / 2
    d = g.wheel_diameter_m
    speeds = (vx - vy - wz * k, vx + vy - wz * k, -(vx + vy + wz * k), -(vx - vy + wz * k))
    return WheelCommand({i: _rps(s, d) for i, s in zip(MOTORS, speeds, strict=True)}, None, (vx, vy, wz))


def chassis_velocity(kind: str, rps: Mapping[int, float], steering: int | None = None) -> tuple[float, float, float]:
    """The (vx, vy, wz) of chassis ``kind`` whose motors turn at ``rps`` (missing motors stand).

    Args:
        steering: the steering servo's position (Ackermann; None: straight ahead).
    """
    g = geometry(kind)
    m = [rps.get(i, 0.0) * math.pi * g.wheel_diameter_m for i in MOTORS]
    if kind == "ackermann":
        v = (m[1] - m[3]) / 2
        steer = 0.0 if steering is None else steering_angle(steering)
        return v, 0.0, v * math.tan(steer) / g.wheelbase_m
    a1, a2, a3, a4 = m[0], m[1], -m[2], -m[3]
    k = (g.wheelbase_m + g.track_m) / 2
    vx = (a1 + a2 + a3 + a4) / 4
    vy = 0.0 if kind == "tank" else (-a1 + a2 + a3 - a4) / 4
    return vx, vy, (-a1 - a2 + a3 + a4) / (4 * k)
