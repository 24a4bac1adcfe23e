"""The simulator as a backend: a car in a world, its chassis interface, its camera and its other devices."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseError, CourseMap, light_at, light_script
from roverbt.common.geometry import Rect, footprint, overlap
from roverbt.hardware.backends import BackendError, BackendRequest, BackendSpec, OpenBackend
from roverbt.hardware.sim.devices import (
    CAMERA_TILT_SERVO,
    SimBattery,
    SimBuzzer,
    SimImu,
    SimOdometry,
    SimServos,
    camera_pitch_deg,
)
from roverbt.hardware.sim.kinematics import MotionLimits, Vehicle
from roverbt.hardware.sim.metrics import LaneMetrics
from roverbt.hardware.sim.people import PeopleScriptError, ScriptedPerson
from roverbt.hardware.sim.person import PosedPerson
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
        start: the start pose (x, y, yaw); None: the world's start (jittered if ``start_jitter``).
        odometry_drift: wheel odometry's scale error on each axis, drawn per run within +-this fraction.

    Besides ``chassis`` the car offers the devices ``odometry_device``, ``buzzer``, ``servos``, ``battery`` and
    ``imu`` (see :mod:`roverbt.hardware.sim.devices`), all on the car's sim time ``time``; ``devices()`` names
    them. Bus servo 4 tilts the camera: ``camera`` is the camera model at the servo's current tilt, and frames
    are rendered with it (renderers per 0.1 degree of tilt share one painted ground).

    ``people`` are scripted people (:class:`~roverbt.hardware.sim.people.ScriptedPerson`: the world's own, listed
    under ``people:`` in its course file, and any added with :meth:`add_person`) walking and posing on the car's
    sim time; frames draw them among the upright props.

    Raises:
        CourseError: a person of the world's that cannot be used (the message names the course file).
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
        self._base_camera = camera
        # Renderers by the camera tilt in 0.1 degree steps from the configured pitch; all share one ground.
        self._renderers: dict[int, Renderer] = {0: Renderer(world, camera, texture_m_per_px)}
        self.distance_m = 0.0  # distance the chassis centre has travelled
        self.render_options = render_options
        self.metrics = LaneMetrics(world, lane=world.start_lane)
        self.metrics.update(self.vehicle)
        self.time = 0.0
        self.light_script: tuple[tuple[float, str], ...] = ()
        self.people: list[ScriptedPerson] = []
        self._lock = threading.Lock()
        self.odometry_device = SimOdometry(lambda: self.odometry)
        self.buzzer = SimBuzzer(lambda: self.time)
        self.servos = SimServos(lambda: self.time)
        self.battery = SimBattery(lambda: self.time, lambda: self.distance_m, lambda: self.vehicle.speed)
        self.imu = SimImu()
        where = f"world file {world.source}" if world.source else f"world {world.name!r}"
        for i, data in enumerate(world.people):
            who = f"{where}: person {i}"
            try:
                self.people.append(ScriptedPerson.from_dict(data, who))
            except PeopleScriptError as exc:
                message = str(exc)
                raise CourseError(message if message.startswith(who) else f"{who}: {message}") from None

    @classmethod
    def from_config(cls, config: Any, kind: str, seed: int = 0, world: CourseMap | None = None,
                    start: tuple[float, float, float] | None = None) -> SimCar:
        """The car as a run's configuration sets it up: the ``sim`` section's camera degradations, texture and
        odometry drift, the ``camera`` model, and the ``course`` section's map unless ``world`` is given.

        Args:
            config: the whole configuration (a :class:`roverbt.config.Config`).
        """
        from roverbt.common.course import load_course

        sim = config.sim
        render = RenderOptions(noise_std=sim.noise_std, blur_sigma=sim.blur_sigma, brightness=sim.brightness)
        return cls(world or load_course(config.course.map), kind, config.camera, seed, render,
                   texture_m_per_px=sim.texture_m_per_px, start=start, odometry_drift=sim.odometry_drift)

    def devices(self) -> dict[str, object]:
        """The devices this backend offers by their protocol names (the camera is :class:`SimCamera` over the car
        in real-time runs, or :meth:`render` in lockstep)."""
        return {"chassis": self.chassis, "odometry": self.odometry_device, "buzzer": self.buzzer,
                "servos": self.servos, "battery": self.battery, "imu": self.imu}

    def _tilt_step(self) -> int:
        """The camera's pitch now, in 0.1 degree steps from the configured pitch."""
        base = self._base_camera.pitch_deg
        position = self.servos.position_at(CAMERA_TILT_SERVO, self.time)
        pitch = base if position is None else camera_pitch_deg(position, base)
        return round((pitch - base) * 10)

    def _renderer_for(self, step: int) -> Renderer:
        renderer = self._renderers.get(step)
        if renderer is None:
            first = self._renderers[0]
            camera = replace(self._base_camera, pitch_deg=self._base_camera.pitch_deg + step / 10)
            renderer = self._renderers.setdefault(step, Renderer(self.world, camera, ground=first.ground))
        return renderer

    @property
    def renderer(self) -> Renderer:
        """The renderer of the camera at its current tilt."""
        return self._renderer_for(self._tilt_step())

    @property
    def camera(self) -> CameraModel:
        """The camera model at the current tilt (the configured one while servo 4 holds the driving posture)."""
        return self.renderer.camera

    def light_state(self) -> str:
        if self.light_script:
            return light_at(self.light_script, self.time)
        return self.world.light_state(self.time)

    def script_light(self, script: list[tuple[float, str]]) -> None:
        """Scripts the traffic light for this run: ``[(time_s, state), ...]`` replaces the world's cycle."""
        self.light_script = light_script(script, "script_light")

    def add_person(self, person: ScriptedPerson | Mapping[str, Any]) -> ScriptedPerson:
        """Adds a scripted person (or one from script data, see :mod:`roverbt.hardware.sim.people`)."""
        if not isinstance(person, ScriptedPerson):
            person = ScriptedPerson.from_dict(person)
        with self._lock:
            self.people.append(person)
        return person

    def people_at(self, t: float | None = None) -> list[PosedPerson]:
        """The people posed and placed at sim time ``t`` (default: now): ground truth for tests."""
        t = self.time if t is None else t
        return [p.at(t) for p in self.people]

    def render(self) -> np.ndarray:
        with self._lock:
            pose = self.vehicle.pose
            light = self.light_state()
            step = self._tilt_step()
            people = self.people_at(self.time) if self.people else ()
        return self._renderer_for(step).render(pose, light, self.render_options, self.rng, people)

    def step(self, dt: float, substeps: int = 1) -> None:
        """Moves the car by ``dt`` under the chassis's current command and updates the metrics."""
        cmd = self.chassis.command
        h = dt / max(1, substeps)
        with self._lock:
            v = self.vehicle
            before = (v.vx, v.vy, v.wz)
            for _ in range(max(1, substeps)):
                v.step(cmd, h)
                self._integrate_odometry(h)
                self.distance_m += v.speed * h
            self.imu.update(before, (v.vx, v.vy, v.wz), dt)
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


def open_sim(request: BackendRequest) -> OpenBackend:
    """The simulated car in wall-clock time: its camera renders at 30 fps, a thread steps the world."""
    config = request.config
    if request.camera is not None:
        raise BackendError("the simulator renders its own camera: drop --camera, or use --backend none")
    car = SimCar.from_config(config, request.chassis, request.seed)
    stepper = SimStepper(car, threading.Event())

    def summary() -> dict[str, Any]:
        m = car.metrics
        out = {"laps": m.laps, "departures": m.departures, "cross_track_rms_m": round(m.cross_track_rms, 4),
               "cross_track_max_m": round(m.cross_track_max, 4), "distance_m": round(m.distance_m, 3)}
        if car.world.branches:
            out["branches_taken"] = sorted(m.branches_taken)
        return out

    return OpenBackend(car.devices(), SimCamera(car, request.now), (stepper,), stepper.stop_event.set, summary)


BACKEND = BackendSpec("sim", "the built-in simulator (default): a rendered camera, kinematics, device records",
                      open_sim)
