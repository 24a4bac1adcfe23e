"""The vendor course's lane pipeline, written out plainly as the baseline to compare ours against.

Full-frame LAB conversion, 3x3 Gaussian blur, ``inRange``, 3x3 erode and dilate, then the weighted
ROI-band centroid. Used by tests and benchmarks only; roverbt's detector is :mod:`roverbt.perception.lane`.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

_KERNEL = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))


def vendor_binary(rgb: np.ndarray, lo: tuple[int, ...], hi: tuple[int, ...]) -> np.ndarray:
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    blur = cv2.GaussianBlur(lab, (3, 3), 3)
    mask = cv2.inRange(blur, lo, hi)
    return cv2.dilate(cv2.erode(mask, _KERNEL), _KERNEL)


def vendor_lane(rgb: np.ndarray, lo: tuple[int, ...], hi: tuple[int, ...],
                rois: tuple[tuple[int, int, int, int, float], ...]) -> tuple[float | None, float]:
    """Returns (angle in degrees or None, max_center_x or -1) as the vendor's detector computes them."""
    binary = vendor_binary(rgb, lo, hi)
    h, w = binary.shape[:2]
    centres = []
    for y0, y1, x0, x1, _ in rois:
        contours = cv2.findContours(binary[y0:y1, x0:x1], cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_TC89_L1)[-2]
        scored = [(c, math.fabs(cv2.contourArea(c))) for c in contours]
        scored = [cs for cs in scored if cs[1] > 30]
        if not scored:
            centres.append(-1.0)
            continue
        best = max(scored, key=lambda cs: cs[1])[0]
        box = np.intp(cv2.boxPoints(cv2.minAreaRect(best)))
        centres.append((box[0, 0] + box[2, 0]) / 2)
    max_center_x = -1.0
    weighted = 0.0
    for cx, roi in zip(centres, rois, strict=True):
        if cx != -1:
            max_center_x = max(max_center_x, cx)
            weighted += cx * roi[-1]
    if weighted == 0:
        return None, max_center_x
    return math.degrees(-math.atan((weighted - w / 2.0) / (h / 2.0))), max_center_x
