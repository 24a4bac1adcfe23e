"""Chassis kinematics for the simulator: Mecanum (vx, vy, wz), Ackermann (bicycle), tank (vx, wz).

Each model turns a commanded body twist into the twist the chassis can actually produce, then a
first-order actuation lag with acceleration limits brings the actual twist towards it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from roverbt.common.chassis_geometry import ChassisGeometry, geometry


@dataclass(frozen=True)
class MotionLimits:
    """Speed, acceleration and lag limits of the simulated chassis (body frame).

    Attributes:
        max_speed: |vx| and |vy| limit, m/s.
        max_yaw_rate: |wz| limit, rad/s.
        max_accel: linear acceleration limit, m/s^2.
        max_yaw_accel: angular acceleration limit, rad/s^2.
        lag_s: time constant of the first-order actuation lag.
        max_steer_rate: Ackermann steering servo rate, rad/s.
    """

    max_speed: float = 0.6
    max_yaw_rate: float = 2.5
    max_accel: float = 1.5
    max_yaw_accel: float = 8.0
    lag_s: float = 0.05
    max_steer_rate: float = math.radians(300.0)


def _approach(current: float, target: float, dt: float, lag: float, max_rate: float) -> float:
    """One step of a first-order lag towards ``target`` whose rate of change is capped at ``max_rate``."""
    rate = (target - current) / max(lag, dt)
    rate = max(-max_rate, min(max_rate, rate))
    nxt = current + rate * dt
    # Never overshoot the target.
    if (target - current) * (target - nxt) < 0:
        nxt = target
    return nxt


def _clamp(v: float, lim: float) -> float:
    return max(-lim, min(lim, v))


@dataclass
class Vehicle:
    """Pose and actual body twist of a simulated car. The pose is the chassis centre (x, y, yaw)."""

    kind: str
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    limits: MotionLimits = field(default_factory=MotionLimits)
    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    steer: float = 0.0  # Ackermann steering angle, rad
    geom: ChassisGeometry = field(init=False)

    def __post_init__(self) -> None:
        self.geom = geometry(self.kind)

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.yaw

    def step(self, cmd: tuple[float, float, float], dt: float) -> None:
        """Advances the car by ``dt`` seconds under the commanded body twist ``cmd`` = (vx, vy, wz)."""
        lim = self.limits
        vx_c, vy_c, wz_c = (float(c) if math.isfinite(c) else 0.0 for c in cmd)
        if self.kind == "ackermann":
            self._step_ackermann(vx_c, wz_c, dt)
        else:
            if self.kind == "tank":
                vy_c = 0.0
            self.vx = _approach(self.vx, _clamp(vx_c, lim.max_speed), dt, lim.lag_s, lim.max_accel)
            self.vy = _approach(self.vy, _clamp(vy_c, lim.max_speed), dt, lim.lag_s, lim.max_accel)
            self.wz = _approach(self.wz, _clamp(wz_c, lim.max_yaw_rate), dt, lim.lag_s, lim.max_yaw_accel)
        self._integrate(dt)

    def _step_ackermann(self, v_c: float, wz_c: float, dt: float) -> None:
        lim = self.limits
        length = self.geom.wheelbase_m
        v_c = _clamp(v_c, lim.max_speed)
        if abs(v_c) > 1e-3:
            steer_c = math.atan(length * wz_c / v_c)
        else:
            steer_c = self.steer  # the servo holds its angle while the car stands
        steer_c = _clamp(steer_c, self.geom.max_steer_rad)
        self.steer = _approach(self.steer, steer_c, dt, lim.lag_s, lim.max_steer_rate)
        v = _approach(self.vx, v_c, dt, lim.lag_s, lim.max_accel)
        self.vx = v
        self.wz = v * math.tan(self.steer) / length
        # The rear axle (at -L/2) has no sideways slip, so the centre moves sideways at wz * L/2.
        self.vy = self.wz * length / 2

    def _integrate(self, dt: float) -> None:
        mid = self.yaw + 0.5 * self.wz * dt
        c, s = math.cos(mid), math.sin(mid)
        self.x += (self.vx * c - self.vy * s) * dt
        self.y += (self.vx * s + self.vy * c) * dt
        self.yaw = math.atan2(math.sin(self.yaw + self.wz * dt), math.cos(self.yaw + self.wz * dt))

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)
