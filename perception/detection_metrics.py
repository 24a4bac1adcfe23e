"""Detection quality: matching detections to labelled boxes, AP at IoU 0.5 per class, error rates.

Matching is greedy by score within a class: a detection is a true positive when it overlaps a still
unmatched label by IoU >= 0.5, *ignored* when it lies on a prop that was in view but too hidden or
too small to be a label, and a false positive otherwise. AP is the area under the all-point
interpolated precision-recall curve (the VOC 2010+ definition).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from roverbt.perception.yolo_decode import iou_matrix

IOU_MATCH = 0.5


@dataclass(frozen=True)
class Box:
    """A class name and an x1 y1 x2 y2 box (a label, or a detection with its score)."""

    name: str
    box: tuple[float, float, float, float]
    score: float = 1.0


def _ioa(det: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Intersection over the detection's area, (N, M)."""
    lt = np.maximum(det[:, None, :2], other[None, :, :2])
    rb = np.minimum(det[:, None, 2:], other[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(axis=2)
    area = np.clip(det[:, 2:] - det[:, :2], 1e-9, None).prod(axis=1)
    return inter / area[:, None]


def match_frame(detections: Sequence[Box], labels: Sequence[Box], ignored: Sequence[Box] = ()) -> list[bool | None]:
    """Per detection: True (matches a label), False (false positive) or None (on an ignored prop)."""
    out: list[bool | None] = [False] * len(detections)
    order = sorted(range(len(detections)), key=lambda i: -detections[i].score)
    used: set[int] = set()
    for i in order:
        d = detections[i]
        same = [j for j, g in enumerate(labels) if g.name == d.name and j not in used]
        if same:
            ious = iou_matrix(np.array([d.box]), np.array([labels[j].box for j in same]))[0]
            k = int(ious.argmax())
            if ious[k] >= IOU_MATCH:
                used.add(same[k])
                out[i] = True
                continue
        hidden = [g for g in ignored if g.name == d.name]
        if hidden:
            boxes = np.array([g.box for g in hidden])
            a = np.array([d.box])
            if (iou_matrix(a, boxes) >= IOU_MATCH).any() or (_ioa(a, boxes) >= IOU_MATCH).any():
                out[i] = None
    return out


def average_precision(scores: np.ndarray, hits: np.ndarray, labels: int) -> float:
    """All-point interpolated AP of detections (``scores``, ``hits`` True for a true positive)."""
    if labels == 0:
        return float("nan")
    order = np.argsort(-scores, kind="stable")
    tp = np.cumsum(hits[order])
    fp = np.cumsum(~hits[order])
    recall = tp / labels
    precision = tp / np.maximum(tp + fp, 1)
    r = np.concatenate([[0.0], recall, [recall[-1] if len(recall) else 0.0]])
    p = np.concatenate([[1.0], precision, [0.0]])
    p = np.maximum.accumulate(p[::-1])[::-1]
    return float(np.sum((r[1:] - r[:-1]) * p[1:]))


@dataclass
class DetectionTally:
    """Accumulates matched detections over frames, per class."""

    classes: tuple[str, ...]
    scores: dict[str, list[float]] = field(default_factory=dict)
    hits: dict[str, list[bool]] = field(default_factory=dict)
    labels: dict[str, int] = field(default_factory=dict)

    def add(self, detections: Sequence[Box], labels: Sequence[Box], ignored: Sequence[Box] = ()) -> None:
        for d, hit in zip(detections, match_frame(detections, labels, ignored), strict=True):
            if hit is None:
                continue
            self.scores.setdefault(d.name, []).append(d.score)
            self.hits.setdefault(d.name, []).append(hit)
        for g in labels:
            self.labels[g.name] = self.labels.get(g.name, 0) + 1

    def ap50(self) -> dict[str, float]:
        return {c: average_precision(np.array(self.scores.get(c, []), float), np.array(self.hits.get(c, []), bool),
                                     self.labels.get(c, 0)) for c in self.classes}

    def precision_recall(self, threshold: float) -> tuple[float, float]:
        """Precision and recall over all classes of detections scored at least ``threshold``."""
        tp = fp = 0
        for c in self.classes:
            s, h = np.array(self.scores.get(c, []), float), np.array(self.hits.get(c, []), bool)
            keep = s >= threshold
            tp += int(h[keep].sum())
            fp += int((~h[keep]).sum())
        total = sum(self.labels.values())
        return (tp / (tp + fp) if tp + fp else 1.0), (tp / total if total else 1.0)

    def best_f1_threshold(self, candidates: Sequence[float] = tuple(np.round(np.arange(0.05, 0.96, 0.05), 2))
                          ) -> tuple[float, float]:
        """The score threshold with the best F1 over all classes, and that F1."""
        best = (0.5, -1.0)
        for t in candidates:
            p, r = self.precision_recall(float(t))
            f1 = 2 * p * r / (p + r) if p + r else 0.0
            if f1 > best[1] + 1e-9:
                best = (float(t), f1)
        return best
