"""The road-object classes: the one list every detector, dataset and tree uses, in model output order.

The vendor's YOLOv5 engine recognises the same six classes in the same order.
"""

from __future__ import annotations

ROAD_CLASSES: tuple[str, ...] = ("go", "right", "park", "red", "green", "crosswalk")

LIGHT_STATES: tuple[str, ...] = ("red", "green")
CROSSWALK = "crosswalk"
