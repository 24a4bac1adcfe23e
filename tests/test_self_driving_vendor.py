"""The vendor's self-driving rules (the baseline) on a mocked blackboard: its pixel thresholds and timings."""

from __future__ import annotations

import pytest

from roverbt.common import keys
from roverbt.modes import ModeSpec
from roverbt.perception.lane import LaneResult
from roverbt.perception.lane_estimate import LaneEstimate
from roverbt.perception.object_detector import Detection
from roverbt.testing import TreeHarness
from roverbt.trees.self_driving import vendor


def _mode() -> ModeSpec:
    return ModeSpec("vendor-loop", "test", lambda ctx: vendor.VendorMainLoop(ctx.robot, ctx.clock))


def _lane(lane_x: float | None) -> LaneEstimate:
    weights = (0.7, 0.2, 0.1)
    if lane_x is None:
        return LaneEstimate(LaneResult(None, -1.0, (None,) * 3, (0.0,) * 3, weights), (), None, None, None)
    det = LaneResult(0.0, lane_x, ((lane_x, 465.0), (lane_x, 405.0), (lane_x, 345.0)), (400.0,) * 3, weights)
    return LaneEstimate(det, (), 0.18, 0.0, 0.0)


class Frames:
    """Posts one frame per tick: the lane's right-most band centre and the detector's boxes."""

    def __init__(self) -> None:
        self.lane_x: float | None = 100.0
        self.objects: list[Detection] = []

    def __call__(self, h: TreeHarness) -> None:
        h.set(keys.LANE, _lane(self.lane_x))
        h.set(keys.OBJECTS, list(self.objects))


def _crosswalk(centre_y: float) -> Detection:
    return Detection("crosswalk", 0.9, (100.0, centre_y - 20.0, 540.0, centre_y + 20.0))


def _lamp(state: str, side: float) -> Detection:
    return Detection(state, 0.9, (400.0, 100.0, 400.0 + side, 100.0 + side))


def test_p_control_on_pixels_and_the_sharp_turn():
    h, frames = TreeHarness(_mode()), Frames()
    frames.lane_x = 120.0
    h.tick(1, before=frames)
    assert h.last_command == pytest.approx((0.15, 0.0, 0.01 * (100 - 120)))
    frames.lane_x = 151.0
    h.tick(1, before=frames)
    assert h.last_command == pytest.approx((0.15, 0.0, -0.45))


def test_no_lane_publishes_nothing_so_the_last_command_stays():
    h, frames = TreeHarness(_mode()), Frames()
    h.tick(1, before=frames)
    sent = len(h.commands)
    frames.lane_x = None
    h.tick(10, before=frames)
    assert len(h.commands) == sent  # the vendor's hole: the car keeps the last set-point


def test_three_crosswalk_frames_slow_down_and_a_small_red_lamp_stops_until_green():
    h, frames = TreeHarness(_mode()), Frames()
    frames.objects = [_crosswalk(460.0)]
    h.tick(2, before=frames)
    assert h.last_command[0] == pytest.approx(0.15)
    h.tick(1, before=frames)
    assert h.last_command[0] == pytest.approx(0.10)
    frames.objects = [_lamp("red", 40.0)]  # 1600 px^2: too big, the vendor does not stop
    h.tick(3, before=frames)
    assert h.last_command[0] == pytest.approx(0.10)
    frames.objects = [_lamp("red", 20.0)]
    h.tick(1, before=frames)
    assert h.last_command == (0.0, 0.0, 0.0)
    sent = len(h.commands)
    frames.objects = []
    h.tick(30 * 10, before=frames)
    assert len(h.commands) == sent  # stopped: nothing published, whatever the time
    frames.objects = [_lamp("green", 20.0)]
    h.tick(1, before=frames)
    assert h.last_command[0] > 0.0  # released (the slow-down's time ran out during the wait)


def test_ten_right_sign_frames_force_a_three_second_turn():
    h, frames = TreeHarness(_mode()), Frames()
    frames.objects = [Detection("right", 0.9, (500.0, 100.0, 530.0, 130.0))]
    h.tick(9, before=frames)
    assert h.last_command[2] == pytest.approx(0.0)
    h.tick(1, before=frames)
    assert h.last_command[2] == pytest.approx(-0.45)
    frames.objects = []
    h.tick(int(30 * 2.9), before=frames)
    assert h.last_command[2] == pytest.approx(-0.45)
    h.tick(10, before=frames)
    assert h.last_command[2] == pytest.approx(0.0)


def test_the_vendor_runs_without_a_watchdog_and_with_its_own_bands():
    from roverbt.config import Config

    config = vendor.vendor_config(Config())
    assert config.safety.watchdog_timeout_s > 1e6
    assert all(x1 <= 320 for _, _, _, x1, _ in config.lane.rois)
