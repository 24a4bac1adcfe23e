"""``person-following``: the car registers a person's size, then keeps a set distance from them and faces them.

Registration: the camera tilts to see a standing person whole, and with the car still the person's torso is
measured from where their feet stand while they stand still about 2 m away (a beep says it is done). Following:
the camera tilts higher (the head stays in view up close), the distance comes from the torso's size in each frame,
and the car drives at the person's own pace plus a share of the distance error, turns towards them (an Ackermann
car steers), and stops when the person is lost or nearer than the safety distance (see
:mod:`roverbt.actions.body.following`). ``--rule vendor`` uses the vendor's law (a dead band, then full speed) on
the same distance. In the simulator the mode runs on the ``people`` course; ``--trials N`` plays N walks of 60 s.

Tree::

    Person following (sequence with memory)
      Tilt the camera to register  (once)
      Register the person          (RUNNING, the car still, until measured; then a beep)
      Tilt the camera to follow    (once)
      Follow the person            (RUNNING; stops when lost or too close)

A robot without servos keeps its camera where it is: the tree registers and follows with the camera model at the
registration's tilt.
"""

from __future__ import annotations

import py_trees

from roverbt.actions.body.config import RULE_OPTION_HELP, RULES, PersonFollowingConfig
from roverbt.actions.body.following import FollowPerson, RegisterPerson
from roverbt.actions.servos import MoveServos
from roverbt.common.camera_tilt import tilted
from roverbt.modes import BuildContext, ModeSpec, RunOption
from roverbt.perception.body.distance import PersonDistance


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config: PersonFollowingConfig = ctx.config.person_following
    ranger = PersonDistance(config.register_frames)
    register_camera = tilted(ctx.config.camera, config.register_servo_position)
    # A robot without servos keeps its camera where it is: assumed at the registration's tilt throughout.
    no_servos = ctx.robot.servos is None
    follow_camera = register_camera if no_servos else tilted(ctx.config.camera, config.camera_servo_position)
    register = RegisterPerson(ctx.robot, ctx.clock, config, register_camera, ranger)
    follow = FollowPerson(ctx.robot, ctx.clock, config, follow_camera, ranger)
    children: list[py_trees.behaviour.Behaviour] = [register, follow] if no_servos else [
        MoveServos(ctx.robot, ctx.clock, {config.camera_servo: config.register_servo_position},
                   config.camera_servo_s, "Tilt the camera to register"),
        register,
        MoveServos(ctx.robot, ctx.clock, {config.camera_servo: config.camera_servo_position},
                   config.camera_servo_s, "Tilt the camera to follow"),
        follow,
    ]
    return py_trees.composites.Sequence("Person following", memory=True, children=children)


MODE = ModeSpec(
    name="person-following",
    description="registers a person's size, then keeps a set distance from them and faces them; stops when they are "
                "lost or too close",
    build=build,
    config=PersonFollowingConfig,
    workers=("body-pose",),
    devices=("chassis", "camera"),
    stall_s=None,  # the car waits for a person by design
    options=(RunOption("--rule", RULE_OPTION_HELP, choices=RULES, config_field="rule"),),
    trials="roverbt.tools.body_trials.following:run",
    world="people",
)
