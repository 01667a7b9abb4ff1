"""The default planner: exact where it proves quickly, else construct and improve.

``auto`` first builds the sweep constructor's paths
(:mod:`aerocover.planners.construct`). Small areas (``exact_cells`` cells or
fewer) then go to the CP-SAT model of :mod:`aerocover.planners.exact`,
hinted with the best of them, for a share of the time limit; where CP-SAT
proves the optimum, that is the answer. Otherwise the better of CP-SAT's
incumbent and the constructed path is improved by large neighbourhood
search (:mod:`aerocover.planners.improve`) for the rest of the time.
``Result.extra["ran"]`` says which parts ran and ``message`` says it
in words; the gap to the lower bound is added by
:func:`aerocover.planners.solve`.

Without a time limit, the budget grows with the area: ``n / 120`` seconds,
at least 10 and at most 300.
"""

from __future__ import annotations

import math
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
    exact_workers : int
        CP-SAT workers there. Three prove the small shared areas fastest on
        two cores (measured with ``turns``: L-48 proven in 0.6 to 2.5 s over
        six seeds, holes-60 in 0.7 to 1.1 s, where two workers did not prove
        L-48 in 4 s and eight took about 3 s for holes-60).
    lns : LnsParams or None
        Settings of the constructor and the improver.
    """

    exact_cells: int = 200
    exact_share: float = 0.6
    construct_share: float = 0.25
    exact_time: float = 5.0
    exact_workers: int = 3
    lns: LnsParams | None = None

    def __post_init__(self) -> None:
        if self.exact_cells < 0:
            raise InputError("exact_cells must be >= 0")
        if not 0.0 < self.exact_share <= 1.0:
            raise InputError("exact_share must lie in (0, 1]")
        if not 0.0 < self.construct_share < 1.0:
            raise InputError("construct_share must lie in (0, 1)")
        if self.exact_workers < 1:
            raise InputError("exact_workers must be at least 1")
        if not self.exact_time > 0:
            raise InputError("exact_time must be positive")


def default_time_limit(n: int) -> float:
    """Seconds ``auto`` runs on an area of ``n`` cells without a time limit."""
    return float(min(300.0, max(10.0, n / 120.0)))


def _exact(problem: Problem, hint: np.ndarray, rng: np.random.Generator, limit: float,
           target: float | None, workers: int) -> tuple[np.ndarray, str, float | None, float]:
    """CP-SAT on the whole area from a hinted path: ``(path, status name, bound, seconds)``.

    The model is :func:`aerocover.planners.exact.build_model`; the bound is
    in objective units (turns, or J including K2).
    """
    from ortools.sat.python import cp_model

    from .exact import add_hint, build_model, read_path

    cm = build_model(problem)
    add_hint(problem, cm, hint)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers
    solver.parameters.max_time_in_seconds = float(limit)
    solver.parameters.random_seed = int(rng.integers(0, 2**31 - 1))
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
    (6, 'optimal', ['construct', 'exact'])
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
    exact_limit = min(params.exact_share * budget, params.exact_time, max(deadline - time.perf_counter(), 0.01))
    if small:
        ran.append("exact")
        path, code, bound, wall = _exact(problem, start_path, streams[0], exact_limit, stop.target,
                                         workers=params.exact_workers)
        exact_objective = problem.cost.objective in ("turns", "weighted")
        if code == "OPTIMAL" or (stop.target is not None and stop.reached(problem.objective(path))):
            if code == "OPTIMAL":
                what = "proved optimal" if exact_objective else "proved optimal for the flight-time surrogate"
            else:
                what = "reached the target"
            return make_result(
                problem, path, planner="auto",
                status="optimal" if code == "OPTIMAL" and exact_objective else "feasible",
                bound=bound if exact_objective else None, params=params,
                message=f"exact CP-SAT {what} in {time.perf_counter() - t0:.2f} s",
                extra={"ran": ran, "cp_sat_status": code, "wall_time": wall},
            )
        if surrogate_cost(problem, path) <= surrogate_cost(problem, start_path):
            start_path = path
        exact_note = f"CP-SAT not proven in {exact_limit:.3g} s; "
    target = None
    if stop.target is not None and problem.cost.objective != "time":
        target = stop.target - (problem.cost.k2 if problem.cost.objective == "weighted" else 0.0)
    ran.append("lns")
    path, stats = improve(problem, start_path, rng=streams[2], deadline=deadline, params=lns,
                          target=target, max_windows=stop.max_iterations, callback=callback)
    t, v = stats.pop("trace")
    exact_objective = problem.cost.objective in ("turns", "weighted")
    status = "optimal" if stats["whole"] and exact_objective else "feasible"
    return make_result(
        problem, path, planner="auto", status=status, params=params,
        history=History(best=v, mean=v),
        message=(exact_note + f"sweep construction + LNS ({stats['windows']} windows, "
                 f"{stats['improved']} improving)"),
        extra={**stats, "ran": ran, "trace_seconds": t.tolist(),
               "start_cost": surrogate_cost(problem, start_path)},
    )
