"""The live dashboard: its address and token rules, the throttle, publishing without work in the tick thread, the
overlay, the map, the HTTP and websocket endpoints, the failure policy, and the page itself in a headless Chromium
against a real-time simulator run (statuses change, the image updates, STOP stops the car within 100 ms)."""

from __future__ import annotations

import asyncio
import json
import shutil
import threading
import time
import urllib.error
import urllib.request
from typing import Any

import cv2
import numpy as np
import py_trees
import pytest
from body_poses import pose as body_pose

from roverbt.common import keys
from roverbt.common.camera_model import CameraModel
from roverbt.common.course import load_course
from roverbt.common.stamped import Stamped
from roverbt.config import Config
from roverbt.dashboard import overlay
from roverbt.dashboard.observer import DashboardObserver
from roverbt.dashboard.server import STOP_REASON, TOKEN_HEADER, Dashboard, DashboardError, is_loopback
from roverbt.dashboard.state import PathTrace, pose_of, to_json, update_message
from roverbt.dashboard.tree_capture import TreeShape
from roverbt.dashboard.world_map import map_geometry
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import get_mode
from roverbt.perception.object_detector import Detection
from roverbt.session import blackboard_snapshot
from roverbt.telemetry import tree_snapshot
from roverbt.testing import lane_estimate

TREE = {"name": "Root", "kind": "Selector", "status": "RUNNING", "feedback": "",
        "children": [{"name": "Leaf", "kind": "Leaf", "status": "SUCCESS", "feedback": "ok", "children": []}]}


def _record(tick: int, x: float = 1.0) -> dict[str, Any]:
    return {"tick": tick, "t": tick / 30, "tip": "Leaf", "statuses": {"Root": "RUNNING", "Leaf": "SUCCESS"},
            "blackboard": {"/robot/command": {"stamp": 0.0, "value": [0.1, 0.0, 0.0]}},
            "command": [0.1, 0.0, 0.0], "truth": {"x": x, "y": 0.5, "yaw": 0.0}}


def _get(url: str, headers: dict[str, str] | None = None, method: str = "GET") -> tuple[int, bytes]:
    request = urllib.request.Request(url, headers=headers or {}, method=method)
    try:
        with urllib.request.urlopen(request, timeout=5) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def _wait(condition: Any, timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.01)
    return bool(condition())


@pytest.fixture
def dashboard() -> Any:
    dash = Dashboard(port=0)
    dash.start()
    yield dash
    dash.close()


# ----- addresses, tokens, ports ----------------------------------------------------------------------------------

@pytest.mark.parametrize(("host", "loopback"), [("127.0.0.1", True), ("127.3.2.1", True), ("::1", True),
                                                ("localhost", True), ("0.0.0.0", False), ("", False),
                                                ("192.168.1.20", False), ("robot.local", False)])
def test_loopback_addresses(host: str, loopback: bool) -> None:
    assert is_loopback(host) is loopback


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.20", "::"])
def test_a_non_loopback_host_needs_a_token(host: str) -> None:
    with pytest.raises(ValueError, match="--dashboard-token") as info:
        Dashboard(host=host, port=0)
    assert "\n" not in str(info.value)
    assert Dashboard(host=host, port=0, token="secret").token == "secret"  # with a token it may listen there


def test_a_port_in_use_is_one_line() -> None:
    with Dashboard(port=0) as first:
        second = Dashboard(port=first.port)
        with pytest.raises(DashboardError, match="in use") as info:
            second.start()
        assert "\n" not in str(info.value)


def test_every_endpoint_with_data_checks_the_token() -> None:
    with Dashboard(port=0, token="s3cret") as dash:
        base = dash.url
        status, body = _get(base + "api/info")
        assert status == 200 and json.loads(body)["token_required"] is True
        assert _get(base)[0] == 200 and b"STOP" in _get(base)[1]  # the page itself carries nothing of the run
        assert _get(base + "static/app.js")[0] == 200
        for path in ("state", "frame.jpg", "ws"):
            assert _get(base + path)[0] == 401, path
            assert _get(base + path, {TOKEN_HEADER: "wrong"})[0] == 401, path
        assert _get(base + "state", {TOKEN_HEADER: "s3cret"})[0] == 200
        assert _get(base + "state?token=s3cret")[0] == 200
        assert _get(base + "stop", method="POST")[0] == 401
        assert not dash.stop_requested.is_set()
        assert _get(base + "stop", {TOKEN_HEADER: "s3cret"}, method="POST")[0] == 200
        assert dash.stop_requested.is_set()


def test_a_foreign_host_or_origin_is_refused_on_loopback(dashboard: Dashboard) -> None:
    # A page of another site whose name was rebound to 127.0.0.1, or that posts across origins, gets nothing.
    assert _get(dashboard.url + "state", {"Host": "evil.example:80"})[0] == 403
    assert _get(dashboard.url + "stop", {"Origin": "http://evil.example"}, method="POST")[0] == 403
    assert not dashboard.stop_requested.is_set()


# ----- the tick thread's side ------------------------------------------------------------------------------------

def test_updates_are_throttled_to_frame_hz() -> None:
    dash = Dashboard(port=0, frame_hz=10.0)
    ticks = np.arange(0.0, 3.0, 1 / 30)  # 3 s of 30 Hz ticks
    due = [t for t in ticks if dash.wants_update(float(t))]
    assert len(due) == 30
    assert np.diff(due).min() >= 0.1 - 1e-6 - 1 / 30
    assert dash.wants_update(100.0) and not dash.wants_update(100.05)  # after a pause: one update, no burst
    assert dash.wants_update(100.1)


def test_publish_keeps_references_and_the_server_encodes(monkeypatch: pytest.MonkeyPatch) -> None:
    dash = Dashboard(port=0)
    frame = np.full((480, 640, 3), 90, np.uint8)
    threads: list[str] = []
    real = overlay.draw_overlay

    def traced(*args: Any, **kwargs: Any) -> np.ndarray:
        threads.append(threading.current_thread().name)
        return real(*args, **kwargs)

    monkeypatch.setattr("roverbt.dashboard.server.draw_overlay", traced)
    for tick in range(3):  # newest wins: the server makes one update of the last
        dash.publish(_record(tick), TREE, frame)
    assert dash._pending is not None and dash._pending.frame is frame and dash._pending.tree is TREE
    assert dash.frames_encoded == 0 and not threads
    with dash:
        assert _wait(lambda: dash.updates == 1)
        status, body = _get(dash.url + "state")
        assert status == 200 and json.loads(body)["tick"] == 2
        status, jpeg = _get(dash.url + "frame.jpg")
        assert status == 200
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert image.shape == frame.shape and abs(float(image.mean()) - 90) < 3
        _get(dash.url + "frame.jpg")
    assert threads == ["dashboard"] and dash.frames_encoded == 1  # encoded once, in the server thread


def test_the_websocket_sends_hello_map_update_then_the_frame(dashboard: Dashboard) -> None:
    world = load_course()
    frame = np.zeros((48, 64, 3), np.uint8)

    async def talk() -> list[Any]:
        import aiohttp

        got: list[Any] = []
        async with aiohttp.ClientSession() as session, session.ws_connect(dashboard.url + "ws") as ws:
            got.append(json.loads((await ws.receive()).data))
            dashboard.publish(_record(7, x=1.5), TREE, frame, world)
            for _ in range(3):
                msg = await asyncio.wait_for(ws.receive(), 5)
                got.append(msg.data if msg.type == aiohttp.WSMsgType.BINARY else json.loads(msg.data))
        return got

    hello, world_map, update, jpeg = asyncio.run(talk())
    assert hello["type"] == "hello" and hello["path"] == [] and hello["stopped"] is False
    assert world_map["type"] == "map" and world_map["map"]["name"] == world.name
    assert update["type"] == "update" and update["tick"] == 7 and update["tree"] == TREE
    assert update["pose"] == [1.5, 0.5, 0.0] and update["pose_source"] == "truth"
    assert update["frame_seq"] == update["seq"]
    assert cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR).shape == frame.shape


# ----- what the page is sent -------------------------------------------------------------------------------------

def test_the_path_comes_from_the_truth_else_the_odometry() -> None:
    assert pose_of(_record(1)) == ([1.0, 0.5, 0.0], "truth")
    robot = {"blackboard": {keys.ODOMETRY.path: {"stamp": 1.0, "value": [0.2, -0.1, 0.3]}}}
    assert pose_of(robot) == ([0.2, -0.1, 0.3], "odometry")
    assert pose_of({"blackboard": {}}) == (None, None)


def test_the_path_stays_bounded_and_whole() -> None:
    trace = PathTrace(max_points=100, min_step_m=0.01)
    assert trace.add(0.0, 0.0) and not trace.add(0.005, 0.0)  # under a centimetre: not kept
    for i in range(1, 1000):
        trace.add(i * 0.02, 0.0)
    assert len(trace.points) <= 100
    assert trace.points[0] == [0.0, 0.0] and trace.points[-1][0] == pytest.approx(999 * 0.02)


def test_json_for_the_browser_has_no_nan() -> None:
    assert json.loads(to_json({"a": float("nan"), "b": [1.0, float("inf")], "c": object()}))["a"] is None


def test_the_map_draws_the_course_in_world_metres() -> None:
    world = load_course()
    geometry = map_geometry(world)
    json.dumps(geometry)
    assert geometry["bounds"] == [0.0, 0.0, *world.mat_size]
    yellow = np.array(geometry["lines"][0]["points"])
    assert np.abs(world.track.project(yellow)[1]).max() < 0.005  # the yellow line lies on the track
    road = geometry["roads"][0]
    assert road["width"] == pytest.approx(world.road_outer_edge - world.road_inner_edge)
    assert {p["label"] for p in geometry["props"]} >= {"go", "right", "park", "traffic_light"}
    assert {s["kind"] for s in geometry["slots"]} == {"parallel", "perpendicular"}
    with_branch = map_geometry(load_course("self-driving"))
    assert len(with_branch["roads"]) > len([r for r in geometry["roads"] if r["dash"] is None])


# ----- the overlay -----------------------------------------------------------------------------------------------

def test_the_overlay_draws_the_lane_and_the_boxes_on_a_copy() -> None:
    camera = CameraModel()
    frame = np.full((480, 640, 3), 60, np.uint8)
    original = frame.copy()
    lane = lane_estimate(line_y_m=0.05, heading_deg=5.0)
    box = Detection("red", 0.9, (400.0, 100.0, 460.0, 200.0), ground=(0.8, 0.1))
    values = {keys.LANE.path: Stamped(lane, 0.0), keys.OBJECTS.path: Stamped([box], 0.0)}
    out = overlay.draw_overlay(frame, values, camera)
    assert np.array_equal(frame, original) and out.shape == frame.shape and out.dtype == np.uint8
    assert tuple(out[465, 100]) == overlay.LANE_POINT  # a band centre
    u, v = camera.ground_to_pixels(np.array([[0.6, 0.05 + np.tan(np.radians(5.0)) * 0.6]]))[0]
    near = out[int(v) - 2:int(v) + 3, int(u) - 2:int(u) + 3].reshape(-1, 3)
    assert (np.abs(near.astype(int) - overlay.LANE_LINE).sum(axis=1) < 60).any()  # the fitted line, projected
    assert tuple(out[150, 400]) == overlay.CLASS_COLOURS["red"] and tuple(out[150, 430]) == (60, 60, 60)
    plain = overlay.draw_overlay(frame, {}, camera)
    assert np.array_equal(plain, cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))


def test_the_overlay_draws_a_pose_skeleton() -> None:
    frame = np.zeros((480, 640, 3), np.uint8)
    person = body_pose()
    out = overlay.draw_overlay(frame, {keys.POSE.path: Stamped(person, 0.0)})
    x, y = (int(c) for c in person.points_px[0])  # the nose
    assert out[y - 3:y + 4, x - 3:x + 4].any()
    assert out.any(axis=2).sum() > 500  # the connections as well as the landmarks


# ----- the observer and the failure policy -------------------------------------------------------------------------

def _lockstep() -> LockstepRunner:
    return LockstepRunner(get_mode("lane-keeping"), Config(), "mecanum", seed=0)


def test_stop_ends_a_lockstep_run_on_the_next_tick() -> None:
    runner = _lockstep()
    dash = Dashboard(port=0, frame_hz=1000.0)
    observer = DashboardObserver.for_lockstep(runner, dash)
    seen: dict[str, Any] = {}

    def on_tick(r: LockstepRunner) -> None:
        if r.ticks == 20:
            dash.request_stop()
        observer(r)
        seen.update(tree=tree_snapshot(r.session.root), blackboard=blackboard_snapshot())

    summary = runner.run(StopAfter(ticks=300), on_tick)
    assert summary["stopped_by"] == STOP_REASON and summary["ticks"] == 20
    assert runner.car.chassis.command == (0.0, 0.0, 0.0)
    assert dash.published >= 19
    snapshot = dash._pending
    assert snapshot is not None and snapshot.world is runner.car.world and snapshot.frame is runner.last_frame
    assert snapshot.record["truth"]["x"] == runner.car.truth()["x"]
    # What the server thread makes of the tick thread's references is what the telemetry would have said then.
    message = update_message(snapshot, 1, 1)
    assert message["tree"] == seen["tree"] and message["blackboard"] == seen["blackboard"]
    assert keys.LANE.path in snapshot.blackboard


def test_the_tree_shape_notices_a_changed_tree() -> None:
    root = py_trees.composites.Sequence("Root", memory=False, children=[py_trees.behaviours.Success("A")])
    shape = TreeShape(root)
    root.tick_once()
    root.children[0].feedback_message = "done"
    assert shape.capture().to_dict() == tree_snapshot(root)
    assert shape.unchanged()
    root.add_child(py_trees.behaviours.Running("B"))
    assert not shape.unchanged()


def test_a_failed_server_is_logged_once_and_stops_the_run(caplog: pytest.LogCaptureFixture) -> None:
    runner = _lockstep()
    dash = Dashboard(port=0, frame_hz=1000.0)
    observer = DashboardObserver.for_lockstep(runner, dash)

    def broken() -> None:
        raise RuntimeError("simulated server bug")

    dash._take = broken  # the server thread's loop itself fails on the first update
    with dash:
        summary = runner.run(StopAfter(ticks=600), lambda r: (observer(r), time.sleep(0.002)))
    assert summary["stopped_by"].startswith("dashboard: server failed") and summary["ticks"] < 600
    assert "simulated server bug" in summary["stopped_by"] and dash.failed is not None
    assert not dash.wants_update()
    assert [r.levelname for r in caplog.records if r.name == "roverbt.dashboard"] == ["ERROR"]
    assert runner.car.chassis.command == (0.0, 0.0, 0.0)


# ----- the page in a real browser ----------------------------------------------------------------------------------

class RecordingChassis:
    """The simulator's chassis, with every command and when it was sent (``time.monotonic()``)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.log: list[tuple[float, tuple[float, float, float]]] = []
        self._lock = threading.Lock()

    def drive(self, vx: float, vy: float, wz: float) -> None:
        with self._lock:
            self.inner.drive(vx, vy, wz)
            self.log.append((time.monotonic(), (float(vx), float(vy), float(wz))))

    def stop(self) -> None:
        self.drive(0.0, 0.0, 0.0)


class BlindAtFirst:
    """A camera that shows black for its first ``blind_s`` seconds (the lens covered), then its frames: the tree
    holds the car stopped, then follows the lane, so the page has statuses that change."""

    def __init__(self, camera: Any, blind_s: float) -> None:
        self.camera = camera
        self.blind_s = blind_s
        self._first: float | None = None

    def read(self) -> tuple[np.ndarray | None, float]:
        frame, stamp = self.camera.read()
        self._first = time.monotonic() if self._first is None else self._first
        if frame is not None and time.monotonic() - self._first < self.blind_s:
            frame = np.zeros_like(frame)
        return frame, stamp

    def close(self) -> None:
        self.camera.close()


@pytest.fixture
def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("no Chromium installed (Debian's chromium package): the dashboard's browser test needs it")
    pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed (the test extra)")
    return path


_PAGE_STATE = """() => {
  const img = document.getElementById('camera');
  let sum = null;
  if (img.complete && img.naturalWidth > 0) {
    const c = document.createElement('canvas');
    c.width = 64; c.height = 48;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0, 64, 48);
    sum = g.getImageData(0, 0, 64, 48).data.reduce((a, b) => a + b, 0);
  }
  const statuses = {};
  document.querySelectorAll('#tree [data-status]').forEach((el) => { statuses[el.dataset.name] = el.dataset.status; });
  return {frame: Number(img.dataset.frame), sum, statuses};
}"""


def test_the_page_in_chromium_shows_the_run_and_stops_the_car(chromium: str) -> None:
    from playwright.sync_api import sync_playwright

    from roverbt.common.clock import WallClock
    from roverbt.hardware.backends import BackendRequest
    from roverbt.hardware.robot import Robot
    from roverbt.hardware.sim.backend import open_sim
    from roverbt.realtime import RealtimeRunner
    from roverbt.session import TreeSession
    from roverbt.watchdog import ChassisWatchdog

    config, clock = Config(), WallClock()
    opened = open_sim(BackendRequest("mecanum", config, 0, None, clock.now))
    car = opened.camera.car
    chassis = RecordingChassis(opened.devices["chassis"])
    watchdog = ChassisWatchdog(chassis, clock.now, config.safety.watchdog_timeout_s)
    robot = Robot.from_devices(watchdog, "mecanum", opened.devices)
    session = TreeSession(get_mode("lane-keeping"), robot, config, clock, backend="sim")
    # No camera timeout: on a loaded machine a late frame must not end this run as a frozen camera.
    runner = RealtimeRunner(session, BlindAtFirst(opened.camera, 1.0), watchdog, config.runner.tick_hz, clock.now,
                            None, config.safety.watchdog_period_s)
    dash = Dashboard(port=0)
    observer = DashboardObserver.for_realtime(runner, dash, world=car.world, truth=car.truth)
    summary: dict[str, Any] = {}
    run = threading.Thread(target=lambda: summary.update(runner.run(15.0, observer, opened.threads)), daemon=True)
    try:
        url = dash.start()
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox"])
            page = browser.new_page()
            page.goto(url)
            page.wait_for_selector("#connection[data-state=open]", timeout=10_000)
            run.start()  # the page watches from the first tick
            seen: dict[str, set[str]] = {}
            frames, sums = set(), set()
            end = time.monotonic() + 8.0
            while time.monotonic() < end:
                state = page.evaluate(_PAGE_STATE)
                for name, status in state["statuses"].items():
                    seen.setdefault(name, set()).add(status)
                if state["sum"] is not None:
                    frames.add(state["frame"])
                    sums.add(state["sum"])
                if any(len(s) > 1 for s in seen.values()) and len(frames) >= 3 and len(sums) >= 3:
                    break
                time.sleep(0.1)
            assert any(len(s) > 1 for s in seen.values()), f"no node's status changed: {seen}"
            assert len(frames) >= 3 and len(sums) >= 3, "the camera image did not update"
            assert page.locator("#map-world polygon, #map-world polyline").count() > 0  # the road is drawn
            assert page.get_attribute("#car", "visibility") == "visible"
            assert _wait(lambda: any(abs(c[0]) > 0 for _, c in chassis.log)), "the car never drove"
            page.click("#stop")
            run.join(timeout=5.0)
            assert not run.is_alive(), "the run did not end after STOP"
            page.wait_for_selector("#stop:disabled", timeout=5_000)
            assert "stop pressed" in page.inner_text("#run-state")
            browser.close()
    finally:
        if run.is_alive():
            runner.stop("test cleanup")
            run.join(timeout=5.0)
        dash.close()
        opened.close()
    assert summary["stopped_by"] == STOP_REASON
    clicked = dash.stop_requested_at
    assert clicked is not None
    after = [(t - clicked, c) for t, c in chassis.log if t >= clicked]
    assert after and after[-1][1] == (0.0, 0.0, 0.0)
    assert all(c == (0.0, 0.0, 0.0) for dt, c in after if dt > 0.1), f"moving after 100 ms: {after}"
    assert any(dt <= 0.1 and c == (0.0, 0.0, 0.0) for dt, c in after), f"no stop within 100 ms: {after}"


def test_the_page_asks_for_the_token_and_uses_it(chromium: str) -> None:
    from playwright.sync_api import sync_playwright

    with Dashboard(port=0, token="tok-123") as dash:
        dash.publish(_record(3), TREE, np.full((48, 64, 3), 128, np.uint8))
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox"])
            page = browser.new_page()
            page.goto(dash.url)
            page.wait_for_selector("#login:not([hidden])", timeout=10_000)
            page.fill("#token", "wrong")
            page.click("#login-form button")
            page.wait_for_function("document.getElementById('login-error').textContent.includes('refused')")
            page.fill("#token", "tok-123")
            page.click("#login-form button")
            page.wait_for_selector("#connection[data-state=open]", timeout=10_000)
            page.wait_for_selector("#tree [data-name=Leaf][data-status=SUCCESS]", timeout=5_000)
            page.wait_for_function("Number(document.getElementById('camera').dataset.frame) > 0", timeout=5_000)
            page.click("#stop")
            assert _wait(dash.stop_requested.is_set)
            browser.close()


def test_the_page_hears_that_the_run_ended_before_the_server_closes() -> None:
    dash = Dashboard(port=0)
    dash.start()

    async def listen() -> list[dict[str, Any]]:
        import aiohttp

        got = []
        async with aiohttp.ClientSession() as session, session.ws_connect(dash.url + "ws") as ws:
            got.append(json.loads((await ws.receive()).data))
            await asyncio.get_running_loop().run_in_executor(None, lambda: (dash.ended("run over"), dash.close()))
            async for msg in ws:
                if msg.type == aiohttp.WSMsgType.TEXT:
                    got.append(json.loads(msg.data))
        return got

    messages = asyncio.run(listen())
    assert messages[-1] == {"type": "ended", "text": "run over"}


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _get_json(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=5) as response:
        return json.loads(response.read())


def _watch(url: str, seen: list, stop_after: int | None, done: threading.Event) -> None:
    """Polls the page's state (a client beside the command, which runs in the main thread), collecting the ticks
    it shows; presses STOP once it has seen ``stop_after`` distinct ticks."""
    deadline = time.monotonic() + 30
    while not done.is_set() and time.monotonic() < deadline:
        try:
            state = _get_json(url + "/state")
        except OSError:
            time.sleep(0.1)  # not serving yet
            continue
        if state.get("type") == "update":
            seen.append(state)
            if stop_after is not None and len({s["tick"] for s in seen}) >= stop_after:
                urllib.request.urlopen(urllib.request.Request(url + "/stop", method="POST"), timeout=5).read()
                return
        time.sleep(0.2)


def test_roverbt_run_with_a_dashboard_serves_the_run_and_its_stop_ends_it(capsys: pytest.CaptureFixture) -> None:
    from roverbt.cli import main

    port = _free_port()
    seen: list = []
    done = threading.Event()
    client = threading.Thread(target=_watch, args=(f"http://127.0.0.1:{port}", seen, 3, done), daemon=True)
    client.start()
    try:
        code = main(["run", "lane-keeping", "--duration", "60", "--json", "--dashboard", "--dashboard-port",
                     str(port)])
    finally:
        done.set()
        client.join(timeout=10)
    assert code == 0 and len({s["tick"] for s in seen}) >= 3, "the page's state does not follow the run"
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["stopped_by"] == "dashboard: stop pressed" and summary["sim_seconds"] < 60


def test_roverbt_replay_with_a_dashboard_plays_the_recording(tmp_path, capsys: pytest.CaptureFixture) -> None:
    from roverbt.cli import main

    path = tmp_path / "run.mcap"
    assert main(["run", "lane-keeping", "--duration", "4", "--record", str(path), "--json"]) == 0
    port = _free_port()
    seen: list = []
    done = threading.Event()
    client = threading.Thread(target=_watch, args=(f"http://127.0.0.1:{port}", seen, None, done), daemon=True)
    client.start()
    try:
        code = main(["replay", str(path), "--dashboard", "--dashboard-port", str(port)])
    finally:
        done.set()
        client.join(timeout=10)
    assert code == 0 and len({s["tick"] for s in seen}) >= 3
    assert all(s["tree"]["name"] == "Lane keeping" for s in seen)


def test_dashboard_settings_without_the_dashboard_are_refused(capsys: pytest.CaptureFixture) -> None:
    from roverbt.cli import main

    assert main(["run", "lane-keeping", "--ticks", "1", "--dashboard-port", "9000"]) == 2
    assert "--dashboard-port set without --dashboard" in capsys.readouterr().err
