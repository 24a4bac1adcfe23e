"""The self-driving course's settings (the ``self_driving`` section of the configuration)."""

from __future__ import annotations

from dataclasses import dataclass

from roverbt.actions.lane_following import MAX_SPEED_M_S


@dataclass(frozen=True)
class SelfDrivingConfig:
    """The self-driving course. Lane-following control (look-ahead, yaw-rate limit) is the ``lane_keeping``
    section's, parking the ``parking`` section's; the crosswalk's length and its stop line's offset are the
    course map's.

    Attributes:
        cruise_speed_m_s: speed along the road (the vendor's is 0.15).
        slow_speed_m_s: speed over the crosswalk (the vendor's 0.10).
        stale_after_s: the lane or the detections older than this: perception has stopped; brake to a stop.
        light_window: the traffic light's state is decided on the last this many frames ...
        light_votes: ... of which at least this many must agree (one odd frame neither stops nor releases).
        light_memory_s: a decided state is forgotten when no light was seen for this long.
        stop_reach_m: on red, stop once the stop line is at most this far ahead of the front bumper.
        stop_margin_m: stop with the front bumper this far before the stop line.
        stop_gain: approach speed per metre still to go before the stop point, 1/s.
        crosswalk_slow_before_m: slow down once the crosswalk's near edge is this close to the front bumper.
        crosswalk_clear_after_m: ... and stay slow until the rear bumper is this far past its far edge.
        crosswalk_edge_px: a crosswalk box whose bottom is this close to the frame's bottom is cut off by it, and
            says nothing of the near edge.
        crosswalk_sightings: sightings that place a crosswalk before it is acted on.
        sign_window: a sign counts as seen when ``sign_votes`` of the last this many frames show it.
        sign_votes: see ``sign_window``.
        right_sign_trigger_m: the right sign is acted on once it is this close ahead (from the car's centre).
        right_turn_window_m: a confirmed right sign is given up (a missed turn) when the car has driven this far
            from where it was confirmed without turning.
        right_turn_done_deg: the turn into the branch is made once the car has turned this far right.
        branch_quiet_s: in the branch, a fork in the lane after this long without one is where it joins the road.
        branch_merge_s: ... and the car has joined the road once that fork has been gone this long.
        right_branch_max_m: a branch is left after this far at most (its joining fork unseen).
        park_trigger_m: parking starts once the park sign is this close ahead of the front bumper.
    """

    cruise_speed_m_s: float = 0.15
    slow_speed_m_s: float = 0.10
    stale_after_s: float = 0.5
    light_window: int = 5
    light_votes: int = 3
    light_memory_s: float = 2.0
    stop_reach_m: float = 0.6
    stop_margin_m: float = 0.08
    stop_gain: float = 1.5
    crosswalk_slow_before_m: float = 0.5
    crosswalk_clear_after_m: float = 0.05
    crosswalk_edge_px: int = 8
    crosswalk_sightings: int = 3
    sign_window: int = 10
    sign_votes: int = 5
    right_sign_trigger_m: float = 1.2
    right_turn_window_m: float = 1.5
    right_turn_done_deg: float = 60.0
    branch_quiet_s: float = 1.0
    branch_merge_s: float = 0.5
    right_branch_max_m: float = 6.0
    park_trigger_m: float = 1.0

    def __post_init__(self) -> None:
        for name in ("cruise_speed_m_s", "slow_speed_m_s"):
            value = getattr(self, name)
            if not 0.0 < value <= MAX_SPEED_M_S:
                raise ValueError(f"self_driving.{name} {value} must be greater than 0 and not above the chassis "
                                 f"limit of {MAX_SPEED_M_S} m/s")
        if self.slow_speed_m_s > self.cruise_speed_m_s:
            raise ValueError("self_driving.slow_speed_m_s must not exceed cruise_speed_m_s")
        if not self.light_window / 2 < self.light_votes <= self.light_window:
            raise ValueError("self_driving.light_votes must be more than half of light_window, and not more")
        if not 1 <= self.sign_votes <= self.sign_window:
            raise ValueError("self_driving.sign_votes must be between 1 and sign_window")
