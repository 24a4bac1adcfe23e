"""Taking the right branch at a junction: follow the right-most line until the car has turned into it."""

from __future__ import annotations

import math

from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.actions.driving.config import SelfDrivingConfig
from roverbt.actions.lane_following import FollowLane, LaneKeepingConfig, LineChoice
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.geometry import wrap
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot


class TakeRightBranch(FollowLane):
    """Follows the right-most line from the confirmed right sign until the branch joins the road again: where a
    branch leaves to the right its line is the right-most, so the car turns into it (closed loop on the line, not a
    timed turn); where it joins the road again, the branch's own line is the right-most one.

    The turn is made once odometry says the car has turned ``right_turn_done_deg`` to the right of the road's
    direction at the sign; it is missed (FAILURE) when the car is ``right_turn_window_m`` past the sign without
    having turned. In the branch, the lane's fork where it joins the road (two lines in the bands after a stretch
    of one) ends it: SUCCESS once the fork has been gone for ``branch_merge_s``, or after ``right_branch_max_m``.
    Either way ``/driving/right_turn`` is cleared. FAILURE too without a confirmed sign, odometry or a lane.
    """

    def __init__(self, robot: Robot, clock: Clock, lane: LaneKeepingConfig, config: SelfDrivingConfig,
                 choice: LineChoice, name: str = "Take the right branch") -> None:
        super().__init__(robot, clock, lane, name, choice)
        self.driving = config
        self.line_choice = choice
        self.bb.register_key(key=driving_keys.RIGHT_TURN.path, access=Access.WRITE)
        self.bb.register_key(key=keys.ODOMETRY.path, access=Access.READ)
        self.in_branch = False
        self._branch_m = 0.0
        self._last_xy: tuple[float, float] | None = None
        self._fork_at: float | None = None
        self._quiet_since: float | None = None
        self._merging = False

    def initialise(self) -> None:
        self.line_choice.prefer = "right"

    def update(self) -> Status:
        turn, odom = keys.read(self.bb, driving_keys.RIGHT_TURN), keys.read(self.bb, keys.ODOMETRY)
        lane = keys.read(self.bb, keys.LANE)
        if turn is None or turn.value is None or odom is None:
            self.feedback_message = "no confirmed sign or no odometry"
            return Status.FAILURE
        turned = -math.degrees(wrap(odom.value[2] - turn.value.road_heading))
        if not self.in_branch:
            if turned >= self.driving.right_turn_done_deg:
                self.in_branch, self._branch_m, self._last_xy = True, 0.0, odom.value[:2]
                self._fork_at, self._quiet_since, self._merging = None, None, False
            elif turn.value.past_sign_m(odom.value) > self.driving.right_turn_window_m:
                self._finish()
                self.feedback_message = "no branch to the right: turn missed"
                return Status.FAILURE
        if self.in_branch and self._left_branch(odom.value, lane is not None and lane.value.forked):
            self._finish()
            self.feedback_message = "the branch has joined the road"
            return Status.SUCCESS
        status = super().update()
        where = f"in the branch, {self._branch_m:.1f} m" if self.in_branch else f"turned {turned:.0f} degrees"
        self.feedback_message = f"{where}; {self.feedback_message}"
        return status

    def _left_branch(self, pose: tuple[float, float, float], forked: bool) -> bool:
        """Tracks the fork where the branch joins the road; True once the car is past it (or has driven far)."""
        now = self.clock.now()
        if self._last_xy is not None:
            self._branch_m += math.hypot(pose[0] - self._last_xy[0], pose[1] - self._last_xy[1])
        self._last_xy = pose[:2]
        if forked:
            # A fork after a stretch without one is where the branch joins the road (not the one it left).
            if self._quiet_since is not None and now - self._quiet_since >= self.driving.branch_quiet_s:
                self._merging = True
            self._fork_at, self._quiet_since = now, None
        elif self._quiet_since is None:
            self._quiet_since = now
        merged = self._merging and not forked and self._fork_at is not None and (
            now - self._fork_at >= self.driving.branch_merge_s)
        return merged or self._branch_m >= self.driving.right_branch_max_m

    def _finish(self) -> None:
        self.in_branch = False
        self.line_choice.prefer = "left"
        self.bb.set(driving_keys.RIGHT_TURN.path, Stamped(None, self.clock.now()), overwrite=True)

    def terminate(self, new_status: Status) -> None:
        # Preempted (a red light, the park sign): the others follow the road's own line, the left-most; a
        # preemption in the branch resumes here while the sign is still confirmed.
        self.line_choice.prefer = "left"
        super().terminate(new_status)
