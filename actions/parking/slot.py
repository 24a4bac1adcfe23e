"""Finding the slot: the park sign's sightings placed by odometry, the drive to the manoeuvre's start.

Positions are in the odometry frame (where the run started): the park sign's sightings are placed
there by the odometry pose at each sighting, so the slot's target pose comes from perception, odometry
and the course map's prior (where the slot lies from its sign) only; ground truth is never read.
"""

from __future__ import annotations

import math

import numpy as np
import py_trees
from py_trees.common import Access, Status

from roverbt.actions.lane_following import LineChoice
from roverbt.actions.odometry import OdometryHistory
from roverbt.actions.parking import keys as parking_keys
from roverbt.actions.parking.config import ParkingConfig
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.course import SlotPrior
from roverbt.common.geometry import compose
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot

MAX_ODOMETRY_LAG_S = 0.05  # a sighting is placed by an odometry pose at most this far from its frame's time
PROGRESS_M = 0.02  # the car counts as nearing the manoeuvre start when it gains this much


class LocateParkSign(py_trees.behaviour.Behaviour):
    """Averages the park sign's sightings into its foot position in the odom frame; SUCCESS once it has enough.

    Writes ``/parking/sign``. RUNNING while sightings accumulate (it does not move the car).
    """

    def __init__(self, config: ParkingConfig, name: str = "Locate park sign") -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PARK_SIGN, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=parking_keys.PARKING_SIGN.path, access=Access.WRITE)
        self._points: list[tuple[float, float]] = []
        self._last_stamp: float | None = None
        self._odometry = OdometryHistory(61)

    def initialise(self) -> None:
        self._points = []
        self._last_stamp = None
        self._odometry = OdometryHistory(61)

    def update(self) -> Status:
        sighting, odom = keys.read(self.bb, keys.PARK_SIGN), keys.read(self.bb, keys.ODOMETRY)
        if odom is not None:
            self._odometry.add(odom.stamp, odom.value)
        if sighting is not None and sighting.value is not None and sighting.stamp != self._last_stamp \
                and self._odometry.poses:
            # Place the sighting by the odometry pose nearest to the frame's time (the same tick in lockstep).
            stamp, pose = self._odometry.nearest(sighting.stamp)
            if abs(stamp - sighting.stamp) <= MAX_ODOMETRY_LAG_S:
                self._last_stamp = sighting.stamp
                x, y, _ = compose(pose, (sighting.value.x_m, sighting.value.y_m, 0.0))
                self._points.append((x, y))
        n = len(self._points)
        self.feedback_message = f"{n}/{self.config.sightings} sightings"
        if n < self.config.sightings:
            return Status.RUNNING
        pts = np.array(self._points)
        # The median keeps one bad sighting (a half-hidden sign) from moving the estimate.
        foot = (float(np.median(pts[:, 0])), float(np.median(pts[:, 1])))
        self.bb.set(parking_keys.PARKING_SIGN.path, Stamped(foot, odom.stamp), overwrite=True)
        return Status.SUCCESS


class ReachManoeuvreStart(py_trees.behaviour.Behaviour):
    """RUNNING until the car is the approach distance before the slot along the road, then writes ``/parking/slot``.

    The slot lies at the course map's offset from the sign (its prior); the sign itself was found by perception.

    The road's direction at the slot is the car's odometry heading plus the lane's heading, averaged
    over the last lane observations (the car is on the straight beside the slot by then).

    FAILURE when the car has come no nearer to the start for ``config.approach_stall_s`` (the lane follower
    beside it has lost the line and holds the car stopped): the parking gives up instead of waiting forever.

    Args:
        approach_m: where the manoeuvre starts, before the slot's centre (None: the config's for the slot kind).
        choice: the line the lane follower beside it follows, so the road's direction is measured along it.
    """

    def __init__(self, config: ParkingConfig, prior: SlotPrior, clock: Clock, approach_m: float | None = None,
                 choice: LineChoice | None = None, name: str = "Reach manoeuvre start") -> None:
        super().__init__(name)
        self.config, self.clock, self.choice = config, clock, choice
        self.offset = prior.from_sign
        default = config.parallel_approach_m if prior.kind == "parallel" else config.perpendicular_approach_m
        self.approach = default if approach_m is None else approach_m
        self.bb = self.attach_blackboard_client(name=name)
        for key in (parking_keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=parking_keys.PARKING_SLOT.path, access=Access.WRITE)
        self._headings: list[float] = []
        self._best = math.inf
        self._best_at = 0.0

    def initialise(self) -> None:
        self._headings = []
        self._best = math.inf
        self._best_at = self.clock.now()

    def _stalled(self, to_go: float | None) -> bool:
        """Whether the car has come no nearer (by ``PROGRESS_M``) to the start for the stall time."""
        now = self.clock.now()
        if to_go is not None and to_go < self._best - PROGRESS_M:
            self._best, self._best_at = to_go, now
        return now - self._best_at >= self.config.approach_stall_s

    def update(self) -> Status:
        foot, odom, lane = (keys.read(self.bb, k) for k in (parking_keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE))
        if foot is None or odom is None:
            self.feedback_message = "no sign position or odometry"
            return Status.FAILURE
        estimate = None if lane is None else lane.value
        if estimate is not None and self.choice is not None:
            estimate = self.choice.select(estimate)
        if estimate is not None and estimate.found:
            self._headings.append(odom.value[2] + estimate.heading_rad)
            self._headings = self._headings[-self.config.road_direction_ticks:]
        to_go = None
        if self._headings:
            road = math.atan2(np.mean(np.sin(self._headings)), np.mean(np.cos(self._headings)))
            along = math.cos(road) * (odom.value[0] - foot.value[0]) + math.sin(road) * (odom.value[1] - foot.value[1])
            to_go = self.offset[0] - self.approach - along
            self.feedback_message = f"{to_go:+.2f} m to the manoeuvre start"
        if self._stalled(to_go):
            self.feedback_message = (f"no progress to the manoeuvre start for {self.config.approach_stall_s:.0f} s "
                                     "(lane lost?): give up")
            return Status.FAILURE
        if to_go is None or to_go > 0 or len(self._headings) < self.config.road_direction_ticks:
            return Status.RUNNING
        slot = compose((foot.value[0], foot.value[1], road), (self.offset[0], self.offset[1], 0.0))
        self.bb.set(parking_keys.PARKING_SLOT.path, Stamped(slot, odom.stamp), overwrite=True)
        return Status.SUCCESS


class SettleStopped(py_trees.behaviour.Behaviour):
    """Holds the chassis stopped for ``duration_s`` (the car comes to rest before a manoeuvre is planned)."""

    def __init__(self, robot: Robot, clock: Clock, duration_s: float = 0.5, name: str = "Stop and settle") -> None:
        super().__init__(name)
        self.robot, self.clock, self.duration_s = robot, clock, duration_s
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.clock.now() + self.duration_s

    def update(self) -> Status:
        self.robot.stop(self)
        return Status.SUCCESS if self.clock.now() >= self._until else Status.RUNNING
