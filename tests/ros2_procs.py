"""Helpers for the ROS 2 tests: free loopback endpoints, roverbt subprocesses that say when they are ready, and a
zenoh listener that records what arrives on a key with its arrival time. Loopback TCP only, no multicast."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import yaml


def free_endpoint() -> str:
    """A zenoh endpoint on a loopback port nobody listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def write_config(path: Path, **sections: dict[str, Any]) -> str:
    path.write_text(yaml.safe_dump(sections))
    return str(path)


class Proc:
    """A ``roverbt ...`` subprocess; its stderr is collected line by line (to wait for its ready line)."""

    def __init__(self, *args: str) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        env.pop("MACHINE_TYPE", None)
        self.popen = subprocess.Popen([sys.executable, "-m", "roverbt.cli", *args], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True, env=env)
        self.stderr: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.stdout = ""

    def _read(self) -> None:
        assert self.popen.stderr is not None
        for line in self.popen.stderr:
            self.stderr.append(line)

    def wait_for(self, marker: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if any(marker in line for line in self.stderr):
                return
            if self.popen.poll() is not None:
                break
            time.sleep(0.02)
        raise AssertionError(f"no {marker!r} from {self.popen.args[3:]}: {''.join(self.stderr)[-2000:]}")

    def signal(self, signum: int = signal.SIGTERM) -> None:
        self.popen.send_signal(signum)

    def finish(self, timeout: float = 30.0) -> int:
        """Waits for the exit; keeps stdout. Returns the exit code."""
        out, err = self.popen.communicate(timeout=timeout)
        self._reader.join(timeout=2.0)
        if err:  # what communicate() read before the reader thread could
            self.stderr.append(err)
        self.stdout = out
        return self.popen.returncode

    def json(self) -> dict[str, Any]:
        return json.loads(self.stdout.strip().splitlines()[-1])

    def kill(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
        with contextlib.suppress(Exception):
            self.popen.communicate(timeout=5)


class Listener:
    """A zenoh client of the router at ``endpoint`` recording every sample on ``key``: (arrival, payload)."""

    def __init__(self, endpoint: str, key: str) -> None:
        from roverbt.hardware.ros2.transport import ZenohTransport

        self.transport = ZenohTransport(endpoint, "connect")
        self.samples: list[tuple[float, bytes]] = []
        self._lock = threading.Lock()
        self._subscription = self.transport.subscribe_key(key, self._on)

    def _on(self, payload: bytes) -> None:
        with self._lock:
            self.samples.append((time.monotonic(), payload))

    def snapshot(self) -> list[tuple[float, bytes]]:
        with self._lock:
            return list(self.samples)

    def close(self) -> None:
        self._subscription.close()
        self.transport.close()
