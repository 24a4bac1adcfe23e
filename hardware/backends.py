"""The backend contract: what ``roverbt run MODE --backend NAME`` opens for a real-time run.

A backend is registered by name in the entry-point group ``roverbt.backends`` (``sim``, ``none``; a serial
board fits in the same way) and opens the devices it has.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from roverbt.hardware.protocols import Camera


class BackendError(ValueError):
    """A backend that cannot be opened as asked; the message says why and what to do."""


class ChassisUnreachableError(RuntimeError):
    """The run ended because the link to the chassis is gone: no stop could be sent (its last set-point may
    still hold)."""


@dataclass(frozen=True)
class BackendRequest:
    """What a run asks of a backend.

    Attributes:
        chassis: chassis type.
        config: the whole configuration (a :class:`roverbt.config.Config`).
        seed: seeds whatever the backend randomises (the simulator's start pose and noise).
        camera: a camera index or video file given with ``--camera``, or None.
        now: the run's clock.
        echo: print the commands sent (backends that only record them).
        port: the device a backend on a serial port opens (None: the configured one).
        laps: end the run after this many laps where the backend can tell (a ros2 run against ``roverbt sim
            serve``); None: never.
    """

    chassis: str
    config: Any
    seed: int
    camera: str | None
    now: Callable[[], float]
    echo: bool = False
    port: str | None = None
    laps: int | None = None


@dataclass
class OpenBackend:
    """An opened backend.

    Attributes:
        devices: its devices by name (``chassis`` always; ``odometry``, ``buzzer``, ``servos``, ``battery``,
            ``imu`` where it has them).
        camera: its camera, or None.
        threads: threads the run starts beside its own (e.g. the simulator's world stepping).
        close: releases everything (after the chassis was stopped).
        summary: figures it adds to the run's summary.
    """

    devices: Mapping[str, Any]
    camera: Camera | None
    threads: tuple[threading.Thread, ...] = ()
    close: Callable[[], None] = lambda: None
    summary: Callable[[], dict[str, Any]] = field(default=lambda: {})


@dataclass(frozen=True)
class BackendSpec:
    """A backend as the registry knows it."""

    name: str
    description: str
    open: Callable[[BackendRequest], OpenBackend]
