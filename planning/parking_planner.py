"""Parking manoeuvres by trajectory optimisation: CasADi + IPOPT, multiple shooting, free final time.

The NLP is built once per chassis type and obstacle count, with the start pose, goal pose and
obstacle rectangles as parameters, and reused for every request; a re-plan warm-starts from the
plan it replaces (passed in: the planner keeps nothing between requests). Every solve is capped in
wall time; when an attempt fails, the next one starts from another initial guess (scripted,
straight, fallback), and if all fail the request fails with a reason. Headings are bounded to a
quarter turn beyond the start and goal headings, and a plan that is still a detour (over twice the
straight distance's time) is kept only if no other guess does better.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from roverbt.common.geometry import Pose, Rect, footprint, overlap, wrap
from roverbt.planning.models import ChassisModel, PlanLimits, chassis_model

SUPERELLIPSE_POWER = 6
# A rectangle is kept clear as the superellipse (|dx/a|^p + |dy/b|^p)^(1/p) >= 1 through its edge
# midpoints, grown by the clearance; its corners are rounded by up to 11 % of the half sizes.


# Every plan is checked on the exact footprint, densely in time: it must keep this distance from the
# obstacles (room for the slot's position error and the tracking error), or it is re-solved with more
# clearance.
VERIFY_MARGIN_M = 0.02

# A parking manoeuvre turns at most this far beyond the range between its start and goal headings. Without
# the bound the solver may settle on a plan that loops (a U-turn or a spiral out of the way and back), up to
# three times as long: it drifts on odometry, and an Ackermann car ends it on a heading it cannot correct.
HEADING_DETOUR_RAD = math.pi / 2

# A plan that takes longer than this many times the straight distance at the top speed (or the turn at the top
# yaw rate) has most likely settled on a detour, even within the heading bound: the planner then also tries its
# other guesses and keeps the shortest plan. (Plans from the nominal starts take 0.9 to 1.8 times as long.)
DETOUR_FACTOR = 2.0


class PlanningError(RuntimeError):
    """The planner could not give a trajectory. ``reason`` is infeasible, timed_out or bad_request."""

    def __init__(self, reason: str, message: str, longest_solve_ms: float = 0.0) -> None:
        super().__init__(message)
        self.reason = reason
        self.longest_solve_ms = longest_solve_ms


@dataclass(frozen=True)
class Trajectory:
    """A planned manoeuvre: node times, model states (N+1, nx) and controls (N, nu)."""

    model: ChassisModel
    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def state_at(self, t: float) -> np.ndarray:
        """State at time ``t`` (clamped to the plan), linearly interpolated."""
        t = min(max(t, 0.0), self.duration)
        return np.array([np.interp(t, self.t, self.states[:, i]) for i in range(self.states.shape[1])])

    def centre_pose(self, state: np.ndarray) -> Pose:
        """Chassis-centre pose of a model state (the model's reference point may be the rear axle)."""
        x, y, th = float(state[0]), float(state[1]), float(state[2])
        off = -self.model.ref_offset
        return x + off * math.cos(th), y + off * math.sin(th), th

    @property
    def reverses(self) -> bool:
        v = self.states[:, 3]
        return bool((v < -1e-3).any())


@dataclass(frozen=True)
class PlanResult:
    """A plan and what it cost: ``solve_ms`` for the whole request, ``longest_solve_ms`` for its longest single
    IPOPT solve (each is capped at the planner's ``cap_s``), iterations of the last solve."""

    trajectory: Trajectory
    solve_ms: float
    iterations: int
    warm: bool
    attempts: int
    longest_solve_ms: float = 0.0
    solution: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    """The solver's primal and dual solution and the clearances it kept: what a re-plan warm-starts from."""

    def summary(self) -> dict[str, float | int | bool]:
        """A few figures for records and the live view (not the trajectory itself)."""
        return {"duration_s": round(self.trajectory.duration, 2), "solve_ms": round(self.solve_ms, 1),
                "attempts": self.attempts, "warm": self.warm, "reverses": self.trajectory.reverses}


class ParkingPlanner:
    """Plans collision-free manoeuvres between two chassis-centre poses among rectangular obstacles.

    Args:
        kind: chassis type.
        n_obstacles: how many obstacle rectangles each request carries (fixed per NLP).
        limits: speed, acceleration and steering-rate limits.
        intervals: shooting intervals (default: 24 for Ackermann, 20 otherwise).
        cap_s: wall-time cap of one IPOPT solve.
        clearance: extra distance kept from obstacles, m.
        phases: driving direction of each phase of the manoeuvre, ``forward``, ``reverse`` or ``any``;
            the car stops between phases. Fixing the pattern (e.g. forward, reverse, forward for an
            Ackermann car into a parallel bay) spares the solver the search for where to reverse.
    """

    def __init__(self, kind: str, n_obstacles: int, limits: PlanLimits | None = None, intervals: int | None = None,
                 cap_s: float = 0.5, clearance: float = 0.025, phases: tuple[str, ...] = ("any",)) -> None:
        self.model = chassis_model(kind)
        self.limits = limits or PlanLimits()
        # Ackermann manoeuvres are longer (a reversing leg): more intervals keep the corners from
        # cutting obstacles between nodes.
        self.n = intervals or (24 if kind == "ackermann" else 20)
        self.n_obstacles = n_obstacles
        self.cap_s = cap_s
        geom = self.model.geom
        self.length, self.width = geom.length_m, geom.width_m
        self.clearance = clearance
        self.phases = phases
        if any(ph not in ("forward", "reverse", "any") for ph in phases):
            raise ValueError(f"phases must be forward, reverse or any, not {phases}")
        self.n = max(self.n, 10 * len(phases))
        self.n -= self.n % len(phases)
        self._build()
        self._lock = threading.Lock()  # one solve at a time: the CasADi solvers are not re-entrant

    def _build(self) -> None:
        m, n = self.model, self.n
        nx, nu = m.nx, m.nu
        X = ca.SX.sym("X", nx, n + 1)  # noqa: N806 - matrix names
        U = ca.SX.sym("U", nu, n)  # noqa: N806
        n_ph = len(self.phases)
        per = n // n_ph
        T = ca.SX.sym("T", n_ph)  # noqa: N806 - one duration per phase
        p = ca.SX.sym("p", 6 + 6 * self.n_obstacles)  # start, goal, then per obstacle: rectangle and clearance
        xs = ca.SX.sym("xs", nx)
        us = ca.SX.sym("us", nu)
        f = ca.Function("f", [xs, us], [m.dynamics(xs, us)])
        g, lbg, ubg = [], [], []
        g.append(X[:3, 0] - p[0:3])
        g.append(X[3:, 0])
        g.append(X[:3, n] - p[3:6])
        g.append(X[3:, n])
        for k in range(n):
            h = T[k // per] / per
            xk, uk = X[:, k], U[:, k]
            k1 = f(xk, uk)
            k2 = f(xk + h / 2 * k1, uk)
            k3 = f(xk + h / 2 * k2, uk)
            k4 = f(xk + h * k3, uk)
            g.append(X[:, k + 1] - (xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
        n_eq = sum(int(e.shape[0]) for e in g)
        lbg += [0.0] * n_eq
        ubg += [0.0] * n_eq
        ref = -m.ref_offset  # body points are given relative to the chassis centre
        pw = SUPERELLIPSE_POWER
        hl, hw = self.length / 2, self.width / 2
        body_pts = [(hl, hw), (hl, -hw), (-hl, hw), (-hl, -hw)]
        for k in range(n + 1):
            th = X[2, k]
            c, s = ca.cos(th), ca.sin(th)
            bx = X[0, k] + ref * c
            by = X[1, k] + ref * s
            for j in range(self.n_obstacles):
                o = p[6 + 6 * j: 12 + 6 * j]
                cl = o[5]
                co, so = ca.cos(o[4]), ca.sin(o[4])
                # The car's corners and edge midpoints stay outside the obstacle (grown by the clearance)...
                for px, py in body_pts:
                    wx = bx + c * px - s * py - o[0]
                    wy = by + s * px + c * py - o[1]
                    lx, ly = co * wx + so * wy, -so * wx + co * wy
                    g.append(((lx / (o[2] + cl)) ** pw + (ly / (o[3] + cl)) ** pw) ** (1.0 / pw))
                    lbg.append(1.0)
                    ubg.append(math.inf)
                # ...and the obstacle's corners stay outside the car.
                for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                    wx = o[0] + co * sx * o[2] - so * sy * o[3] - bx
                    wy = o[1] + so * sx * o[2] + co * sy * o[3] - by
                    lx, ly = c * wx + s * wy, -s * wx + c * wy
                    g.append(((lx / (hl + cl)) ** pw + (ly / (hw + cl)) ** pw) ** (1.0 / pw))
                    lbg.append(1.0)
                    ubg.append(math.inf)
        lim = self.limits
        u_scale = ca.DM(m.bounds(lim)[3])
        effort = sum(ca.sumsqr(U[:, k] / u_scale) * T[k // per] / per for k in range(n))
        smooth = ca.sumsqr((U[:, 1:] - U[:, :-1]) / ca.repmat(u_scale, 1, n - 1))
        cost = ca.sum1(T) + 0.5 * effort + 0.05 * smooth
        w = ca.vertcat(ca.vec(X), ca.vec(U), T)
        # tol 1e-4: every plan is verified on the exact footprint and ends in a closed-loop alignment, so
        # tighter optimality buys nothing. MUMPS's own scaling costs more per factorisation than it saves here
        # (the variables are metres, radians and seconds, all of order one): a third off the cold solves.
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000,
                "ipopt.max_wall_time": self.cap_s, "ipopt.tol": 1e-4, "ipopt.acceptable_tol": 1e-3,
                "ipopt.mu_strategy": "adaptive", "ipopt.mumps_scaling": 0, "ipopt.mumps_permuting_scaling": 0}
        nlp = {"x": w, "f": cost, "g": ca.vertcat(*g), "p": p}
        self._solver = ca.nlpsol("parking", "ipopt", nlp, opts)
        warm_opts = dict(opts, **{"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
                                  "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                                  "ipopt.warm_start_slack_bound_push": 1e-6})
        self._warm_solver = ca.nlpsol("parking_warm", "ipopt", nlp, warm_opts)
        self._lbg, self._ubg = lbg, ubg
        xlo, xhi, ulo, uhi = m.bounds(lim)
        xl, xu = np.tile(xlo, (n + 1, 1)), np.tile(xhi, (n + 1, 1))
        if m.kind != "mecanum":  # the speed state is x[3]; a phase's direction bounds it at its nodes
            for j, ph in enumerate(self.phases):
                nodes = slice(j * per, (j + 1) * per + 1)
                if ph == "forward":
                    xl[nodes, 3] = 0.0
                elif ph == "reverse":
                    xu[nodes, 3] = 0.0
        t_lo = 1.0 if n_ph == 1 else 0.3
        self._lbw = np.concatenate([xl.ravel(), np.tile(ulo, n), [t_lo] * n_ph])
        self._ubw = np.concatenate([xu.ravel(), np.tile(uhi, n), [60.0] * n_ph])

    def _ref_pose(self, centre: Pose) -> Pose:
        off = self.model.ref_offset
        return centre[0] + off * math.cos(centre[2]), centre[1] + off * math.sin(centre[2]), centre[2]

    def _guess(self, start: Pose, goal: Pose, via: list[Pose]) -> np.ndarray:
        """A piecewise-straight path through ``via`` at a gentle speed, with consistent velocity states."""
        m, n = self.model, self.n
        if len(via) == n + 1:
            return self._dense_guess(via)
        pts = [start, *via, goal]
        seg = [math.hypot(b[0] - a[0], b[1] - a[1]) + 0.1 * abs(wrap(b[2] - a[2]))
               for a, b in zip(pts, pts[1:], strict=False)]
        total = sum(seg) or 1e-3
        cum = np.concatenate([[0.0], np.cumsum(seg)]) / total
        n_ph = len(self.phases)
        if len(pts) - 1 == n_ph:
            # One guess segment per phase: each phase's nodes cover its own segment.
            per = n // n_ph
            s = np.concatenate([np.linspace(cum[j], cum[j + 1], per + 1)[(1 if j else 0):] for j in range(n_ph)])
        else:
            s = np.linspace(0.0, 1.0, n + 1)
        yaw = np.unwrap([p[2] for p in pts])
        X = np.zeros((m.nx, n + 1))  # noqa: N806
        X[0] = np.interp(s, cum, [p[0] for p in pts])
        X[1] = np.interp(s, cum, [p[1] for p in pts])
        X[2] = np.interp(s, cum, yaw)
        t_total = total / (0.5 * self.limits.max_speed) + 2.0
        if len(pts) - 1 == n_ph:
            per = n // n_ph
            t_nodes = np.concatenate([[0.0], np.cumsum(np.repeat(
                [(length / (0.5 * self.limits.max_speed) + 0.7) / per for length in seg], per))])
        else:
            t_nodes = np.linspace(0.0, t_total, n + 1)
        vx_w = np.gradient(X[0], t_nodes)
        vy_w = np.gradient(X[1], t_nodes)
        w = np.gradient(X[2], t_nodes)
        c, sn = np.cos(X[2]), np.sin(X[2])
        v_body = c * vx_w + sn * vy_w
        lo, hi, _, _ = m.bounds(self.limits)
        if m.kind == "mecanum":
            X[3], X[4], X[5] = v_body, -sn * vx_w + c * vy_w, w
        elif m.kind == "tank":
            X[3], X[4] = v_body, w
        else:
            X[3] = v_body
            X[4] = np.arctan2(m.geom.wheelbase_m * w, np.where(np.abs(v_body) > 1e-3, v_body, 1e-3))
        X[3:, 0] = 0.0
        X[3:, -1] = 0.0
        X[3:] = np.clip(X[3:], np.array(lo[3:])[:, None], np.array(hi[3:])[:, None])
        U = np.zeros((m.nu, n))  # noqa: N806
        if len(pts) - 1 == n_ph:
            durations = [length / (0.5 * self.limits.max_speed) + 0.7 for length in seg]
        else:
            durations = [t_total / n_ph] * n_ph
        return np.concatenate([X.T.ravel(), U.T.ravel(), durations])

    def _dense_guess(self, path: list[Pose]) -> np.ndarray:
        """A guess of one pose per node (reference point), e.g. a scripted manoeuvre; phases split the nodes evenly."""
        m, n = self.model, self.n
        X = np.zeros((m.nx, n + 1))  # noqa: N806
        X[0] = [p[0] for p in path]
        X[1] = [p[1] for p in path]
        X[2] = np.unwrap([p[2] for p in path])
        per = n // len(self.phases)
        durations = []
        for j in range(len(self.phases)):
            seg = np.hypot(np.diff(X[0, j * per:(j + 1) * per + 1]), np.diff(X[1, j * per:(j + 1) * per + 1])).sum()
            durations.append(seg / (0.6 * self.limits.max_speed) + 0.5)
        t_nodes = np.concatenate([[0.0], np.cumsum(np.repeat(np.array(durations) / per, per))])
        vx_w, vy_w, w = (np.gradient(X[i], t_nodes) for i in range(3))
        c, sn = np.cos(X[2]), np.sin(X[2])
        v_body = c * vx_w + sn * vy_w
        if m.kind == "ackermann":
            X[3] = v_body
            X[4] = np.arctan2(m.geom.wheelbase_m * w * np.sign(v_body + 1e-9), np.abs(v_body) + 1e-3)
        elif m.kind == "tank":
            X[3], X[4] = v_body, w
        else:
            X[3], X[4], X[5] = v_body, -sn * vx_w + c * vy_w, w
        X[3:, 0] = 0.0
        X[3:, -1] = 0.0
        lo, hi, _, _ = m.bounds(self.limits)
        X[3:] = np.clip(X[3:], np.array(lo[3:])[:, None], np.array(hi[3:])[:, None])
        return np.concatenate([X.T.ravel(), np.zeros(m.nu * n), durations])

    def check_request(self, start: Pose, goal: Pose, obstacles: list[Rect]) -> None:
        """Raises PlanningError(bad_request) for a start inside an obstacle or a goal that does not fit."""
        if len(obstacles) != self.n_obstacles:
            raise PlanningError("bad_request", f"expected {self.n_obstacles} obstacles, got {len(obstacles)}")
        body_s = footprint(start, self.length, self.width)
        body_g = footprint(goal, self.length, self.width)
        for o in obstacles:
            if overlap(body_s, o):
                raise PlanningError("bad_request", "the start pose is inside an obstacle")
        for o in obstacles:
            if overlap(body_g, o, margin=self.clearance):
                raise PlanningError("bad_request", f"the slot is too small for the car: parked there it would "
                                                   f"come within {self.clearance * 100:.1f} cm of an obstacle")

    def plan(self, start: Pose, goal: Pose, obstacles: list[Rect], warm_from: PlanResult | None = None,
             via: list[Pose] | None = None, fallback_via: list[Pose] | None = None) -> PlanResult:
        """Plans from ``start`` to ``goal`` (chassis-centre poses, plan frame). Thread-safe: requests are solved
        one at a time, and nothing of one request carries over to the next unless it is passed in.

        Args:
            warm_from: an earlier plan of this planner to start from (re-planning).
            via: poses for the scripted initial guess (e.g. beside the slot), or a whole path of one pose
                per node.
            fallback_via: another scripted guess, tried last.

        Raises:
            PlanningError: bad_request, infeasible or timed_out.
        """
        self.check_request(start, goal, obstacles)
        with self._lock:
            return self._plan(start, goal, obstacles, warm_from.solution if warm_from is not None else None, via,
                              fallback_via)

    def _plan(self, start: Pose, goal: Pose, obstacles: list[Rect], last: dict[str, np.ndarray] | None,
              via: list[Pose] | None, fallback_via: list[Pose] | None) -> PlanResult:
        s_ref, g_ref = self._ref_pose(start), self._ref_pose(goal)
        g_ref = (g_ref[0], g_ref[1], s_ref[2] + wrap(g_ref[2] - s_ref[2]))
        attempts = []
        if last:
            attempts.append(("warm", last["x"], last["lam_g"], last["lam_x"]))
        # Guesses are built only when their attempt comes up: most requests succeed on the first.
        if via:
            attempts.append(("scripted", lambda: self._guess(s_ref, g_ref, [self._ref_pose(v) for v in via]), None,
                             None))
        attempts.append(("straight", lambda: self._guess(s_ref, g_ref, []), None, None))
        if fallback_via:
            attempts.append(("fallback", lambda: self._guess(s_ref, g_ref, [self._ref_pose(v) for v in fallback_via]),
                             None, None))
        started = time.perf_counter()
        last_status = ""
        n_obs = len(obstacles)
        clearance = np.full(n_obs, self.clearance)
        if last and len(last["clearance"]) == n_obs:
            # A re-plan starts with the clearances its predecessor needed.
            clearance = np.maximum(clearance, last["clearance"])
        # The slot bounds how much room a plan can keep from each obstacle: never ask for more than the
        # goal itself has.
        body_goal = footprint(goal, self.length, self.width)
        room = np.array([_room(body_goal, [o]) for o in obstacles])
        lbw, ubw = self._heading_bounds(s_ref[2], g_ref[2])
        lim = self.limits
        direct_s = max(math.hypot(goal[0] - start[0], goal[1] - start[1]) / lim.max_speed,
                       abs(g_ref[2] - s_ref[2]) / lim.max_yaw_rate)
        best: tuple[Trajectory, dict[str, np.ndarray], int, str] | None = None
        tries = 0
        longest = 0.0
        while attempts and time.perf_counter() - started < 3 * self.cap_s:
            name, x0, lam_g, lam_x = attempts.pop(0)
            x0 = x0() if callable(x0) else x0
            tries += 1
            params = [np.concatenate([o.as_params(), [c]]) for o, c in zip(obstacles, clearance, strict=True)]
            p = np.concatenate([s_ref, g_ref, *params])
            kwargs = {"x0": x0, "p": p, "lbx": lbw, "ubx": ubw, "lbg": self._lbg, "ubg": self._ubg}
            solver = self._solver
            if lam_g is not None:
                kwargs.update(lam_g0=lam_g, lam_x0=lam_x)
                solver = self._warm_solver
            solve_started = time.perf_counter()
            sol = solver(**kwargs)
            longest = max(longest, time.perf_counter() - solve_started)
            stats = solver.stats()
            last_status = stats.get("return_status", "")
            if not (stats.get("success") or last_status == "Solved_To_Acceptable_Level"):
                continue
            w = np.asarray(sol["x"]).ravel()
            traj = self._unpack(w)
            # The smooth obstacle shapes are rounded at the corners, and constraints hold only at the
            # nodes: check the exact footprint densely, and re-solve with more clearance from the
            # obstacles it comes too close to (as far as the slot allows).
            margins = np.minimum(VERIFY_MARGIN_M, np.maximum(room - 0.005, 0.0))
            close = [j for j, o in enumerate(obstacles)
                     if first_contact(traj, [o], self.length, self.width, margin=float(margins[j])) is not None]
            widen = [j for j in close if clearance[j] + 0.01 <= room[j]]
            touches = first_contact(traj, obstacles, self.length, self.width) is not None
            if widen:
                for j in widen:
                    clearance[j] = min(clearance[j] + 0.015, room[j] - 0.002)
                last_status = "too close to an obstacle between nodes"
                attempts.insert(0, (f"{name}, clearer", w, np.asarray(sol["lam_g"]).ravel(),
                                    np.asarray(sol["lam_x"]).ravel()))
                continue
            if touches:
                last_status = "contact between nodes"
                continue
            if best is None or traj.duration < best[0].duration:
                solution = {"x": w, "lam_g": np.asarray(sol["lam_g"]).ravel(),
                            "lam_x": np.asarray(sol["lam_x"]).ravel(), "clearance": clearance.copy()}
                best = (traj, solution, int(stats.get("iter_count", 0)), name)
            if traj.duration <= DETOUR_FACTOR * direct_s:
                break
            last_status = "a detour"
        if best is not None:
            traj, solution, iterations, name = best
            return PlanResult(traj, (time.perf_counter() - started) * 1e3, iterations, name.startswith("warm"), tries,
                              longest * 1e3, solution)
        reason = "timed_out" if "Time" in last_status or "Wall" in last_status else "infeasible"
        raise PlanningError(reason, f"no parking plan found ({last_status or 'no attempt'}) after "
                                    f"{(time.perf_counter() - started) * 1e3:.0f} ms", longest * 1e3)

    def _heading_bounds(self, start_yaw: float, goal_yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """The variable bounds with every node's heading kept within :data:`HEADING_DETOUR_RAD` of the range
        between ``start_yaw`` and ``goal_yaw`` (the goal's already unwrapped towards the start)."""
        lbw, ubw = self._lbw.copy(), self._ubw.copy()
        nx = self.model.nx
        yaw = slice(2, nx * (self.n + 1), nx)
        lbw[yaw] = min(start_yaw, goal_yaw) - HEADING_DETOUR_RAD
        ubw[yaw] = max(start_yaw, goal_yaw) + HEADING_DETOUR_RAD
        return lbw, ubw

    def _unpack(self, w: np.ndarray) -> Trajectory:
        m, n = self.model, self.n
        X = w[: m.nx * (n + 1)].reshape(n + 1, m.nx)  # noqa: N806
        U = w[m.nx * (n + 1): m.nx * (n + 1) + m.nu * n].reshape(n, m.nu)  # noqa: N806
        durations = w[-len(self.phases):]
        per = n // len(self.phases)
        steps = np.repeat(durations / per, per)
        return Trajectory(m, np.concatenate([[0.0], np.cumsum(steps)]), X, U)


def first_contact(traj: Trajectory, obstacles: list[Rect], length: float, width: float,
                  step_s: float = 0.05, margin: float = 0.0) -> float | None:
    """Time at which the car's exact footprint along ``traj`` first comes within ``margin`` of an obstacle, or None.

    Samples every ``step_s`` seconds; the separating-axis test runs on all samples at once.
    """
    times = np.arange(0.0, traj.duration + step_s, step_s)
    times = np.minimum(times, traj.duration)
    x = np.interp(times, traj.t, traj.states[:, 0])
    y = np.interp(times, traj.t, traj.states[:, 1])
    th = np.interp(times, traj.t, traj.states[:, 2])
    off = -traj.model.ref_offset
    cx, cy = x + off * np.cos(th), y + off * np.sin(th)
    c, s = np.cos(th), np.sin(th)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length / 2, width / 2]
    # Car corners for every sample: (T, 4, 2).
    car = np.stack([cx[:, None] + c[:, None] * local[:, 0] - s[:, None] * local[:, 1],
                    cy[:, None] + s[:, None] * local[:, 0] + c[:, None] * local[:, 1]], axis=-1)
    car_axes = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], axis=1)  # (T, 2, 2)
    hit = np.zeros(len(times), bool)
    for o in obstacles:
        oc = o.corners()
        oa = np.array([[math.cos(o.yaw), math.sin(o.yaw)], [-math.sin(o.yaw), math.cos(o.yaw)]])
        separated = np.zeros(len(times), bool)
        for k in range(2):  # the car's own axes
            axis = car_axes[:, k, :]
            pa = np.einsum("tcd,td->tc", car, axis)
            pb = oc @ axis.T  # (4, T)
            separated |= (pa.max(1) + margin < pb.min(0)) | (pb.max(0) + margin < pa.min(1))
        for k in range(2):  # the obstacle's axes
            pa = car @ oa[k]
            pb = oc @ oa[k]
            separated |= (pa.max(1) + margin < pb.min()) | (pb.max() + margin < pa.min(1))
        hit |= ~separated
    idx = np.flatnonzero(hit)
    return float(times[idx[0]]) if len(idx) else None


def _room(body: Rect, obstacles: list[Rect], limit: float = 0.1, step: float = 0.0025) -> float:
    """Distance (to ``step``, at most ``limit``) from ``body`` to the nearest obstacle.

    The largest multiple of ``step`` (up to ``limit``) such that no obstacle comes within it plus one step;
    the overlap test is monotone in the margin, so a bisection finds it in a few tests.
    """

    def clear(k: int) -> bool:  # no obstacle within (k + 1) steps
        return not any(overlap(body, o, (k + 1) * step) for o in obstacles)

    top = int(round(limit / step))
    if not clear(0):
        return 0.0
    if clear(top - 1):
        return top * step
    lo, hi = 0, top - 1  # clear(lo) holds, clear(hi) does not: the scan from 0 would stop at the first failure
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if clear(mid):
            lo = mid
        else:
            hi = mid
    return (lo + 1) * step
