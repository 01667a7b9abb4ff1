"""The default planner: exact where it proves quickly, else construct and improve.

``auto`` first builds the sweep constructor's paths
(:mod:`aerocover.planners.construct`). The smallest areas (``cover_cells``
cells or fewer) go to the cycle-cover programme with subtour cuts
(:mod:`aerocover.planners.cover`) for a share of the time limit, with
CP-SAT beside it in a thread; the first proof wins. The programme proves
most of them optimal within seconds. Small areas (``exact_cells``
cells or fewer) not yet proven then go to the CP-SAT model of :mod:`aerocover.planners.exact`,
hinted with the best of them, for a share of the time limit; where CP-SAT
proves the optimum, that is the answer. Otherwise the better of CP-SAT's
incumbent and the constructed path is improved by large neighbourhood
search (:mod:`aerocover.planners.improve`) for the rest of the time. Under
the ``turns`` objective, where the cycle-cover programme ran without
closing, its bound ends the later search as soon as a path meets it (that
path is optimal).
``Result.extra["ran"]`` says which parts ran and ``message`` says it
in words; the gap to the lower bound is added by
:func:`aerocover.planners.solve`.

Without a time limit, the budget grows with the area: ``n / 120`` seconds,
at least 10 and at most 300.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NoPathError
from ..problem import Problem
from . import register
from .base import Callback, History, Result, Stop, make_result
from .construct import construct_paths, restart_deadline, surrogate_cost
from .improve import LnsParams, improve


@dataclass(frozen=True)
class AutoParams:
    """Settings of :func:`plan_auto`.

    Parameters
    ----------
    exact_cells : int
        Areas up to this many cells go to CP-SAT first.
    construct_share : float
        Share of the time limit the sweep constructor's restarts may use on
        larger areas (the rest goes to LNS). Restarts pay: on nl-arable-5m
        the best of 6 s of them has 331 turns, of 15 s 315, where the
        first sweep has 505 and a minute of LNS from it reaches 464
        (measured with 57.5 s for the whole of ``auto``: 295 turns at 0.25,
        346 at 0.1, 303 at 0.5).
    exact_share : float
        Share of the time limit CP-SAT may use there.
    exact_time : float
        ... and at most this many seconds.
    cover_cells : int
        Areas up to this many cells go first to the cycle-cover programme
        with subtour cuts (:mod:`aerocover.planners.cover`) ...
    cover_share : float
        ... for this share of the time limit, while CP-SAT runs beside it
        with ``shared_workers`` workers (one leaves the programme a core of
        the two: measured, the programme then proves holes-60 and
        nl-nonconvex-12m in 1.6 and 2.4 s, where eight CP-SAT workers beside
        it slow it past 3 s).
    lns : LnsParams or None
        Settings of the constructor and the improver.
    """

    exact_cells: int = 200
    exact_share: float = 0.6
    cover_cells: int = 120
    cover_share: float = 0.85
    shared_workers: int = 1
    construct_share: float = 0.25
    exact_time: float = 5.0
    lns: LnsParams | None = None

    def __post_init__(self) -> None:
        if self.exact_cells < 0:
            raise InputError("exact_cells must be >= 0")
        if not 0.0 < self.exact_share <= 1.0:
            raise InputError("exact_share must lie in (0, 1]")
        if not 0.0 < self.construct_share < 1.0:
            raise InputError("construct_share must lie in (0, 1)")
        if self.cover_cells < 0 or not 0.0 < self.cover_share <= 1.0:
            raise InputError("cover_cells must be >= 0 and cover_share must lie in (0, 1]")
        if not self.exact_time > 0:
            raise InputError("exact_time must be positive")


def default_time_limit(n: int) -> float:
    """Seconds ``auto`` runs on an area of ``n`` cells without a time limit."""
    return float(min(300.0, max(10.0, n / 120.0)))


def _exact(problem: Problem, hint: np.ndarray, rng: np.random.Generator, limit: float,
           target: float | None, box: dict | None = None,
           workers: int = 8) -> tuple[np.ndarray, str, float | None, float]:
    """CP-SAT on the whole area from a hinted path: ``(path, status name, bound, seconds)``.

    The model is :func:`aerocover.planners.exact.build_model`; the bound is
    in objective units (turns, or J including K2).
    """
    from ortools.sat.python import cp_model

    from .exact import add_hint, build_model, read_path

    cm = build_model(problem)
    add_hint(problem, cm, hint)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers  # 8: the portfolio proves what 2 workers do not
    solver.parameters.max_time_in_seconds = float(limit)
    solver.parameters.random_seed = int(rng.integers(0, 2**31 - 1))
    if box is not None:
        box["solver"] = solver
    if target is not None and problem.cost.objective != "time":
        k2 = problem.cost.k2 if problem.cost.objective == "weighted" else 0.0
        stop_at = int(round((target - k2) * cm.objective_scale))

        class _Enough(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                if self.ObjectiveValue() <= stop_at:
                    self.StopSearch()

        code = solver.Solve(cm.model, _Enough())
    else:
        code = solver.Solve(cm.model)
    if code == cp_model.INFEASIBLE:
        raise NoPathError("CP-SAT proved that no path visits every cell once between take-off and landing", proven=True)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return hint, solver.StatusName(code), None, solver.WallTime()
    bound = solver.BestObjectiveBound() / cm.objective_scale
    if problem.cost.objective == "weighted":
        bound += problem.cost.k2
    elif problem.cost.objective == "turns":
        bound = float(math.ceil(bound - 1e-6))
    return read_path(problem, cm, solver), solver.StatusName(code), bound, solver.WallTime()


@register("auto")
def plan_auto(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: AutoParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """Exact CP-SAT where it proves optimality quickly, else constructor + LNS.

    Examples
    --------
    >>> from aerocover.grid import Grid
    >>> from aerocover.problem import make_problem
    >>> p = make_problem(Grid.from_strings(["....."] * 4), (0, 0), (3, 0))
    >>> r = plan_auto(p, rng=np.random.default_rng(0), stop=Stop(time_limit=5))
    >>> r.turns, r.status, r.extra["ran"]
    (6, 'optimal', ['construct', 'cover', 'exact'])
    """
    params = params or AutoParams()
    lns = params.lns or LnsParams()
    stop = stop or Stop()
    t0 = time.perf_counter()
    budget = stop.time_limit if stop.time_limit is not None else default_time_limit(problem.n)
    deadline = t0 + budget
    streams = rng.spawn(3)
    ran: list[str] = ["construct"]
    small = problem.n <= params.exact_cells
    share = 0.02 if small else params.construct_share  # of the budget, for sweep restarts
    candidates = construct_paths(problem, streams[1], lns.construct,
                                 deadline=restart_deadline(stop, share * (deadline - time.perf_counter())))
    start_path = min(candidates, key=lambda p: surrogate_cost(problem, p))
    exact_note = ""
    lower = None
    exact_limit = min(params.exact_share * budget, params.exact_time, max(deadline - time.perf_counter(), 0.01))
    exact_run = None
    if small and problem.n <= params.cover_cells:
        # CP-SAT (in a thread: it releases the interpreter) and the cycle-cover
        # programme with subtour cuts run side by side; the first proof wins
        from .cover import solve_cover

        ran += ["cover", "exact"]
        box: dict = {}

        def _run_exact() -> None:
            try:
                box["result"] = _exact(problem, start_path, streams[0], exact_limit, stop.target, box,
                                       workers=params.shared_workers)
            except NoPathError as e:
                box["error"] = e

        worker = threading.Thread(target=_run_exact, daemon=True)
        worker.start()
        limit = min(params.cover_share * budget, max(deadline - time.perf_counter(), 0.01))
        out = solve_cover(problem, time.perf_counter() + limit, upper=problem.evaluate(start_path).turns)
        if out.path is not None:
            while worker.is_alive():
                if "solver" in box:
                    box["solver"].StopSearch()
                worker.join(0.02)
            exact_objective = problem.cost.objective in ("turns", "weighted")
            what = "proved optimal" if exact_objective else "proved optimal for the flight-time surrogate"
            return make_result(
                problem, out.path, planner="auto", status="optimal" if exact_objective else "feasible",
                bound=out.objective_bound(problem), params=params,
                message=(f"cycle-cover programme with {out.cuts} subtour cuts {what} "
                         f"in {time.perf_counter() - t0:.2f} s"),
                extra={"ran": ran, "rounds": out.rounds, "cuts": out.cuts},
            )
        worker.join()
        if "error" in box:
            raise box["error"]
        exact_run = box["result"]
        exact_note = f"subtour cuts not closed in {limit:.3g} s; "
        if problem.cost.objective == "turns":
            lower = out.objective_bound(problem)
    goal = stop.target if lower is None else max(lower, stop.target if stop.target is not None else lower)
    if lower is not None and problem.objective(start_path) <= lower:
        return make_result(problem, start_path, planner="auto", status="optimal", bound=lower, params=params,
                           message=f"sweep construction met the lower bound in {time.perf_counter() - t0:.2f} s",
                           extra={"ran": ran})
    if small:
        if exact_run is None:
            ran.append("exact")
            exact_run = _exact(problem, start_path, streams[0], exact_limit, goal)
        path, code, bound, wall = exact_run
        exact_objective = problem.cost.objective in ("turns", "weighted")
        at_bound = lower is not None and problem.objective(path) <= lower
        if code == "OPTIMAL" or at_bound or (stop.target is not None and stop.reached(problem.objective(path))):
            if code == "OPTIMAL":
                what = "proved optimal" if exact_objective else "proved optimal for the flight-time surrogate"
            elif at_bound:
                what, code, bound = "met the lower bound", "OPTIMAL", lower
            else:
                what = "reached the target"
            return make_result(
                problem, path, planner="auto", status="optimal" if code == "OPTIMAL" and exact_objective else "feasible",
                bound=bound if exact_objective else None, params=params,
                message=f"exact CP-SAT {what} in {time.perf_counter() - t0:.2f} s",
                extra={"ran": ran, "cp_sat_status": code, "wall_time": wall},
            )
        if surrogate_cost(problem, path) <= surrogate_cost(problem, start_path):
            start_path = path
        exact_note += f"CP-SAT not proven in {exact_limit:.3g} s; "
    target = None
    if goal is not None and problem.cost.objective != "time":
        target = goal - (problem.cost.k2 if problem.cost.objective == "weighted" else 0.0)
    ran.append("lns")
    path, stats = improve(problem, start_path, rng=streams[2], deadline=deadline, params=lns,
                          target=target, max_windows=stop.max_iterations, callback=callback)
    t, v = stats.pop("trace")
    exact_objective = problem.cost.objective in ("turns", "weighted")
    status = "optimal" if (stats["whole"] and exact_objective) or (
        lower is not None and problem.objective(path) <= lower) else "feasible"
    return make_result(
        problem, path, planner="auto", status=status, params=params,
        history=History(best=v, mean=v),
        message=(exact_note + f"sweep construction + LNS ({stats['windows']} windows, "
                 f"{stats['improved']} improving)"),
        extra={**stats, "ran": ran, "trace_seconds": t.tolist(),
               "start_cost": surrogate_cost(problem, start_path)},
    )
