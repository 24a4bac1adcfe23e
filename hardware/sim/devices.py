"""Simulated devices beside the chassis: odometry, buzzer, bus servos, battery and IMU.

Every device runs on the simulator's clock (a ``now`` callable, e.g. a :class:`SimCar`'s sim time), never on
the wall clock, so a lockstep run gives the same record every time.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from numbers import Integral

from roverbt.common.camera_tilt import (  # noqa: F401 - the sim's camera posture, re-exported
    CAMERA_DEG_PER_STEP,
    CAMERA_DRIVING_POSITION,
    CAMERA_PITCH_LIMITS_DEG,
    CAMERA_TILT_SERVO,
    camera_pitch_deg,
)
from roverbt.hardware.protocols import ImuReading

# The arm's self-driving posture (servo id, position): where the servos start before any move.
DRIVING_POSTURE: tuple[tuple[int, int], ...] = ((10, 500), (5, 500), (4, 250), (3, 0), (2, 750), (1, 500))

SERVO_POSITION_RANGE = (0, 1000)
SERVO_ID_RANGE = (1, 255)

GRAVITY_M_S2 = 9.81

# Battery: a 3S LiPo pack, charged to 12.3 V at the start of a run. It discharges linearly with the distance
# driven (the motors' share) and with the time the board has been on (computer and sensors), and while the
# car moves its motors' current drops the terminal voltage in proportion to the speed (the pack's internal
# resistance; it recovers when the car stops). Never below the pack's 3.0 V/cell floor; voltage() reports
# whole millivolts like the board.
BATTERY_FULL_V = 12.3
BATTERY_EMPTY_V = 9.0
BATTERY_SAG_V_PER_M = 0.001  # about 1 V per km driven
BATTERY_SAG_V_PER_S = 0.0002  # about 0.7 V per hour switched on
BATTERY_LOAD_V_PER_M_S = 0.25  # about 0.15 V at 0.6 m/s


def _whole(value: object) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


class SimOdometry:
    """Odometry over a pose source (e.g. the :class:`SimCar`'s integrated wheel odometry)."""

    def __init__(self, source: Callable[[], tuple[float, float, float]]) -> None:
        self._source = source

    def pose(self) -> tuple[float, float, float]:
        x, y, yaw = self._source()
        return float(x), float(y), float(yaw)


@dataclass(frozen=True)
class Beep:
    """One tone: starts at sim time ``t`` and lasts ``duration_s``."""

    t: float
    frequency_hz: float
    duration_s: float

    @property
    def end(self) -> float:
        return self.t + self.duration_s


class SimBuzzer:
    """The buzzer, recording its tones on the sim clock ``now``.

    ``sound(f, on, off, repeat)`` at time t0 schedules ``repeat`` beeps of ``on`` seconds at t0, t0 + (on + off),
    t0 + 2 (on + off), ... A later ``sound`` or ``off()`` at time t cuts the pattern: the beeps that would start
    at or after t are dropped and the one sounding at t ends at t.

    ``beeps`` is the record of every beep sounded or still scheduled by the calls made so far (so a pattern is
    listed whole as soon as it starts, and shortened when it is cut); ``beeps_until(t)`` is the part of it
    started by time t.
    """

    def __init__(self, now: Callable[[], float]) -> None:
        self._now = now
        self._lock = threading.Lock()
        self._beeps: list[Beep] = []

    def sound(self, frequency_hz: float, on_s: float, off_s: float = 0.0, repeat: int = 1) -> None:
        if not (math.isfinite(frequency_hz) and frequency_hz > 0):
            raise ValueError(f"buzzer frequency must be > 0 Hz, got {frequency_hz!r}")
        if not (math.isfinite(on_s) and on_s > 0):
            raise ValueError(f"buzzer on_s must be > 0 s, got {on_s!r}")
        if not (math.isfinite(off_s) and off_s >= 0):
            raise ValueError(f"buzzer off_s must be >= 0 s, got {off_s!r}")
        if not _whole(repeat) or repeat < 1:
            raise ValueError(f"buzzer repeat must be a whole number >= 1, got {repeat!r}")
        with self._lock:
            t0 = float(self._now())
            self._cut(t0)
            period = on_s + off_s
            self._beeps.extend(Beep(t0 + i * period, float(frequency_hz), float(on_s)) for i in range(int(repeat)))

    def off(self) -> None:
        with self._lock:
            self._cut(float(self._now()))

    def _cut(self, t: float) -> None:
        kept = [b for b in self._beeps if b.t < t]
        self._beeps = [Beep(b.t, b.frequency_hz, t - b.t) if b.end > t else b for b in kept]

    @property
    def beeps(self) -> list[Beep]:
        with self._lock:
            return list(self._beeps)

    def beeps_until(self, t: float) -> list[Beep]:
        """The beeps started at or before ``t`` (one still sounding at ``t`` is listed with its full length)."""
        with self._lock:
            return [b for b in self._beeps if b.t <= t]

    def sounding(self, t: float | None = None) -> float | None:
        """The frequency sounding at time ``t`` (default: now), or None in silence."""
        t = float(self._now()) if t is None else t
        with self._lock:
            for b in self._beeps:
                if b.t <= t < b.end:
                    return b.frequency_hz
        return None


@dataclass(frozen=True)
class ServoMove:
    """One move command: at sim time ``t``, these servos towards these positions over ``duration_s``."""

    t: float
    positions: dict[int, int]
    duration_s: float


@dataclass
class _Trajectory:
    t0: float
    start: float
    target: int
    duration_s: float

    def at(self, t: float) -> float:
        if self.duration_s <= 0 or t >= self.t0 + self.duration_s:
            return float(self.target)
        if t <= self.t0:
            return self.start
        return self.start + (self.target - self.start) * (t - self.t0) / self.duration_s


class SimServos:
    """Bus servos on the sim clock ``now``: each moves linearly from where it stands to its target over the
    move's duration. ``moves`` records every command; servos never moved stand at ``initial`` (default: the
    arm's driving posture).
    """

    def __init__(self, now: Callable[[], float], initial: Mapping[int, int] | None = None) -> None:
        self.now = now
        self.initial = dict(DRIVING_POSTURE if initial is None else initial)
        self.moves: list[ServoMove] = []
        self._lock = threading.Lock()
        self._trajectories: dict[int, _Trajectory] = {}

    def move(self, positions: Mapping[int, int], duration_s: float) -> None:
        if not positions:
            raise ValueError("servo move names no servos")
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise ValueError(f"servo move duration_s must be >= 0 s, got {duration_s!r}")
        checked: dict[int, int] = {}
        id_lo, id_hi = SERVO_ID_RANGE
        lo, hi = SERVO_POSITION_RANGE
        for sid, pos in positions.items():
            if not _whole(sid) or not id_lo <= sid <= id_hi:
                raise ValueError(f"servo id must be a whole number in {id_lo}..{id_hi}, got {sid!r}")
            if not _whole(pos) or not lo <= pos <= hi:
                raise ValueError(f"servo {sid} position must be a whole number in {lo}..{hi}, got {pos!r}")
            checked[int(sid)] = int(pos)
        with self._lock:
            t = float(self.now())
            for sid, pos in checked.items():
                here = self._position_at(sid, t)
                self._trajectories[sid] = _Trajectory(t, float(pos) if here is None else here, pos, float(duration_s))
            self.moves.append(ServoMove(t, checked, float(duration_s)))

    def positions(self) -> dict[int, int]:
        with self._lock:
            return {sid: tr.target for sid, tr in self._trajectories.items()}

    def position_at(self, servo_id: int, t: float | None = None) -> float | None:
        """Where servo ``servo_id`` stands at time ``t`` (default: now); None for a servo never moved nor in
        the initial posture."""
        t = float(self.now()) if t is None else t
        with self._lock:
            return self._position_at(servo_id, t)

    def _position_at(self, servo_id: int, t: float) -> float | None:
        tr = self._trajectories.get(servo_id)
        if tr is not None:
            return tr.at(t)
        pos = self.initial.get(servo_id)
        return None if pos is None else float(pos)


class SimBattery:
    """A 3S pack sagging with distance driven, time on and the current speed (see the ``BATTERY_*`` constants).

    Args:
        now: the sim clock, s.
        distance_m: the distance driven so far, m.
        speed_m_s: the car's speed now, m/s (None: no load term).
    """

    def __init__(self, now: Callable[[], float], distance_m: Callable[[], float],
                 speed_m_s: Callable[[], float] | None = None) -> None:
        self._now = now
        self._distance_m = distance_m
        self._speed_m_s = speed_m_s

    def voltage(self) -> float:
        v = BATTERY_FULL_V - BATTERY_SAG_V_PER_M * self._distance_m() - BATTERY_SAG_V_PER_S * self._now()
        if self._speed_m_s is not None:
            v -= BATTERY_LOAD_V_PER_M_S * abs(self._speed_m_s())
        return round(max(BATTERY_EMPTY_V, v), 3)


class SimImu:
    """The IMU of the chassis centre, updated by the simulator after each step.

    Accelerations are those of the body frame: ax = dvx/dt - wz vy, ay = dvy/dt + wz vx (the change of the body
    velocity over the last step plus the turning term, so a steady turn reads its centripetal acceleration),
    az = g; rates are gx = gy = 0, gz = the yaw rate. At rest until the first step.
    """

    def __init__(self) -> None:
        self._reading = ImuReading(0.0, 0.0, GRAVITY_M_S2, 0.0, 0.0, 0.0)

    def update(self, before: tuple[float, float, float], after: tuple[float, float, float], dt: float) -> None:
        """Takes the body twist (vx, vy, wz) before and after a step of ``dt`` seconds."""
        if dt <= 0:
            return
        vx, vy, wz = after
        ax = (vx - before[0]) / dt - wz * vy
        ay = (vy - before[1]) / dt + wz * vx
        self._reading = ImuReading(ax, ay, GRAVITY_M_S2, 0.0, 0.0, wz)

    def reading(self) -> ImuReading:
        return self._reading
