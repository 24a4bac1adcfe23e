"""The mode registry: each mode is a tree builder plus the perception workers it needs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees

from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.config import Config, ConfigError
from roverbt.hardware.robot import Robot


class UnknownModeError(KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class WorkerSpec:
    """A perception worker a mode needs: the blackboard key it fills and how to make it from the config."""

    key: keys.Key
    make: Callable[[Config], Any]


@dataclass(frozen=True)
class Mode:
    name: str
    description: str
    build: Callable[[Robot, Config, Clock], py_trees.behaviour.Behaviour]
    workers: tuple[WorkerSpec, ...]


def _lane_worker(config: Config) -> Any:
    from roverbt.perception.lane import LaneDetector
    from roverbt.perception.lane_estimate import LaneEstimator

    lc = config.lane
    return LaneEstimator(LaneDetector(lc.color, lc.lab_config, lc.rois), config.camera)


DETECTED_SIGN_PAD_PX = 6  # search the face's edge this far around the detector's box


def _park_sign_worker(config: Config) -> Any:
    from roverbt.perception.park_sign import ParkSignFinder

    kind = config.parking.sign_finder
    if kind not in ("colour", "detector"):
        raise ConfigError(f"parking.sign_finder must be 'colour' or 'detector', not {kind!r}")
    finder = ParkSignFinder(config.camera, config.parking.sign_face_bottom_m, config.lane.lab_config)
    if kind == "colour":
        return finder
    detector = road_object_worker(config)

    def face_edge(frame: Any, d: Any) -> tuple[float, float] | None:
        sighting = finder.measure(frame, d.box, pad=DETECTED_SIGN_PAD_PX)
        return None if sighting is None else (sighting.x_m, sighting.y_m)

    # A box's bottom is good to a pixel or two (several cm at 2 m); parking needs the face's exact lower edge.
    detector.ground_refiners["park"] = face_edge
    return detector


def road_object_worker(config: Config) -> Any:
    """The road-object detector as the config describes it; its results post the objects and derived facts."""
    from roverbt.perception.object_detector import ObjectDetector

    dc = config.detector
    return ObjectDetector(dc.model, dc.names, dc.confidence, dc.iou, dc.threads, config.camera, dc.box_bottom_m)


def _registry() -> dict[str, Mode]:
    from roverbt.trees import lane_keeping, parking

    lane = WorkerSpec(keys.LANE, _lane_worker)
    sign = WorkerSpec(keys.PARK_SIGN, _park_sign_worker)
    return {
        "lane-keeping": Mode("lane-keeping", lane_keeping.DESCRIPTION, lane_keeping.build, (lane,)),
        "parking": Mode("parking", parking.DESCRIPTION, parking.build, (lane, sign)),
    }


MODES: dict[str, Mode] = _registry()


def get_mode(name: str) -> Mode:
    """Looks up a mode by name.

    Raises:
        UnknownModeError: with a message listing the known modes.
    """
    try:
        return MODES[name]
    except KeyError:
        raise UnknownModeError(f"unknown mode {name!r}; known modes: {', '.join(sorted(MODES))} "
                               f"(see `roverbt modes`)") from None
