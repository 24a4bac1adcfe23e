"""Fall alarm: judging pose frames fallen in blocks, and the alarm (buzzer and rocking) once per fall.

:class:`JudgeFalls` judges each new pose frame with a person (the vendor's rule or ours, see
:class:`~roverbt.actions.body.config.FallAlarmConfig`) and votes in non-overlapping blocks: a block with
``fallen_frames`` or more fallen frames raises the alarm once and latches it; a later block with at most
``rearm_frames`` fallen frames re-arms it. Frames that come while the alarm is on are dropped, as the vendor's
script drops them. :class:`SoundAlarmAndRock` sounds the alarm's pattern while it rocks the car.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import py_trees
from py_trees.common import Access, Status

from roverbt.actions.body import keys as body_keys
from roverbt.actions.body.config import FallAlarmConfig
from roverbt.actions.body.pose_frames import NewFrames
from roverbt.common import keys
from roverbt.common.camera_model import CameraModel
from roverbt.common.clock import Clock
from roverbt.common.stamped import Stamped
from roverbt.hardware.robot import Robot
from roverbt.perception.body.blocks import BlockCounter
from roverbt.perception.body.fall import ours_fallen, vendor_fallen
from roverbt.perception.human.results import PoseLandmarks


@dataclass(frozen=True)
class FallWatch:
    """The fall alarm's state.

    Attributes:
        rule: ``vendor`` or ``ours``.
        fallen: the latest judged frame's verdict (None before the first).
        block: (fallen frames, frames) of the block so far.
        alarmed: the alarm has been raised and not re-armed since.
        alarms: alarms raised so far.
        rearms: re-arms so far.
        dropped: frames dropped while an alarm was on.
    """

    rule: str
    fallen: bool | None = None
    block: tuple[int, int] = (0, 0)
    alarmed: bool = False
    alarms: int = 0
    rearms: int = 0
    dropped: int = 0

    def summary(self) -> dict[str, object]:
        return {"rule": self.rule, "fallen": self.fallen, "block": list(self.block), "alarmed": self.alarmed,
                "alarms": self.alarms, "rearms": self.rearms}


def frame_fallen(pose: PoseLandmarks, config: FallAlarmConfig, camera: CameraModel) -> bool:
    """One frame's verdict by the configured rule."""
    if config.rule == "vendor":
        return vendor_fallen(pose.points_px, pose.image_size[1], config.vendor_margin_px)
    return ours_fallen(pose, camera, config.axis_deg, config.max_hip_height_m)


class JudgeFalls(py_trees.behaviour.Behaviour):
    """Judges each new pose frame and writes ``/body/fall`` every tick; always SUCCESS (it moves nothing).

    Args:
        config: the mode's settings.
        camera: the camera model at the mode's camera tilt (our rule reads the hips' height from it).
        clock: the run's clock.
    """

    def __init__(self, config: FallAlarmConfig, camera: CameraModel, clock: Clock, name: str = "Judge falls") -> None:
        super().__init__(name)
        self.config, self.camera = config, camera
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.POSE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.ALARMS_DONE.path, access=Access.READ)
        self.bb.register_key(key=body_keys.FALL.path, access=Access.WRITE)
        self.frames = NewFrames(self.bb, keys.POSE, clock)
        self.block = BlockCounter(config.block_frames)
        self.watch = FallWatch(config.rule)

    def update(self) -> Status:
        obs = self.frames.next()
        w = self.watch
        if obs is not None and obs.value is not None:
            done = keys.read(self.bb, body_keys.ALARMS_DONE)
            if w.alarms > (0 if done is None else done.value):
                w = FallWatch(w.rule, w.fallen, (0, 0), w.alarmed, w.alarms, w.rearms, w.dropped + 1)
            else:
                w = self._judge(w, frame_fallen(obs.value, self.config, self.camera))
        self.watch = w
        self.bb.set(body_keys.FALL.path, Stamped(w, self.frames.stamp or 0.0), overwrite=True)
        self.feedback_message = (f"{'alarmed' if w.alarmed else 'armed'}; block {w.block[0]}/{w.block[1]} fallen; "
                                 f"{w.alarms} alarm(s)")
        return Status.SUCCESS

    def _judge(self, w: FallWatch, fallen: bool) -> FallWatch:
        counts = self.block.add(fallen)
        if counts is None:
            return FallWatch(w.rule, fallen, (self.block.counts[0], self.block.frames), w.alarmed, w.alarms, w.rearms,
                             w.dropped)
        (n,) = counts
        alarmed, alarms, rearms = w.alarmed, w.alarms, w.rearms
        if n >= self.config.fallen_frames and not alarmed:
            alarmed, alarms = True, alarms + 1
        elif n <= self.config.rearm_frames and alarmed:
            alarmed, rearms = False, rearms + 1
        return FallWatch(w.rule, fallen, (0, 0), alarmed, alarms, rearms, w.dropped)


class SoundAlarmAndRock(py_trees.behaviour.Behaviour):
    """The alarm: the buzzer's pattern (``alarm_hz``, ``alarm_on_s`` on, ``alarm_off_s`` off) while the car rocks
    ``rocks`` times (``rock_speed_m_s`` forward for ``rock_half_s``, then backwards); RUNNING until the last rock,
    then the car stops, ``/body/alarms_done`` counts it and it answers SUCCESS. Preempted, it stops the car and
    silences the buzzer.
    """

    def __init__(self, robot: Robot, clock: Clock, config: FallAlarmConfig, name: str = "Alarm and rock") -> None:
        super().__init__(name)
        self.robot, self.clock, self.config = robot, clock, config
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=body_keys.ALARMS_DONE.path, access=Access.WRITE)
        self.bb.register_key(key=body_keys.FALL.path, access=Access.READ)
        self._t0 = 0.0

    def initialise(self) -> None:
        c = self.config
        self._t0 = self.clock.now()
        period = c.alarm_on_s + c.alarm_off_s
        self.robot.sound(self, c.alarm_hz, c.alarm_on_s, c.alarm_off_s, max(1, math.ceil(c.alarm_s / period - 1e-9)))

    def update(self) -> Status:
        c = self.config
        elapsed = self.clock.now() - self._t0
        half = int(elapsed / c.rock_half_s + 1e-9)
        if half < 2 * c.rocks:
            self.robot.drive(self, c.rock_speed_m_s if half % 2 == 0 else -c.rock_speed_m_s, 0.0, 0.0)
            self.feedback_message = f"rock {half // 2 + 1}/{c.rocks} {'forward' if half % 2 == 0 else 'back'}"
            return Status.RUNNING
        self.robot.stop(self)
        alarms = self.bb.get(body_keys.FALL.path).value.alarms
        self.bb.set(body_keys.ALARMS_DONE.path, Stamped(alarms, self.clock.now()), overwrite=True)
        self.feedback_message = "alarm done"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.robot.release(self)
