"""The JetRover controller board's serial protocol: frames, CRC, encoders, decoders and an incremental parser.

Both directions use the same frame::

    AA 55 | function u8 | length u8 | payload[length] | crc8

* ``AA 55`` is the header. There is no id byte: the function code comes right after the header, then the
  payload length (0..255; :data:`LENGTHS` narrows it per function).
* Multi-byte fields of the payload are little-endian.
* ``crc8`` is CRC-8/MAXIM (Dallas 1-Wire: polynomial 0x31, reflected 0x8C, init 0, reflected in and out, no
  final xor) over ``function + length + payload``, i.e. every byte but the header and the CRC itself.
* Function codes are :class:`Function` (SYS 0 .. OLED 10); a byte >= 11 is not a frame.

The board has no command timeout: a motor set-point holds until the next command, so any watchdog lives
on the host (:func:`stop_motors_frame` is what it sends).

The encoders (``*_frame``) return complete frames as ``bytes`` and raise ``ValueError`` for values outside
their field's range (``TypeError`` for a value that is not a number of the right kind). The decoders
(:func:`decode_report` for what the board sends, :func:`decode_command` for what the host sends) never
raise: a frame that is not a well-formed message of a known kind gives ``None``. :class:`FrameParser` cuts
frames out of a byte stream in any chunking and survives any input.
"""

from __future__ import annotations

import enum
import math
import numbers
import operator
import struct
from collections.abc import Mapping
from dataclasses import dataclass

HEADER: bytes = b"\xaa\x55"


class Function(enum.IntEnum):
    """The function code: the byte after the header, saying what the payload is."""

    SYS = 0
    LED = 1
    BUZZER = 2
    MOTOR = 3
    PWM_SERVO = 4
    BUS_SERVO = 5
    KEY = 6
    IMU = 7
    GAMEPAD = 8
    SBUS = 9
    OLED = 10


# Bus-servo sub-commands (the first payload byte of a host frame, the second of a reply). The torque codes are
# the right way round here: 0x0B switches torque off, 0x0C on (the vendor SDK has them swapped).
BUS_SERVO_SET_POSITION = 0x01
BUS_SERVO_READ_POSITION = 0x05
BUS_SERVO_READ_VOLTAGE = 0x07
BUS_SERVO_READ_TEMPERATURE = 0x09
BUS_SERVO_TORQUE_OFF = 0x0B
BUS_SERVO_TORQUE_ON = 0x0C

# Motor sub-commands: set several speeds, stop one motor, stop by bit mask.
MOTOR_SET = 0x01
MOTOR_STOP_ONE = 0x02
MOTOR_STOP_MASK = 0x03

# System sub-command of the board's battery report.
SYS_BATTERY = 0x04

# PWM-servo sub-command: set several pulse widths (the same layout as BUS_SERVO_SET_POSITION).
_PWM_SERVO_SET = 0x01

MOTOR_COUNT = 4  # motor indices 0..3 on the wire (ROS motor id 1 is index 0)
PWM_SERVO_IDS = range(1, 5)  # the board's four PWM servo outputs
PWM_PULSE_US = range(500, 2501)
BUS_SERVO_IDS = range(0, 254)  # 254 is the bus servos' broadcast id
BUS_SERVO_POSITIONS = range(0, 1001)  # about 240 deg, centre 500
MAX_BUS_SERVOS = 16  # the most servos one set-position frame may carry (bounds LENGTHS[BUS_SERVO])

# Value layout of a bus-servo read reply, by sub-command: struct format and width in bytes.
_READ_VALUE: dict[int, tuple[str, int]] = {
    BUS_SERVO_READ_POSITION: ("<h", 2),
    BUS_SERVO_READ_VOLTAGE: ("<H", 2),
    BUS_SERVO_READ_TEMPERATURE: ("<B", 1),
}
_READ_VALUE_RANGE: dict[int, range] = {
    BUS_SERVO_READ_POSITION: range(-(1 << 15), 1 << 15),
    BUS_SERVO_READ_VOLTAGE: range(0, 1 << 16),
    BUS_SERVO_READ_TEMPERATURE: range(0, 1 << 8),
}
_BUS_SERVO_REQUESTS = frozenset({*_READ_VALUE, BUS_SERVO_TORQUE_OFF, BUS_SERVO_TORQUE_ON})

# The (min, max) payload length a frame of each function may have, in either direction. FrameParser drops a
# candidate whose length byte is outside its function's range (then rescans from the next byte), so a
# tight range keeps a false header in noise from holding back the stream while the parser waits for its bytes.
LENGTHS: dict[int, tuple[int, int]] = {
    # Board -> host battery report {04, u16 mV} is 3 bytes; 1..8 leaves room for the other system
    # sub-commands (a sub-command byte and a few bytes of data) without modelling them.
    Function.SYS: (1, 8),
    # Host -> board only: u8 id, u16 on_ms, u16 off_ms, u16 repeat.
    Function.LED: (7, 7),
    # Host -> board only: u16 frequency, u16 on_ms, u16 off_ms, u16 repeat.
    Function.BUZZER: (8, 8),
    # {02, index} and {03, mask} are 2 bytes; {01, N, N x (u8 index, f32 rps)} with 1..4 motors is 7..22.
    Function.MOTOR: (2, 2 + 5 * MOTOR_COUNT),
    # {01, u16 duration, N, N x (u8 id, u16 pulse)} with 1..4 servos is 7..16; the minimum 2 leaves room for
    # shorter {sub, id}-style sub-commands (as the bus servos have) without modelling them.
    Function.PWM_SERVO: (2, 4 + 3 * len(PWM_SERVO_IDS)),
    # Requests {sub, id} are 2 bytes; replies {id, sub, i8 success, value} 3..5; set-position
    # {01, u16 duration, N, N x (u8 id, u16 position)} up to MAX_BUS_SERVOS servos is 7..52.
    Function.BUS_SERVO: (2, 4 + 3 * MAX_BUS_SERVOS),
    # Board -> host only: u8 key_id, u8 event.
    Function.KEY: (2, 2),
    # Board -> host only: six f32 (ax, ay, az in g; gx, gy, gz in deg/s); the host never sends IMU frames.
    Function.IMU: (24, 24),
    # Gamepad, SBUS and OLED payloads are not modelled here: generous bounds (a gamepad report is a few
    # bytes of buttons and sticks, an SBUS report 16 channels of i16 plus flags, an OLED write a line number
    # and a short line of text), still short enough that a false header in noise holds up little.
    Function.GAMEPAD: (1, 32),
    Function.SBUS: (1, 64),
    Function.OLED: (1, 64),
}

MAX_FRAME_SIZE: int = len(HEADER) + 2 + max(hi for _, hi in LENGTHS.values()) + 1  # header, function, length, crc


def _crc8_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0x8C if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


CRC8_TABLE: tuple[int, ...] = _crc8_table()


def crc8(data: bytes) -> int:
    """CRC-8/MAXIM of ``data`` (any bytes-like object); for a frame, over function, length and payload."""
    crc = 0
    table = CRC8_TABLE
    for byte in data:
        crc = table[crc ^ byte]
    return crc


def _function(function: int) -> int:
    code = operator.index(function)
    if not 0 <= code <= max(Function):
        raise ValueError(f"function must be a Function code 0..{max(Function)}, got {code}")
    return code


def encode(function: int, payload: bytes) -> bytes:
    """A complete frame: header, function, length, payload and the CRC over function + length + payload.

    Args:
        function: a :class:`Function` code (0..10).
        payload: the frame's data, 0..255 bytes (any bytes-like object).

    Returns:
        The frame's bytes.

    Raises:
        ValueError: the function is not a Function code, or the payload is longer than 255 bytes.
    """
    code = _function(function)
    data = bytes(memoryview(payload))
    if len(data) > 255:
        raise ValueError(f"a payload is at most 255 bytes, got {len(data)}")
    body = bytes((code, len(data))) + data
    return HEADER + body + bytes((crc8(body),))


@dataclass(frozen=True)
class Frame:
    """One frame with a good CRC: its function code and payload (the header, length and CRC are implied)."""

    function: int
    payload: bytes

    def to_bytes(self) -> bytes:
        """The frame on the wire, ``encode(function, payload)``."""
        return encode(self.function, self.payload)


# ---------------------------------------------------------------------------------------------------------------
# Field checks shared by the encoders


def _int(name: str, value: int, valid: range) -> int:
    number = operator.index(value)  # accepts int, IntEnum and numpy integers; TypeError for floats and others
    if number not in valid:
        raise ValueError(f"{name} must be in {valid.start}..{valid.stop - 1}, got {number}")
    return number


_U8 = range(0, 1 << 8)
_U16 = range(0, 1 << 16)
_F32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]


def _f32(name: str, value: float) -> float:
    if not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    number = float(value)
    if not math.isfinite(number) or abs(number) > _F32_MAX:
        raise ValueError(f"{name} must be a finite number a 32-bit float holds, got {value!r}")
    return number


def _set_several(sub: int, duration_ms: int, targets: Mapping[int, int], ids: range, values: range,
                 max_count: int, what: str) -> bytes:
    """The payload ``sub, u16 duration, N, N x (u8 id, u16 value)`` shared by PWM and bus servos, ids ascending."""
    duration = _int("duration_ms", duration_ms, _U16)
    if not 1 <= len(targets) <= max_count:
        raise ValueError(f"{what}: between 1 and {max_count} servos per frame, got {len(targets)}")
    items = sorted((_int(f"{what} servo id", k, ids), _int(f"{what} value", v, values)) for k, v in targets.items())
    out = bytearray(struct.pack("<BHB", sub, duration, len(items)))
    for servo_id, target in items:
        out += struct.pack("<BH", servo_id, target)
    return bytes(out)


# ---------------------------------------------------------------------------------------------------------------
# Host -> board encoders


def motors_frame(rps: Mapping[int, float]) -> bytes:
    """Set the speed of one to four motors: MOTOR ``01, N, N x (u8 index, f32 rps)``, indices ascending.

    Args:
        rps: motor index (0-based on the wire, 0..3) -> output-shaft revolutions per second (finite).
    """
    if not 1 <= len(rps) <= MOTOR_COUNT:
        raise ValueError(f"between 1 and {MOTOR_COUNT} motors per frame, got {len(rps)}")
    items = sorted((_int("motor index", k, range(MOTOR_COUNT)), _f32("motor rps", v)) for k, v in rps.items())
    out = bytearray((MOTOR_SET, len(items)))
    for index, speed in items:
        out += struct.pack("<Bf", index, speed)
    return encode(Function.MOTOR, bytes(out))


def stop_motors_frame() -> bytes:
    """Every motor at 0 rps (what a watchdog sends): ``motors_frame({0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0})``."""
    return _STOP_MOTORS


def motor_stop_mask_frame(mask: int) -> bytes:
    """Stop the motors whose bits are set (bit 0 = index 0): MOTOR ``03, mask``, mask 0..15."""
    return encode(Function.MOTOR, bytes((MOTOR_STOP_MASK, _int("motor stop mask", mask, range(1 << MOTOR_COUNT)))))


def buzzer_frame(frequency_hz: int, on_ms: int, off_ms: int, repeat: int) -> bytes:
    """Beep ``repeat`` times: BUZZER ``u16 frequency, u16 on_ms, u16 off_ms, u16 repeat``; all zero silences."""
    fields = (("frequency_hz", frequency_hz), ("on_ms", on_ms), ("off_ms", off_ms), ("repeat", repeat))
    return encode(Function.BUZZER, struct.pack("<4H", *(_int(n, v, _U16) for n, v in fields)))


def led_frame(led_id: int, on_ms: int, off_ms: int, repeat: int) -> bytes:
    """Blink an LED ``repeat`` times: LED ``u8 id, u16 on_ms, u16 off_ms, u16 repeat``."""
    fields = (("on_ms", on_ms), ("off_ms", off_ms), ("repeat", repeat))
    times = (_int(n, v, _U16) for n, v in fields)
    return encode(Function.LED, struct.pack("<B3H", _int("led_id", led_id, _U8), *times))


def pwm_servos_frame(duration_ms: int, pulses_us: Mapping[int, int]) -> bytes:
    """Move PWM servos in ``duration_ms``: PWM_SERVO ``01, u16 duration, N, N x (u8 id, u16 pulse_us)``.

    Args:
        duration_ms: the time the move takes, 0..65535 ms.
        pulses_us: servo id (1..4) -> pulse width in microseconds (500..2500); one to four servos.
    """
    return encode(Function.PWM_SERVO, _set_several(_PWM_SERVO_SET, duration_ms, pulses_us, PWM_SERVO_IDS,
                                                   PWM_PULSE_US, len(PWM_SERVO_IDS), "PWM servo"))


def bus_servos_frame(duration_ms: int, positions: Mapping[int, int]) -> bytes:
    """Move bus servos in ``duration_ms``: BUS_SERVO ``01, u16 duration, N, N x (u8 id, u16 position)``.

    Args:
        duration_ms: the time the move takes, 0..65535 ms.
        positions: servo id (0..253) -> position (0..1000, centre 500); one to MAX_BUS_SERVOS servos.
    """
    return encode(Function.BUS_SERVO, _set_several(BUS_SERVO_SET_POSITION, duration_ms, positions, BUS_SERVO_IDS,
                                                   BUS_SERVO_POSITIONS, MAX_BUS_SERVOS, "bus servo"))


def bus_servo_read_frame(sub_command: int, servo_id: int) -> bytes:
    """Ask a bus servo for a value: BUS_SERVO ``sub, id``; the board answers with a :class:`BusServoReply`.

    Args:
        sub_command: BUS_SERVO_READ_POSITION, BUS_SERVO_READ_VOLTAGE or BUS_SERVO_READ_TEMPERATURE.
        servo_id: the servo's id, 0..253.
    """
    sub = operator.index(sub_command)
    if sub not in _READ_VALUE:
        raise ValueError(f"sub_command must be one of the bus-servo read codes {sorted(_READ_VALUE)}, got {sub}")
    return encode(Function.BUS_SERVO, bytes((sub, _int("bus servo id", servo_id, BUS_SERVO_IDS))))


def bus_servo_torque_frame(servo_id: int, on: bool) -> bytes:
    """Switch a bus servo's torque on (BUS_SERVO ``0C, id``) or off (``0B, id``)."""
    sub = BUS_SERVO_TORQUE_ON if on else BUS_SERVO_TORQUE_OFF
    return encode(Function.BUS_SERVO, bytes((sub, _int("bus servo id", servo_id, BUS_SERVO_IDS))))


# ---------------------------------------------------------------------------------------------------------------
# Board -> host reports


@dataclass(frozen=True)
class BatteryReport:
    """SYS ``04, u16``: the battery voltage (about once a second)."""

    millivolts: int


@dataclass(frozen=True)
class ImuReport:
    """IMU: accelerations in g and angular rates in deg/s (about 100 Hz)."""

    ax_g: float
    ay_g: float
    az_g: float
    gx_dps: float
    gy_dps: float
    gz_dps: float


@dataclass(frozen=True)
class KeyReport:
    """KEY: a button (1 or 2) and its event bits (0x01 pressed, 0x20 click, 0x40 double click, ...)."""

    key_id: int
    event: int


@dataclass(frozen=True)
class BusServoReply:
    """BUS_SERVO answer to a read: position (i16), voltage (u16 mV) or temperature (u8 deg C).

    ``ok`` is the success byte being 0; ``value`` is None when the read failed.
    """

    servo_id: int
    sub_command: int
    ok: bool
    value: int | None


Report = BatteryReport | ImuReport | KeyReport | BusServoReply


def battery_report_frame(millivolts: int) -> bytes:
    """The board's battery report: SYS ``04, u16 millivolts``."""
    return encode(Function.SYS, struct.pack("<BH", SYS_BATTERY, _int("millivolts", millivolts, _U16)))


def imu_report_frame(ax_g: float, ay_g: float, az_g: float, gx_dps: float, gy_dps: float, gz_dps: float) -> bytes:
    """The board's IMU report: six f32, accelerations in g then angular rates in deg/s."""
    names = ("ax_g", "ay_g", "az_g", "gx_dps", "gy_dps", "gz_dps")
    values = (ax_g, ay_g, az_g, gx_dps, gy_dps, gz_dps)
    return encode(Function.IMU, struct.pack("<6f", *(_f32(n, v) for n, v in zip(names, values, strict=True))))


def key_report_frame(key_id: int, event: int) -> bytes:
    """The board's key report: KEY ``u8 key_id, u8 event``."""
    return encode(Function.KEY, bytes((_int("key_id", key_id, _U8), _int("key event", event, _U8))))


def bus_servo_reply_frame(servo_id: int, sub_command: int, ok: bool, value: int) -> bytes:
    """The board's answer to a bus-servo read: BUS_SERVO ``u8 id, u8 sub, i8 success, value``.

    Args:
        servo_id: the servo that answered, 0..253.
        sub_command: the read it answers (BUS_SERVO_READ_POSITION, _VOLTAGE or _TEMPERATURE).
        ok: success; the success byte is 0 for success, -1 otherwise.
        value: position as i16, voltage as u16 mV or temperature as u8, by ``sub_command`` (written also when
            ``ok`` is False).
    """
    sub = operator.index(sub_command)
    if sub not in _READ_VALUE:
        raise ValueError(f"sub_command must be one of the bus-servo read codes {sorted(_READ_VALUE)}, got {sub}")
    fmt, _ = _READ_VALUE[sub]
    number = _int("bus servo reply value", value, _READ_VALUE_RANGE[sub])
    head = struct.pack("<BBb", _int("bus servo id", servo_id, BUS_SERVO_IDS), sub, 0 if ok else -1)
    return encode(Function.BUS_SERVO, head + struct.pack(fmt, number))


def _payload(frame: Frame) -> tuple[int, bytes] | None:
    """(function, payload) of a frame whose function is known and whose length is within LENGTHS, else None."""
    try:
        function = operator.index(frame.function)
        payload = bytes(memoryview(frame.payload))
    except (TypeError, ValueError, AttributeError):
        return None
    limits = LENGTHS.get(function)
    if limits is None or not limits[0] <= len(payload) <= limits[1]:
        return None
    return function, payload


def decode_report(frame: Frame) -> Report | None:
    """The board's report a frame carries: battery, IMU, key or bus-servo reply.

    Returns:
        The report, or None for any frame that is not a well-formed report of those four kinds (another
        function, a wrong sub-command, a wrong length). Never raises.
    """
    known = _payload(frame)
    if known is None:
        return None
    function, p = known
    n = len(p)
    if function == Function.SYS:
        if n == 3 and p[0] == SYS_BATTERY:
            return BatteryReport(int.from_bytes(p[1:3], "little"))
    elif function == Function.IMU:
        return ImuReport(*struct.unpack("<6f", p))  # LENGTHS makes it exactly 24 bytes
    elif function == Function.KEY:
        return KeyReport(p[0], p[1])  # exactly 2 bytes
    elif function == Function.BUS_SERVO and n >= 3 and p[1] in _READ_VALUE:
        fmt, width = _READ_VALUE[p[1]]
        if p[2] != 0:  # a failed read: the value, if the board sent one, means nothing
            return BusServoReply(p[0], p[1], False, None) if n in (3, 3 + width) else None
        if n == 3 + width:
            return BusServoReply(p[0], p[1], True, struct.unpack_from(fmt, p, 3)[0])
    return None


# ---------------------------------------------------------------------------------------------------------------
# Host frames as the board (the emulator) sees them


@dataclass(frozen=True)
class MotorSpeeds:
    """MOTOR ``01``: motor index -> rps."""

    rps: dict[int, float]


@dataclass(frozen=True)
class MotorStop:
    """MOTOR ``02`` (one index) or ``03`` (a mask, as the indices of its set bits, ascending)."""

    indices: tuple[int, ...]


@dataclass(frozen=True)
class BuzzerCommand:
    """BUZZER: frequency, on and off times, repeats (all zero silences)."""

    frequency_hz: int
    on_ms: int
    off_ms: int
    repeat: int


@dataclass(frozen=True)
class LedCommand:
    """LED: which LED, on and off times, repeats."""

    led_id: int
    on_ms: int
    off_ms: int
    repeat: int


@dataclass(frozen=True)
class ServoMove:
    """Set several servos: ``bus`` True for BUS_SERVO positions, False for PWM_SERVO pulse widths (us)."""

    bus: bool
    duration_ms: int
    targets: dict[int, int]


@dataclass(frozen=True)
class BusServoRequest:
    """BUS_SERVO ``sub, id``: a read (position, voltage, temperature) or torque on/off."""

    sub_command: int
    servo_id: int


Command = MotorSpeeds | MotorStop | BuzzerCommand | LedCommand | ServoMove | BusServoRequest


def _servo_move(bus: bool, p: bytes) -> ServoMove | None:
    if len(p) < 4:
        return None
    duration, count = struct.unpack_from("<HB", p, 1)
    if count == 0 or len(p) != 4 + 3 * count:
        return None
    targets = dict(struct.iter_unpack("<BH", p[4:]))
    if len(targets) != count:  # a repeated id: which target is meant is unclear
        return None
    return ServoMove(bus, duration, targets)


def decode_command(frame: Frame) -> Command | None:
    """The host command a frame carries, as the board sees it.

    Values are decoded as sent, not range-checked (an emulator should see a host's out-of-range value).

    Returns:
        The command, or None for a frame that is not a well-formed host command (a report, an unknown
        sub-command, a length that does not match the count, a repeated motor or servo id). Never raises.
    """
    known = _payload(frame)
    if known is None:
        return None
    function, p = known
    n = len(p)
    sub = p[0]
    if function == Function.MOTOR:
        if sub == MOTOR_SET and n == 2 + 5 * p[1] and p[1] > 0:
            speeds = dict(struct.iter_unpack("<Bf", p[2:]))
            return MotorSpeeds(speeds) if len(speeds) == p[1] else None
        if sub == MOTOR_STOP_ONE and n == 2:
            return MotorStop((p[1],))
        if sub == MOTOR_STOP_MASK and n == 2:
            return MotorStop(tuple(i for i in range(8) if p[1] >> i & 1))
    elif function == Function.BUZZER:
        return BuzzerCommand(*struct.unpack("<4H", p))  # LENGTHS makes it exactly 8 bytes
    elif function == Function.LED:
        return LedCommand(*struct.unpack("<B3H", p))  # exactly 7 bytes
    elif function == Function.PWM_SERVO:
        if sub == _PWM_SERVO_SET:
            return _servo_move(False, p)
    elif function == Function.BUS_SERVO:
        if sub == BUS_SERVO_SET_POSITION:
            return _servo_move(True, p)
        if n == 2 and sub in _BUS_SERVO_REQUESTS:
            return BusServoRequest(sub, p[1])
    return None


_STOP_MOTORS = motors_frame({0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0})

_LAST_FUNCTION = int(max(Function))
# Per function code (0..255), the accepted payload lengths as (min, max); (1, 0) accepts nothing.
_LIMITS: tuple[tuple[int, int], ...] = tuple(LENGTHS.get(code, (1, 0)) for code in range(256))


class FrameParser:
    """Incremental: feed bytes in any chunking; returns complete frames with a good CRC.

    The parser looks for ``AA 55``; a candidate whose function byte is >= 11, whose length is outside
    :data:`LENGTHS` or whose CRC is wrong is rejected, and the search goes on from the byte after the
    candidate's first header byte, so a good frame that starts inside a rejected candidate is still found.
    Bytes are consumed only by an accepted frame (or skipped as noise). A candidate that is not complete yet
    waits for more bytes; the buffer never holds more than one frame of the largest size plus the new chunk.

    Counters: ``frames`` accepted, ``crc_errors``, ``length_errors`` and ``function_errors`` (rejected
    candidates, by reason), ``skipped_bytes`` (every byte fed that is neither in an accepted frame nor still
    buffered).
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.frames = 0
        self.crc_errors = 0
        self.length_errors = 0
        self.function_errors = 0
        self.skipped_bytes = 0

    def feed(self, data: bytes) -> list[Frame]:
        """Add ``data`` (bytes, bytearray or memoryview, any chunk size) and take out every complete frame.

        Returns:
            The frames completed by this chunk, in stream order (possibly none).
        """
        buf = self._buffer
        try:
            buf += data
        except (TypeError, BufferError, ValueError):  # a memoryview that is not contiguous or not of bytes
            buf += memoryview(data).tobytes()
        out: list[Frame] = []
        limits = _LIMITS
        table = CRC8_TABLE
        size = len(buf)
        pos = 0
        skipped = 0
        while True:
            start = buf.find(HEADER, pos)
            if start < 0:
                keep = size - 1 if size > pos and buf[size - 1] == 0xAA else size  # a header may be cut in two
                skipped += keep - pos
                pos = keep
                break
            skipped += start - pos
            pos = start
            if size - start < 4:
                if size - start == 3 and buf[start + 2] > _LAST_FUNCTION:
                    self.function_errors += 1
                    skipped += 1
                    pos = start + 1
                    continue
                break
            function = buf[start + 2]
            length = buf[start + 3]
            low, high = limits[function]
            if not low <= length <= high:
                if function > _LAST_FUNCTION:
                    self.function_errors += 1
                else:
                    self.length_errors += 1
                skipped += 1
                pos = start + 1
                continue
            end = start + 4 + length
            if end >= size:  # the CRC byte has not come yet
                break
            crc = table[function]  # crc8 of the function byte alone, from crc 0
            for i in range(start + 3, end):
                crc = table[crc ^ buf[i]]
            if crc != buf[end]:
                self.crc_errors += 1
                skipped += 1
                pos = start + 1
                continue
            out.append(Frame(function, bytes(buf[start + 4:end])))
            pos = end + 1
        if pos:
            del buf[:pos]
        self.frames += len(out)
        self.skipped_bytes += skipped
        return out
