"""What a run records, by the file's suffix: ``.mcap`` (ticks, the values behind them, camera frames, device
events) or anything else as JSON lines (one tick record a line, no camera)."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

import numpy as np

from roverbt.config import Config
from roverbt.mcap_recording import McapRecorder, is_mcap
from roverbt.recorder import Recorder
from roverbt.session import TreeSession
from roverbt.telemetry import tree_snapshot


def open_recorder(path: str | Path, config: Config) -> Recorder | McapRecorder:
    """Opens the record file at once (a bad path fails before anything moves).

    Raises:
        RecorderError: the file cannot be written.
    """
    if is_mcap(path):
        rc = config.recording
        return McapRecorder(path, rc.frame_hz, rc.jpeg_quality, rc.chunk_kb * 1024)
    return Recorder(path)


class RunRecording:
    """A recorder attached to a run's session: the inbox's commits and the robot's device events are tapped.

    Args:
        recorder: from :func:`open_recorder`.
        session: the run's session (its inbox and robot are tapped; its tree's shape is recorded).
        meta: the run's description (mode, chassis, backend, seed, options); the configuration is added.
    """

    def __init__(self, recorder: Recorder | McapRecorder, session: TreeSession, meta: dict[str, Any]) -> None:
        self.recorder = recorder
        if isinstance(recorder, McapRecorder):
            started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
            recorder.start({**meta, "started": started, "config": session.config.to_dict()},
                           tree_snapshot(session.root))
            session.inbox.on_commit = recorder.committed
            session.robot.on_event = recorder.event

    def tick(self, record: dict[str, Any], frame: np.ndarray | None) -> None:
        self.recorder.write(record, frame)
