"""What the live dashboard adds to a real-time run's tick time: lane keeping in the simulator, without and with the
dashboard (a page connected and receiving every update and frame), in alternating runs.

    python benchmarks/dashboard_overhead.py [--seconds 10] [--repeats 2] [--client ws|chromium|none]

A tick's time is its work: from the sensors read before the tree's tick to the end of the per-tick callbacks (the
dashboard's observer among them), on the wall clock; its CPU time (the tick thread's own) and the tick period (start
to start) are printed too.
The page is a websocket client in a process of its own (``ws``, default), headless Chromium (``chromium``, where it is
installed) or none. Target: the dashboard adds at most 10 % to the mean tick time. On a shared machine the mean
follows the other processes' bursts: the median and the observer's own time in the tick (its direct cost) are printed
beside it, and more ``--repeats`` steady the figures.
"""

from __future__ import annotations

import argparse
import asyncio
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table  # noqa: E402

from roverbt.common.clock import WallClock  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.dashboard.observer import DashboardObserver  # noqa: E402
from roverbt.dashboard.server import Dashboard  # noqa: E402
from roverbt.hardware.backends import BackendRequest  # noqa: E402
from roverbt.hardware.robot import Robot  # noqa: E402
from roverbt.hardware.sim.backend import open_sim  # noqa: E402
from roverbt.modes import get_mode  # noqa: E402
from roverbt.realtime import RealtimeRunner  # noqa: E402
from roverbt.session import TreeSession  # noqa: E402
from roverbt.watchdog import ChassisWatchdog  # noqa: E402


class WebsocketPage:
    """A page in a process of its own (as a browser is): reads every message the dashboard sends, counts the frames
    and prints the count when told to stop (its standard input closes)."""

    def __init__(self, url: str) -> None:
        self.process = subprocess.Popen([sys.executable, __file__, "--page", url], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, text=True)
        self.frames = 0

    def close(self) -> None:
        out, _ = self.process.communicate("", timeout=10)
        self.frames = int(out.strip() or 0)


def read_page(url: str) -> int:
    """The page process: reads the websocket until standard input closes; prints the frames received."""
    import aiohttp

    frames = 0
    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()

    async def read() -> None:
        nonlocal frames
        async with aiohttp.ClientSession() as session, session.ws_connect(url + "ws") as ws:
            while not done.is_set():
                try:
                    msg = await asyncio.wait_for(ws.receive(), 0.2)
                except TimeoutError:
                    continue
                if msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                    break
                frames += msg.type == aiohttp.WSMsgType.BINARY

    asyncio.run(read())
    print(frames)
    return 0


class ChromiumPage:
    """The dashboard's own page in headless Chromium (its frame counter read at the end)."""

    def __init__(self, url: str, executable: str) -> None:
        from playwright.sync_api import sync_playwright

        self._pw = sync_playwright().start()
        self._browser = self._pw.chromium.launch(executable_path=executable, headless=True, args=["--no-sandbox"])
        self.page = self._browser.new_page()
        self.page.goto(url)
        self.page.wait_for_selector("#connection[data-state=open]", timeout=10_000)
        self.frames = 0

    def close(self) -> None:
        self.frames = int(self.page.get_attribute("#camera", "data-frame") or 0)
        self._browser.close()
        self._pw.stop()


def one_run(seconds: float, dashboard: bool, client: str, seed: int) -> dict[str, Any]:
    """A real-time lane-keeping run in the simulator; returns its tick times (ms) and the dashboard's counts."""
    config, clock = Config(), WallClock()
    opened = open_sim(BackendRequest("mecanum", config, seed, None, clock.now))
    car = opened.camera.car
    watchdog = ChassisWatchdog(opened.devices["chassis"], clock.now, config.safety.watchdog_timeout_s)
    robot = Robot.from_devices(watchdog, "mecanum", opened.devices)
    session = TreeSession(get_mode("lane-keeping"), robot, config, clock, backend="sim")
    # No camera timeout: on a loaded machine a late frame must not end the measurement as a frozen camera.
    runner = RealtimeRunner(session, opened.camera, watchdog, config.runner.tick_hz, clock.now, None,
                            config.safety.watchdog_period_s)
    starts: list[float] = []
    cpu_starts: list[float] = []
    work: list[float] = []
    cpu: list[float] = []
    sense = session.sense

    def timed_sense(stamp: float) -> None:
        starts.append(time.perf_counter())
        cpu_starts.append(time.thread_time())
        sense(stamp)

    session.sense = timed_sense  # type: ignore[method-assign]
    dash = page = None
    observer = None
    if dashboard:
        dash = Dashboard(port=0)
        url = dash.start()
        observer = DashboardObserver.for_realtime(runner, dash, world=car.world, truth=car.truth)
        if client == "ws":
            page = WebsocketPage(url)
        elif client == "chromium":
            page = ChromiumPage(url, shutil.which("chromium") or "chromium")

    own: list[float] = []  # the observer's own time, in the tick

    def on_tick(r: RealtimeRunner) -> None:
        if observer is not None:
            t0 = time.perf_counter()
            observer(r)
            own.append(time.perf_counter() - t0)
        work.append(time.perf_counter() - starts[-1])
        cpu.append(time.thread_time() - cpu_starts[-1])

    try:
        summary = runner.run(seconds, on_tick, opened.threads)
    finally:
        if page is not None:
            page.close()
        if dash is not None:
            dash.close()
        opened.close()
    ms = np.array(work) * 1e3
    period = np.diff(np.array(starts)) * 1e3
    return {"ticks": summary["ticks"], "work_ms": ms, "cpu_ms": np.array(cpu) * 1e3, "period_ms": period,
            "own_ms": np.array(own or [0.0]) * 1e3,
            "updates": dash.updates if dash else 0, "encoded": dash.frames_encoded if dash else 0,
            "page_frames": getattr(page, "frames", 0), "laps": opened.summary().get("laps", 0)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="length of each run (default 10)")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each kind, alternating (default 2)")
    parser.add_argument("--client", choices=("ws", "chromium", "none"), default="ws")
    parser.add_argument("--target", type=float, default=10.0, help="most overhead allowed, %% of the mean tick")
    parser.add_argument("--page", metavar="URL", help=argparse.SUPPRESS)  # the page process (--client ws)
    args = parser.parse_args()
    if args.page:
        return read_page(args.page)
    if args.client == "chromium" and shutil.which("chromium") is None:
        print("no chromium installed: use --client ws")
        return 2
    results: dict[bool, list[dict[str, Any]]] = {False: [], True: []}
    for i in range(args.repeats):
        for with_dashboard in (False, True):
            results[with_dashboard].append(one_run(args.seconds, with_dashboard, args.client, seed=i))
    rows, stats = [], {}
    for with_dashboard, runs in results.items():
        work = np.concatenate([r["work_ms"] for r in runs])
        period = np.concatenate([r["period_ms"] for r in runs])
        cpu = np.concatenate([r["cpu_ms"] for r in runs])
        own = np.concatenate([r["own_ms"] for r in runs])
        stats[with_dashboard] = {"mean": float(work.mean()), "median": float(np.median(work)),
                                 "own": float(own.mean()) if with_dashboard else 0.0}
        rows.append(("with dashboard" if with_dashboard else "without", sum(r["ticks"] for r in runs),
                     float(work.mean()), float(np.median(work)), float(np.percentile(work, 95)), float(cpu.mean()),
                     stats[with_dashboard]["own"], float(period.mean()), float(np.percentile(period, 95)),
                     sum(r["updates"] for r in runs), sum(r["page_frames"] for r in runs)))
    base, dash = stats[False], stats[True]
    print(f"real-time lane keeping in the simulator, {args.repeats} x {args.seconds:.0f} s per kind, "
          f"page: {args.client}")
    print(table(rows, ("run", "ticks", "tick ms mean", "median", "p95", "cpu ms mean", "observer ms", "period ms",
                       "period p95", "updates", "frames at page")))
    on_mean = 100.0 * (dash["mean"] - base["mean"]) / base["mean"]
    on_median = 100.0 * (dash["median"] - base["median"]) / base["median"]
    direct = 100.0 * dash["own"] / base["mean"]
    pairs = [100.0 * (w["work_ms"].mean() - b["work_ms"].mean()) / b["work_ms"].mean()
             for b, w in zip(results[False], results[True], strict=True)]
    print("mean tick overhead per pair of runs: " + ", ".join(f"{p:+.1f} %" for p in pairs))
    ok = on_mean <= args.target
    print(f"overhead: {on_mean:+.1f} % on the mean tick (target <= {args.target:.0f} %: {'met' if ok else 'NOT met'}), "
          f"{on_median:+.1f} % on the median; the observer's own time is {direct:.1f} % of the mean tick")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
