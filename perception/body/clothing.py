"""The shirt's colour, to tell the person who calibrated from others: the vendor's (course 21.3.11) and ours.

The vendor samples a 2x2 patch at the torso's centre (the mean of the shoulders and hips) and calls two colours
the same when their channels differ by less than 50 in all (``get_dif``). A patch that small lands on a button,
a fold or a shadow, and a sum of raw differences fails as soon as the light changes: a red shirt in light 0.6 as
bright differs from itself by about 110.

Ours takes the per-channel median over the inside of the torso (the shoulders-and-hips quadrilateral shrunk
towards its centre, so that arms and background stay out) and compares colours by chromaticity (each channel's
share of the sum, which a brightness gain leaves alone) plus a coarse lightness term that ignores brightness
ratios up to :data:`LIGHTNESS_FREE_RATIO`.

What :func:`colour_match` at the default tolerance can tell apart, under one light: hues and saturations whose
chromaticities differ by more than :data:`CHROMA_UNIT` (red, blue, green and grey shirts lie 3 to 6 units apart);
and neutral shades whose brightness differs by well over 1.7 times (black 30 vs grey 120 is 4x, grey 120 vs white
230 is 1.9x, just past it). What it cannot: shades of one hue within 1.7x of each other (navy vs royal blue, grey
vs light grey), a white shirt in dim light against a grey one in bright light (that is the gain it tolerates),
nor a change in the light's colour (a white-balance shift moves the chromaticity).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from roverbt.perception.body.landmarks import LEFT_HIP, LEFT_SHOULDER, RIGHT_HIP, RIGHT_SHOULDER

VENDOR_TOLERANCE = 50.0  # sum of the absolute channel differences
VENDOR_MISMATCH = 255.0 * 3  # the vendor's get_dif for colours of different lengths
TORSO_SHRINK = 0.3  # the quadrilateral is shrunk this much towards its centre
MIN_TORSO_PIXELS = 12  # fewer pixels inside the shrunk quadrilateral (and the frame): no colour
DARK_OFFSET = 4.0  # added to every channel so that a near-black's chromaticity stays near grey, not noise
CHROMA_UNIT = 0.08  # chromaticity distance worth one unit of colour_distance
LIGHTNESS_FREE_RATIO = 1.7  # brightness ratios up to this cost nothing (a gain of 0.6..1.5 stays below it)
LIGHTNESS_UNIT = 0.05  # log-brightness beyond the free ratio worth one unit
MATCH_TOLERANCE = 1.0  # colour_match's default: one unit


def _torso_corners(points_px: np.ndarray) -> np.ndarray:
    """(4, 2): left shoulder, right shoulder, right hip, left hip (a quadrilateral in drawing order)."""
    return np.asarray(points_px, dtype=float)[[LEFT_SHOULDER, RIGHT_SHOULDER, RIGHT_HIP, LEFT_HIP]]


def vendor_torso_colour(frame_rgb: np.ndarray, points_px: np.ndarray) -> np.ndarray:
    """The vendor's sample: the mean colour of a 2x2 patch at the torso's centre.

    The centre is the mean of both shoulders and both hips, truncated to whole pixels (the vendor's
    ``astype(int)``); the patch is rows ``y-1..y`` and columns ``x-1..x``, its centre first clipped into the frame.

    Args:
        frame_rgb: (H, W, 3) the frame.
        points_px: (33, 2) landmark pixels in that frame.

    Returns:
        (3,) float: the patch's mean colour, in the frame's channel order.
    """
    h, w = frame_rgb.shape[:2]
    cx, cy = _torso_corners(points_px).mean(axis=0).astype(int)
    x = min(max(int(cx), 1), w - 1)
    y = min(max(int(cy), 1), h - 1)
    patch = frame_rgb[y - 1:y + 1, x - 1:x + 1].reshape(-1, frame_rgb.shape[2])
    return patch.astype(float).mean(axis=0)


def vendor_colour_match(a: np.ndarray, b: np.ndarray, tolerance: float = VENDOR_TOLERANCE) -> bool:
    """The vendor's ``get_dif(a, b) < tolerance``: the channels' absolute differences summed (765 when the two
    have different lengths)."""
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    dif = float(np.abs(a - b).sum()) if len(a) == len(b) else VENDOR_MISMATCH
    return dif < tolerance


def torso_colour(frame_rgb: np.ndarray, points_px: np.ndarray, shrink: float = TORSO_SHRINK) -> np.ndarray | None:
    """Ours: the shirt's colour, the per-channel median over the inside of the torso.

    Args:
        frame_rgb: (H, W, 3) the frame.
        points_px: (33, 2) landmark pixels in that frame.
        shrink: how far the shoulders-and-hips quadrilateral is pulled towards its centre (0.3: to 70 %).

    Returns:
        (3,) float in the frame's channel order, or None when the landmarks are not finite, the quadrilateral
        is degenerate (crossed sides, or too thin to hold a dozen pixels) or lies mostly outside the frame.
    """
    corners = _torso_corners(points_px)
    if not np.all(np.isfinite(corners)):
        return None
    # A crossed quadrilateral (the hips' order flipped against the shoulders') has no inside to sample.
    edges = np.roll(corners, -1, axis=0) - corners
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    if not (np.all(turns > 0) or np.all(turns < 0)):
        return None
    centre = corners.mean(axis=0)
    inner = centre + (1.0 - shrink) * (corners - centre)
    full_area = 0.5 * abs(float(np.sum(corners[:, 0] * np.roll(corners[:, 1], -1)
                                       - np.roll(corners[:, 0], -1) * corners[:, 1])))
    h, w = frame_rgb.shape[:2]
    x0, y0 = np.floor(inner.min(axis=0)).astype(int)
    x1, y1 = np.ceil(inner.max(axis=0)).astype(int) + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 <= x0 or y1 <= y0:
        return None
    mask = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    cv2.fillPoly(mask, [np.round(inner - [x0, y0]).astype(np.int32)], 1)
    pixels = frame_rgb[y0:y1, x0:x1][mask.astype(bool)]
    # Most of the shrunk quadrilateral (its area is (1 - shrink)^2 of the whole) must lie inside the frame.
    if len(pixels) < max(MIN_TORSO_PIXELS, 0.5 * (1.0 - shrink) ** 2 * full_area):
        return None
    return np.median(pixels.reshape(-1, frame_rgb.shape[2]).astype(float), axis=0)


def _chroma_and_lightness(colour: np.ndarray) -> tuple[np.ndarray, float]:
    c = np.asarray(colour, dtype=float).ravel() + DARK_OFFSET
    total = float(c.sum())
    return c / total, total


def colour_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Ours: how different two colours are, in units where 1 is :func:`colour_match`'s default tolerance.

    ``|chroma(a) - chroma(b)| / CHROMA_UNIT + max(0, |ln(L(a) / L(b))| - ln(LIGHTNESS_FREE_RATIO)) /
    LIGHTNESS_UNIT``, with chroma the channels' shares of their sum and L the sum (each channel plus
    :data:`DARK_OFFSET`). A gain of 0.6..1.5 on the whole frame leaves the first term near 0 (clipping at 255
    moves a bright saturated colour by about 0.4) and the second at 0.

    Args:
        a: (3,) a colour, 0..255 per channel.
        b: (3,) another, in the same channel order.
    """
    chroma_a, light_a = _chroma_and_lightness(a)
    chroma_b, light_b = _chroma_and_lightness(b)
    chroma = float(np.linalg.norm(chroma_a - chroma_b))
    lightness = max(0.0, abs(math.log(light_a / light_b)) - math.log(LIGHTNESS_FREE_RATIO))
    return chroma / CHROMA_UNIT + lightness / LIGHTNESS_UNIT


def colour_match(a: np.ndarray, b: np.ndarray, tolerance: float = MATCH_TOLERANCE) -> bool:
    """Ours: the same clothes when :func:`colour_distance` is below ``tolerance`` (default 1: chromaticities
    within 0.08 of each other and brightness within 1.7x, or a trade of the two)."""
    return colour_distance(a, b) < tolerance
