"""Lockstep rate of the whole self-driving course with the detector in the loop, per chassis.

    python benchmarks/self_driving.py [--trials N] [--seed S] [--target 100]

Drives full trials (start to parked, with the trials' lighting and noise) and counts every tick: render,
lane and road-object workers (the ONNX detector on every frame), the tree, the world step and the scoring.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.common.course import load_course  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.modes import get_mode  # noqa: E402
from roverbt.trees.self_driving.trials import run_trial, trial_setups  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2, help="trials per chassis (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--target", type=float, default=100.0, help="ticks/s the figure is checked against")
    args = parser.parse_args()
    config = get_mode("self-driving").configured(Config())
    world = load_course(config.course.map)
    setups = trial_setups(world, args.trials, args.seed)
    rows, ok = [], True
    for chassis in ("mecanum", "ackermann", "tank"):
        results = [run_trial(config, chassis, world, s, args.seed * 1000 + i) for i, s in enumerate(setups)]
        ticks, wall = sum(r.ticks for r in results), sum(r.wall_s for r in results)
        rate = ticks / wall
        ok &= rate >= args.target
        rows.append((chassis, len(results), sum(r.parked for r in results), ticks, wall, rate, 1e3 / rate))
    print(f"self-driving course, lockstep with the detector on every frame, {args.trials} trials per chassis "
          f"(seed {args.seed}, sim dt {config.sim.dt_s:.4f} s)")
    print(table(rows, ("chassis", "trials", "parked", "ticks", "wall s", "ticks/s", "ms/tick")))
    print(f"target >= {args.target:.0f} ticks/s: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
