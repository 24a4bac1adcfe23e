"""Person following on the pose: register the person's size, then keep a set distance from them, facing them; stop
when they are lost or too close.

:class:`RegisterPerson` holds the car still while the person stands in front of it, feet in view, and measures
their torso (:class:`roverbt.perception.body.distance.PersonDistance`: from where the feet meet the floor); then
:class:`FollowPerson` ranges by the torso in each new pose frame, with the camera raised so that the head stays
in view up close. ``ours`` (see :class:`~roverbt.actions.body.config.PersonFollowingConfig`) filters the distance
(an alpha-beta filter, which also estimates how fast it changes), drives at the person's own speed plus a share of
the distance error, limited in speed and acceleration, and turns towards the bearing; ``vendor`` is the vendor's
law on the same distance. On a frame without a person, or none with one for ``lost_s``, the car stops; nearer than
``safety_m`` it never drives towards the person.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import PersonFollowingConfig
from roverbt.actions.body.pose_frames import NewFrames
from roverbt.common import keys
from roverbt.common.camera_model import CameraModel
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot
from roverbt.perception.body.distance import PersonDistance, bearing_rad
from roverbt.perception.body.landmarks import LEFT_SHOULDER, NOSE, RIGHT_SHOULDER
from roverbt.perception.human.results import PoseLandmarks

ALPHA, BETA = 0.35, 0.08  # the distance filter's gains (per frame)
JUMP_M = 0.4  # a measurement this far from the prediction is an outlier: it moves the filter a quarter as much
FEED_FORWARD = 0.8
ACKERMANN_CREEP_BEARING_RAD = 0.15  # an Ackermann car creeps to turn towards a person further off its axis than this
ACKERMANN_CREEP_M_S = 0.1
NEAR_TOP_PX = 8.0  # shoulders this close to the frame's top: the person is nearer than the camera can range
NEAR_BACK_OFF_M_S = 0.1
MAX_PERSON_M_S = 1.5  # a walking person's speed at most (bounds the feed-forward)
VENDOR_CENTRE_PX = 30.0  # the vendor turns only when the body is more than this off the image's centre
VENDOR_WZ_PER_PX = 0.002
VENDOR_MAX_WZ = 0.8
VENDOR_CLAMP_M = (0.6, 6.0)


@dataclass(frozen=True)
class FollowState:
    """Person following's state.

    Attributes:
        status: ``registering`` (measuring the person, the car still), ``waiting`` (registered, no person seen
            since), ``following``, ``too close`` or ``lost``.
        distance_m: the filtered horizontal distance from the camera to the person (None: not known).
        closing_m_s: how fast that distance shrinks (the filter's estimate), m/s.
        bearing_rad: the person's bearing, positive to the left (None: not known).
        command: the (vx, vy, wz) sent this tick.
    """

    status: str = "waiting"
    distance_m: float | None = None
    closing_m_s: float = 0.0
    bearing_rad: float | None = None
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def summary(self) -> dict[str, object]:
        return {"status": self.status, "distance_m": None if self.distance_m is None else round(self.distance_m, 3),
                "bearing_deg": None if self.bearing_rad is None else round(math.degrees(self.bearing_rad), 1),
                "command": [round(c, 3) for c in self.command]}


class DistanceFilter:
    """An alpha-beta filter on the person's distance: the distance and its rate of change."""

    def __init__(self) -> None:
        self.distance: float | None = None
        self.rate = 0.0
        self._t = 0.0

    def update(self, measured: float, t: float) -> None:
        if self.distance is None:
            self.distance, self.rate, self._t = measured, 0.0, t
            return
        dt = max(1e-3, t - self._t)
        predicted = self.distance + self.rate * dt
        residual = measured - predicted
        weight = 0.25 if abs(residual) > JUMP_M else 1.0
        self.distance = predicted + weight * ALPHA * residual
        self.rate += weight * BETA * residual / dt
        self._t = t

    def reset(self) -> None:
        self.distance, self.rate = None, 0.0


REGISTER_HINT = "stand still about 2 m in front of the car, feet and face in view"
REGISTER_BACK_OFF_S = 8.0  # registering, the car backs away from a person too near to be seen whole this long at most


class RegisterPerson(py_trees.behaviour.Behaviour):
    """Holds the car still and measures the person's torso from the feet (:meth:`PersonDistance.register`) in each
    new pose frame; SUCCESS once ``ranger.registered``, RUNNING before (writing ``/body/follow`` with the status
    ``registering``); one beep (when the robot has a buzzer) says the person is registered. The car stands still,
    except that with ``back_off`` set it backs away slowly (``NEAR_BACK_OFF_M_S``, for REGISTER_BACK_OFF_S at most
    in all) from a person whose torso it sees while their head or feet are out of view (too near to be seen whole);
    it stops as soon as a frame shows them whole, or none shows them for ``lost_s``.

    Args:
        robot: the robot.
        clock: the run's clock.
        config: the mode's settings (the beep).
        camera: the camera model at the registration's tilt.
        ranger: the ranger to register (shared with :class:`FollowPerson`).
    """

    def __init__(self, robot: Robot, clock: Clock, config: PersonFollowingConfig, camera: CameraModel,
                 ranger: PersonDistance, name: str = "Register the person") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config, self.camera, self.ranger = robot, clock, config, camera, ranger
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.POSE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.FOLLOW.path, access=Access.WRITE)
        self.frames = NewFrames(self.bb, keys.POSE, clock)
        self.why = "nobody in view"  # why the last frame was not measured
        self._too_near_at: float | None = None  # the last frame's stamp when it showed a person too near
        self._backed_s = 0.0
        self._t: float | None = None

    def update(self) -> Status:
        now = self.clock.now()
        dt, self._t = (0.0 if self._t is None else now - self._t), now
        obs = self.frames.next()
        if obs is not None:
            self.why = "nobody in view" if obs.value is None else (self.ranger.register(obs.value, self.camera)
                                                                  or "measured")
            # The torso in view (the ranger checks it first) but the head or the feet not: too near to see whole.
            near = self.why in ("head out of view", "feet out of view")
            self._too_near_at = obs.stamp if near else None
        done = self.ranger.registered
        backing = (not done and self.config.back_off and self._too_near_at is not None
                   and now - self._too_near_at <= self.config.lost_s and self._backed_s < REGISTER_BACK_OFF_S)
        if backing:
            self._backed_s += dt
            self.robot.drive(self, -NEAR_BACK_OFF_M_S, 0.0, 0.0)
        else:
            self.robot.stop(self)
        if done and self.robot.buzzer is not None:
            self.robot.sound(self, self.config.registered_hz, self.config.registered_s)
        state = FollowState("waiting" if done else "registering")
        self.bb.set(body_keys.FOLLOW.path, Stamped(state, self.clock.now()), overwrite=True)
        n, need = len(self.ranger.samples), self.ranger.register_frames
        self.feedback_message = (f"registered: torso {self.ranger.torso_m:.3f} m" if done
                                 else f"registering ({n}/{need}, {self.why}): {REGISTER_HINT}")
        return Status.SUCCESS if done else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)


class FollowPerson(py_trees.behaviour.Behaviour):
    """Follows the person in ``/perception/pose``; RUNNING always, writes ``/body/follow`` every tick. It stops the
    car on a frame without a person, or when no frame has shown one for ``lost_s``; preempted, it stops the car.

    Args:
        robot: the robot.
        clock: the run's clock.
        config: the mode's settings.
        camera: the camera model at the mode's camera tilt.
        ranger: the person's registered ranger (see :class:`RegisterPerson`).
    """

    def __init__(self, robot: Robot, clock: Clock, config: PersonFollowingConfig, camera: CameraModel,
                 ranger: PersonDistance, name: str = "Follow the person") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config, self.camera = robot, clock, config, camera
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.POSE.path, access=Access.READ)
        self.bb.register_key(key=keys.ODOMETRY.path, access=Access.READ)
        self.bb.register_key(key=body_keys.FOLLOW.path, access=Access.WRITE)
        self.frames = NewFrames(self.bb, keys.POSE, clock)
        self.ranger = ranger
        self.filter = DistanceFilter()
        self.state = FollowState()
        self._seen_at: float | None = None
        self._nobody = False  # the newest frame showed nobody
        self._bearing: float | None = None
        self._centre_offset_px = 0.0
        self._v = 0.0
        self._t: float | None = None
        self._near_at: float | None = None  # when the person's head was last out of the frame's top
        self._very_near_at: float | None = None  # ... and their shoulders at its edge
        self._odometry: Stamped | None = None
        self.car_speed = 0.0  # the car's forward speed from odometry (0 without odometry)

    def update(self) -> Status:
        now = self.clock.now()
        dt = 0.0 if self._t is None else now - self._t
        self._t = now
        self._measure_speed()
        obs = self.frames.next()
        if obs is not None:
            # A frame in which the pose model found nobody is its decision that the person has gone: stop at once
            # (lost_s covers frames that stop coming).
            self._nobody = obs.value is None
            if obs.value is not None:
                self._observe(obs.value, obs.stamp)
        c = self.config
        gone = self._nobody or self._seen_at is None or now - self._seen_at > c.lost_s
        if gone or self.filter.distance is None:
            status = "waiting" if self._seen_at is None else "lost"
            self._v = 0.0
            self.filter.reset()
            self.robot.stop(self)
            self._publish(status, (0.0, 0.0, 0.0), obs)
            return Status.RUNNING
        d = self.filter.distance
        vx, wz = self._vendor(d) if c.rule == "vendor" else self._ours(d, dt)
        near = self._near_at is not None and now - self._near_at <= c.lost_s
        very_near = self._very_near_at is not None and now - self._very_near_at <= c.lost_s
        if c.rule == "ours" and (near or very_near):
            vx = min(vx, 0.0)  # the head has left the frame: never nearer
            if very_near:  # the shoulders too: back off at least as fast as the person comes on
                closing = self.filter.rate + self.car_speed
                vx = max(-c.max_speed_m_s, min(-NEAR_BACK_OFF_M_S, closing - NEAR_BACK_OFF_M_S)) if c.back_off else 0.0
        too_close = d < c.safety_m or very_near
        if too_close:
            vx = min(vx, 0.0) if c.back_off or c.rule == "vendor" else 0.0
        self._v = vx
        command = (vx, 0.0, wz)
        self.robot.drive(self, *command)
        self._publish("too close" if too_close else "following", command, obs)
        return Status.RUNNING

    def _measure_speed(self) -> None:
        odometry = keys.read(self.bb, keys.ODOMETRY)
        last, self._odometry = self._odometry, odometry
        if odometry is None or last is None or odometry.stamp <= last.stamp:
            return
        (x0, y0, yaw), (x1, y1, _) = last.value, odometry.value
        forward = ((x1 - x0) * math.cos(yaw) + (y1 - y0) * math.sin(yaw)) / (odometry.stamp - last.stamp)
        self.car_speed += 0.5 * (forward - self.car_speed)

    def _observe(self, pose: PoseLandmarks, stamp: float) -> None:
        # A person whose head has left the frame's top stands nearer than the camera can range them well (the pose
        # model soon loses them, and its landmarks beyond the frame are guesses): too close, whatever the distance
        # estimate says.
        top = pose.points_px[[NOSE, LEFT_SHOULDER, RIGHT_SHOULDER], 1] * (self.camera.height / pose.image_size[1])
        if top[0] < 0.0:
            self._near_at = stamp
        if top[1:].min() < NEAR_TOP_PX:
            self._very_near_at = stamp
        forward = self.ranger.update(pose, self.camera)
        self._bearing = bearing_rad(pose, self.camera)
        self._centre_offset_px = self.camera.cx - float(pose.points_px[[11, 12, 23, 24], 0].mean())
        if forward is None or not math.isfinite(forward):
            return
        distance = (forward - self.camera.mount_x_m) / max(0.2, math.cos(self._bearing))
        if self.config.rule == "vendor":
            distance = min(VENDOR_CLAMP_M[1], max(VENDOR_CLAMP_M[0], distance))
        self.filter.update(distance, stamp)
        self._seen_at = stamp

    def _ours(self, d: float, dt: float) -> tuple[float, float]:
        c = self.config
        # The person's own speed away from the car: the distance's rate plus the car's own measured speed (never the
        # command: a distance that stops changing would then hold the car at any speed).
        # Taken at FEED_FORWARD of its value: a distance estimate that stops following the truth then lets the speed
        # decay instead of holding it.
        person = FEED_FORWARD * max(-MAX_PERSON_M_S, min(MAX_PERSON_M_S, self.filter.rate + self.car_speed))
        target = person + c.kp_distance * (d - c.set_point_m)
        target = max(-c.max_speed_m_s, min(c.max_speed_m_s, target))
        step = c.max_accel_m_s2 * dt
        vx = self._v + max(-step, min(step, target - self._v))
        bearing = self._bearing or 0.0
        wz = max(-c.max_turn_rad_s, min(c.max_turn_rad_s, c.kp_bearing * bearing))
        # A car that steers turns only while it rolls: with the person off to a side, creep (forwards, or back when
        # nearer than the set-point) so that it can face them. wz is the turn rate asked of the chassis, forwards or
        # backwards alike: the base steers for it (the wheel the other way when backing up).
        creep = abs(bearing) > ACKERMANN_CREEP_BEARING_RAD and abs(vx) < ACKERMANN_CREEP_M_S
        if self.robot.kind == "ackermann" and creep:
            vx = ACKERMANN_CREEP_M_S if d >= c.set_point_m else -ACKERMANN_CREEP_M_S
        return vx, wz

    def _vendor(self, d: float) -> tuple[float, float]:
        c = self.config
        error = d - c.set_point_m
        vx = 0.0 if abs(error) < c.vendor_dead_band_m else max(-c.vendor_max_m_s, min(c.vendor_max_m_s,
                                                                                       0.1 * error * 100.0))
        off = self._centre_offset_px
        wz = 0.0 if abs(off) <= VENDOR_CENTRE_PX else max(-VENDOR_MAX_WZ, min(VENDOR_MAX_WZ, VENDOR_WZ_PER_PX * off))
        return vx, wz

    def _publish(self, status: str, command: tuple[float, float, float], obs: Stamped | None) -> None:
        self.state = FollowState(status, self.filter.distance, -self.filter.rate, self._bearing, command)
        self.bb.set(body_keys.FOLLOW.path, Stamped(self.state, self.clock.now()), overwrite=True)
        d = self.state.distance_m
        self.feedback_message = f"{status}" + ("" if d is None else f" at {d:.2f} m")

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)
