"""Ground truth scoring of a simulated drive: cross-track error, lane departures, laps, distance."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roverbt.common.course import CourseMap
from roverbt.hardware.sim.kinematics import Vehicle


@dataclass
class LaneMetrics:
    """Accumulates lane-keeping figures from the car's true pose, one ``update`` per simulation step.

    A departure is counted each time a wheel's outer edge goes from inside the lane to touching the
    yellow line, or from on the road to beyond the road's inner edge. Where the course has branches, a wheel
    on a branch's road is on the road too (a car crossing the loop's lanes into a branch departs from
    nothing), and the cross-track error is from the nearest lane centre the car is on.
    """

    world: CourseMap
    lane: int = 0
    cross_track: float = 0.0
    departures: int = 0
    distance_m: float = 0.0
    progress_m: float = 0.0
    _sum_sq: float = 0.0
    _max_abs: float = 0.0
    _samples: int = 0
    _departed: bool = False
    _last_s: float | None = None
    _last_xy: tuple[float, float] | None = None
    _contacts: list[tuple[float, float]] = field(default_factory=list)
    branches_taken: set[str] = field(default_factory=set)
    _on_branch: bool = False

    def update(self, car: Vehicle) -> None:
        world, track = self.world, self.world.track
        c, s = math.cos(car.yaw), math.sin(car.yaw)
        if not self._contacts:
            self._contacts = car.geom.wheel_contacts()
        pts = np.array([[car.x, car.y]] + [[car.x + c * bx - s * by, car.y + s * bx + c * by]
                                            for bx, by in self._contacts])
        # Off the loop the last arc length says nothing about where the car will join it again.
        ss, lat = track.project(pts, None if self._on_branch else self._last_s)
        edge = -world.yellow_width / 2
        on_road = (lat < edge) & (lat > world.road_inner_edge)
        cross = float(lat[0] - world.lane_centre_offset(self.lane))
        self._on_branch = False
        for branch in world.branches:
            bs, blat = branch.path.project(pts)
            inside = (bs > 0.0) & (bs < branch.path.length)
            width = branch.lanes * world.lane_width
            on_road |= inside & (blat < edge) & (blat > -width - world.inner_margin)
            centre = float(blat[0] + world.lane_width / 2)
            if inside[0] and -width < blat[0] < 0.0:
                if 0.35 <= bs[0] / branch.path.length <= 0.65:  # its middle: clear of the lanes it shares
                    self.branches_taken.add(branch.name)
                if abs(centre) < abs(cross):
                    cross, self._on_branch = centre, True
        self.cross_track = cross
        self._sum_sq += self.cross_track**2
        self._max_abs = max(self._max_abs, abs(self.cross_track))
        self._samples += 1
        departed = not bool(on_road[1:].all())
        # A car placed with a wheel on a line has not departed; leaving the road after that counts.
        if departed and not self._departed and self._samples > 1:
            self.departures += 1
        self._departed = departed
        s_now = float(ss[0])
        if self._last_s is not None and not self._on_branch:
            ds = (s_now - self._last_s + track.length / 2) % track.length - track.length / 2
            self.progress_m += ds
        self._last_s = s_now
        if self._last_xy is not None:
            self.distance_m += math.hypot(car.x - self._last_xy[0], car.y - self._last_xy[1])
        self._last_xy = (car.x, car.y)

    @property
    def off_road(self) -> bool:
        """Whether a wheel is off the road now (since the last update)."""
        return self._departed

    def took_branch(self, name: str) -> bool:
        """Whether the car drove in branch ``name``'s lane along its middle (where it shares no lane with the loop)."""
        return name in self.branches_taken

    @property
    def laps(self) -> int:
        return max(0, int(self.progress_m // self.world.track.length))

    @property
    def lap_fraction(self) -> float:
        return self.progress_m / self.world.track.length

    @property
    def cross_track_rms(self) -> float:
        return math.sqrt(self._sum_sq / self._samples) if self._samples else 0.0

    @property
    def cross_track_max(self) -> float:
        return self._max_abs
