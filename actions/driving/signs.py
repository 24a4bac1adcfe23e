"""Signs acted on only when several recent frames show them: the right-turn sign and the park sign."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.common import keys
from roverbt.common.geometry import Pose, compose
from roverbt.common.stamped import Stamped


@dataclass(frozen=True)
class RightTurn:
    """A confirmed right-turn sign (odometry frame).

    Attributes:
        confirmed_at: the car's pose when the sign was confirmed.
        road_heading: the road's direction then: the car's heading plus the lane line's relative to it.
        sign_at: the sign's foot, from the detector's ground estimate then (None where it had none).
    """

    confirmed_at: Pose
    road_heading: float
    sign_at: tuple[float, float] | None = None

    def past_sign_m(self, pose: Pose) -> float:
        """How far ``pose`` is past the sign along the road's direction at the sign (before it: negative)."""
        x0, y0 = self.sign_at if self.sign_at is not None else self.confirmed_at[:2]
        return math.cos(self.road_heading) * (pose[0] - x0) + math.sin(self.road_heading) * (pose[1] - y0)

    def summary(self) -> dict[str, Any]:
        return {"confirmed_at": [round(v, 3) for v in self.confirmed_at], "road_heading": round(self.road_heading, 3),
                "sign_at": None if self.sign_at is None else [round(v, 3) for v in self.sign_at]}


class _SignVotes(py_trees.behaviour.Behaviour):
    """Counts frames showing a sign among the last ``window``; ``confirmed`` once ``votes`` of them do. A sign
    confirms once per sighting: it must leave the view (a window with no hit) before it can confirm again."""

    def __init__(self, name: str, sign: keys.Key, window: int, votes: int,
                 hit: Callable[[Any], bool] = lambda value: value is not None) -> None:
        super().__init__(name)
        self.sign, self.votes, self.hit = sign, votes, hit
        self.window: deque[bool] = deque(maxlen=window)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=sign.path, access=Access.READ)
        self.bb.register_key(key=keys.ODOMETRY.path, access=Access.READ)
        self._last_stamp: float | None = None
        self._spent = False

    def new_confirmation(self) -> bool:
        """Reads this tick's frame; True on the tick the sign becomes confirmed."""
        obs = keys.read(self.bb, self.sign)
        if obs is None or obs.stamp == self._last_stamp:
            return False
        self._last_stamp = obs.stamp
        self.window.append(bool(self.hit(obs.value)))
        hits = sum(self.window)
        if hits == 0:
            self._spent = False
        self.feedback_message = f"{hits}/{len(self.window)} frames" + (" (acted on)" if self._spent else "")
        if hits >= self.votes and not self._spent:
            self._spent = True
            return True
        return False


def _near(trigger_m: float) -> Callable[[Any], bool]:
    """A detection whose ground point is at most ``trigger_m`` ahead (one without a ground point counts)."""
    return lambda d: d is not None and (d.ground is None or 0.0 < d.ground[0] <= trigger_m)


class WatchRightSign(_SignVotes):
    """Writes ``/driving/right_turn`` when the right-turn sign is confirmed within ``trigger_m`` ahead (near
    enough that the car is on the road the junction is on); always SUCCESS."""

    def __init__(self, window: int, votes: int, trigger_m: float, name: str = "Watch for a right sign") -> None:
        super().__init__(name, keys.RIGHT_SIGN, window, votes, hit=_near(trigger_m))
        self.bb.register_key(key=driving_keys.RIGHT_TURN.path, access=Access.WRITE)
        self.bb.register_key(key=keys.LANE.path, access=Access.READ)

    def update(self) -> Status:
        odom = keys.read(self.bb, keys.ODOMETRY)
        if self.new_confirmation() and odom is not None:
            sign, lane = keys.read(self.bb, keys.RIGHT_SIGN), keys.read(self.bb, keys.LANE)
            ground = None if sign is None or sign.value is None else sign.value.ground
            at = None if ground is None else compose(odom.value, (ground[0], ground[1], 0.0))[:2]
            relative = lane.value.heading_rad if lane is not None and lane.value.found else 0.0
            turn = RightTurn(odom.value, odom.value[2] + relative, at)
            self.bb.set(driving_keys.RIGHT_TURN.path, Stamped(turn, odom.stamp), overwrite=True)
        return Status.SUCCESS


class WatchParkSign(_SignVotes):
    """Sets ``/driving/park_sign_near`` once the park sign is confirmed within ``trigger_m`` ahead; always SUCCESS."""

    def __init__(self, window: int, votes: int, trigger_m: float, name: str = "Watch for the park sign") -> None:
        super().__init__(name, keys.PARK_SIGN, window, votes,
                         hit=lambda sighting: sighting is not None and 0.0 < sighting.x_m <= trigger_m)
        self.bb.register_key(key=driving_keys.PARK_SIGN_NEAR.path, access=Access.WRITE)

    def update(self) -> Status:
        if self.new_confirmation():
            odom = keys.read(self.bb, keys.ODOMETRY)
            self.bb.set(driving_keys.PARK_SIGN_NEAR.path, Stamped(True, 0.0 if odom is None else odom.stamp),
                        overwrite=True)
        return Status.SUCCESS
