"""Serial-protocol fuzz: the board's frame parser on random bytes with embedded frames, then on bit-flipped frames.

    python benchmarks/serial_fuzz.py [--bytes 1000000] [--frames 20000] [--flips 100000] [--seed 0] [--json]

Phase 1 feeds ``--bytes`` random bytes with ``--frames`` valid frames (board reports of all four kinds and host
commands, random values) inserted at random positions. Phase 2 feeds ``--flips`` valid frames, each with 1 to 8
of its bits flipped (half of them a single bit), each followed by an intact frame. Both phases go in in random
chunks of 1..4096 bytes. Every frame the parser accepts is looked up, with the CRC it must have, in the stream
after the previous one: one that is not there got through with a bad CRC. Exit status 1 if feed ever raised, a
bad CRC got through, an embedded frame of phase 1 was missed, or a flipped frame came out as its original.
"""

from __future__ import annotations

import argparse
import bisect
import json
import random
import sys
import time
from collections.abc import Callable

from roverbt.hardware.serial import protocol as p

CHUNK = (1, 4096)


def report_frames(rng: random.Random) -> list[Callable[[], bytes]]:
    """Makers of random board reports: battery, IMU, key, bus-servo replies."""
    def reply() -> bytes:
        sub = rng.choice((p.BUS_SERVO_READ_POSITION, p.BUS_SERVO_READ_VOLTAGE, p.BUS_SERVO_READ_TEMPERATURE))
        value = {p.BUS_SERVO_READ_POSITION: rng.randrange(-0x8000, 0x8000),
                 p.BUS_SERVO_READ_VOLTAGE: rng.randrange(0x10000), p.BUS_SERVO_READ_TEMPERATURE: rng.randrange(256)}
        return p.bus_servo_reply_frame(rng.randrange(254), sub, rng.random() < 0.9, value[sub])

    return [
        lambda: p.battery_report_frame(rng.randrange(6000, 12600)),
        lambda: p.imu_report_frame(*(rng.uniform(-2, 2) for _ in range(3)),
                                   *(rng.uniform(-500, 500) for _ in range(3))),
        lambda: p.key_report_frame(rng.choice((1, 2)), rng.randrange(256)),
        reply,
    ]


def host_frames(rng: random.Random) -> list[Callable[[], bytes]]:
    """Makers of random host commands: every host encoder."""
    def motors() -> bytes:
        return p.motors_frame({i: rng.uniform(-5, 5) for i in rng.sample(range(4), rng.randint(1, 4))})

    return [
        motors,
        p.stop_motors_frame,
        lambda: p.motor_stop_mask_frame(rng.randrange(16)),
        lambda: p.buzzer_frame(*(rng.randrange(0x10000) for _ in range(4))),
        lambda: p.led_frame(rng.randrange(256), *(rng.randrange(0x10000) for _ in range(3))),
        lambda: p.pwm_servos_frame(rng.randrange(0x10000), {i: rng.randint(500, 2500)
                                                            for i in rng.sample(range(1, 5), rng.randint(1, 4))}),
        lambda: p.bus_servos_frame(rng.randrange(0x10000), {i: rng.randint(0, 1000)
                                                            for i in rng.sample(range(254), rng.randint(1, 16))}),
        lambda: p.bus_servo_read_frame(rng.choice((p.BUS_SERVO_READ_POSITION, p.BUS_SERVO_READ_VOLTAGE,
                                                   p.BUS_SERVO_READ_TEMPERATURE)), rng.randrange(254)),
        lambda: p.bus_servo_torque_frame(rng.randrange(254), rng.random() < 0.5),
    ]


def feed(parser: p.FrameParser, stream: bytes, rng: random.Random) -> tuple[list[p.Frame], int, float]:
    """(frames accepted, exceptions raised, seconds spent in feed) over ``stream`` in random chunks."""
    frames: list[p.Frame] = []
    errors = 0
    seconds = 0.0
    view = memoryview(stream)
    at = 0
    while at < len(stream):
        size = rng.randint(*CHUNK)
        chunk = view[at:at + size]
        at += size
        t0 = time.perf_counter()
        try:
            frames += parser.feed(chunk)
        except Exception:  # noqa: BLE001 - counting them is the point
            errors += 1
        seconds += time.perf_counter() - t0
    return frames, errors, seconds


def locate(frames: list[p.Frame], stream: bytes) -> tuple[list[int], int]:
    """(stream offset of each accepted frame, -1 where absent; the number absent): each looked up after the last."""
    offsets = []
    cursor = missing = 0
    for frame in frames:
        wire = frame.to_bytes()
        at = stream.find(wire, cursor)
        offsets.append(at)
        if at < 0:
            missing += 1
        else:
            cursor = at + len(wire)
    return offsets, missing


def match(expected_at: list[int], offsets: list[int]) -> tuple[int, list[int]]:
    """(how many frames expected at ``expected_at`` came out there; indices of the frames that came out elsewhere).

    ``locate`` finds each accepted frame where the parser took it (a copy earlier in the stream would have been
    accepted first), so a frame found at an expected frame's offset is that frame.
    """
    expected = set(expected_at)
    extra = [i for i, at in enumerate(offsets) if at not in expected]
    return len(offsets) - len(extra), extra


def phase_embedded(rng: random.Random, n_bytes: int, n_frames: int) -> dict:
    makers = report_frames(rng) + host_frames(rng)
    noise = rng.randbytes(n_bytes)
    wires = [rng.choice(makers)() for _ in range(n_frames)]
    cuts = sorted(rng.randrange(n_bytes + 1) for _ in range(n_frames))
    parts, last, at, expected_at = [], 0, 0, []
    for cut, wire in zip(cuts, wires, strict=True):
        parts += [noise[last:cut], wire]
        expected_at.append(at + cut - last)
        at += cut - last + len(wire)
        last = cut
    parts += [noise[last:], bytes(p.MAX_FRAME_SIZE)]  # zeros let a candidate still waiting at the end complete
    stream = b"".join(parts)
    parser = p.FrameParser()
    frames, errors, seconds = feed(parser, stream, rng)
    offsets, bad_crc = locate(frames, stream)
    found, extra = match(expected_at, offsets)
    return {"bytes_fed": len(stream), "noise_bytes": n_bytes, "exceptions": errors, "frames_embedded": len(wires),
            "embedded_found": found, "extra_frames_from_noise": len(extra), "bad_crc_accepts": bad_crc,
            "crc_errors": parser.crc_errors, "length_errors": parser.length_errors,
            "function_errors": parser.function_errors, "skipped_bytes": parser.skipped_bytes,
            "seconds_in_feed": seconds, "mb_per_s": len(stream) / seconds / 1e6}


def phase_flips(rng: random.Random, n_frames: int) -> dict:
    makers = report_frames(rng) + host_frames(rng)
    parts: list[bytes] = []
    originals: list[bytes] = []
    starts: list[int] = []  # offset of each flipped frame in the stream; its intact frame follows it
    multi: list[bool] = []
    intact_at: list[int] = []
    at = 0
    for _ in range(n_frames):
        wire = rng.choice(makers)()
        count = 1 if rng.random() < 0.5 else rng.randint(2, 8)
        flipped = bytearray(wire)
        for bit in rng.sample(range(8 * len(wire)), count):
            flipped[bit // 8] ^= 1 << bit % 8
        intact = rng.choice(makers)()
        parts += [bytes(flipped), intact]
        originals.append(wire)
        starts.append(at)
        multi.append(count > 1)
        intact_at.append(at + len(wire))
        at += len(wire) + len(intact)
    parts.append(bytes(p.MAX_FRAME_SIZE))
    stream = b"".join(parts)
    parser = p.FrameParser()
    frames, errors, seconds = feed(parser, stream, rng)
    offsets, bad_crc = locate(frames, stream)
    found, extra = match(intact_at, offsets)
    as_original = single_fa = multi_fa = 0
    for i in extra:  # a frame the parser made of flipped bytes: blame the flipped frame before it
        if offsets[i] < 0:
            continue
        k = bisect.bisect_right(starts, offsets[i]) - 1
        as_original += offsets[i] == starts[k] and frames[i].to_bytes() == originals[k]
        if multi[k]:
            multi_fa += 1
        else:
            single_fa += 1
    n_multi = sum(multi)
    return {"bytes_fed": len(stream), "exceptions": errors, "flipped_frames": n_frames,
            "single_flip_frames": n_frames - n_multi, "multi_flip_frames": n_multi, "false_accepts": len(extra),
            "false_accepts_single_flip": single_fa, "false_accepts_multi_flip": multi_fa,
            "accepted_as_original": as_original, "bad_crc_accepts": bad_crc, "intact_frames": len(intact_at),
            "intact_found": found, "crc_errors": parser.crc_errors, "length_errors": parser.length_errors,
            "function_errors": parser.function_errors, "seconds_in_feed": seconds,
            "mb_per_s": len(stream) / seconds / 1e6}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bytes", type=int, default=1_000_000, help="random noise bytes of phase 1")
    parser.add_argument("--frames", type=int, default=20_000, help="valid frames embedded in the noise")
    parser.add_argument("--flips", type=int, default=100_000, help="bit-flipped frames of phase 2")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    t0 = time.perf_counter()
    one = phase_embedded(rng, args.bytes, args.frames)
    two = phase_flips(rng, args.flips)
    total_bytes = one["bytes_fed"] + two["bytes_fed"]
    total_s = one["seconds_in_feed"] + two["seconds_in_feed"]
    failed = (one["exceptions"] + two["exceptions"] > 0 or one["bad_crc_accepts"] + two["bad_crc_accepts"] > 0
              or one["embedded_found"] < one["frames_embedded"] or two["accepted_as_original"] > 0)
    summary = {"seed": args.seed, "embedded": one, "flips": two, "bytes_fed": total_bytes,
               "mb_per_s": total_bytes / total_s / 1e6, "wall_s": time.perf_counter() - t0, "ok": not failed}
    if args.json:
        print(json.dumps(summary, indent=2))
        return int(failed)
    print(f"phase 1, noise with embedded frames: {one['bytes_fed']} bytes fed ({one['noise_bytes']} noise), "
          f"exceptions {one['exceptions']}")
    print(f"  frames embedded {one['frames_embedded']}, found {one['embedded_found']}, "
          f"extra valid frames formed by the noise {one['extra_frames_from_noise']}, "
          f"accepted with a bad CRC {one['bad_crc_accepts']}")
    print(f"  rejected candidates: crc {one['crc_errors']}, length {one['length_errors']}, "
          f"function {one['function_errors']}; skipped bytes {one['skipped_bytes']}; {one['mb_per_s']:.2f} MB/s")
    print(f"phase 2, bit-flipped frames: {two['bytes_fed']} bytes fed, exceptions {two['exceptions']}")
    print(f"  flipped frames {two['flipped_frames']} ({two['single_flip_frames']} single-bit, "
          f"{two['multi_flip_frames']} 2..8 bits), each followed by an intact frame: {two['intact_found']}/"
          f"{two['intact_frames']} intact found (the rest swallowed by false accepts)")
    rate = two["false_accepts_multi_flip"] / max(two["multi_flip_frames"], 1)
    print(f"  false accepts (a different frame with a good CRC made of flipped bytes) {two['false_accepts']}: "
          f"single-bit {two['false_accepts_single_flip']}, multi-bit {two['false_accepts_multi_flip']} "
          f"({rate * 256:.2f}/256 of multi-bit cases); accepted as the original {two['accepted_as_original']}; "
          f"accepted with a bad CRC {two['bad_crc_accepts']}")
    print(f"  rejected candidates: crc {two['crc_errors']}, length {two['length_errors']}, "
          f"function {two['function_errors']}; {two['mb_per_s']:.2f} MB/s")
    print(f"total {total_bytes} bytes in {total_s:.2f} s of feed: {summary['mb_per_s']:.2f} MB/s; "
          f"wall {summary['wall_s']:.1f} s; {'ok' if not failed else 'FAILED'}")
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
