"""``roverbt board``: check the controller board (info, beep, a wheel test) or stand in for it (emulate)."""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from typing import Any

from roverbt.common.chassis_geometry import CHASSIS_TYPES, chassis_for
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.config import SerialConfig
from roverbt.hardware.serial.emulator import FAULTS, BoardEmulator
from roverbt.hardware.serial.link import SerialLink
from roverbt.hardware.serial.wheels import STEERING_SERVO

WHEEL_NAMES = ("front-left", "rear-left", "front-right", "rear-right")
INFO_SERVOS = (STEERING_SERVO,)


class BoardUsageError(ValueError):
    """Bad ``roverbt board`` input."""


def add_board_parser(sub: argparse._SubParsersAction, positive_float) -> None:
    board = sub.add_parser("board", help="the robot's controller board: info, beep, wheel test, emulator")
    actions = board.add_subparsers(dest="board_command", required=True, parser_class=type(board))

    def port_option(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--port", metavar="DEVICE", help="the board's port (default from the config: /dev/rrc)")

    info = actions.add_parser("info", help="battery, IMU and what the firmware answers: a quick check")
    port_option(info)
    info.add_argument("--seconds", type=positive_float, default=1.2, help="how long to listen (default 1.2)")
    info.add_argument("--json", action="store_true", help="one JSON object")

    beep = actions.add_parser("beep", help="sound the buzzer")
    port_option(beep)
    beep.add_argument("--frequency", type=positive_float, default=1900.0, help="Hz (default 1900)")
    beep.add_argument("--on", type=positive_float, default=0.1, help="seconds on (default 0.1)")
    beep.add_argument("--repeat", type=int, default=1, help="how many times (default 1)")

    wheels = actions.add_parser("wheels", help="turn each wheel in turn, slowly (lift the robot first)")
    port_option(wheels)
    wheels.add_argument("--test", action="store_true", required=True, help="run the wheel test")
    wheels.add_argument("--rps", type=positive_float, default=0.3, help="wheel speed, rev/s (default 0.3)")
    wheels.add_argument("--seconds", type=positive_float, default=1.0, help="per wheel (default 1.0)")
    wheels.add_argument("--yes", action="store_true", help="do not ask before the wheels turn")

    emulate = actions.add_parser("emulate", help="a stand-in board on a pseudo-terminal (prints its path)")
    emulate.add_argument("--chassis", choices=CHASSIS_TYPES,
                         help="whose wheels it integrates (default: from MACHINE_TYPE, else mecanum)")
    emulate.add_argument("--battery-mv", type=int, default=12_300, help="the battery it reports (default 12300)")
    emulate.add_argument("--duration", type=positive_float, metavar="S", help="stop after S seconds (default: Ctrl-C)")
    emulate.add_argument("--fault", choices=FAULTS, help="silent: stop answering; garbage: answer noise; "
                                                         "vanish: close the pty")
    emulate.add_argument("--fault-after", type=positive_float, default=5.0, metavar="S",
                         help="when the fault starts (default 5 s)")


def _connect(args: argparse.Namespace) -> SerialLink:
    from roverbt.hardware.serial.backend import connect

    config = SerialConfig()
    return connect(args.port or config.port, config)


def cmd_board(args: argparse.Namespace) -> int:
    command = args.board_command
    if command == "emulate":
        return _emulate(args)
    link = _connect(args)
    try:
        if command == "info":
            return _info(link, args)
        if command == "beep":
            if args.repeat < 1:
                raise BoardUsageError("--repeat must be at least 1")
            link.send("buzzer", p.buzzer_frame(round(args.frequency), round(args.on * 1000), 0, args.repeat))
            link.flush()
            print(f"beep: {args.frequency:.0f} Hz, {args.on:.2f} s x{args.repeat} sent to {link.name}")
            return 0
        return _wheel_test(link, args)
    finally:
        link.close(p.stop_motors_frame())


def _info(link: SerialLink, args: argparse.Namespace) -> int:
    start_reports = link.reports
    time.sleep(args.seconds)
    servos: dict[str, Any] = {}
    for sid in INFO_SERVOS:
        reply = link.request_servo(p.BUS_SERVO_READ_POSITION, sid)
        servos[str(sid)] = None if reply is None else (reply.value if reply.ok else "error")
    imu = link.imu
    out: dict[str, Any] = {
        "port": link.name,
        "battery_v": None if link.battery_mv is None else round(link.battery_mv / 1000, 3),
        "imu": None if imu is None else {"accel_g": [round(v, 3) for v in (imu.ax_g, imu.ay_g, imu.az_g)],
                                         "gyro_dps": [round(v, 2) for v in (imu.gx_dps, imu.gy_dps, imu.gz_dps)]},
        "reports_per_s": round((link.reports - start_reports) / args.seconds, 1),
        "bus_servo_positions": servos,
        "crc_errors": link.parser.crc_errors,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"board on {out['port']}")
    battery = "no report yet (it comes about once a second)" if out["battery_v"] is None else f"{out['battery_v']} V"
    print(f"  battery:   {battery}")
    if imu is None:
        print("  IMU:       no report")
    else:
        print(f"  IMU:       accel {out['imu']['accel_g']} g, gyro {out['imu']['gyro_dps']} deg/s")
    print(f"  reports:   {out['reports_per_s']} per second, {out['crc_errors']} with a bad CRC")
    for sid, value in servos.items():
        answer = "no answer" if value is None else f"position {value}"
        print(f"  bus servo {sid}: {answer}")
    return 0


def _wheel_test(link: SerialLink, args: argparse.Namespace) -> int:
    print("WARNING: each wheel will turn in turn. Lift the robot so that no wheel touches the ground.",
          file=sys.stderr)
    if not args.yes:
        if not sys.stdin.isatty():
            raise BoardUsageError("the wheel test asks before the wheels turn: run it in a terminal, or add --yes "
                                  "once the robot is lifted")
        input("Press Enter when the robot is lifted (Ctrl-C to cancel) ")
    try:
        for index, name in enumerate(WHEEL_NAMES):
            print(f"motor {index + 1} ({name}): {args.rps:+.2f} rev/s for {args.seconds:g} s")
            link.send("motors", p.motors_frame({index: args.rps}))
            time.sleep(args.seconds)
            link.send("motors", p.stop_motors_frame())
            link.flush()
            if link.error is not None:
                raise BoardUsageError(link.error)
            time.sleep(0.3)
    finally:
        link.send("motors", p.stop_motors_frame())
        link.flush()
    print("wheel test done: every motor stopped")
    return 0


def _emulate(args: argparse.Namespace) -> int:
    try:
        chassis = chassis_for(args.chassis)
    except ValueError as exc:
        raise BoardUsageError(str(exc)) from None
    with BoardEmulator(chassis, battery_mv=args.battery_mv) as board:
        print(f"board emulator ({chassis}) on {board.port}", flush=True)
        print(f"  connect with: roverbt run lane-keeping --backend serial --port {board.port} --chassis {chassis}",
              flush=True)
        timer = None
        if args.fault is not None:
            timer = threading.Timer(args.fault_after, board.set_fault, (args.fault,))
            timer.daemon = True
            timer.start()
        started = time.monotonic()
        try:
            while args.duration is None or time.monotonic() - started < args.duration:
                time.sleep(0.05)
        except KeyboardInterrupt:
            pass
        finally:
            if timer is not None:
                timer.cancel()
        x, y, yaw = board.current_pose()
        print(f"emulator done: {board.frames_received} frames received, {len(board.motor_frames())} motor frames; "
              f"wheels drove the car to x={x:+.3f} m, y={y:+.3f} m, yaw={yaw:+.3f} rad", flush=True)
    return 0


__all__ = ["BoardUsageError", "add_board_parser", "cmd_board"]
