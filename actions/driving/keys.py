"""Blackboard keys of the self-driving course's tree (what it concluded from perception and odometry)."""

from roverbt.common.keys import Key

LIGHT = Key("/driving/light", "str | None",
            "the traffic light's state after the debounce ('red', 'green'), None when no light was seen lately")
CROSSWALK = Key("/driving/crosswalk", "roverbt.actions.driving.crosswalk.CrosswalkAhead | None",
                "the crosswalk ahead, placed by its sightings and odometry: distances from the car's bumpers now")
RIGHT_TURN = Key("/driving/right_turn", "roverbt.actions.driving.junction.RightTurn | None",
                 "a confirmed right-turn sign not yet acted on: where it was confirmed (odom frame)")
PARK_SIGN_NEAR = Key("/driving/park_sign_near", "bool", "the park sign has been seen close ahead: park")
DECISION = Key("/driving/decision", "str", "what the self-driving tree decided this tick")
