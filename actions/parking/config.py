"""The parking behaviours' settings (the ``parking`` section of the configuration)."""

from __future__ import annotations

from dataclasses import dataclass

from roverbt.planning.parking_scenes import SLOT_KINDS


@dataclass(frozen=True)
class ParkingConfig:
    """The parking mode. Where the slots lie from the park sign, and what stands around them, is the course
    map's (``course`` section); these are the manoeuvre's own settings.

    Attributes:
        slot: which slot to park in, ``parallel`` or ``perpendicular``.
        search_speed_m_s: lane-following speed while looking for the park sign.
        sightings: park-sign sightings averaged before the slot is located.
        parallel_approach_m: the manoeuvre into the parallel bay starts this far before its centre.
        perpendicular_approach_m: the same for the perpendicular slot.
        road_direction_ticks: lane observations averaged for the road's direction at the slot.
        approach_stall_s: give up parking (and stop) when the car comes no nearer to the manoeuvre start for
            this long (the lane follower has lost the line).
        plan_cap_s: wall-time cap of one planner solve.
        plan_wait_s: in lockstep runs, how long a tick waits for a plan before going on without it (so a
            run's result does not depend on the host's speed); real-time runs never wait.
        replan_error_m: re-plan when the tracking error grows beyond this.
        replan_heading_deg: ... or the heading error beyond this.
        max_replans: give up (and stop) after this many re-plans.
        settle_s: time allowed after the plan's end for the final alignment.
        position_tolerance_m: the alignment is done within this distance (by odometry)...
        heading_tolerance_deg: ... and this heading error.
    """

    slot: str = "parallel"
    search_speed_m_s: float = 0.15
    sightings: int = 6
    parallel_approach_m: float = 1.2
    perpendicular_approach_m: float = 1.0
    road_direction_ticks: int = 10
    approach_stall_s: float = 5.0
    plan_cap_s: float = 1.5
    plan_wait_s: float = 10.0
    replan_error_m: float = 0.06
    replan_heading_deg: float = 8.0
    max_replans: int = 3
    settle_s: float = 2.5
    position_tolerance_m: float = 0.01
    heading_tolerance_deg: float = 1.0

    def __post_init__(self) -> None:
        if self.slot not in SLOT_KINDS:
            raise ValueError(f"parking.slot must be one of {', '.join(SLOT_KINDS)}, not {self.slot!r}")
