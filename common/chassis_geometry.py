"""Vendor chassis geometry for the three JetRover chassis types (one source of truth)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

CHASSIS_TYPES = ("mecanum", "ackermann", "tank")
# The vendor image names the chassis in the MACHINE_TYPE environment variable.
MACHINE_TYPES = {"JetRover_Mecanum": "mecanum", "JetRover_Acker": "ackermann", "JetRover_Tank": "tank"}


@dataclass(frozen=True)
class ChassisGeometry:
    """Geometry of one chassis type.

    Attributes:
        kind: one of :data:`CHASSIS_TYPES`.
        wheelbase_m: front-to-rear axle distance.
        track_m: left-to-right wheel centre distance.
        wheel_diameter_m: driven wheel (or track sprocket) diameter.
        wheel_width_m: tyre width, used for the footprint and lane-departure checks.
        length_m, width_m: body footprint.
        max_steer_rad: steering limit (Ackermann only).
    """

    kind: str
    wheelbase_m: float
    track_m: float
    wheel_diameter_m: float
    wheel_width_m: float
    length_m: float
    width_m: float
    max_steer_rad: float = 0.0

    @property
    def holonomic(self) -> bool:
        return self.kind == "mecanum"

    def wheel_contacts(self) -> list[tuple[float, float]]:
        """Outer edges of the four wheels' contact patches in the body frame (x forward, y left), centre origin."""
        half_l = self.wheelbase_m / 2
        half_w = self.track_m / 2 + self.wheel_width_m / 2
        return [(half_l, half_w), (-half_l, half_w), (half_l, -half_w), (-half_l, -half_w)]


GEOMETRY: dict[str, ChassisGeometry] = {
    "mecanum": ChassisGeometry("mecanum", 0.216, 0.195, 0.097, 0.045, 0.32, 0.26),
    # The driving code uses 0.213 m, the odometry node 0.216 m; the driving code is what steers.
    "ackermann": ChassisGeometry("ackermann", 0.213, 0.195, 0.097, 0.045, 0.32, 0.26, math.radians(37.0)),
    "tank": ChassisGeometry("tank", 0.216, 0.195, 0.052, 0.045, 0.32, 0.26),
}


def geometry(kind: str) -> ChassisGeometry:
    """Returns the geometry of chassis ``kind``.

    Raises:
        ValueError: for an unknown chassis name.
    """
    try:
        return GEOMETRY[kind]
    except KeyError:
        raise ValueError(f"unknown chassis {kind!r}; choose one of {', '.join(CHASSIS_TYPES)}") from None


def chassis_for(given: str | None) -> str:
    """``given`` when set, else the chassis the ``MACHINE_TYPE`` environment variable names (unset: mecanum).

    Raises:
        ValueError: a ``MACHINE_TYPE`` that is not one of the JetRover chassis.
    """
    return given if given is not None else chassis_from_machine_type(os.environ.get("MACHINE_TYPE"))


def chassis_from_machine_type(value: str | None) -> str:
    """The chassis type a ``MACHINE_TYPE`` value names (unset or empty: mecanum).

    Raises:
        ValueError: a value that is not one of the JetRover chassis.
    """
    if not value:
        return "mecanum"
    try:
        return MACHINE_TYPES[value]
    except KeyError:
        raise ValueError(f"MACHINE_TYPE={value!r} is not a JetRover chassis ({', '.join(MACHINE_TYPES)}): fix it, "
                         "or give --chassis") from None
