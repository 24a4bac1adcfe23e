"""Decoding of YOLO ONNX outputs into boxes, and class-aware non-maximum suppression.

Two output layouts are understood:

- YOLOv5 (and roverbt's own model): ``[1, N, 5 + C]`` rows of cx, cy, w, h, objectness, C class scores;
  a box's score is objectness times its best class score.
- YOLOv8 / YOLO11: ``[1, 4 + C, N]`` columns of cx, cy, w, h, C class scores (no objectness).

Boxes come out in network-input pixels as x1, y1, x2, y2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

YOLOV5 = "yolov5"
YOLOV8 = "yolov8"


class LayoutError(ValueError):
    """An output shape that matches neither layout."""


@dataclass(frozen=True)
class Candidates:
    """Boxes above the confidence threshold, before NMS: (N, 4) x1 y1 x2 y2, (N,) scores, (N,) class ids."""

    boxes: np.ndarray
    scores: np.ndarray
    class_ids: np.ndarray


def output_layout(shape: tuple, classes: int) -> str:
    """Which layout an output of ``shape`` has for ``classes`` classes.

    Raises:
        LayoutError: when the shape is neither ``[1, N, 5 + C]`` nor ``[1, 4 + C, N]``. Dynamic dimensions
            (None or a name) are accepted where N goes.
    """
    dims = tuple(shape)
    if len(dims) == 3 and (dims[0] in (1, None) or isinstance(dims[0], str)):
        if dims[2] == 5 + classes:
            return YOLOV5
        if dims[1] == 4 + classes:
            return YOLOV8
    raise LayoutError(f"output shape {list(dims)} matches neither YOLOv5 [1, N, {5 + classes}] "
                      f"nor YOLOv8 [1, {4 + classes}, N] for {classes} classes")


def decode(output: np.ndarray, layout: str, conf: float) -> Candidates:
    """Boxes whose score reaches ``conf`` from one image's raw output (batch dimension included)."""
    if layout == YOLOV5:
        rows = output[0]
        rows = rows[rows[:, 4] >= conf]  # objectness bounds the score: a cheap first cut
        cls_scores = rows[:, 5:] * rows[:, 4:5]
    elif layout == YOLOV8:
        rows = output[0].T
        cls_scores = rows[:, 4:]
    else:
        raise LayoutError(f"unknown layout {layout!r}")
    class_ids = cls_scores.argmax(axis=1) if len(rows) else np.zeros(0, np.int64)
    scores = cls_scores[np.arange(len(rows)), class_ids] if len(rows) else np.zeros(0, np.float32)
    keep = scores >= conf
    rows, scores, class_ids = rows[keep], scores[keep], class_ids[keep]
    half = rows[:, 2:4] / 2
    boxes = np.concatenate([rows[:, :2] - half, rows[:, :2] + half], axis=1)
    return Candidates(boxes.astype(np.float32), scores.astype(np.float32), class_ids.astype(np.int64))


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of boxes (N, 4) and (M, 4) as x1 y1 x2 y2."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(axis=2)
    area_a = np.clip(a[:, 2:] - a[:, :2], 0, None).prod(axis=1)
    area_b = np.clip(b[:, 2:] - b[:, :2], 0, None).prod(axis=1)
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-9)


def nms(c: Candidates, iou: float, max_detections: int = 100) -> Candidates:
    """Class-aware greedy NMS: a box suppresses lower-scored boxes of its own class overlapping it by > ``iou``."""
    order = np.argsort(-c.scores, kind="stable")
    if len(order) == 0:
        return c
    overlap = iou_matrix(c.boxes[order], c.boxes[order])
    same = c.class_ids[order][:, None] == c.class_ids[order][None, :]
    suppressed = np.zeros(len(order), bool)
    keep = []
    for i in range(len(order)):
        if suppressed[i]:
            continue
        keep.append(i)
        if len(keep) == max_detections:
            break
        suppressed |= (overlap[i] > iou) & same[i]
    idx = order[keep]
    return Candidates(c.boxes[idx], c.scores[idx], c.class_ids[idx])
