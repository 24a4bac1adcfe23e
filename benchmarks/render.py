"""Simulator camera rendering, ms per 640x480 frame, clean and with degradations.

    python benchmarks/render.py [--frames N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table, time_ms  # noqa: E402

from roverbt.common.camera_model import CameraModel  # noqa: E402
from roverbt.common.course import load_course  # noqa: E402
from roverbt.hardware.sim.renderer import Renderer, RenderOptions  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    world = load_course()
    renderer = Renderer(world, CameraModel())
    rng = np.random.default_rng(0)
    poses = []
    for i in range(args.frames):
        x, y, h = world.track.pose_at(i * world.track.length / args.frames, world.lane_centre_offset())
        poses.append((x, y, h))
    rows = []
    for name, opts in (("clean", None), ("noise+blur+light", RenderOptions(6.0, 0.8, 0.8, (1.05, 1.0, 0.95)))):
        it = iter(poses * 2)
        ms = time_ms(lambda opts=opts, it=it: renderer.render(next(it), "red", opts, rng), args.frames)
        rows.append((name, float(np.median(ms)), float(np.percentile(ms, 95)), float(ms.mean())))
    print(f"simulator render, {args.frames} poses around the loop")
    print(table(rows, ("frame", "median ms", "p95 ms", "mean ms")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
