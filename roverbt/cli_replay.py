"""``roverbt replay FILE.mcap``: step through a recording in the terminal, or re-run the mode's tree on it."""

from __future__ import annotations

import argparse
import contextlib
import json
import select
import sys
import time
from typing import Any

import cv2
import numpy as np
from rich.console import Group
from rich.live import Live
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from roverbt.cli_dashboard import add_dashboard_options, check_dashboard_options, close_dashboard, open_dashboard
from roverbt.config import read_overrides
from roverbt.mcap_recording import Recording, is_mcap, read_recording
from roverbt.replay import (
    ReplayCursor,
    recorded_config,
    recorded_tree,
    replay_tree,
    statuses_by_shape,
    tip_changes,
)

_STYLE = {"SUCCESS": "green", "FAILURE": "red", "RUNNING": "yellow", "INVALID": "dim"}
KEYS_HELP = "space play/pause  n/p step  t/T next/previous tip change  g go to a time  q quit"


class ReplayUsageError(ValueError):
    """Bad ``roverbt replay`` input."""


def add_replay_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="step through a recorded run (.mcap), or re-run the tree on it (--tree)")
    p.add_argument("file", metavar="FILE.mcap")
    p.add_argument("--tree", action="store_true",
                   help="re-run the mode's current tree on the recorded perception and report where it decides "
                        "differently")
    p.add_argument("--config", metavar="FILE", help="with --tree: settings that replace the recorded ones")
    p.add_argument("--at", type=float, metavar="S", help="print the recorded tick at S seconds and exit")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_dashboard_options(p)


def _open(path: str) -> Recording:
    if not is_mcap(path):
        raise ReplayUsageError(f"replay reads MCAP recordings; {path} is not one (record with --record run.mcap)")
    recording = read_recording(path)
    if recording.cut_short:
        end = recording.ticks[-1]["t"] if recording.ticks else 0.0
        print(f"roverbt: {path} was cut short (the run did not end cleanly): read up to its last complete chunk, "
              f"{len(recording.ticks)} ticks, {end:.2f} s", file=sys.stderr)
    return recording


def cmd_replay(args: argparse.Namespace) -> int:
    check_dashboard_options(args)
    if args.config is not None and not args.tree:
        raise ReplayUsageError("--config changes the tree's settings: add --tree")
    if args.dashboard and (args.tree or args.json or args.at is not None):
        raise ReplayUsageError("--dashboard shows the recording as it plays: drop --tree, --json and --at")
    recording = _open(args.file)
    if not recording.ticks:
        raise ReplayUsageError(f"{args.file} holds no complete tick")
    if args.tree:
        config = recorded_config(recording, read_overrides(args.config) if args.config else None, args.config)
        report = replay_tree(recording, config)
        if args.json:
            print(json.dumps(report.as_dict()))
        else:
            print(f"replayed {report.ticks} ticks of {recording.meta['mode']} ({recording.meta.get('chassis')}): "
                  f"{report.differing_ticks} decide differently")
            d = report.first_difference
            if d is not None:
                print(f"  first at tick {d.tick} (t={d.t:.3f} s): {d.behaviour} sends "
                      f"{_command(d.replayed)}, the recording's {d.recorded_behaviour} sent {_command(d.recorded)}")
        return 0
    cursor = ReplayCursor(recording)
    if args.dashboard:
        return _with_dashboard(args, recording, cursor)
    if args.at is not None:
        cursor.seek(args.at)
        print(json.dumps(cursor.record) if args.json else _tick_text(recording, cursor.record))
        return 0
    if args.json or not (sys.stdin.isatty() and sys.stdout.isatty()):
        summary = _summary(recording)
        print(json.dumps(summary) if args.json else _summary_text(summary))
        return 0
    return _interactive(recording, cursor)


def _command(c: Any) -> str:
    return "(" + ", ".join(f"{v:+.3f}" for v in c) + ")"


def _summary(recording: Recording) -> dict[str, Any]:
    ticks = recording.ticks
    changes = [{"tick": ticks[i]["tick"], "t": ticks[i]["t"], "tip": ticks[i].get("tip")}
               for i in [0, *tip_changes(recording)]]
    return {"mode": recording.meta.get("mode"), "chassis": recording.meta.get("chassis"),
            "backend": recording.meta.get("backend"), "ticks": len(ticks), "duration_s": ticks[-1]["t"],
            "channels": recording.counts, "cut_short": recording.cut_short, "tip_changes": changes}


def _summary_text(summary: dict[str, Any]) -> str:
    lines = [f"{summary['mode']} on {summary['chassis']} ({summary['backend']}): {summary['ticks']} ticks, "
             f"{summary['duration_s']:.2f} s" + ("  (cut short)" if summary["cut_short"] else "")]
    lines += [f"  {topic}: {n} messages" for topic, n in summary["channels"].items()]
    lines.append("tip changes:")
    lines += [f"  {c['t']:8.2f} s  tick {c['tick']:6d}  {c['tip']}" for c in summary["tip_changes"][:40]]
    if len(summary["tip_changes"]) > 40:
        lines.append(f"  ... {len(summary['tip_changes']) - 40} more")
    return "\n".join(lines)


def _tick_text(recording: Recording, record: dict[str, Any]) -> str:
    lines = [f"tick {record['tick']}  t={record['t']:.3f} s  tip {record.get('tip')}  "
             f"command {_command(record['command'])}"]
    for depth, name, status in statuses_by_shape(recording.tree, record.get("statuses", {})):
        lines.append(f"{'    ' * depth}[{status[0] if status != 'INVALID' else '-'}] {name}")
    return "\n".join(lines)


def _render(recording: Recording, cursor: ReplayCursor, playing: bool, prompt: str | None) -> Group:
    record = cursor.record
    tree = Text()
    for depth, name, status in statuses_by_shape(recording.tree, record.get("statuses", {})):
        tree.append("    " * depth)
        tree.append(f"[{status[0] if status != 'INVALID' else '-'}] ", style=_STYLE.get(status, ""))
        tree.append(name + "\n")
    values = Table(show_header=True, header_style="bold", expand=True)
    values.add_column("value")
    values.add_column("recorded", overflow="fold")
    values.add_row("command (vx, vy, wz)", _command(record["command"]))
    for path, item in record.get("blackboard", {}).items():
        values.add_row(path, str(item.get("value")))
    state = "playing" if playing else "paused"
    header = Text(f"{recording.meta.get('mode')}  tick {record['tick']}/{recording.ticks[-1]['tick']}  "
                  f"t={record['t']:.2f} s  [{state}]", style="bold")
    footer = Text(prompt if prompt is not None else KEYS_HELP, style="dim")
    return Group(header, Panel(tree, title="tree"), values, footer)


class _Page:
    """Mirrors the replay's position on the dashboard."""

    def __init__(self, dashboard: Any, recording: Recording) -> None:
        self.dashboard, self.recording = dashboard, recording
        self.world = _world(recording)
        self.camera = _camera(recording)

    def show(self, cursor: ReplayCursor) -> None:
        record = cursor.record
        jpeg = self.recording.frame_at(float(record["t"]))
        frame = None
        if jpeg is not None:
            bgr = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
            frame = None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        self.dashboard.publish(record, recorded_tree(self.recording.tree, record.get("statuses", {})), frame,
                               self.world, blackboard=cursor.blackboard(), camera=self.camera)


def _world(recording: Recording) -> Any:
    from roverbt.common.course import CourseError, load_course

    try:
        return load_course((recording.meta.get("config") or {}).get("course", {}).get("map"))
    except CourseError:
        return None  # a course file that is not here: the map shows the path alone


def _camera(recording: Recording) -> Any:
    try:
        return recorded_config(recording).camera
    except ValueError:
        return None


def _with_dashboard(args: argparse.Namespace, recording: Recording, cursor: ReplayCursor) -> int:
    """The recording on the dashboard: stepped from the terminal when there is one, else played once through at
    its own speed."""
    dashboard = open_dashboard(args, f"roverbt replay {args.file}")
    page = _Page(dashboard, recording)
    try:
        if sys.stdin.isatty() and sys.stdout.isatty():
            return _interactive(recording, cursor, page)
        started = time.monotonic()
        t0 = float(recording.ticks[0]["t"])
        while not dashboard.stop_requested.is_set():
            page.show(cursor)
            if cursor.at_end:
                break
            cursor.step(1)
            ahead = float(cursor.record["t"]) - t0 - (time.monotonic() - started)
            if ahead > 0:
                dashboard.stop_requested.wait(ahead)
        return 0
    finally:
        close_dashboard(dashboard, None, None, "the replay ended")


def _interactive(recording: Recording, cursor: ReplayCursor, page: _Page | None = None) -> int:
    import termios
    import tty

    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    playing, typed = False, None
    period = _tick_period(recording)
    try:
        tty.setcbreak(fd)
        with Live(_render(recording, cursor, playing, None), auto_refresh=False) as live:
            while True:
                ready, _, _ = select.select([sys.stdin], [], [], period if playing else 0.5)
                if ready:
                    key = sys.stdin.read(1)
                    if typed is not None:  # typing a time after 'g'
                        if key in "\r\n":
                            with contextlib.suppress(ValueError):  # not a number: stay where it is
                                cursor.seek(float(typed))
                            typed = None
                        elif key in ("\x7f", "\b"):
                            typed = typed[:-1]
                        else:
                            typed += key
                    elif key == "q":
                        return 0
                    elif key == " ":
                        playing = not playing
                    elif key == "n":
                        cursor.step(1)
                    elif key == "p":
                        cursor.step(-1)
                    elif key == "t":
                        cursor.next_change()
                    elif key == "T":
                        cursor.previous_change()
                    elif key == "g":
                        typed, playing = "", False
                elif playing:
                    cursor.step(1)
                    playing = not cursor.at_end
                live.update(_render(recording, cursor, playing, None if typed is None else f"go to (s): {typed}"),
                            refresh=True)
                if page is not None:
                    page.show(cursor)
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def _tick_period(recording: Recording) -> float:
    ticks = recording.ticks
    if len(ticks) < 2:
        return 0.1
    return max(0.005, (ticks[-1]["t"] - ticks[0]["t"]) / (len(ticks) - 1))


__all__ = ["ReplayUsageError", "add_replay_parser", "cmd_replay"]
