"""The ``none`` backend: a chassis that only records (and optionally prints) what it was told."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TextIO

from roverbt.hardware.backends import BackendError, BackendRequest, BackendSpec, OpenBackend


class RecordingChassis:
    """Records every command as (time, vx, vy, wz); ``stop()`` records zeros.

    Args:
        now: clock callable for the time stamps.
        echo: a stream to print each change of command to, or None.
    """

    def __init__(self, now: Callable[[], float], echo: TextIO | None = None) -> None:
        self._now = now
        self.log: list[tuple[float, float, float, float]] = []
        self.echo = echo
        self._echoed = (0.0, 0.0, 0.0)

    def drive(self, vx: float, vy: float, wz: float) -> None:
        self.log.append((self._now(), float(vx), float(vy), float(wz)))
        command = (float(vx), float(vy), float(wz))
        if self.echo is not None and command != self._echoed:  # a change is printed, not every repeat
            self._echoed = command
            print(f"t={self._now():.3f} drive vx={vx:+.3f} vy={vy:+.3f} wz={wz:+.3f}", file=self.echo)

    def stop(self) -> None:
        self.drive(0.0, 0.0, 0.0)

    @property
    def last_command(self) -> tuple[float, float, float] | None:
        return self.log[-1][1:] if self.log else None



def open_none(request: BackendRequest) -> OpenBackend:
    """Perception-only runs on a camera or a video: the commands the tree would send are recorded (and printed)."""
    from roverbt.hardware.video_camera import VideoCamera

    if request.camera is None:
        raise BackendError("the none backend has no camera of its own: give --camera INDEX_OR_VIDEO")
    camera = VideoCamera(request.camera)
    chassis = RecordingChassis(request.now, echo=sys.stderr if request.echo else None)
    return OpenBackend({"chassis": chassis}, camera, close=camera.close, summary=lambda: {"commands": len(chassis.log)})


BACKEND = BackendSpec("none", "no robot: perception on a camera or video, commands printed, never sent", open_none)
