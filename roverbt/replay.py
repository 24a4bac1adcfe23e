"""Recordings played back: a cursor over the recorded ticks (what ``roverbt replay`` steps through), and the
mode's current tree re-run on the recorded perception, tick by tick, compared with what was recorded.

The re-run rebuilds the tree from the recording's mode, chassis, options and configuration (optionally with
changed settings), on devices that only record, with a clock set to the time each recorded tick read. Before
each tick it commits exactly the values the recorded run committed before that tick, then compares the
command the tree sends (and the behaviour that sent it) with the recorded ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import py_trees

from roverbt.common import keys
from roverbt.common.stamped import Stamped
from roverbt.config import Config
from roverbt.hardware.none import RecordingBuzzer, RecordingChassis
from roverbt.hardware.robot import Robot
from roverbt.hardware.sim.devices import SimServos
from roverbt.inbox import Inbox
from roverbt.mcap_recording import Recording
from roverbt.modes import BuildContext, ModeSpec, get_mode


class SetClock:
    """A clock a replay sets to each recorded tick's time."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def now(self) -> float:
        return self.t


class _Absent:
    """A sensor device whose readings a replay never takes (the recorded values are posted instead)."""

    def pose(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)

    def voltage(self) -> float | None:
        return None

    def reading(self) -> None:
        return None


def recorded_config(recording: Recording, overrides: dict[str, Any] | None = None,
                    where: str = "--config") -> Config:
    """The recorded run's configuration, with ``overrides`` (``{section: {field: value}}``) applied on top.

    Raises:
        ConfigError: a recorded or overriding setting this version does not know, or a bad value.
    """
    mode = get_mode(recording.meta["mode"])
    config = mode.configured(Config()).with_overrides(recording.meta.get("config", {}), "the recording's config")
    return config.with_overrides(overrides, where) if overrides else config


@dataclass(frozen=True)
class Difference:
    """The first tick whose replayed decision differs from the recorded one."""

    tick: int
    t: float
    behaviour: str | None
    recorded_behaviour: str | None
    recorded: tuple[float, float, float]
    replayed: tuple[float, float, float]

    def as_dict(self) -> dict[str, Any]:
        return {"tick": self.tick, "t": self.t, "behaviour": self.behaviour,
                "recorded_behaviour": self.recorded_behaviour, "recorded": list(self.recorded),
                "replayed": list(self.replayed)}


@dataclass(frozen=True)
class TreeReplay:
    """What re-running a tree on a recording found."""

    ticks: int
    differing_ticks: int
    first_difference: Difference | None
    cut_short: bool

    def as_dict(self) -> dict[str, Any]:
        return {"ticks": self.ticks, "differing_ticks": self.differing_ticks,
                "first_difference": None if self.first_difference is None else self.first_difference.as_dict(),
                "cut_short": self.cut_short}


def replay_tree(recording: Recording, config: Config | None = None, mode: ModeSpec | None = None) -> TreeReplay:
    """Re-runs the mode's tree (as the code is now) on the recorded perception.

    Args:
        recording: from :func:`roverbt.mcap_recording.read_recording`.
        config: the configuration to run it with (default: the recorded one).
        mode: the mode (default: the recorded mode by name, from the registry).
    """
    mode = mode or get_mode(recording.meta["mode"])
    config = config or recorded_config(recording)
    clock = SetClock()
    py_trees.blackboard.Blackboard.storage.clear()
    absent = _Absent()
    robot = Robot(RecordingChassis(clock.now), recording.meta.get("chassis", "mecanum"), odometry=absent,
                  buzzer=RecordingBuzzer(clock.now), servos=SimServos(clock.now), battery=absent, imu=absent)
    context = BuildContext(robot, config, clock, dict(recording.meta.get("options") or {}),
                           lockstep=bool(recording.meta.get("lockstep", True)))
    inbox = Inbox()
    root = mode.build(context)
    tree = py_trees.trees.BehaviourTree(root)
    tree.add_pre_tick_handler(inbox.commit)
    tree.setup(timeout=5.0)
    writer = py_trees.blackboard.Client(name="replay/robot")
    writer.register_key(key=keys.COMMAND.path, access=py_trees.common.Access.WRITE)
    differing, first = 0, None
    try:
        for record, entries in zip(recording.ticks, recording.inbox, strict=True):
            clock.t = float(record.get("clock", record["t"]))
            for path, item in entries.items():
                inbox.post(path, item, item.stamp)
            tree.tick()
            command = robot.last_command
            writer.set(keys.COMMAND.path, Stamped(command, clock.t), overwrite=True)
            recorded = tuple(float(c) for c in record["command"])
            if command != recorded:
                differing += 1
                if first is None:
                    tip = root.tip()
                    first = Difference(int(record["tick"]), float(record["t"]), None if tip is None else tip.name,
                                       record.get("tip"), recorded, command)
    finally:
        root.stop(py_trees.common.Status.INVALID)
        context.services.close()
    return TreeReplay(len(recording.ticks), differing, first, recording.cut_short)


def tip_changes(recording: Recording) -> list[int]:
    """Indices of the ticks whose tip (running leaf) differs from the tick before."""
    ticks = recording.ticks
    return [i for i in range(1, len(ticks)) if ticks[i].get("tip") != ticks[i - 1].get("tip")]


class ReplayCursor:
    """A position in a recording's ticks: step, jump to a time or to the next change of the tree's tip."""

    def __init__(self, recording: Recording) -> None:
        if not recording.ticks:
            raise ValueError("the recording has no complete tick")
        self.recording = recording
        self.index = 0
        self._changes = tip_changes(recording)
        self._board: dict[str, Stamped[Any]] = {}
        self._board_index = -1

    def blackboard(self) -> dict[str, Stamped[Any]]:
        """The blackboard's stamped values as they stood at this tick (every commit up to it)."""
        if self.index < self._board_index:
            self._board, self._board_index = {}, -1
        for i in range(self._board_index + 1, self.index + 1):
            self._board.update(self.recording.inbox[i])
        self._board_index = self.index
        return dict(self._board)

    @property
    def record(self) -> dict[str, Any]:
        return self.recording.ticks[self.index]

    @property
    def at_end(self) -> bool:
        return self.index >= len(self.recording.ticks) - 1

    def step(self, n: int = 1) -> dict[str, Any]:
        self.index = max(0, min(len(self.recording.ticks) - 1, self.index + n))
        return self.record

    def seek(self, t: float) -> dict[str, Any]:
        """The last tick at or before ``t`` seconds (the first tick when ``t`` is before it)."""
        ticks = self.recording.ticks
        lo, hi = 0, len(ticks) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if float(ticks[mid]["t"]) <= t + 1e-9:
                lo = mid
            else:
                hi = mid - 1
        self.index = lo
        return self.record

    def next_change(self) -> dict[str, Any]:
        """The next tick where the tip changes (stays at the last tick when there is none)."""
        later = [i for i in self._changes if i > self.index]
        self.index = later[0] if later else len(self.recording.ticks) - 1
        return self.record

    def previous_change(self) -> dict[str, Any]:
        earlier = [i for i in self._changes if i < self.index]
        self.index = earlier[-1] if earlier else 0
        return self.record


def recorded_tree(shape: dict[str, Any], statuses: dict[str, str]) -> dict[str, Any]:
    """The recorded tree's ``shape`` with a tick's ``statuses``, as :func:`roverbt.telemetry.tree_snapshot` gives a
    live one (no feedback messages: they are not recorded)."""
    rows = iter(statuses_by_shape(shape, statuses))

    def build(node: dict[str, Any]) -> dict[str, Any]:
        _, name, status = next(rows)
        return {"name": name, "kind": node.get("kind", ""), "status": status, "feedback": "",
                "children": [build(c) for c in node.get("children", [])]}

    return build(shape)


def statuses_by_shape(shape: dict[str, Any], statuses: dict[str, str]) -> list[tuple[int, str, str]]:
    """(depth, name, status) per node of the recorded tree's ``shape``, top-down, with the tick's ``statuses``
    (named as :meth:`roverbt.session.TreeSession.statuses` names them: a repeated name gets ``#2``...)."""
    names: dict[int, str] = {}
    seen: dict[str, int] = {}

    def post_order(node: dict[str, Any]) -> None:
        for child in node.get("children", []):
            post_order(child)
        name, n = node["name"], seen.get(node["name"], 0) + 1
        seen[node["name"]] = n
        names[id(node)] = name if n == 1 else f"{name} #{n}"

    post_order(shape)
    out: list[tuple[int, str, str]] = []

    def top_down(node: dict[str, Any], depth: int) -> None:
        key = names[id(node)]
        out.append((depth, node["name"], statuses.get(key, "INVALID")))
        for child in node.get("children", []):
            top_down(child, depth + 1)

    top_down(shape, 0)
    return out
