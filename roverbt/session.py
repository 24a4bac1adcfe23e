"""A mode's tree wired to its perception workers, inbox and robot: what both runners tick."""

from __future__ import annotations

from typing import Any

import numpy as np
import py_trees

from roverbt.common import keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.config import Config
from roverbt.hardware.robot import Robot
from roverbt.inbox import Inbox
from roverbt.modes import Mode
from roverbt.worker_results import worker_entries


class TreeSession:
    """Builds ``mode``'s tree on ``robot`` and the workers it needs; the inbox commits before each tick."""

    def __init__(self, mode: Mode, robot: Robot, config: Config, clock: Clock, **build_options: Any) -> None:
        self.mode = mode
        self.robot = robot
        self.config = config
        self.clock = clock
        # A new run starts from an empty blackboard: nothing from an earlier run in this process leaks in.
        py_trees.blackboard.Blackboard.storage.clear()
        self.inbox = Inbox()
        self.workers: list[tuple[keys.Key, Any]] = [(spec.key, spec.make(config)) for spec in mode.workers]
        self.root = mode.build(robot, config, clock, **build_options)
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.add_pre_tick_handler(self.inbox.commit)
        self.tree.setup(timeout=5.0)
        self._command_writer = py_trees.blackboard.Client(name="session/robot")
        self._command_writer.register_key(key=keys.COMMAND.path, access=py_trees.common.Access.WRITE)

    def perceive(self, frame: np.ndarray, stamp: float) -> None:
        """Runs every worker on ``frame`` in-line and posts the results (lockstep)."""
        for key, worker in self.workers:
            self.post(key, worker.process(frame, stamp), stamp)

    def post(self, key: keys.Key, result: Any, stamp: float) -> None:
        """Posts a worker's result: under its key, or as several entries (see :mod:`roverbt.worker_results`)."""
        for k, value in worker_entries(key, result).items():
            self.inbox.post(k, value, stamp)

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
        """Stops the tree (running behaviours terminate and cancel motion), then the chassis, whatever they did."""
        try:
            self.root.stop(py_trees.common.Status.INVALID)
            self.tree.shutdown()
        finally:
            self.robot.stop(None)


def blackboard_snapshot() -> dict[str, Any]:
    """JSON-ready view of every stamped blackboard value: ``{key: {"stamp": t, "value": summary}}``."""
    out: dict[str, Any] = {}
    for path, item in sorted(py_trees.blackboard.Blackboard.storage.items()):
        value = getattr(item, "value", item)
        stamp = getattr(item, "stamp", None)
        if hasattr(value, "summary"):
            value = value.summary()
        elif isinstance(value, tuple):
            value = [round(v, 4) if isinstance(v, float) else v for v in value]
        elif not isinstance(value, int | float | str | bool | type(None) | list | dict):
            value = repr(value)
        out[path] = {"stamp": None if stamp is None else round(stamp, 4), "value": value}
    return out
