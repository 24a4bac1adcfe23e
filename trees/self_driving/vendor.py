"""The vendor course's own self-driving rules, as the baseline roverbt's tree is measured against.

Its main loop reads pixels (reference/hiwonder-board.md "Vendor self-driving behaviour"): the P controller
steers the right-most lane-band centre (the vendor's left-half bands) towards x = 100 px, Kp 0.01 per pixel,
|wz| <= 0.8, and turns sharply (wz -0.45) when that centre is beyond 150 px; the nearest crosswalk box's centre
below y = 450 px three frames running starts a slow-down (0.10 m/s for the time 0.4 m takes); during it a red
lamp box under 1000 px^2 stops the car until a green one is seen; ten right-sign detections force a 3 s right
turn (the vendor draws a line into the binary image to get it); and it publishes nothing while stopped or when it
sees no lane, so the last command stays in force. It has no watchdog.

Where it parks: the vendor triggers its timed script on a crosswalk beside the parking area (y > 255 px, 176 for
Ackermann); this course has none there, so the script starts where roverbt's parking subtree places the vendor's
script (as ``roverbt run parking --baseline vendor`` does), once a park sign was detected close ahead.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.chassis import StopChassis
from roverbt.actions.driving.signs import WatchParkSign
from roverbt.common import keys
from roverbt.common.chassis_geometry import geometry
from roverbt.common.clock import Clock
from roverbt.common.road_classes import CROSSWALK, LIGHT_STATES
from roverbt.conditions.driving import ParkSignNear
from roverbt.conditions.parking import ParkingFinished
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext
from roverbt.perception.lane import DEFAULT_ROIS
from roverbt.trees.parking.tree import create_parking_subtree

NORMAL_SPEED = 0.15
SLOW_SPEED = 0.10
KP = 0.01
LANE_X_TARGET = 100.0
LANE_X_SHARP = 150.0
SHARP_WZ = -0.45
MAX_WZ = 0.8
CROSSWALK_Y = 450.0
CROSSWALK_FRAMES = 3
SLOW_DOWN_M = 0.4
RED_AREA_PX = 1000.0
RIGHT_HITS = 10
RIGHT_TURN_S = 3.0


def vendor_config(config: Any) -> Any:
    """The configuration the vendor's code runs with: its own lane bands, and no watchdog."""
    return config.replace(lane=dataclasses.replace(config.lane, rois=DEFAULT_ROIS),
                          safety=dataclasses.replace(config.safety, watchdog_timeout_s=1e9))


class VendorMainLoop(py_trees.behaviour.Behaviour):
    """The vendor's per-frame loop; always RUNNING. Publishes a command only where the vendor's code does."""

    def __init__(self, robot: Robot, clock: Clock, name: str = "Vendor main loop") -> None:
        super().__init__(name)
        self.robot, self.clock = robot, clock
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.LANE, keys.OBJECTS):
            self.bb.register_key(key=key.path, access=Access.READ)
        self._stamp: float | None = None
        self.count_crosswalk = 0
        self.slow_since: float | None = None
        self.stopped = False
        self.count_right = 0
        self.turn_since: float | None = None

    def update(self) -> Status:
        lane, objects = keys.read(self.bb, keys.LANE), keys.read(self.bb, keys.OBJECTS)
        if lane is None or lane.stamp == self._stamp:
            return Status.RUNNING  # no new frame: the vendor's loop waits on its image queue
        self._stamp = lane.stamp
        now = self.clock.now()
        detections = [] if objects is None or objects.value is None else list(objects.value)
        crosswalk_y = max([(d.box[1] + d.box[3]) / 2 for d in detections if d.name == CROSSWALK] or [0.0])
        light = next((d for d in reversed(detections) if d.name in LIGHT_STATES), None)
        if any(d.name == "right" for d in detections):
            self.count_right += 1
            if self.count_right >= RIGHT_HITS and self.turn_since is None:
                self.turn_since, self.count_right = now, 0
        if self.slow_since is None:
            self.count_crosswalk = self.count_crosswalk + 1 if crosswalk_y > CROSSWALK_Y else 0
            if self.count_crosswalk >= CROSSWALK_FRAMES:
                self.slow_since, self.count_crosswalk = now, 0
        if self.slow_since is not None:
            if light is not None and light.name == "red" and _area(light.box) < RED_AREA_PX:
                if not self.stopped:
                    self.robot.stop(self)  # one zero command, then nothing while stopped
                self.stopped = True
            elif light is not None and light.name == "green":
                self.stopped = False
            if not self.stopped and now - self.slow_since > SLOW_DOWN_M / SLOW_SPEED:
                self.slow_since = None
        if self.stopped:
            self.feedback_message = "stopped for red (publishing nothing)"
            return Status.RUNNING
        speed = SLOW_SPEED if self.slow_since is not None else NORMAL_SPEED
        if self.turn_since is not None and now - self.turn_since < RIGHT_TURN_S:
            self.robot.drive(self, speed, 0.0, SHARP_WZ)
            self.feedback_message = "forced right turn"
            return Status.RUNNING
        self.turn_since = None
        lane_x = lane.value.detection.max_center_x
        if lane_x < 0:
            self.feedback_message = "no lane (publishing nothing)"
            return Status.RUNNING
        wz = SHARP_WZ if lane_x > LANE_X_SHARP else max(-MAX_WZ, min(MAX_WZ, KP * (LANE_X_TARGET - lane_x)))
        self.robot.drive(self, speed, 0.0, wz)
        self.feedback_message = f"lane x {lane_x:.0f} px: v={speed:.2f} wz={wz:+.2f}"
        return Status.RUNNING


def _area(box: tuple[float, float, float, float]) -> float:
    return max(0.0, box[2] - box[0]) * max(0.0, box[3] - box[1])


def create_vendor_tree(ctx: BuildContext, vendor_approach_m: float | None) -> py_trees.behaviour.Behaviour:
    """The vendor's loop, and its timed parking once a park sign is detected close ahead."""
    robot, config = ctx.robot, ctx.config.self_driving
    half = geometry(robot.kind).length_m / 2
    return py_trees.composites.Sequence("Vendor self-driving", memory=False, children=[
        WatchParkSign(1, 1, config.park_trigger_m + half, "Any park-sign detection"),
        py_trees.composites.Selector("Vendor rules", memory=False, children=[
            py_trees.composites.Sequence("Parked", memory=False, children=[
                ParkingFinished(), StopChassis(robot, "Stopped after the script")]),
            py_trees.composites.Sequence("Park", memory=False, children=[
                ParkSignNear(), create_parking_subtree(ctx, "vendor", vendor_approach_m)]),
            VendorMainLoop(robot, ctx.clock),
        ])])
