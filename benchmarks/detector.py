"""Road-object detector, ms per frame: preprocessing, inference and decoding, at 1 and 2 threads.

    python benchmarks/detector.py [--model FILE] [--other FILE ...] [--frames N]

Frames are labelled simulator frames (the evaluation's generator, seed 1000). ``--other`` adds any
YOLO ONNX export with the six road classes (e.g. a YOLOv5n at the same input size) for comparison.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.perception.object_detector import ModelError, ObjectDetector  # noqa: E402
from roverbt.tools.detection_frames import DetectionFrames  # noqa: E402


def measure(model: str | None, threads: int, frames: list[np.ndarray], names: str | None) -> dict[str, np.ndarray]:
    det = ObjectDetector(model, names=names, confidence=0.5, threads=threads)
    times: dict[str, list[float]] = {"preprocess": [], "inference": [], "decode": [], "total": []}
    for i, frame in enumerate(itertools.chain(frames[:10], frames)):
        t0 = time.perf_counter()
        blob, place = det.preprocess(frame)
        t1 = time.perf_counter()
        out = det.infer(blob)
        t2 = time.perf_counter()
        det.postprocess(out, place, frame.shape)
        t3 = time.perf_counter()
        if i < 10:
            continue  # warm-up
        for k, v in zip(times, (t1 - t0, t2 - t1, t3 - t2, t3 - t0), strict=True):
            times[k].append(v * 1e3)
    return {k: np.array(v) for k, v in times.items()} | {"input": det.input_size}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", help="our model (default: the shipped one)")
    parser.add_argument("--other", action="append", default=[], help="another YOLO ONNX export to compare")
    parser.add_argument("--names", help="names file for --other models without names metadata")
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    source = DetectionFrames(seed=1000)
    frames = [source.sample().image for _ in range(args.frames)]
    rows = []
    for label, model in [("ours", args.model)] + [(Path(o).name, o) for o in args.other]:
        for threads in (1, 2):
            try:
                t = measure(model, threads, frames, None if label == "ours" else args.names)
            except ModelError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            rows.append((label, f"{t['input'][0]}x{t['input'][1]}", threads,
                         *(float(f(t[k])) for k in ("preprocess", "inference", "decode", "total")
                           for f in (np.median, lambda a: np.percentile(a, 95)))))
    print(f"road-object detector on {len(frames)} rendered 640x480 frames")
    print(table(rows, ("model", "input", "threads", "pre med", "pre p95", "infer med", "infer p95", "decode med",
                       "decode p95", "total med", "total p95")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
