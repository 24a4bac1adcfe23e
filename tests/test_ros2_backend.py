"""``--backend ros2`` against ``roverbt sim serve``: two processes on loopback, the commands watched on the topic.

The vendor's controller holds the last Twist it got, so what matters is what reaches the topic: a lap driven
over it with no departure, and a zero Twist (repeated) within 200 ms of SIGTERM, with the stand-in robot's record
showing the car stopped. The backend's own failure paths (nothing at the endpoint, no camera, an image it cannot
read, the link gone) are checked in-process against a zenoh router the test opens.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")
pytest.importorskip("rosbags", reason="the ros2 extra is not installed: pip install 'roverbt[ros2]'")

from ros2_procs import Listener, Proc, free_endpoint, write_config  # noqa: E402

from roverbt.cli import main  # noqa: E402
from roverbt.config import Config  # noqa: E402
from roverbt.hardware.backends import BackendError, BackendRequest, ChassisUnreachableError  # noqa: E402
from roverbt.hardware.ros2 import messages as m  # noqa: E402
from roverbt.hardware.ros2.backend import LinkMonitor, StandInStatus, open_ros2  # noqa: E402
from roverbt.hardware.ros2.devices import LatestMessage, Ros2Camera, Ros2Chassis, TopicOdometry  # noqa: E402
from roverbt.hardware.ros2.transport import ZenohTransport  # noqa: E402

CMD_KEY = "controller/cmd_vel"
STOP_WITHIN_S = 0.2
LAP_SPEED = "0.6"  # m/s: a lap of the default course in about 17 s of wall time


def _twists(listener: Listener) -> list[tuple[float, tuple[float, float, float]]]:
    return [(t, m.twist_velocity(p)) for t, p in listener.snapshot()]


def _record(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.fixture
def stand_in(tmp_path: Path):
    """Starts ``roverbt sim serve`` on a free loopback port: ``start(*extra_args) -> (proc, endpoint, config)``."""
    procs: list[Proc] = []

    def start(*extra: str) -> tuple[Proc, str, str]:
        endpoint = free_endpoint()
        proc = Proc("sim", "serve", "--listen", endpoint, "--record", str(tmp_path / "stand_in.jsonl"), "--json",
                    *extra)
        procs.append(proc)
        proc.wait_for("listening on")
        return proc, endpoint, write_config(tmp_path / "ros2.yaml", ros2={"endpoint": endpoint})

    yield start
    for proc in procs:
        proc.kill()


@pytest.mark.scenario
def test_a_lap_over_ros2_completes_with_no_departure_and_ends_stopped(stand_in, tmp_path: Path) -> None:
    server, endpoint, config = stand_in("--laps", "1")
    listener = Listener(endpoint, CMD_KEY)
    try:
        run = Proc("run", "lane-keeping", "--backend", "ros2", "--config", config, "--speed", LAP_SPEED, "--json",
                   "--duration", "60")
        assert run.finish(timeout=90) == 0, "".join(run.stderr)[-2000:]
        summary = run.json()
        assert server.finish(timeout=15) == 0
    finally:
        listener.close()
    assert summary["backend"] == "ros2" and summary["laps"] >= 1 and summary["departures"] == 0
    assert summary["frames_received"] > 300 and summary["bad_frames"] == 0
    stand_in_summary = server.json()
    assert stand_in_summary["stopped"] and stand_in_summary["stopped_by"] == "the controller"
    assert stand_in_summary["twists_received"] == summary["twists_sent"]
    twists = _twists(listener)
    assert any(vx > 0.3 for _, (vx, _, _) in twists)
    assert twists[-3:] and all(v == (0.0, 0.0, 0.0) for _, v in twists[-3:])  # the stop, repeated


@pytest.mark.scenario
def test_sigterm_puts_a_zero_twist_on_the_topic_within_200_ms(stand_in, tmp_path: Path) -> None:
    server, endpoint, config = stand_in()
    listener = Listener(endpoint, CMD_KEY)
    try:
        run = Proc("run", "lane-keeping", "--backend", "ros2", "--config", config, "--json", "--duration", "60")
        deadline = time.monotonic() + 30
        while not any(vx > 0.1 for _, (vx, _, _) in _twists(listener)[-5:]):
            assert time.monotonic() < deadline and run.popen.poll() is None, "".join(run.stderr)[-2000:]
            time.sleep(0.05)
        time.sleep(1.0)  # driving
        killed_at = time.monotonic()
        run.signal(signal.SIGTERM)
        code = run.finish(timeout=15)
        time.sleep(0.3)
        server.signal(signal.SIGTERM)
        assert server.finish(timeout=15) == 0
    finally:
        listener.close()
    assert code == 130 and "the chassis was stopped" in "".join(run.stderr)
    after = [(t, v) for t, v in _twists(listener) if t >= killed_at]
    first_zero = next(t for t, v in after if v == (0.0, 0.0, 0.0))
    assert first_zero - killed_at < STOP_WITHIN_S
    assert all(v == (0.0, 0.0, 0.0) for t, v in after if t >= first_zero), "a command came after the stop"
    assert sum(v == (0.0, 0.0, 0.0) for _, v in after) >= 3  # repeated: a bridge may drop one
    record = _record(tmp_path / "stand_in.jsonl")
    commands = [r for r in record if "command" in r]
    assert commands[-1]["command"] == [0.0, 0.0, 0.0]
    assert record[-1]["summary"]["stopped"] and record[-1]["summary"]["truth"]["speed_m_s"] < 1e-3
    truths = [r["truth"] for r in record if "truth" in r]
    assert max(t["speed_m_s"] for t in truths) > 0.1  # it was driving before


# ---- in-process: the backend's failure paths and its chassis ------------------------------------------------

class _Router:
    """A zenoh router on a free loopback port that publishes camera frames (or not) and records Twists."""

    def __init__(self, frames: bool = True, encoding: str = "rgb8") -> None:
        self.endpoint = free_endpoint()
        self.transport = ZenohTransport(self.endpoint, "listen")
        self.twists: list[tuple[float, tuple[float, float, float]]] = []
        self._sub = self.transport.subscribe_key(CMD_KEY, self._on_twist)
        self._image = self.transport.publisher("/depth_cam/rgb/image_raw", m.IMAGE, reliable=False)
        self._stop = threading.Event()
        self.encoding = encoding
        self._thread = threading.Thread(target=self._publish, daemon=True)
        if frames:
            self._thread.start()

    def _on_twist(self, payload: bytes) -> None:
        self.twists.append((time.monotonic(), m.twist_velocity(payload)))

    def _publish(self) -> None:
        frame = np.full((48, 64, 3), 90, np.uint8)
        while not self._stop.wait(1 / 30):
            if self.encoding == "mono8":
                data = m.encode(m.message_class(m.IMAGE)(header=m.header(time.time()), height=2, width=2,
                                                         encoding="mono8", is_bigendian=0, step=2,
                                                         data=np.zeros(4, np.uint8)))
            else:
                data = m.image(frame, time.time(), encoding=self.encoding)
            self._image.put(data)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1)
        self._sub.close()
        self.transport.close()


def _request(endpoint: str, **ros2) -> BackendRequest:
    config = Config().with_overrides({"ros2": {"endpoint": endpoint, "first_frame_timeout_s": 0.5,
                                               "odom_wait_s": 0.1, **ros2}})
    return BackendRequest("mecanum", config, 0, None, time.monotonic)


def test_nothing_at_the_endpoint_is_one_line_saying_which_and_exit_2(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    endpoint = free_endpoint()
    with pytest.raises(BackendError, match=f"nothing answers on {endpoint}: start zenoh-bridge-ros2dds"):
        open_ros2(_request(endpoint))
    config = write_config(tmp_path / "c.yaml", ros2={"endpoint": endpoint})
    assert main(["run", "lane-keeping", "--backend", "ros2", "--config", config, "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"nothing answers on {endpoint}" in err[0]


def test_no_camera_frames_and_unreadable_frames_are_refused_with_the_chassis_stopped() -> None:
    router = _Router(frames=False)
    try:
        with pytest.raises(BackendError, match="no image on /depth_cam/rgb/image_raw within 0.5 s"):
            open_ros2(_request(router.endpoint))
        time.sleep(0.1)
        assert router.twists and all(v == (0.0, 0.0, 0.0) for _, v in router.twists)
    finally:
        router.close()
    router = _Router(encoding="mono8")
    try:
        with pytest.raises(BackendError, match="mono8"):
            open_ros2(_request(router.endpoint))
    finally:
        router.close()
    with pytest.raises(BackendError, match="drop --camera"):
        open_ros2(BackendRequest("mecanum", Config(), 0, "0", time.monotonic))


def test_the_backend_drives_reads_frames_and_closes_with_a_stop() -> None:
    router = _Router(encoding="bgr8")
    try:
        opened = open_ros2(_request(router.endpoint))
        assert "odometry" not in opened.devices  # nothing publishes /odom here
        frame, stamp = None, 0.0
        for _ in range(20):
            frame, stamp = opened.camera.read()
            if frame is not None:
                break
        assert frame is not None and frame.shape == (48, 64, 3) and (frame == 90).all()
        assert abs(stamp - time.monotonic()) < 0.5
        opened.devices["chassis"].drive(0.3, 0.0, 0.2)
        time.sleep(0.1)
        opened.close()
        time.sleep(0.1)
        twists = [v for _, v in router.twists]
        assert (0.3, 0.0, 0.2) in twists
        assert twists[-3:] == [(0.0, 0.0, 0.0)] * 3  # the close's stop, every repeat
    finally:
        router.close()


def test_a_link_that_stays_down_ends_the_run_as_unreachable() -> None:
    router = _Router(frames=False)
    client = ZenohTransport(router.endpoint, "connect")
    try:
        monitor = LinkMonitor(client, timeout_s=0.1, period_s=0.01)
        errors: list[BaseException] = []

        def run() -> None:
            try:
                monitor.run()
            except BaseException as exc:  # noqa: BLE001 - the test reads it
                errors.append(exc)

        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        time.sleep(0.2)
        assert not errors  # linked: nothing happens
        router.close()
        thread.join(timeout=3)
        assert errors and isinstance(errors[0], ChassisUnreachableError)
        assert "the stop could not be sent" in str(errors[0])
    finally:
        monitor.stop_event.set()
        client.close()


class _Recorder:
    def __init__(self) -> None:
        self.sent: list[tuple[float, tuple[float, float, float]]] = []

    def put(self, payload: bytes) -> None:
        self.sent.append((time.monotonic(), m.twist_velocity(payload)))


def test_a_stop_is_repeated_from_a_thread_unless_a_new_command_comes() -> None:
    recorder = _Recorder()
    chassis = Ros2Chassis(recorder, repeats=3, interval_s=0.02)
    try:
        t0 = time.monotonic()
        chassis.stop()
        assert time.monotonic() - t0 < 0.01 and len(recorder.sent) == 1  # the tick does not wait for the repeats
        time.sleep(0.1)
        assert [v for _, v in recorder.sent] == [(0.0, 0.0, 0.0)] * 3
        assert 0.015 < recorder.sent[2][0] - recorder.sent[1][0] < 0.06
        recorder.sent.clear()
        chassis.stop()  # already stopped (a tree holding the car still): one zero Twist, no more repeats
        time.sleep(0.08)
        assert [v for _, v in recorder.sent] == [(0.0, 0.0, 0.0)]
        chassis.drive(0.1, 0.0, 0.0)
        recorder.sent.clear()
        chassis.stop()
        chassis.drive(0.2, 0.0, 0.0)  # a new command: the stop's repeats must not override it
        time.sleep(0.1)
        assert [v for _, v in recorder.sent] == [(0.0, 0.0, 0.0), (0.2, 0.0, 0.0)]
        recorder.sent.clear()
        chassis.stop_now()
        assert [v for _, v in recorder.sent] == [(0.0, 0.0, 0.0)] * 3  # all before it returns
    finally:
        chassis.close()


def test_the_camera_stamps_by_arrival_or_by_header_and_the_run_ends_with_the_stand_ins_course() -> None:
    slot = LatestMessage(lambda: 7.0)
    status = StandInStatus(laps=2)
    camera = Ros2Camera(slot, compressed=False, now=lambda: 7.5, header_offset=None, ended=status.finished)
    slot.put(m.image(np.zeros((4, 4, 3), np.uint8), 1000.25))
    assert camera.read()[1] == 7.0  # when it arrived
    camera.header_offset = -990.0
    slot.put(m.image(np.zeros((4, 4, 3), np.uint8), 1000.25))
    assert camera.read()[1] == pytest.approx(10.25)  # its header stamp, on the run's clock
    status.put(json.dumps({"laps": 1, "departures": 0, "finished": False}).encode())
    assert not status.finished() and not camera.ended
    status.put(json.dumps({"laps": 2, "departures": 0, "finished": False}).encode())  # the laps the run asked for
    slot.put(m.image(np.zeros((4, 4, 3), np.uint8), 1000.5))
    assert camera.read()[0] is None and camera.ended  # a frame still waiting is not taken: the run is over
    assert status.summary() == {"laps": 2, "departures": 0}
    assert StandInStatus().finished() is False


def test_odometry_starts_where_the_run_starts_and_its_yaw_runs_on_past_pi() -> None:
    odometry = TopicOdometry()
    assert odometry.pose() is None
    odometry.put(m.odometry((2.0, 1.0, math.pi / 2), (0, 0, 0), 1.0))
    assert odometry.pose() == pytest.approx((0.0, 0.0, 0.0))
    odometry.put(m.odometry((2.0, 1.5, math.pi / 2), (0, 0, 0), 1.1))  # 0.5 m along the start heading
    assert odometry.pose() == pytest.approx((0.5, 0.0, 0.0))
    for yaw in (math.pi * 1.2, math.pi * 1.6, math.pi * 2.0, math.pi * 2.4):  # wraps in the message, not here
        odometry.put(m.odometry((2.0, 1.5, yaw), (0, 0, 0), 1.2))
    assert odometry.pose()[2] == pytest.approx(math.pi * 1.9)
