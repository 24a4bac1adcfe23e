"""The crosswalk ahead: its sightings placed by odometry, the slow zone over it, and the stop before its line.

The detector boxes the zebra's stripes; a box whose bottom is clear of the frame's bottom edge marks the near
edge, which is projected onto the ground and placed in the odometry frame. The median of the sightings stands
for the near edge from then on, also once the edge has left the frame (the car stops closer than the camera
sees). Where the stop line lies before the zebra, and how long the zebra is, come from the course map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.actions.driving.config import SelfDrivingConfig
from roverbt.actions.lane_following import FollowLane, LaneKeepingConfig, LineChoice
from roverbt.actions.odometry import OdometryHistory
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.course import CrosswalkPrior
from roverbt.common.geometry import Pose, compose
from roverbt.common.road_classes import CROSSWALK
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot

SAME_CROSSWALK_M = 0.3  # sightings farther than this from the estimate are of another crosswalk (or wrong)
FORGET_BEHIND_M = 0.5  # the estimate is dropped once the rear bumper is this far past the far edge


@dataclass(frozen=True)
class CrosswalkAhead:
    """Where the crosswalk is now, along the road from the car's bumpers.

    Attributes:
        near_edge_m: from the front bumper to the zebra's near edge (negative once the bumper is over it).
        stop_line_m: from the front bumper to the stop line's near edge.
        clear_m: how far the rear bumper still has to go to be past the zebra's far edge (<= 0: past it).
        sightings: how many sightings placed it.
    """

    near_edge_m: float
    stop_line_m: float
    clear_m: float
    sightings: int

    def summary(self) -> dict[str, Any]:
        return {"near_edge_m": round(self.near_edge_m, 3), "stop_line_m": round(self.stop_line_m, 3),
                "clear_m": round(self.clear_m, 3), "sightings": self.sightings}


class TrackCrosswalk(py_trees.behaviour.Behaviour):
    """Places the crosswalk ahead from its sightings and odometry; writes ``/driving/crosswalk`` every tick.

    Always SUCCESS (it moves nothing); the value is None until ``crosswalk_sightings`` sightings agree, and
    again once the car is past the crosswalk.

    Args:
        prior: the crosswalk's length and stop-line offset (course map).
        half_length_m: from the chassis centre to either bumper.
        frame_height: the camera frame's height in pixels (boxes cut off by its bottom are not sightings).
    """

    def __init__(self, config: SelfDrivingConfig, prior: CrosswalkPrior, half_length_m: float, frame_height: int,
                 name: str = "Track crosswalk") -> None:
        super().__init__(name)
        self.config, self.prior, self.half = config, prior, half_length_m
        self.bottom_limit = frame_height - config.crosswalk_edge_px
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.OBJECTS, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=driving_keys.CROSSWALK.path, access=Access.WRITE)
        self._points: list[tuple[float, float]] = []
        self._odometry = OdometryHistory(31)
        self._last_stamp: float | None = None

    def update(self) -> Status:
        odom = keys.read(self.bb, keys.ODOMETRY)
        if odom is None:
            self.bb.set(driving_keys.CROSSWALK.path, Stamped(None, 0.0), overwrite=True)
            self.feedback_message = "no odometry"
            return Status.SUCCESS
        self._odometry.add(odom.stamp, odom.value)
        objects = keys.read(self.bb, keys.OBJECTS)
        if objects is not None and objects.stamp != self._last_stamp:
            self._last_stamp = objects.stamp
            self._add_sighting(objects.value or [], objects.stamp, odom.value)
        ahead = self._ahead(odom.value)
        if ahead is not None and ahead.clear_m < -FORGET_BEHIND_M:
            self._points, ahead = [], None
        self.bb.set(driving_keys.CROSSWALK.path, Stamped(ahead, odom.stamp), overwrite=True)
        self.feedback_message = "none ahead" if ahead is None else (
            f"stop line {ahead.stop_line_m:+.2f} m, zebra {ahead.near_edge_m:+.2f} m ({ahead.sightings} sightings)")
        return Status.SUCCESS

    def _add_sighting(self, detections: list, stamp: float, now: Pose) -> None:
        seen = [d for d in detections if d.name == CROSSWALK and d.ground is not None and d.box[3] <= self.bottom_limit]
        if not seen:
            return
        nearest = min(seen, key=lambda d: d.ground[0])
        _, pose = self._odometry.nearest(stamp)
        x, y, _ = compose(pose, (nearest.ground[0], nearest.ground[1], 0.0))
        if self._points:
            mx, my = np.median(np.array(self._points), axis=0)
            if math.hypot(x - mx, y - my) > SAME_CROSSWALK_M:
                if len(self._points) >= self.config.crosswalk_sightings:
                    return  # an odd sighting of the crosswalk already placed
                self._points = []
        self._points = [*self._points[-19:], (x, y)]

    def _ahead(self, pose: Pose) -> CrosswalkAhead | None:
        if len(self._points) < self.config.crosswalk_sightings:
            return None
        mx, my = np.median(np.array(self._points), axis=0)
        along = math.cos(pose[2]) * (mx - pose[0]) + math.sin(pose[2]) * (my - pose[1])
        near = along - self.half
        return CrosswalkAhead(near, near - self.prior.stop_line_before, along + self.prior.length + self.half,
                              len(self._points))


class StopBeforeLine(FollowLane):
    """Follows the lane and brings the front bumper to rest ``stop_margin_m`` before the stop line, then holds it
    there (RUNNING); FAILURE when there is no lane estimate. The approach slows in proportion to what is left."""

    def __init__(self, robot: Robot, clock: Clock, lane: LaneKeepingConfig, config: SelfDrivingConfig,
                 choice: LineChoice | None = None, name: str = "Stop before the line") -> None:
        super().__init__(robot, clock, lane, name, choice)
        self.driving = config
        self.bb.register_key(key=driving_keys.CROSSWALK.path, access=Access.READ)
        self.arrived = False

    def initialise(self) -> None:
        self.arrived = False

    def speed_cap(self) -> float | None:
        ahead = keys.read(self.bb, driving_keys.CROSSWALK)
        if self.arrived or ahead is None or ahead.value is None:
            return 0.0
        to_go = ahead.value.stop_line_m - self.driving.stop_margin_m
        if to_go <= 0.005:
            self.arrived = True  # held from here on: the estimate's jitter must not creep the car on
            return 0.0
        return min(self.driving.slow_speed_m_s, 0.015 + self.driving.stop_gain * to_go)
