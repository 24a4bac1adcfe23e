"""Blackboard keys of the modes a person's body drives."""

from roverbt.common.keys import Key

FALL = Key("/body/fall", "roverbt.actions.body.fall.FallWatch",
           "the fall alarm's state: the latest frame's judgement, the block so far, latched or armed, alarms and "
           "re-arms so far")
ALARMS_DONE = Key("/body/alarms_done", "int", "how many fall alarms have been sounded and rocked to the end")
POSTURE = Key("/body/posture", "roverbt.actions.body.posture.PostureWatch",
              "posture control's state: armed, moving or latched, the limb that fired last, moves and re-arms so far")
MOVES_DONE = Key("/body/moves_done", "int", "how many posture moves have been driven to the end")
CLOTHING = Key("/body/clothing", "roverbt.actions.body.clothing.ClothingWatch",
               "clothing-colour control's state: uncalibrated, calibrating or controlling, the locked colour, "
               "calibrations so far, frames of other people ignored")
FOLLOW = Key("/body/follow", "roverbt.actions.body.following.FollowState",
             "person following's state: the person's distance and bearing, why the car waits or what it drives")
