"""Fingertip drawing's tree fed a scripted stream of hand landmarks (TreeHarness), its --save file, and the camera
it raises first."""

from __future__ import annotations

import math

import cv2
import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from roverbt.actions.drawing import keys as drawing_keys
from roverbt.actions.drawing.config import FingertipDrawingConfig
from roverbt.actions.servos import MoveServos
from roverbt.common import keys
from roverbt.common.clock import SimClock
from roverbt.config import Config
from roverbt.hardware.none import RecordingChassis
from roverbt.hardware.robot import Robot
from roverbt.hardware.sim.devices import ServoMove, SimServos
from roverbt.modes import BuildContext, get_mode
from roverbt.perception.hand_gesture import classify_gesture
from roverbt.perception.human.results import Hand, Hands
from roverbt.testing import TreeHarness
from tests.test_hand_gesture import RULE_HANDS, make_hand

FRAME = (640, 480)
RAISE_TICKS = math.ceil(FingertipDrawingConfig().camera_servo_s * 30 - 1e-9)  # the tree raises the camera first


def _hand(gesture: str, tip: tuple[float, float]) -> Hands:
    """One hand showing ``gesture`` with its index fingertip (landmark 8) at ``tip`` pixels."""
    points = make_hand(RULE_HANDS[gesture])
    points = points + (np.array(tip) - points[8])
    assert classify_gesture(points) == gesture
    empty = np.zeros((21, 3), np.float32)
    return Hands(FRAME, (Hand("Right", 0.9, points.astype(np.float32), empty, empty),))


class Script:
    """Posts one hand frame per tick from a list of (gesture or None, tip)."""

    def __init__(self, frames: list[tuple[str | None, tuple[float, float]]]) -> None:
        self.frames = iter(frames)

    def __call__(self, h: TreeHarness) -> None:
        gesture, tip = next(self.frames)
        h.set(keys.HANDS, Hands(FRAME, ()) if gesture is None else _hand(gesture, tip))


def _trail():
    import py_trees

    client = py_trees.blackboard.Client(name="test-reader")
    client.register_key(key=drawing_keys.TRAIL.path, access=py_trees.common.Access.READ)
    return client.get(drawing_keys.TRAIL.path).value


def _circle(n: int, centre=(320.0, 240.0), radius=80.0) -> list[tuple[float, float]]:
    return [(centre[0] + radius * math.cos(2 * math.pi * i / n), centre[1] + radius * math.sin(2 * math.pi * i / n))
            for i in range(n)]


def _harness(**kwargs) -> TreeHarness:
    """The mode's tree (the harness's robot has servos), ticked through its first step: raising the camera."""
    h = TreeHarness("fingertip-drawing", **kwargs)
    h.tick(RAISE_TICKS)
    return h


def _run(frames) -> TreeHarness:
    h = _harness()
    h.tick(len(frames), before=Script(frames))
    return h


def test_one_held_starts_the_trail_and_the_stroke_is_traced_within_2_px():
    stroke = _circle(60)
    frames = [("one", stroke[0])] * 6 + [("one", p) for p in stroke]
    h = _run(frames)
    trail = _trail()
    assert trail.state == "drawing" and len(trail.strokes) == 1
    drawn = np.array(trail.strokes[0])
    # Every scripted point is within 2 px of the drawn polyline's points, and every drawn point is on the stroke.
    for p in stroke:
        assert np.min(np.hypot(*(drawn - p).T)) <= 2.0
    assert np.all(np.abs(np.hypot(*(drawn - (320.0, 240.0)).T) - 80.0) <= 2.0)
    assert h.last_command == (0.0, 0.0, 0.0)  # the robot stays still


def test_five_frames_of_one_are_not_enough_and_points_closer_than_5_px_are_not_added():
    assert _run([("one", (100.0, 100.0))] * 5) and _trail().state == "idle"
    frames = [("one", (100.0, 100.0))] * 6 + [("one", (102.0, 100.0)), ("one", (104.0, 100.0)), ("one", (106.0, 100.0))]
    _run(frames)
    assert _trail().strokes == (((100.0, 100.0), (106.0, 100.0)),)


def test_two_lifts_the_pen_and_one_puts_it_down_for_a_new_stroke():
    first = [(100.0 + 10 * i, 100.0) for i in range(10)]
    frames = [("one", first[0])] * 6 + [("one", p) for p in first]
    frames += [("two", (300.0 + 10 * i, 300.0)) for i in range(10)]  # moving while lifted draws nothing
    frames += [("one", (400.0, 100.0))] * 6 + [("one", (400.0, 100.0 + 10 * i)) for i in range(5)]
    _run(frames)
    trail = _trail()
    assert trail.state == "drawing" and len(trail.strokes) == 2
    assert trail.strokes[0] == tuple(first)
    assert all(y < 200 for _, y in trail.strokes[1]) and trail.strokes[1][0] == (400.0, 100.0)


def test_five_clears_and_stops_and_no_hand_changes_nothing():
    frames = [("one", (100.0, 100.0))] * 6 + [("one", (100.0 + 10 * i, 100.0)) for i in range(10)]
    frames += [(None, (0.0, 0.0))] * 20
    _run(frames)
    trail = _trail()
    assert trail.state == "drawing" and trail.points == 10
    frames += [("five", (300.0, 300.0))] + [("one", (300.0, 300.0 + 10 * i)) for i in range(3)]
    _run(frames)
    trail = _trail()
    assert trail.state == "idle" and trail.strokes == ()


def test_save_writes_the_drawing(tmp_path):
    out = tmp_path / "drawing.png"
    stroke = [(100.0 + 5 * i, 200.0) for i in range(80)]
    h = _harness(run_options={"save": str(out)})
    h.tick(86, before=Script([("one", stroke[0])] * 6 + [("one", p) for p in stroke]))
    h.shutdown()
    image = cv2.imread(str(out))
    assert image is not None and image.shape[:2] == (480, 640)
    ink = image.min(axis=2) < 128
    assert ink[195:206, 110:490].any(axis=0).all()  # the line, end to end
    assert not ink[:150].any() and not ink[260:].any()


def test_save_to_a_missing_folder_is_refused(tmp_path):
    from roverbt.modes import ModeOptionError

    with pytest.raises(ModeOptionError, match="no folder"):
        TreeHarness("fingertip-drawing", run_options={"save": str(tmp_path / "no" / "x.png")})


def test_the_camera_is_raised_first_and_the_tracing_starts_once_the_move_has_had_its_time():
    h = TreeHarness("fingertip-drawing")
    h.tick(RAISE_TICKS, before=Script([("one", (100.0, 100.0))] * RAISE_TICKS))
    assert h.servos.moves == [ServoMove(0.0, {4: 412}, 0.5)]  # the person-viewing posture, sent once
    assert h.tip == "Raise the camera" and h.status == Status.RUNNING
    client = py_trees.blackboard.Client(name="test-reader")
    client.register_key(key=drawing_keys.TRAIL.path, access=py_trees.common.Access.READ)
    assert not client.exists(drawing_keys.TRAIL.path)  # nothing traced yet
    h.tick(30, before=Script([("one", (100.0, 100.0))] * 30))
    assert h.tip == "Stay still" and _trail().state == "drawing"
    assert len(h.servos.moves) == 1 and h.last_command == (0.0, 0.0, 0.0)


def test_without_servos_the_tree_traces_at_once():
    clock = SimClock()
    mode = get_mode("fingertip-drawing")
    ctx = BuildContext(Robot(RecordingChassis(clock.now)), mode.configured(Config()), clock)
    root = mode.build(ctx)
    assert [c.name for c in root.children] == ["Trace the fingertip", "Stay still"]


def test_move_servos_moves_once_and_an_interrupted_move_is_sent_again():
    clock = SimClock()
    servos = SimServos(clock.now)
    robot = Robot(RecordingChassis(clock.now), servos=servos)
    move = MoveServos(robot, clock, {4: 412}, 0.5)
    move.tick_once()
    assert move.status == Status.RUNNING and robot.owners["servos"] is move
    move.stop(Status.INVALID)  # preempted half-way: it gives the servos up
    assert robot.owners["servos"] is None
    clock.advance(0.2)
    move.tick_once()
    assert [m.t for m in servos.moves] == [0.0, pytest.approx(0.2)]
    clock.advance(0.49)
    move.tick_once()
    assert move.status == Status.RUNNING
    clock.advance(0.01)
    move.tick_once()
    assert move.status == Status.SUCCESS
    clock.advance(1.0)
    move.tick_once()
    assert move.status == Status.SUCCESS and len(servos.moves) == 2
