"""Conditions of the modes a person's body drives: is a response (an alarm, a move) owed?"""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.body import keys as body_keys
from roverbt.common import keys


class _Owed(py_trees.behaviour.Behaviour):
    """SUCCESS while a state's count (``field`` of the value at ``state``) is ahead of the count done (``done``)."""

    def __init__(self, name: str, state: keys.Key, field: str, done: keys.Key) -> None:
        super().__init__(name)
        self.state, self.field, self.done = state, field, done
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=state.path, access=Access.READ)
        self.bb.register_key(key=done.path, access=Access.READ)

    def update(self) -> Status:
        obs, done = keys.read(self.bb, self.state), keys.read(self.bb, self.done)
        owed = 0 if obs is None else getattr(obs.value, self.field)
        finished = 0 if done is None else done.value
        self.feedback_message = f"{owed} asked, {finished} done"
        return Status.SUCCESS if owed > finished else Status.FAILURE


class AlarmOwed(_Owed):
    """SUCCESS while a fall alarm has been raised and not yet sounded and rocked to its end."""

    def __init__(self, name: str = "A fall to alarm?") -> None:
        super().__init__(name, body_keys.FALL, "alarms", body_keys.ALARMS_DONE)


class MoveOwed(_Owed):
    """SUCCESS while a posture move has been asked for and not yet driven to its end."""

    def __init__(self, name: str = "A move to make?") -> None:
        super().__init__(name, body_keys.POSTURE, "moves", body_keys.MOVES_DONE)
