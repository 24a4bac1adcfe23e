"""Lane perception, ms per frame: roverbt's detector and the vendor pipeline on the same rendered frames.

    python benchmarks/lane.py [--frames N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import road_frames, table  # noqa: E402

from roverbt.perception.lane import DEFAULT_ROIS, LaneDetector  # noqa: E402
from roverbt.perception.lane_vendor import vendor_lane  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=3, help="passes over the frames (interleaved)")
    args = parser.parse_args()
    _, _, frames = road_frames(args.frames)
    det = LaneDetector()
    import time

    ours, vendor = [], []
    for _ in range(args.rounds):  # interleave so both see the same machine state
        for f in frames:
            t0 = time.perf_counter()
            det(f)
            t1 = time.perf_counter()
            vendor_lane(f, det.lo, det.hi, DEFAULT_ROIS)
            t2 = time.perf_counter()
            ours.append((t1 - t0) * 1e3)
            vendor.append((t2 - t1) * 1e3)
    agree = found = both_none = 0
    for f in frames:
        a = det(f).angle
        b, _ = vendor_lane(f, det.lo, det.hi, DEFAULT_ROIS)
        if a is None and b is None:
            both_none += 1
        elif a is not None and b is not None:
            found += 1
            agree += abs(a - b) <= 0.5
    o, v = np.array(ours), np.array(vendor)
    rows = [("roverbt", float(np.median(o)), float(np.percentile(o, 95)), float(o.mean())),
            ("vendor pipeline", float(np.median(v)), float(np.percentile(v, 95)), float(v.mean()))]
    print(f"lane perception on {len(frames)} rendered 640x480 frames x {args.rounds} rounds")
    print(table(rows, ("detector", "median ms", "p95 ms", "mean ms")))
    print(f"speed-up (median): {np.median(v) / np.median(o):.2f}x")
    print(f"angle within 0.5 deg of the vendor's: {agree}/{found} frames with a line; "
          f"both 'no line': {both_none}; disagreements on 'no line': {len(frames) - found - both_none}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
