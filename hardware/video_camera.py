"""A real camera or a video file through OpenCV, delivering RGB frames."""

from __future__ import annotations

import time

import cv2
import numpy as np


class CameraOpenError(ValueError):
    """The device or file could not be opened."""


class VideoCamera:
    """Reads frames from a camera index (``"0"``) or a video file path and converts them to RGB.

    A video file ends the stream at its last frame: ``read`` then returns (None, t).
    """

    def __init__(self, source: str) -> None:
        self.source = source
        target: int | str = int(source) if source.isdigit() else source
        self._cap = cv2.VideoCapture(target)
        if not self._cap.isOpened():
            raise CameraOpenError(f"cannot open camera or video {source!r}: check the device index or file path")
        self.ended = False

    def read(self) -> tuple[np.ndarray | None, float]:
        ok, bgr = self._cap.read()
        stamp = time.monotonic()
        if not ok or bgr is None:
            self.ended = True
            return None, stamp
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), stamp

    def close(self) -> None:
        self._cap.release()
