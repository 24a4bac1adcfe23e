"""Kinematic models of the three chassis for trajectory optimisation, as CasADi expressions.

Each model's state starts with the pose (x, y, yaw) of its reference point, followed by its velocity
state; its controls are the rates of that velocity state, so acceleration and steering-rate limits
are plain bounds and the commands come out smooth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from roverbt.common.chassis_geometry import ChassisGeometry, geometry


@dataclass(frozen=True)
class PlanLimits:
    """Limits the planner keeps to (gentler than the chassis maxima: parking is slow and precise).

    Attributes:
        max_speed: |v| (and |vy| for Mecanum), m/s.
        max_yaw_rate: |wz| for Mecanum and tank, rad/s.
        max_accel: linear acceleration, m/s^2.
        max_yaw_accel: angular acceleration, rad/s^2.
        max_steer_rate: Ackermann steering rate, rad/s.
        steer_margin: fraction of the steering limit the plan may use (room for feedback).
    """

    max_speed: float = 0.20
    max_yaw_rate: float = 1.0
    max_accel: float = 0.4
    max_yaw_accel: float = 2.0
    max_steer_rate: float = math.radians(120.0)
    steer_margin: float = 0.9


@dataclass(frozen=True)
class ChassisModel:
    """A chassis as the planner sees it.

    Attributes:
        kind: chassis type.
        state_names: names of the state entries (pose first).
        control_names: names of the controls (rates of the velocity state).
        ref_offset: body x of the reference point from the chassis centre (rear axle for Ackermann).
    """

    kind: str
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    ref_offset: float
    geom: ChassisGeometry

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.control_names)

    def dynamics(self, x: ca.SX, u: ca.SX) -> ca.SX:
        th = x[2]
        if self.kind == "mecanum":
            vx, vy, w = x[3], x[4], x[5]
            return ca.vertcat(vx * ca.cos(th) - vy * ca.sin(th), vx * ca.sin(th) + vy * ca.cos(th), w, u[0], u[1], u[2])
        if self.kind == "tank":
            v, w = x[3], x[4]
            return ca.vertcat(v * ca.cos(th), v * ca.sin(th), w, u[0], u[1])
        v, steer = x[3], x[4]
        return ca.vertcat(v * ca.cos(th), v * ca.sin(th), v * ca.tan(steer) / self.geom.wheelbase_m, u[0], u[1])

    def bounds(self, lim: PlanLimits) -> tuple[list[float], list[float], list[float], list[float]]:
        """(state lower, state upper, control lower, control upper); pose entries are unbounded."""
        inf = math.inf
        if self.kind == "mecanum":
            xs = [lim.max_speed, lim.max_speed, lim.max_yaw_rate]
            us = [lim.max_accel, lim.max_accel, lim.max_yaw_accel]
        elif self.kind == "tank":
            xs = [lim.max_speed, lim.max_yaw_rate]
            us = [lim.max_accel, lim.max_yaw_accel]
        else:
            xs = [lim.max_speed, self.geom.max_steer_rad * lim.steer_margin]
            us = [lim.max_accel, lim.max_steer_rate]
        lo = [-inf, -inf, -inf] + [-v for v in xs]
        hi = [inf, inf, inf] + xs
        return lo, hi, [-v for v in us], us

    def body_twist(self, state) -> tuple[float, float, float]:
        """Chassis-centre body twist (vx, vy, wz) of a numeric state (what the chassis is commanded)."""
        if self.kind == "mecanum":
            return float(state[3]), float(state[4]), float(state[5])
        if self.kind == "tank":
            return float(state[3]), 0.0, float(state[4])
        v, steer = float(state[3]), float(state[4])
        return v, 0.0, v * math.tan(steer) / self.geom.wheelbase_m


def chassis_model(kind: str) -> ChassisModel:
    geom = geometry(kind)
    if kind == "mecanum":
        return ChassisModel(kind, ("x", "y", "yaw", "vx", "vy", "wz"), ("ax", "ay", "aw"), 0.0, geom)
    if kind == "tank":
        return ChassisModel(kind, ("x", "y", "yaw", "v", "wz"), ("a", "aw"), 0.0, geom)
    return ChassisModel(kind, ("x", "y", "yaw", "v", "steer"), ("a", "steer_rate"), -geom.wheelbase_m / 2, geom)
