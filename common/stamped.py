"""Blackboard values carry the time they were observed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Stamped(Generic[T]):
    """A value and its observation time (seconds on the run's clock)."""

    value: T
    stamp: float

    def age(self, now: float) -> float:
        return now - self.stamp

    def fresh(self, now: float, max_age: float) -> bool:
        return self.age(now) <= max_age
