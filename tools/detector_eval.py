"""``roverbt eval-detector``: the detector on fresh simulator frames, scored against projected labels."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from roverbt.common.course import CourseMap
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.perception.detection_metrics import Box, DetectionTally
from roverbt.perception.object_detector import ObjectDetector
from roverbt.perception.yolo_decode import iou_matrix
from roverbt.tools.detection_frames import DetectionFrames

EVAL_SEED = 1000  # `roverbt dataset` uses seeds S, S+1, S+2 from 0: evaluation frames are never training frames
AP_CONFIDENCE = 0.01  # AP needs the whole precision-recall curve, so scoring keeps low-scored boxes


def evaluate_detector(detector: ObjectDetector, frames: int, seed: int = EVAL_SEED,
                      world: CourseMap | None = None) -> dict[str, Any]:
    """Scores ``detector`` on ``frames`` rendered frames.

    Returns:
        frames, map50, ap50_per_class, false_positive_rate_empty (share of prop-free frames with a detection
        at the detector's confidence), precision and recall at that confidence, the best-F1 threshold,
        labels per class, how well found labels are placed (mean IoU; the bottom edge's error in pixels, which
        ground distances come from) and the per-frame latency (preprocess + inference + decode) median / p95 in ms.
    """
    source = DetectionFrames(world, seed=seed)
    tally = DetectionTally(ROAD_CLASSES)
    operating = detector.confidence
    empty = empty_with_detection = 0
    latency: list[float] = []
    ious: list[float] = []
    bottom_errors: list[float] = []
    for _ in range(frames):
        frame = source.sample()
        t0 = time.perf_counter()
        blob, place = detector.preprocess(frame.image)
        output = detector.infer(blob)
        found = detector.postprocess(output, place, frame.image.shape)
        latency.append(time.perf_counter() - t0)
        scored = detector.postprocess(output, place, frame.image.shape, confidence=AP_CONFIDENCE)
        tally.add([Box(d.name, d.box, d.score) for d in scored], [Box(b.name, b.box) for b in frame.labels],
                  [Box(b.name, b.box) for b in frame.ignored])
        for label in frame.labels:
            same = [d for d in found if d.name == label.name]
            if same:
                overlap = iou_matrix(np.array([label.box]), np.array([d.box for d in same]))[0]
                k = int(overlap.argmax())
                if overlap[k] >= 0.5:
                    ious.append(float(overlap[k]))
                    bottom_errors.append(abs(same[k].box[3] - label.box[3]))
        if not frame.labels and not frame.ignored:
            empty += 1
            empty_with_detection += bool(found)
    ap = tally.ap50()
    present = [v for v in ap.values() if not np.isnan(v)]
    precision, recall = tally.precision_recall(operating)
    best_t, best_f1 = tally.best_f1_threshold()
    ms = np.array(latency) * 1000.0
    return {
        "model": str(detector.path),
        "layout": detector.layout,
        "frames": frames,
        "seed": seed,
        "map50": round(float(np.mean(present)), 4) if present else None,
        "ap50_per_class": {c: (None if np.isnan(v) else round(v, 4)) for c, v in ap.items()},
        "labels_per_class": {c: tally.labels.get(c, 0) for c in ROAD_CLASSES},
        "confidence": operating,
        "precision": round(precision, 4),
        "recall": round(recall, 4),
        "best_f1_threshold": best_t,
        "best_f1": round(best_f1, 4),
        "empty_frames": empty,
        "false_positive_rate_empty": round(empty_with_detection / empty, 4) if empty else None,
        "matched_iou_mean": round(float(np.mean(ious)), 4) if ious else None,
        "bottom_edge_error_px_median": round(float(np.median(bottom_errors)), 2) if bottom_errors else None,
        "bottom_edge_error_px_p95": round(float(np.percentile(bottom_errors, 95)), 2) if bottom_errors else None,
        "latency_ms_median": round(float(np.median(ms)), 3),
        "latency_ms_p95": round(float(np.percentile(ms, 95)), 3),
    }
