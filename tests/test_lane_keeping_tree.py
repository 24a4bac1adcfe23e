"""The lane-keeping tree on a mocked blackboard (TreeHarness)."""

from __future__ import annotations

import pytest

from roverbt.common import keys
from roverbt.testing import TreeHarness, lane_estimate

LOST = 0.6  # the default lost_timeout_s
STOP = (0.0, 0.0, 0.0)


def _post_fresh(line_y_m: float = 0.18, heading_deg: float = 0.0, bands: int = 3):
    def post(h: TreeHarness) -> None:
        h.set(keys.LANE, lane_estimate(line_y_m, heading_deg, bands, seen_at=h.now))
    return post


def test_never_seen_lane_means_stopped():
    h = TreeHarness("lane-keeping")
    h.tick(n=3)
    assert h.last_command == STOP
    assert h.tip == "Hold stopped"


def test_follows_a_fresh_lane_forward():
    h = TreeHarness("lane-keeping")
    h.tick(n=5, before=_post_fresh())
    vx, vy, wz = h.last_command
    assert vx == pytest.approx(0.25)
    assert vy == 0.0 and abs(wz) < 0.05
    assert h.tip == "Follow lane"


@pytest.mark.parametrize("line_y, turn", [(0.25, +1), (0.10, -1)])
def test_steers_back_to_the_lane_centre(line_y, turn):
    # The line further left than 0.18 m means the car is right of the centre: turn left (wz > 0).
    h = TreeHarness("lane-keeping")
    h.tick(before=_post_fresh(line_y))
    assert h.last_command[2] * turn > 0.05


def test_follows_the_line_turning():
    h = TreeHarness("lane-keeping")
    h.tick(before=_post_fresh(0.18, heading_deg=-15))
    assert h.last_command[2] < -0.05  # the road bends right


def test_slows_when_the_line_is_weak():
    full, weak = TreeHarness("lane-keeping"), None
    full.tick(before=_post_fresh(bands=3))
    v_full = full.last_command[0]
    weak = TreeHarness("lane-keeping")
    weak.tick(before=_post_fresh(bands=(2,)))  # only the far band
    assert 0 < weak.last_command[0] < 0.8 * v_full


def test_stale_lane_ends_in_zero_command_within_the_timeout():
    h = TreeHarness("lane-keeping")
    h.tick(n=10, before=_post_fresh())
    seen = h.now - 1 / 30
    dt = 0.02
    speeds = []
    while h.now <= seen + LOST + dt:
        h.tick(dt=dt)
        speeds.append(h.last_command[0])
    assert h.last_command == STOP
    assert all(b <= a + 1e-12 for a, b in zip(speeds, speeds[1:], strict=False)), "speed only falls"
    assert speeds[0] > 0  # brakes first, no jerk to zero
    h.tick(n=20)
    assert h.last_command == STOP and h.tip == "Hold stopped"


def test_no_line_in_view_brakes_then_stops():
    h = TreeHarness("lane-keeping")
    h.tick(n=5, before=_post_fresh())
    seen = h.now - 1 / 30

    def nothing(h: TreeHarness) -> None:
        h.set(keys.LANE, lane_estimate(None, seen_at=seen))

    h.tick(before=nothing)
    assert h.tip == "Brake to stop" and 0 < h.last_command[0] < 0.25
    h.tick(n=int(LOST * 30) + 2, before=nothing)
    assert h.last_command == STOP


def test_lane_coming_back_resumes_driving():
    h = TreeHarness("lane-keeping")
    h.tick(n=30)
    h.tick(n=2, before=_post_fresh())
    assert h.last_command[0] > 0 and h.tip == "Follow lane"


def test_interrupt_cancels_motion():
    h = TreeHarness("lane-keeping")
    h.tick(n=3, before=_post_fresh())
    assert h.last_command[0] > 0
    h.shutdown()
    assert h.last_command == STOP


def test_speed_option_and_chassis():
    h = TreeHarness("lane-keeping", chassis="ackermann", lane_keeping={"speed_m_s": 0.2})
    h.tick(before=_post_fresh())
    assert h.last_command[0] == pytest.approx(0.2)


def test_unknown_mode():
    with pytest.raises(KeyError, match="unknown mode 'flying'"):
        TreeHarness("flying")
