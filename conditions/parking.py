"""Conditions of the parking mode."""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.parking import keys as parking_keys


class ParkingFinished(py_trees.behaviour.Behaviour):
    """SUCCESS once the parking manoeuvre has ended, parked or failed (``/parking/result`` is set)."""

    def __init__(self, name: str = "Parking finished?") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=parking_keys.PARKING_RESULT.path, access=Access.READ)

    def update(self) -> Status:
        if not self.bb.exists(parking_keys.PARKING_RESULT.path):
            return Status.FAILURE
        self.feedback_message = str(self.bb.get(parking_keys.PARKING_RESULT.path).value)
        return Status.SUCCESS
