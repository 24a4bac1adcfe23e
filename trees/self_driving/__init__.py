"""``self-driving``: the vendor course's final lesson in one tree: lane, traffic light, crosswalk, junction, parking.

The mode's parts: ``tree`` (the course's tree), ``vendor`` (the vendor's own rules, the baseline) and
``trials`` (what ``roverbt run self-driving --trials N`` runs in the simulator).
"""

from __future__ import annotations

import py_trees

from roverbt.actions.driving.config import SelfDrivingConfig
from roverbt.modes import BuildContext, ModeSpec, RunOption
from roverbt.trees.self_driving.tree import create_self_driving_subtree
from roverbt.trees.self_driving.vendor import create_vendor_tree


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    """The course's tree, or with ``baseline="vendor"`` the vendor's rules (trials build that one)."""
    if ctx.options.get("baseline") == "vendor":
        return create_vendor_tree(ctx, ctx.options.get("vendor_approach_m"))
    return create_self_driving_subtree(ctx)


MODE = ModeSpec(
    name="self-driving",
    description="the whole course: lane, stop on red, slow over the crosswalk, turn at a right sign, park",
    build=build,
    config=SelfDrivingConfig,
    workers=("lane", "road-objects"),
    devices=("chassis", "odometry", "camera"),
    options=(
        RunOption("--speed", "cruising speed in m/s, up to the chassis limit (default from the config: 0.15)",
                  type=float, metavar="M_PER_S", config_field="cruise_speed_m_s"),
        RunOption("--baseline", "also run the vendor's own rules from the same starts", choices=("vendor",),
                  trials_only=True),
    ),
    trials="roverbt.trees.self_driving.trials:run",
    world="self-driving",
)

__all__ = ["MODE", "SelfDrivingConfig"]
