"""Lane keeping with the chassis on the wire: lockstep runs whose commands go over the serial backend to the
board emulator, the simulated car moving by the wheel speeds the emulator received.

    python benchmarks/serial_lane_keeping.py [--laps 3] [--seeds 0 1 2] [--chassis mecanum ackermann tank]

Exits 1 unless every run finishes its laps with 0 departures, every frame written reaches the emulator, and the
last motor frame on the wire is a stop.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.common.chassis_geometry import CHASSIS_TYPES  # noqa: E402
from roverbt.hardware.serial.protocol import MotorSpeeds  # noqa: E402
from roverbt.tools.board_loop import run_over_serial  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--laps", type=int, default=3)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--chassis", nargs="+", choices=CHASSIS_TYPES, default=list(CHASSIS_TYPES))
    args = parser.parse_args()
    rows, ok = [], True
    for chassis in args.chassis:
        for seed in args.seeds:
            s = run_over_serial("lane-keeping", chassis, args.laps, seed)
            last = s["last_motor_frame"]
            stopped = isinstance(last, MotorSpeeds) and not any(last.rps.values())
            good = (s["laps"] >= args.laps and s["departures"] == 0 and s["frames_received"] == s["frames_written"]
                    and stopped)
            ok &= good
            rows.append((chassis, seed, s["laps"], s["departures"], s["cross_track_rms_m"], s["cross_track_max_m"],
                         s["frames_written"], s["frames_received"], "stop" if stopped else "MOVING",
                         s["wall_seconds"]))
    print(f"lane keeping over the serial wire to the board emulator, {args.laps} laps per run")
    print(table(rows, ("chassis", "seed", "laps", "departures", "rms m", "max m", "frames sent", "received",
                       "last motor frame", "wall s")))
    print("all runs: " + ("laps done, 0 departures, every frame received, stopped" if ok else "NOT met"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
