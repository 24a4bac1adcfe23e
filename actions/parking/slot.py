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
    """

    def __init__(self, config: ParkingConfig, prior: SlotPrior, approach_m: float | None = None,
                 name: str = "Reach manoeuvre start") -> None:
        super().__init__(name)
        self.config = config
        self.offset = prior.from_sign
        default = config.parallel_approach_m if prior.kind == "parallel" else config.perpendicular_approach_m
        self.approach = default if approach_m is None else approach_m
        self.bb = self.attach_blackboard_client(name=name)
        for key in (parking_keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=parking_keys.PARKING_SLOT.path, access=Access.WRITE)
        self._headings: list[float] = []

    def initialise(self) -> None:
        self._headings = []

    def update(self) -> Status:
        foot, odom, lane = (keys.read(self.bb, k) for k in (parking_keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE))
        if foot is None or odom is None:
            self.feedback_message = "no sign position or odometry"
            return Status.FAILURE
        if lane is not None and lane.value.found:
            self._headings.append(odom.value[2] + lane.value.heading_rad)
            self._headings = self._headings[-self.config.road_direction_ticks:]
        if not self._headings:
            return Status.RUNNING
        road = math.atan2(np.mean(np.sin(self._headings)), np.mean(np.cos(self._headings)))
        along = math.cos(road) * (odom.value[0] - foot.value[0]) + math.sin(road) * (odom.value[1] - foot.value[1])
        to_go = self.offset[0] - self.approach - along
        self.feedback_message = f"{to_go:+.2f} m to the manoeuvre start"
        if to_go > 0 or len(self._headings) < self.config.road_direction_ticks:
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
