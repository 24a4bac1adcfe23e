"""Blackboard keys: the :class:`Key` type, the registry of every key declared, and the keys shared by all layers.

A key is declared once, where its writer lives: the perception outputs and the robot's sensor readings
here, a mode's own keys in that mode's behaviours (``roverbt.actions.parking.keys``). Declaring a path
twice with another meaning is an error, so every key has one source of truth.

All values are :class:`roverbt.common.stamped.Stamped` wrappers around the type listed. Perception
workers and sensors post through the staging inbox (:mod:`roverbt.inbox`); the runner commits the inbox
before each tick, so the tree sees one consistent snapshot. Behaviours register READ access for what they read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

_REGISTRY: dict[str, Key] = {}


@dataclass(frozen=True)
class Key:
    """A blackboard key: its absolute path, the value type and what it means. Creating one registers it.

    Raises:
        ValueError: the path is not absolute, or is already declared with another type or meaning.
    """

    path: str
    type: str
    doc: str

    def __post_init__(self) -> None:
        if not self.path.startswith("/") or self.path.endswith("/"):
            raise ValueError(f"blackboard key {self.path!r} must be an absolute path such as /perception/lane")
        known = _REGISTRY.setdefault(self.path, self)
        if known != self:
            raise ValueError(f"blackboard key {self.path} is already declared as {known.type}: {known.doc}")

    def __str__(self) -> str:
        return self.path


def registered() -> tuple[Key, ...]:
    """Every key declared so far in this process, by path."""
    return tuple(_REGISTRY[p] for p in sorted(_REGISTRY))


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
PARK_SIGN = Key("/perception/park_sign", "roverbt.perception.park_sign.SignSighting | None",
                "the park sign in the latest frame: ground position in the car frame, or None (from the "
                "detector, or the colour-and-shape finder)")
POSE = Key("/perception/pose", "roverbt.perception.human.results.PoseLandmarks | None",
           "the most prominent person's 33 body landmarks (pixels, normalised, visibility, metres), None when "
           "nobody is seen (MediaPipe Pose)")
HANDS = Key("/perception/hands", "roverbt.perception.human.results.Hands",
            "the hands in the latest frame: 21 landmarks in pixels and the person's handedness each (MediaPipe Hands)")
FACES = Key("/perception/faces", "roverbt.perception.human.results.Faces",
            "face boxes with 6 keypoints in pixels, best first (MediaPipe Face Detection)")
FACE_MESH = Key("/perception/face_mesh", "roverbt.perception.human.results.FaceMeshes",
                "face meshes: 478 points in pixels with the irises (MediaPipe Face Mesh)")
SEGMENTATION = Key("/perception/segmentation", "roverbt.perception.human.results.SegmentationMask",
                   "how likely each pixel is a person's, and the share of the frame that is (MediaPipe Selfie "
                   "Segmentation)")
OBJECTS_3D = Key("/perception/objects_3d", "roverbt.perception.human.results.Objects3D",
                 "3-D boxes of one class of object (cup, shoe, chair or camera) in the latest frame (MediaPipe "
                 "Objectron)")
TORSO_COLOUR = Key("/perception/torso_colour", "roverbt.perception.human.body_pose.TorsoColour | None",
                   "the shirt colour of the person in /perception/pose (RGB): the vendor's 2x2 patch at the torso's "
                   "centre and the median inside the torso; None when nobody is seen")
ODOMETRY = Key("/robot/odometry", "tuple[float, float, float]",
               "wheel-odometry pose (x, y, yaw) in the odom frame (where the run started)")
COMMAND = Key("/robot/command", "tuple[float, float, float]", "the chassis command (vx, vy, wz) last sent")
BATTERY = Key("/robot/battery", "float", "battery voltage, V")
IMU = Key("/robot/imu", "roverbt.hardware.protocols.ImuReading", "accelerations (m/s^2) and angular rates (rad/s)")


def read(client: Any, key: Key) -> Any:
    """The stamped value of ``key`` through a blackboard client with READ access, or None when it is unset."""
    return client.get(key.path) if client.exists(key.path) else None


def namespace(key: Key | str) -> str:
    """The first path component of a key, e.g. ``/perception``."""
    path = str(key)
    return "/" + path.strip("/").split("/")[0]
