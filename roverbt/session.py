"""A mode's tree wired to its perception workers, sensors, inbox and robot: what both runners tick."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import py_trees

from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.common.workers import Worker, WorkerSpec, worker_input
from roverbt.config import Config
from roverbt.hardware.robot import Robot
from roverbt.inbox import Inbox
from roverbt.modes import BuildContext, ModeSpec
from roverbt.remote_workers import build_workers
from roverbt.workers import get_worker


@dataclass(frozen=True)
class Sensor:
    """A reading the robot offers, posted under ``key`` before every tick (nothing when it reads None)."""

    key: keys.Key
    read: Callable[[], Any]


def robot_sensors(robot: Robot) -> list[Sensor]:
    """The sensors of the devices ``robot`` has: odometry, battery, IMU."""
    out = []
    if robot.odometry is not None:
        out.append(Sensor(keys.ODOMETRY, robot.odometry.pose))
    if robot.battery is not None:
        out.append(Sensor(keys.BATTERY, robot.battery.voltage))
    if robot.imu is not None:
        out.append(Sensor(keys.IMU, robot.imu.reading))
    return out


class ScheduledWorker:
    """A worker and when it is next due: every frame without a rate, else once per period of its rate."""

    def __init__(self, name: str, worker: Worker) -> None:
        self.name = name
        self.worker = worker
        rate = getattr(worker, "rate_hz", None)
        self.period = None if rate is None else 1.0 / float(rate)
        self.next_due: float | None = None
        self.runs = 0

    def due(self, stamp: float) -> bool:
        # A small tolerance: 30 Hz ticks accumulate float error, and a 10 Hz worker must land on every third.
        return self.period is None or self.next_due is None or stamp >= self.next_due - 1e-6

    def ran(self, stamp: float) -> None:
        self.runs += 1
        if self.period is not None:
            nxt = stamp + self.period if self.next_due is None else self.next_due + self.period
            self.next_due = nxt if nxt > stamp else stamp + self.period  # fell behind: no burst to catch up

    def input(self, frame: np.ndarray) -> np.ndarray:
        return worker_input(self.worker, frame)


class TreeSession:
    """Builds ``mode``'s tree on ``robot`` with the workers it needs; the inbox commits before each tick.

    Args:
        mode: the mode.
        robot: the devices.
        config: the configuration.
        clock: the run's clock.
        options: the mode's extra run options by dest.
        lockstep: the run is in simulated lockstep time (see :class:`roverbt.modes.BuildContext`).
        backend: the backend's name, for the message when the robot lacks a device the mode needs.

    Raises:
        MissingDeviceError: the robot lacks a device the mode needs (before anything is built).
    """

    def __init__(self, mode: ModeSpec, robot: Robot, config: Config, clock: Clock,
                 options: Mapping[str, Any] | None = None, lockstep: bool = False, backend: str = "sim") -> None:
        robot.require(mode.devices, f"mode {mode.name!r}", backend)
        self.mode = mode
        self.robot = robot
        self.config = config
        self.clock = clock
        # A new run starts from an empty blackboard: nothing from an earlier run in this process leaks in.
        py_trees.blackboard.Blackboard.storage.clear()
        specs = [w if isinstance(w, WorkerSpec) else get_worker(w) for w in mode.workers]
        # A worker listed in ros2.remote_workers runs in another process: its results come over zenoh.
        self.workers = [ScheduledWorker(spec.name, worker)
                        for spec, worker in zip(specs, build_workers(specs, config, clock, backend), strict=True)]
        self.sensors = robot_sensors(robot)
        # Workers and sensors post only what they declare; what the tree writes itself stays the tree's.
        self.inbox = Inbox(tuple({k for w in self.workers for k in w.worker.keys} | {s.key for s in self.sensors}))
        self.context = BuildContext(robot, config, clock, dict(options or {}), lockstep=lockstep)
        try:
            self.root = mode.build(self.context)
            self.tree = py_trees.trees.BehaviourTree(self.root)
            self.tree.add_pre_tick_handler(self.inbox.commit)
            self.tree.setup(timeout=5.0)
        except BaseException:
            self.context.services.close()
            robot.stop(None)
            raise
        self._command_writer = py_trees.blackboard.Client(name="session/robot")
        self._command_writer.register_key(key=keys.COMMAND.path, access=py_trees.common.Access.WRITE)

    def perceive(self, frame: np.ndarray, stamp: float) -> None:
        """Runs every worker due at ``stamp`` on ``frame`` in-line and posts its entries (lockstep)."""
        for scheduled in self.workers:
            if scheduled.due(stamp):
                self.run_worker(scheduled, frame, stamp)

    def run_worker(self, scheduled: ScheduledWorker, frame: np.ndarray, stamp: float) -> None:
        """Runs one worker on ``frame`` (resized to its input) and posts its entries (any thread)."""
        self.post(scheduled, scheduled.worker.process(scheduled.input(frame), stamp), stamp)
        scheduled.ran(stamp)

    def post(self, scheduled: ScheduledWorker, entries: Mapping[keys.Key, Any], stamp: float) -> None:
        """Stages a worker's entries; a key it did not declare is an error in the worker."""
        declared = scheduled.worker.keys
        for key, value in entries.items():
            if key not in declared:
                raise KeyError(f"worker {scheduled.name!r} posted {key}, which it does not declare")
            self.inbox.post(key, value, stamp)

    def sense(self, stamp: float) -> None:
        """Posts every sensor's reading (odometry, battery, IMU) stamped ``stamp``."""
        for sensor in self.sensors:
            value = sensor.read()
            if value is not None:
                self.inbox.post(sensor.key, value, stamp)

    def tick(self) -> None:
        self.tree.tick()
        self._command_writer.set(keys.COMMAND.path, Stamped(self.robot.last_command, self.clock.now()),
                                 overwrite=True)

    def statuses(self) -> dict[str, str]:
        """Each behaviour's status by name; a name used again gets a numbered suffix (``Follow lane #2``)."""
        out: dict[str, str] = {}
        for b in self.root.iterate():
            name, n = b.name, 2
            while name in out:
                name, n = f"{b.name} #{n}", n + 1
            out[name] = b.status.value
        return out

    def tip_name(self) -> str | None:
        tip = self.root.tip()
        return None if tip is None else tip.name

    def shutdown(self) -> None:
        """Stops the tree (running behaviours terminate and cancel motion), closes the session's services and
        the workers that hold resources (a ``close()``), then stops the chassis, whatever they did."""
        try:
            try:
                self.root.stop(py_trees.common.Status.INVALID)
                self.tree.shutdown()
            finally:
                try:
                    self.context.services.close()
                finally:
                    for scheduled in self.workers:
                        close = getattr(scheduled.worker, "close", None)
                        if callable(close):
                            close()
        finally:
            self.robot.stop(None)
            if self.robot.buzzer is not None:
                self.robot.buzzer.off()


def summarise_value(value: Any) -> Any:
    """A blackboard value as JSON shows it: its ``summary()`` where it has one (each item's, in a list or tuple of
    such values), numbers of a tuple rounded, anything else unknown as its repr."""
    if hasattr(value, "summary"):
        return value.summary()
    if isinstance(value, list | tuple):
        if any(hasattr(v, "summary") for v in value):
            return [summarise_value(v) for v in value]
        if isinstance(value, tuple):
            return [round(v, 4) if isinstance(v, float) else v for v in value]
    if not isinstance(value, int | float | str | bool | type(None) | list | dict):
        return repr(value)
    return value


def blackboard_snapshot(entries: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """JSON-ready view of every stamped blackboard value: ``{key: {"stamp": t, "value": summary}}``.

    Args:
        entries: stamped values by key path (default: the blackboard's storage now).
    """
    out: dict[str, Any] = {}
    items = py_trees.blackboard.Blackboard.storage if entries is None else entries
    for path, item in sorted(items.items()):
        value = getattr(item, "value", item)
        stamp = getattr(item, "stamp", None)
        out[path] = {"stamp": None if stamp is None else round(stamp, 4), "value": summarise_value(value)}
    return out
