"""The configuration: every tunable, in sections of documented defaults; a YAML file may override any of them.

The frame's own sections are here (camera, course, safety, sim, runner, serial, recording, ros2); each registered
worker and mode adds the sections it declares (``lane``, ``detector``, ``park_sign``, ``lane_keeping``,
``parking``, ...), so ``roverbt config`` shows every one of them. Override file layout mirrors the sections, e.g.::

    lane_keeping:
      speed_m_s: 0.3
    camera:
      pitch_deg: 22
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from roverbt.common.camera_model import CameraModel
from roverbt.hardware.ros2.config import Ros2Config
from roverbt.hardware.serial.config import SerialConfig


class ConfigError(ValueError):
    """An override file or value that cannot be used."""


@dataclass(frozen=True)
class SafetyConfig:
    """Host-side safety.

    Attributes:
        watchdog_timeout_s: the chassis is stopped when no command arrived for this long (the board has none):
            with ``watchdog_period_s`` the stop goes out within 0.1 s of the last tick when the tree stalls.
        watchdog_period_s: how often the watchdog looks, in real-time runs.
        camera_timeout_s: a real-time run ends, the chassis stopped, when the camera that was delivering frames
            gives none for this long (frozen or unplugged); the stop goes out at the first tick after it.
    """

    watchdog_timeout_s: float = 0.08
    watchdog_period_s: float = 0.01
    camera_timeout_s: float = 0.25


@dataclass(frozen=True)
class RecordingConfig:
    """What ``--record run.mcap`` writes besides every tick (JSON lines carry no camera).

    Attributes:
        frame_hz: camera frames recorded per second at most, as JPEG (0: none).
        jpeg_quality: their JPEG quality, 1..100.
        chunk_kb: MCAP chunk size; a run that is killed loses at most the chunk being written.
    """

    frame_hz: float = 10.0
    jpeg_quality: int = 80
    chunk_kb: int = 256

    def __post_init__(self) -> None:
        if self.frame_hz < 0 or not 1 <= self.jpeg_quality <= 100 or self.chunk_kb < 1:
            raise ValueError("recording: frame_hz must be >= 0, jpeg_quality 1..100 and chunk_kb >= 1")


@dataclass(frozen=True)
class SimConfig:
    """The built-in simulator.

    Attributes:
        dt_s: lockstep tick period (the camera's frame period).
        substeps: kinematic integration steps per tick.
        texture_m_per_px: ground texture resolution.
        odometry_drift: scale error of wheel odometry (each axis drawn per run within +-this fraction).
        noise_std: camera pixel noise (0..255 scale); 0 renders clean frames.
        blur_sigma: camera blur in pixels.
        brightness: lighting level multiplier.
    """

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
class CourseConfig:
    """The course the car drives on.

    Attributes:
        map: course map file (road, props, slots and what stands around them; see
            ``roverbt/common/courses/default.yaml``); None for the built-in course. The simulator builds its
            world from it; the controller reads only the prior it needs (where a slot lies from its sign).
    """

    map: str | None = None


FRAME_SECTIONS: dict[str, type] = {"camera": CameraModel, "course": CourseConfig, "safety": SafetyConfig,
                                   "sim": SimConfig, "runner": RunnerConfig, "serial": SerialConfig,
                                   "recording": RecordingConfig, "ros2": Ros2Config}


def section_types() -> dict[str, type]:
    """Every section: the frame's, then those of the registered workers and modes.

    Raises:
        ConfigError: two plug-ins declare the same section with different types.
    """
    from roverbt.modes import mode_sections
    from roverbt.workers import worker_sections

    out = dict(FRAME_SECTIONS)
    for owner, sections in (*worker_sections(), *mode_sections()):
        for name, cls in sections.items():
            if out.setdefault(name, cls) is not cls:
                raise ConfigError(f"{owner} declares config section {name!r}, which is already another's")
    return out


class Config:
    """The whole configuration; ``Config()`` is the documented defaults. Sections read as attributes
    (``config.camera``, ``config.lane_keeping``); a Config never changes: overrides return a new one."""

    __slots__ = ("_sections",)

    def __init__(self, sections: Mapping[str, Any] | None = None) -> None:
        values = {name: cls() for name, cls in section_types().items()}
        for name, value in (sections or {}).items():
            if name not in values:
                raise ConfigError(f"unknown config section {name!r}; known: {', '.join(values)}")
            values[name] = value
        object.__setattr__(self, "_sections", MappingProxyType(values))

    def __getattr__(self, name: str) -> Any:
        try:
            return self._sections[name]
        except KeyError:
            raise AttributeError(f"the configuration has no section {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("a Config does not change; use replace() or with_overrides()")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and dict(self._sections) == dict(other._sections)

    def __repr__(self) -> str:
        return f"Config({dict(self._sections)!r})"

    def replace(self, **sections: Any) -> Config:
        """A copy with whole sections replaced: ``config.replace(lane_keeping=LaneKeepingConfig(...))``."""
        return Config({**self._sections, **sections})

    def with_overrides(self, overrides: dict[str, Any], where: str = "overrides") -> Config:
        """Returns a copy with ``{section: {field: value}}`` applied.

        Raises:
            ConfigError: unknown section or field, or a value of the wrong kind or out of range.
        """
        if not isinstance(overrides, dict):
            raise ConfigError(f"{where}: expected a mapping of sections")
        sections = {}
        for name, values in overrides.items():
            if name not in self._sections:
                raise ConfigError(f"{where}: unknown section {name!r}; known: {', '.join(self._sections)}")
            current = self._sections[name]
            if not isinstance(values, dict):
                raise ConfigError(f"{where}: section {name!r} must be a mapping")
            known = {f.name: f for f in dataclasses.fields(current)}
            changes = {}
            for key, value in values.items():
                if key not in known:
                    raise ConfigError(f"{where}: {name} has no setting {key!r}")
                changes[key] = _coerce(value, getattr(current, key), f"{where}: {name}.{key}", known[key].type)
            try:
                sections[name] = dataclasses.replace(current, **changes)
            except ValueError as exc:
                raise ConfigError(f"{where}: {exc}") from None
        return self.replace(**sections)

    def to_dict(self) -> dict[str, Any]:
        return {name: _plain(dataclasses.asdict(value)) for name, value in self._sections.items()}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _coerce(value: Any, default: Any, where: str, annotation: Any = None) -> Any:
    if default is None and isinstance(value, list) and str(annotation).startswith("tuple"):
        return tuple(value)  # an optional tuple (say, an input size): the section's __post_init__ checks it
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


def read_overrides(path: str | Path) -> dict[str, Any]:
    """The settings a YAML override file gives, as ``{section: {field: value}}`` (not yet checked).

    Raises:
        ConfigError: the file cannot be read or is not YAML.
    """
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text()) or {}
    except OSError as exc:
        raise ConfigError(f"cannot read config file {p}: {exc.strerror or exc}") from None
    except yaml.YAMLError:
        raise ConfigError(f"config file {p} is not valid YAML") from None
    return data


def load_config(path: str | Path | None) -> Config:
    """Defaults, with the overrides of a YAML file when ``path`` is given."""
    config = Config()
    if path is None:
        return config
    return config.with_overrides(read_overrides(path), str(path))
