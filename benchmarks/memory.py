"""Peak memory of long lockstep runs: a long run must hold its memory (target: under 5 MB more than a short one).

    python benchmarks/memory.py [--mode lane-keeping] [--short 10000] [--long 200000]

Each run is a fresh process (`roverbt run MODE --ticks N --json`); its peak RSS comes from the operating
system. The long default takes about 15 minutes on two cores.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
from pathlib import Path


def peak_rss_mb(mode: str, ticks: int) -> tuple[float, dict]:
    """(peak RSS in MB, the run's summary) of one run in a child process."""
    roverbt = Path(sys.executable).with_name("roverbt")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    done = subprocess.run([str(roverbt), "run", mode, "--ticks", str(ticks), "--json", "--no-view"],
                          capture_output=True, text=True, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if after < before:
        raise RuntimeError("peak RSS of the children went down: run each measurement in its own process")
    return after / 1024.0, json.loads(done.stdout)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", default="lane-keeping")
    parser.add_argument("--short", type=int, default=10_000, help="ticks of the short run")
    parser.add_argument("--long", type=int, default=200_000, help="ticks of the long run")
    parser.add_argument("--target-mb", type=float, default=5.0)
    args = parser.parse_args()
    short_mb, short = peak_rss_mb(args.mode, args.short)
    long_mb, long = peak_rss_mb(args.mode, args.long)  # children's peak only rises: the long run goes second
    growth = long_mb - short_mb
    print(f"{args.mode}: {args.short} ticks peak RSS {short_mb:.1f} MB ({short['ticks_per_second']} ticks/s); "
          f"{args.long} ticks {long_mb:.1f} MB ({long['ticks_per_second']} ticks/s); growth {growth:+.1f} MB")
    print(f"target growth < {args.target_mb} MB: {'met' if growth < args.target_mb else 'NOT met'}")
    return 0 if growth < args.target_mb else 1


if __name__ == "__main__":
    sys.exit(main())
