"""Latency a remote worker adds per frame: ``roverbt worker serve`` in another process over zenoh (loopback TCP)
against the same worker in-process.

    python benchmarks/remote_worker_latency.py [--worker lane] [--frames 200] [--compressed]

In-process: the camera message decoded and the worker run on it (what ``--backend ros2`` does with a local
worker). Remote: from the camera message's publication to its result decoded on the controller's side (the
worker process decodes the frame, runs, encodes its entries; the result crosses back). One frame in flight at a
time, at 20 frames per second, so the figures are latency, not throughput. Needs the ros2 extra.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import road_frames, table  # noqa: E402

from roverbt.common import keys  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.hardware.ros2 import messages as m  # noqa: E402
from roverbt.hardware.ros2.transport import ZenohTransport  # noqa: E402
from roverbt.remote_workers import decode_result, results_key  # noqa: E402
from roverbt.workers import get_worker  # noqa: E402

PERIOD_S = 0.05


def _free_endpoint() -> str:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def _stats(ms: list[float]) -> tuple[float, float]:
    values = sorted(ms)
    return float(np.median(values)), values[min(len(values) - 1, math.ceil(0.95 * len(values)) - 1)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", default="lane", help="a registered worker (default lane)")
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--compressed", action="store_true", help="frames as JPEG CompressedImages")
    args = parser.parse_args()
    endpoint = _free_endpoint()
    transport = "compressed" if args.compressed else "raw"
    config = Config().with_overrides({"ros2": {"endpoint": endpoint, "image_transport": transport}})
    ros2 = config.ros2
    _, _, frames = road_frames(args.frames, seed=5)
    encode = (lambda f, t: m.compressed_image(f, t, quality=ros2.jpeg_quality)) if args.compressed else m.image
    decode = m.compressed_frame if args.compressed else m.image_frame

    worker = get_worker(args.worker).make(config)
    local_ms = []
    for frame in frames:
        payload = encode(frame, time.time())
        t0 = time.perf_counter()
        image, stamp = decode(payload)
        worker.process(image, stamp)
        local_ms.append((time.perf_counter() - t0) * 1e3)

    router = ZenohTransport(endpoint, "listen")
    config_file = Path(f"/tmp/roverbt-latency-{os.getpid()}.yaml")
    config_file.write_text(f"ros2: {{endpoint: '{endpoint}', image_transport: {transport}}}\n")
    proc = subprocess.Popen([sys.executable, "-m", "roverbt.cli", "worker", "serve", args.worker, "--connect", endpoint,
                             "--config", str(config_file), "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    arrivals: dict[float, float] = {}
    got = threading.Condition()
    known = {k.path: k for k in keys.registered()}

    def on_result(payload: bytes) -> None:
        now = time.perf_counter()
        header, _ = decode_result(payload, lambda s: s, known)
        with got:
            arrivals[header["frame_stamp"]] = now
            got.notify_all()

    subscription = router.subscribe_key(results_key(ros2, args.worker), on_result)
    publisher = router.publisher(ros2.camera_topic, "", reliable=False)
    remote_ms, lost = [], 0
    try:
        assert proc.stderr is not None
        ready = proc.stderr.readline()
        if "connected to" not in ready:
            print(f"the worker did not start: {ready}{proc.stderr.read()[-2000:]}", file=sys.stderr)
            return 1
        warmup = [frames[0]] * 10
        for i, frame in enumerate(warmup + frames):
            stamp = time.time()
            payload = encode(frame, stamp)
            stamp = m.header_stamp(payload)
            t0 = time.perf_counter()
            publisher.put(payload)
            with got:
                got.wait_for(lambda s=stamp: s in arrivals, timeout=2.0)
                arrived = arrivals.get(stamp)
            if i >= len(warmup):
                if arrived is None:
                    lost += 1
                else:
                    remote_ms.append((arrived - t0) * 1e3)
            time.sleep(max(0.0, PERIOD_S - (time.perf_counter() - t0)))
    finally:
        subscription.close()
        router.close()
        proc.terminate()
        proc.communicate(timeout=10)
        config_file.unlink(missing_ok=True)
    if not remote_ms:
        print("no result came back from the remote worker", file=sys.stderr)
        return 1
    lm, lp = _stats(local_ms)
    rm, rp = _stats(remote_ms)
    added = [r - lm for r in remote_ms]
    am, ap = _stats(added)
    print(f"worker {args.worker}, {len(frames)} frames {frames[0].shape[1]}x{frames[0].shape[0]} ({transport}), "
          f"loopback TCP, one frame in flight")
    print(table([("in-process (decode + process)", lm, lp), ("remote (publish -> result decoded)", rm, rp),
                 ("added (remote - in-process median)", am, ap)], ("path", "median ms", "p95 ms")))
    if lost:
        print(f"{lost} frames got no result within 2 s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
