"""Parking planner solve times: cold and warm-started, per chassis and slot type, with iteration counts.

Cold: a fresh solve from a random start (+-20 cm along, +-10 cm across, +-8 deg). Warm: a re-plan
from a point 1 s into the previous plan, nudged by 2 cm, starting from the previous solution (what
the executor does when the tracking error grows).

    python benchmarks/parking.py [--starts N]
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.planning.parking_planner import PlanningError, PlanResult  # noqa: E402
from roverbt.planning.parking_scenes import SLOT_KINDS, default_scene, planner_for  # noqa: E402


@dataclass
class Row:
    """One chassis and slot: request times and iterations (cold: False, warm: True), failures, longest solve."""

    times: dict[bool, list[float]] = field(default_factory=lambda: {False: [], True: []})
    iterations: dict[bool, list[int]] = field(default_factory=lambda: {False: [], True: []})
    fails: int = 0
    longest: float = 0.0

    def request(self, pl, scene, kind: str, start, warm_from: PlanResult | None = None) -> PlanResult | None:
        """One plan request (a re-plan from ``warm_from``), recorded; None when it failed."""
        warm = warm_from is not None
        try:
            r = pl.plan(start, scene.goal, list(scene.obstacles), warm_from=warm_from,
                        via=scene.via_for(kind, start, pl.n), fallback_via=scene.fallback_via_for(kind, start, pl.n))
        except PlanningError as exc:
            self.fails += 1
            self.longest = max(self.longest, exc.longest_solve_ms)
            return None
        self.times[warm].append(r.solve_ms)
        self.iterations[warm].append(r.iterations)
        self.longest = max(self.longest, r.longest_solve_ms)
        return r


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=20)
    parser.add_argument("--cap", type=float, default=1.0, help="wall-time cap of one IPOPT solve, s")
    args = parser.parse_args()
    rows = []
    rng = np.random.default_rng(0)
    for kind in ("mecanum", "ackermann", "tank"):
        for slot in SLOT_KINDS:
            scene = default_scene(slot)
            pl = planner_for(kind, scene, cap_s=args.cap)
            row = Row()
            for _ in range(args.starts):
                start = (scene.start[0] + rng.uniform(-0.2, 0.2), scene.start[1] + rng.uniform(-0.1, 0.1),
                         scene.start[2] + math.radians(rng.uniform(-8, 8)))
                r = row.request(pl, scene, kind, start)
                if r is not None:
                    x, y, th = r.trajectory.centre_pose(r.trajectory.state_at(1.0))
                    row.request(pl, scene, kind, (x + 0.02, y - 0.02, th), warm_from=r)
            cold, cold_it = row.times[False], row.iterations[False]
            warm, warm_it = row.times[True], row.iterations[True]
            c, wm = np.array(cold or [math.nan]), np.array(warm or [math.nan])
            rows.append((kind, slot, float(np.median(c)), float(np.percentile(c, 95)), float(c.max()),
                         int(np.median(cold_it or [0])), float(np.median(wm)), float(np.percentile(wm, 95)),
                         float(wm.max()), int(np.median(warm_it or [0])), row.longest, row.fails))
    print(f"parking planner, {args.starts} random starts per row, solve cap {args.cap:.1f} s (x3 attempts at most)")
    print(table(rows, ("chassis", "slot", "cold med ms", "cold p95", "cold max", "cold it", "warm med ms",
                       "warm p95", "warm max", "warm it", "longest solve", "failures")))
    print("cold / warm: whole requests (up to 3 solves); longest solve: the longest single IPOPT solve, "
          f"each capped at {args.cap * 1e3:.0f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
