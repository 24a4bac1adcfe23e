"""The simulator's devices beside the chassis: buzzer, camera-posture servo, odometry, battery and IMU."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import lane_pose
from roverbt.common.camera_model import CameraModel
from roverbt.hardware.protocols import Battery, Buzzer, Chassis, Imu, Odometry, Servos
from roverbt.hardware.sim.backend import SimCar
from roverbt.hardware.sim.devices import (
    CAMERA_DEG_PER_STEP,
    CAMERA_DRIVING_POSITION,
    CAMERA_TILT_SERVO,
    Beep,
    SimBuzzer,
    SimServos,
)


class Clock:
    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def _car(world, camera, pose) -> SimCar:
    return SimCar(world, "mecanum", camera, start=pose, texture_m_per_px=0.01)


def _backdrop_rows(frame: np.ndarray, backdrop) -> np.ndarray:
    """Per image column, how many rows from the top show the backdrop."""
    is_backdrop = (frame == np.asarray(backdrop, np.uint8)).all(axis=2)
    return np.where(is_backdrop.all(axis=0), frame.shape[0], np.argmin(is_backdrop, axis=0))


def test_buzzer_pattern_records_each_beep_on_the_sim_clock():
    clock = Clock(3.2)
    buzzer = SimBuzzer(clock)
    buzzer.sound(1000, 0.1, 0.1, 5)
    assert [b.t for b in buzzer.beeps] == pytest.approx([3.2, 3.4, 3.6, 3.8, 4.0])
    assert all(b.frequency_hz == 1000 and b.duration_s == pytest.approx(0.1) for b in buzzer.beeps)
    assert buzzer.sounding(3.25) == 1000
    assert buzzer.sounding(3.35) is None  # the gap
    assert buzzer.sounding(4.05) == 1000
    assert buzzer.sounding(4.15) is None  # after the fifth beep
    assert [b.t for b in buzzer.beeps_until(3.65)] == pytest.approx([3.2, 3.4, 3.6])


def test_buzzer_new_call_cuts_the_pattern_and_off_silences():
    clock = Clock(3.2)
    buzzer = SimBuzzer(clock)
    buzzer.sound(1000, 0.1, 0.1, 5)
    clock.t = 3.45  # in the second beep
    buzzer.sound(2000, 0.3)
    beeps = buzzer.beeps
    assert len(beeps) == 3
    assert beeps[0] == Beep(3.2, 1000, 0.1)
    assert (beeps[1].t, beeps[1].frequency_hz) == (pytest.approx(3.4), 1000)
    assert beeps[1].duration_s == pytest.approx(0.05)  # shortened to end at the new call
    assert beeps[2] == Beep(3.45, 2000, 0.3)
    assert buzzer.sounding(3.6) == 2000 and buzzer.sounding(3.8) is None  # the old pattern's 3.6 beep is gone

    clock.t = 3.5
    buzzer.off()
    assert buzzer.beeps[-1].duration_s == pytest.approx(0.05)
    assert buzzer.sounding(3.55) is None and buzzer.sounding() is None
    buzzer.off()  # silencing a silent buzzer changes nothing
    assert len(buzzer.beeps) == 3


@pytest.mark.parametrize("args, match", [
    ((0, 0.1), "frequency"), ((-5, 0.1), "frequency"), ((1000, 0), "on_s"), ((1000, 0.1, -0.1), "off_s"),
    ((1000, 0.1, 0.1, 0), "repeat"), ((1000, 0.1, 0.1, 1.5), "repeat"),
])
def test_buzzer_rejects_bad_patterns(args, match):
    buzzer = SimBuzzer(Clock())
    with pytest.raises(ValueError, match=match):
        buzzer.sound(*args)
    assert buzzer.beeps == []


def test_servos_record_moves_and_reject_bad_commands():
    clock = Clock(1.0)
    servos = SimServos(clock)
    assert servos.positions() == {} and servos.position_at(CAMERA_TILT_SERVO) == CAMERA_DRIVING_POSITION
    servos.move({4: 450, 1: 0}, 2.0)
    assert servos.positions() == {4: 450, 1: 0}
    assert (servos.moves[0].t, servos.moves[0].positions, servos.moves[0].duration_s) == (1.0, {4: 450, 1: 0}, 2.0)
    assert servos.position_at(4, 2.0) == pytest.approx(350) and servos.position_at(1, 3.5) == 0
    bad_moves = [({4: 1001}, "position"), ({4: -1}, "position"), ({4: 2.5}, "position"), ({0: 500}, "id"),
                 ({256: 500}, "id"), ({}, "no servos")]
    for bad, match in bad_moves:
        with pytest.raises(ValueError, match=match):
            servos.move(bad, 0.5)
    with pytest.raises(ValueError, match="duration"):
        servos.move({4: 500}, -1.0)
    assert len(servos.moves) == 1


def test_raising_the_camera_moves_the_horizon_where_the_camera_model_says(world, camera):
    # On the outer lane facing out of the loop: nothing stands between the camera and the far floor.
    car = _car(world, camera, lane_pose(world, 1.5, dyaw=math.pi / 2))
    before = car.render()
    assert np.all(np.abs(_backdrop_rows(before, world.colors["backdrop"]) - camera.horizon_row()) <= 2.5)

    position = CAMERA_DRIVING_POSITION + 50
    car.servos.move({CAMERA_TILT_SERVO: position}, 0.5)
    car.step(0.25)
    halfway = camera.pitch_deg - 25 * CAMERA_DEG_PER_STEP
    assert car.camera.pitch_deg == pytest.approx(halfway, abs=0.05)
    for _ in range(3):
        car.step(0.1)
    pitch = camera.pitch_deg - 50 * CAMERA_DEG_PER_STEP
    assert car.camera.pitch_deg == pytest.approx(pitch, abs=0.05) and pitch == pytest.approx(13.0)
    after = car.render()
    assert np.abs(after.astype(int) - before).max() > 50
    horizon = CameraModel(pitch_deg=pitch).horizon_row()
    assert horizon > camera.horizon_row() + 100
    assert np.all(np.abs(_backdrop_rows(after, world.colors["backdrop"]) - horizon) <= 2.5)
    assert car.renderer.ground is car._renderers[0].ground  # the ground is painted once

    car.servos.move({CAMERA_TILT_SERVO: CAMERA_DRIVING_POSITION}, 0.0)
    assert car.camera == camera
    assert np.array_equal(car.render(), before)


def test_devices_after_driving_straight_for_a_second(world, camera):
    car = _car(world, camera, lane_pose(world, 10.05 - 3.0))  # 3 m before the start, on the bottom straight
    devices = car.devices()
    assert set(devices) == {"chassis", "odometry", "buzzer", "servos", "battery", "imu"}
    for name, protocol in [("chassis", Chassis), ("odometry", Odometry), ("buzzer", Buzzer), ("servos", Servos),
                           ("battery", Battery), ("imu", Imu)]:
        assert isinstance(devices[name], protocol)
    start_voltage = car.battery.voltage()
    assert 12.0 < start_voltage <= 12.6
    assert car.imu.reading().az == pytest.approx(9.81)

    car.chassis.drive(0.3, 0.0, 0.0)
    car.step(0.01)
    assert car.imu.reading().ax > 0.5  # speeding up
    for _ in range(99):
        car.step(0.01)
    x, y, yaw = car.odometry_device.pose()
    assert car.distance_m == pytest.approx(0.28, abs=0.02)
    assert x == pytest.approx(car.distance_m, rel=0.011)  # the per-run scale error is within 1 %
    assert abs(y) < 1e-9 and abs(yaw) < 1e-9
    imu = car.imu.reading()
    assert abs(imu.gz) < 1e-9 and abs(imu.ax) < 1e-6 and abs(imu.ay) < 1e-9 and imu.az == pytest.approx(9.81)
    voltage = car.battery.voltage()
    assert 10.0 < voltage < start_voltage - 0.05 < 13.0  # the motors' load at 0.3 m/s
    twin = _car(world, camera, lane_pose(world, 10.05 - 3.0))
    twin.chassis.drive(0.3, 0.0, 0.0)
    for _ in range(100):
        twin.step(0.01)
    assert twin.battery.voltage() == voltage and twin.imu.reading() == imu and twin.odometry == car.odometry
    car.chassis.stop()
    for _ in range(50):
        car.step(0.01)
    assert voltage < car.battery.voltage() < start_voltage  # recovered, less what the drive used


def test_imu_reads_the_centripetal_acceleration_of_a_steady_turn(world, camera):
    car = _car(world, camera, lane_pose(world, 7.0))
    car.chassis.drive(0.3, 0.0, 1.0)
    for _ in range(100):
        car.step(0.01)
    imu = car.imu.reading()
    assert imu.gz == pytest.approx(1.0, abs=1e-6)
    assert imu.ay == pytest.approx(0.3 * 1.0, abs=1e-3) and abs(imu.ax) < 1e-3
