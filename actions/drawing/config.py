"""Fingertip drawing's settings (the ``fingertip_drawing`` section of the configuration)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FingertipDrawingConfig:
    """Fingertip drawing (the vendor course's fingertip trajectory lesson).

    Attributes:
        start_frames: "one" held for more than this many consecutive hand frames puts the pen down (from idle:
            a new, cleared drawing; after "two" lifted it: a new stroke of the same drawing).
        min_move_px: the index fingertip is added to the stroke once it is this far from the stroke's last point.
        line_px: stroke width in the saved drawing and the live picture.
    """

    start_frames: int = 5
    min_move_px: float = 5.0
    line_px: int = 4

    def __post_init__(self) -> None:
        if self.start_frames < 0:
            raise ValueError("fingertip_drawing.start_frames must be 0 or more")
        if self.min_move_px < 0:
            raise ValueError("fingertip_drawing.min_move_px must be 0 or more")
