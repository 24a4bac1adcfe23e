"""Per-frame time of each MediaPipe worker at 640x480 in video (tracking) mode, and of a fingertip-drawing tick.

    python benchmarks/human.py [--frames N] [--target-pose-ms 35]

The frames are a public-domain photo (scikit-image's astronaut: a person's upper body and face) scaled to
640x480 and shifted a few pixels each frame, like a person moving slightly in front of the camera. Objectron is
skipped when its model files are not installed (the wheel lacks them).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table, time_ms  # noqa: E402

from roverbt.common import keys  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.perception.human.model_files import ModelFileError  # noqa: E402
from roverbt.testing import TreeHarness  # noqa: E402
from roverbt.workers import get_worker  # noqa: E402

WORKERS = ("pose", "hands", "face", "face-mesh", "segmentation", "objectron")


def video_frames(n: int) -> list[np.ndarray]:
    spec = importlib.util.find_spec("skimage")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("benchmarks/human.py needs scikit-image (the test extra) for its photo")
    path = Path(next(iter(spec.submodule_search_locations))) / "data" / "astronaut.png"
    photo = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    base = cv2.resize(photo, (480, 480))
    frames = []
    for i in range(n):
        frame = np.full((480, 640, 3), 90, np.uint8)
        dx = int(80 + 20 * np.sin(i / 10))
        frame[:, dx:dx + 480] = base
        frames.append(frame)
    return frames


def time_per_frame(worker, frames: list[np.ndarray], repeat: int) -> np.ndarray:
    """Milliseconds of ``worker.process`` on consecutive frames."""
    it = iter(frames)
    return time_ms(lambda: worker.process(next(it, frames[-1]), 0.0), repeat)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--target-pose-ms", type=float, default=35.0, help="pose median the figure is checked against")
    args = parser.parse_args()
    frames = video_frames(args.frames + 5)
    config = Config()
    rows, ok = [], True
    for name in WORKERS:
        try:
            worker = get_worker(name).make(config)
        except ModelFileError as exc:
            rows.append((name, "-", "-", f"skipped: {str(exc)[:60]}..."))
            continue
        for frame in frames[:5]:
            worker.process(frame, 0.0)
        ms = time_per_frame(worker, frames[5:], args.frames - 1)
        worker.close()
        median, p95 = float(np.median(ms)), float(np.percentile(ms, 95))
        if name == "pose":
            ok &= median <= args.target_pose_ms
        rows.append((name, median, p95, ""))
    hands = get_worker("hands").make(config)
    harness = TreeHarness("fingertip-drawing", fingertip_drawing={"camera_servo_s": 0.0})  # camera up at once
    it = iter(frames)

    def tick() -> None:
        frame = next(it, frames[-1])
        harness.set(keys.HANDS, hands.process(frame, harness.now)[keys.HANDS])
        harness.tick()

    tick_ms = time_ms(tick, args.frames - 1)
    hands.close()
    rows.append(("fingertip-drawing tick (hands + tree)", float(np.median(tick_ms)), float(np.percentile(tick_ms, 95)),
                 ""))
    print(f"MediaPipe workers at 640x480, video (tracking) mode, {args.frames} frames each")
    print(table(rows, ("worker", "median ms", "p95 ms", "note")))
    print(f"pose median <= {args.target_pose_ms:.0f} ms: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
