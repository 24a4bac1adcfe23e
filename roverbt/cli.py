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

from roverbt.cli_detector import (
    InputError,
    add_dataset_parser,
    add_detector_parsers,
    cmd_dataset,
    cmd_detect,
    cmd_eval_detector,
)
from roverbt.common.chassis_geometry import CHASSIS_TYPES
from roverbt.common.clock import SimClock, WallClock
from roverbt.common.course import CourseError
from roverbt.config import Config, ConfigError, load_config
from roverbt.hardware.none import RecordingChassis
from roverbt.hardware.robot import Robot
from roverbt.hardware.video_camera import CameraOpenError
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import MODES, UnknownModeError, get_mode
from roverbt.parking_plot import PlotError
from roverbt.perception.lab_config import LabConfigError
from roverbt.perception.object_detector import ModelError
from roverbt.perception.yolo_dataset import DatasetError
from roverbt.planning.parking_scenes import SLOT_KINDS
from roverbt.recorder import Recorder, RecorderError
from roverbt.session import blackboard_snapshot

USAGE_ERRORS = (ConfigError, LabConfigError, CourseError, UnknownModeError, RecorderError, CameraOpenError,
                PlotError, ModelError, DatasetError, InputError)
MAX_SPEED_M_S = 0.6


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
    run.add_argument("--chassis", choices=CHASSIS_TYPES, default="mecanum")
    limit = run.add_mutually_exclusive_group()
    limit.add_argument("--laps", type=_int_at_least(1), help="stop after N laps (default: 1 in the simulator)")
    limit.add_argument("--ticks", type=_int_at_least(1), help="stop after N ticks")
    limit.add_argument("--duration", type=_positive_float, metavar="S", help="stop after S seconds")
    run.add_argument("--seed", type=_int_at_least(0), default=0,
                     help="seeds the start pose and camera noise (default 0)")
    run.add_argument("--speed", type=_positive_float, metavar="M_PER_S",
                     help=f"cruising speed, up to {MAX_SPEED_M_S} (default from the config)")
    run.add_argument("--json", action="store_true", help="print only one JSON object with the run's figures")
    run.add_argument("--record", metavar="FILE", help="write one JSON line per tick to FILE")
    run.add_argument("--config", metavar="FILE", help="YAML file overriding settings (see `roverbt config`)")
    run.add_argument("--lab-config", metavar="FILE", help="vendor-format lab_config.yaml colour thresholds")
    run.add_argument("--world", metavar="FILE", help="simulator world description (default: built-in)")
    run.add_argument("--realtime", action="store_true",
                     help="run the simulator in wall-clock time with camera and worker threads")
    run.add_argument("--camera", metavar="SOURCE",
                     help="perception from a real camera index or a video file; commands are printed "
                          "(no robot backend yet)")
    run.add_argument("--no-view", action="store_true", help="no live terminal view")
    parking = run.add_argument_group("parking mode")
    parking.add_argument("--slot", choices=SLOT_KINDS, help="parking slot (default from the config: parallel)")
    parking.add_argument("--trials", type=_int_at_least(1),
                         help="parking trials from random starts (+-20 cm along, +-10 cm across, +-8 deg)")
    parking.add_argument("--baseline", choices=("vendor",),
                         help="also run the vendor's timed manoeuvre from the same starts")
    parking.add_argument("--plot", metavar="FILE", help="save a picture of the slot and the paths (PNG)")
    add_dataset_parser(sub, _int_at_least)
    add_detector_parsers(sub, _int_at_least)
    return parser


def _config_for(args: argparse.Namespace) -> Config:
    config = load_config(args.config)
    overrides: dict[str, dict[str, Any]] = {}
    if args.speed is not None:
        if args.speed > MAX_SPEED_M_S:
            raise UsageError(f"--speed {args.speed} is above the chassis limit of {MAX_SPEED_M_S} m/s")
        overrides["lane_keeping"] = {"speed_m_s": args.speed}
    if args.lab_config is not None:
        overrides["lane"] = {"lab_config": args.lab_config}
    if args.world is not None:
        overrides["sim"] = {"world": args.world}
    return config.with_overrides(overrides, "command line") if overrides else config


def cmd_modes() -> int:
    width = max(len(name) for name in MODES)
    for name, mode in sorted(MODES.items()):
        print(f"{name:<{width}}  {mode.description}")
    return 0


def cmd_tree(args: argparse.Namespace) -> int:
    mode = get_mode(args.mode)
    clock = SimClock()
    root = mode.build(Robot(RecordingChassis(clock.now), kind=args.chassis), Config(), clock)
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


def _tick_record(tick: int, t: float, session, command, truth: dict[str, Any] | None) -> dict[str, Any]:
    record = {"tick": tick, "t": round(t, 4), "tip": session.tip_name(), "statuses": session.statuses(),
              "blackboard": blackboard_snapshot(), "command": [round(c, 4) for c in command]}
    if truth is not None:
        record["truth"] = truth
    return record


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
    config = _config_for(args)
    parking_options = [name for name in ("slot", "trials", "baseline", "plot") if getattr(args, name) is not None]
    if mode.name != "parking" and parking_options:
        raise UsageError(f"--{parking_options[0]} is an option of the parking mode")
    if mode.name == "parking" and not (args.realtime or args.camera):
        summary = _run_parking_trials(args, config)
        print(json.dumps(summary) if args.json else _parking_text(summary))
        return 0
    if args.camera is not None and args.realtime:
        raise UsageError("--camera already runs in real time; drop --realtime")
    show_view = sys.stdout.isatty() and not args.json and not args.no_view
    if args.camera is not None:
        summary = _run_camera(args, mode, config, show_view)
    elif args.realtime:
        summary = _run_sim_realtime(args, mode, config, show_view)
    else:
        summary = _run_lockstep(args, mode, config, show_view)
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary)
    return 0


def _run_lockstep(args: argparse.Namespace, mode, config: Config, show_view: bool) -> dict[str, Any]:
    until = StopAfter(laps=args.laps if args.laps or args.ticks or args.duration else 1, ticks=args.ticks,
                      duration_s=args.duration)
    runner = LockstepRunner(mode, config, args.chassis, args.seed)
    recorder = Recorder(args.record) if args.record else None
    view = None
    if show_view:
        from roverbt.view import LiveView

        view = LiveView(f"roverbt run {mode.name} ({args.chassis}, simulator)", config.runner.view_hz)

    def on_tick(r: LockstepRunner) -> None:
        if recorder is not None:
            recorder.write(_tick_record(r.ticks, r.clock.now(), r.session, r.robot.last_command, r.car.truth()))
        if view is not None:
            m = r.car.metrics
            view.update(r.session.root, r.ticks, _view_values({
                "sim time (s)": f"{r.clock.now():.1f}", "laps": f"{m.lap_fraction:.2f}",
                "cross-track (m)": f"{m.cross_track:+.3f}", "departures": m.departures}))

    try:
        if view is not None:
            with view:
                summary = runner.run(until, on_tick)
        else:
            summary = runner.run(until, on_tick)
    finally:
        if recorder is not None:
            recorder.close()
    return summary


def _run_realtime(args, mode, config: Config, camera, chassis, show_view: bool, title: str,
                  extra_threads=(), extra_summary=None, odometry=None) -> dict[str, Any]:
    from roverbt.realtime import RealtimeRunner
    from roverbt.session import TreeSession
    from roverbt.watchdog import ChassisWatchdog

    clock = WallClock()
    watchdog = ChassisWatchdog(chassis, clock.now, config.safety.watchdog_timeout_s)
    robot = Robot(watchdog, kind=args.chassis)
    session = TreeSession(mode, robot, config, clock)
    runner = RealtimeRunner(session, camera, watchdog, config.runner.tick_hz, clock.now, odometry)
    recorder = Recorder(args.record) if args.record else None
    view = None
    if show_view:
        from roverbt.view import LiveView

        view = LiveView(title, config.runner.view_hz)
    t0 = clock.now()

    def on_tick(r: RealtimeRunner) -> None:
        if recorder is not None:
            recorder.write(_tick_record(r.ticks, clock.now() - t0, session, robot.last_command, None))
        if view is not None:
            view.update(session.root, r.ticks, _view_values({"frames": r.frames}))

    duration = args.duration
    if duration is None and args.ticks is not None:
        duration = args.ticks / config.runner.tick_hz
    try:
        if view is not None:
            with view:
                summary = runner.run(duration, on_tick, extra_threads)
        else:
            summary = runner.run(duration, on_tick, extra_threads)
    finally:
        if recorder is not None:
            recorder.close()
    summary = {"mode": mode.name, "chassis": args.chassis, **summary}
    if extra_summary is not None:
        summary.update(extra_summary())
    return summary


def _run_sim_realtime(args, mode, config: Config, show_view: bool) -> dict[str, Any]:
    import threading

    from roverbt.common.course import load_course
    from roverbt.hardware.sim.backend import SimCamera, SimCar, SimStepper
    from roverbt.hardware.sim.renderer import RenderOptions

    if args.laps is not None:
        raise UsageError("--laps is for lockstep runs; use --duration with --realtime")
    sim = config.sim
    car = SimCar(load_course(sim.world), args.chassis, config.camera, args.seed,
                 RenderOptions(noise_std=sim.noise_std, blur_sigma=sim.blur_sigma, brightness=sim.brightness),
                 texture_m_per_px=sim.texture_m_per_px)
    clock = WallClock()
    stepper = SimStepper(car, threading.Event())

    def sim_summary() -> dict[str, Any]:
        stepper.stop_event.set()
        m = car.metrics
        return {"laps": m.laps, "departures": m.departures, "cross_track_rms_m": round(m.cross_track_rms, 4),
                "cross_track_max_m": round(m.cross_track_max, 4), "distance_m": round(m.distance_m, 3)}

    try:
        return _run_realtime(args, mode, config, SimCamera(car, clock.now), car.chassis, show_view,
                             f"roverbt run {mode.name} ({args.chassis}, simulator, real time)", (stepper,),
                             sim_summary, odometry=lambda: car.odometry)
    finally:
        stepper.stop_event.set()


def _run_camera(args, mode, config: Config, show_view: bool) -> dict[str, Any]:
    from roverbt.hardware.video_camera import VideoCamera

    if args.laps is not None:
        raise UsageError("--laps needs the simulator; use --duration with --camera")
    camera = VideoCamera(args.camera)
    clock = WallClock()
    chassis = RecordingChassis(clock.now, echo=None if show_view or args.json else sys.stderr)
    summary = _run_realtime(args, mode, config, camera, chassis, show_view,
                            f"roverbt run {mode.name} (camera {args.camera}, commands not sent)")
    summary["commands"] = len(chassis.log)
    return summary


def _run_parking_trials(args: argparse.Namespace, config: Config) -> dict[str, Any]:
    from roverbt.parking_trials import run_trials

    if args.laps or args.ticks or args.duration:
        raise UsageError("parking runs trials: use --trials N, not --laps/--ticks/--duration")
    if args.slot:
        config = config.with_overrides({"parking": {"slot": args.slot}}, "command line")
    plotter = None
    if args.plot:
        from roverbt.parking_plot import check_writable

        plotter = check_writable(args.plot)
    summary, ours, theirs = run_trials(config, args.chassis, args.trials or 1, args.seed, args.baseline)
    if plotter is not None:
        from roverbt.common.course import load_course
        from roverbt.parking_plot import save_plot

        save_plot(args.plot, load_course(config.sim.world), config.parking.slot, args.chassis, ours, theirs)
    return summary


def _parking_text(summary: dict[str, Any]) -> str:
    lines = [f"{k:<24} {v}" for k, v in summary.items() if k != "baseline"]
    if "baseline" in summary:
        lines.append("baseline (vendor timed manoeuvre, same starts):")
        lines += [f"  {k:<22} {v}" for k, v in summary["baseline"].items() if k != "name"]
    return "\n".join(lines)


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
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
        return cmd_run(args)
    except (UsageError, *USAGE_ERRORS) as exc:
        print(f"roverbt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("roverbt: interrupted; the chassis was stopped", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - report in one line; the runners already stopped the chassis
        print(f"roverbt: run failed, the chassis was stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
