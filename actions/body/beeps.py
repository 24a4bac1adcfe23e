"""A beep each time a counter rises (a re-arm, a calibration)."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Access, Status

from roverbt.common import keys
from roverbt.hardware.robot import Robot


def count_of(key: keys.Key, field: str) -> Callable[[], int]:
    """A reader of the count ``field`` of the state at ``key`` (0 while the key is unset), for :class:`BeepOnEach`."""
    reader = py_trees.blackboard.Client(name=f"count of {field} at {key.path}")
    reader.register_key(key=key.path, access=Access.READ)

    def count() -> int:
        obs = keys.read(reader, key)
        return 0 if obs is None else int(getattr(obs.value, field))

    return count


class BeepOnEach(py_trees.behaviour.Behaviour):
    """Sounds one beep of ``frequency_hz`` for ``duration_s`` when ``count()`` has risen since the last beep and
    answers SUCCESS; FAILURE when it has not (nothing to announce). The beep is the buzzer's own pattern, so
    nothing waits for it.

    Args:
        robot: the robot; it must have a buzzer.
        count: how many events there have been so far (e.g. a state's ``rearms``).
    """

    def __init__(self, robot: Robot, count: Callable[[], int], frequency_hz: float, duration_s: float,
                 name: str = "Beep") -> None:
        super().__init__(name)
        self.robot, self.count = robot, count
        self.frequency_hz, self.duration_s = frequency_hz, duration_s
        self.done = 0

    def update(self) -> Status:
        n = self.count()
        if n <= self.done:
            return Status.FAILURE
        self.done = n
        self.robot.sound(self, self.frequency_hz, self.duration_s)
        self.feedback_message = f"beep {n}"
        return Status.SUCCESS
