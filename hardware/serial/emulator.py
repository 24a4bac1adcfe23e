"""A stand-in for the JetRover board on a pseudo-terminal: what ``roverbt board emulate`` runs and the tests use.

It parses the host's frames like the board (motors, buzzer, LED, servos, bus-servo reads and torque), sends
battery reports about once a second and IMU reports at 100 Hz, and integrates the wheel speeds it was last
given into a pose, so a closed-loop test can check what the car would have done. Like the firmware it holds
a motor set-point until the next one: it has no timeout of its own.

A fault switch (:meth:`BoardEmulator.set_fault`) makes it stop answering (``silent``: it still reads and
records), answer garbage (``garbage``) or vanish (``vanish``: the pty is closed under the host).
"""

from __future__ import annotations

import contextlib
import math
import os
import random
import select
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass

from roverbt.common.geometry import integrate_twist
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.wheels import STEERING_SERVO, chassis_velocity

FAULTS = ("silent", "garbage", "vanish")
GRAVITY_M_S2 = 9.80665


@dataclass(frozen=True)
class WireEntry:
    """One host frame as the emulator received it: its arrival time (the emulator's clock) and its meaning."""

    time: float
    command: p.Command


class BoardEmulator:
    """The board on a pty pair; :attr:`port` is the path a host opens.

    Args:
        kind: the chassis type whose wheels it integrates into :attr:`pose`.
        battery_mv: the battery voltage it reports.
        imu_hz: IMU report rate.
        battery_period_s: battery report period.
        clock: time source for its reports, the wire log and the pose.
        seed: seeds the garbage it sends under the ``garbage`` fault.
    """

    def __init__(self, kind: str = "mecanum", battery_mv: int = 12_300, imu_hz: float = 100.0,
                 battery_period_s: float = 1.0, clock: Callable[[], float] = time.monotonic, seed: int = 0) -> None:
        self.kind = kind
        self.battery_mv = battery_mv
        self.imu_period = 1.0 / imu_hz
        self.battery_period = battery_period_s
        self.clock = clock
        self.rng = random.Random(seed)
        self.parser = p.FrameParser()
        self.wire: list[WireEntry] = []
        self.rps: dict[int, float] = dict.fromkeys(range(4), 0.0)
        self.bus_servos: dict[int, int] = {STEERING_SERVO: 500}
        self.torque: dict[int, bool] = {}
        self.pwm_servos: dict[int, int] = {}
        self.tones: list[tuple[float, p.BuzzerCommand]] = []
        self.pose = (0.0, 0.0, 0.0)
        self.velocity = (0.0, 0.0, 0.0)
        self.fault: str | None = None
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._pose_time = clock()
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._run, name="board-emulator", daemon=True)
        self.bytes_in = 0
        self.reports_sent = 0

    # -- lifecycle -------------------------------------------------------------------------------------------
    def start(self) -> BoardEmulator:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)
        self._close_pty()

    def __enter__(self) -> BoardEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _close_pty(self) -> None:
        for name in ("_master", "_slave"):
            fd = getattr(self, name)
            if fd is not None:
                setattr(self, name, None)
                with contextlib.suppress(OSError):
                    os.close(fd)

    def set_fault(self, fault: str | None) -> None:
        """``silent``, ``garbage``, ``vanish`` (closes the pty: for good) or None (answer again).

        Raises:
            ValueError: an unknown fault.
        """
        if fault is not None and fault not in FAULTS:
            raise ValueError(f"unknown fault {fault!r}: choose one of {', '.join(FAULTS)}")
        with self._cond:
            self.fault = fault
        if fault == "vanish":
            self._stop.set()
            self._close_pty()

    # -- what tests read ---------------------------------------------------------------------------------------
    @property
    def frames_received(self) -> int:
        with self._cond:
            return len(self.wire)

    def wait_for_frames(self, count: int, timeout_s: float = 1.0) -> bool:
        """Waits until at least ``count`` host frames have arrived; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: len(self.wire) >= count, timeout_s)

    def motor_frames(self) -> list[WireEntry]:
        """Every motor frame received (set-points and stops), in order."""
        with self._cond:
            return [e for e in self.wire if isinstance(e.command, (p.MotorSpeeds, p.MotorStop))]

    def steering(self) -> int:
        with self._cond:
            return self.bus_servos.get(STEERING_SERVO, 500)

    def chassis_velocity(self) -> tuple[float, float, float]:
        """The (vx, vy, wz) the wheels it was last given make (Ackermann: with the steering servo's angle)."""
        with self._cond:
            return chassis_velocity(self.kind, self.rps, self.bus_servos.get(STEERING_SERVO))

    def current_pose(self) -> tuple[float, float, float]:
        with self._cond:
            self._advance(self.clock())
            return self.pose

    # -- the board's loop --------------------------------------------------------------------------------------
    def _run(self) -> None:
        next_imu = next_battery = self.clock()
        while not self._stop.is_set():
            master = self._master
            if master is None:
                return
            now = self.clock()
            timeout = max(0.0, min(next_imu, next_battery) - now)
            try:
                ready, _, _ = select.select([master], [], [], min(timeout, 0.01))
                if ready:
                    data = os.read(master, 4096)
                    if data:
                        self._receive(data)
            except (OSError, ValueError):
                if self._stop.is_set():
                    return
                time.sleep(0.005)  # no host on the slave side yet (EIO): keep waiting
                continue
            now = self.clock()
            if now >= next_imu:
                next_imu = max(next_imu + self.imu_period, now - self.imu_period)
                self._report(self._imu_frame)
            if now >= next_battery:
                next_battery = max(next_battery + self.battery_period, now - self.battery_period)
                self._report(lambda: p.battery_report_frame(self.battery_mv))

    def _report(self, make: Callable[[], bytes]) -> None:
        fault = self.fault
        if fault == "silent":
            return
        data = bytes(self.rng.getrandbits(8) for _ in range(24)) if fault == "garbage" else make()
        self._send(data)

    def _send(self, data: bytes) -> None:
        master = self._master
        if master is None:
            return
        try:
            os.write(master, data)
            self.reports_sent += 1
        except (BlockingIOError, OSError):
            pass  # nobody reads (or the buffer is full): a report is dropped, as on the wire

    def _imu_frame(self) -> bytes:
        with self._cond:
            vx, vy, wz = self.velocity
        # At constant set-points the body feels gravity plus the centripetal term.
        ax, ay = -wz * vy / GRAVITY_M_S2, wz * vx / GRAVITY_M_S2
        return p.imu_report_frame(ax, ay, 1.0, 0.0, 0.0, math.degrees(wz))

    def _receive(self, data: bytes) -> None:
        self.bytes_in += len(data)
        for frame in self.parser.feed(data):
            command = p.decode_command(frame)
            if command is None:
                continue
            now = self.clock()
            reply = None
            with self._cond:
                self._advance(now)
                self._apply(command, now)
                self.velocity = chassis_velocity(self.kind, self.rps, self.bus_servos.get(STEERING_SERVO))
                if isinstance(command, p.BusServoRequest):
                    reply = self._answer(command)
                self.wire.append(WireEntry(now, command))
                self._cond.notify_all()
            if reply is not None:
                self._report(lambda r=reply: r)

    def _apply(self, command: p.Command, now: float) -> None:
        if isinstance(command, p.MotorSpeeds):
            self.rps.update(command.rps)
        elif isinstance(command, p.MotorStop):
            self.rps.update(dict.fromkeys(command.indices, 0.0))
        elif isinstance(command, p.ServoMove):
            (self.bus_servos if command.bus else self.pwm_servos).update(command.targets)
        elif isinstance(command, p.BuzzerCommand):
            self.tones.append((now, command))
        elif isinstance(command, p.BusServoRequest) and command.sub_command in (p.BUS_SERVO_TORQUE_ON,
                                                                               p.BUS_SERVO_TORQUE_OFF):
            self.torque[command.servo_id] = command.sub_command == p.BUS_SERVO_TORQUE_ON

    def _answer(self, request: p.BusServoRequest) -> bytes | None:
        sid, sub = request.servo_id, request.sub_command
        if sub == p.BUS_SERVO_READ_POSITION:
            known = sid in self.bus_servos
            return p.bus_servo_reply_frame(sid, sub, known, self.bus_servos.get(sid, 0))
        if sub == p.BUS_SERVO_READ_VOLTAGE:
            return p.bus_servo_reply_frame(sid, sub, sid in self.bus_servos, self.battery_mv - 300)
        if sub == p.BUS_SERVO_READ_TEMPERATURE:
            return p.bus_servo_reply_frame(sid, sub, sid in self.bus_servos, 38)
        return None

    def _advance(self, now: float) -> None:
        """Integrates the current wheel velocity from the last update to ``now`` (exact for constant speeds)."""
        dt = now - self._pose_time
        self._pose_time = now
        if dt <= 0:
            return
        self.pose = integrate_twist(self.pose, self.velocity, dt)
