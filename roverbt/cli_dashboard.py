"""``--dashboard`` for ``roverbt run`` and ``roverbt replay``: the options, and opening and closing the page."""

from __future__ import annotations

import argparse
import sys
from typing import Any


class DashboardUsageError(ValueError):
    """A dashboard that cannot be served as asked (an address without a token, a port in use)."""


def add_dashboard_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("dashboard")
    group.add_argument("--dashboard", action="store_true",
                       help="serve a live page: camera with perception drawn, tree, blackboard, map, STOP")
    group.add_argument("--dashboard-port", type=int, default=8080, metavar="PORT",
                       help="its port (default 8080; 0: any free one)")
    group.add_argument("--dashboard-host", default="127.0.0.1", metavar="ADDR",
                       help="its address (default 127.0.0.1; any other needs --dashboard-token)")
    group.add_argument("--dashboard-token", metavar="TOKEN", help="a secret the page asks for (needed beyond this "
                                                                  "machine)")
    group.add_argument("--dashboard-hz", type=float, default=5.0, metavar="HZ",
                       help="page updates (tree, values, camera image) per second (default 5: the page costs the "
                            "tick a few per cent; 10 costs about twice that)")


def check_dashboard_options(args: argparse.Namespace) -> None:
    """Refuses dashboard settings without ``--dashboard`` (they would be silently ignored)."""
    if getattr(args, "dashboard", False):
        return
    given = [flag for flag, default in (("--dashboard-port", 8080), ("--dashboard-host", "127.0.0.1"),
                                        ("--dashboard-token", None), ("--dashboard-hz", 5.0))
             if getattr(args, flag[2:].replace("-", "_")) != default]
    if given:
        raise DashboardUsageError(f"{', '.join(given)} set without --dashboard: add --dashboard, or drop them")


def open_dashboard(args: argparse.Namespace, title: str) -> Any:
    """The started dashboard (printing its address on stderr), or None without ``--dashboard``.

    Raises:
        DashboardUsageError: a refused address or a port in use.
    """
    if not getattr(args, "dashboard", False):
        return None
    from roverbt.dashboard.server import Dashboard, DashboardError

    try:
        dashboard = Dashboard(args.dashboard_host, args.dashboard_port, args.dashboard_token, args.dashboard_hz,
                              title=title)
        url = dashboard.start()
    except DashboardError as exc:
        raise DashboardUsageError(str(exc)) from None
    print(f"roverbt: dashboard at {url}", file=sys.stderr, flush=True)
    return dashboard


def close_dashboard(dashboard: Any, observer: Any, runner: Any, reason: str | None) -> None:
    """Shows how the run ended on the page, then stops serving."""
    if dashboard is None:
        return
    try:
        if observer is not None and runner is not None:
            observer.publish(runner)  # the tree as the run left it
        dashboard.ended(f"run over: {reason or 'its limit was reached'}")
    finally:
        dashboard.close()
