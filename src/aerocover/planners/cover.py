"""Proven optima from the cycle-cover integer programme with subtour cuts.

The programme is :func:`aerocover.bounds.cycle_cover_programme`: every cell
chooses how the path passes it (in from one neighbour, out to another, or a
single direction at the take-off and landing cells), the choices agree on
every edge, and each choice costs its turn weight
(:meth:`~aerocover.cost.CostModel.turn_weights`) plus half the weight of its
two moves (:meth:`~aerocover.cost.CostModel.move_weights`). An integer
solution is a path from take-off to landing plus disjoint cycles. HiGHS
(:func:`scipy.optimize.milp`) solves it; every cycle ``S`` it returns gets a
cut (the path must enter and leave ``S``: at least two of the edges across
its border are used, one where ``S`` holds an end) and the programme is
solved again, until the answer is one path. That path is optimal: the cuts
hold for every coverage path, so no path is cheaper than the programme.
This is Dantzig, Fulkerson and Johnson's (1954) subtour elimination applied
to the turn-cost cycle cover of Fekete and Krupke (2019).

For ``turns`` and ``weighted`` the costs are exact (J up to the constant
K2), so the answer is the proven optimum; for ``time`` it is proven best for
the long-leg surrogate, as in :mod:`aerocover.planners.exact`. The integer
programme is strong where turn costs dominate (its relaxation alone already
gives the optimum on most of the shared areas). CP-SAT on the same passage
variables with a circuit (:mod:`aerocover.planners.exact`) proves the small
shared areas faster; this planner proves optima CP-SAT does not reach in
minutes, such as star-100's 30 turns (6 programmes, 9 cuts, 116 s).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint, milp

from ..bounds import cycle_cover_programme
from ..errors import InputError, NoPathError
from ..problem import Problem
from . import register
from .base import Callback, Result, Stop, make_result


@dataclass(frozen=True)
class CoverParams:
    """Settings of :func:`plan_cover`.

    Parameters
    ----------
    work : float
        Work-seconds, used when the :class:`~aerocover.planners.Stop` gives
        none: each integer programme may explore :data:`NODES_PER_SECOND`
        branch-and-bound nodes a work-second (HiGHS is deterministic under a
        node limit, not under a time limit).
    max_rounds : int
        Re-solves with new cuts before giving up.
    """

    work: float = 30.0
    max_rounds: int = 50

    def __post_init__(self) -> None:
        if not self.work > 0:
            raise InputError(f"work must be positive, not {self.work!r}")
        if self.max_rounds < 1:
            raise InputError(f"max_rounds must be at least 1, not {self.max_rounds!r}")


#: Branch-and-bound nodes of one integer programme in a work-second.
NODES_PER_SECOND = 200


@dataclass(frozen=True)
class CoverOutcome:
    """What :func:`solve_cover` found: ``path`` is ``None`` unless it was proven."""

    path: np.ndarray | None
    bound: float | None
    rounds: int
    cuts: int
    seconds: float
    timed_out: bool = False

    def objective_bound(self, problem: Problem) -> float | None:
        """The bound in the objective's units: turns rounded up, J with K2, none for ``time``."""
        if self.bound is None or problem.cost.objective == "time":
            return None
        if problem.cost.objective == "turns":
            return float(math.ceil(self.bound - 1e-6))
        return self.bound + problem.cost.k2


def _costs(problem: Problem, prog) -> np.ndarray:
    """Surrogate cost of every passage: its turn weight plus half of each of its moves."""
    tw = problem.cost.turn_weights()
    mw = problem.cost.move_weights()
    a, b = prog.first, prog.second
    single = b < 0
    dist = np.abs(a - b) % 8
    steps = 4 - np.minimum(dist, 8 - dist)
    cost = np.where(single, 0.0, tw[np.clip(steps, 0, 4)])
    return cost + 0.5 * mw[a] + np.where(single, 0.0, 0.5 * mw[np.where(single, 0, b)])


def _parts(problem: Problem, prog, chosen: np.ndarray) -> tuple[np.ndarray, int]:
    """Component label of every cell in the chosen passages' graph, and their number."""
    nb = problem.grid.neighbours
    n = problem.n
    rows, cols = [], []
    for d in (prog.first[chosen], prog.second[chosen]):
        used = d >= 0
        cells = prog.cell[chosen][used]
        rows.append(cells)
        cols.append(nb[cells, d[used]])
    graph = sparse.csr_matrix((np.ones(sum(len(r) for r in rows)), (np.concatenate(rows), np.concatenate(cols))),
                              shape=(n, n))
    count, label = sparse.csgraph.connected_components(graph, directed=False)
    return label, count


def _walk(problem: Problem, prog, chosen: np.ndarray) -> np.ndarray:
    """The path of a solution with one component, from take-off to landing."""
    nb = problem.grid.neighbours
    ways = [[] for _ in range(problem.n)]
    for i in np.flatnonzero(chosen):
        c = int(prog.cell[i])
        for d in (prog.first[i], prog.second[i]):
            if d >= 0:
                ways[c].append(int(nb[c, d]))
    path = [problem.start]
    prev = -1
    while path[-1] != problem.end:
        here = path[-1]
        step = [w for w in ways[here] if w != prev]
        prev = here
        path.append(step[0])
    return np.asarray(path, dtype=np.int64)


def _cut(problem: Problem, prog, inside: np.ndarray) -> tuple[sparse.csr_matrix, float]:
    """Row and right-hand side: passages in ``inside`` that use an edge leaving it."""
    nb = problem.grid.neighbours
    row = np.zeros(len(prog.c))
    for d in (prog.first, prog.second):
        idx = np.flatnonzero((d >= 0) & inside[prog.cell])
        leaves = ~inside[nb[prog.cell[idx], d[idx]]]
        np.add.at(row, idx[leaves], 1.0)
    ends = int(inside[problem.start]) + int(inside[problem.end])
    return sparse.csr_matrix(row), 2.0 - ends


def solve_cover(problem: Problem, deadline: float = float("inf"), max_rounds: int = 50, upper: float | None = None,
                work: float = 30.0) -> CoverOutcome:
    """Solve the cycle-cover programme with subtour cuts until one path, ``max_rounds`` or ``deadline``.

    Each programme may explore ``work`` x :data:`NODES_PER_SECOND` nodes;
    ``deadline`` (``time.perf_counter``, a caller's time limit) caps the
    wall clock.

    ``upper``, the turns of a known path, lets HiGHS stop each programme
    once its gap is below one turn (turn counts are integers, so the answer
    is then optimal) under the ``turns`` objective. Raises
    :class:`NoPathError` (proven) where the programme has no solution: then
    no coverage path exists either.
    """
    t0 = time.perf_counter()
    prog = cycle_cover_programme(problem.grid, (problem.start, problem.end))
    c = _costs(problem, prog)
    cuts: list[sparse.csr_matrix] = []
    need: list[float] = []
    bound = None
    timed_out = False
    for rounds in range(1, max_rounds + 1):
        left = deadline - time.perf_counter()
        if left <= 0.01:
            timed_out = True
            break
        constraints = [LinearConstraint(prog.a, prog.b, prog.b)]
        if cuts:
            constraints.append(LinearConstraint(sparse.vstack(cuts).tocsr(), lb=np.array(need), ub=np.inf))
        options = {"node_limit": max(int(work * NODES_PER_SECOND), 10), "disp": False}
        if math.isfinite(left):
            options["time_limit"] = left
        if upper is not None and problem.cost.objective == "turns":
            options["mip_rel_gap"] = 0.9 / max(float(upper), 1.0)
        res = milp(c, constraints=constraints, integrality=np.ones(len(c)), bounds=Bounds(0, 1), options=options)
        if res.status == 2:
            raise NoPathError("no path visits every cell once between take-off and landing "
                              "(the cycle-cover programme has no solution)", proven=True)
        if res.status != 0 or res.x is None:
            dual = getattr(res, "mip_dual_bound", None)
            if dual is not None and np.isfinite(dual):
                bound = max(bound or -np.inf, float(dual))
            break
        bound = float(res.fun)
        if "mip_rel_gap" in options:
            bound = float(np.ceil(getattr(res, "mip_dual_bound", res.fun) - 1e-6))
        chosen = res.x > 0.5
        label, count = _parts(problem, prog, chosen)
        if count == 1:
            return CoverOutcome(_walk(problem, prog, chosen), bound, rounds, len(cuts), time.perf_counter() - t0, False)
        for part in range(count):
            inside = label == part
            if inside[problem.start] and inside[problem.end]:
                continue
            row, rhs = _cut(problem, prog, inside)
            cuts.append(row)
            need.append(rhs)
    timed_out |= time.perf_counter() >= deadline
    return CoverOutcome(None, bound, rounds, len(cuts), time.perf_counter() - t0, timed_out)


@register("cover")
def plan_cover(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: CoverParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """The proven optimum by the cycle-cover programme with subtour cuts (module docstring).

    Where the cuts have not closed within the time limit, the sweep
    constructor's path is returned (status ``feasible``) with the
    programme's bound, and ``message`` says so.

    Examples
    --------
    >>> from aerocover.grid import Grid
    >>> from aerocover.problem import make_problem
    >>> from aerocover.cost import CostModel
    >>> p = make_problem(Grid.from_strings(["....."] * 4), (0, 0), (3, 0), CostModel(objective="turns"))
    >>> r = plan_cover(p, rng=np.random.default_rng(0))
    >>> r.turns, r.status
    (6, 'optimal')
    """
    params = params or CoverParams()
    stop = stop or Stop()
    t0 = time.perf_counter()
    if problem.n == 1:
        return make_result(problem, [problem.start], planner="cover", status="optimal", bound=0.0, params=params)
    deadline = stop.deadline(t0)
    from .construct import construct_paths

    fallback = construct_paths(problem, rng, work=0.0)[0]  # the first path found
    out = solve_cover(problem, deadline, params.max_rounds, upper=problem.evaluate(fallback).turns,
                      work=stop.work if stop.work is not None else params.work)
    exact_objective = problem.cost.objective in ("turns", "weighted")
    bound = out.objective_bound(problem)
    extra = {"rounds": out.rounds, "cuts": out.cuts, "seconds": out.seconds, "time_limit_bound": out.timed_out}
    if out.path is not None:
        if callback is not None:
            callback(0, problem.objective(out.path))
        what = "proven optimal" if exact_objective else "proven optimal for the flight-time surrogate"
        return make_result(problem, out.path, planner="cover", status="optimal" if exact_objective else "feasible",
                           bound=bound, params=params, extra=extra,
                           message=f"{what} after {out.rounds} integer programmes and {out.cuts} subtour cuts")
    return make_result(problem, fallback, planner="cover", status="feasible", bound=bound, params=params, extra=extra,
                       message=(f"subtour cuts not closed in {out.rounds} rounds; "
                                "the sweep constructor's path"))
