"""MCAP recordings: what a run writes, what survives a kill, and replaying the tree on the recorded perception."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from roverbt.cli import main
from roverbt.common import codec
from roverbt.mcap_recording import CAMERA, INBOX, META, POSE, TICK, read_recording
from roverbt.replay import ReplayCursor, replay_tree


@pytest.fixture(scope="module")
def lane_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "lane.mcap"
    assert main(["run", "lane-keeping", "--duration", "10", "--record", str(path), "--json"]) == 0
    return path


def test_a_recording_holds_every_tick_the_values_behind_it_and_the_camera(lane_run):
    from mcap.reader import make_reader

    recording = read_recording(lane_run)
    assert not recording.cut_short
    assert recording.counts[TICK] == recording.counts[INBOX] == 300 and recording.counts[META] == 1
    assert recording.counts[CAMERA] == 100  # 10 frames a second (recording.frame_hz)
    assert recording.counts[POSE] == 300
    frame = cv2.imdecode(np.frombuffer(recording.frames[0][1], np.uint8), cv2.IMREAD_COLOR)
    assert frame.shape == (480, 640, 3)
    assert recording.meta["mode"] == "lane-keeping" and recording.meta["config"]["lane_keeping"]["speed_m_s"] > 0
    with lane_run.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert schemas[CAMERA] == "foxglove.CompressedImage" and schemas[POSE] == "foxglove.PoseInFrame"
    assert recording.inbox[5]["/perception/lane"].value.found


def test_replaying_the_unchanged_tree_reproduces_every_command(lane_run):
    report = replay_tree(read_recording(lane_run))
    assert report.ticks == 300 and report.differing_ticks == 0 and report.first_difference is None


def test_replaying_a_changed_tuning_names_the_first_tick_that_differs(lane_run, tmp_path, capsys):
    tuning = tmp_path / "slower.yaml"
    tuning.write_text("lane_keeping:\n  speed_m_s: 0.2\n")
    assert main(["replay", str(lane_run), "--tree", "--config", str(tuning), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["differing_ticks"] > 0
    first = report["first_difference"]
    assert first["tick"] == 1 and first["behaviour"] == "Follow lane"
    assert first["replayed"][0] == pytest.approx(0.2) and first["recorded"][0] == pytest.approx(0.25)


def test_a_real_time_run_replays_exactly(tmp_path):
    path = tmp_path / "rt.mcap"
    assert main(["run", "lane-keeping", "--realtime", "--duration", "2", "--record", str(path), "--json"]) == 0
    report = replay_tree(read_recording(path))
    assert report.ticks > 30 and report.differing_ticks == 0


def test_a_killed_run_leaves_a_recording_readable_up_to_its_last_chunk(tmp_path, capsys):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "roverbt.cli", "run", "lane-keeping", "--duration", "600",
                             "--record", str(path), "--json"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not (path.exists() and path.stat().st_size > 700_000):  # a few chunks written
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert main(["replay", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    summary = json.loads(out)
    assert summary["cut_short"] and summary["ticks"] > 50
    assert "was cut short" in err and "last complete chunk" in err and err.count("\n") == 1
    assert replay_tree(read_recording(path)).differing_ticks == 0


def test_the_cursor_steps_seeks_and_jumps_to_the_next_change_of_the_tip(tmp_path):
    path = tmp_path / "self.mcap"
    assert main(["run", "self-driving", "--duration", "12", "--record", str(path), "--json"]) == 0
    recording = read_recording(path)
    cursor = ReplayCursor(recording)
    assert cursor.step(10)["tick"] == recording.ticks[10]["tick"]
    assert cursor.seek(2.0)["t"] <= 2.0 < cursor.step(1)["t"]
    cursor.seek(0.0)
    first_tip = cursor.record["tip"]
    changed = cursor.next_change()
    assert changed["tip"] != first_tip and recording.ticks[cursor.index - 1]["tip"] == first_tip
    assert cursor.previous_change()["tick"] == recording.ticks[0]["tick"]


def test_replay_prints_the_tick_at_a_time(lane_run, capsys):
    assert main(["replay", str(lane_run), "--at", "5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("tick ") and "[R] Follow lane" in out


@pytest.mark.parametrize("argv, message", [
    (["replay", "run.jsonl"], "replay reads MCAP recordings"),
    (["replay", "/nonexistent/run.mcap"], "no recording at /nonexistent/run.mcap"),
])
def test_replay_usage_errors_exit_2_in_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_config_without_tree_is_refused(lane_run, tmp_path, capsys):
    assert main(["replay", str(lane_run), "--config", str(tmp_path / "x.yaml")]) == 2
    assert "add --tree" in capsys.readouterr().err


def test_the_codec_round_trips_the_project_values_and_refuses_other_classes():
    from roverbt.hardware.protocols import ImuReading

    value = {"imu": ImuReading(0.1, 0.2, 9.8, 0.0, 0.0, 0.5), "pts": (1.0, math.nan, -math.inf),
             "arr": np.arange(6, dtype=np.float32).reshape(2, 3), 3: [None, True, "x"]}
    back = codec.decode(json.loads(json.dumps(codec.encode(value), allow_nan=False)))
    assert back["imu"] == value["imu"] and back[3] == value[3]
    assert back["pts"][0] == 1.0 and math.isnan(back["pts"][1]) and back["pts"][2] == -math.inf
    assert back["arr"].dtype == np.float32 and (back["arr"] == value["arr"]).all()
    with pytest.raises(codec.CodecError, match="only roverbt's own"):
        codec.decode({"__dataclass__": "os:system", "fields": {}})
    with pytest.raises(codec.CodecError, match="cannot encode"):
        codec.encode(object())
