"""Lockstep runs in the simulator: render, perceive, commit, tick, act, step the world by dt. Deterministic."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from roverbt.common.clock import SimClock
from roverbt.common.course import CourseMap
from roverbt.config import Config
from roverbt.hardware.protocols import Chassis
from roverbt.hardware.robot import Robot
from roverbt.hardware.sim.backend import SimCar
from roverbt.modes import ModeSpec
from roverbt.session import TreeSession
from roverbt.watchdog import ChassisWatchdog


@dataclass(frozen=True)
class StopAfter:
    """When a run ends: the first limit reached. At least one must be set."""

    laps: int | None = None
    ticks: int | None = None
    duration_s: float | None = None


class LockstepRunner:
    """Runs a mode's tree against the simulated car, one frame per tick.

    Args:
        mode: the mode to run.
        config: configuration.
        chassis: chassis type.
        seed: seeds start-pose jitter and camera noise; the same seed gives the same run.
        start: the car's start pose in the world (default: the course's start, jittered by the seed).
        world: the course (default: the configured course map).
        options: the mode's extra run options by dest.
        stall_s: the run ends once the car has stood still this long (None: never; default: the mode's; a trial
            runner whose car waits, at a red light say, gives a longer one).
        drive: the chassis interface the tree drives (default: the simulated car's own), e.g. a real backend's
            chassis talking to a board emulator.
        before_world_step: called with the car after each tick, before the world steps (sets the car's chassis
            command from wherever ``drive`` sent it).
    """

    def __init__(self, mode: ModeSpec, config: Config, chassis: str = "mecanum", seed: int = 0,
                 start: tuple[float, float, float] | None = None, world: CourseMap | None = None,
                 options: dict[str, Any] | None = None, stall_s: float | None | str = "mode",
                 drive: Chassis | None = None, before_world_step: Callable[[SimCar], None] | None = None) -> None:
        self.config = config
        self.stall_s = mode.stall_s if stall_s == "mode" else stall_s
        self.mode = mode
        self.seed = seed
        self.car = SimCar.from_config(config, chassis, seed, world, start)
        self.clock = SimClock()
        self.watchdog = ChassisWatchdog(drive or self.car.chassis, self.clock.now, config.safety.watchdog_timeout_s)
        self.before_world_step = before_world_step
        self.robot = Robot.from_devices(self.watchdog, chassis, self.car.devices())
        self.session = TreeSession(mode, self.robot, config, self.clock, options, lockstep=True, backend="sim")
        self.ticks = 0
        self.last_frame: np.ndarray | None = None  # the camera frame of the latest tick
        self.tick_time = 0.0  # the clock's time during the latest tick
        self._still_since: float | None = None
        self.finished = False  # set by an on_tick observer to end the run early
        self.stop_reason: str | None = None

    def step(self) -> None:
        """One tick: render, perceive, sense, commit + tick, watchdog check, step the world by dt."""
        stamp = self.clock.now()
        self.tick_time = stamp
        frame = self.car.render()
        self.last_frame = frame
        self.session.perceive(frame, stamp)
        self.session.sense(stamp)
        self.session.tick()
        self.watchdog.check()
        if self.before_world_step is not None:
            self.before_world_step(self.car)
        self.car.step(self.config.sim.dt_s, self.config.sim.substeps)
        self.clock.advance(self.config.sim.dt_s)
        self.ticks += 1
        if self.car.vehicle.speed < 1e-3 and not self.watchdog.moving:
            self._still_since = self.clock.now() if self._still_since is None else self._still_since
        else:
            self._still_since = None

    @property
    def stalled(self) -> bool:
        return (self.stall_s is not None and self._still_since is not None
                and self.clock.now() - self._still_since >= self.stall_s)

    def done(self, until: StopAfter) -> bool:
        return (self.finished or (until.laps is not None and self.car.metrics.laps >= until.laps)
                or (until.ticks is not None and self.ticks >= until.ticks)
                or (until.duration_s is not None and self.clock.now() >= until.duration_s - 1e-9)
                or self.stalled)

    def stop(self, reason: str) -> None:
        """Ends the run after this tick with the chassis stopped (e.g. a stop button); ``reason`` is kept."""
        self.stop_reason = reason
        self.watchdog.stop()
        self.finished = True

    def run(self, until: StopAfter, on_tick: Callable[[LockstepRunner], None] | None = None) -> dict[str, Any]:
        """Ticks until a limit is reached (or the car stalls); the chassis is stopped however it ends.

        Returns:
            the run summary (see :meth:`summary`).
        """
        if until.laps is None and until.ticks is None and until.duration_s is None:
            raise ValueError("give a run limit: laps, ticks or duration")
        started = time.perf_counter()
        try:
            while not self.done(until):
                self.step()
                if on_tick is not None:
                    on_tick(self)
        finally:
            self.session.shutdown()
            self.wall_seconds = time.perf_counter() - started
        return self.summary()

    def summary(self) -> dict[str, Any]:
        m = self.car.metrics
        wall = getattr(self, "wall_seconds", 0.0)
        return {
            "mode": self.mode.name,
            "chassis": self.robot.kind,
            "seed": self.seed,
            "ticks": self.ticks,
            "sim_seconds": round(self.clock.now(), 3),
            "wall_seconds": round(wall, 3),
            "ticks_per_second": round(self.ticks / wall, 1) if wall > 0 else None,
            "laps": m.laps,
            "lap_fraction": round(m.lap_fraction, 3),
            "departures": m.departures,
            "cross_track_rms_m": round(m.cross_track_rms, 4),
            "cross_track_max_m": round(m.cross_track_max, 4),
            "distance_m": round(m.distance_m, 3),
            "watchdog_trips": self.watchdog.trips,
            "stalled": self.stalled,
            "stopped_by": self.stop_reason,
            "beeps": [{"t": round(b.t, 3), "frequency_hz": b.frequency_hz, "duration_s": round(b.duration_s, 3)}
                      for b in self.car.buzzer.beeps_until(self.clock.now())],
            "servo_moves": len(self.car.servos.moves),
        }
