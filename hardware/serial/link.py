"""The host's end of the board's serial link: a writer thread, a reader thread, the latest reports.

Writes never block a tick: :meth:`SerialLink.send` leaves the frame in a bounded queue keyed by channel
(one per actuator), where a newer frame for the same channel replaces one still waiting (the newest
set-point wins) and the motors' frame always goes first. A reader thread feeds the board's bytes to the
incremental parser and keeps the latest battery, IMU, key and bus-servo reports. Any serial error is kept
in :attr:`SerialLink.error` (the backend ends the run on it); the link never reconnects by itself.
"""

from __future__ import annotations

import contextlib
import errno
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable
from typing import Any

from roverbt.hardware.backends import BackendError
from roverbt.hardware.serial import protocol as p

MOTORS_CHANNEL = "motors"
READ_CHUNK = 4096


class BoardOpenError(BackendError):
    """The board's port could not be opened, or the board does not answer on it (a usage error: exit 2)."""


def open_port(path: str, baud: int, write_timeout_s: float) -> Any:
    """Opens ``path`` as the board's port with RTS and DTR low before the open (as the board needs).

    Raises:
        BoardOpenError: a missing port, a permission problem or a busy port, in one line that says what to do.
    """
    import serial

    port = serial.Serial()
    port.port, port.baudrate, port.timeout, port.write_timeout = path, baud, 0.02, write_timeout_s
    port.rts = False
    port.dtr = False
    try:
        port.open()
    except (serial.SerialException, OSError) as exc:
        raise BoardOpenError(open_error_message(path, exc)) from None
    return port


def open_error_message(path: str, exc: BaseException) -> str:
    """One line: which open failure this is and what to do about it."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text:
        return (f"no serial port at {path}: is the board plugged in and switched on? (give its port with --port, "
                "e.g. --port /dev/ttyACM0)")
    if code == errno.EACCES or "Permission denied" in text:
        return (f"permission denied on {path}: add your user to the dialout group (sudo usermod -aG dialout "
                "$USER), then log out and in again")
    if code == errno.EBUSY or "busy" in text.lower():
        return f"{path} is in use by another program: stop it (e.g. the vendor's ROS nodes) and try again"
    return f"could not open {path} as the board's port: {text}"


class SerialLink:
    """The board's link over an open port (a pyserial ``Serial`` or anything with its read/write/close).

    Args:
        port: the open port.
        name: the port's path, for messages.
        clock: time source for the reports' arrival times.
        queue_limit: frames waiting to be written at most.
        on_frame_written: called with every frame once written (the simulator's camera follows the wheels this
            way, and tests count frames).

    Attributes:
        error: the first serial error, or None.
        battery_mv, imu, last_report: the latest battery and IMU reports and when any report last arrived.
        frames_written, bytes_written, reports, dropped: counters.
    """

    def __init__(self, port: Any, name: str, clock: Callable[[], float] = time.monotonic, queue_limit: int = 32,
                 on_frame_written: Callable[[bytes], None] | None = None) -> None:
        self.port = port
        self.name = name
        self.clock = clock
        self.queue_limit = queue_limit
        self.on_frame_written = on_frame_written
        self.parser = p.FrameParser()
        self.error: str | None = None
        self.battery_mv: int | None = None
        self.imu: p.ImuReport | None = None
        self.keys: deque[p.KeyReport] = deque(maxlen=32)
        self.last_report: float | None = None
        self.bytes_read = 0
        self.frames_written = 0
        self.bytes_written = 0
        self.reports = 0
        self.dropped = 0
        self._replies: dict[tuple[int, int], p.BusServoReply] = {}
        self._pending: OrderedDict[str, bytes] = OrderedDict()
        self._cond = threading.Condition()
        self._closing = False
        self._writing = False
        self._threads = [threading.Thread(target=self._write_loop, name="board-writer", daemon=True),
                         threading.Thread(target=self._read_loop, name="board-reader", daemon=True)]

    def start(self) -> SerialLink:
        for t in self._threads:
            t.start()
        return self

    # -- writing ----------------------------------------------------------------------------------------------
    def send(self, channel: str, frame: bytes) -> None:
        """Queues ``frame``; a frame of the same channel still waiting is replaced (never blocks)."""
        with self._cond:
            if self._closing:
                return
            self._pending.pop(channel, None)
            self._pending[channel] = frame
            while len(self._pending) > self.queue_limit:
                oldest = next(k for k in self._pending if k != MOTORS_CHANNEL)
                del self._pending[oldest]
                self.dropped += 1
            self._cond.notify_all()

    def flush(self, timeout_s: float = 1.0) -> bool:
        """Waits until every queued frame was written; False on timeout or a link error."""
        with self._cond:
            done = self._cond.wait_for(lambda: self.error is not None or not (self._pending or self._writing),
                                       timeout_s)
            return done and self.error is None

    def _next_frame(self) -> bytes | None:
        with self._cond:
            self._cond.wait_for(lambda: self._pending or self._closing)
            if not self._pending:
                return None
            channel = MOTORS_CHANNEL if MOTORS_CHANNEL in self._pending else next(iter(self._pending))
            self._writing = True
            return self._pending.pop(channel)

    def _write_loop(self) -> None:
        while True:
            frame = self._next_frame()
            if frame is None:
                return
            ok = self._write(frame)
            with self._cond:
                self._writing = False
                self._cond.notify_all()
            if not ok:
                return

    def _write(self, frame: bytes) -> bool:
        if self.error is not None:
            return False
        try:
            self.port.write(frame)
        except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException, SerialTimeoutException, OSError
            self._fail(f"writing to {self.name} failed ({type(exc).__name__}: {exc})")
            return False
        self.frames_written += 1
        self.bytes_written += len(frame)
        if self.on_frame_written is not None:
            self.on_frame_written(frame)
        return True

    # -- reading ----------------------------------------------------------------------------------------------
    def _read_loop(self) -> None:
        while not self._closing:
            try:
                waiting = self.port.in_waiting
                data = self.port.read(min(READ_CHUNK, max(1, waiting)))
            except Exception as exc:  # noqa: BLE001 - an unplugged port raises SerialException or OSError
                if not self._closing:
                    self._fail(f"lost the board on {self.name} ({type(exc).__name__}: {exc})")
                return
            if data:
                self.bytes_read += len(data)
                self._take(data)

    def _take(self, data: bytes) -> None:
        now = self.clock()
        for frame in self.parser.feed(data):
            report = p.decode_report(frame)
            if report is None:
                continue
            with self._cond:
                self.reports += 1
                self.last_report = now
                if isinstance(report, p.BatteryReport):
                    self.battery_mv = report.millivolts
                elif isinstance(report, p.ImuReport):
                    self.imu = report
                elif isinstance(report, p.KeyReport):
                    self.keys.append(report)
                else:
                    self._replies[(report.servo_id, report.sub_command)] = report
                self._cond.notify_all()

    def wait_for_report(self, timeout_s: float) -> bool:
        """Waits for the board's first report (any kind); False on timeout or a link error."""
        with self._cond:
            return self._cond.wait_for(lambda: self.last_report is not None or self.error is not None,
                                       timeout_s) and self.error is None

    def request_servo(self, sub_command: int, servo_id: int, timeout_s: float = 0.2) -> p.BusServoReply | None:
        """Asks a bus servo for a reading (position, voltage, temperature); None when no answer came in time."""
        key = (servo_id, sub_command)
        with self._cond:
            self._replies.pop(key, None)
        self.send(f"read:{sub_command}:{servo_id}", p.bus_servo_read_frame(sub_command, servo_id))
        with self._cond:
            self._cond.wait_for(lambda: key in self._replies or self.error is not None, timeout_s)
            return self._replies.get(key)

    def silent_for(self, now: float) -> float:
        """Seconds since the board's last report (since ``now`` itself when none came yet)."""
        with self._cond:
            return 0.0 if self.last_report is None else now - self.last_report

    # -- ending ------------------------------------------------------------------------------------------------
    def _fail(self, message: str) -> None:
        with self._cond:
            if self.error is None:
                self.error = message
            self._cond.notify_all()

    def close(self, last_frame: bytes | None = None) -> bool:
        """Writes what is queued, then ``last_frame`` (the stop), and closes the port.

        Returns:
            whether ``last_frame`` (when given) reached the port.
        """
        self.flush(timeout_s=0.5)
        with self._cond:
            self._closing = True
            self._pending.clear()
            self._cond.notify_all()
        for t in self._threads:
            if t.is_alive():
                t.join(timeout=0.5)
        sent = last_frame is None or self._write(last_frame)
        try:
            if sent and last_frame is not None:
                self.port.flush()
        except Exception:  # noqa: BLE001 - the port may be gone already; nothing more can be sent
            sent = False
        with contextlib.suppress(Exception):  # a port already gone cannot be closed twice
            self.port.close()
        return sent
