"""Parking behaviours: locate the slot from the park sign, drive to the manoeuvre start, plan, track, align.

Positions are in the odometry frame (where the run started): the park sign's sightings are placed
there by the odometry pose at each sighting, so the slot's target pose comes from perception and
odometry only; ground truth is never read.
"""

from __future__ import annotations

import concurrent.futures
import math

import numpy as np
import py_trees
from py_trees.common import Access, Status

from roverbt.actions.trajectory_tracking import track, tracking_error
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.geometry import Pose, compose, relative, wrap
from roverbt.common.stamped import Stamped
from roverbt.config import ParkingConfig
from roverbt.hardware.robot import Robot
from roverbt.planning.parking_planner import ParkingPlanner, PlanningError, PlanResult
from roverbt.planning.parking_scenes import ParkingScene

MAX_ODOMETRY_LAG_S = 0.05  # a sighting is placed by an odometry pose at most this far from its frame's time


class LocateParkSign(py_trees.behaviour.Behaviour):
    """Averages the park sign's sightings into its foot position in the odom frame; SUCCESS once it has enough.

    Writes ``/parking/sign``. RUNNING while sightings accumulate (it does not move the car).
    """

    def __init__(self, config: ParkingConfig, name: str = "Locate park sign") -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PARK_SIGN, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=keys.PARKING_SIGN.path, access=Access.WRITE)
        self._points: list[tuple[float, float]] = []
        self._last_stamp: float | None = None
        self._odometry: list[tuple[float, Pose]] = []

    def initialise(self) -> None:
        self._points = []
        self._last_stamp = None
        self._odometry: list[tuple[float, Pose]] = []

    def update(self) -> Status:
        sighting, odom = keys.read(self.bb, keys.PARK_SIGN), keys.read(self.bb, keys.ODOMETRY)
        if odom is not None and (not self._odometry or odom.stamp > self._odometry[-1][0]):
            self._odometry = [*self._odometry[-60:], (odom.stamp, odom.value)]
        if sighting is not None and sighting.value is not None and sighting.stamp != self._last_stamp \
                and self._odometry:
            # Place the sighting by the odometry pose nearest to the frame's time (the same tick in lockstep).
            stamp, pose = min(self._odometry, key=lambda item: abs(item[0] - sighting.stamp))
            if abs(stamp - sighting.stamp) <= MAX_ODOMETRY_LAG_S:
                self._last_stamp = sighting.stamp
                x, y, _ = compose(pose, (sighting.value.x_m, sighting.value.y_m, 0.0))
                self._points.append((x, y))
        n = len(self._points)
        self.feedback_message = f"{n}/{self.config.sightings} sightings"
        if n < self.config.sightings:
            return Status.RUNNING
        pts = np.array(self._points)
        # The median keeps one bad sighting (a half-hidden sign) from moving the estimate.
        foot = (float(np.median(pts[:, 0])), float(np.median(pts[:, 1])))
        self.bb.set(keys.PARKING_SIGN.path, Stamped(foot, odom.stamp), overwrite=True)
        return Status.SUCCESS


class ReachManoeuvreStart(py_trees.behaviour.Behaviour):
    """RUNNING until the car is the approach distance before the slot along the road, then writes ``/parking/slot``.

    The road's direction at the slot is the car's odometry heading plus the lane's heading, averaged
    over the last lane observations (the car is on the straight beside the slot by then).
    """

    def __init__(self, config: ParkingConfig, slot_kind: str, approach_m: float | None = None,
                 name: str = "Reach manoeuvre start") -> None:
        super().__init__(name)
        self.config = config
        self.offset = config.parallel_from_sign if slot_kind == "parallel" else config.perpendicular_from_sign
        default = config.parallel_approach_m if slot_kind == "parallel" else config.perpendicular_approach_m
        self.approach = default if approach_m is None else approach_m
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=keys.PARKING_SLOT.path, access=Access.WRITE)
        self._headings: list[float] = []

    def initialise(self) -> None:
        self._headings = []

    def update(self) -> Status:
        foot, odom, lane = (keys.read(self.bb, k) for k in (keys.PARKING_SIGN, keys.ODOMETRY, keys.LANE))
        if foot is None or odom is None:
            self.feedback_message = "no sign position or odometry"
            return Status.FAILURE
        if lane is not None and lane.value.found:
            self._headings.append(odom.value[2] + lane.value.heading_rad)
            self._headings = self._headings[-self.config.road_direction_ticks:]
        if not self._headings:
            return Status.RUNNING
        road = math.atan2(np.mean(np.sin(self._headings)), np.mean(np.cos(self._headings)))
        along = math.cos(road) * (odom.value[0] - foot.value[0]) + math.sin(road) * (odom.value[1] - foot.value[1])
        to_go = self.offset[0] - self.approach - along
        self.feedback_message = f"{to_go:+.2f} m to the manoeuvre start"
        if to_go > 0 or len(self._headings) < self.config.road_direction_ticks:
            return Status.RUNNING
        slot = compose((foot.value[0], foot.value[1], road), (self.offset[0], self.offset[1], 0.0))
        self.bb.set(keys.PARKING_SLOT.path, Stamped(slot, odom.stamp), overwrite=True)
        return Status.SUCCESS


class SettleStopped(py_trees.behaviour.Behaviour):
    """Holds the chassis stopped for ``duration_s`` (the car comes to rest before a manoeuvre is planned)."""

    def __init__(self, robot: Robot, clock: Clock, duration_s: float = 0.5, name: str = "Stop and settle") -> None:
        super().__init__(name)
        self.robot, self.clock, self.duration_s = robot, clock, duration_s
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.clock.now() + self.duration_s

    def update(self) -> Status:
        self.robot.stop(self)
        return Status.SUCCESS if self.clock.now() >= self._until else Status.RUNNING


class ExecuteParking(py_trees.behaviour.Behaviour):
    """Plans the manoeuvre into the slot without blocking the tick, tracks it on odometry, re-plans, aligns, stops.

    SUCCESS when the car rests on the slot's target pose within the tolerances (by odometry); FAILURE,
    with the chassis stopped, when planning fails or the re-plans run out. Writes ``/parking/result``.

    Args:
        robot: the robot.
        clock: the run's clock.
        config: parking settings.
        planner: the planner for this chassis and slot type (built once, shared across runs).
        scene: the slot's scene (obstacles and goal in the slot frame).
        wait: planning runs in a worker thread; ``wait`` makes each tick wait for it up to its cap (the
            lockstep simulator uses it so a run's result does not depend on the host's speed).
    """

    def __init__(self, robot: Robot, clock: Clock, config: ParkingConfig, planner: ParkingPlanner,
                 scene: ParkingScene, wait: bool = False, name: str = "Execute parking") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config = robot, clock, config
        self.planner, self.scene, self.wait = planner, scene, wait
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PARKING_SLOT, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=keys.PARKING_RESULT.path, access=Access.WRITE)
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="parking-planner")
        self._future: concurrent.futures.Future | None = None
        self.plans: list[PlanResult] = []
        self.executed: list[Pose] = []
        self._t0 = 0.0
        self._replans = 0

    def _slot_pose(self, odom: Pose) -> Pose:
        slot = self.bb.get(keys.PARKING_SLOT.path).value
        return relative(slot, odom)

    def _request_plan(self, start: Pose, warm: bool) -> None:
        scene, chassis = self.scene, self.robot.kind
        self._future = self._pool.submit(self.planner.plan, start, scene.goal, list(scene.obstacles), warm,
                                         scene.via_for(chassis, start, self.planner.n),
                                         scene.fallback_via_for(chassis))
        if self.wait:
            concurrent.futures.wait([self._future])

    def initialise(self) -> None:
        self.plans, self.executed, self._replans = [], [], 0
        self._trajectory = None
        odom = keys.read(self.bb, keys.ODOMETRY)
        if odom is None or not self.bb.exists(keys.PARKING_SLOT.path):
            self._future = None
            return
        self._request_plan(self._slot_pose(odom.value), warm=False)

    def _finish(self, result: str, status: Status) -> Status:
        self.robot.stop(self)
        self.bb.set(keys.PARKING_RESULT.path, Stamped(result, self.clock.now()), overwrite=True)
        self.feedback_message = result
        return status

    def update(self) -> Status:
        odom = keys.read(self.bb, keys.ODOMETRY)
        if odom is None or not self.bb.exists(keys.PARKING_SLOT.path):
            return self._finish("failed: no slot or odometry", Status.FAILURE)
        pose = self._slot_pose(odom.value)
        if self._future is not None:
            if not self._future.done():
                self.robot.stop(self)  # hold still while planning
                self.feedback_message = "planning"
                return Status.RUNNING
            future, self._future = self._future, None
            try:
                result = future.result()
            except PlanningError as exc:
                return self._finish(f"failed: {exc.reason}: {exc}", Status.FAILURE)
            self.plans.append(result)
            self._trajectory = result.trajectory
            self._t0 = self.clock.now()
        traj = self._trajectory
        t = self.clock.now() - self._t0
        self.executed.append(pose)
        ex, ey, eth = tracking_error(traj, t, pose)
        cfg = self.config
        if t < traj.duration and (math.hypot(ex, ey) > cfg.replan_error_m
                                  or abs(math.degrees(eth)) > cfg.replan_heading_deg):
            if self._replans >= cfg.max_replans:
                return self._finish("failed: tracking error stayed too large", Status.FAILURE)
            self._replans += 1
            self._request_plan(pose, warm=True)
            self.robot.stop(self)
            self.feedback_message = f"re-planning ({self._replans})"
            return Status.RUNNING
        goal = relative(self.scene.goal, pose)
        settled = math.hypot(goal[0], goal[1]) <= cfg.position_tolerance_m and \
            abs(math.degrees(wrap(goal[2]))) <= cfg.heading_tolerance_deg
        if t >= traj.duration and (settled or t >= traj.duration + cfg.settle_s):
            return self._finish("parked", Status.SUCCESS)
        vx, vy, wz = track(traj, t, pose)
        self.robot.drive(self, vx, vy, wz)
        self.feedback_message = f"tracking {t:.1f}/{traj.duration:.1f} s"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self._future = None  # a plan still being computed is dropped
            self.robot.stop(self)

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


class TimedManoeuvre(py_trees.behaviour.Behaviour):
    """Open-loop steps ``(seconds, (vx, vy, wz))`` in order, then stop: the vendor's way of parking."""

    def __init__(self, robot: Robot, clock: Clock, steps: list[tuple[float, tuple[float, float, float]]],
                 name: str = "Timed manoeuvre") -> None:
        super().__init__(name)
        self.robot, self.clock, self.steps = robot, clock, steps
        self._t0 = 0.0

    def initialise(self) -> None:
        self._t0 = self.clock.now()

    def update(self) -> Status:
        t = self.clock.now() - self._t0
        for duration, command in self.steps:
            if t < duration:
                self.robot.drive(self, *command)
                return Status.RUNNING
            t -= duration
        self.robot.stop(self)
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)


def vendor_parking_steps(chassis: str) -> list[tuple[float, tuple[float, float, float]]]:
    """The vendor course's timed parking script for each chassis (reference/hiwonder-board.md)."""
    if chassis == "mecanum":
        return [(0.38 / 0.2, (0.0, -0.2, 0.0))]
    if chassis == "ackermann":
        w = 0.15 * math.tan(-0.6) / 0.213
        return [(3.0, (0.15, 0.0, w)), (2.0, (0.15, 0.0, -w)), (1.5, (-0.15, 0.0, -0.15 * math.tan(-0.6) / 0.213))]
    return [(1.5, (0.0, 0.0, -1.0)), (0.65 / 0.2, (0.2, 0.0, 0.0)), (1.5, (0.0, 0.0, 1.0))]


class RecordParkingResult(py_trees.behaviour.Behaviour):
    """Writes ``/parking/result`` (for manoeuvres that do not report one themselves) and succeeds."""

    def __init__(self, clock: Clock, result: str, name: str = "Record result") -> None:
        super().__init__(name)
        self.clock = clock
        self.result = result
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.PARKING_RESULT.path, access=Access.WRITE)

    def update(self) -> Status:
        self.bb.set(keys.PARKING_RESULT.path, Stamped(self.result, self.clock.now()), overwrite=True)
        return Status.SUCCESS


def script_displacement(chassis: str, steps: list[tuple[float, tuple[float, float, float]]]) -> Pose:
    """Where a timed script takes an ideal car of ``chassis`` from (0, 0, 0): (x forward, y left, yaw)."""
    from roverbt.hardware.sim.kinematics import Vehicle

    car, dt = Vehicle(chassis), 0.01
    for duration, command in steps:
        for _ in range(int(round(duration / dt))):
            car.step(command, dt)
    for _ in range(100):
        car.step((0.0, 0.0, 0.0), dt)
    return car.pose
