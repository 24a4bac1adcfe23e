"""The ``none`` backend: a chassis and a buzzer that only record (and optionally print) what they were told."""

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



class RecordingBuzzer:
    """Records every tone as (time, frequency, on_s, off_s, repeat) and ``off()`` as a zero tone; prints each when
    ``echo`` is a stream."""

    def __init__(self, now: Callable[[], float], echo: TextIO | None = None) -> None:
        self._now = now
        self.log: list[tuple[float, float, float, float, int]] = []
        self.echo = echo

    def sound(self, frequency_hz: float, on_s: float, off_s: float = 0.0, repeat: int = 1) -> None:
        self.log.append((self._now(), float(frequency_hz), float(on_s), float(off_s), int(repeat)))
        if self.echo is not None:
            print(f"t={self._now():.3f} buzzer {frequency_hz:.0f} Hz {on_s:.2f} s on, {off_s:.2f} s off, x{repeat}",
                  file=self.echo)

    def off(self) -> None:
        self.log.append((self._now(), 0.0, 0.0, 0.0, 0))
        if self.echo is not None:
            print(f"t={self._now():.3f} buzzer off", file=self.echo)


def open_none(request: BackendRequest) -> OpenBackend:
    """Perception-only runs on a camera or a video: the commands the tree would send are recorded (and printed)."""
    from roverbt.hardware.video_camera import VideoCamera

    if request.camera is None:
        raise BackendError("the none backend has no camera of its own: give --camera INDEX_OR_VIDEO")
    camera = VideoCamera(request.camera)
    echo = sys.stderr if request.echo else None
    chassis = RecordingChassis(request.now, echo=echo)
    buzzer = RecordingBuzzer(request.now, echo=echo)
    return OpenBackend({"chassis": chassis, "buzzer": buzzer}, camera, close=camera.close,
                       summary=lambda: {"commands": len(chassis.log), "tones": len(buzzer.log)})


BACKEND = BackendSpec("none", "no robot: perception on a camera or video, commands printed, never sent", open_none)
