"""``fall-alarm``: the car watches a person and sounds the alarm when they fall.

Each new pose frame with a person is judged fallen or not (``--rule vendor``: where the landmarks are in the
image; ``--rule ours``: how the body lies, whatever its place in the image) and voted in blocks of three: a fallen
block raises the alarm once (the buzzer at 1000 Hz, 0.1 s on and off, while the car rocks five times) and latches
it; a block with the person up again re-arms it with one beep (see :mod:`roverbt.actions.body.fall`). A robot with
servos first raises its camera to see a standing person. In the simulator the mode runs on the ``people`` course;
``--trials N`` plays N scripted falls and N things that are not falls.

Tree::

    Fall alarm (sequence)
      Raise the camera            (once)
      Judge falls                 (each new pose frame -> /body/fall)
      Respond (selector)
        Alarm (sequence): A fall to alarm? -> Alarm and rock
        Beep on re-arm
        Stand still
"""

from __future__ import annotations

import py_trees

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.beeps import BeepOnEach, count_of
from roverbt.actions.body.config import RULE_OPTION_HELP, RULES, FallAlarmConfig
from roverbt.actions.body.fall import JudgeFalls, SoundAlarmAndRock
from roverbt.actions.chassis import StopChassis
from roverbt.actions.servos import with_camera_raised
from roverbt.common.camera_model import CameraModel
from roverbt.common.camera_tilt import tilted
from roverbt.common.clock import Clock
from roverbt.conditions.body import AlarmOwed
from roverbt.hardware.robot import Robot
from roverbt.modes import BuildContext, ModeSpec, RunOption


def create_fall_alarm_subtree(robot: Robot, clock: Clock, config: FallAlarmConfig,
                              camera: CameraModel) -> py_trees.behaviour.Behaviour:
    """Judging falls and responding: the alarm first, then the re-arm beep, else standing still."""
    judge = JudgeFalls(config, camera, clock)
    respond = py_trees.composites.Selector("Respond", memory=False, children=[
        py_trees.composites.Sequence("Alarm", memory=False,
                                     children=[AlarmOwed(), SoundAlarmAndRock(robot, clock, config)]),
        BeepOnEach(robot, count_of(body_keys.FALL, "rearms"), config.rearm_hz, config.rearm_s, "Beep on re-arm"),
        StopChassis(robot, "Stand still"),
    ])
    return py_trees.composites.Sequence("Judge and respond", memory=False, children=[judge, respond])


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config: FallAlarmConfig = ctx.config.fall_alarm
    camera = tilted(ctx.config.camera, config.camera_servo_position)
    tree = create_fall_alarm_subtree(ctx.robot, ctx.clock, config, camera)
    return with_camera_raised(ctx.robot, ctx.clock, config.camera_servo, config.camera_servo_position,
                              config.camera_servo_s, tree, "Fall alarm")


MODE = ModeSpec(
    name="fall-alarm",
    description="watches a person; a fall sounds the buzzer and rocks the car (once, until they are up again)",
    build=build,
    config=FallAlarmConfig,
    workers=("body-pose",),
    devices=("chassis", "buzzer", "camera"),
    stall_s=None,  # the car stands still by design
    options=(RunOption("--rule", RULE_OPTION_HELP, choices=RULES, config_field="rule"),),
    trials="roverbt.tools.body_trials.falls:run",
    world="people",
)
