"""The worker contract: what a perception worker declares and returns, and how it is registered by name.

A worker is a plain object, tested on images, that never touches the blackboard: it declares the keys it
fills, how often it runs and the input it wants, and ``process(frame, stamp)`` returns its entries. The
frame runs it (in-line on due ticks in lockstep, in its own thread in real time) and posts the entries.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import cv2
import numpy as np

from roverbt.common.keys import Key


@runtime_checkable
class Worker(Protocol):
    """A perception worker.

    Attributes:
        keys: the blackboard keys its entries may fill.
        rate_hz: how often it runs; None runs it on every frame.
        input_size: (width, height) the frame is resized to before ``process``; None passes the full frame.
    """

    keys: tuple[Key, ...]
    rate_hz: float | None
    input_size: tuple[int, int] | None

    def process(self, frame: np.ndarray, stamp: float) -> Mapping[Key, Any]:
        """The entries for one frame; an empty mapping posts nothing (earlier values then go stale)."""
        ...


@dataclass(frozen=True)
class WorkerSpec:
    """A worker as the registry knows it (entry-point group ``roverbt.workers``).

    Attributes:
        name: registry name modes ask for (``lane``, ``road-objects``, ``park-sign``, ...).
        description: one line for ``roverbt workers``.
        make: builds the worker from the whole configuration (a :class:`roverbt.config.Config`).
        config: the configuration sections this worker owns, name -> dataclass with documented defaults.
    """

    name: str
    description: str
    make: Callable[[Any], Worker]
    config: Mapping[str, type] = field(default_factory=dict)


def worker_input(worker: Worker, frame: np.ndarray) -> np.ndarray:
    """``frame`` resized to the worker's ``input_size`` (the frame itself when it has none or already fits)."""
    size = getattr(worker, "input_size", None)
    if size is None or (frame.shape[1], frame.shape[0]) == tuple(size):
        return frame
    return cv2.resize(frame, tuple(size), interpolation=cv2.INTER_AREA)
