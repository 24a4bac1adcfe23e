"""What the trees use from one frame's detections: the light's state, the nearest crosswalk, the signs.

The detector's worker result, :class:`RoadObjects`, carries the detections and derives these facts;
the road-objects worker (:mod:`roverbt.perception.workers`) posts each under its own blackboard key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from roverbt.common.road_classes import CROSSWALK, LIGHT_STATES
from roverbt.perception.park_sign import SignSighting

if TYPE_CHECKING:
    from roverbt.perception.object_detector import Detection


@dataclass(frozen=True)
class RoadObjects:
    """Detections of one frame (best first); ``frame_skipped`` when the frame was unusable."""

    detections: tuple[Detection, ...]
    frame_skipped: bool = False

    @classmethod
    def skipped(cls) -> RoadObjects:
        return cls((), True)

    def best(self, name: str) -> Detection | None:
        """The highest-scored detection of a class."""
        return next((d for d in self.detections if d.name == name), None)

    @property
    def traffic_light(self) -> str | None:
        """State of the most confident traffic light in view: ``red``, ``green``, or None."""
        lights = [d for d in self.detections if d.name in LIGHT_STATES]
        return max(lights, key=lambda d: d.score).name if lights else None

    @property
    def crosswalk_distance_m(self) -> float | None:
        """Forward ground distance to the nearest crosswalk's near edge, or None."""
        ds = [d.distance_m for d in self.detections if d.name == CROSSWALK and d.distance_m is not None]
        return min(ds) if ds else None

    @property
    def park_sign(self) -> SignSighting | None:
        """The park sign's foot on the ground, as the parking tree reads it, or None."""
        d = self.best("park")
        if d is None or d.ground is None:
            return None
        x1, y1, x2, y2 = (int(round(v)) for v in d.box)
        return SignSighting(d.ground[0], d.ground[1], (x1, y1, x2, y2))

    @property
    def right_sign(self) -> Detection | None:
        return self.best("right")

    def summary(self) -> dict[str, Any]:
        return {"detections": [d.summary() for d in self.detections], "traffic_light": self.traffic_light,
                "crosswalk_distance_m": self.crosswalk_distance_m}
