"""Pictures of the upright props (signs, traffic light), drawn once as RGBA sprites."""

from __future__ import annotations

import functools

import cv2
import numpy as np

_BLUE = (20, 90, 200)
_WHITE = (245, 245, 245)
_SIZE = 128
_DISC_RADIUS = _SIZE // 2 - 3
DISC_SIGNS = ("go", "right")  # round plates; the park sign is square
DISC_FILL = _DISC_RADIUS / (_SIZE / 2)  # the disc's diameter as a share of the face's width


def _blank(h: int = _SIZE, w: int = _SIZE) -> np.ndarray:
    return np.zeros((h, w, 4), np.uint8)


def _arrow(img: np.ndarray, start: tuple[int, int], end: tuple[int, int]) -> None:
    cv2.arrowedLine(img, start, end, (*_WHITE, 255), 14, cv2.LINE_AA, tipLength=0.45)


@functools.cache
def sign_sprite(kind: str) -> np.ndarray:
    """RGBA picture of a sign face: ``go`` (straight arrow), ``right`` (right arrow), ``park`` (P)."""
    img = _blank()
    c = _SIZE // 2
    if kind == "park":
        # The blue plate is the whole face: the world's sign size and height are the plate's.
        cv2.rectangle(img, (0, 0), (_SIZE - 1, _SIZE - 1), (*_BLUE, 255), -1)
        cv2.putText(img, "P", (28, 106), cv2.FONT_HERSHEY_SIMPLEX, 3.4, (*_WHITE, 255), 12, cv2.LINE_AA)
        return img
    cv2.circle(img, (c, c), _DISC_RADIUS, (*_BLUE, 255), -1, cv2.LINE_AA)
    if kind == "go":
        _arrow(img, (c, _SIZE - 22), (c, 20))
    elif kind == "right":
        _arrow(img, (22, c), (_SIZE - 20, c))
    else:
        raise ValueError(f"unknown sign kind {kind!r}")
    return img


@functools.cache
def traffic_light_sprite(state: str) -> np.ndarray:
    """RGBA picture of a two-lamp light (red above green) with the ``state`` lamp lit."""
    h, w = _SIZE * 2, _SIZE
    img = _blank(h, w)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), (25, 25, 28, 255), -1)
    on_red, on_green = (235, 30, 30), (40, 220, 70)
    dim_red, dim_green = (70, 20, 20), (20, 60, 25)
    cv2.circle(img, (w // 2, h // 4), w // 2 - 12, (*(on_red if state == "red" else dim_red), 255), -1, cv2.LINE_AA)
    cv2.circle(img, (w // 2, 3 * h // 4), w // 2 - 12, (*(on_green if state == "green" else dim_green), 255), -1,
               cv2.LINE_AA)
    return img


_POLE = (150, 150, 155, 255)


@functools.cache
def prop_sprite(kind: str, state: str | None, face_height_frac: float, pole_width_frac: float) -> np.ndarray:
    """One RGBA picture of a whole upright prop: its face on top of a pole, transparent around the pole.

    Args:
        kind: ``go``, ``right``, ``park`` (signs) or ``traffic_light``.
        state: the lit lamp for a traffic light (``red`` / ``green``), else None.
        face_height_frac: the face's share of the prop's height.
        pole_width_frac: the pole's width as a share of the prop's width.
    """
    face = traffic_light_sprite(state or "red") if kind == "traffic_light" else sign_sprite(kind)
    fh, fw = face.shape[:2]
    total_h = int(round(fh / face_height_frac))
    img = _blank(total_h, fw)
    img[:fh] = face
    half = max(1, int(round(fw * pole_width_frac / 2)))
    img[fh:, fw // 2 - half:fw // 2 + half] = _POLE
    return img
