"""Modes as plug-ins: what a mode declares (:class:`ModeSpec`), what its tree is built from (:class:`BuildContext`)
and the registry that finds modes through the entry-point group ``roverbt.modes``.

The frame never imports a mode: it reads the registry. A mode is one module (or package) exporting a
ModeSpec, and one entry-point line::

    [project.entry-points."roverbt.modes"]
    my-mode = "my_package.my_mode:MODE"
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import py_trees

from roverbt.common.clock import Clock
from roverbt.common.workers import WorkerSpec
from roverbt.hardware.protocols import DEVICE_NAMES
from roverbt.hardware.robot import Robot
from roverbt.plugins import PluginError, load_group, load_target

if TYPE_CHECKING:
    from roverbt.config import Config

GROUP = "roverbt.modes"


class UnknownModeError(KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


class ModeOptionError(ValueError):
    """A mode's run option that cannot be used (a mode's own code raises it; the command line reports it)."""


@dataclass(frozen=True)
class RunOption:
    """An extra option of ``roverbt run MODE``.

    Attributes:
        flag: the option, e.g. ``--slot``.
        help: one line for ``--help``.
        choices: the allowed values (None: any text).
        type: parses the value (None: text).
        metavar: the value's name in ``--help``.
        config_field: when set, the value overrides this field of the mode's config section.
        trials_only: the option means something only with ``--trials``.
    """

    flag: str
    help: str
    choices: tuple[str, ...] | None = None
    type: Callable[[str], Any] | None = None
    metavar: str | None = None
    config_field: str | None = None
    trials_only: bool = False

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")


class SessionServices:
    """Long-lived helpers a tree shares for one session (a planning thread, a model), closed with the session."""

    def __init__(self) -> None:
        self._services: dict[str, Any] = {}

    def get(self, name: str, make: Callable[[], Any]) -> Any:
        """The session's service ``name``, made on first use."""
        if name not in self._services:
            self._services[name] = make()
        return self._services[name]

    def close(self) -> None:
        """Closes every service that has a ``close()``, newest first."""
        services, self._services = list(self._services.values()), {}
        for service in reversed(services):
            close = getattr(service, "close", None)
            if close is not None:
                close()


@dataclass
class BuildContext:
    """What a mode's ``build`` gets.

    Attributes:
        robot: the devices the tree commands (see :class:`roverbt.hardware.robot.Robot`).
        config: the whole configuration.
        clock: the run's clock (behaviours read time only from it).
        options: the mode's extra ``run`` options by ``dest`` (absent ones are None).
        services: the session's shared services.
        lockstep: the run is in simulated lockstep time: behaviours waiting on a thread (a plan) may block the
            tick for a bounded time so that results do not depend on the host's speed.
    """

    robot: Robot
    config: Config
    clock: Clock
    options: Mapping[str, Any] = field(default_factory=dict)
    services: SessionServices = field(default_factory=SessionServices)
    lockstep: bool = False


@dataclass(frozen=True)
class TrialRequest:
    """What ``roverbt run MODE --trials N`` asks a mode's trial runner for."""

    config: Config
    chassis: str
    trials: int
    seed: int
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TrialReport:
    """A trial runner's answer: the figures (printed by ``--json``) and their text form."""

    summary: dict[str, Any]
    text: str


DEFAULT_STALL_S = 3.0  # a lockstep run ends early once the car has stood still this long (the tree gave up)


@dataclass(frozen=True)
class ModeSpec:
    """A mode.

    Attributes:
        name: the mode's name on the command line (``lane-keeping``).
        description: one line for ``roverbt modes``.
        build: makes the tree from a :class:`BuildContext`.
        config: the mode's config section (a dataclass with documented defaults), shown by ``roverbt config``
            as :attr:`section`; None for a mode without settings.
        workers: the perception workers it needs, by registry name (or a WorkerSpec of its own).
        devices: the devices it needs (``chassis``, ``odometry``, ``buzzer``, ``servos``, ``battery``, ``imu``,
            ``camera``); a backend lacking one is refused before the tree starts.
        options: extra ``roverbt run`` options.
        trials: ``"module:function"`` of its trial runner (TrialRequest -> TrialReport), loaded only when asked
            for, so the tree never imports the simulator tools; None when the mode has none.
        world: the course it runs on when the configuration names none (``course.map`` unset): a built-in
            course's name or a file; None for the default course.
        stall_s: a lockstep run ends once the car has stood still this long (the tree gave up); None for a mode
            whose robot stands still by design, which runs until its limit.
    """

    name: str
    description: str
    build: Callable[[BuildContext], py_trees.behaviour.Behaviour]
    config: type | None = None
    workers: tuple[str | WorkerSpec, ...] = ()
    devices: tuple[str, ...] = ("chassis", "camera")
    options: tuple[RunOption, ...] = ()
    trials: str | None = None
    world: str | None = None
    stall_s: float | None = DEFAULT_STALL_S

    def __post_init__(self) -> None:
        unknown = [d for d in self.devices if d not in DEVICE_NAMES]
        if unknown:
            raise ValueError(f"mode {self.name!r} names unknown devices {unknown}; "
                             f"devices are {', '.join(DEVICE_NAMES)}")

    @property
    def section(self) -> str:
        """The config section's name: the mode's name with ``_`` for ``-``."""
        return self.name.replace("-", "_")

    def configured(self, config: Any) -> Any:
        """``config`` with the mode's own world as the course when the configuration names none."""
        if self.world is None or config.course.map is not None:
            return config
        return config.replace(course=dataclasses.replace(config.course, map=self.world))

    def run_trials(self, request: TrialRequest) -> TrialReport:
        """Runs the mode's trials.

        Raises:
            PluginError: the mode has no trial runner, or it does not load.
        """
        if self.trials is None:
            raise PluginError(f"mode {self.name!r} has no trials; run it with --laps, --ticks or --duration")
        return load_target(self.trials, f"the trial runner of mode {self.name!r}")(request)


@functools.cache
def available_modes() -> dict[str, ModeSpec]:
    """Every registered mode by name.

    Raises:
        PluginError: an entry point that does not load or is not a ModeSpec of its name.
    """
    return load_group(GROUP, ModeSpec, "mode")


def get_mode(name: str) -> ModeSpec:
    """Looks up a mode by name.

    Raises:
        UnknownModeError: with a message listing the known modes.
    """
    modes = available_modes()
    try:
        return modes[name]
    except KeyError:
        raise UnknownModeError(f"unknown mode {name!r}; known modes: {', '.join(sorted(modes))} "
                               f"(see `roverbt modes`)") from None


def mode_sections() -> list[tuple[str, Mapping[str, type]]]:
    """(owner, sections) of every registered mode that has settings (its own, and those of workers it brings
    itself), for the configuration."""
    out: list[tuple[str, Mapping[str, type]]] = []
    for m in available_modes().values():
        if m.config is not None:
            out.append((f"mode {m.name!r}", {m.section: m.config}))
        out += [(f"worker {w.name!r} of mode {m.name!r}", w.config) for w in m.workers if isinstance(w, WorkerSpec)]
    return out


def reload_plugins() -> None:
    """Forgets the modes, workers and backends found so far (after installing a plug-in in a running process)."""
    from roverbt.backends import available_backends
    from roverbt.workers import available_workers

    available_modes.cache_clear()
    available_workers.cache_clear()
    available_backends.cache_clear()
