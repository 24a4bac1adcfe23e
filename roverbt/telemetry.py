"""What a run shows of itself, tick by tick: the tree with each behaviour's status, the blackboard, the command.

One shape serves every consumer (the JSON-lines and MCAP recorders, the replay, the dashboard).
"""

from __future__ import annotations

from typing import Any

import py_trees

from roverbt.session import TreeSession, blackboard_snapshot


def tree_snapshot(root: py_trees.behaviour.Behaviour) -> dict[str, Any]:
    """The tree as nested dicts: ``{"name", "kind", "status", "feedback", "children": [...]}``.

    ``kind`` is the behaviour's class name (``Selector``, ``Sequence``, ``Parallel``, or the leaf's class).
    """
    return {"name": root.name, "kind": type(root).__name__, "status": root.status.value,
            "feedback": root.feedback_message or "", "children": [tree_snapshot(c) for c in root.children]}


def tick_record(tick: int, t: float, session: TreeSession, command: tuple[float, float, float],
                truth: dict[str, Any] | None = None, clock: float | None = None) -> dict[str, Any]:
    """One tick: ``tick``, ``t`` (s from the run's start), ``tip`` (the running leaf), ``statuses`` (each
    behaviour's by name), ``blackboard`` (every stamped value, summarised), ``command`` (vx, vy, wz), in the
    simulator ``truth`` (the car's true pose and speed), and ``clock`` (the time the tree's clock read in the
    tick, which a replay sets it to) when given."""
    record = {"tick": tick, "t": round(t, 4), "tip": session.tip_name(), "statuses": session.statuses(),
              "blackboard": blackboard_snapshot(), "command": [float(c) for c in command]}
    if truth is not None:
        record["truth"] = truth
    if clock is not None:
        record["clock"] = clock
    return record
