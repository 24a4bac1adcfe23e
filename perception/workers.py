"""The perception workers as the registry knows them: ``lane``, ``road-objects`` and ``park-sign``.

Each wraps a detector that is tested on images, declares the keys it fills, its rate and input, and
turns one frame's result into its blackboard entries.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from roverbt.common import keys
from roverbt.common.workers import WorkerSpec
from roverbt.perception.lane import LaneDetectionConfig, LaneDetector
from roverbt.perception.lane_estimate import LaneEstimator
from roverbt.perception.object_detector import Detection, DetectorConfig, ObjectDetector
from roverbt.perception.park_sign import ParkSignConfig, ParkSignFinder
from roverbt.perception.road_facts import RoadObjects

DETECTED_SIGN_PAD_PX = 6  # search the face's edge this far around the detector's box

ROAD_OBJECT_KEYS = (keys.OBJECTS, keys.TRAFFIC_LIGHT, keys.CROSSWALK_DISTANCE, keys.PARK_SIGN, keys.RIGHT_SIGN)


class OneKeyWorker:
    """A detector that fills one key on every full frame: ``/perception/lane`` or ``/perception/park_sign``.

    Args:
        key: the key it fills.
        detect: ``(frame, stamp) -> value`` (a LaneEstimator's or a ParkSignFinder's ``process``).
    """

    rate_hz = None
    input_size = None

    def __init__(self, key: keys.Key, detect: Callable[[np.ndarray, float], Any]) -> None:
        self.keys = (key,)
        self.detect = detect

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[keys.Key, Any]:
        return {self.keys[0]: self.detect(frame, stamp)}


def road_object_entries(objects: RoadObjects) -> dict[keys.Key, Any]:
    """The detections and the facts derived from them; nothing for a skipped frame (earlier values go stale)."""
    if objects.frame_skipped:
        return {}
    return {keys.OBJECTS: list(objects.detections), keys.TRAFFIC_LIGHT: objects.traffic_light,
            keys.CROSSWALK_DISTANCE: objects.crosswalk_distance_m, keys.PARK_SIGN: objects.park_sign,
            keys.RIGHT_SIGN: objects.right_sign}


class RoadObjectsWorker:
    """The road-object detector on every full frame: the detections and the facts trees read."""

    keys = ROAD_OBJECT_KEYS
    rate_hz = None
    input_size = None  # the detector letterboxes the full frame itself

    def __init__(self, detector: ObjectDetector) -> None:
        self.detector = detector

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[keys.Key, Any]:
        return road_object_entries(self.detector.process(frame, stamp))


def make_road_detector(config: Any) -> ObjectDetector:
    """The road-object detector as the ``detector`` and ``camera`` sections describe it."""
    dc = config.detector
    return ObjectDetector(dc.model, dc.names, dc.confidence, dc.iou, dc.threads, config.camera, dc.box_bottom_m,
                          dc.input_size)


def _lane_worker(config: Any) -> OneKeyWorker:
    lc = config.lane
    return OneKeyWorker(keys.LANE, LaneEstimator(LaneDetector(lc.color, lc.lab_config, lc.rois), config.camera).process)


def _road_objects_worker(config: Any) -> RoadObjectsWorker:
    """The detector, the park sign's foot measured on its face's lower edge."""
    finder = ParkSignFinder(config.camera, config.park_sign.face_bottom_m, config.lane.lab_config)
    detector = make_road_detector(config)
    _refine_park_sign(detector, finder)
    return RoadObjectsWorker(detector)


def _park_sign_worker(config: Any) -> OneKeyWorker | RoadObjectsWorker:
    if config.park_sign.finder == "colour":
        finder = ParkSignFinder(config.camera, config.park_sign.face_bottom_m, config.lane.lab_config)
        return OneKeyWorker(keys.PARK_SIGN, finder.process)
    return _road_objects_worker(config)


def _refine_park_sign(detector: ObjectDetector, finder: ParkSignFinder) -> None:
    def face_edge(frame: Any, d: Detection) -> tuple[float, float] | None:
        sighting = finder.measure(frame, d.box, pad=DETECTED_SIGN_PAD_PX)
        return None if sighting is None else (sighting.x_m, sighting.y_m)

    # A box's bottom is good to a pixel or two (several cm at 2 m); parking needs the face's exact lower edge.
    detector.ground_refiners["park"] = face_edge


LANE = WorkerSpec("lane", "the yellow edge line: band centres, ground line and heading (vendor algorithm)",
                  _lane_worker, {"lane": LaneDetectionConfig})
ROAD_OBJECTS = WorkerSpec("road-objects", "signs, traffic lights and crosswalks by the ONNX detector (the park "
                          "sign's foot measured on its face)", _road_objects_worker,
                          {"detector": DetectorConfig, "park_sign": ParkSignConfig, "lane": LaneDetectionConfig})
PARK_SIGN = WorkerSpec("park-sign", "the park sign's foot on the ground (colour and corners, or the detector)",
                       _park_sign_worker, {"park_sign": ParkSignConfig})
