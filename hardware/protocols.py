"""The small protocols actions and runners talk to, whatever the backend."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Chassis(Protocol):
    """Body-frame velocity interface: +x forward, +y left, +wz counter-clockwise (rad/s)."""

    def drive(self, vx: float, vy: float, wz: float) -> None: ...

    def stop(self) -> None: ...


@runtime_checkable
class Camera(Protocol):
    """A source of RGB uint8 frames."""

    def read(self) -> tuple[np.ndarray | None, float]:
        """Returns the newest frame (or None when there is none) and its capture time in seconds."""
        ...

    def close(self) -> None: ...
