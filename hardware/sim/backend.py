"""The simulator as a backend: a car in a world, its chassis interface and its camera."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap, light_at, light_script
from roverbt.common.geometry import Rect, footprint, overlap
from roverbt.hardware.sim.kinematics import MotionLimits, Vehicle
from roverbt.hardware.sim.metrics import LaneMetrics
from roverbt.hardware.sim.renderer import Renderer, RenderOptions


class SimChassis:
    """Chassis interface of the simulated car: holds the latest command until the world steps."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._command = (0.0, 0.0, 0.0)

    def drive(self, vx: float, vy: float, wz: float) -> None:
        with self._lock:
            self._command = (float(vx), float(vy), float(wz))

    def stop(self) -> None:
        self.drive(0.0, 0.0, 0.0)

    @property
    def command(self) -> tuple[float, float, float]:
        with self._lock:
            return self._command


class SimCar:
    """A car of one chassis type placed in a world, with its camera renderer and ground-truth metrics.

    Args:
        world: the loaded world.
        kind: chassis type.
        camera: camera model.
        seed: seeds the start-pose jitter and the camera noise.
        render_options: image degradations.
        start_jitter: perturb the start pose (up to 3 cm sideways and 3 degrees) from the seed.
        texture_m_per_px: ground texture resolution.
        limits: chassis speed/acceleration limits.
    """

    def __init__(self, world: CourseMap, kind: str, camera: CameraModel, seed: int = 0,
                 render_options: RenderOptions | None = None, start_jitter: bool = True,
                 texture_m_per_px: float = 0.002, limits: MotionLimits | None = None,
                 start: tuple[float, float, float] | None = None, odometry_drift: float = 0.01) -> None:
        self.world = world
        self.rng = np.random.default_rng(seed)
        if start is not None:
            x, y, yaw = start
        else:
            lateral = world.lane_centre_offset(world.start_lane)
            x, y, yaw = world.track.pose_at(world.start_s, lateral)
            if start_jitter:
                dl = float(self.rng.uniform(-0.03, 0.03))
                dyaw = math.radians(float(self.rng.uniform(-3.0, 3.0)))
                x, y, _ = world.track.pose_at(world.start_s, lateral + dl)
                yaw += dyaw
        self.vehicle = Vehicle(kind, x, y, yaw, limits=limits or MotionLimits())
        # Wheel odometry: the true twist with a per-run scale error on each axis, integrated from zero.
        self.odometry_scale = tuple(1.0 + float(self.rng.uniform(-odometry_drift, odometry_drift)) for _ in range(3))
        self.odometry = (0.0, 0.0, 0.0)
        self.obstacles: list[Rect] = []  # walls and parked cars the simulator reports contact with
        self.contacts = 0
        self._in_contact = False
        self.chassis = SimChassis()
        self.renderer = Renderer(world, camera, texture_m_per_px)
        self.render_options = render_options
        self.metrics = LaneMetrics(world, lane=world.start_lane)
        self.metrics.update(self.vehicle)
        self.time = 0.0
        self.light_script: tuple[tuple[float, str], ...] = ()
        self._lock = threading.Lock()

    def light_state(self) -> str:
        if self.light_script:
            return light_at(self.light_script, self.time)
        return self.world.light_state(self.time)

    def script_light(self, script: list[tuple[float, str]]) -> None:
        """Scripts the traffic light for this run: ``[(time_s, state), ...]`` replaces the world's cycle."""
        self.light_script = light_script(script, "script_light")

    def render(self) -> np.ndarray:
        with self._lock:
            pose = self.vehicle.pose
            light = self.light_state()
        return self.renderer.render(pose, light, self.render_options, self.rng)

    def step(self, dt: float, substeps: int = 1) -> None:
        """Moves the car by ``dt`` under the chassis's current command and updates the metrics."""
        cmd = self.chassis.command
        h = dt / max(1, substeps)
        with self._lock:
            for _ in range(max(1, substeps)):
                self.vehicle.step(cmd, h)
                self._integrate_odometry(h)
            self.metrics.update(self.vehicle)
            self._check_contact()
            self.time += dt

    def _integrate_odometry(self, dt: float) -> None:
        v = self.vehicle
        sx, sy, sw = self.odometry_scale
        x, y, yaw = self.odometry
        vx, vy, wz = v.vx * sx, v.vy * sy, v.wz * sw
        mid = yaw + 0.5 * wz * dt
        self.odometry = (x + (vx * math.cos(mid) - vy * math.sin(mid)) * dt,
                         y + (vx * math.sin(mid) + vy * math.cos(mid)) * dt, yaw + wz * dt)

    def _check_contact(self) -> None:
        """Counts each new contact of the car's body with an obstacle (exact rectangle test)."""
        if not self.obstacles:
            return
        g = self.vehicle.geom
        body = footprint(self.vehicle.pose, g.length_m, g.width_m)
        touching = any(overlap(body, o) for o in self.obstacles)
        if touching and not self._in_contact:
            self.contacts += 1
        self._in_contact = touching

    def truth(self) -> dict[str, float]:
        v = self.vehicle
        return {"x": round(v.x, 4), "y": round(v.y, 4), "yaw": round(v.yaw, 4),
                "cross_track_m": round(self.metrics.cross_track, 4), "speed_m_s": round(v.speed, 4)}


class SimCamera:
    """Camera interface over a :class:`SimCar`: renders the car's current view at ``fps`` frames per second."""

    def __init__(self, car: SimCar, now: Callable[[], float], fps: float = 30.0) -> None:
        self.car = car
        self._now = now
        self.period = 1.0 / fps
        self._next = time.monotonic()

    def read(self) -> tuple[np.ndarray | None, float]:
        delay = self._next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        self._next = max(self._next + self.period, time.monotonic() - self.period)
        stamp = self._now()
        return self.car.render(), stamp

    def close(self) -> None:
        pass


class SimStepper(threading.Thread):
    """Steps a :class:`SimCar` in wall-clock time (for real-time runs against the simulator)."""

    def __init__(self, car: SimCar, stop_event: threading.Event, period_s: float = 0.01) -> None:
        super().__init__(name="sim-world", daemon=True)
        self.car = car
        self.stop_event = stop_event
        self.period_s = period_s

    def run(self) -> None:
        last = time.monotonic()
        while not self.stop_event.wait(self.period_s):
            now = time.monotonic()
            self.car.step(now - last)
            last = now
