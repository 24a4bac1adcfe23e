"""One planning thread per session: plan requests are solved in order off the tick thread, and cancelled ones
are dropped unread.

The planner keeps nothing of one request for the next (a re-plan passes the plan it warm-starts from), so
a solve that finishes after its request was cancelled changes nothing.
"""

from __future__ import annotations

import concurrent.futures
import threading
from dataclasses import dataclass

from roverbt.common.geometry import Pose, Rect
from roverbt.planning.parking_planner import ParkingPlanner, PlanResult


@dataclass(frozen=True)
class PlanRequest:
    """A manoeuvre to plan: chassis-centre poses and obstacles in the plan frame, the guesses to try."""

    start: Pose
    goal: Pose
    obstacles: tuple[Rect, ...]
    warm_from: PlanResult | None = None
    via: tuple[Pose, ...] = ()
    fallback_via: tuple[Pose, ...] = ()


class PlanTicket:
    """A request in flight: poll ``done()``, then read ``result()`` (raises PlanningError when it failed)."""

    def __init__(self, future: concurrent.futures.Future, generation: int, service: PlanService) -> None:
        self._future = future
        self._generation = generation
        self._service = service

    @property
    def cancelled(self) -> bool:
        return self._generation != self._service.generation

    def done(self) -> bool:
        return self._future.done()

    def wait(self, timeout_s: float) -> bool:
        """Blocks up to ``timeout_s`` for the answer; True when it has come."""
        concurrent.futures.wait([self._future], timeout=timeout_s)
        return self._future.done()

    def result(self) -> PlanResult:
        return self._future.result(timeout=0)


class PlanService:
    """Owns a planner's thread for one session.

    Args:
        planner: the planner (built once per chassis and slot type; it may be shared between sessions, its
            solves are serialised).
    """

    def __init__(self, planner: ParkingPlanner) -> None:
        self.planner = planner
        self.generation = 0
        self._lock = threading.Lock()
        self._futures: list[concurrent.futures.Future] = []
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="parking-planner")

    def request(self, req: PlanRequest) -> PlanTicket:
        """Queues ``req``; the answer comes on the ticket."""
        with self._lock:
            future = self._pool.submit(self.planner.plan, req.start, req.goal, list(req.obstacles), req.warm_from,
                                       list(req.via), list(req.fallback_via))
            self._futures = [f for f in self._futures if not f.done()] + [future]
            return PlanTicket(future, self.generation, self)

    def cancel(self) -> None:
        """Drops every request in flight: queued ones never run, a running one is left to end and its answer
        is never read."""
        with self._lock:
            self.generation += 1
            for future in self._futures:
                future.cancel()
            self._futures = []

    def close(self) -> None:
        """Cancels everything and lets the thread end (without waiting for a solve in progress)."""
        self.cancel()
        self._pool.shutdown(wait=False, cancel_futures=True)
