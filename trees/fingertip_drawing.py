"""``fingertip-drawing``: the robot stays still while the index fingertip draws, by hand gestures.

"one" held starts a drawing, the fingertip traces it, "two" lifts the pen, "five" clears it (see
:mod:`roverbt.actions.drawing.trail`). ``--save FILE`` writes the drawing when the run ends.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import py_trees

from roverbt.actions.chassis import StopChassis
from roverbt.actions.drawing.config import FingertipDrawingConfig
from roverbt.actions.drawing.trail import TraceFingertip, Trail, draw_trail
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
    return py_trees.composites.Sequence("Fingertip drawing", memory=False, children=[
        tracer, StopChassis(ctx.robot, "Stay still")])


MODE = ModeSpec(
    name="fingertip-drawing",
    description="the robot stays still; 'one' starts drawing with the index fingertip, 'two' lifts, 'five' clears",
    build=build,
    config=FingertipDrawingConfig,
    workers=("hands",),
    devices=("chassis", "camera"),
    options=(RunOption("--save", "write the drawing to FILE (PNG) when the run ends", metavar="FILE"),),
)
