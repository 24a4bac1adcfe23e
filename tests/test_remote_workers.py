"""Remote workers: a ``roverbt worker serve`` process feeds a mode's tree over zenoh, its results stamped with the
frame's time on the controller's clock; killing it makes them go stale and the tree stops the car.

The payload is checked on its own (real value types through the codec, frame stamps landing on the receiver's
clock, nothing outside roverbt decoded), then the whole path: the stand-in robot, a remote ``road-objects``
worker and ``roverbt run self-driving --backend ros2``, three processes on loopback.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")
pytest.importorskip("rosbags", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")

from ros2_procs import Listener, Proc, free_endpoint, write_config  # noqa: E402

from conftest import lane_pose  # noqa: E402
from roverbt.common import codec, keys  # noqa: E402
from roverbt.common.clock import SimClock  # noqa: E402
from roverbt.common.stamped import Stamped  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.hardware.ros2 import messages as m  # noqa: E402
from roverbt.hardware.ros2.transport import ZenohTransport  # noqa: E402
from roverbt.perception.lane_estimate import LaneEstimate  # noqa: E402
from roverbt.perception.object_detector import Detection  # noqa: E402
from roverbt.perception.workers import ROAD_OBJECT_KEYS  # noqa: E402
from roverbt.remote_workers import (  # noqa: E402
    FrameStamps,
    RemoteWorker,
    RemoteWorkerError,
    WorkerServer,
    build_workers,
    decode_result,
    encode_result,
    remote_keys,
    results_key,
)
from roverbt.workers import get_worker  # noqa: E402

CMD_KEY = "controller/cmd_vel"
HEADER_S = 1_765_000_123.5


def test_a_result_carries_roverbt_values_and_frame_stamps_onto_the_receivers_clock(renderer, world, rng) -> None:
    lane = get_worker("lane").make(Config())
    assert lane.process(renderer.render(lane_pose(world, 1.0), "red", None, rng), HEADER_S)[keys.LANE].line_y_m
    lost = lane.process(np.zeros((480, 640, 3), np.uint8), HEADER_S + 0.033)[keys.LANE]
    assert lost.line_y_m is None and lost.last_seen == HEADER_S  # the line was last seen a frame earlier
    detections = [Detection("red", 0.9, (1.0, 2.0, 30.0, 40.0), (1.2, 0.1)), Detection("go", 0.5, (5, 6, 7, 8))]
    mask = np.arange(12, dtype=np.float32).reshape(3, 4)
    entries = {keys.LANE: lost, keys.OBJECTS: detections, keys.SEGMENTATION: mask, keys.CROSSWALK_DISTANCE: None,
               keys.TRAFFIC_LIGHT: "red"}
    payload = encode_result("probe", 7, HEADER_S + 0.033, entries, recent_stamps=[HEADER_S], process_ms=4.2)
    local = {HEADER_S: 100.0, HEADER_S + 0.033: 100.04}
    header, out = decode_result(payload, local.get, {k.path: k for k in entries})
    assert header == {"worker": "probe", "seq": 7, "process_ms": 4.2, "frame_stamp": HEADER_S + 0.033}
    assert out[keys.OBJECTS] == detections and out[keys.TRAFFIC_LIGHT] == "red"
    assert out[keys.CROSSWALK_DISTANCE] is None
    assert np.array_equal(out[keys.SEGMENTATION], mask) and out[keys.SEGMENTATION].dtype == np.float32
    assert isinstance(out[keys.LANE], LaneEstimate) and out[keys.LANE].detection == lost.detection
    assert out[keys.LANE].last_seen == 100.0  # the earlier frame's stamp, on the receiver's clock
    with pytest.raises(codec.CodecError, match="does not declare"):
        decode_result(payload, local.get, {keys.LANE.path: keys.LANE})
    evil = json.loads(payload)
    evil["entries"][keys.TRAFFIC_LIGHT.path] = {"__dataclass__": "subprocess:Popen", "fields": {"args": "true"}}
    with pytest.raises(codec.CodecError, match="only roverbt's own dataclasses"):
        decode_result(json.dumps(evil).encode(), local.get, {k.path: k for k in entries})


def test_frame_stamps_map_header_stamps_to_arrivals_and_fall_back_to_the_offset() -> None:
    clock = SimClock(50.0)
    stamps = FrameStamps(clock.now, capacity=3)
    assert stamps.local(HEADER_S) is None  # nothing seen: its age cannot be told
    stamps.seen(HEADER_S)
    clock.advance(0.04)
    stamps.seen(HEADER_S + 0.033)
    assert stamps.local(HEADER_S) == 50.0 and stamps.local(HEADER_S + 0.033) == pytest.approx(50.04)
    assert stamps.local(HEADER_S + 0.066) == pytest.approx(50.04 + 0.033)  # not seen (yet): by the offset
    stamps.on_camera(m.image(np.zeros((2, 2, 3), np.uint8), HEADER_S + 1.0))
    assert stamps.local(HEADER_S + 1.0) == pytest.approx(50.04)
    assert FrameStamps(clock.now, header_offset=-HEADER_S).local(HEADER_S + 2) == pytest.approx(2.0)


def test_a_remote_worker_needs_the_ros2_backend() -> None:
    config = Config().with_overrides({"ros2": {"remote_workers": ["lane"]}})
    with pytest.raises(RemoteWorkerError, match="needs --backend ros2"):
        build_workers([get_worker("lane")], config, SimClock(), "sim")


def test_the_worker_serves_its_keys_and_results_and_the_subscriber_stamps_them() -> None:
    """In-process: a router publishes frames, a WorkerServer runs the lane worker on them, a RemoteWorker
    (the controller's side) returns the results as Stamped values at the frames' arrival times."""
    endpoint = free_endpoint()
    router = ZenohTransport(endpoint, "listen")
    config = Config().with_overrides({"ros2": {"endpoint": endpoint, "remote_workers": ["lane"]}})
    image = router.publisher(config.ros2.image_topic, m.IMAGE, reliable=False)
    server = WorkerServer(get_worker("lane"), config, ZenohTransport(endpoint, "connect"))
    remote = None
    try:
        answered = []

        def pump(seconds: float) -> None:  # the server's loop, stepped by the test
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline:
                answered.append(server.step(timeout_s=0.005))

        t = threading.Thread(target=pump, args=(1.5,), daemon=True)
        t.start()
        assert remote_keys(get_worker("lane"), config) == (keys.LANE,)  # answered by the server
        remote = RemoteWorker("lane", (keys.LANE,), config.ros2, time.monotonic)
        time.sleep(0.2)
        frame = np.zeros((480, 640, 3), np.uint8)
        sent_at = time.monotonic()
        image.put(m.image(frame, time.time()))
        entries = {}
        for _ in range(10):
            entries = remote.process(frame, 0.0)
            if entries:
                break
        got_at = time.monotonic()
        t.join()
        assert list(entries) == [keys.LANE]
        value = entries[keys.LANE]
        assert isinstance(value, Stamped) and isinstance(value.value, LaneEstimate)
        # The frame's arrival here, not the result's (the worker ran in between); generous for a loaded machine.
        assert sent_at <= value.stamp < got_at and value.stamp <= sent_at + 1.0
        assert remote.received >= 1 and remote.bad == 0 and remote.process_ms is not None
    finally:
        if remote is not None:
            remote.close()
        server.close()
        server.transport.close()
        router.close()


def test_without_a_server_the_keys_come_from_the_worker_built_here() -> None:
    endpoint = free_endpoint()
    router = ZenohTransport(endpoint, "listen")
    try:
        config = Config().with_overrides({"ros2": {"endpoint": endpoint}})
        t0 = time.monotonic()
        assert set(remote_keys(get_worker("road-objects"), config, timeout_s=0.2)) == set(ROAD_OBJECT_KEYS)
        assert time.monotonic() - t0 < 5
        broken = config.with_overrides({"detector": {"model": "/nonexistent/model.onnx"}})
        with pytest.raises(RemoteWorkerError, match="start `roverbt worker serve road-objects"):
            remote_keys(get_worker("road-objects"), broken, timeout_s=0.2)
    finally:
        router.close()


@pytest.mark.scenario
def test_killing_a_remote_road_objects_worker_stops_the_car_within_the_staleness_limit(tmp_path: Path) -> None:
    stale_after_s = Config().self_driving.stale_after_s
    endpoint = free_endpoint()
    procs: list[Proc] = []
    listener = results = None
    try:
        stand_in = Proc("sim", "serve", "--listen", endpoint, "--world", "self-driving", "--json")
        procs.append(stand_in)
        stand_in.wait_for("listening on")
        worker = Proc("worker", "serve", "road-objects", "--connect", endpoint, "--json")
        procs.append(worker)
        worker.wait_for("connected to")
        config = write_config(tmp_path / "ros2.yaml", ros2={"endpoint": endpoint, "remote_workers": ["road-objects"]})
        listener = Listener(endpoint, CMD_KEY)
        results = Listener(endpoint, results_key(Config().ros2, "road-objects"))
        record = tmp_path / "run.jsonl"
        run = Proc("run", "self-driving", "--backend", "ros2", "--config", config, "--json", "--duration", "60",
                   "--record", str(record))
        procs.append(run)
        deadline = time.monotonic() + 30
        while not _cruising(listener):
            assert time.monotonic() < deadline and run.popen.poll() is None, "".join(run.stderr)[-2000:]
            time.sleep(0.05)
        time.sleep(1.0)
        killed_at = time.monotonic()
        worker.kill()
        time.sleep(stale_after_s + 1.0)
        run.signal(signal.SIGTERM)
        assert run.finish(timeout=15) == 130
        stand_in.signal(signal.SIGTERM)
        stand_in.finish(timeout=15)
    finally:
        for proc in procs:
            proc.kill()
        for sub in (listener, results):
            if sub is not None:
                sub.close()
    last_result = max(t for t, _ in results.snapshot())
    assert killed_at - 0.5 < last_result < killed_at + 0.1  # results came until the kill
    twists = [(t, m.twist_velocity(p)) for t, p in listener.snapshot()]
    cruise = max(vx for t, (vx, _, _) in twists if t < killed_at)
    braking = next(t for t, (vx, _, _) in twists if t > killed_at and vx < 0.9 * cruise)
    stopped = next(t for t, v in twists if t > killed_at and v == (0.0, 0.0, 0.0))
    assert braking - killed_at <= stale_after_s + 0.15
    assert stopped - killed_at <= stale_after_s + 0.3 + 0.2  # the brake ramps down over 0.3 s
    assert all(v == (0.0, 0.0, 0.0) for t, v in twists if t >= stopped)
    decisions = [json.loads(line)["blackboard"].get("/driving/decision", {}).get("value")
                 for line in record.read_text().splitlines()]
    assert "follow the lane" in decisions and decisions[-1] == "perception stale: brake"


def _cruising(listener: Listener) -> bool:
    recent = [m.twist_velocity(p)[0] for _, p in listener.snapshot()[-10:]]
    return len(recent) == 10 and min(recent) > 0.1
