"""Lockstep ticks per second (render, perceive, commit, tick, act, step) for a mode, per chassis.

    python benchmarks/lockstep.py [--mode lane-keeping] [--ticks N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.config import Config  # noqa: E402
from roverbt.lockstep import LockstepRunner, StopAfter  # noqa: E402
from roverbt.modes import get_mode  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", default="lane-keeping")
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--target", type=float, default=300.0, help="ticks/s the figure is checked against")
    args = parser.parse_args()
    rows = []
    ok = True
    for chassis in ("mecanum", "ackermann", "tank"):
        runner = LockstepRunner(get_mode(args.mode), Config(), chassis, seed=0)
        s = runner.run(StopAfter(ticks=args.ticks))
        rate = s["ticks"] / s["wall_seconds"]
        ok &= rate >= args.target
        rows.append((chassis, s["ticks"], s["wall_seconds"], rate, 1e3 / rate))
    print(f"lockstep {args.mode}, {args.ticks} ticks per chassis (sim dt {Config().sim.dt_s:.4f} s)")
    print(table(rows, ("chassis", "ticks", "wall s", "ticks/s", "ms/tick")))
    print(f"target >= {args.target:.0f} ticks/s: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
