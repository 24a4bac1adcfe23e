"""The serial board's settings (the ``serial`` section of the configuration)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SerialConfig:
    """The JetRover controller board on a serial port (``--backend serial``).

    Attributes:
        port: the board's device (the vendor image's udev link; ``--port`` overrides it).
        baud: the link's baud rate.
        answer_timeout_s: on open, how long to wait for the board's first report before giving up.
        silence_s: during a run, the link counts as lost when no report came for this long (the board sends
            IMU reports at 100 Hz).
        write_timeout_s: the longest a write to the port may block.
        steering_duration_ms: the time the Ackermann steering servo is given to reach each new angle.
        queue_limit: frames waiting to be written at most (the newest set-point per actuator replaces an
            older one still waiting; beyond this the oldest other frame is dropped).
    """

    port: str = "/dev/rrc"
    baud: int = 1_000_000
    answer_timeout_s: float = 1.5
    silence_s: float = 0.5
    write_timeout_s: float = 0.05
    steering_duration_ms: int = 20
    queue_limit: int = 32

    def __post_init__(self) -> None:
        for name in ("answer_timeout_s", "silence_s", "write_timeout_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"serial.{name} must be positive, not {getattr(self, name)}")
        if self.baud <= 0 or self.queue_limit < 2:
            raise ValueError("serial.baud must be positive and serial.queue_limit at least 2")
