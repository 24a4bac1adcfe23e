"""The tree's statuses taken in a few microseconds: its shape (names, kinds, nesting) is walked once, each update
reads only every behaviour's status and feedback message, and the server thread puts the two together into
:func:`roverbt.telemetry.tree_snapshot`'s nested dicts.

A 74-behaviour tree (self-driving) takes about 5 us this way against 37 us for a full snapshot, on the tick thread.
"""

from __future__ import annotations

from operator import attrgetter
from typing import Any, NamedTuple

import py_trees


class TreeShape:
    """A tree's shape, walked once (tick thread): its behaviours in pre-order and their nesting.

    Args:
        root: the tree's root behaviour.
    """

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        self.root = root
        behaviours: list[py_trees.behaviour.Behaviour] = []
        self._template = self._walk(root, behaviours)
        self.behaviours = tuple(behaviours)
        self._read = attrgetter("status", "feedback_message")

    def _walk(self, node: py_trees.behaviour.Behaviour, out: list[py_trees.behaviour.Behaviour]) -> dict[str, Any]:
        out.append(node)
        index = len(out) - 1
        return {"name": node.name, "kind": type(node).__name__, "index": index,
                "children": [self._walk(c, out) for c in node.children]}

    def capture(self) -> TreeCapture:
        """Every behaviour's status and feedback now (tick thread; references only)."""
        return TreeCapture(self, list(map(self._read, self.behaviours)))

    def unchanged(self) -> bool:
        """Whether the tree still has this shape: the same behaviours with the same children (a full walk)."""
        behaviours: list[py_trees.behaviour.Behaviour] = []
        self._walk(self.root, behaviours)
        return len(behaviours) == len(self.behaviours) and all(
            a is b for a, b in zip(behaviours, self.behaviours, strict=True))


class TreeCapture(NamedTuple):
    """One update's statuses over a :class:`TreeShape` (a tuple: cheap to make on the tick thread)."""

    shape: TreeShape
    states: list[tuple[py_trees.common.Status, str | None]]

    def to_dict(self) -> dict[str, Any]:
        """The tree as :func:`roverbt.telemetry.tree_snapshot` gives it (server thread)."""
        return self._fill(self.shape._template)

    def _fill(self, node: dict[str, Any]) -> dict[str, Any]:
        status, feedback = self.states[node["index"]]
        return {"name": node["name"], "kind": node["kind"], "status": status.value, "feedback": feedback or "",
                "children": [self._fill(c) for c in node["children"]]}
