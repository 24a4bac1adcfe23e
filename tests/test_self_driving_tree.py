"""The self-driving tree's decisions on a mocked blackboard (TreeHarness).

A small straight road stands in for perception: the car drives along x in the odometry frame from the commands
the tree sends; the crosswalk's near edge is at ``ZEBRA_X``, and each tick posts what the workers would see from
where the car is (the lane, the crosswalk's box and ground point, the light's state, the signs).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import py_trees
import pytest

from roverbt.actions.driving import keys as driving_keys
from roverbt.actions.parking import keys as parking_keys
from roverbt.common import keys
from roverbt.common.camera_model import CameraModel
from roverbt.common.chassis_geometry import geometry
from roverbt.common.course import load_course
from roverbt.perception.object_detector import Detection
from roverbt.perception.park_sign import SignSighting
from roverbt.testing import TreeHarness, lane_estimate

ZEBRA_X = 2.0  # the crosswalk's near edge, odom frame
CAMERA = CameraModel()
HALF = geometry("mecanum").length_m / 2
PRIOR = load_course("self-driving").crosswalk_prior()
STOP_LINE_X = ZEBRA_X - PRIOR.stop_line_before


def _read(key: keys.Key):
    client = py_trees.blackboard.Client(name="test-reader")
    client.register_key(key=key.path, access=py_trees.common.Access.READ)
    return client.get(key.path).value if client.exists(key.path) else None


class Road:
    """Posts perception for a car on a straight road; moves the car by the tree's last command."""

    def __init__(self, x: float = 0.0, light: Callable[[float], str | None] = lambda t: None,
                 zebra_x: float | None = ZEBRA_X) -> None:
        self.pose = (x, 0.0, 0.0)
        self.light = light
        self.zebra_x = zebra_x
        self.right_sign_at: float | None = None  # x of a right sign, seen while 0.3..2.5 m ahead
        self.park_sign_at: float | None = None
        self.fork_deg: float | None = None  # a branch's line leaving to the right, in view
        self.perceive = True  # False: the workers have stopped posting
        self.turn_right = False  # the car's heading follows the branch (see ``move``)

    def move(self, h: TreeHarness, dt: float) -> None:
        vx, vy, wz = h.last_command or (0.0, 0.0, 0.0)
        x, y, yaw = self.pose
        self.pose = (x + (vx * math.cos(yaw) - vy * math.sin(yaw)) * dt,
                     y + (vx * math.sin(yaw) + vy * math.cos(yaw)) * dt, yaw + wz * dt)

    def __call__(self, h: TreeHarness) -> None:
        self.move(h, 1.0 / 30.0)
        h.set(keys.ODOMETRY, self.pose)
        if not self.perceive:
            return
        x = self.pose[0]
        h.set(keys.LANE, lane_estimate(0.18 - self.pose[1], -math.degrees(self.pose[2]), seen_at=h.now,
                                       fork_heading_deg=self.fork_deg))
        objects: list[Detection] = []
        if self.zebra_x is not None:
            ahead = self.zebra_x - x
            u, v = CAMERA.ground_to_pixels([[ahead, 0.0]])[0] if ahead > 0 else (math.nan, math.nan)
            if math.isfinite(v) and v < CAMERA.height:
                objects.append(Detection("crosswalk", 0.9, (100.0, v - 40.0, 540.0, float(v)), (ahead, 0.0)))
        state = self.light(h.now)
        h.set(keys.TRAFFIC_LIGHT, state)
        right = None
        if self.right_sign_at is not None and 0.3 < self.right_sign_at - x < 2.5:
            right = Detection("right", 0.9, (500.0, 100.0, 530.0, 130.0), (self.right_sign_at - x, 0.3))
        h.set(keys.RIGHT_SIGN, right)
        park = None
        if self.park_sign_at is not None and 0.3 < self.park_sign_at - x < 2.5:
            park = SignSighting(self.park_sign_at - x, 0.3, (500, 100, 530, 130))
        h.set(keys.PARK_SIGN, park)
        h.set(keys.OBJECTS, objects)
        h.set(keys.CROSSWALK_DISTANCE, None)


def _harness() -> TreeHarness:
    return TreeHarness("self-driving")


def _bumper_to_line(road: Road) -> float:
    return STOP_LINE_X - (road.pose[0] + HALF)


def test_red_within_reach_stops_before_the_line_and_holds():
    h, road = _harness(), Road(x=0.8, light=lambda t: "red")
    h.tick(30 * 12, before=road)
    assert h.last_command == (0.0, 0.0, 0.0)
    assert 0.03 <= _bumper_to_line(road) <= 0.15
    assert _read(driving_keys.DECISION) == "red light: stop before the line"


def test_red_far_away_does_not_stop_yet():
    h, road = _harness(), Road(x=0.0, light=lambda t: "red")
    h.tick(30, before=road)
    # The stop line is more than stop_reach_m ahead: the car drives on.
    assert _bumper_to_line(road) > h.config.self_driving.stop_reach_m
    assert h.last_command[0] == pytest.approx(h.config.self_driving.cruise_speed_m_s, rel=0.05)
    assert _read(driving_keys.DECISION) == "follow the lane"


def test_one_red_frame_does_not_stop_the_car():
    flicker = {20}  # one frame of red among green ones
    h, road = _harness(), Road(x=0.8)
    frames = iter(range(10000))
    road.light = lambda t: "red" if next(frames) in flicker else "green"
    h.tick(60, before=road)
    assert min(c[0] for c in h.commands[-45:]) > 0.05
    assert _read(driving_keys.LIGHT) == "green"


def test_one_green_frame_does_not_release_a_red_stop_but_green_does():
    h, road = _harness(), Road(x=0.8, light=lambda t: "red")
    h.tick(30 * 12, before=road)
    held_at = road.pose[0]
    frames = iter(range(10000))
    road.light = lambda t: "green" if next(frames) == 3 else "red"
    h.tick(30, before=road)
    assert road.pose[0] == pytest.approx(held_at, abs=1e-6)
    assert h.last_command == (0.0, 0.0, 0.0)
    road.light = lambda t: "green"
    h.tick(30, before=road)
    assert road.pose[0] > held_at + 0.02
    assert _read(driving_keys.DECISION) == "crosswalk: slow"


def test_crosswalk_zone_is_driven_slowly_until_past_it():
    h, road = _harness(), Road(x=1.0, light=lambda t: "green")
    speeds = []

    def post(h: TreeHarness) -> None:
        road(h)
        rear = road.pose[0] - HALF
        if road.pose[0] + HALF >= ZEBRA_X and rear <= ZEBRA_X + PRIOR.length and h.last_command:
            speeds.append(h.last_command[0])

    h.tick(30 * 20, before=post)
    assert speeds and max(speeds) <= h.config.self_driving.slow_speed_m_s + 1e-9
    assert road.pose[0] - HALF > ZEBRA_X + PRIOR.length
    assert h.last_command[0] == pytest.approx(h.config.self_driving.cruise_speed_m_s, rel=0.05)


def test_stale_detections_brake_to_a_stop():
    h, road = _harness(), Road(x=0.0, zebra_x=None)
    h.tick(30, before=road)
    assert h.last_command[0] > 0.1
    road.perceive = False  # the workers stop; odometry goes on
    speeds: list[float] = []

    def post(h: TreeHarness) -> None:
        if h.last_command is not None:
            speeds.append(h.last_command[0])  # what the previous tick left the chassis with
        road(h)

    h.tick(30, before=post)
    assert h.last_command == (0.0, 0.0, 0.0)
    assert _read(driving_keys.DECISION) == "perception stale: brake"
    # Within the staleness limit and the brake's ramp the car is stopped, and the ramp does not slam it.
    cruise = h.config.self_driving.cruise_speed_m_s
    assert any(0.0 < v < cruise * 0.9 for v in speeds)
    assert all(b <= a + 1e-9 for a, b in zip(speeds, speeds[1:], strict=False))


def test_the_right_sign_is_acted_on_only_after_its_debounce():
    h, road = _harness(), Road(x=0.0, zebra_x=None)
    road.right_sign_at = 1.6
    votes = h.config.self_driving.sign_votes
    # The sign comes within the trigger distance from x = 0.4: it takes ``votes`` frames from there.
    trigger_x = road.right_sign_at - h.config.self_driving.right_sign_trigger_m
    confirmed_at = None

    def post(h: TreeHarness) -> None:
        nonlocal confirmed_at
        road(h)
        if confirmed_at is None and _read(driving_keys.RIGHT_TURN) is not None:
            confirmed_at = road.pose[0]

    h.tick(30 * 6, before=post)
    assert confirmed_at is not None
    frames_after_trigger = (confirmed_at - trigger_x) / (h.config.self_driving.cruise_speed_m_s / 30)
    assert frames_after_trigger >= votes - 1.5


def test_a_single_right_sign_frame_arms_nothing():
    h, road = _harness(), Road(x=0.5, zebra_x=None)
    frames = iter(range(10000))
    shown = {5}

    def post(h: TreeHarness) -> None:
        road.right_sign_at = 1.2 if next(frames) in shown else None
        road(h)

    h.tick(60, before=post)
    assert _read(driving_keys.RIGHT_TURN) is None
    assert _read(driving_keys.DECISION) == "follow the lane"


def test_a_confirmed_right_sign_takes_the_right_hand_line_at_the_fork():
    h, road = _harness(), Road(x=0.0, zebra_x=None)
    road.right_sign_at = 1.0
    h.tick(30 * 3, before=road)
    assert _read(driving_keys.DECISION) == "right sign: take the right branch"
    road.fork_deg = 30.0  # the branch's line leaves to the right
    h.tick(5, before=road)
    assert h.last_command[2] < -0.1  # turning right, onto the branch's line
    # Without the sign, the same fork is passed on the road's own (left-most) line.
    h2, road2 = _harness(), Road(x=0.0, zebra_x=None)
    road2.fork_deg = 30.0
    h2.tick(10, before=road2)
    assert abs(h2.last_command[2]) < 0.05


def test_the_park_sign_hands_over_to_parking():
    h, road = _harness(), Road(x=0.0, zebra_x=None)
    road.park_sign_at = 1.6
    h.tick(30 * 4, before=road)
    assert _read(driving_keys.PARK_SIGN_NEAR) is True
    assert _read(driving_keys.DECISION) == "park sign: park"
    assert _read(parking_keys.PARKING_SIGN) is not None  # the parking subtree located the sign
    assert h.statuses()["Park"] != py_trees.common.Status.INVALID


@pytest.mark.parametrize("branch", ["right turn", "red stop", "parking"])
def test_every_preempted_manoeuvre_stops_the_car(branch: str):
    red = branch == "red stop"
    h, road = _harness(), Road(x=0.9 if red else 0.0, zebra_x=ZEBRA_X if red else None,
                               light=lambda t: "red" if red else None)
    if branch == "right turn":
        road.right_sign_at = 1.0
        road.fork_deg = 30.0
        expected = "right sign: take the right branch"
    elif branch == "parking":
        road.park_sign_at = 1.5
        expected = "park sign: park"
    else:
        expected = "red light: stop before the line"
    h.tick(30 * 3, before=road)
    assert _read(driving_keys.DECISION) == expected
    road.perceive = False
    h.tick(30, before=road)
    assert h.last_command == (0.0, 0.0, 0.0)
    assert _read(driving_keys.DECISION) == "perception stale: brake"
    h.shutdown()
    assert h.last_command == (0.0, 0.0, 0.0)


def test_a_red_that_comes_when_the_line_is_too_near_to_stop_before_is_passed_through():
    from roverbt.actions.driving.crosswalk import CrosswalkAhead
    from roverbt.common.stamped import Stamped
    from roverbt.conditions.driving import StopLineWithinReach

    condition = StopLineWithinReach(0.6, commit_m=0.03, overrun_m=0.05)
    writer = py_trees.blackboard.Client(name="test writer")
    writer.register_key(key=driving_keys.CROSSWALK.path, access=py_trees.common.Access.WRITE)

    def at(line_m: float) -> py_trees.common.Status:
        writer.set(driving_keys.CROSSWALK.path, Stamped(CrosswalkAhead(line_m + 0.5, line_m, 1.0, 3), 0.0),
                   overwrite=True)
        condition.tick_once()
        return condition.status

    assert at(0.01) == py_trees.common.Status.FAILURE  # red with the line 1 cm ahead: go on
    assert at(-0.02) == py_trees.common.Status.FAILURE
    assert at(0.3) == py_trees.common.Status.SUCCESS  # seen in time: stop ...
    assert at(0.01) == py_trees.common.Status.SUCCESS  # ... and hold, even a little over the line
    assert at(-0.04) == py_trees.common.Status.SUCCESS
    assert at(-0.06) == py_trees.common.Status.FAILURE  # well over it: go on
    condition.stop(py_trees.common.Status.INVALID)
    assert at(0.02) == py_trees.common.Status.FAILURE  # a new red starts afresh
