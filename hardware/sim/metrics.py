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
    yellow line, or from on the road to beyond the road's inner edge.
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

    def update(self, car: Vehicle) -> None:
        track = self.world.track
        c, s = math.cos(car.yaw), math.sin(car.yaw)
        if not self._contacts:
            self._contacts = car.geom.wheel_contacts()
        pts = np.array([[car.x, car.y]] + [[car.x + c * bx - s * by, car.y + s * bx + c * by]
                                            for bx, by in self._contacts])
        ss, lat = track.project(pts, self._last_s)
        self.cross_track = float(lat[0] - self.world.lane_centre_offset(self.lane))
        self._sum_sq += self.cross_track**2
        self._max_abs = max(self._max_abs, abs(self.cross_track))
        self._samples += 1
        wheels = lat[1:]
        departed = bool(wheels.max() > -self.world.yellow_width / 2 or wheels.min() < self.world.road_inner_edge)
        if departed and not self._departed:
            self.departures += 1
        self._departed = departed
        s_now = float(ss[0])
        if self._last_s is not None:
            ds = (s_now - self._last_s + track.length / 2) % track.length - track.length / 2
            self.progress_m += ds
        self._last_s = s_now
        if self._last_xy is not None:
            self.distance_m += math.hypot(car.x - self._last_xy[0], car.y - self._last_xy[1])
        self._last_xy = (car.x, car.y)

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
