"""The JetRover board's serial protocol: encoders against known-good frames, decoders, and the stream parser."""

from __future__ import annotations

import array
import math
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roverbt.hardware.serial.protocol import (
    BUS_SERVO_READ_POSITION,
    BUS_SERVO_READ_TEMPERATURE,
    BUS_SERVO_READ_VOLTAGE,
    BUS_SERVO_TORQUE_OFF,
    BUS_SERVO_TORQUE_ON,
    CRC8_TABLE,
    HEADER,
    LENGTHS,
    BatteryReport,
    BusServoReply,
    BusServoRequest,
    BuzzerCommand,
    Frame,
    FrameParser,
    Function,
    ImuReport,
    KeyReport,
    LedCommand,
    MotorSpeeds,
    MotorStop,
    ServoMove,
    battery_report_frame,
    bus_servo_read_frame,
    bus_servo_reply_frame,
    bus_servo_torque_frame,
    bus_servos_frame,
    buzzer_frame,
    crc8,
    decode_command,
    decode_report,
    encode,
    imu_report_frame,
    key_report_frame,
    led_frame,
    motor_stop_mask_frame,
    motors_frame,
    pwm_servos_frame,
    stop_motors_frame,
)

# The largest frame LENGTHS allows: header, function, length, payload, crc.
MAX_FRAME = 2 + 2 + max(hi for _, hi in LENGTHS.values()) + 1
# Zeros hold no header: appended to a stream, they let a candidate still waiting for its bytes complete.
FLUSH = bytes(MAX_FRAME)

KNOWN_FRAMES: list[tuple[str, Callable[[], bytes], str]] = [
    ("buzzer 1400 Hz 100/100 ms x5", lambda: buzzer_frame(1400, 100, 100, 5),
     "AA 55 02 08 78 05 64 00 64 00 05 00 F0"),
    ("buzzer 1900 Hz 50/10 ms x1", lambda: buzzer_frame(1900, 50, 10, 1),
     "AA 55 02 08 6C 07 32 00 0A 00 01 00 E9"),
    ("motors +0.5 +0.5 -0.5 -0.5 rps", lambda: motors_frame({0: 0.5, 1: 0.5, 2: -0.5, 3: -0.5}),
     "AA 55 03 16 01 04 00 00 00 00 3F 01 00 00 00 3F 02 00 00 00 BF 03 00 00 00 BF 15"),
    ("bus servo 9 to 500 in 20 ms", lambda: bus_servos_frame(20, {9: 500}), "AA 55 05 07 01 14 00 01 09 F4 01 91"),
    ("PWM servo 1 to 1500 us in 20 ms", lambda: pwm_servos_frame(20, {1: 1500}), "AA 55 04 07 01 14 00 01 01 DC 05 C6"),
]
KNOWN_IDS = [name for name, _, _ in KNOWN_FRAMES]

REPORTS: list[tuple[str, bytes, object]] = [
    ("battery", battery_report_frame(7400), BatteryReport(7400)),
    ("imu", imu_report_frame(0.25, -0.5, 1.0, 1.5, -2.0, 90.0), ImuReport(0.25, -0.5, 1.0, 1.5, -2.0, 90.0)),
    ("key", key_report_frame(2, 0x20), KeyReport(2, 0x20)),
    ("servo position", bus_servo_reply_frame(9, BUS_SERVO_READ_POSITION, True, -12),
     BusServoReply(9, BUS_SERVO_READ_POSITION, True, -12)),
    ("servo voltage", bus_servo_reply_frame(3, BUS_SERVO_READ_VOLTAGE, True, 11800),
     BusServoReply(3, BUS_SERVO_READ_VOLTAGE, True, 11800)),
    ("servo temperature", bus_servo_reply_frame(1, BUS_SERVO_READ_TEMPERATURE, True, 41),
     BusServoReply(1, BUS_SERVO_READ_TEMPERATURE, True, 41)),
    ("failed servo read", bus_servo_reply_frame(4, BUS_SERVO_READ_POSITION, False, 0),
     BusServoReply(4, BUS_SERVO_READ_POSITION, False, None)),
]
REPORT_IDS = [name for name, _, _ in REPORTS]


def feed_all(parser: FrameParser, stream: bytes, cuts: list[int] | None = None) -> list[Frame]:
    """Feed ``stream`` cut at ``cuts`` (positions, any order, duplicates allowed) and collect every frame."""
    bounds = [0, *sorted(cuts or []), len(stream)]
    out: list[Frame] = []
    for a, b in zip(bounds, bounds[1:], strict=False):
        out += parser.feed(stream[a:b])
    return out


def is_subsequence(wanted: list[Frame], got: list[Frame]) -> bool:
    it = iter(got)
    return all(any(w == g for g in it) for w in wanted)


def assert_found_in_order(frames: list[Frame], stream: bytes) -> None:
    """Each frame, with the CRC it must have, lies in ``stream`` after the previous one: no bad CRC got through."""
    cursor = 0
    for frame in frames:
        wire = frame.to_bytes()
        at = stream.find(wire, cursor)
        assert at >= 0, f"{wire.hex(' ')} was accepted but is not in the stream with that CRC"
        cursor = at + len(wire)


def assert_accounted(parser: FrameParser, fed: int, frames: list[Frame]) -> None:
    """Every byte fed is skipped, in an accepted frame or still buffered, and less than one frame is buffered."""
    consumed = sum(len(f.payload) + 5 for f in frames)
    buffered = fed - consumed - parser.skipped_bytes
    assert 0 <= buffered < MAX_FRAME


def parse(frame: bytes) -> Frame:
    """The one frame the parser makes of ``frame``."""
    frames = FrameParser().feed(frame)
    assert len(frames) == 1
    return frames[0]


# ---------------------------------------------------------------------------------------------------------------
# Strategies

u8 = st.integers(0, 0xFF)
u16 = st.integers(0, 0xFFFF)
f32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
bus_ids = st.integers(0, 253)


def _reply(sub: int) -> st.SearchStrategy[bytes]:
    values = {BUS_SERVO_READ_POSITION: st.integers(-0x8000, 0x7FFF), BUS_SERVO_READ_VOLTAGE: u16,
              BUS_SERVO_READ_TEMPERATURE: u8}[sub]
    return st.builds(bus_servo_reply_frame, bus_ids, st.just(sub), st.booleans(), values)


read_subs = st.sampled_from([BUS_SERVO_READ_POSITION, BUS_SERVO_READ_VOLTAGE, BUS_SERVO_READ_TEMPERATURE])
report_frames = st.one_of(
    st.builds(battery_report_frame, u16),
    st.builds(imu_report_frame, f32, f32, f32, f32, f32, f32),
    st.builds(key_report_frame, st.integers(1, 2), u8),
    read_subs.flatmap(_reply),
)
host_frames = st.one_of(
    st.builds(motors_frame, st.dictionaries(st.integers(0, 3), f32, min_size=1)),
    st.just(stop_motors_frame()),
    st.builds(motor_stop_mask_frame, st.integers(0, 15)),
    st.builds(buzzer_frame, u16, u16, u16, u16),
    st.builds(led_frame, u8, u16, u16, u16),
    st.builds(pwm_servos_frame, u16, st.dictionaries(st.integers(1, 4), st.integers(500, 2500), min_size=1)),
    st.builds(bus_servos_frame, u16, st.dictionaries(bus_ids, st.integers(0, 1000), min_size=1, max_size=16)),
    st.builds(bus_servo_read_frame, read_subs, bus_ids),
    st.builds(bus_servo_torque_frame, bus_ids, st.booleans()),
)
raw_frames = st.sampled_from(list(Function)).flatmap(
    lambda f: st.binary(min_size=LENGTHS[f][0], max_size=LENGTHS[f][1]).map(lambda p: encode(f, p)))
any_frames = st.one_of(report_frames, host_frames, raw_frames)
# Noise: random bytes and false starts the parser must reject whatever follows them.
false_starts = st.sampled_from([b"\xaa", b"\xaa\x55", b"\xaa\x55\xaa\x55", b"\xaa\x55\x0b", b"\xaa\x55\xff\x03",
                                b"\xaa\x55\x03\x00", b"\xaa\x55\x07\x05", b"\xaa\xaa\x55\x06\x09"])
noise = st.lists(st.one_of(st.binary(max_size=24), false_starts), max_size=4).map(b"".join)


def cuts_of(data: st.DataObject, stream: bytes) -> list[int]:
    return data.draw(st.lists(st.integers(0, len(stream)), max_size=24), label="cuts")


# ---------------------------------------------------------------------------------------------------------------
# Encoders against the known-good frames; the CRC


@pytest.mark.parametrize(("encoder", "wire"), [(e, w) for _, e, w in KNOWN_FRAMES], ids=KNOWN_IDS)
def test_the_encoders_reproduce_the_known_good_frames_byte_for_byte(encoder: Callable[[], bytes], wire: str) -> None:
    assert encoder() == bytes.fromhex(wire)


def test_the_crc_table_starts_with_the_maxim_entries() -> None:
    assert len(CRC8_TABLE) == 256
    assert CRC8_TABLE[:8] == (0, 94, 188, 226, 97, 63, 221, 131)


def test_the_crc_is_crc8_maxim_by_its_check_value() -> None:
    assert crc8(b"123456789") == 0xA1  # the CRC catalogue's check value of CRC-8/MAXIM-DOW
    assert crc8(b"") == 0


@pytest.mark.parametrize("wire", [w for _, _, w in KNOWN_FRAMES], ids=KNOWN_IDS)
def test_the_crc_of_a_known_frames_body_is_its_last_byte(wire: str) -> None:
    frame = bytes.fromhex(wire)
    assert crc8(frame[2:-1]) == frame[-1]


def test_a_frame_is_its_encoding() -> None:
    payload = bytes.fromhex("78 05 64 00 64 00 05 00")
    assert Frame(Function.BUZZER, payload).to_bytes() == buzzer_frame(1400, 100, 100, 5)
    assert encode(Function.SYS, b"") == HEADER + bytes((0, 0, 0))


def test_stop_motors_frame_sets_every_motor_to_zero() -> None:
    assert stop_motors_frame() == motors_frame({0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0})
    assert decode_command(parse(stop_motors_frame())) == MotorSpeeds({0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0})


def test_motor_indices_go_out_in_ascending_order() -> None:
    assert motors_frame({3: -0.5, 1: 0.5, 0: 0.5, 2: -0.5}) == motors_frame({0: 0.5, 1: 0.5, 2: -0.5, 3: -0.5})


def test_the_torque_codes_are_the_right_way_round() -> None:
    assert bus_servo_torque_frame(7, True) == encode(Function.BUS_SERVO, bytes((0x0C, 7)))
    assert bus_servo_torque_frame(7, False) == encode(Function.BUS_SERVO, bytes((0x0B, 7)))
    assert (BUS_SERVO_TORQUE_ON, BUS_SERVO_TORQUE_OFF) == (0x0C, 0x0B)


@pytest.mark.parametrize(
    "call",
    [
        lambda: pwm_servos_frame(20, {1: 400}),
        lambda: pwm_servos_frame(20, {1: 2501}),
        lambda: pwm_servos_frame(20, {0: 1500}),
        lambda: pwm_servos_frame(20, {5: 1500}),
        lambda: pwm_servos_frame(20, {}),
        lambda: pwm_servos_frame(65536, {1: 1500}),
        lambda: bus_servos_frame(20, {9: 1001}),
        lambda: bus_servos_frame(20, {9: -1}),
        lambda: bus_servos_frame(20, {254: 500}),
        lambda: bus_servos_frame(-1, {9: 500}),
        lambda: bus_servos_frame(20, dict.fromkeys(range(17), 500)),
        lambda: motors_frame({4: 0.5}),
        lambda: motors_frame({-1: 0.5}),
        lambda: motors_frame({0: 0.1, 1: 0.1, 2: 0.1, 3: 0.1, 4: 0.1}),
        lambda: motors_frame({}),
        lambda: motors_frame({0: math.nan}),
        lambda: motors_frame({0: math.inf}),
        lambda: motors_frame({0: 1e39}),
        lambda: motor_stop_mask_frame(16),
        lambda: motor_stop_mask_frame(-1),
        lambda: buzzer_frame(65536, 0, 0, 0),
        lambda: buzzer_frame(1000, -1, 0, 0),
        lambda: led_frame(256, 100, 100, 1),
        lambda: led_frame(1, 100, 100, 65536),
        lambda: bus_servo_read_frame(BUS_SERVO_TORQUE_ON, 1),
        lambda: bus_servo_read_frame(BUS_SERVO_READ_POSITION, 300),
        lambda: bus_servo_torque_frame(255, True),
        lambda: battery_report_frame(70000),
        lambda: imu_report_frame(0, 0, math.nan, 0, 0, 0),
        lambda: key_report_frame(1, 256),
        lambda: bus_servo_reply_frame(1, BUS_SERVO_READ_TEMPERATURE, True, 256),
        lambda: bus_servo_reply_frame(1, BUS_SERVO_READ_POSITION, True, 40000),
        lambda: bus_servo_reply_frame(1, BUS_SERVO_READ_VOLTAGE, True, -1),
        lambda: bus_servo_reply_frame(1, BUS_SERVO_TORQUE_OFF, True, 0),
        lambda: encode(11, b""),
        lambda: encode(-1, b""),
        lambda: encode(Function.OLED, bytes(256)),
    ],
)
def test_the_encoders_reject_out_of_range_values_with_value_error(call: Callable[[], bytes]) -> None:
    with pytest.raises(ValueError):
        call()


@pytest.mark.parametrize("call", [lambda: pwm_servos_frame(20, {1: 1500.0}), lambda: motors_frame({0: "0.5"}),
                                  lambda: buzzer_frame(1400.5, 100, 100, 5)])
def test_the_encoders_reject_values_of_the_wrong_type_with_type_error(call: Callable[[], bytes]) -> None:
    with pytest.raises(TypeError):
        call()


# ---------------------------------------------------------------------------------------------------------------
# Decoders


@pytest.mark.parametrize(("wire", "report"), [(w, r) for _, w, r in REPORTS], ids=REPORT_IDS)
def test_a_frame_split_at_every_byte_boundary_is_decoded(wire: bytes, report: object) -> None:
    for cut in range(len(wire) + 1):
        parser = FrameParser()
        first = parser.feed(wire[:cut])
        frames = first + parser.feed(wire[cut:])
        assert first == [] or cut == len(wire)
        assert [decode_report(f) for f in frames] == [report], cut
        assert parser.frames == 1
        assert parser.skipped_bytes == parser.crc_errors == parser.length_errors == parser.function_errors == 0


@pytest.mark.parametrize(("wire", "report"), [(w, r) for _, w, r in REPORTS], ids=REPORT_IDS)
def test_a_frame_fed_byte_by_byte_is_decoded(wire: bytes, report: object) -> None:
    parser = FrameParser()
    frames = [f for i in range(len(wire)) for f in parser.feed(wire[i:i + 1])]
    assert [decode_report(f) for f in frames] == [report]


@pytest.mark.parametrize(
    ("wire", "command"),
    [
        (motors_frame({0: 0.5, 3: -1.25}), MotorSpeeds({0: 0.5, 3: -1.25})),
        (motor_stop_mask_frame(0b0101), MotorStop((0, 2))),
        (motor_stop_mask_frame(0), MotorStop(())),
        (encode(Function.MOTOR, bytes((0x02, 1))), MotorStop((1,))),
        (buzzer_frame(1400, 100, 100, 5), BuzzerCommand(1400, 100, 100, 5)),
        (buzzer_frame(0, 0, 0, 0), BuzzerCommand(0, 0, 0, 0)),
        (led_frame(1, 200, 300, 4), LedCommand(1, 200, 300, 4)),
        (pwm_servos_frame(20, {1: 1500, 4: 500}), ServoMove(False, 20, {1: 1500, 4: 500})),
        (bus_servos_frame(20, {9: 500}), ServoMove(True, 20, {9: 500})),
        (bus_servos_frame(1000, dict.fromkeys(range(16), 1000)), ServoMove(True, 1000, dict.fromkeys(range(16), 1000))),
        (bus_servo_read_frame(BUS_SERVO_READ_VOLTAGE, 3), BusServoRequest(BUS_SERVO_READ_VOLTAGE, 3)),
        (bus_servo_torque_frame(9, True), BusServoRequest(0x0C, 9)),
        (bus_servo_torque_frame(9, False), BusServoRequest(0x0B, 9)),
    ],
    ids=["motors", "stop mask", "stop mask none", "stop one", "buzzer", "buzzer silence", "led", "pwm servos",
         "bus servo", "16 bus servos", "servo read", "torque on", "torque off"],
)
def test_decode_command_gives_back_what_the_host_encoders_sent(wire: bytes, command: object) -> None:
    frame = parse(wire)
    assert decode_command(frame) == command
    assert decode_report(frame) is None


@pytest.mark.parametrize("wire", [w for _, w, _ in REPORTS], ids=REPORT_IDS)
def test_a_report_is_no_command(wire: bytes) -> None:
    assert decode_command(parse(wire)) is None


@pytest.mark.parametrize(
    "frame",
    [
        Frame(Function.SYS, bytes((0x05, 0x10, 0x20))),  # another sub-command
        Frame(Function.SYS, bytes((0x04, 0x10))),  # too short
        Frame(Function.SYS, bytes((0x04, 0x10, 0x20, 0x00))),  # too long
        Frame(Function.IMU, bytes(20)),
        Frame(Function.KEY, bytes(3)),
        Frame(Function.BUS_SERVO, bytes((1, 0x06, 0, 1, 2))),  # not a read code
        Frame(Function.BUS_SERVO, bytes((1, BUS_SERVO_READ_POSITION, 0, 1))),  # value cut short
        Frame(Function.BUS_SERVO, bytes((1, BUS_SERVO_READ_TEMPERATURE, 0, 1, 2))),  # value too long
        Frame(Function.GAMEPAD, bytes(7)),
        Frame(42, bytes(3)),
        Frame(-1, b""),
    ],
)
def test_decode_report_gives_none_for_a_frame_that_is_no_well_formed_report(frame: Frame) -> None:
    assert decode_report(frame) is None


@pytest.mark.parametrize(
    "frame",
    [
        Frame(Function.MOTOR, bytes((0x01, 0))),  # no motors
        Frame(Function.MOTOR, bytes((0x01, 2)) + bytes(5)),  # count says 2, one given
        Frame(Function.MOTOR, bytes((0x01, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0))),  # the same motor twice
        Frame(Function.MOTOR, bytes((0x04, 0))),  # unknown sub-command
        Frame(Function.MOTOR, bytes((0x02, 0, 0))),
        Frame(Function.BUZZER, bytes(7)),
        Frame(Function.LED, bytes(8)),
        Frame(Function.PWM_SERVO, bytes((0x01, 20, 0, 2, 1, 0xDC, 0x05))),  # count says 2, one given
        Frame(Function.BUS_SERVO, bytes((0x01, 20, 0, 2, 9, 0xF4, 0x01, 9, 0xF4, 0x01))),  # the same servo twice
        Frame(Function.BUS_SERVO, bytes((0x06, 1))),  # not a request code
        Frame(Function.BUS_SERVO, bytes((BUS_SERVO_READ_POSITION, 1, 0))),
        Frame(Function.OLED, b"hello"),
        Frame(99, b""),
    ],
)
def test_decode_command_gives_none_for_a_frame_that_is_no_well_formed_command(frame: Frame) -> None:
    assert decode_command(frame) is None


@settings(max_examples=200, deadline=None)
@given(st.integers(-5, 300), st.binary(max_size=300))
def test_the_decoders_never_raise(function: int, payload: bytes) -> None:
    frame = Frame(function, payload)
    decode_report(frame)
    decode_command(frame)


@settings(max_examples=100, deadline=None)
@given(u16, st.tuples(f32, f32, f32, f32, f32, f32), u8, u8, read_subs, bus_ids, st.data())
def test_decode_report_gives_back_the_values_of_every_report(mv: int, imu: tuple[float, ...], key: int, event: int,
                                                             sub: int, sid: int, data: st.DataObject) -> None:
    assert decode_report(parse(battery_report_frame(mv))) == BatteryReport(mv)
    assert decode_report(parse(imu_report_frame(*imu))) == ImuReport(*imu)
    assert decode_report(parse(key_report_frame(key, event))) == KeyReport(key, event)
    value = data.draw({BUS_SERVO_READ_POSITION: st.integers(-0x8000, 0x7FFF), BUS_SERVO_READ_VOLTAGE: u16,
                       BUS_SERVO_READ_TEMPERATURE: u8}[sub])
    ok = data.draw(st.booleans())
    reply = decode_report(parse(bus_servo_reply_frame(sid, sub, ok, value)))
    assert reply == BusServoReply(sid, sub, ok, value if ok else None)


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.integers(0, 3), f32, min_size=1), u16,
       st.dictionaries(st.integers(1, 4), st.integers(500, 2500), min_size=1),
       st.dictionaries(bus_ids, st.integers(0, 1000), min_size=1, max_size=16), st.tuples(u16, u16, u16, u16))
def test_decode_command_round_trips_random_host_frames(rps: dict[int, float], duration: int, pulses: dict[int, int],
                                                       positions: dict[int, int],
                                                       beep: tuple[int, int, int, int]) -> None:
    assert decode_command(parse(motors_frame(rps))) == MotorSpeeds(rps)
    assert decode_command(parse(pwm_servos_frame(duration, pulses))) == ServoMove(False, duration, pulses)
    assert decode_command(parse(bus_servos_frame(duration, positions))) == ServoMove(True, duration, positions)
    assert decode_command(parse(buzzer_frame(*beep))) == BuzzerCommand(*beep)
    assert decode_command(parse(led_frame(beep[0] & 0xFF, *beep[1:]))) == LedCommand(beep[0] & 0xFF, *beep[1:])


# ---------------------------------------------------------------------------------------------------------------
# The parser


def test_garbage_before_between_and_after_frames_is_skipped() -> None:
    a, b = battery_report_frame(7400), key_report_frame(1, 1)
    garbage = [b"\x00\x01\xff\x55\x13", b"\x55\x55\x00", b"\x42" * 50]
    parser = FrameParser()
    frames = parser.feed(garbage[0] + a + garbage[1] + b + garbage[2])
    assert frames == [parse(a), parse(b)]
    assert parser.skipped_bytes == sum(map(len, garbage))


def test_a_frame_with_a_bad_crc_is_rejected_and_the_next_good_frame_is_found() -> None:
    bad = bytearray(battery_report_frame(7400))
    bad[-1] ^= 0xFF
    good = key_report_frame(2, 0x40)
    parser = FrameParser()
    assert parser.feed(bytes(bad) + good) == [parse(good)]
    assert parser.crc_errors == 1
    assert parser.frames == 1


@pytest.mark.parametrize("function", range(11, 256))
def test_function_codes_from_11_up_are_rejected(function: int) -> None:
    body = bytes((function, 2, 1, 1))
    bogus = HEADER + body + bytes((crc8(body),))
    good = key_report_frame(1, 1)
    parser = FrameParser()
    assert parser.feed(bogus + good) == [parse(good)]
    assert parser.function_errors == 1


def test_a_function_code_from_11_up_is_rejected_before_its_length_arrives() -> None:
    parser = FrameParser()
    assert parser.feed(b"\xaa\x55\x0b") == []
    assert parser.function_errors == 1
    assert parser.skipped_bytes == 3


@pytest.mark.parametrize("function", list(Function))
def test_lengths_outside_a_functions_range_are_rejected(function: Function) -> None:
    low, high = LENGTHS[function]
    good = battery_report_frame(7000)
    for length in (low - 1, high + 1):
        if not 0 <= length <= 255:
            continue
        parser = FrameParser()
        assert parser.feed(encode(function, bytes(length)) + good) == [parse(good)], length
        assert parser.length_errors == 1


def test_every_function_has_a_bounded_length_range() -> None:
    assert set(LENGTHS) == set(Function)
    assert all(1 <= low <= high <= 255 for low, high in LENGTHS.values())
    assert LENGTHS[Function.MOTOR] == (2, 22)
    assert LENGTHS[Function.IMU] == (24, 24)
    assert LENGTHS[Function.KEY] == (2, 2)


@pytest.mark.parametrize("prefix", [b"\xaa\x55", b"\xaa\x55\xaa\x55", b"\xaa\xaa\x55", b"\xaa", b"\xaa\x55\x00"])
def test_a_frame_right_after_a_false_header_is_found(prefix: bytes) -> None:
    good = imu_report_frame(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    assert FrameParser().feed(prefix + good) == [parse(good)]


def test_a_frame_inside_a_rejected_candidate_is_found() -> None:
    # A false header promising an OLED frame of 64 bytes swallows the next two frames until its CRC proves it false.
    a, b = key_report_frame(1, 0x20), battery_report_frame(7100)
    parser = FrameParser()
    assert parser.feed(b"\xaa\x55\x0a\x40" + a + b) == []  # still waiting for the candidate's bytes
    assert parser.feed(FLUSH) == [parse(a), parse(b)]
    assert parser.crc_errors == 1


def test_an_incomplete_frame_is_kept_until_it_completes() -> None:
    wire = motors_frame({0: 1.0})
    parser = FrameParser()
    assert parser.feed(wire[:-1]) == []
    assert parser.feed(wire[-1:]) == [parse(wire)]


@pytest.mark.parametrize("kind", ["bytes", "bytearray", "memoryview", "strided memoryview", "u16 memoryview"])
def test_feed_takes_any_bytes_like_chunk(kind: str) -> None:
    wire = battery_report_frame(7400)  # 8 bytes: a whole number of u16 for the u16 view
    chunk = {
        "bytes": wire,
        "bytearray": bytearray(wire),
        "memoryview": memoryview(wire),
        "strided memoryview": memoryview(bytes(b for c in wire for b in (c, 0)))[::2],
        "u16 memoryview": memoryview(array.array("H", wire)),
    }[kind]
    assert FrameParser().feed(chunk) == [parse(battery_report_frame(7400))]


def test_the_buffer_stays_bounded_under_false_headers() -> None:
    stream = (b"\xaa\x55\x0a\x40" + bytes(range(60))) * 1000  # a false candidate of the largest size, again and again
    parser = FrameParser()
    frames: list[Frame] = []
    for at in range(0, len(stream), 1000):
        frames += parser.feed(stream[at:at + 1000])
        assert_accounted(parser, at + len(stream[at:at + 1000]), frames)
        assert len(parser._buffer) < MAX_FRAME  # noqa: SLF001 - the bound itself, not only the counters' sum


@pytest.mark.parametrize("wire", [w for _, _, w in KNOWN_FRAMES] + [r.hex() for _, r, _ in REPORTS],
                         ids=KNOWN_IDS + REPORT_IDS)
def test_every_single_bit_flip_of_a_frame_is_rejected(wire: str) -> None:
    frame = bytes.fromhex(wire)
    for bit in range(8 * len(frame)):
        flipped = bytearray(frame)
        flipped[bit // 8] ^= 1 << bit % 8
        stream = bytes(flipped) + FLUSH
        frames = FrameParser().feed(stream)
        assert parse(frame) not in frames
        assert_found_in_order(frames, stream)
        if bit // 8 != 3:  # outside the length byte the span is unchanged: the CRC catches every single-bit error
            assert frames == [], bit


# ---------------------------------------------------------------------------------------------------------------
# The parser under random input


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.binary(max_size=256), false_starts), max_size=12).map(b"".join), st.data())
def test_random_bytes_never_raise_and_give_only_frames_with_a_good_crc(stream: bytes, data: st.DataObject) -> None:
    parser = FrameParser()
    frames = feed_all(parser, stream, cuts_of(data, stream))
    assert parser.frames == len(frames)
    assert_found_in_order(frames, stream)
    assert_accounted(parser, len(stream), frames)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(noise, any_frames), max_size=8), noise, st.data())
def test_frames_embedded_in_noise_are_all_found_in_order(pieces: list[tuple[bytes, bytes]], tail: bytes,
                                                         data: st.DataObject) -> None:
    stream = b"".join(n + f for n, f in pieces) + tail + FLUSH
    parser = FrameParser()
    frames = feed_all(parser, stream, cuts_of(data, stream))
    embedded = [parse(f) for _, f in pieces]
    assert is_subsequence(embedded, frames)
    assert_found_in_order(frames, stream)
    assert_accounted(parser, len(stream), frames)


@settings(max_examples=200, deadline=None)
@given(any_frames, st.data())
def test_a_frame_with_flipped_bits_is_never_accepted_as_the_original(wire: bytes, data: st.DataObject) -> None:
    bits = data.draw(st.sets(st.integers(0, 8 * len(wire) - 1), min_size=1, max_size=4), label="bits")
    flipped = bytearray(wire)
    for bit in bits:
        flipped[bit // 8] ^= 1 << bit % 8
    stream = bytes(flipped) + FLUSH
    frames = feed_all(FrameParser(), stream, cuts_of(data, stream))
    assert parse(wire) not in frames
    assert_found_in_order(frames, stream)  # whatever got through has the CRC it must have
    if len(bits) == 1 and next(iter(bits)) // 8 != 3:
        assert not any(stream.startswith(f.to_bytes()) for f in frames)
