"""The serial backend against the board emulator: wheel kinematics, the link's queue and reports, the devices,
and ``roverbt board``'s commands (a pty pair stands in for the board's USB serial port)."""

from __future__ import annotations

import math
import os
import time

import pytest

from roverbt.cli import main
from roverbt.common.chassis_geometry import CHASSIS_TYPES, chassis_from_machine_type, geometry
from roverbt.hardware.serial import protocol as p
from roverbt.hardware.serial.backend import connect
from roverbt.hardware.serial.config import SerialConfig
from roverbt.hardware.serial.devices import CommandedOdometry, SerialBuzzer, SerialChassis, SerialImu, SerialServos
from roverbt.hardware.serial.emulator import BoardEmulator
from roverbt.hardware.serial.link import BoardOpenError, SerialLink, open_error_message
from roverbt.hardware.serial.wheels import chassis_velocity, steering_position, wheel_command


@pytest.fixture
def board():
    with BoardEmulator("mecanum") as emulator:
        yield emulator


@pytest.fixture
def link(board):
    link = connect(board.port, SerialConfig())
    yield link
    link.close(p.stop_motors_frame())


# -- wheels ----------------------------------------------------------------------------------------------------
def test_mecanum_wheels_follow_the_vendor_formula():
    g = geometry("mecanum")
    k = (g.wheelbase_m + g.track_m) / 2
    vx, vy, wz = 0.2, 0.1, 0.5
    rps = wheel_command("mecanum", vx, vy, wz).rps
    per = math.pi * g.wheel_diameter_m
    assert rps[0] == pytest.approx((vx - vy - wz * k) / per)
    assert rps[1] == pytest.approx((vx + vy - wz * k) / per)
    assert rps[2] == pytest.approx(-(vx + vy + wz * k) / per)
    assert rps[3] == pytest.approx(-(vx - vy + wz * k) / per)


def test_straight_ahead_turns_the_right_side_motors_backwards_on_every_chassis():
    for kind in CHASSIS_TYPES:
        rps = wheel_command(kind, 0.2, 0.0, 0.0).rps
        assert rps[1] > 0 and rps[3] == pytest.approx(-rps[1]), kind


@pytest.mark.parametrize("kind, command", [("mecanum", (0.2, -0.1, 0.4)), ("tank", (0.15, 0.0, -0.6)),
                                           ("ackermann", (0.2, 0.0, 0.5))])
def test_the_wheels_give_back_the_command(kind, command):
    wheels = wheel_command(kind, *command)
    assert chassis_velocity(kind, wheels.rps, wheels.steering) == pytest.approx(command, abs=2e-3)


def test_a_tank_cannot_strafe():
    assert wheel_command("tank", 0.1, 0.3, 0.0).velocity == (0.1, 0.0, 0.0)


def test_ackermann_steering_beyond_the_limit_keeps_its_sign():
    limit = geometry("ackermann").max_steer_rad
    hard_right = wheel_command("ackermann", 0.2, 0.0, -5.0)
    hard_left = wheel_command("ackermann", 0.2, 0.0, 5.0)
    assert hard_right.steering == steering_position(-limit) < 500 < hard_left.steering == steering_position(limit)
    assert hard_right.velocity[2] == pytest.approx(-0.2 * math.tan(limit) / geometry("ackermann").wheelbase_m)
    assert steering_position(math.radians(24.0)) == 600  # 1000 units per 240 degrees


def test_ackermann_standing_still_leaves_the_steering_where_it_is():
    command = wheel_command("ackermann", 0.0, 0.0, 0.7)
    assert command.steering is None and all(v == 0.0 for v in command.rps.values())


def test_machine_type_names_the_chassis():
    assert chassis_from_machine_type("JetRover_Acker") == "ackermann"
    assert chassis_from_machine_type("JetRover_Tank") == "tank"
    assert chassis_from_machine_type(None) == "mecanum"
    with pytest.raises(ValueError, match="MACHINE_TYPE='JetAuto'"):
        chassis_from_machine_type("JetAuto")


# -- the link and the devices against the emulator ------------------------------------------------------------
def test_the_link_reads_battery_and_imu_reports(link):
    assert link.wait_for_report(1.0)
    imu = SerialImu(link)
    deadline = time.monotonic() + 1.5  # the battery reports once a second
    while (link.battery_mv is None or imu.reading() is None) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert link.battery_mv == 12_300
    assert imu.reading().az == pytest.approx(9.80665, rel=1e-5)


def test_chassis_commands_reach_the_board_as_wheel_speeds(board, link):
    chassis = SerialChassis(link, "mecanum")
    chassis.drive(0.2, 0.0, 0.3)
    assert link.flush() and board.wait_for_frames(2)
    assert board.chassis_velocity() == pytest.approx((0.2, 0.0, 0.3), abs=1e-6)
    chassis.stop()
    assert link.flush() and board.wait_for_frames(3)
    assert board.motor_frames()[-1].command == p.MotorSpeeds(dict.fromkeys(range(4), 0.0))


def test_the_newest_set_point_wins_while_frames_wait(board):
    class SlowPort:
        def __init__(self) -> None:
            self.written: list[bytes] = []
            self.in_waiting = 0

        def write(self, data: bytes) -> None:
            self.written.append(data)

        def read(self, n: int) -> bytes:
            return b""

        def flush(self) -> None:
            pass

        def close(self) -> None:
            pass

    port = SlowPort()
    link = SerialLink(port, "slow")  # not started: every frame waits in the queue
    for i in range(100):
        link.send("motors", p.motors_frame({0: i / 100}))
        link.send("buzzer", p.buzzer_frame(1000 + i, 10, 0, 1))
    assert link.dropped == 0 and len(link._pending) == 2
    link.start()
    assert link.flush()
    assert port.written == [p.motors_frame({0: 0.99}), p.buzzer_frame(1099, 10, 0, 1)]
    link.close()


def test_ackermann_steering_goes_to_bus_servo_9(board):
    board.kind = "ackermann"
    link = connect(board.port, SerialConfig())
    try:
        SerialChassis(link, "ackermann").drive(0.2, 0.0, -3.0)
        assert link.flush() and board.wait_for_frames(3)
        assert board.steering() < 500
        assert board.chassis_velocity()[2] < 0, "a hard right stays a right turn"
    finally:
        link.close()


def test_buzzer_and_servos_reach_the_board(board, link):
    SerialBuzzer(link).sound(1900, 0.05, 0.01, 1)
    servos = SerialServos(link)
    servos.move({4: 430}, 0.5)
    assert link.flush() and board.wait_for_frames(3)
    assert board.tones[-1][1] == p.BuzzerCommand(1900, 50, 10, 1)
    assert board.bus_servos[4] == 430 and servos.positions() == {4: 430}
    reply = link.request_servo(p.BUS_SERVO_READ_POSITION, 4)
    assert reply == p.BusServoReply(4, p.BUS_SERVO_READ_POSITION, True, 430)


def test_the_emulator_integrates_the_wheels_into_a_pose(board, link):
    chassis = SerialChassis(link, "mecanum")
    chassis.drive(0.25, 0.0, 0.0)
    assert link.flush() and board.wait_for_frames(2)
    start = board.current_pose()[0]
    time.sleep(0.4)
    chassis.stop()
    assert link.flush() and board.wait_for_frames(3)
    travelled = board.current_pose()[0] - start
    assert 0.25 * 0.35 < travelled < 0.25 * 0.6


def test_commanded_odometry_integrates_the_arc_exactly():
    t = [0.0]
    odometry = CommandedOdometry(lambda: t[0])
    odometry.command((0.2, 0.0, math.pi / 2))
    t[0] = 1.0
    x, y, yaw = odometry.pose()
    r = 0.2 / (math.pi / 2)
    assert (x, y, yaw) == pytest.approx((r, r, math.pi / 2))


# -- opening the port --------------------------------------------------------------------------------------------
def test_a_missing_port_says_so(tmp_path):
    with pytest.raises(BoardOpenError, match="no serial port at .*--port"):
        connect(str(tmp_path / "rrc"), SerialConfig())


def test_a_board_that_does_not_answer_says_so(board):
    board.set_fault("silent")
    with pytest.raises(BoardOpenError, match="does not answer"):
        connect(board.port, SerialConfig(answer_timeout_s=0.3))


def test_a_port_that_sends_noise_says_so(board):
    board.set_fault("garbage")
    with pytest.raises(BoardOpenError, match="not the board's frames"):
        connect(board.port, SerialConfig(answer_timeout_s=0.3))


@pytest.mark.skipif(os.geteuid() == 0, reason="root opens any device")
def test_a_port_without_permission_says_to_join_dialout(tmp_path):
    path = tmp_path / "rrc"
    path.write_bytes(b"")
    path.chmod(0)
    with pytest.raises(BoardOpenError, match="dialout"):
        connect(str(path), SerialConfig())


def test_open_errors_say_what_to_do():
    import errno

    import serial

    def message(code: int) -> str:
        return open_error_message("/dev/rrc", serial.SerialException(code, f"could not open port /dev/rrc: {code}"))

    assert "add your user to the dialout group" in message(errno.EACCES)
    assert "in use by another program" in message(errno.EBUSY)
    assert "is the board plugged in" in message(errno.ENOENT)


# -- roverbt board ---------------------------------------------------------------------------------------------
def test_board_info_prints_battery_and_imu(board, capsys):
    assert main(["board", "info", "--port", board.port, "--seconds", "1.1"]) == 0  # a battery report a second
    out = capsys.readouterr().out
    assert "battery:   12.3 V" in out and "IMU:       accel [0.0, 0.0, 1.0] g" in out.replace("-0.0", "0.0")
    assert "bus servo 9: position 500" in out


def test_board_beep_reaches_the_buzzer(board, capsys):
    assert main(["board", "beep", "--port", board.port, "--frequency", "1400", "--repeat", "2"]) == 0
    assert board.wait_for_frames(2)
    assert p.BuzzerCommand(1400, 100, 0, 2) in [tone for _, tone in board.tones]


def test_board_wheel_test_turns_each_motor_once_and_stops(board, capsys):
    assert main(["board", "wheels", "--test", "--yes", "--port", board.port, "--seconds", "0.05"]) == 0
    motors = [e.command.rps for e in board.motor_frames() if isinstance(e.command, p.MotorSpeeds)]
    turning = [next(i for i, v in m.items() if v) for m in motors if any(m.values())]
    assert turning == [0, 1, 2, 3]
    assert not any(motors[-1].values())
    assert "Lift the robot" in capsys.readouterr().err


def test_board_wheel_test_will_not_start_unasked_without_a_terminal(board, capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    assert main(["board", "wheels", "--test", "--port", board.port]) == 2
    err = capsys.readouterr().err
    assert "--yes" in err and err.count("\n") == 2  # the warning, then one error line
    assert all(not any(e.command.rps.values()) for e in board.motor_frames() if isinstance(e.command, p.MotorSpeeds))


@pytest.mark.parametrize("argv", [["board", "info", "--port", "/nonexistent/rrc"],
                                  ["board", "beep", "--port", "/nonexistent/rrc"],
                                  ["run", "lane-keeping", "--backend", "serial", "--port", "/nonexistent/rrc"]])
def test_a_bad_port_exits_2_with_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("roverbt: error: no serial port at /nonexistent/rrc") and err.count("\n") == 1


@pytest.mark.parametrize("fault, message", [("silent", "does not answer"), ("garbage", "not the board's frames")])
def test_a_port_where_no_board_answers_exits_2_with_one_line(board, fault, message, capsys):
    board.set_fault(fault)
    assert main(["board", "info", "--port", board.port]) == 2
    err = capsys.readouterr().err
    assert err.startswith("roverbt: error: ") and message in err and err.count("\n") == 1


def test_run_refuses_a_port_without_the_serial_backend(capsys):
    assert main(["run", "lane-keeping", "--port", "/dev/rrc", "--ticks", "1"]) == 2
    assert "--backend serial" in capsys.readouterr().err


def test_run_refuses_an_unknown_machine_type(capsys, monkeypatch):
    monkeypatch.setenv("MACHINE_TYPE", "JetAuto")
    assert main(["run", "lane-keeping", "--ticks", "1", "--json"]) == 2
    assert "MACHINE_TYPE='JetAuto'" in capsys.readouterr().err
