"""The parking behaviours' blackboard keys (poses in the odom frame, where the run started)."""

from __future__ import annotations

from roverbt.common.keys import Key

PARKING_SIGN = Key("/parking/sign", "tuple[float, float]",
                   "the park sign's foot in the odom frame, averaged over its sightings")
PARKING_SLOT = Key("/parking/slot", "tuple[float, float, float]",
                   "target pose of the parking slot in the odom frame, from the park sign's sightings")
PARKING_PLAN = Key("/parking/plan", "roverbt.planning.parking_planner.PlanResult",
                   "the manoeuvre being tracked (slot frame), with its solve time; replaced by each re-plan")
PARKING_RESULT = Key("/parking/result", "str", "how the parking manoeuvre ended: 'parked' or 'failed: REASON'")
