"""Feedback laws that track a planned trajectory, one per chassis, from the measured chassis-centre pose.

Mecanum: reference body velocities plus proportional correction of the pose error in all three axes.
Tank and Ackermann: the Kanayama unicycle law on the model's reference point (the rear axle for
Ackermann), with the heading term kept stabilising when the reference reverses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roverbt.common.geometry import Pose, wrap
from roverbt.planning.parking_planner import Trajectory


@dataclass(frozen=True)
class TrackingGains:
    """Gains of the tracking laws.

    Attributes:
        k_along: along-track position gain, 1/s.
        k_lateral: lateral gain (Mecanum: 1/s; unicycle: 1/m^2 scaled by the reference speed).
        k_heading: heading gain (1/s for Mecanum and tank in place; per metre for the unicycle law).
        k_spin: heading gain of a tank turning on the spot, 1/s.
        max_speed: |v| cap of the command, m/s.
        max_yaw_rate: |wz| cap of the command, rad/s.
    """

    k_along: float = 2.0
    k_lateral: float = 30.0
    k_heading: float = 8.0
    k_spin: float = 3.0
    max_speed: float = 0.4
    max_yaw_rate: float = 1.5


def tracking_error(traj: Trajectory, t: float, pose: Pose) -> tuple[float, float, float]:
    """(along, lateral, heading) error of the chassis centre against the reference at ``t``, reference minus actual,
    in the car's frame."""
    ref = traj.centre_pose(traj.state_at(t))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = ref[0] - pose[0], ref[1] - pose[1]
    return c * dx + s * dy, -s * dx + c * dy, wrap(ref[2] - pose[2])


def track(traj: Trajectory, t: float, pose: Pose, gains: TrackingGains | None = None) -> tuple[float, float, float]:
    """The body-twist command (vx, vy, wz) that follows ``traj`` at time ``t`` from chassis-centre ``pose``.

    Past the trajectory's end the reference is its final pose at rest, so the law settles the car on it.
    """
    g = gains or TrackingGains()
    model = traj.model
    state = traj.state_at(t)
    moving = t < traj.duration
    vx_r, vy_r, w_r = model.body_twist(state) if moving else (0.0, 0.0, 0.0)
    if model.kind == "mecanum":
        ex, ey, eth = tracking_error(traj, t, pose)
        c, s = math.cos(eth), math.sin(eth)
        vx = c * vx_r - s * vy_r + g.k_along * ex
        vy = s * vx_r + c * vy_r + g.k_along * ey
        wz = w_r + g.k_heading * eth
        return _cap(vx, vy, wz, g)
    # Unicycle law on the reference point.
    off = model.ref_offset
    ref_pose = (float(state[0]), float(state[1]), float(state[2]))
    me = (pose[0] + off * math.cos(pose[2]), pose[1] + off * math.sin(pose[2]), pose[2])
    c, s = math.cos(me[2]), math.sin(me[2])
    dx, dy = ref_pose[0] - me[0], ref_pose[1] - me[1]
    ex, ey, eth = c * dx + s * dy, -s * dx + c * dy, wrap(ref_pose[2] - me[2])
    v_r = vx_r
    v = v_r * math.cos(eth) + g.k_along * ex
    # A tank can also turn on the spot, so its heading is corrected even where the reference stands still.
    spin = g.k_spin if model.kind == "tank" else 0.0
    wz = w_r + v_r * g.k_lateral * ey + (abs(v_r) * g.k_heading + spin) * math.sin(eth)
    if model.kind == "tank" and not moving:
        wz = g.k_heading * eth
    return _cap(v, 0.0, wz, g)


def _cap(vx: float, vy: float, wz: float, g: TrackingGains) -> tuple[float, float, float]:
    speed = math.hypot(vx, vy)
    if speed > g.max_speed:
        vx, vy = vx * g.max_speed / speed, vy * g.max_speed / speed
    return vx, vy, max(-g.max_yaw_rate, min(g.max_yaw_rate, wz))
