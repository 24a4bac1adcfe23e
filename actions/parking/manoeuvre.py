"""The planned manoeuvre, as small behaviours: request a plan without blocking, track it on odometry, re-plan
when the car leaves it, align at the goal.

Poses are chassis-centre poses in the slot's frame (see :mod:`roverbt.planning.parking_scenes`), from the
odometry pose and the slot's target pose in the odom frame (``/parking/slot``).
"""

from __future__ import annotations

import math

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.parking import keys as parking_keys
from roverbt.actions.parking.config import ParkingConfig
from roverbt.actions.trajectory_tracking import track, tracking_error
from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.geometry import Pose, relative, wrap
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot
from roverbt.planning.parking_planner import PlanningError, PlanResult, Trajectory
from roverbt.planning.parking_scenes import ParkingScene
from roverbt.planning.plan_service import PlanRequest, PlanService, PlanTicket


def _pose_in_slot(bb: py_trees.blackboard.Client) -> tuple[Pose, float] | None:
    """The car's pose in the slot frame and the odometry's stamp, or None without a slot or odometry."""
    odom, slot = keys.read(bb, keys.ODOMETRY), keys.read(bb, parking_keys.PARKING_SLOT)
    if odom is None or slot is None:
        return None
    return relative(slot.value, odom.value), odom.stamp


def write_result(bb: py_trees.blackboard.Client, clock: Clock, result: str) -> None:
    bb.set(parking_keys.PARKING_RESULT.path, Stamped(result, clock.now()), overwrite=True)


def _on_plan(bb: py_trees.blackboard.Client, clock: Clock) -> tuple[Trajectory, Pose, float] | None:
    """(the plan's trajectory, the car's pose in the slot frame, time since the plan arrived), or None, with
    ``/parking/result`` written, when the slot, the plan or odometry is missing."""
    where, plan = _pose_in_slot(bb), keys.read(bb, parking_keys.PARKING_PLAN)
    if where is None or plan is None:
        write_result(bb, clock, "failed: no slot, plan or odometry")
        return None
    return plan.value.trajectory, where[0], clock.now() - plan.stamp


class RequestPlan(py_trees.behaviour.Behaviour):
    """Asks the plan service for a manoeuvre from where the car is into the slot; holds the car still until the
    plan comes, then writes ``/parking/plan`` and succeeds. A re-plan (a plan for this slot is already on the
    blackboard) warm-starts from that plan. FAILURE, with ``/parking/result`` written, when planning fails.

    Args:
        robot: the robot.
        clock: the run's clock.
        service: the session's plan service.
        scene: the slot's scene.
        wait_s: block the tick up to this long for the plan (lockstep runs, so that a run's result does not
            depend on the host's speed); None never blocks.
    """

    def __init__(self, robot: Robot, clock: Clock, service: PlanService, scene: ParkingScene,
                 wait_s: float | None = None, name: str = "Plan the manoeuvre") -> None:
        super().__init__(name)
        self.robot, self.clock, self.service, self.scene, self.wait_s = robot, clock, service, scene, wait_s
        self.bb = self.attach_blackboard_client(name=name)
        for key in (parking_keys.PARKING_SLOT, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        for key in (parking_keys.PARKING_PLAN, parking_keys.PARKING_RESULT):
            self.bb.register_key(key=key.path, access=Access.WRITE)
        self._ticket: PlanTicket | None = None

    def _warm_from(self) -> PlanResult | None:
        plan, slot = keys.read(self.bb, parking_keys.PARKING_PLAN), keys.read(self.bb, parking_keys.PARKING_SLOT)
        return plan.value if plan is not None and slot is not None and plan.stamp >= slot.stamp else None

    def initialise(self) -> None:
        self._ticket = None
        where = _pose_in_slot(self.bb)
        if where is None:
            return
        scene, kind = self.scene, self.robot.kind
        start = where[0]
        self._ticket = self.service.request(PlanRequest(
            start, scene.goal, scene.obstacles, self._warm_from(),
            tuple(scene.via_for(kind, start, self.service.planner.n)),
            tuple(scene.fallback_via_for(kind, start, self.service.planner.n))))

    def update(self) -> Status:
        if self._ticket is None:
            write_result(self.bb, self.clock, "failed: no slot or odometry")
            self.robot.stop(self)
            return Status.FAILURE
        if self.wait_s is not None:
            self._ticket.wait(self.wait_s)
        if not self._ticket.done():
            self.robot.stop(self)  # hold still while planning
            self.feedback_message = "planning"
            return Status.RUNNING
        ticket, self._ticket = self._ticket, None
        try:
            result = ticket.result()
        except PlanningError as exc:
            write_result(self.bb, self.clock, f"failed: {exc.reason}: {exc}")
            self.robot.stop(self)
            self.feedback_message = str(exc)
            return Status.FAILURE
        self.bb.set(parking_keys.PARKING_PLAN.path, Stamped(result, self.clock.now()), overwrite=True)
        self.feedback_message = f"planned in {result.solve_ms:.0f} ms"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if self._ticket is not None:
            self.service.cancel()  # a plan still being computed is dropped unread
            self._ticket = None
        self.robot.release(self)


class TrackPlan(py_trees.behaviour.Behaviour):
    """Tracks ``/parking/plan`` on odometry from the moment the plan arrived; SUCCESS at its end. FAILURE, with
    ``off_plan`` set and the car stopped, when the tracking error grows beyond the re-plan thresholds."""

    def __init__(self, robot: Robot, clock: Clock, config: ParkingConfig, name: str = "Track the plan") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config = robot, clock, config
        self.bb = self.attach_blackboard_client(name=name)
        for key in (parking_keys.PARKING_SLOT, parking_keys.PARKING_PLAN, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=parking_keys.PARKING_RESULT.path, access=Access.WRITE)
        self.off_plan = False

    def initialise(self) -> None:
        self.off_plan = False

    def update(self) -> Status:
        on_plan = _on_plan(self.bb, self.clock)
        if on_plan is None:
            self.robot.stop(self)
            return Status.FAILURE
        traj, pose, t = on_plan
        if t >= traj.duration:
            return Status.SUCCESS
        ex, ey, eth = tracking_error(traj, t, pose)
        if math.hypot(ex, ey) > self.config.replan_error_m or abs(math.degrees(eth)) > self.config.replan_heading_deg:
            self.off_plan = True
            self.robot.stop(self)
            self.feedback_message = f"off the plan by {math.hypot(ex, ey) * 100:.1f} cm, {math.degrees(eth):+.1f} deg"
            return Status.FAILURE
        self.robot.drive(self, *track(traj, t, pose))
        self.feedback_message = f"tracking {t:.1f}/{traj.duration:.1f} s"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status != Status.SUCCESS:
            self.robot.release(self)


class ReplanOnDivergence(py_trees.decorators.Decorator):
    """Runs its child (request a plan, track it) again when the tracker fell off the plan, at most
    ``max_replans`` times; then FAILURE with ``/parking/result`` written. Other outcomes pass through."""

    def __init__(self, child: py_trees.behaviour.Behaviour, tracker: TrackPlan, robot: Robot, clock: Clock,
                 max_replans: int, name: str = "Re-plan when off the plan") -> None:
        super().__init__(name=name, child=child)
        self.tracker, self.robot, self.clock, self.max_replans = tracker, robot, clock, max_replans
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=parking_keys.PARKING_RESULT.path, access=Access.WRITE)
        self.replans = 0

    def initialise(self) -> None:
        self.replans = 0

    def update(self) -> Status:
        status = self.decorated.status
        if status != Status.FAILURE or not self.tracker.off_plan:
            return status
        if self.replans >= self.max_replans:
            write_result(self.bb, self.clock, "failed: tracking error stayed too large")
            self.robot.stop(self)
            return Status.FAILURE
        self.replans += 1
        self.decorated.stop(Status.INVALID)  # the next tick asks for a new plan from where the car is
        self.tracker.off_plan = False  # a failure of that new request is its own, not the tracker's
        self.feedback_message = f"re-planning ({self.replans})"
        return Status.RUNNING


class AlignAtGoal(py_trees.behaviour.Behaviour):
    """Holds the plan's final pose until the car rests within the tolerances of the slot's goal (by odometry),
    or the settle time runs out; then stops and writes ``/parking/result`` = ``parked``."""

    def __init__(self, robot: Robot, clock: Clock, config: ParkingConfig, scene: ParkingScene,
                 name: str = "Align at the goal") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config, self.scene = robot, clock, config, scene
        self.bb = self.attach_blackboard_client(name=name)
        for key in (parking_keys.PARKING_SLOT, parking_keys.PARKING_PLAN, keys.ODOMETRY):
            self.bb.register_key(key=key.path, access=Access.READ)
        self.bb.register_key(key=parking_keys.PARKING_RESULT.path, access=Access.WRITE)

    def update(self) -> Status:
        on_plan = _on_plan(self.bb, self.clock)
        if on_plan is None:
            self.robot.stop(self)
            return Status.FAILURE
        (traj, pose, t), cfg = on_plan, self.config
        goal = relative(self.scene.goal, pose)
        settled = math.hypot(goal[0], goal[1]) <= cfg.position_tolerance_m and \
            abs(math.degrees(wrap(goal[2]))) <= cfg.heading_tolerance_deg
        if settled or t >= traj.duration + cfg.settle_s:
            self.robot.stop(self)
            write_result(self.bb, self.clock, "parked")
            self.feedback_message = "parked"
            return Status.SUCCESS
        self.robot.drive(self, *track(traj, t, pose))
        self.feedback_message = f"aligning: {math.hypot(goal[0], goal[1]) * 100:.1f} cm, {math.degrees(goal[2]):+.1f}°"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        self.robot.release(self)


def create_planned_manoeuvre_subtree(robot: Robot, clock: Clock, config: ParkingConfig, service: PlanService,
                                     scene: ParkingScene, wait_s: float | None = None) -> py_trees.behaviour.Behaviour:
    """Plan, track (re-planning when off the plan), align: SUCCESS parked, FAILURE stopped with the reason."""
    tracker = TrackPlan(robot, clock, config)
    plan_and_track = py_trees.composites.Sequence("Plan and track", memory=True, children=[
        RequestPlan(robot, clock, service, scene, wait_s), tracker])
    return py_trees.composites.Sequence("Planned manoeuvre", memory=True, children=[
        ReplanOnDivergence(plan_and_track, tracker, robot, clock, config.max_replans),
        AlignAtGoal(robot, clock, config, scene)])


class RecordParkingResult(py_trees.behaviour.Behaviour):
    """Writes ``/parking/result`` (for manoeuvres that do not report one themselves) and succeeds."""

    def __init__(self, clock: Clock, result: str, name: str = "Record result") -> None:
        super().__init__(name)
        self.clock = clock
        self.result = result
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=parking_keys.PARKING_RESULT.path, access=Access.WRITE)

    def update(self) -> Status:
        write_result(self.bb, self.clock, self.result)
        return Status.SUCCESS
