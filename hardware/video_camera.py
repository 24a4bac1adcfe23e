"""A real camera or a video file through OpenCV, delivering RGB frames."""

from __future__ import annotations

import time

import cv2
import numpy as np

DEFAULT_VIDEO_FPS = 30.0  # a video file whose frame rate OpenCV cannot read plays at this rate


class CameraOpenError(ValueError):
    """The device or file could not be opened."""


class VideoCamera:
    """Reads frames from a camera index (``"0"``) or a video file path and converts them to RGB.

    A video file plays at its own frame rate, as a camera would deliver it (``read`` waits for each frame's
    time; a reader that falls behind is not made to catch up), so a real-time run sees it in real time rather
    than as fast as it decodes. It ends the stream at its last frame: ``read`` then returns (None, t).
    """

    def __init__(self, source: str) -> None:
        self.source = source
        target: int | str = int(source) if source.isdigit() else source
        self._cap = cv2.VideoCapture(target)
        if not self._cap.isOpened():
            raise CameraOpenError(f"cannot open camera or video {source!r}: check the device index or file path")
        self.ended = False
        self.period: float | None = None  # seconds between a video file's frames; None: a live camera
        if isinstance(target, str):
            fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
            self.period = 1.0 / (fps if 0.0 < fps <= 1000.0 else DEFAULT_VIDEO_FPS)
        self._next: float | None = None

    def read(self) -> tuple[np.ndarray | None, float]:
        if self.period is not None:
            now = time.monotonic()
            self._next = now if self._next is None else self._next
            if self._next > now:
                time.sleep(self._next - now)
            self._next = max(self._next + self.period, time.monotonic() - self.period)
        ok, bgr = self._cap.read()
        stamp = time.monotonic()
        if not ok or bgr is None:
            self.ended = True
            return None, stamp
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), stamp

    def close(self) -> None:
        self._cap.release()
