"""``roverbt sim serve`` (the simulator standing in for the robot's ROS 2 stack) and ``roverbt worker serve``
(a perception worker for another machine's runs), both over zenoh: the ``ros2`` extra."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from roverbt.common.chassis_geometry import CHASSIS_TYPES, chassis_for
from roverbt.config import Config, load_config
from roverbt.hardware.backends import BackendError


class Ros2UsageError(BackendError):
    """Bad ``roverbt sim`` / ``roverbt worker`` input (printed in one line, exit code 2)."""


def add_ros2_parsers(sub: argparse._SubParsersAction, positive_float: Any) -> None:
    """Adds ``sim serve`` and ``worker serve``."""
    sim = sub.add_parser("sim", help="the simulator as a stand-in robot for --backend ros2 (the ros2 extra)")
    sim_actions = sim.add_subparsers(dest="sim_command", required=True, parser_class=type(sim))
    serve = sim_actions.add_parser("serve", help="publish the camera and move the car by the Twists received, "
                                                 "with the robot's ROS 2 topic names, over zenoh")
    _endpoint_options(serve, listen_default=True)
    serve.add_argument("--chassis", choices=CHASSIS_TYPES,
                       help="chassis type (default: from MACHINE_TYPE, else mecanum)")
    serve.add_argument("--seed", type=int, default=0, help="start pose and camera noise (default 0)")
    serve.add_argument("--world", metavar="FILE", help="course map, a file or a built-in course (default: default)")
    serve.add_argument("--config", metavar="FILE", help="YAML settings (camera, sim, ros2 sections)")
    serve.add_argument("--fps", type=positive_float, default=30.0, help="camera frames per second (default 30)")
    limit = serve.add_mutually_exclusive_group()
    limit.add_argument("--laps", type=int, help="the course is done after N laps: a ros2 run against it ends, "
                                                "and the stand-in exits once the car is stopped")
    limit.add_argument("--duration", type=positive_float, metavar="S", help="exit after S seconds")
    serve.add_argument("--linger", type=positive_float, default=3.0, metavar="S",
                       help="after the course is done, wait S seconds for the controller's stop (default 3)")
    serve.add_argument("--record", metavar="FILE", help="JSON lines: every Twist received, the true pose at 10 Hz")
    serve.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    worker = sub.add_parser("worker", help="run a perception worker for runs elsewhere, over zenoh (the ros2 extra)")
    worker_actions = worker.add_subparsers(dest="worker_command", required=True, parser_class=type(worker))
    wserve = worker_actions.add_parser("serve", help="run worker NAME on the camera topic's frames and publish its "
                                                     "results under roverbt/<robot>/perception/NAME")
    wserve.add_argument("name", help="a registered worker (lane, road-objects, pose, hands, ...)")
    _endpoint_options(wserve, listen_default=False)
    wserve.add_argument("--config", metavar="FILE", help="YAML settings (the worker's sections, ros2)")
    wserve.add_argument("--robot", help="the robot's name in roverbt's keys (default: ros2.robot)")
    wserve.add_argument("--duration", type=positive_float, metavar="S", help="exit after S seconds")
    wserve.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def _endpoint_options(parser: argparse.ArgumentParser, listen_default: bool) -> None:
    where = parser.add_mutually_exclusive_group()
    default = "listens on ros2.endpoint" if listen_default else "connects to ros2.endpoint"
    where.add_argument("--listen", metavar="ENDPOINT", help=f"be the zenoh router at ENDPOINT (default: {default})")
    where.add_argument("--connect", metavar="ENDPOINT", help="join the zenoh router at ENDPOINT, e.g. "
                                                             "tcp/192.168.149.1:7447")


def _endpoint(args: argparse.Namespace, config: Config, listen_default: bool) -> tuple[str, str]:
    if args.listen is not None:
        return args.listen, "listen"
    if args.connect is not None:
        return args.connect, "connect"
    return config.ros2.endpoint, "listen" if listen_default else "connect"


def _config(args: argparse.Namespace, overrides: dict[str, dict[str, Any]]) -> Config:
    config = load_config(args.config)
    overrides = {k: v for k, v in overrides.items() if v}
    return config.with_overrides(overrides, "command line") if overrides else config


def cmd_sim(args: argparse.Namespace) -> int:
    """``roverbt sim serve``: serves until its limit, the course's end or Ctrl-C / SIGTERM; prints its summary."""
    from roverbt.hardware.ros2.transport import import_zenoh

    import_zenoh("roverbt sim serve")
    from roverbt.tools.sim_serve import ServeOptions, StandInRobot

    try:
        chassis = chassis_for(args.chassis)
    except ValueError as exc:
        raise Ros2UsageError(str(exc)) from None
    if args.laps is not None and args.laps < 1:
        raise Ros2UsageError("--laps must be at least 1")
    config = _config(args, {"course": {"map": args.world} if args.world else {}})
    endpoint, mode = _endpoint(args, config, listen_default=True)
    options = ServeOptions(endpoint, mode, chassis, args.seed, args.fps, args.laps, args.duration, args.linger,
                           args.record)
    ros2 = config.ros2
    with StandInRobot(config, options) as robot:
        print(f"stand-in robot ({chassis}) {'listening on' if mode == 'listen' else 'joined'} {endpoint}: camera "
              f"{ros2.image_topic} (and /compressed), commands {ros2.cmd_vel_topic}, odometry "
              f"{ros2.odom_topic or 'none'}", file=sys.stderr, flush=True)
        if mode == "listen":
            print(f"  connect with: roverbt run lane-keeping --backend ros2 (ros2.endpoint: {endpoint})",
                  file=sys.stderr, flush=True)
        summary = robot.serve()
    _print(summary, args.json)
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    """``roverbt worker serve NAME``: serves until its limit or Ctrl-C / SIGTERM; prints its summary."""
    from roverbt.hardware.ros2.transport import ZenohTransport, import_zenoh
    from roverbt.remote_workers import WorkerServer, results_key
    from roverbt.workers import get_worker

    import_zenoh("roverbt worker serve")
    spec = get_worker(args.name)
    config = _config(args, {"ros2": {"robot": args.robot} if args.robot else {}})
    endpoint, mode = _endpoint(args, config, listen_default=False)
    transport = ZenohTransport(endpoint, mode, config.ros2.namespace)
    try:
        server = WorkerServer(spec, config, transport)
        try:
            print(f"worker {spec.name} {'listening on' if mode == 'listen' else 'connected to'} {endpoint}: frames "
                  f"from {config.ros2.camera_topic}, results on {results_key(config.ros2, spec.name)}",
                  file=sys.stderr, flush=True)
            summary = server.serve(args.duration)
        finally:
            server.close()
    finally:
        transport.close()
    _print(summary, args.json)
    return 0


def _print(summary: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(summary), flush=True)
        return
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        print(f"{key:<{width}}  {value}", flush=True)


__all__ = ["Ros2UsageError", "add_ros2_parsers", "cmd_sim", "cmd_worker"]
