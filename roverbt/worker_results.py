"""How a perception worker's result becomes blackboard entries (workers themselves know no keys).

Most workers fill one key with their result. The road-object detector's result fills its own key
and one key per derived fact, so trees read the fact they need (is the light red?) directly.
"""

from __future__ import annotations

from typing import Any

from roverbt.common import keys
from roverbt.perception.road_facts import RoadObjects


def road_object_entries(objects: RoadObjects) -> dict[keys.Key, Any]:
    """The detections and the facts derived from them; nothing for a skipped frame (earlier values go stale)."""
    if objects.frame_skipped:
        return {}
    return {keys.OBJECTS: list(objects.detections), keys.TRAFFIC_LIGHT: objects.traffic_light,
            keys.CROSSWALK_DISTANCE: objects.crosswalk_distance_m, keys.PARK_SIGN: objects.park_sign,
            keys.RIGHT_SIGN: objects.right_sign}


def worker_entries(key: keys.Key, result: Any) -> dict[keys.Key, Any]:
    """The entries a worker registered under ``key`` posts for one frame's ``result``."""
    if isinstance(result, RoadObjects):
        return road_object_entries(result)
    return {key: result}
