"""Lockstep runs whose chassis commands go over the serial backend to a board emulator, and whose simulated car
moves by the wheel speeds the emulator received: the whole wire path (kinematics, framing, the link's queue,
the emulator's parser) in the loop, deterministically.
"""

from __future__ import annotations

from typing import Any

from roverbt.config import Config
from roverbt.hardware.serial.devices import SerialChassis
from roverbt.hardware.serial.emulator import BoardEmulator
from roverbt.hardware.serial.link import SerialLink, open_port
from roverbt.hardware.sim.backend import SimCar
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import get_mode

SYNC_TIMEOUT_S = 2.0


class BoardSyncError(RuntimeError):
    """The emulator did not receive the frames the link wrote in time."""


class EmulatedBoardLoop:
    """A :class:`BoardEmulator` with the serial backend's link and chassis connected to it over its pty.

    Args:
        kind: chassis type (of the emulator and the chassis).
        config: the ``serial`` section.
    """

    def __init__(self, kind: str, config: Any) -> None:
        self.emulator = BoardEmulator(kind).start()
        try:
            port = open_port(self.emulator.port, config.baud, config.write_timeout_s)
        except BaseException:
            self.emulator.close()
            raise
        self.link = SerialLink(port, self.emulator.port, queue_limit=config.queue_limit).start()
        self.chassis = SerialChassis(self.link, kind, steering_ms=config.steering_duration_ms)

    def settle(self, car: SimCar) -> None:
        """Waits until the emulator has every frame written so far, then gives the car its wheels' velocity.

        Raises:
            BoardSyncError: the frames did not arrive within :data:`SYNC_TIMEOUT_S`.
        """
        if not self.link.flush(SYNC_TIMEOUT_S) or not self.emulator.wait_for_frames(self.link.frames_written,
                                                                                   SYNC_TIMEOUT_S):
            raise BoardSyncError(f"the emulator has {self.emulator.frames_received} of the "
                                   f"{self.link.frames_written} frames written ({self.link.error or 'no error'})")
        car.chassis.drive(*self.emulator.chassis_velocity())

    def close(self) -> None:
        self.link.close()
        self.emulator.close()


def run_over_serial(mode_name: str, kind: str, laps: int, seed: int = 0,
                    config: Config | None = None) -> dict[str, Any]:
    """Runs ``mode_name`` for ``laps`` laps in lockstep with its chassis on the wire to an emulator.

    Returns:
        the lockstep run's summary plus the wire's figures (frames written and received, motor frames, the
        last motor frame's speeds).
    """
    mode = get_mode(mode_name)
    config = mode.configured(config or Config())
    loop = EmulatedBoardLoop(kind, config.serial)
    try:
        runner = LockstepRunner(mode, config, kind, seed, drive=loop.chassis, before_world_step=loop.settle)
        summary = runner.run(StopAfter(laps=laps, duration_s=120.0 * laps))
        loop.link.flush()
        loop.emulator.wait_for_frames(loop.link.frames_written)
        motor = loop.emulator.motor_frames()
        summary.update({"frames_written": loop.link.frames_written,
                        "frames_received": loop.emulator.frames_received,
                        "motor_frames": len(motor),
                        "last_motor_frame": motor[-1].command if motor else None,
                        "crc_errors_at_the_board": loop.emulator.parser.crc_errors})
        return summary
    finally:
        loop.close()
