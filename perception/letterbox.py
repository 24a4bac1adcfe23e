"""Letterbox preprocessing, as YOLO exporters expect: scale to fit, keep the aspect ratio, pad evenly."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

PAD_VALUE = 114


@dataclass(frozen=True)
class Letterbox:
    """How an image was placed in the network input: ``input = image * scale + (pad_x, pad_y)``."""

    scale: float
    pad_x: float
    pad_y: float

    def to_image(self, boxes: np.ndarray) -> np.ndarray:
        """Maps (N, 4) x1 y1 x2 y2 boxes from network-input pixels back to image pixels."""
        out = boxes.astype(np.float32, copy=True)
        out[:, [0, 2]] = (out[:, [0, 2]] - self.pad_x) / self.scale
        out[:, [1, 3]] = (out[:, [1, 3]] - self.pad_y) / self.scale
        return out

    def to_input(self, boxes: np.ndarray) -> np.ndarray:
        """Maps (N, 4) x1 y1 x2 y2 boxes from image pixels into network-input pixels."""
        out = boxes.astype(np.float32, copy=True)
        out[:, [0, 2]] = out[:, [0, 2]] * self.scale + self.pad_x
        out[:, [1, 3]] = out[:, [1, 3]] * self.scale + self.pad_y
        return out


def letterbox(image: np.ndarray, size: tuple[int, int], out: np.ndarray | None = None) -> tuple[np.ndarray, Letterbox]:
    """Fits an (H, W, 3) uint8 image into ``size`` = (height, width).

    Args:
        image: the image.
        size: network input (height, width).
        out: optional (height, width, 3) uint8 buffer to fill (saves an allocation per frame).

    Returns:
        (the padded image, the placement).
    """
    h, w = image.shape[:2]
    th, tw = size
    scale = min(th / h, tw / w)
    nh, nw = max(1, int(round(h * scale))), max(1, int(round(w * scale)))
    top, left = (th - nh) // 2, (tw - nw) // 2
    if out is None:
        out = np.empty((th, tw, 3), np.uint8)
    if nh != th or nw != tw:
        out[:] = PAD_VALUE
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    if (nh, nw) == (h, w):
        out[top:top + nh, left:left + nw] = image
    else:
        out[top:top + nh, left:left + nw] = cv2.resize(image, (nw, nh), interpolation=interp)
    return out, Letterbox(scale, float(left), float(top))
