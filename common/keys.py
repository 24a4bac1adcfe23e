"""Every blackboard key, with the type of value it holds. The one place keys are named.

All values are :class:`roverbt.common.stamped.Stamped` wrappers around the type listed here. Perception
workers post through the staging inbox (:mod:`roverbt.inbox`); the runner commits the inbox before
each tick, so the tree sees one consistent snapshot. Behaviours register READ access for what they read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Key:
    """A blackboard key: its absolute path, the value type and what it means."""

    path: str
    type: str
    doc: str

    def __str__(self) -> str:
        return self.path


LANE = Key("/perception/lane", "roverbt.perception.lane_estimate.LaneEstimate",
           "lane line seen in the latest frame: vendor angle, band centres, ground estimate in metres")
OBJECTS = Key("/perception/objects", "list[roverbt.perception.object_detector.Detection]",
              "road objects detected in the latest frame (signs, lights, crosswalks), best first")
TRAFFIC_LIGHT = Key("/perception/traffic_light", "str | None",
                    "state of the most confident traffic light in the latest frame: 'red', 'green' or None")
CROSSWALK_DISTANCE = Key("/perception/crosswalk_distance", "float | None",
                         "forward ground distance (m) to the nearest crosswalk's near edge, None when none is seen")
RIGHT_SIGN = Key("/perception/right_sign", "roverbt.perception.object_detector.Detection | None",
                 "the right-turn sign in the latest frame (with its ground position), or None")
POSE = Key("/perception/pose", "BodyPose | None", "body key points of the nearest person")
HANDS = Key("/perception/hands", "list[Hand]", "hand key points")
FACE = Key("/perception/face", "Face | None", "the nearest face")
PARK_SIGN = Key("/perception/park_sign", "roverbt.perception.park_sign.SignSighting | None",
                "the park sign in the latest frame: ground position in the car frame, or None (from the "
                "detector, or the colour-and-shape finder)")
ODOMETRY = Key("/robot/odometry", "tuple[float, float, float]",
               "wheel-odometry pose (x, y, yaw) in the odom frame (where the run started)")
PARKING_SIGN = Key("/parking/sign", "tuple[float, float]",
                   "the park sign's foot in the odom frame, averaged over its sightings")
PARKING_SLOT = Key("/parking/slot", "tuple[float, float, float]",
                   "target pose of the parking slot in the odom frame, from the park sign's sightings")
PARKING_RESULT = Key("/parking/result", "str", "how the parking manoeuvre ended: 'parked' or 'failed: REASON'")
COMMAND = Key("/robot/command", "tuple[float, float, float]", "the chassis command (vx, vy, wz) last sent")
SAFETY_STOP = Key("/safety/stop_reason", "str | None", "why the safety layer stopped the car, None when it did not")

ALL_KEYS: tuple[Key, ...] = (LANE, OBJECTS, TRAFFIC_LIGHT, CROSSWALK_DISTANCE, RIGHT_SIGN, PARK_SIGN, POSE, HANDS, FACE,
                             ODOMETRY, COMMAND,
                             PARKING_SIGN, PARKING_SLOT, PARKING_RESULT, SAFETY_STOP)


def read(client: Any, key: Key) -> Any:
    """The stamped value of ``key`` through a blackboard client with READ access, or None when it is unset."""
    return client.get(key.path) if client.exists(key.path) else None


def namespace(key: Key | str) -> str:
    """The first path component of a key, e.g. ``/perception``."""
    path = str(key)
    return "/" + path.strip("/").split("/")[0]
