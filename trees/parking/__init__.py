"""``parking``: find the park sign while following the lane, then plan (CasADi) and park in the slot.

The mode's parts: ``tree`` (the subtree other modes embed, and the mode's tree), ``trials`` (what
``roverbt run parking --trials N`` runs in the simulator) and ``plot`` (a picture of the trials).
"""

from __future__ import annotations

from roverbt.actions.parking.config import ParkingConfig
from roverbt.modes import ModeSpec, RunOption
from roverbt.planning.parking_scenes import SLOT_KINDS
from roverbt.trees.parking.tree import build

MODE = ModeSpec(
    name="parking",
    description="find the park sign while following the lane, then plan (CasADi) and park in the slot",
    build=build,
    config=ParkingConfig,
    workers=("lane", "park-sign"),
    devices=("chassis", "odometry", "camera"),
    options=(
        RunOption("--slot", "parking slot (default from the config: parallel)", choices=SLOT_KINDS,
                  config_field="slot"),
        RunOption("--baseline", "also run the vendor's timed manoeuvre from the same starts", choices=("vendor",),
                  trials_only=True),
        RunOption("--plot", "save a picture of the slot and the paths (PNG)", metavar="FILE", trials_only=True),
    ),
    trials="roverbt.trees.parking.trials:run",
)
