"""The default planner: exact where it proves quickly, else construct and improve.

``auto`` first builds the sweep constructor's paths
(:mod:`aerocover.planners.construct`). Small areas (``exact_cells`` cells or
fewer) then go to the CP-SAT model of :mod:`aerocover.planners.cpsat`,
hinted with the best of them:

- Under ``turns`` (the model's credit form) CP-SAT's core-guided search
  gets a head start (``head_start`` seconds) and then keeps running in a
  thread beside large neighbourhood search
  (:mod:`aerocover.planners.improve`) for the whole time limit. The search
  stops as soon as CP-SAT proves an optimum or LNS reaches CP-SAT's
  proven bound (the path is then proven optimal too), and the better path
  wins. Measured with a 7.5 s limit (``python benchmarks/scale.py``):
  star-100 proven optimal (30) with every seed, blocks-150 45 or 46 turns,
  where CP-SAT for 4.5 s and then LNS gave 31 and 45 to 49.
- Otherwise (the passage form), CP-SAT runs alone for a share of the time
  limit, on one worker first (``first_work``, where most small areas are
  proven at once) and then on ``exact_workers``; where it proves the
  optimum, that is the answer, else the better of its incumbent and the
  constructed path goes to LNS for the rest.
- With a :class:`~aerocover.planners.Stop` that has ``max_iterations``
  (a reproducible run), CP-SAT always runs alone first.

Larger areas go from the constructor straight to LNS.
``Result.extra["ran"]`` says which parts ran and ``message`` says it
in words; the gap to the lower bound is added by
:func:`aerocover.planners.solve`.

Without a time limit, the budget grows with the area: ``n / 120`` seconds,
at least 10 and at most 300.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError, NoPathError
from ..grid import move_codes
from ..problem import Problem
from . import register
from .base import Callback, History, Result, Stop, make_result
from .construct import construct_paths, surrogate_cost
from .improve import LnsParams, improve
from ..stopping import by_work, solving


@dataclass(frozen=True)
class AutoParams:
    """Settings of :func:`plan_auto`.

    Parameters
    ----------
    exact_cells : int
        Areas up to this many cells go to CP-SAT first.
    construct_share : float
        Share of the work budget the sweep constructor's restarts may use on
        larger areas (the rest goes to LNS). Restarts pay: on nl-arable-5m
        the best of 6 s of them has 331 turns, of 15 s 315, where the
        first sweep has 505 and a minute of LNS from it reaches 464
        (measured with 57.5 s for the whole of ``auto``: 295 turns at 0.25,
        346 at 0.1, 303 at 0.5).
    exact_share : float
        Share of the work budget CP-SAT may use there when it runs alone.
    exact_time : float
        ... and at most this much deterministic time.
    head_start : float
        Seconds CP-SAT's core search runs alone before LNS starts beside
        it; long enough to prove most small areas (the shared ones with a
        proven optimum take 0.1 to 1.4 s, fr-vineyard-857 up to 5 s). It
        changes when LNS starts, not what either search finds.
    exact_workers : int
        CP-SAT workers on the passage form (``weighted``, ``time``); three
        prove it fastest on two cores (:mod:`aerocover.planners.cpsat`).
    first_work : float
        On the passage form, deterministic time of a first search on one
        worker, before the ``exact_workers``: where it proves the optimum,
        that is the answer, else its best path (where better) hints them.
        One worker proves most small areas at once where three interleaved
        workers take ten times as long: of the 28 exact runs of the 13
        shared fields of 11 to 145 cells (the Phantom 4 RTK at 60 m), it
        proved 12 within 0.12 of deterministic time, the example's in 0.21 s
        where three workers took 1.23 s; where neither proves, three find
        the better paths (``python benchmarks/first_proof.py``).
    race_share : float
        On larger areas, the share of LNS's work spent improving the best
        start path of each sweep axis (rows, columns, diagonals) in turn,
        before the best of them goes on alone; 0 goes on from the cheapest
        start at once. The cheapest start is often not the one LNS improves
        most (15 s of LNS on big-holes-5001: columns from 462 to 383 turns,
        rows from 475 to 462).
    lns : LnsParams or None
        Settings of the constructor and the improver.
    """

    exact_cells: int = 200
    exact_share: float = 0.6
    construct_share: float = 0.25
    exact_time: float = 5.0
    exact_workers: int = 3
    first_work: float = 0.25
    head_start: float = 1.0
    race_share: float = 0.3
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
        if not self.head_start >= 0:
            raise InputError("head_start must be >= 0")
        if not self.exact_time > 0:
            raise InputError("exact_time must be positive")
        if not self.first_work >= 0:
            raise InputError("first_work must be >= 0")
        if not 0.0 <= self.race_share < 1.0:
            raise InputError("race_share must lie in [0, 1)")


def default_work(n: int) -> float:
    """Work-seconds ``auto`` spends on an area of ``n`` cells where the :class:`Stop` gives none (about its
    seconds on an idle core): 3 up to 108 cells, rising to 10 at 360, ``n / 120`` beyond 1,200, at most 300.

    On the ten shared fields of 11 to 101 cells (at 60 m, the Phantom 4 RTK), 3 work-seconds a run gave missions as fast
    as 10 on eight, 1.9 % faster on one and 1.1 % slower on one: a small area's search has
    found what it finds in the first seconds, and a person planning a small field need not wait for more.
    """
    return float(min(300.0, max(min(10.0, max(3.0, n / 36.0)), n / 120.0)))


class _CpSat:
    """CP-SAT on the whole area from a hinted path, run here or in a thread beside LNS.

    The model is :func:`aerocover.planners.cpsat.build_model`, its portfolio
    :func:`aerocover.planners.cpsat.configure`. Objective values and bounds
    are in the surrogate's units without the paper's K2 (as in
    :func:`~aerocover.planners.construct.surrogate_cost`).
    """

    def __init__(self, problem: Problem, hint: np.ndarray, rng: np.random.Generator, work: float,
                 deadline: float, target: float | None, workers: int):
        from ortools.sat.python import cp_model

        from .cpsat import add_hint, build_model, configure

        self.problem = problem
        self.hint = hint
        self.cm = build_model(problem)
        add_hint(problem, self.cm, hint)
        self.solver = cp_model.CpSolver()
        self.core = configure(self.solver, self.cm, workers)  # the core search, which may run beside LNS
        self.workers = self.solver.parameters.num_workers
        self.deadline = deadline
        self.set_work(work)
        self.solver.parameters.random_seed = int(rng.integers(0, 2**31 - 1))
        self.bound = -math.inf  # best proven bound so far
        self.code = None
        self.error: BaseException | None = None
        self._thread = None
        scale = self.cm.objective_scale
        stop_at = None
        if target is not None and problem.cost.objective != "time":
            k2 = problem.cost.k2 if problem.cost.objective == "weighted" else 0.0
            stop_at = (target - k2) * scale + 1e-6

        class _Watch(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(inner) -> None:
                if stop_at is not None and inner.ObjectiveValue() <= stop_at:
                    inner.StopSearch()

        self._watch = _Watch()
        self._stop_at = stop_at
        self.solver.best_bound_callback = self._on_bound

    def set_work(self, work: float) -> None:
        """End the search after ``work`` of CP-SAT's deterministic time (interleaved, so the same on any machine)."""
        self.work = float(work)
        by_work(self.solver, work, self.deadline, self.workers, interleave=not self.core)

    def first_alone(self, work: float) -> None:
        """A first search on one worker, for ``work`` of deterministic time (:attr:`AutoParams.first_work`).

        Where it proves the optimum (or reaches the target), its outcome is
        this search's and :meth:`done` holds; else its best path, where
        cheaper, hints the main search.
        """
        from ortools.sat.python import cp_model

        from .cpsat import add_hint, read_path

        solver = cp_model.CpSolver()
        by_work(solver, work, self.deadline, 1)
        solver.parameters.random_seed = self.solver.parameters.random_seed
        solver.best_bound_callback = self._on_bound
        with solving(solver):
            code = solver.Solve(self.cm.model, self._watch)
        found = code in (cp_model.OPTIMAL, cp_model.FEASIBLE)
        if code in (cp_model.OPTIMAL, cp_model.INFEASIBLE) or (
                found and self._stop_at is not None and solver.ObjectiveValue() <= self._stop_at):
            self.solver, self.code = solver, code
            return
        if found:
            path = read_path(self.problem, self.cm, solver)
            if surrogate_cost(self.problem, path) < surrogate_cost(self.problem, self.hint):
                self.hint = path
                self.cm.model.ClearHints()
                add_hint(self.problem, self.cm, path)

    def proved(self) -> bool:
        """Whether the search has ended with a proven optimum (or the target)."""
        from ortools.sat.python import cp_model

        return self.error is None and self.code == cp_model.OPTIMAL

    def _on_bound(self, value: float) -> None:
        self.bound = max(self.bound, value / self.cm.objective_scale)

    def run(self) -> None:
        try:
            with solving(self.solver):
                self.code = self.solver.Solve(self.cm.model, self._watch)
        except BaseException as e:  # re-raised in the caller's thread by outcome()
            self.error = e

    def start(self) -> None:
        import threading

        self._thread = threading.Thread(target=self.run, name="aerocover-cp-sat", daemon=True)
        self._thread.start()

    def wait(self, seconds: float) -> None:
        """Wait at most ``seconds`` for the search in the thread to end."""
        if self._thread is not None:
            self._thread.join(timeout=seconds)

    def done(self) -> bool:
        return self.code is not None or self.error is not None

    def finish(self) -> None:
        """Wait for the search in the thread to end by its work (or the caller's time limit)."""
        if self._thread is not None:
            self._thread.join()

    def outcome(self) -> tuple[np.ndarray, str, float | None]:
        """``(path, status name, bound)``; the bound in the objective's units (turns, or J with K2)."""
        from ortools.sat.python import cp_model

        from .cpsat import INFEASIBLE_REASON, objective_bound, read_path

        if self.error is not None:
            raise self.error
        code = self.code
        if code == cp_model.INFEASIBLE:
            raise NoPathError(INFEASIBLE_REASON, proven=True)
        name = self.solver.StatusName(code)
        if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return self.hint, name, None
        path = read_path(self.problem, self.cm, self.solver)
        return path, name, objective_bound(self.problem, self.cm, self.solver)


def sweep_axis(problem: Problem, path: np.ndarray) -> int:
    """The axis (0 rows, 1 and 3 diagonals, 2 columns) most of ``path``'s moves follow."""
    codes = move_codes(problem.grid.cell_rc[path])
    return int(np.bincount(codes % 4, minlength=4).argmax())


def _axis_starts(problem: Problem, candidates: list[np.ndarray]) -> list[np.ndarray]:
    """The cheapest of ``candidates`` (cheapest first) along each :func:`sweep_axis`."""
    best: dict[int, np.ndarray] = {}
    for path in candidates:
        best.setdefault(sweep_axis(problem, path), path)
    return list(best.values())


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
    >>> r = plan_auto(p, rng=np.random.default_rng(0))
    >>> r.turns, r.status, r.extra["ran"]
    (6, 'optimal', ['construct', 'exact'])
    """
    params = params or AutoParams()
    lns = params.lns or LnsParams()
    stop = stop or Stop()
    work = stop.work if stop.work is not None else min(default_work(problem.n), stop.max_work or math.inf)
    deadline = stop.deadline()
    streams = rng.spawn(3)
    ran: list[str] = ["construct"]
    small = problem.n <= params.exact_cells
    share = 0.02 if small else params.construct_share  # of the work, for sweep restarts
    # under a time limit the restarts get their share of it too (a sweep of a large area can take seconds)
    restarts_end = deadline if stop.time_limit is None else time.perf_counter() + share * stop.time_limit
    candidates = construct_paths(problem, streams[1], lns.construct, deadline=restarts_end, work=share * work)
    start_path = min(candidates, key=lambda p: surrogate_cost(problem, p))
    left = (1.0 - share) * work
    exact_note = ""
    exact_objective = problem.cost.objective in ("turns", "weighted")
    beside: _CpSat | None = None

    def exact_result(cp: _CpSat, path: np.ndarray, code: str, bound, extra: dict) -> Result:
        if code == "OPTIMAL":
            what = "proved optimal" if exact_objective else "proved optimal for the flight-time surrogate"
        elif stop.target is not None and stop.reached(problem.objective(path)):
            what = "reached the target"
        else:
            what = "found the best path"
        return make_result(
            problem, path, planner="auto",
            status="optimal" if code == "OPTIMAL" and exact_objective else "feasible",
            bound=bound if exact_objective else None, params=params,
            message=(f"exact CP-SAT {what} in {cp.solver.deterministic_time:.2f} of its deterministic time"
                     + (", beside LNS" if extra.get("beside") else "")),
            extra={"ran": ran, "cp_sat_status": code, **extra,
                   "time_limit_bound": time.perf_counter() >= deadline},
        )

    if small:
        ran.append("exact")
        cp = _CpSat(problem, start_path, streams[0], left, deadline, stop.target, params.exact_workers)
        # the core search runs beside LNS for the whole budget, after a head
        # start in which it proves most small areas; not where max_iterations
        # asks for a bounded run, nor on the passage form. Each ends by its own
        # work and neither stops the other, so what they find does not depend
        # on when either ran.
        if cp.core and stop.max_iterations is None:
            cp.start()
            cp.wait(params.head_start)
            beside = cp
        else:
            budget = min(params.exact_share * left, params.exact_time)
            first = min(params.first_work, budget) if cp.workers > 1 else 0.0
            if first > 0:
                cp.first_alone(first)
            if not cp.done():
                cp.set_work(budget - first)
                cp.run()
            path, code, bound = cp.outcome()
            if code == "OPTIMAL" or (stop.target is not None and stop.reached(problem.objective(path))):
                return exact_result(cp, path, code, bound, {})
            if surrogate_cost(problem, path) <= surrogate_cost(problem, start_path):
                start_path = path
            left -= budget
            exact_note = f"CP-SAT not proven in {budget:.3g} of its deterministic time; "
    if beside is not None and beside.done():
        path, code, bound = beside.outcome()
        if code == "OPTIMAL" or (stop.target is not None and stop.reached(problem.objective(path))):
            return exact_result(beside, path, code, bound, {})
    target = None
    if stop.target is not None and problem.cost.objective != "time":
        target = stop.target - (problem.cost.k2 if problem.cost.objective == "weighted" else 0.0)
    ran.append("lns")
    enough = None
    if beside is not None:
        def enough(cost: float) -> bool:  # LNS's answer is not used once CP-SAT has proved its own
            return beside.done() and beside.proved()

        lns = replace(lns, parallel=1)  # CP-SAT's search has the other core
    raced, heats = 0, 1  # windows spent on the heats, start paths tried
    bound_by_time = False
    if not small and stop.max_iterations is None and params.race_share > 0:
        starts = _axis_starts(problem, candidates)
        if len(starts) > 1:
            each = params.race_share * left / len(starts)
            finals = []
            for s, child in zip(starts, streams[2].spawn(len(starts))):
                p, st = improve(problem, s, rng=child, work=each, deadline=deadline,
                                params=lns, target=target, callback=callback)
                finals.append((surrogate_cost(problem, p), p))
                raced += st["windows"]
                bound_by_time |= st["time_limit_bound"]
            start_path = min(finals, key=lambda f: f[0])[1]
            heats = len(starts)
            left -= params.race_share * left
    try:
        path, stats = improve(problem, start_path, rng=streams[2], work=left, deadline=deadline, params=lns,
                              target=target, max_windows=stop.max_iterations, callback=callback, enough=enough)
    finally:
        if beside is not None:
            beside.finish()
    stats["windows"] += raced
    stats["heats"] = heats  # start paths LNS tried before going on from the best
    stats["time_limit_bound"] = bound_by_time or stats["time_limit_bound"]
    w, v = stats.pop("trace")
    status = "optimal" if stats["whole"] and exact_objective else "feasible"
    bound = None
    if beside is not None:
        cp_path, code, bound = beside.outcome()
        if not exact_objective:
            bound = None
        if (code == "OPTIMAL" or (stop.target is not None and stop.reached(problem.objective(cp_path)))
                or surrogate_cost(problem, cp_path) < surrogate_cost(problem, path) - 1e-9):
            # LNS may have been stopped once CP-SAT proved: its counts are not part of the answer
            return exact_result(beside, cp_path, code, bound, {"beside": "lns"})
        if bound is not None and problem.objective(path) <= bound + 1e-6:
            status = "optimal"
        exact_note = "CP-SAT's core search beside; "
        stats["time_limit_bound"] |= bool(time.perf_counter() >= deadline)
    return make_result(
        problem, path, planner="auto", status=status, params=params, bound=bound,
        history=History(best=v, mean=v),
        message=(exact_note + f"sweep construction + LNS ({stats['windows']} windows, "
                 f"{stats['improved']} improving)"
                 + (", matching CP-SAT's bound" if status == "optimal" and beside is not None else "")),
        extra={**stats, "ran": ran, "trace_windows": w.tolist(),
               "start_cost": surrogate_cost(problem, start_path)},
    )
