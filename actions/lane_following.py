"""Following the lane line: pure pursuit on the lane centre estimated in metres, and braking when it is lost."""

from __future__ import annotations

import math
from dataclasses import dataclass

import py_trees
from py_trees.common import Access, Status

from roverbt.common import keys
from roverbt.common.chassis_geometry import geometry
from roverbt.common.clock import Clock
from roverbt.hardware.robot import Robot
from roverbt.perception.lane_estimate import LaneEstimate


def pivot_x(kind: str) -> float:
    """Body-frame x of the point the chassis turns about: the rear axle for Ackermann, the centre otherwise."""
    return -geometry(kind).wheelbase_m / 2 if kind == "ackermann" else 0.0


def pure_pursuit_curvature(target: tuple[float, float], pivot: float) -> float:
    """Curvature of the arc from the pivot, tangent to the heading, through ``target`` (car frame)."""
    dx, dy = target[0] - pivot, target[1]
    d2 = dx * dx + dy * dy
    return 0.0 if d2 < 1e-9 else 2.0 * dy / d2


MAX_SPEED_M_S = 0.6  # the fastest a JetRover chassis is driven


@dataclass(frozen=True)
class LaneKeepingConfig:
    """Lane keeping control.

    Attributes:
        speed_m_s: cruising speed when the line is seen in every band (the vendor drives at 0.15).
        weak_speed_fraction: speed fraction when the line is seen in the weakest way (only the far band).
        lookahead_m: pure-pursuit look-ahead distance from the car's pivot to the target on the lane centre.
        line_offset_m: where the followed line lies, left of the lane centre (half the lane width).
        stale_after_s: a lane observation older than this counts as no observation.
        lost_timeout_s: after the line was last seen, the car brakes to a standstill within this time.
        max_yaw_rate: |wz| limit of the lane-following command, rad/s (the vendor's is 0.8 at 0.15 m/s).
    """

    speed_m_s: float = 0.25
    weak_speed_fraction: float = 0.4
    lookahead_m: float = 0.30
    line_offset_m: float = 0.18
    stale_after_s: float = 0.25
    lost_timeout_s: float = 0.6
    max_yaw_rate: float = 1.5

    def __post_init__(self) -> None:
        if not 0.0 < self.speed_m_s <= MAX_SPEED_M_S:
            raise ValueError(f"lane_keeping.speed_m_s {self.speed_m_s} must be greater than 0 and not above the "
                             f"chassis limit of {MAX_SPEED_M_S} m/s")


class LineChoice:
    """Which line to follow where the bands see more than one: a branch's line leaving or joining the road's.

    ``prefer`` is ``"left"`` (per band, the left-most line: the road's own edge line, which a branch leaving or
    joining from the right never crosses), ``"right"`` (per band, the right-most line: into a branch that leaves
    to the right, and along it until it joins the road again), or ``"vendor"`` (each band's largest blob). One
    choice is shared by the behaviours that drive along the lane in a tree.
    """

    def __init__(self, prefer: str = "left") -> None:
        self.prefer = prefer

    def select(self, lane: LaneEstimate) -> LaneEstimate:
        """The observation with its line fitted through the chosen blob of each band."""
        if self.prefer == "vendor" or not lane.forked:
            return lane
        pick = (lambda band: band[0]) if self.prefer == "left" else (lambda band: band[-1])
        return lane.through([pick(band) if band else None for band in lane.candidates_m])


class FollowLane(py_trees.behaviour.Behaviour):
    """Drives along the lane centre, the followed line ``line_offset_m`` to its left.

    Speed falls from ``speed_m_s`` towards ``weak_speed_fraction`` of it as fewer ROI bands see the line
    (subclasses cap it further in :meth:`speed_cap`). Always RUNNING while it has a lane estimate; FAILURE when
    the blackboard has none.

    Args:
        choice: which line to follow where a band sees several (None: the vendor's, each band's largest).
    """

    def __init__(self, robot: Robot, clock: Clock, config: LaneKeepingConfig, name: str = "Follow lane",
                 choice: LineChoice | None = None) -> None:
        super().__init__(name)
        self.robot = robot
        self.clock = clock
        self.config = config
        self.choice = choice
        self.pivot = pivot_x(robot.kind)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.LANE.path, access=Access.READ)

    def speed_cap(self) -> float | None:
        """The most this behaviour lets the car drive now, m/s (None: the config's speed alone)."""
        return None

    def update(self) -> Status:
        obs = keys.read(self.bb, keys.LANE)
        lane = None if obs is None else obs.value
        if lane is not None and self.choice is not None:
            lane = self.choice.select(lane)
        cfg = self.config
        target = None if lane is None else lane.centre_point(self.pivot + cfg.lookahead_m, cfg.line_offset_m)
        if target is None:
            self.feedback_message = "no lane estimate"
            return Status.FAILURE
        fraction = cfg.weak_speed_fraction + (1.0 - cfg.weak_speed_fraction) * lane.strength
        v = cfg.speed_m_s * fraction
        cap = self.speed_cap()
        if cap is not None:
            v = min(v, max(0.0, cap))
        if v <= 1e-3:
            self.robot.stop(self)
            self.feedback_message = "held at 0"
            return Status.RUNNING
        wz = v * pure_pursuit_curvature(target, self.pivot)
        wz = max(-cfg.max_yaw_rate, min(cfg.max_yaw_rate, wz))
        self.robot.drive(self, v, 0.0, wz)
        self.feedback_message = f"v={v:.2f} wz={wz:+.2f}"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)


class BrakeToStop(py_trees.behaviour.Behaviour):
    """Slows the last command linearly to zero over ``lost_timeout_s`` from when the line was last seen.

    RUNNING while the car still moves, SUCCESS once the command is zero.
    """

    def __init__(self, robot: Robot, clock: Clock, config: LaneKeepingConfig, name: str = "Brake to stop") -> None:
        super().__init__(name)
        self.robot = robot
        self.clock = clock
        self.config = config
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.LANE.path, access=Access.READ)
        self._start: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def initialise(self) -> None:
        # Not last_command: the preempted follower has just released (zeroed) it in this same tick.
        self._start = self.robot.last_motion

    def update(self) -> Status:
        obs = keys.read(self.bb, keys.LANE)
        last_seen = None if obs is None else obs.value.last_seen
        if last_seen is None:
            remaining = 0.0
        else:
            remaining = 1.0 - (self.clock.now() - last_seen) / self.config.lost_timeout_s
        k = max(0.0, min(1.0, remaining))
        vx, vy, wz = (c * k for c in self._start)
        if k <= 0.0 or math.hypot(vx, vy) < 1e-3:
            self.robot.stop(self)
            self.feedback_message = "stopped"
            return Status.SUCCESS
        self.robot.drive(self, vx, vy, wz)
        self.feedback_message = f"{k:.0%} of last speed"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)
