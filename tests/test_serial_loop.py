"""Lane keeping with the chassis commands on the wire: the serial backend's chassis talks to the board emulator
over a pty, and the simulated car moves by the wheel speeds the emulator received."""

from __future__ import annotations

import pytest

from roverbt.hardware.serial.protocol import MotorSpeeds
from roverbt.tools.board_loop import run_over_serial


@pytest.mark.scenario
@pytest.mark.parametrize("chassis", ["mecanum", "ackermann", "tank"])
def test_lane_keeping_over_the_wire_keeps_the_lane_and_ends_stopped(chassis):
    summary = run_over_serial("lane-keeping", chassis, laps=1, seed=3)
    assert summary["laps"] >= 1 and summary["departures"] == 0
    assert summary["frames_received"] == summary["frames_written"] > 1000
    assert summary["crc_errors_at_the_board"] == 0
    last = summary["last_motor_frame"]
    assert isinstance(last, MotorSpeeds) and not any(last.rps.values())
