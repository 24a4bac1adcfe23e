"""The camera's posture: bus servo 4 of the arm tilts the camera, and the pitch follows from its position.

In the arm's self-driving posture servo 4 stands at :data:`CAMERA_DRIVING_POSITION` and the camera looks down at
the road with the configured :class:`~roverbt.common.camera_model.CameraModel` pitch. A bus servo's 1000 steps
cover about 240 degrees, and a larger position raises the camera towards level. The modes that watch people
raise it to :data:`PERSON_VIEW_POSITION`: from 0.32 m up the camera then pitches about 14 degrees up, and a
standing person 1.7 m tall is seen whole from about 1.7 m to beyond 3 m. Person following, once it has measured
the person there, raises it further to :data:`FOLLOW_VIEW_POSITION` (about 23 degrees up): the feet leave the
view, and the head of a person 1.9 m tall stays in it to about 1.3 m.
"""

from __future__ import annotations

from dataclasses import replace

from roverbt.common.camera_model import CameraModel

CAMERA_TILT_SERVO = 4
CAMERA_DRIVING_POSITION = 250
CAMERA_DEG_PER_STEP = 0.24
PERSON_VIEW_POSITION = 412
FOLLOW_VIEW_POSITION = 450
# The pitch is held within what a camera above a ground plane (not upside down) covers.
CAMERA_PITCH_LIMITS_DEG = (-60.0, 85.0)


def camera_pitch_deg(tilt_position: float, driving_pitch_deg: float) -> float:
    """The camera's pitch (degrees down from level) with the tilt servo at ``tilt_position``."""
    pitch = driving_pitch_deg - (tilt_position - CAMERA_DRIVING_POSITION) * CAMERA_DEG_PER_STEP
    lo, hi = CAMERA_PITCH_LIMITS_DEG
    return min(hi, max(lo, pitch))


def tilted(camera: CameraModel, tilt_position: float) -> CameraModel:
    """``camera`` (whose pitch is the driving posture's) with the tilt servo at ``tilt_position``."""
    return replace(camera, pitch_deg=camera_pitch_deg(tilt_position, camera.pitch_deg))
