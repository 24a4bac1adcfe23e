"""Saying what the tree decided: one short phrase on the blackboard for the live view and the records."""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.driving import keys as driving_keys
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped


class Announce(py_trees.behaviour.Behaviour):
    """Writes ``decision`` to ``/driving/decision`` and succeeds (put it before the action it names)."""

    def __init__(self, clock: Clock, decision: str) -> None:
        super().__init__(f"Say: {decision}")
        self.clock, self.decision = clock, decision
        self.bb = self.attach_blackboard_client(name=self.name)
        self.bb.register_key(key=driving_keys.DECISION.path, access=Access.WRITE)

    def update(self) -> Status:
        self.bb.set(driving_keys.DECISION.path, Stamped(self.decision, self.clock.now()), overwrite=True)
        return Status.SUCCESS
