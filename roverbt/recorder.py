"""Writes one JSON line per tick (time, tree statuses, blackboard values, command) for later inspection."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TextIO


class RecorderError(ValueError):
    """The record file cannot be written."""


class Recorder:
    """A JSON-lines file, opened at once so a bad path fails before the car moves."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._fh: TextIO = self.path.open("w", encoding="utf-8")
        except OSError as exc:
            raise RecorderError(f"cannot write record file {self.path}: {exc.strerror or exc}") from None
        self.lines = 0

    def write(self, record: dict[str, Any], frame: Any = None) -> None:
        """One tick's record (``frame`` is ignored: JSON lines carry no camera)."""
        self._fh.write(json.dumps(record, separators=(",", ":"), allow_nan=False, default=_fallback) + "\n")
        self.lines += 1

    def close(self) -> None:
        self._fh.close()


def _fallback(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return repr(value)


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Reads a record file back."""
    with Path(path).open(encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]
