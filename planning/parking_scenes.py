"""Parking scenes in the slot's own frame: the goal pose, the obstacles around it, a nominal start.

The slot frame has its origin at the slot centre and x along the road's direction of travel; +y
points back towards the lane the car arrives in. A parallel bay is entered with the car's heading
along x; a perpendicular slot is entered nose first, heading -y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roverbt.common.chassis_geometry import geometry
from roverbt.common.course import CourseMap, SlotPrior, load_course
from roverbt.common.geometry import Pose, Rect

SLOT_KINDS = ("parallel", "perpendicular")


@dataclass(frozen=True)
class ParkingScene:
    """What the planner needs for one slot.

    Attributes:
        kind: ``parallel`` or ``perpendicular``.
        goal: chassis-centre target pose in the slot frame.
        obstacles: parked cars and walls, slot frame.
        start: the nominal start pose: the centre of the arrival lane, before the slot.
        via: poses for the planner's scripted initial guess (any chassis that may drive either way).
        ackermann_via: the scripted guess for an Ackermann car, one pose per phase boundary.
        ackermann_phases: the Ackermann car's direction pattern.
    """

    kind: str
    goal: Pose
    obstacles: tuple[Rect, ...]
    start: Pose
    via: tuple[Pose, ...]
    ackermann_via: tuple[Pose, ...]
    ackermann_phases: tuple[str, ...]

    def via_for(self, chassis: str, start: Pose | None = None, intervals: int = 24) -> list[Pose]:
        """The planner's scripted guess for ``chassis``; for an Ackermann car entering a parallel bay from
        ``start`` it is a whole drive-past-and-reverse path of ``intervals + 1`` poses."""
        if chassis == "ackermann" and self.kind == "parallel" and start is not None:
            return two_arc_parallel_path(start, self.goal, intervals)
        if chassis == "tank" and self.kind == "parallel":
            # A tank does best from the straight-line guess (the fallback guess is tried after it).
            return []
        return self.fallback_via_for(chassis)

    def fallback_via_for(self, chassis: str, start: Pose | None = None, intervals: int = 24) -> list[Pose]:
        """The guess the planner tries last. For a tank entering a parallel bay from ``start`` it is the
        drive-past-and-reverse path of ``intervals + 1`` poses: a path the tank can drive as it is, where the
        sideways drive-past guess leads it into long loops."""
        if chassis == "tank" and self.kind == "parallel" and start is not None:
            return two_arc_parallel_path(start, self.goal, intervals)
        return list(self.ackermann_via if chassis == "ackermann" else self.via)

    def phases_for(self, chassis: str) -> tuple[str, ...]:
        return self.ackermann_phases if chassis == "ackermann" else ("any",)


def parking_scene(kind: str, slot_length: float, slot_width: float, lane_offset: float,
                  car_length: float = 0.32, car_width: float = 0.26, gap: float = 0.02,
                  wall: float = 0.05) -> ParkingScene:
    """Builds a scene.

    Args:
        kind: ``parallel`` (a bay along the kerb with parked cars ahead and behind and the kerb
            wall beside it) or ``perpendicular`` (a slot with parked cars left and right and a wall
            at its end).
        slot_length: along the car's parked heading, m.
        slot_width: across it, m.
        lane_offset: distance from the slot centre to the arrival lane's centre line, m.
        car_length, car_width: size of the parked cars (and of ours).
        gap: distance between a slot's end line and the parked car beyond it.
        wall: thickness of walls.

    Raises:
        ValueError: for an unknown kind.
    """
    hl, hw = car_length / 2, car_width / 2
    if kind == "parallel":
        ahead = slot_length / 2 + gap + hl
        obstacles = (Rect(-ahead, 0.0, hl, hw), Rect(ahead, 0.0, hl, hw),
                     Rect(0.0, -(slot_width / 2 + wall / 2), slot_length / 2 + car_length + gap, wall / 2))
        past = (slot_length / 2 + 0.2, lane_offset - 0.03, 0.0)
        # An Ackermann car drives past the bay, reverses in swinging its tail to the kerb, then straightens.
        swing = (-0.05, 0.02, 0.3)
        return ParkingScene(kind, (0.0, 0.0, 0.0), obstacles, (-1.2, lane_offset, 0.0),
                            ((slot_length / 2 + 0.1, min(lane_offset, slot_width), 0.0),), (past, swing),
                            ("forward", "reverse", "forward"))
    if kind == "perpendicular":
        beside = slot_width + gap
        obstacles = (Rect(-beside, 0.0, hl, hw, -math.pi / 2), Rect(beside, 0.0, hl, hw, -math.pi / 2),
                     Rect(0.0, -(slot_length / 2 + wall / 2), 1.5 * slot_width + car_width, wall / 2))
        via = ((0.35, lane_offset - 0.13, -0.6),)
        return ParkingScene(kind, (0.0, 0.0, -math.pi / 2), obstacles, (-1.0, lane_offset, 0.0), via, via,
                            ("forward",))
    raise ValueError(f"unknown slot kind {kind!r}; choose one of {', '.join(SLOT_KINDS)}")


def two_arc_parallel_path(start: Pose, goal: Pose, intervals: int, radius: float = 0.42,
                          wheelbase: float | None = None) -> list[Pose]:
    """Chassis-centre poses of the textbook Ackermann parallel manoeuvre, as three equal phases of nodes:
    drive forward to beside the bay, reverse along two opposite arcs of ``radius`` into it, stand.

    Poses are in the slot frame (goal heading 0, arrival lane at +y); the arcs are laid for the rear axle.
    """
    per = intervals // 3
    half = (geometry("ackermann").wheelbase_m if wheelbase is None else wheelbase) / 2
    gx, gy = goal[0] - half, goal[1]
    sx, sy = start[0] - half * math.cos(start[2]), start[1] - half * math.sin(start[2])
    d = max(0.05, min(sy - gy, 3.5 * radius))
    phi = math.acos(1.0 - d / (2.0 * radius))
    rx, ry = gx + 2.0 * radius * math.sin(phi), gy + d
    ref: list[Pose] = []
    for i in range(per + 1):  # forward, straight to the reversing point
        t = i / per
        ref.append((sx + t * (rx - sx), sy + t * (ry - sy), (1 - t) * start[2]))
    c1 = (rx, ry - radius)
    p1 = (c1[0] - radius * math.sin(phi), c1[1] + radius * math.cos(phi))
    c2 = (p1[0] - radius * math.sin(phi), p1[1] + radius * math.cos(phi))
    first = per // 2
    for i in range(1, first + 1):  # reverse, yaw rising to phi
        th = phi * i / first
        ref.append((c1[0] - radius * math.sin(th), c1[1] + radius * math.cos(th), th))
    for i in range(1, per - first + 1):  # reverse, yaw back to 0
        th = phi * (1 - i / (per - first))
        ref.append((c2[0] + radius * math.sin(th), c2[1] - radius * math.cos(th), th))
    ref += [(gx, gy, 0.0)] * (intervals + 1 - len(ref))
    return [(x + half * math.cos(th), y + half * math.sin(th), th) for x, y, th in ref]


def scene_for(prior: SlotPrior) -> ParkingScene:
    """The scene of a slot as the course map describes it."""
    return parking_scene(prior.kind, prior.length, prior.width, prior.lane_offset, *prior.parked_car, prior.gap,
                         prior.wall)


def default_scene(kind: str, course: CourseMap | None = None) -> ParkingScene:
    """The scene of slot ``kind`` in ``course`` (default: the built-in course: a 0.90 x 0.32 m bay one lane
    over, a 0.42 x 0.34 m slot beyond it)."""
    return scene_for((course or load_course()).slot_prior(kind))


def planner_for(chassis: str, scene: ParkingScene, cap_s: float = 0.5):
    """The planner for one chassis and slot type (build it once and reuse it)."""
    from roverbt.planning.parking_planner import ParkingPlanner

    return ParkingPlanner(chassis, len(scene.obstacles), cap_s=cap_s, phases=scene.phases_for(chassis))
