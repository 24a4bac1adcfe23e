"""Fingertip drawing end to end through MediaPipe: on a video (``--camera VIDEO --save``) rendered from the
simulator's scripted person, and in the simulator itself on the ``people`` course; and the course files' people."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roverbt.actions.drawing.config import FingertipDrawingConfig
from roverbt.cli import main
from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseError, load_course
from roverbt.hardware.sim.backend import SimCar
from roverbt.hardware.sim.devices import CAMERA_TILT_SERVO
from roverbt.hardware.sim.people import PERSON_VIEW_POSITION
from roverbt.modes import get_mode
from roverbt.perception.human.workers import HandsWorker
from roverbt.recorder import read_records

FPS = 30.0
FRAMES = 75  # 2.5 s
NEAR_WRIST_PX = 25.0  # a found hand is the person's raised right hand: its wrist within this of the drawn one's


def _found_hands(record: dict) -> list[dict] | None:
    """The hands of a tick record's ``/perception/hands`` (None before the worker's first result)."""
    item = record["blackboard"].get("/perception/hands")
    return None if item is None else item["value"]["hands"]


@pytest.fixture(scope="module")
def video(tmp_path_factory) -> tuple[Path, list[np.ndarray]]:
    """A video of the people course's person drawing in the air, seen by the raised camera; and where its right
    wrist is drawn in each frame."""
    car = SimCar(load_course("people"), "mecanum", CameraModel(), start_jitter=False)
    car.servos.move({CAMERA_TILT_SERVO: PERSON_VIEW_POSITION}, 0.0)
    folder = tmp_path_factory.mktemp("fingertip-video")
    for fourcc, name in (("mp4v", "person.mp4"), ("MJPG", "person.avi")):
        path = folder / name
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), FPS, (640, 480))
        if writer.isOpened():
            break
    else:
        pytest.skip("OpenCV here writes neither mp4v nor MJPG video")
    wrists = []
    for i in range(FRAMES):
        car.time = i / FPS
        writer.write(cv2.cvtColor(car.render(), cv2.COLOR_RGB2BGR))
        (person,) = car.people_at()
        px, _ = person.project(car.camera, car.vehicle.pose, ["right_wrist"])
        wrists.append(px["right_wrist"])
    writer.release()
    return path, wrists


def test_the_people_course_has_one_person_and_the_mode_runs_on_it():
    world = load_course("people")
    assert len(world.people) == 1 and world.people[0]["poses"]
    assert get_mode("fingertip-drawing").world == "people"
    assert load_course("default").people == ()
    # The mode's camera posture is the simulator's person-viewing one.
    config = FingertipDrawingConfig()
    assert (config.camera_servo, config.camera_servo_position) == (CAMERA_TILT_SERVO, PERSON_VIEW_POSITION)


def test_mediapipe_finds_the_drawing_hand_in_nearly_every_frame_of_the_video(video):
    path, wrists = video
    capture = cv2.VideoCapture(str(path))
    found, tips = 0, []
    with HandsWorker() as worker:  # the mode's worker, tracking from frame to frame as on a camera
        for i in range(FRAMES):
            ok, bgr = capture.read()
            assert ok, f"frame {i} missing"
            (hands,) = worker.process(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), i / FPS).values()
            near = [h for h in hands.hands if np.hypot(*(h.points_px[0] - wrists[i])) <= NEAR_WRIST_PX]
            if near:
                found += 1
                tips.append(near[0].points_px[8])
    capture.release()
    assert found >= 0.9 * FRAMES, found  # measured: 75 of 75
    span = np.ptp(np.array(tips), axis=0)
    assert span.min() > 25, span  # the index fingertip moves: a path tens of pixels across each way


def test_fingertip_drawing_runs_on_the_video_and_saves_the_drawing(video, tmp_path, capsys):
    path, _ = video
    out, record = tmp_path / "drawing.png", tmp_path / "run.jsonl"
    code = main(["run", "fingertip-drawing", "--camera", str(path), "--save", str(out), "--json", "--no-view",
                 "--record", str(record)])
    captured = capsys.readouterr()
    assert code == 0, captured.err[-2000:]
    summary = json.loads(captured.out)
    # The run ends on its own at the video's last frame, having played it at its frame rate.
    assert summary["backend"] == "none" and summary["frames"] == FRAMES and summary["skipped_frames"] == 0
    assert summary["wall_seconds"] >= 0.8 * FRAMES / FPS
    assert summary["worker_results"] >= 10
    image = cv2.imread(str(out))
    assert image is not None and image.shape == (480, 640, 3)
    ticks = read_records(record)
    seen = [hands for hands in map(_found_hands, ticks) if hands is not None]
    assert len(seen) >= 0.7 * len(ticks)
    assert sum(1 for hands in seen if hands) >= 0.9 * len(seen)  # measured: 85 of 85 ticks
    # The open hand reads "five" (or nothing): the drawing stays empty, which is what the mode does with "five".
    trail = ticks[-1]["blackboard"]["/drawing/trail"]["value"]
    assert trail["state"] == "idle" and trail["gesture"] in ("five", "four", "none")


def test_fingertip_drawing_in_the_simulator_raises_the_camera_and_finds_the_hand(tmp_path, capsys):
    record = tmp_path / "run.jsonl"
    code = main(["run", "fingertip-drawing", "--ticks", "60", "--json", "--record", str(record)])
    captured = capsys.readouterr()
    assert code == 0, captured.err[-2000:]
    summary = json.loads(captured.out)
    assert summary["ticks"] == 60 and summary["servo_moves"] == 1 and summary["distance_m"] == 0.0
    ticks = read_records(record)
    raising = [t for t in ticks if t["tip"] == "Raise the camera"]
    assert 10 <= len(raising) <= 16  # 0.5 s at 30 ticks a second
    after = ticks[len(raising):]
    found = sum(1 for t in after if _found_hands(t))
    assert found >= 0.9 * len(after), found  # measured: 45 of 45
    assert found + len(raising) >= 0.7 * len(ticks)


def test_a_bad_person_in_a_course_file_is_one_line_and_exit_2(tmp_path, capsys):
    text = load_course("people").source
    base = Path(text).read_text().split("\npeople:")[0]
    bad = tmp_path / "bad.yaml"
    bad.write_text(base + "\npeople:\n  - {pth: [[0, 1, 1]]}\n")
    assert main(["run", "fingertip-drawing", "--world", str(bad), "--ticks", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"roverbt: error: world file {bad}: person 0: unknown key(s) ['pth']")
    bad.write_text(base + "\npeople:\n  - {path: [[1, 1, 1], [0, 2, 2]]}\n")
    with pytest.raises(CourseError, match=r"person 0: path times must rise"):
        SimCar(load_course(bad), "mecanum", CameraModel())
    bad.write_text(base + "\npeople: 3\n")
    with pytest.raises(CourseError, match="people must be a list"):
        load_course(bad)
