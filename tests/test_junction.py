"""The self-driving course's junction: the branch in the course file, its picture, its lines, its ground truth."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from roverbt.actions.lane_following import LineChoice
from roverbt.common.course import CourseError, builtin_courses, load_course
from roverbt.common.track import Track
from roverbt.config import Config
from roverbt.hardware.sim.kinematics import Vehicle
from roverbt.hardware.sim.metrics import LaneMetrics
from roverbt.hardware.sim.renderer import Renderer
from roverbt.perception.lane import LaneDetector
from roverbt.perception.lane_estimate import LaneEstimator

WORLD = load_course("self-driving")
BRANCH = WORLD.branches[0]


def test_the_self_driving_course_is_built_in_and_its_branch_rejoins_the_loop():
    assert {"default", "self-driving"} <= set(builtin_courses())
    start = WORLD.track.pose_at(BRANCH.from_s)
    end = BRANCH.path.pose_at(BRANCH.path.length)
    joined = WORLD.track.pose_at(BRANCH.to_s)
    assert BRANCH.path.pose_at(0.0) == pytest.approx(start)
    assert end[:2] == pytest.approx(joined[:2], abs=0.01)
    assert math.cos(end[2] - joined[2]) == pytest.approx(1.0, abs=1e-4)
    # The junction's sign stands before the branch, the park sign after the two ways meet again.
    right = next(p for p in WORLD.props if p.get("kind") == "right")
    park = next(p for p in WORLD.props if p.get("kind") == "park")
    assert 0.3 < BRANCH.from_s - right["s"] < 1.0
    assert 0.0 < park["s"] - BRANCH.to_s < 0.6


def test_a_branch_that_does_not_end_on_the_loop_is_refused(tmp_path: Path):
    text = (Path(__file__).parents[1] / "common" / "courses" / "self-driving.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("[[arc, 0.9, -90], [line, 0.8], [arc, 0.9, -90]]", "[[arc, 0.9, -90], [line, 0.5]]"))
    with pytest.raises(CourseError, match="must end on the loop's yellow line"):
        load_course(bad)


def test_an_open_path_clamps_to_its_ends():
    path = Track((0.0, 0.0, 0.0), [("line", 1.0), ("arc", 0.5, -90)], closed=False)
    assert path.pose_at(-1.0) == pytest.approx((0.0, 0.0, 0.0))
    assert path.pose_at(10.0) == pytest.approx(path.pose_at(path.length))
    s, lat = path.project(np.array([[0.5, 0.2]]))
    assert s[0] == pytest.approx(0.5) and lat[0] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="does not close"):
        Track((0.0, 0.0, 0.0), [("line", 1.0)])


def _estimate_past_the_fork(ds: float):
    config = Config()
    frame = Renderer(WORLD, config.camera).render(WORLD.track.pose_at(BRANCH.from_s + ds, -0.18), "green")
    return LaneEstimator(LaneDetector(config.lane.color, None, config.lane.rois), config.camera).process(frame, 0.0)


def test_at_the_fork_the_bands_see_both_lines_and_the_choice_picks_one():
    lane = _estimate_past_the_fork(0.05)
    assert lane.forked
    left, right = LineChoice("left").select(lane), LineChoice("right").select(lane)
    # The road's own edge line stays 0.18 m to the left; the branch's curves away to the right.
    assert left.line_y_m == pytest.approx(0.18, abs=0.015)
    assert abs(left.heading_rad) < math.radians(3)
    def at_bands(line):  # lateral position where the bands look
        return line.line_y_m + math.tan(line.heading_rad) * 0.45

    assert at_bands(right) < at_bands(left) - 0.05
    assert right.heading_rad < -math.radians(8)
    assert LineChoice("vendor").select(lane) is lane


def _drive(poses: list[tuple[float, float, float]]) -> LaneMetrics:
    metrics = LaneMetrics(WORLD)
    car = Vehicle("mecanum")
    for x, y, yaw in poses:
        car.x, car.y, car.yaw = x, y, yaw
        metrics.update(car)
    return metrics


def test_ground_truth_tells_the_branch_from_the_road_and_neither_is_a_departure():
    lane = -WORLD.lane_width / 2
    through_branch = [BRANCH.path.pose_at(s, lane) for s in np.arange(0.0, BRANCH.path.length, 0.02)]
    before = [WORLD.track.pose_at(BRANCH.from_s - 0.5 + s, lane) for s in np.arange(0.0, 0.5, 0.02)]
    after = [WORLD.track.pose_at(BRANCH.to_s + s, lane) for s in np.arange(0.0, 0.5, 0.02)]
    taken = _drive(before + through_branch + after)
    assert taken.took_branch(BRANCH.name) and taken.departures == 0
    assert taken.cross_track_max < 0.01
    straight_on = [WORLD.track.pose_at(BRANCH.from_s - 0.5 + s, lane)
                   for s in np.arange(0.0, (BRANCH.to_s - BRANCH.from_s) % WORLD.track.length + 1.0, 0.02)]
    passed = _drive(straight_on)
    assert not passed.took_branch(BRANCH.name) and passed.departures == 0
    # Leaving the road is still a departure, on the branch as on the loop.
    off = _drive(through_branch[:60] + [BRANCH.path.pose_at(1.5, 0.1)])
    assert off.departures == 1
