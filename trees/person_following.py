"""``person-following``: the car keeps a set distance from a person and faces them, on the pose.

The distance comes from where the person's feet meet the floor (the camera model) or, with the feet out of view,
from the torso's size; the car drives at the person's own pace plus a share of the distance error, turns towards
them (an Ackermann car steers), and stops when the person is lost or nearer than the safety distance (see
:mod:`roverbt.actions.body.following`). ``--rule vendor`` uses the vendor's law (a dead band, then full speed).
In the simulator the mode runs on the ``people`` course; ``--trials N`` plays N walks of 60 s.

Tree::

    Person following (sequence)
      Raise the camera            (once)
      Follow the person           (RUNNING; stops when lost or too close)
"""

from __future__ import annotations

import py_trees

from roverbt.actions.body.config import RULE_OPTION_HELP, RULES, PersonFollowingConfig
from roverbt.actions.body.following import FollowPerson
from roverbt.actions.servos import with_camera_raised
from roverbt.common.camera_tilt import tilted
from roverbt.modes import BuildContext, ModeSpec, RunOption


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config: PersonFollowingConfig = ctx.config.person_following
    camera = tilted(ctx.config.camera, config.camera_servo_position)
    return with_camera_raised(ctx.robot, ctx.clock, config.camera_servo, config.camera_servo_position,
                              config.camera_servo_s, FollowPerson(ctx.robot, ctx.clock, config, camera),
                              "Person following")


MODE = ModeSpec(
    name="person-following",
    description="keeps a set distance from a person and faces them; stops when they are lost or too close",
    build=build,
    config=PersonFollowingConfig,
    workers=("body-pose",),
    devices=("chassis", "camera"),
    stall_s=None,  # the car waits for a person by design
    options=(RunOption("--rule", RULE_OPTION_HELP, choices=RULES, config_field="rule"),),
    trials="roverbt.tools.body_trials.following:run",
    world="people",
)
