"""Testing kit for trees: ``TreeHarness`` builds a mode's tree on a recording fake robot with an injected clock.

Example::

    from roverbt.common import keys
    from roverbt.testing import TreeHarness

    def test_stops_without_lane():
        h = TreeHarness("lane-keeping")
        h.tick(n=30, dt=0.05)
        assert h.last_command == (0.0, 0.0, 0.0)

Installed as a pytest plugin (entry point ``roverbt``): the blackboard is cleared around every test,
and the ``tree_harness`` fixture builds harnesses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import py_trees
import pytest

from roverbt.common import keys
from roverbt.common.clock import SimClock
from roverbt.common.stamped import Stamped
from roverbt.config import Config
from roverbt.hardware.none import RecordingChassis
from roverbt.hardware.robot import Robot
from roverbt.hardware.sim.devices import SimBuzzer, SimServos
from roverbt.inbox import Inbox
from roverbt.modes import BuildContext, ModeSpec, get_mode
from roverbt.perception.lane import DEFAULT_ROIS, LaneResult
from roverbt.perception.lane_estimate import LaneEstimate


def lane_estimate(line_y_m: float | None = 0.18, heading_deg: float = 0.0, bands: int | tuple[int, ...] = 3,
                  seen_at: float | None = 0.0, fork_heading_deg: float | None = None) -> LaneEstimate:
    """A hand-made lane observation: the line ``line_y_m`` left of the car centre, at ``heading_deg``.

    Args:
        line_y_m: lateral position of the line at the car centre; None for "no line in view".
        heading_deg: direction of the line relative to the car (positive: turns left).
        bands: how many of the default ROI bands saw the line (nearest first), 0..3, or which ones
            (indices into the default ROIs, 0 = nearest).
        seen_at: stamp of the latest frame that saw the line: the observation's own stamp when it sees one.
        fork_heading_deg: a branch's line leaves this one at the car, this many degrees to its right (the
            bands see both; the vendor's fields keep the first line).
    """
    weights = tuple(r[4] for r in DEFAULT_ROIS)
    seen = tuple(range(bands)) if isinstance(bands, int) else tuple(bands)
    if line_y_m is None or not seen:
        det = LaneResult(None, -1.0, (None,) * len(weights), (0.0,) * len(weights), weights)
        return LaneEstimate(det, (), None, None, seen_at, tuple(() for _ in weights))
    centers = tuple((100.0, 465.0 - 60.0 * i) if i in seen else None for i in range(len(weights)))
    det = LaneResult(10.0, 100.0, centers, tuple(400.0 if c else 0.0 for c in centers), weights)
    h = math.radians(heading_deg)
    band_x = (0.37, 0.44, 0.52)
    pts = tuple((x, line_y_m + math.tan(h) * x) for i, x in enumerate(band_x) if i in seen)
    candidates = [[(x, line_y_m + math.tan(h) * x)] if i in seen else [] for i, x in enumerate(band_x)]
    if fork_heading_deg is not None:
        # A second line leaving the first at the car centre, ``fork_heading_deg`` to the right of it.
        hf = h - math.radians(fork_heading_deg)
        for i, x in enumerate(band_x):
            if i in seen:
                candidates[i] = sorted([*candidates[i], (x, line_y_m + math.tan(hf) * x)], key=lambda p: -p[1])
    return LaneEstimate(det, pts, line_y_m, h, seen_at, tuple(tuple(c) for c in candidates))


class TreeHarness:
    """A mode's tree, a fake robot that records commands, and a clock that moves only on ``tick``.

    The robot records what it is told: chassis commands, beeps (``h.buzzer.beeps``) and servo moves
    (``h.servos.moves``), on the harness's clock. Sensor readings (odometry, ...) are posted by the test
    with :meth:`set`.

    Args:
        mode: mode name (or a :class:`roverbt.modes.ModeSpec`).
        config: configuration (default: the documented defaults).
        chassis: chassis type the tree is built for.
        run_options: the mode's extra run options by dest (``{"baseline": "vendor"}``).
        lockstep: build the tree for lockstep time (behaviours may wait on their threads, bounded).
        **options: settings overriding config sections, as ``section={field: value}``,
            e.g. ``lane_keeping={"speed_m_s": 0.2}``.
    """

    def __init__(self, mode: str | ModeSpec, config: Config | None = None, chassis: str = "mecanum",
                 run_options: dict[str, Any] | None = None, lockstep: bool = True,
                 **options: dict[str, Any]) -> None:
        py_trees.blackboard.Blackboard.clear()
        self.mode = get_mode(mode) if isinstance(mode, str) else mode
        base = self.mode.configured(config or Config())
        self.config = base.with_overrides(options, "TreeHarness options") if options else base
        self.clock = SimClock()
        self.chassis = RecordingChassis(self.clock.now)
        self.buzzer = SimBuzzer(self.clock.now)
        self.servos = SimServos(self.clock.now)
        self.robot = Robot(self.chassis, kind=chassis, buzzer=self.buzzer, servos=self.servos)
        self.inbox = Inbox()
        self.context = BuildContext(self.robot, self.config, self.clock, dict(run_options or {}), lockstep=lockstep)
        self.root = self.mode.build(self.context)
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.add_pre_tick_handler(self.inbox.commit)
        self.tree.setup(timeout=5.0)

    @property
    def now(self) -> float:
        return self.clock.now()

    def set(self, key: keys.Key | str, value: Any, stamp: float | None = None) -> None:
        """Seeds ``key`` with ``value`` observed at ``stamp`` (default: now); visible from the next tick."""
        item = value if isinstance(value, Stamped) else Stamped(value, self.now if stamp is None else stamp)
        self.inbox.post(key, item, item.stamp)

    def tick(self, n: int = 1, dt: float = 1.0 / 30.0,
             before: Callable[[TreeHarness], None] | None = None) -> py_trees.common.Status:
        """Ticks ``n`` times, advancing the clock by ``dt`` after each tick.

        Args:
            before: called before every tick (e.g. to post a fresh observation).

        Returns:
            the root's status after the last tick.
        """
        for _ in range(n):
            if before is not None:
                before(self)
            self.tree.tick()
            self.clock.advance(dt)
        return self.status

    @property
    def commands(self) -> list[tuple[float, float, float]]:
        """Every chassis command (vx, vy, wz) in order; a stop is (0, 0, 0)."""
        return [entry[1:] for entry in self.chassis.log]

    @property
    def last_command(self) -> tuple[float, float, float] | None:
        return self.chassis.last_command

    @property
    def status(self) -> py_trees.common.Status:
        return self.root.status

    @property
    def tip(self) -> str | None:
        """Name of the behaviour the last tick ended at."""
        tip = self.root.tip()
        return None if tip is None else tip.name

    def statuses(self) -> dict[str, py_trees.common.Status]:
        return {b.name: b.status for b in self.root.iterate()}

    def shutdown(self) -> None:
        """Stops the tree (every running behaviour terminates and cancels its motion) and closes its services."""
        self.root.stop(py_trees.common.Status.INVALID)
        self.tree.shutdown()
        self.context.services.close()


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def tree_harness() -> Callable[..., TreeHarness]:
    """Factory fixture: ``tree_harness("lane-keeping", chassis="tank")``."""
    return TreeHarness
