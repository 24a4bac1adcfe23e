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
        camera_servo: the bus servo that tilts the camera (4 on the vendor's arm).
        camera_servo_position: where the tree first moves that servo, when the robot has servos: 412 is the
            vendor's posture for these lessons, which raises the camera from the road (250) to show a standing
            person (whole from about 1.7 m; a raised hand from about 1.9 m). Without servos (``--camera``, backend
            ``none``) the step is skipped.
        camera_servo_s: how long that move takes; the drawing starts once it has passed.
    """

    start_frames: int = 5
    min_move_px: float = 5.0
    line_px: int = 4
    camera_servo: int = 4
    camera_servo_position: int = 412
    camera_servo_s: float = 0.5

    def __post_init__(self) -> None:
        if self.start_frames < 0:
            raise ValueError("fingertip_drawing.start_frames must be 0 or more")
        if self.min_move_px < 0:
            raise ValueError("fingertip_drawing.min_move_px must be 0 or more")
        if not 1 <= self.camera_servo <= 255:
            raise ValueError("fingertip_drawing.camera_servo must be a servo id 1..255")
        if not 0 <= self.camera_servo_position <= 1000:
            raise ValueError("fingertip_drawing.camera_servo_position must lie in 0..1000")
        if not self.camera_servo_s >= 0:
            raise ValueError("fingertip_drawing.camera_servo_s must be 0 or more")
