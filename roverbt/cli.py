"""The ``roverbt`` command: list modes, print a mode's tree, run a mode on the simulator or a camera."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

import py_trees
import yaml

from roverbt.backends import available_backends
from roverbt.cli_board import BoardUsageError, add_board_parser, cmd_board
from roverbt.cli_dashboard import (
    DashboardUsageError,
    add_dashboard_options,
    check_dashboard_options,
    close_dashboard,
    open_dashboard,
)
from roverbt.cli_detector import (
    InputError,
    add_dataset_parser,
    add_detector_parsers,
    cmd_dataset,
    cmd_detect,
    cmd_eval_detector,
)
from roverbt.cli_replay import ReplayUsageError, add_replay_parser, cmd_replay
from roverbt.cli_see import add_see_parser, cmd_see
from roverbt.common.chassis_geometry import CHASSIS_TYPES, chassis_for
from roverbt.common.clock import SimClock, TickClock, WallClock
from roverbt.common.course import CourseError, builtin_courses
from roverbt.config import Config, ConfigError, load_config
from roverbt.hardware.backends import BackendError, BackendRequest, ChassisUnreachableError
from roverbt.hardware.none import RecordingChassis
from roverbt.hardware.robot import MissingDeviceError, Robot
from roverbt.hardware.video_camera import CameraOpenError
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import (
    BuildContext,
    ModeOptionError,
    ModeSpec,
    RunOption,
    TrialRequest,
    UnknownModeError,
    available_modes,
    get_mode,
)
from roverbt.perception.lab_config import LabConfigError
from roverbt.perception.object_detector import ModelError
from roverbt.perception.yolo_dataset import DatasetError
from roverbt.plugins import PluginError
from roverbt.recorder import RecorderError
from roverbt.recording import RunRecording, open_recorder
from roverbt.session import TreeSession, blackboard_snapshot
from roverbt.telemetry import tick_record
from roverbt.workers import UnknownWorkerError

USAGE_ERRORS = (ConfigError, LabConfigError, CourseError, UnknownModeError, UnknownWorkerError, RecorderError,
                CameraOpenError, ModelError, DatasetError, InputError, PluginError, BackendError, MissingDeviceError,
                ModeOptionError, BoardUsageError, ReplayUsageError, DashboardUsageError)


class UsageError(ValueError):
    """Bad command-line input."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        sys.exit(2)


def _int_at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text} must be at least {minimum}")
        return value

    return parse


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text} must be greater than 0")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="roverbt", description="Behaviour-tree controller for camera-guided robot cars.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("modes", help="list the modes")
    sub.add_parser("config", help="print the default configuration (a starting point for --config)")

    tree = sub.add_parser("tree", help="print a mode's behaviour tree")
    tree.add_argument("mode")
    tree.add_argument("--format", choices=("unicode", "ascii", "dot"), default="unicode",
                      help="dot draws the blackboard keys each behaviour reads (default: unicode)")
    tree.add_argument("--chassis", choices=CHASSIS_TYPES, default="mecanum")

    run = sub.add_parser("run", help="run a mode (simulator by default)")
    run.add_argument("mode")
    run.add_argument("--chassis", choices=CHASSIS_TYPES,
                     help="chassis type (default: from MACHINE_TYPE as on the vendor's image, else mecanum)")
    limit = run.add_mutually_exclusive_group()
    limit.add_argument("--laps", type=_int_at_least(1), help="stop after N laps (default: 1 in the simulator)")
    limit.add_argument("--ticks", type=_int_at_least(1), help="stop after N ticks")
    limit.add_argument("--duration", type=_positive_float, metavar="S", help="stop after S seconds")
    limit.add_argument("--trials", type=_int_at_least(1),
                       help="run the mode's trials in the simulator (modes that have them, e.g. parking)")
    run.add_argument("--seed", type=_int_at_least(0), default=0,
                     help="seeds the start pose and camera noise (default 0)")
    run.add_argument("--json", action="store_true", help="print only one JSON object with the run's figures")
    run.add_argument("--record", metavar="FILE", help="write one JSON line per tick to FILE")
    run.add_argument("--config", metavar="FILE", help="YAML file overriding settings (see `roverbt config`)")
    run.add_argument("--lab-config", metavar="FILE", help="vendor-format lab_config.yaml colour thresholds")
    run.add_argument("--world", metavar="FILE", help="course map the simulator builds its world from and the "
                                                    "controller reads its prior from: a file, or a built-in course "
                                                    f"({', '.join(builtin_courses())}); default: the mode's own")
    run.add_argument("--backend", choices=tuple(available_backends()),
                     help="what the commands drive: sim (default), serial (the robot's board), ros2 (the vendor's "
                          "ROS 2 stack over zenoh) or none (with --camera: printed, not sent)")
    run.add_argument("--port", metavar="DEVICE",
                     help="serial backend: the board's port (default from the config: /dev/rrc)")
    run.add_argument("--realtime", action="store_true",
                     help="run the simulator in wall-clock time with camera and worker threads")
    run.add_argument("--camera", metavar="SOURCE",
                     help="perception from a real camera index or a video file (backend none: commands printed)")
    run.add_argument("--no-view", action="store_true", help="no live terminal view")
    add_dashboard_options(run)
    seen: dict[str, RunOption] = {}
    for mode in available_modes().values():
        group = None
        for option in mode.options:
            if option.flag in seen:
                continue  # modes may share an option (the first one's help and choices stand)
            if option.flag in run._option_string_actions:
                raise PluginError(f"mode {mode.name!r} declares {option.flag}, which is an option of `roverbt run` "
                                  f"itself: rename it")
            seen[option.flag] = option
            group = group or run.add_argument_group(f"{mode.name} mode")
            kwargs: dict[str, Any] = {"help": option.help, "dest": option.dest, "default": None}
            if option.type is not None:
                kwargs["type"] = option.type
            if option.choices is not None:
                kwargs["choices"] = option.choices
            if option.metavar is not None:
                kwargs["metavar"] = option.metavar
            group.add_argument(option.flag, **kwargs)
    add_dataset_parser(sub, _int_at_least)
    add_detector_parsers(sub, _int_at_least)
    add_see_parser(sub, _int_at_least)
    add_board_parser(sub, _positive_float)
    from roverbt.cli_ros2 import add_ros2_parsers  # sim serve, worker serve (the ros2 extra)
    add_ros2_parsers(sub, _positive_float)
    add_replay_parser(sub)
    return parser


def _mode_options(args: argparse.Namespace, mode: ModeSpec) -> dict[str, Any]:
    """The mode's extra options by dest; another mode's option given on the command line is a usage error."""
    mine = {o.dest for o in mode.options}
    for other in available_modes().values():
        for option in other.options:
            if option.dest not in mine and getattr(args, option.dest, None) is not None:
                raise UsageError(f"{option.flag} is an option of the {other.name} mode, not of {mode.name}")
    values = {o.dest: getattr(args, o.dest, None) for o in mode.options}
    if args.trials is None:
        given = [o.flag for o in mode.options if o.trials_only and values[o.dest] is not None]
        if given:
            raise UsageError(f"{given[0]} goes with --trials N")
    return values


def _config_for(args: argparse.Namespace, mode: ModeSpec, options: dict[str, Any]) -> Config:
    config = load_config(args.config)
    overrides: dict[str, dict[str, Any]] = {}
    for option in mode.options:
        if option.config_field is not None and options[option.dest] is not None:
            overrides.setdefault(mode.section, {})[option.config_field] = options[option.dest]
    if args.lab_config is not None:
        overrides["lane"] = {"lab_config": args.lab_config}
    if args.world is not None:
        overrides["course"] = {"map": args.world}
    return mode.configured(config.with_overrides(overrides, "command line") if overrides else config)


def cmd_modes() -> int:
    modes = available_modes()
    width = max(len(name) for name in modes)
    for name, mode in sorted(modes.items()):
        print(f"{name:<{width}}  {mode.description}")
    return 0


def cmd_tree(args: argparse.Namespace) -> int:
    mode = get_mode(args.mode)
    clock = SimClock()
    context = BuildContext(Robot(RecordingChassis(clock.now), kind=args.chassis), mode.configured(Config()), clock)
    root = mode.build(context)
    context.services.close()
    if args.format == "dot":
        print(py_trees.display.dot_tree(root, with_blackboard_variables=True).to_string())
    elif args.format == "ascii":
        print(py_trees.display.ascii_tree(root))
    else:
        print(py_trees.display.unicode_tree(root))
    return 0


def cmd_config() -> int:
    print("# roverbt default configuration; copy the sections you change into a file for --config")
    print(yaml.safe_dump(Config().to_dict(), sort_keys=False, default_flow_style=None), end="")
    return 0


def _view_values(extra: dict[str, Any]) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for path, item in blackboard_snapshot().items():
        values[path] = item["value"]
    values.update(extra)
    return values


def _print_summary(summary: dict[str, Any]) -> None:
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        print(f"{key:<{width}}  {value}")


def cmd_run(args: argparse.Namespace) -> int:
    mode = get_mode(args.mode)
    try:
        args.chassis = chassis_for(args.chassis)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.port is not None and args.backend != "serial":
        raise UsageError("--port is for --backend serial: add --backend serial, or drop --port")
    if args.trials is None and mode.trials is not None and not (
            args.laps or args.ticks or args.duration or args.realtime or args.camera or args.backend or args.record):
        args.trials = 1  # a mode with trials runs one when no other kind of run is asked for
    check_dashboard_options(args)
    options = _mode_options(args, mode)
    config = _config_for(args, mode, options)
    if args.trials is not None:
        if args.realtime or args.camera or args.backend not in (None, "sim"):
            raise UsageError("--trials runs in the lockstep simulator: drop --realtime, --camera and --backend")
        if args.record or args.dashboard:
            raise UsageError("--record and --dashboard watch one run, not trials: drop --trials, or them")
        report = mode.run_trials(TrialRequest(config, args.chassis, args.trials, args.seed, options))
        print(json.dumps(report.summary) if args.json else report.text)
        return 0
    if args.camera is not None and args.realtime:
        raise UsageError("--camera already runs in real time; drop --realtime")
    backend = args.backend or ("none" if args.camera is not None else "sim")
    show_view = sys.stdout.isatty() and not args.json and not args.no_view
    if backend == "sim" and not args.realtime:
        summary = _run_lockstep(args, mode, config, options, show_view)
    else:
        summary = _run_realtime(args, mode, config, options, backend, show_view)
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary)
    return 0


def _run_lockstep(args: argparse.Namespace, mode: ModeSpec, config: Config, options: dict[str, Any],
                  show_view: bool) -> dict[str, Any]:
    until = StopAfter(laps=args.laps if args.laps or args.ticks or args.duration else 1, ticks=args.ticks,
                      duration_s=args.duration)
    recorder = open_recorder(args.record, config) if args.record else None  # a bad path fails before the run
    try:
        runner = LockstepRunner(mode, config, args.chassis, args.seed, options=options)
        recording = None if recorder is None else RunRecording(recorder, runner.session, _meta(args, mode, options,
                                                                                             "sim", True))
    except BaseException:
        if recorder is not None:
            recorder.close()
        raise
    view = None
    if show_view:
        from roverbt.view import LiveView

        view = LiveView(f"roverbt run {mode.name} ({args.chassis}, simulator)", config.runner.view_hz)

    dashboard = observer = None

    def on_tick(r: LockstepRunner) -> None:
        if recording is not None:
            recording.tick(tick_record(r.ticks, r.tick_time, r.session, r.robot.last_command, r.car.truth(),
                                       r.tick_time), r.last_frame)
        if view is not None:
            m = r.car.metrics
            view.update(r.session.root, r.ticks, _view_values({
                "sim time (s)": f"{r.clock.now():.1f}", "laps": f"{m.lap_fraction:.2f}",
                "cross-track (m)": f"{m.cross_track:+.3f}", "departures": m.departures}))
        if observer is not None:
            observer(r)

    try:
        dashboard = open_dashboard(args, f"roverbt run {mode.name} ({args.chassis}, simulator)")
        if dashboard is not None:
            from roverbt.dashboard.observer import DashboardObserver

            # Paced at real speed so that the page can be watched; STOP ends the run on the next tick.
            observer = DashboardObserver.for_lockstep(runner, dashboard, pace=1.0)
        if view is not None:
            with view:
                summary = runner.run(until, on_tick)
        else:
            summary = runner.run(until, on_tick)
    finally:
        try:
            close_dashboard(dashboard, observer, runner, runner.stop_reason)
        finally:
            if recorder is not None:
                recorder.close()
    return summary


def _run_realtime(args: argparse.Namespace, mode: ModeSpec, config: Config, options: dict[str, Any], backend: str,
                  show_view: bool) -> dict[str, Any]:
    from roverbt.realtime import RealtimeRunner
    from roverbt.watchdog import ChassisWatchdog

    if args.laps is not None and backend != "ros2":
        raise UsageError("--laps is for lockstep runs in the simulator, or --backend ros2 against `roverbt sim "
                         "serve`; use --duration")
    clock = WallClock()
    tick_clock = TickClock(clock)  # the tree sees one instant per tick; the watchdog and camera see time move
    spec = available_backends()[backend]
    recorder = open_recorder(args.record, config) if args.record else None  # a bad path fails before it opens
    dashboard = observer = runner = None
    opened = spec.open(BackendRequest(args.chassis, config, args.seed, args.camera, clock.now,
                                      echo=not (show_view or args.json), port=args.port, laps=args.laps))
    try:
        if opened.camera is None:
            raise BackendError(f"the {backend} backend has no camera: give --camera INDEX_OR_VIDEO")
        watchdog = ChassisWatchdog(opened.devices["chassis"], clock.now, config.safety.watchdog_timeout_s)
        robot = Robot.from_devices(watchdog, args.chassis, opened.devices)
        session = TreeSession(mode, robot, config, tick_clock, options, backend=backend)
        recording = None if recorder is None else RunRecording(recorder, session, _meta(args, mode, options, backend,
                                                                                       False))
        runner = RealtimeRunner(session, opened.camera, watchdog, config.runner.tick_hz, clock.now,
                                config.safety.camera_timeout_s, config.safety.watchdog_period_s)
        view = None
        if show_view:
            from roverbt.view import LiveView

            where = "simulator, real time" if backend == "sim" else f"{backend} backend"
            if args.camera is not None:
                where += f", camera {args.camera}"
            view = LiveView(f"roverbt run {mode.name} ({args.chassis}, {where})", config.runner.view_hz)
        t0 = clock.now()

        dashboard = open_dashboard(args, f"roverbt run {mode.name} ({args.chassis}, {backend} backend)")
        if dashboard is not None:
            from roverbt.dashboard.observer import DashboardObserver

            car = getattr(opened.camera, "car", None)  # the simulator's: its world and true pose draw the map
            observer = DashboardObserver.for_realtime(runner, dashboard, world=car.world if car else None,
                                                      truth=car.truth if car else None)  # STOP: runner.stop at once

        def on_tick(r: RealtimeRunner) -> None:
            if recording is not None:
                now = tick_clock.now()
                recording.tick(tick_record(r.ticks, now - t0, session, robot.last_command, None, now), r.last_frame)
            if view is not None:
                view.update(session.root, r.ticks, _view_values({"frames": r.frames}))
            if observer is not None:
                observer(r)

        duration = args.duration
        if duration is None and args.ticks is not None:
            duration = args.ticks / config.runner.tick_hz
        if view is not None:
            with view:
                summary = runner.run(duration, on_tick, opened.threads)
        else:
            summary = runner.run(duration, on_tick, opened.threads)
    finally:
        try:
            opened.devices["chassis"].stop()
            close_dashboard(dashboard, observer, runner, None if runner is None else runner.stop_reason)
        finally:
            opened.close()
            if recorder is not None:
                recorder.close()
    return {"mode": mode.name, "chassis": args.chassis, "backend": backend, **summary, **opened.summary()}


def _meta(args: argparse.Namespace, mode: ModeSpec, options: dict[str, Any], backend: str,
          lockstep: bool) -> dict[str, Any]:
    """A recording's description of its run (replay rebuilds the tree from it)."""
    return {"mode": mode.name, "chassis": args.chassis, "backend": backend, "seed": args.seed, "lockstep": lockstep,
            "options": options, "command_line": sys.argv[1:]}


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = build_parser()
    except PluginError as exc:  # a broken plug-in: say which, in one line
        print(f"roverbt: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        if args.command == "modes":
            return cmd_modes()
        if args.command == "config":
            return cmd_config()
        if args.command == "tree":
            return cmd_tree(args)
        if args.command == "dataset":
            return cmd_dataset(args)
        if args.command == "detect":
            return cmd_detect(args)
        if args.command == "eval-detector":
            return cmd_eval_detector(args)
        if args.command == "see":
            return cmd_see(args)
        if args.command == "board":
            return cmd_board(args)
        if args.command in ("sim", "worker"):
            from roverbt.cli_ros2 import cmd_sim, cmd_worker
            return cmd_sim(args) if args.command == "sim" else cmd_worker(args)
        if args.command == "replay":
            return cmd_replay(args)
        return cmd_run(args)
    except (UsageError, *USAGE_ERRORS) as exc:
        print(f"roverbt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("roverbt: interrupted; the chassis was stopped", file=sys.stderr)
        return 130
    except ChassisUnreachableError as exc:
        print(f"roverbt: run failed: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - report in one line; the runners already stopped the chassis
        print(f"roverbt: run failed, the chassis was stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
