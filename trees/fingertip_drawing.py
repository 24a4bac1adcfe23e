"""``fingertip-drawing``: the robot stays still while the index fingertip draws, by hand gestures.

"one" held starts a drawing, the fingertip traces it, "two" lifts the pen, "five" clears it (see
:mod:`roverbt.actions.drawing.trail`). ``--save FILE`` writes the drawing when the run ends.

A robot with servos first raises its camera (``fingertip_drawing.camera_servo_position``, the posture that shows a
standing person) and starts tracing once the move has had its time; without servos (``--camera``: backend
``none``) the tree starts tracing at once. In the simulator the mode runs on the ``people`` course, where a
scripted person draws in the air with an open hand.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import py_trees

from roverbt.actions.chassis import StopChassis
from roverbt.actions.drawing.config import FingertipDrawingConfig
from roverbt.actions.drawing.trail import TraceFingertip, Trail, draw_trail
from roverbt.actions.servos import MoveServos
from roverbt.modes import BuildContext, ModeOptionError, ModeSpec, RunOption


class DrawingFile:
    """Writes the latest drawing to ``path`` when the session closes (a session service)."""

    def __init__(self, path: str, tracer: TraceFingertip, line_px: int) -> None:
        self.path, self.tracer, self.line_px = Path(path), tracer, line_px
        if not self.path.parent.is_dir():
            raise ModeOptionError(f"--save {path}: no folder {self.path.parent}")
        if self.path.suffix.lower() not in (".png", ".jpg", ".jpeg", ".bmp"):
            raise ModeOptionError(f"--save {path}: give a .png, .jpg or .bmp file")

    def close(self) -> None:
        trail: Trail = self.tracer.trail
        image = draw_trail(trail, line_px=self.line_px)
        if not cv2.imwrite(str(self.path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {self.path}")


def build(ctx: BuildContext) -> py_trees.behaviour.Behaviour:
    config = ctx.config.fingertip_drawing
    tracer = TraceFingertip(config)
    save = ctx.options.get("save")
    if save:
        ctx.services.get("drawing-file", lambda: DrawingFile(save, tracer, config.line_px))
    children: list[py_trees.behaviour.Behaviour] = [tracer, StopChassis(ctx.robot, "Stay still")]
    if ctx.robot.servos is not None:
        children.insert(0, MoveServos(ctx.robot, ctx.clock, {config.camera_servo: config.camera_servo_position},
                                      config.camera_servo_s, "Raise the camera"))
    return py_trees.composites.Sequence("Fingertip drawing", memory=False, children=children)


MODE = ModeSpec(
    name="fingertip-drawing",
    description="the robot stays still; 'one' starts drawing with the index fingertip, 'two' lifts, 'five' clears",
    build=build,
    config=FingertipDrawingConfig,
    workers=("hands",),
    devices=("chassis", "camera"),
    stall_s=None,  # the robot stands still by design: a run lasts until its limit
    options=(RunOption("--save", "write the drawing to FILE (PNG) when the run ends", metavar="FILE"),),
    world="people",
)
