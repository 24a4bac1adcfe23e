"""``posture-control``: a person's raised arm or leg moves the car.

Each new pose frame with a person gives the four limbs' raised flags; in a block of four frames the first limb
raised in three or more (left arm, right arm, left leg, right leg) fires one move: the left arm moves the car to
its right (Mecanum strafes, a tank turns clockwise, an Ackermann car circles to the right at full lock), the right
arm the other way, the left leg forwards, the right leg backwards. After the move the mode is latched until that
limb is down again, then one beep re-arms it (see :mod:`roverbt.actions.body.posture`). A robot with servos first
raises its camera. In the simulator the mode runs on the ``people`` course; ``--trials N`` plays N scripted raises.

Tree::

    Posture control (sequence)
      Raise the camera            (once)
      Judge postures              (each new pose frame -> /body/posture)
      Respond (selector)
        Move (sequence): A move to make? -> Drive the move
        Beep on re-arm
        Stand still
"""

from __future__ import annotations

import py_trees

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.beeps import BeepOnEach, count_of
from roverbt.actions.body.config import RULE_OPTION_HELP, RULES, PostureControlConfig
from roverbt.actions.body.posture import DriveLimbMove, JudgePostures
from roverbt.actions.chassis import StopChassis
from roverbt.actions.servos import with_camera_raised
from roverbt.common.clock import Clock
from roverbt.conditions.body import MoveOwed
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext, ModeSpec, RunOption


def create_posture_response_subtree(robot: Robot, clock: Clock, config: PostureControlConfig,
                                    name: str = "Respond") -> py_trees.behaviour.Behaviour:
    """The responses to ``/body/posture``: a move owed first, then the re-arm beep, else standing still."""
    return py_trees.composites.Selector(name, memory=False, children=[
        py_trees.composites.Sequence("Move", memory=False,
                                     children=[MoveOwed(), DriveLimbMove(robot, clock, config)]),
        BeepOnEach(robot, count_of(body_keys.POSTURE, "rearms"), config.rearm_hz, config.rearm_s, "Beep on re-arm"),
        StopChassis(robot, "Stand still"),
    ])


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config: PostureControlConfig = ctx.config.posture_control
    judge_and_respond = py_trees.composites.Sequence("Judge and respond", memory=False, children=[
        JudgePostures(config, ctx.clock), create_posture_response_subtree(ctx.robot, ctx.clock, config)])
    return with_camera_raised(ctx.robot, ctx.clock, config.camera_servo, config.camera_servo_position,
                              config.camera_servo_s, judge_and_respond, "Posture control")


MODE = ModeSpec(
    name="posture-control",
    description="a raised arm or leg moves the car (once per raise; a beep when it is ready for the next)",
    build=build,
    config=PostureControlConfig,
    workers=("body-pose",),
    devices=("chassis", "buzzer", "camera"),
    stall_s=None,  # the car stands still between raises by design
    options=(RunOption("--rule", RULE_OPTION_HELP, choices=RULES, config_field="rule"),),
    trials="roverbt.tools.body_trials.postures:run",
    world="people",
)
