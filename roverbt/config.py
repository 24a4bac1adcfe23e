"""Every tunable in one place, with documented defaults; a YAML file may override any of them.

Override file layout mirrors the sections below, e.g.::

    lane_keeping:
      speed_m_s: 0.3
    camera:
      pitch_deg: 22
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from roverbt.common.camera_model import CameraModel
from roverbt.perception.lane import DEFAULT_ROIS, Roi


class ConfigError(ValueError):
    """An override file or value that cannot be used."""


@dataclass(frozen=True)
class LaneDetectionConfig:
    """Lane line detection (the vendor algorithm's inputs).

    Attributes:
        color: colour entry of the thresholds file to follow.
        lab_config: vendor-format ``lab_config.yaml``; None uses the thresholds shipped for the simulator.
        rois: (row_min, row_max, col_min, col_max, weight) bands, nearest first. The course's, except
            that the nearest band reaches three quarters of the width instead of half: a car that starts
            close to the line and turned towards it sees the line right of the centre, where the
            course's left-half bands miss it. (The far bands stay in the left half, where they cannot
            catch the edge line's far side in a curve.)
    """

    color: str = "yellow"
    lab_config: str | None = None
    rois: tuple[Roi, ...] = ((450, 480, 0, 480, 0.7), *DEFAULT_ROIS[1:])


@dataclass(frozen=True)
class LaneKeepingConfig:
    """Lane keeping control.

    Attributes:
        speed_m_s: cruising speed when the line is seen in every band (the vendor drives at 0.15).
        weak_speed_fraction: speed fraction when the line is seen in the weakest way (only the far band).
        lookahead_m: pure-pursuit look-ahead distance from the car's pivot to the target on the lane centre.
        line_offset_m: where the followed line lies, left of the lane centre (half the lane width).
        stale_after_s: a lane observation older than this counts as no observation.
        lost_timeout_s: after the line was last seen, the car brakes to a standstill within this time.
        max_yaw_rate: |wz| limit of the lane-following command, rad/s (the vendor's is 0.8 at 0.15 m/s).
    """

    speed_m_s: float = 0.25
    weak_speed_fraction: float = 0.4
    lookahead_m: float = 0.30
    line_offset_m: float = 0.18
    stale_after_s: float = 0.25
    lost_timeout_s: float = 0.6
    max_yaw_rate: float = 1.5


@dataclass(frozen=True)
class ParkingConfig:
    """The parking mode.

    Attributes:
        slot: which slot to park in, ``parallel`` or ``perpendicular``.
        search_speed_m_s: lane-following speed while looking for the park sign.
        sign_finder: what finds the park sign: ``colour`` (a blue square, by colour and corners) or ``detector``
            (the road-object detector's ``park`` box, see the ``detector`` section). Either way the sign's
            foot comes from the face's lower edge measured in colour, to the pixel.
        sightings: park-sign sightings averaged before the slot is located.
        sign_face_bottom_m: height of the park sign face's lower edge above the ground.
        sign_face_size_m: side of the square sign face.
        parallel_from_sign: slot centre relative to the sign's foot, (along the road, to the left), m.
        perpendicular_from_sign: the same for the perpendicular slot.
        parallel_approach_m: the manoeuvre into the parallel bay starts this far before its centre.
        perpendicular_approach_m: the same for the perpendicular slot.
        road_direction_ticks: lane observations averaged for the road's direction at the slot.
        plan_cap_s: wall-time cap of one planner solve.
        replan_error_m: re-plan when the tracking error grows beyond this.
        replan_heading_deg: ... or the heading error beyond this.
        max_replans: give up (and stop) after this many re-plans.
        settle_s: time allowed after the plan's end for the final alignment.
        position_tolerance_m: the alignment is done within this distance (by odometry)...
        heading_tolerance_deg: ... and this heading error.
    """

    slot: str = "parallel"
    search_speed_m_s: float = 0.15
    sign_finder: str = "colour"
    sightings: int = 6
    sign_face_bottom_m: float = 0.12
    sign_face_size_m: float = 0.10
    parallel_from_sign: tuple[float, float] = (1.15, -0.66)
    perpendicular_from_sign: tuple[float, float] = (0.95, -1.08)
    parallel_approach_m: float = 1.2
    perpendicular_approach_m: float = 1.0
    road_direction_ticks: int = 10
    plan_cap_s: float = 1.5
    replan_error_m: float = 0.06
    replan_heading_deg: float = 8.0
    max_replans: int = 3
    settle_s: float = 2.5
    position_tolerance_m: float = 0.01
    heading_tolerance_deg: float = 1.0


def _box_bottom_heights() -> dict[str, float]:
    return {"go": 0.12, "right": 0.12, "park": 0.12, "red": 0.18, "green": 0.18, "crosswalk": 0.0}


@dataclass(frozen=True)
class DetectorConfig:
    """The road-object detector (onnxruntime).

    Attributes:
        model: ONNX file (ours or a YOLOv5 / YOLOv8 / YOLO11 export); None uses models/road_detector.onnx.
        names: class-names file (a data.yaml, or one name per line) for a model without ``names`` metadata.
        confidence: lowest score a detection may have. The vendor uses 0.75; 0.3 was chosen on the validation
            frames (seed 1) for the shipped model: precision 1.0 at recall 0.988 there (models/road_detector.md).
        iou: NMS overlap above which the weaker box of a class is dropped.
        threads: onnxruntime intra-op threads.
        box_bottom_m: height above the ground of each class's box bottom edge, for ground distances: the sign
            faces' lower edge, the traffic-light housing's lower edge, the crosswalk's near edge.
    """

    model: str | None = None
    names: str | None = None
    confidence: float = 0.3
    iou: float = 0.45
    threads: int = 2
    box_bottom_m: dict[str, float] = field(default_factory=_box_bottom_heights)


@dataclass(frozen=True)
class SafetyConfig:
    """Host-side safety.

    Attributes:
        watchdog_timeout_s: the chassis is stopped when no command arrived for this long (the board has none).
    """

    watchdog_timeout_s: float = 0.3


@dataclass(frozen=True)
class SimConfig:
    """The built-in simulator.

    Attributes:
        world: world description file; None for the built-in default world.
        dt_s: lockstep tick period (the camera's frame period).
        substeps: kinematic integration steps per tick.
        texture_m_per_px: ground texture resolution.
        odometry_drift: scale error of wheel odometry (each axis drawn per run within +-this fraction).
        noise_std: camera pixel noise (0..255 scale); 0 renders clean frames.
        blur_sigma: camera blur in pixels.
        brightness: lighting level multiplier.
    """

    world: str | None = None
    dt_s: float = 1.0 / 30.0
    substeps: int = 2
    texture_m_per_px: float = 0.002
    odometry_drift: float = 0.005
    noise_std: float = 0.0
    blur_sigma: float = 0.0
    brightness: float = 1.0


@dataclass(frozen=True)
class RunnerConfig:
    """Real-time runner.

    Attributes:
        tick_hz: tree tick rate.
        view_hz: live terminal view refresh rate.
    """

    tick_hz: float = 30.0
    view_hz: float = 8.0


@dataclass(frozen=True)
class Config:
    """The whole configuration; ``Config()`` is the documented defaults."""

    lane: LaneDetectionConfig = field(default_factory=LaneDetectionConfig)
    lane_keeping: LaneKeepingConfig = field(default_factory=LaneKeepingConfig)
    parking: ParkingConfig = field(default_factory=ParkingConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    runner: RunnerConfig = field(default_factory=RunnerConfig)
    camera: CameraModel = field(default_factory=CameraModel)

    def with_overrides(self, overrides: dict[str, Any], where: str = "overrides") -> Config:
        """Returns a copy with ``{section: {field: value}}`` applied.

        Raises:
            ConfigError: unknown section or field, or a value of the wrong kind.
        """
        if not isinstance(overrides, dict):
            raise ConfigError(f"{where}: expected a mapping of sections")
        sections = {}
        for name, values in overrides.items():
            if name not in {f.name for f in dataclasses.fields(self)}:
                raise ConfigError(f"{where}: unknown section {name!r}")
            current = getattr(self, name)
            if not isinstance(values, dict):
                raise ConfigError(f"{where}: section {name!r} must be a mapping")
            known = {f.name: f for f in dataclasses.fields(current)}
            changes = {}
            for key, value in values.items():
                if key not in known:
                    raise ConfigError(f"{where}: {name} has no setting {key!r}")
                changes[key] = _coerce(value, getattr(current, key), f"{where}: {name}.{key}")
            sections[name] = dataclasses.replace(current, **changes)
        return dataclasses.replace(self, **sections)

    def to_dict(self) -> dict[str, Any]:
        return {f.name: _plain(dataclasses.asdict(getattr(self, f.name))) for f in dataclasses.fields(self)}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false")
        return value
    if isinstance(default, int | float) and not isinstance(default, bool):
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ConfigError(f"{where} must be a number")
        return type(default)(value)
    if isinstance(default, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where} must be a list")
        return tuple(tuple(v) if isinstance(v, list) else v for v in value)
    if isinstance(default, dict):
        if not isinstance(value, dict):
            raise ConfigError(f"{where} must be a mapping")
        return {**default, **{str(k): _coerce(v, next(iter(default.values())), where) for k, v in value.items()}}
    if default is None or isinstance(default, str):
        if value is not None and not isinstance(value, str):
            raise ConfigError(f"{where} must be text")
        return value
    return value


def load_config(path: str | Path | None) -> Config:
    """Defaults, with the overrides of a YAML file when ``path`` is given."""
    config = Config()
    if path is None:
        return config
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text()) or {}
    except OSError as exc:
        raise ConfigError(f"cannot read config file {p}: {exc.strerror or exc}") from None
    except yaml.YAMLError:
        raise ConfigError(f"config file {p} is not valid YAML") from None
    return config.with_overrides(data, str(p))
