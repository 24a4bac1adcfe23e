"""``clothing-control``: the person who calibrated by the colour of their shirt moves the car with their limbs.

Hands held on the hips lock the person's shirt colour (a beep); once the hands come down, only a person in that
colour moves the car, by posture control's rules (see :mod:`roverbt.actions.body.clothing` and
:mod:`roverbt.trees.posture_control`). ``--rule vendor`` judges the posture by signed angles and the colour by a
2x2 patch; ``--rule ours`` survives the model's left/right swaps and changes of the light. In the simulator the
mode runs on the ``people`` course; ``--trials N`` plays N scenarios with two people in different clothes.

Tree::

    Clothing control (sequence)
      Raise the camera            (once)
      Judge clothes and postures  (each new pose frame -> /body/clothing, /body/posture)
      Beep on calibration         (when a colour has just been locked; never fails)
      Respond (selector): as posture control's
"""

from __future__ import annotations

import py_trees

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.beeps import BeepOnEach, count_of
from roverbt.actions.body.clothing import JudgeClothing
from roverbt.actions.body.config import RULE_OPTION_HELP, RULES, ClothingControlConfig
from roverbt.actions.servos import with_camera_raised
from roverbt.modes import BuildContext, ModeSpec, RunOption
from roverbt.trees.posture_control import create_posture_response_subtree


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config: ClothingControlConfig = ctx.config.clothing_control
    calibrations = count_of(body_keys.CLOTHING, "calibrations")
    beep = py_trees.decorators.FailureIsSuccess(
        "Beep on calibration", BeepOnEach(ctx.robot, calibrations, config.calibrate_hz, config.calibrate_s,
                                          "Beep on calibration"))
    tree = py_trees.composites.Sequence("Judge and respond", memory=False, children=[
        JudgeClothing(config, ctx.clock), beep, create_posture_response_subtree(ctx.robot, ctx.clock, config)])
    return with_camera_raised(ctx.robot, ctx.clock, config.camera_servo, config.camera_servo_position,
                              config.camera_servo_s, tree, "Clothing control")


MODE = ModeSpec(
    name="clothing-control",
    description="hands on hips lock your shirt's colour; then only you move the car with your arms and legs",
    build=build,
    config=ClothingControlConfig,
    workers=("body-pose",),
    devices=("chassis", "buzzer", "camera"),
    stall_s=None,  # the car stands still between commands by design
    options=(RunOption("--rule", RULE_OPTION_HELP, choices=RULES, config_field="rule"),),
    trials="roverbt.tools.body_trials.clothing:run",
    world="people",
)
