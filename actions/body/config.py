"""Settings of the modes a person's body drives (the ``fall_alarm``, ``posture_control``, ``clothing_control`` and
``person_following`` sections of the configuration).

Every mode first raises the camera (bus servo ``camera_servo`` to ``camera_servo_position``) to see a standing
person; the camera model the rules use is the configured one at that tilt.
"""

from __future__ import annotations

from dataclasses import dataclass

from roverbt.common.camera_tilt import CAMERA_TILT_SERVO, FOLLOW_VIEW_POSITION, PERSON_VIEW_POSITION

RULES = ("vendor", "ours")
RULE_OPTION_HELP = ("the mode's rule: vendor (the vendor course's) or ours (see the mode's section in "
                    "`roverbt config`; default from the config)")


def _check_camera(section: str, servo: int, position: int, seconds: float) -> None:
    if not 1 <= servo <= 255:
        raise ValueError(f"{section}.camera_servo must be a servo id 1..255")
    if not 0 <= position <= 1000:
        raise ValueError(f"{section}.camera_servo_position must lie in 0..1000")
    if not seconds >= 0:
        raise ValueError(f"{section}.camera_servo_s must be 0 or more")


def _check_rule(section: str, rule: str) -> None:
    if rule not in RULES:
        raise ValueError(f"{section}.rule must be one of {', '.join(RULES)}, not {rule!r}")


def _check_positive(section: str, **values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise ValueError(f"{section}.{name} must be > 0")


@dataclass(frozen=True)
class FallAlarmConfig:
    """Fall alarm (the vendor course's fall detection lesson).

    Attributes:
        rule: how a frame is judged fallen. ``vendor``: the mean image row of all 33 landmarks lies lower than
            ``vendor_margin_px`` above the frame's bottom edge (it depends on where the person is in the image).
            ``ours``: the body's axis (hips to shoulders, in MediaPipe's metric landmarks, corrected for the
            camera's tilt) leans more than ``axis_deg`` from upright and the hips are lower than
            ``max_hip_height_m`` above the floor (from the camera model; unknown when the feet are out of view).
        vendor_margin_px: the vendor rule's margin (120 px: 240 at its 360-row camera).
        axis_deg, max_hip_height_m: our rule's limits.
        block_frames: pose frames are judged in non-overlapping blocks of this many ...
        fallen_frames: ... and a block with at least this many fallen frames raises the alarm (once: it stays
            latched); a block with at most ``rearm_frames`` fallen frames re-arms it with one beep.
        rearm_frames: see ``fallen_frames``.
        skip_missing: ours only: frames without a person do not count towards a block (the vendor's blocks count
            only frames with a person too: it judges nothing without one).
        alarm_hz, alarm_on_s, alarm_off_s: the alarm's tone and its on and off times (repeated while the car rocks).
        rock_speed_m_s, rock_half_s, rocks: the alarm rocks the car ``rocks`` times: ``rock_speed_m_s`` forward
            for ``rock_half_s``, then as long backwards.
        rearm_hz, rearm_s: the re-arm beep.
        camera_servo, camera_servo_position, camera_servo_s: the camera's tilt servo, where the mode first moves
            it (the posture that shows a standing person) and how long that takes.
    """

    rule: str = "vendor"
    vendor_margin_px: float = 120.0
    axis_deg: float = 60.0
    max_hip_height_m: float = 0.45
    block_frames: int = 3
    fallen_frames: int = 2
    rearm_frames: int = 1
    alarm_hz: float = 1000.0
    alarm_on_s: float = 0.1
    alarm_off_s: float = 0.1
    rock_speed_m_s: float = 0.2
    rock_half_s: float = 0.2
    rocks: int = 5
    rearm_hz: float = 1900.0
    rearm_s: float = 0.2
    camera_servo: int = CAMERA_TILT_SERVO
    camera_servo_position: int = PERSON_VIEW_POSITION
    camera_servo_s: float = 0.5

    def __post_init__(self) -> None:
        _check_rule("fall_alarm", self.rule)
        _check_camera("fall_alarm", self.camera_servo, self.camera_servo_position, self.camera_servo_s)
        if not 1 <= self.fallen_frames <= self.block_frames:
            raise ValueError("fall_alarm.fallen_frames must lie in 1..block_frames")
        if not 0 <= self.rearm_frames < self.fallen_frames:
            raise ValueError("fall_alarm.rearm_frames must lie in 0..fallen_frames - 1")
        if self.rocks < 0:
            raise ValueError("fall_alarm.rocks must be 0 or more")
        _check_positive("fall_alarm", alarm_hz=self.alarm_hz, alarm_on_s=self.alarm_on_s, rearm_hz=self.rearm_hz,
                        rearm_s=self.rearm_s, rock_half_s=self.rock_half_s, axis_deg=self.axis_deg,
                        max_hip_height_m=self.max_hip_height_m)

    @property
    def alarm_s(self) -> float:
        """How long the alarm lasts: the rocking's time."""
        return 2 * self.rock_half_s * self.rocks


@dataclass(frozen=True)
class PostureControlConfig:
    """Posture control (the vendor course's posture control lesson): a raised limb moves the car.

    Attributes:
        rule: ``vendor``: the vendor's distance ratios, the limbs as the pose model names them. ``ours``: the
            model's left/right swaps undone first (the person faces the car, so their left side lies to the
            image's right; a swapped frame would move the car the wrong way), the arms by the vendor's ratio, a leg
            raised when its foot is off the floor (the vendor's leg ratio misses knees raised towards the camera).
        block_frames: pose frames are judged in non-overlapping blocks of this many; a limb fires when it is
            raised in at least ``raised_frames`` of a block (priority: left arm, right arm, left leg, right leg;
            left and right as MediaPipe names them, the person's own).
        raised_frames: see ``block_frames``.
        down_frames: after a move the mode is latched until a block in which the limb that fired is raised in at
            most this many frames; then one beep re-arms it.
        strafe_m_s, strafe_s: Mecanum arms: sideways (left arm: to the car's right) at this speed for this long.
        turn_rad_s, turn_s: tank arms: turning (left arm: clockwise) at this rate for this long.
        leg_m_s, leg_s: legs, every chassis: forwards (left leg) or backwards (right leg).
        ackermann_turn_m_s, ackermann_turn_s: Ackermann arms: a drive at full lock (left arm: to the right) at
            this speed for this long (the defaults: about one full circle, which brings the car back facing the
            person; the vendor's script turns for 11-12 s).
        rearm_hz, rearm_s: the re-arm beep.
        camera_servo, camera_servo_position, camera_servo_s: as in ``fall_alarm``.
    """

    rule: str = "vendor"
    block_frames: int = 4
    raised_frames: int = 3
    down_frames: int = 1
    strafe_m_s: float = 0.3
    strafe_s: float = 1.0
    turn_rad_s: float = 0.5
    turn_s: float = 1.0
    leg_m_s: float = 0.3
    leg_s: float = 1.0
    ackermann_turn_m_s: float = 0.15
    ackermann_turn_s: float = 11.9
    rearm_hz: float = 1900.0
    rearm_s: float = 0.2
    camera_servo: int = CAMERA_TILT_SERVO
    camera_servo_position: int = PERSON_VIEW_POSITION
    camera_servo_s: float = 0.5

    def __post_init__(self) -> None:
        check_posture("posture_control", self)


def check_posture(section: str, c: PostureControlConfig | ClothingControlConfig) -> None:
    """Raises ValueError naming the first posture setting of ``section`` that cannot be used."""
    _check_rule(section, c.rule)
    _check_camera(section, c.camera_servo, c.camera_servo_position, c.camera_servo_s)
    if not 1 <= c.raised_frames <= c.block_frames:
        raise ValueError(f"{section}.raised_frames must lie in 1..block_frames")
    if not 0 <= c.down_frames < c.raised_frames:
        raise ValueError(f"{section}.down_frames must lie in 0..raised_frames - 1")
    _check_positive(section, strafe_m_s=c.strafe_m_s, strafe_s=c.strafe_s, turn_rad_s=c.turn_rad_s, turn_s=c.turn_s,
                    leg_m_s=c.leg_m_s, leg_s=c.leg_s, ackermann_turn_m_s=c.ackermann_turn_m_s,
                    ackermann_turn_s=c.ackermann_turn_s, rearm_hz=c.rearm_hz, rearm_s=c.rearm_s)


@dataclass(frozen=True)
class ClothingControlConfig(PostureControlConfig):
    """Clothing-colour control (the vendor course's posture and RGB lesson): hands on the hips calibrate the
    person's shirt colour; afterwards only a person in that colour moves the car, with posture control's rules
    (the settings of ``posture_control`` repeated here, same defaults).

    Attributes:
        rule: ``vendor``: hands on hips by the signed elbow and shoulder angles (which fail when the model swaps
            the person's left and right), the colour of a 2x2 patch at the torso's centre matched by the sum of
            absolute RGB differences (which fails when the light changes), the limbs as the model names them.
            ``ours``: a hands-on-hips test that survives a swap, the shirt's median colour matched by chromaticity
            and a gain-tolerant lightness, the limbs with swaps undone (as ``posture_control``'s ``ours``).
        calibrate_frames: more than this many hands-on-hips frames in a row start a calibration (the colour is
            then locked with a beep) ...
        end_frames: ... and more than this many frames without it end it: control starts.
        colour_samples: the locked colour is the mean of this many latest samples.
        vendor_tolerance: the vendor rule's colour tolerance (sum of absolute RGB differences).
        tolerance: our rule's colour tolerance (see :func:`roverbt.perception.body.clothing.colour_distance`).
        calibrate_hz, calibrate_s: the calibration beep.
    """

    calibrate_frames: int = 5
    end_frames: int = 5
    colour_samples: int = 3
    vendor_tolerance: float = 50.0
    tolerance: float = 1.0
    calibrate_hz: float = 1900.0
    calibrate_s: float = 0.2

    def __post_init__(self) -> None:
        check_posture("clothing_control", self)
        if self.calibrate_frames < 0 or self.end_frames < 0:
            raise ValueError("clothing_control.calibrate_frames and end_frames must be 0 or more")
        if self.colour_samples < 1:
            raise ValueError("clothing_control.colour_samples must be 1 or more")
        _check_positive("clothing_control", vendor_tolerance=self.vendor_tolerance, tolerance=self.tolerance,
                        calibrate_hz=self.calibrate_hz, calibrate_s=self.calibrate_s)


@dataclass(frozen=True)
class PersonFollowingConfig:
    """Person following (the vendor course's body tracking lesson), on the pose instead of a box and depth.

    Attributes:
        rule: both rules range by the torso's size in the image, scaled by the registration (below). ``ours``:
            the distance filtered, the speed the person's own plus a share of the distance error, limited in speed
            and acceleration; turning proportional to the bearing (an Ackermann car steers). ``vendor``: the
            vendor's law: nothing within ``vendor_dead_band_m`` of the set-point, else ``vx = 0.1 x error in cm``
            limited to ``vendor_max_m_s`` (in effect full speed or nothing), and ``wz = 0.002 x (image centre -
            body centre, px)`` within +-0.8 when more than 30 px off centre.
        set_point_m: the distance to keep from the camera to the person.
        register_servo_position: before following, the mode tilts the camera here (14 degrees up by default) and,
            the car still, measures the person's torso from where their feet stand (see
            :mod:`roverbt.perception.body.distance`) while they stand still, feet and face in view (about 2 to
            3 m away; nearer, it first backs away slowly while ``back_off`` is set); then it tilts the camera to
            ``camera_servo_position`` (23 degrees up: the head stays in view to about 1.2 m) and ranges by the
            torso.
        register_frames: how many still frames the registration measures (their median is the torso).
        registered_hz, registered_s: the beep that says the person is registered.
        safety_m: closer than this, the car stops (and backs off with ``ours`` only when ``back_off`` is set).
        back_off: ours: back away (at most ``max_speed_m_s``) while the person is nearer than the set-point; and,
            registering, from a person too near to be seen whole.
        lost_s: no frame with the person for this long stops the car (as does a frame in which the pose model
            found nobody).
        kp_distance: ours: forward speed per metre of distance error, 1/s.
        kp_bearing: ours: turn rate per radian of bearing, 1/s.
        max_speed_m_s, max_accel_m_s2: ours: speed and acceleration limits.
        max_turn_rad_s: ours: turn-rate limit.
        vendor_dead_band_m, vendor_max_m_s: see ``rule``.
        camera_servo, camera_servo_position, camera_servo_s: as in ``fall_alarm`` (the position while following).
    """

    rule: str = "ours"
    set_point_m: float = 1.5
    register_servo_position: int = PERSON_VIEW_POSITION
    register_frames: int = 10
    registered_hz: float = 1900.0
    registered_s: float = 0.2
    safety_m: float = 0.9
    back_off: bool = True
    lost_s: float = 0.15
    kp_distance: float = 0.9
    kp_bearing: float = 1.6
    max_speed_m_s: float = 0.4
    max_accel_m_s2: float = 0.8
    max_turn_rad_s: float = 1.0
    vendor_dead_band_m: float = 0.15
    vendor_max_m_s: float = 0.4
    camera_servo: int = CAMERA_TILT_SERVO
    camera_servo_position: int = FOLLOW_VIEW_POSITION
    camera_servo_s: float = 0.5

    def __post_init__(self) -> None:
        _check_rule("person_following", self.rule)
        _check_camera("person_following", self.camera_servo, self.camera_servo_position, self.camera_servo_s)
        if not 0 <= self.register_servo_position <= 1000:
            raise ValueError("person_following.register_servo_position must lie in 0..1000")
        if self.register_frames < 1:
            raise ValueError("person_following.register_frames must be 1 or more")
        _check_positive("person_following", registered_hz=self.registered_hz, registered_s=self.registered_s)
        _check_positive("person_following", set_point_m=self.set_point_m, safety_m=self.safety_m,
                        lost_s=self.lost_s, kp_distance=self.kp_distance, kp_bearing=self.kp_bearing,
                        max_speed_m_s=self.max_speed_m_s, max_accel_m_s2=self.max_accel_m_s2,
                        max_turn_rad_s=self.max_turn_rad_s, vendor_max_m_s=self.vendor_max_m_s)
        if self.safety_m >= self.set_point_m:
            raise ValueError("person_following.safety_m must be less than set_point_m")
