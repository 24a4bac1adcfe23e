"""Small helpers shared by the benchmark scripts."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap, load_course
from roverbt.hardware.sim.renderer import Renderer, RenderOptions


def time_ms(fn: Callable[[], object], repeat: int) -> np.ndarray:
    """Milliseconds per call of ``fn``, ``repeat`` times (after one warm-up call)."""
    fn()
    out = np.empty(repeat)
    for i in range(repeat):
        t0 = time.perf_counter()
        fn()
        out[i] = (time.perf_counter() - t0) * 1e3
    return out


def road_frames(n: int, seed: int = 0) -> tuple[CourseMap, Renderer, list[np.ndarray]]:
    """``n`` rendered frames from random poses around the outer lane, with mild noise and lighting changes."""
    world = load_course()
    renderer = Renderer(world, CameraModel())
    rng = np.random.default_rng(seed)
    frames = []
    for _ in range(n):
        s = rng.uniform(0, world.track.length)
        x, y, h = world.track.pose_at(s, world.lane_centre_offset() + rng.uniform(-0.1, 0.1))
        opts = RenderOptions(noise_std=rng.uniform(0, 6), brightness=rng.uniform(0.7, 1.2))
        frames.append(renderer.render((x, y, h + rng.uniform(-0.3, 0.3)), "red", opts, rng))
    return world, renderer, frames


def table(rows: list[tuple], header: tuple[str, ...]) -> str:
    cells = [header] + [tuple(f"{v:.3f}" if isinstance(v, float) and not math.isnan(v) else str(v) for v in r)
                        for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
