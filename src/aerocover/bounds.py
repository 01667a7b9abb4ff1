"""Lower bounds on the number of turns of any coverage path.

A path with ``t`` turns is ``t + 1`` straight segments, and each segment lies
inside one *line* of the area: a maximal run of consecutive cells along a
row, a column or (8-connected) a diagonal. The lines holding the segments
cover every cell, so ``t + 1`` is at least the fewest lines that cover the
area. Three facts make the bound stronger, each valid for every path:

* *alternation*: consecutive segments never share an orientation, so at most
  ``ceil(k / 2)`` of ``k`` segments have any one orientation:
  ``k >= 2 k_o - 1`` for the lines ``k_o`` used of each orientation ``o``.
  On an ``n x m`` rectangle this gives the back-and-forth optimum
  ``2 min(n, m) - 2``;
* *corners*: a cell without two opposite neighbours in any orientation
  cannot be flown straight through, so unless it is the take-off or landing
  cell the path turns there, and the two segments meeting there lie in two
  different lines: such a cell must be covered twice. At most two of them
  (the ends) are exempt;
* *counting*: those corner cells are distinct turns, so ``t`` is at least
  their number, less the take-off and landing cells among them.

The bound is the integer programme

    minimise z  s.t.  every cell lies in a chosen line (corner cells in two,
                      but for at most two of them),
                      z >= sum of chosen lines,
                      z >= 2 * (chosen lines of o) - 1  for each orientation o

solved by HiGHS (:func:`scipy.optimize.milp`) within a time limit; where it
does not finish, its proven dual bound is used, and on large areas (more
than ``LP_CELLS`` cells, where the integer programme's root alone takes
seconds) the linear relaxation, so the result is always valid.

A second bound comes from the *cycle-cover* relaxation (Fekete and Krupke
2019, "Practical methods for computing large covering tours and cycle covers
with turn cost", ALENEX): every cell chooses how the path passes it (in from
one neighbour, out to another), the choices agree on every edge, and each
choice that does not go straight on costs a turn. A coverage path is such a
choice; so is a path plus disjoint cycles, which is why it is a relaxation.
Its linear programme captures what the line cover misses (staircase
boundaries, holes, where the ends lie) and is usually the stronger of the
two; :func:`turn_lower_bound` takes the larger. See Arkin et
al. (2005), "Optimal covering tours with turn costs", SIAM J. Comput. 35(3),
and Fekete and Krupke (2018/2019) on covering tours with turn costs, for why
the minimum-turn problem itself is NP-hard.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint, linprog, milp

from .grid import Grid
from .stopping import solving

#: Orientations as a forward direction code: E (rows), S (columns), SE, SW.
ORIENTATIONS_8 = (0, 6, 7, 5)
ORIENTATIONS_4 = (0, 6)

#: Above this many cells the linear relaxation replaces the integer programme.
LP_CELLS = 3000
#: Above this many cells even the relaxation (tens of seconds for HiGHS on 90,000 cells) gives way to
#: counting: a path of t turns is t + 1 segments, each within one line, so t >= ceil(n / longest line) - 1.
LP_MAX_CELLS = 20000
#: Seconds the line cover's integer programme may take by default. Every
#: shared area up to 200 cells is solved in under 0.5 s but rect-12x12, whose
#: dual bound after 2 s (16) is no better than the cycle-cover bound.
LINE_SECONDS = 1.0

#: Branch-and-bound nodes HiGHS may explore for the line-cover bound (where it is not proven by then, its dual bound).
LINE_NODES = 500


def lines(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Maximal straight runs of cells.

    Returns ``(line_of, orientation)``: ``line_of[c, k]`` is the line through
    cell ``c`` along the ``k``-th orientation, and ``orientation[l]`` is the
    orientation index of line ``l``. Each cell finds the head of its run by
    pointer doubling over the neighbour table (``log2`` of the longest run
    array steps, no per-cell loop).
    """
    orients = ORIENTATIONS_8 if grid.connectivity == 8 else ORIENTATIONS_4
    nb = grid.neighbours
    n = grid.n
    line_of = np.full((n, len(orients)), -1, dtype=np.int64)
    orientation = []
    count = 0
    cells = np.arange(n)
    for k, d in enumerate(orients):
        back = nb[:, (d + 4) % 8]
        head = np.where(back >= 0, back, cells)
        while True:
            nxt = head[head]
            if np.array_equal(nxt, head):
                break
            head = nxt
        heads = np.flatnonzero(back < 0)
        number = np.full(n, -1, dtype=np.int64)
        number[heads] = count + np.arange(len(heads))
        line_of[:, k] = number[head]
        orientation.append(np.full(len(heads), k, dtype=np.int64))
        count += len(heads)
    return line_of, np.concatenate(orientation)


def corner_cells(grid: Grid) -> np.ndarray:
    """Cells that no path can fly straight through (no two opposite neighbours)."""
    orients = ORIENTATIONS_8 if grid.connectivity == 8 else ORIENTATIONS_4
    nb = grid.neighbours
    straight = np.zeros(grid.n, dtype=bool)
    for d in orients:
        straight |= (nb[:, d] >= 0) & (nb[:, (d + 4) % 8] >= 0)
    return np.flatnonzero(~straight)


def _programme(grid: Grid, ends: tuple[int, int] | None):
    """Objective, constraints, integrality and bounds of the line-cover programme."""
    n = grid.n
    line_of, orientation = lines(grid)
    n_lines = len(orientation)
    n_orient = line_of.shape[1]
    corners = corner_cells(grid)
    if ends is not None:
        corners = corners[~np.isin(corners, ends)]
    exempt = ends is None and len(corners) > 0
    n_slack = len(corners) if exempt else 0
    n_var = n_lines + 1 + n_slack  # lines, z, then one exemption per corner
    rows = np.repeat(np.arange(n), n_orient)
    cover = sparse.csr_matrix((np.ones(n * n_orient), (rows, line_of.reshape(-1))), shape=(n, n_var))
    need = np.ones(n)
    need[corners] = 2.0
    if n_slack:
        cover = cover + sparse.csr_matrix(
            (np.ones(n_slack), (corners, n_lines + 1 + np.arange(n_slack))), shape=(n, n_var)
        )
    total = np.zeros((1, n_var))
    total[0, :n_lines] = -1.0
    total[0, n_lines] = 1.0
    per_orient = sparse.csr_matrix(
        (
            np.concatenate((-2.0 * np.ones(n_lines), np.ones(n_orient))),
            (
                np.concatenate((orientation, np.arange(n_orient))),
                np.concatenate((np.arange(n_lines), np.full(n_orient, n_lines))),
            ),
        ),
        shape=(n_orient, n_var),
    )
    # z is at least the corner turns plus one segment
    count = np.zeros((1, n_var))
    count[0, n_lines] = 1.0
    if n_slack:
        count[0, n_lines + 1 :] = 1.0
    constraints = [
        LinearConstraint(cover, lb=need, ub=np.inf),
        LinearConstraint(sparse.csr_matrix(total), lb=0.0, ub=np.inf),
        LinearConstraint(per_orient, lb=-1.0, ub=np.inf),
        LinearConstraint(sparse.csr_matrix(count), lb=len(corners) + 1.0, ub=np.inf),
    ]
    if n_slack:
        budget = np.zeros((1, n_var))
        budget[0, n_lines + 1 :] = 1.0
        constraints.append(LinearConstraint(sparse.csr_matrix(budget), lb=0.0, ub=2.0))
    c = np.zeros(n_var)
    c[n_lines] = 1.0
    upper = np.ones(n_var)
    upper[n_lines] = np.inf
    return c, constraints, upper, n_lines


@functools.lru_cache(maxsize=64)
def _bound(grid: Grid, time_limit: float, ends: tuple[int, int] | None) -> tuple[int, bool]:
    n = grid.n
    if n <= 1:
        return 0, True
    if n > LP_MAX_CELLS:
        line_of, _ = lines(grid)
        longest = int(np.bincount(line_of.reshape(-1)[line_of.reshape(-1) >= 0]).max())
        return max(math.ceil(n / longest) - 1, 0), False
    c, constraints, upper, n_lines = _programme(grid, ends)
    if n > LP_CELLS:
        return _lp_bound(c, constraints, upper), False
    res = milp(
        c,
        constraints=constraints,
        integrality=np.ones(len(c)),
        bounds=Bounds(0, upper),
        # a node limit, so that the bound is the same on any machine; the time limit guards it
        options={"node_limit": LINE_NODES, "time_limit": 20 * time_limit, "disp": False},
    )
    if res.status == 0 and res.fun is not None:
        return max(int(round(res.fun)) - 1, 0), True
    dual = getattr(res, "mip_dual_bound", None)
    lp = _lp_bound(c, constraints, upper)
    if dual is None or not np.isfinite(dual):
        return lp, False
    return max(math.ceil(dual - 1e-6) - 1, lp, 0), False


def _lp_bound(c: np.ndarray, constraints: list[LinearConstraint], upper: np.ndarray) -> int:
    """``ceil`` of the linear relaxation's optimum, less one segment (HiGHS dual simplex)."""
    a_ub, b_ub = [], []
    for con in constraints:
        a = sparse.csr_matrix(con.A)
        lb = np.broadcast_to(np.asarray(con.lb, dtype=float), (a.shape[0],))
        ub = np.broadcast_to(np.asarray(con.ub, dtype=float), (a.shape[0],))
        keep = np.isfinite(lb)
        if keep.any():
            a_ub.append(-a[keep])
            b_ub.append(-lb[keep])
        keep = np.isfinite(ub)
        if keep.any():
            a_ub.append(a[keep])
            b_ub.append(ub[keep])
    res = linprog(
        c,
        A_ub=sparse.vstack(a_ub).tocsr(),
        b_ub=np.concatenate(b_ub),
        bounds=np.column_stack((np.zeros(len(c)), upper)),
        method="highs-ds",
    )
    if res.status != 0:
        return 0
    # the dual simplex optimum is exact up to its tolerance
    return max(math.ceil(res.fun - 1e-6) - 1, 0)


def turn_lower_bound(grid: Grid, time_limit: float = LINE_SECONDS, ends: tuple[int, int] | None = None) -> int:
    """The fewest turns any coverage path of ``grid`` can have (a valid bound).

    The larger of the line-cover bound (its integer programme within
    ``time_limit`` seconds) and :func:`cycle_cover_bound`. ``ends`` (take-off
    and landing cell indices) sharpens both; without them any two cells may
    be the ends.

    Examples
    --------
    >>> turn_lower_bound(Grid.from_strings(["......"] * 4))
    6
    """
    ends = _ends(ends)
    return max(_bound(grid, float(time_limit), ends)[0], _cycle_bound(grid, CC_SECONDS, ends))


def line_cover_bound(grid: Grid, time_limit: float = LINE_SECONDS,
                     ends: tuple[int, int] | None = None) -> tuple[int, bool]:
    """``(bound, proven)``: the bound and whether the integer programme was solved."""
    return _bound(grid, float(time_limit), _ends(ends))


def _ends(ends) -> tuple[int, int] | None:
    return None if ends is None else (int(ends[0]), int(ends[1]))


# --- the cycle-cover relaxation ---------------------------------------------

#: Up to this many cells the cycle-cover programme goes to HiGHS's simplex
#: (and, up to ``CC_IP_CELLS``, its integer version to CP-SAT with one worker
#: for ``CC_IP_WORK`` units of deterministic time, about seconds, so that
#: the bound does not depend on the machine's load); above, to the
#: first-order solver PDLP.
CC_SIMPLEX_CELLS = 400
CC_IP_CELLS = 160
CC_IP_WORK = 1.0
#: PDLP's iteration cap (deterministic; a time cap guards it as well), and its work in all: iterations times
#: the programme's nonzeros, so that a grid near :data:`LP_MAX_CELLS` stops sooner (the bound is valid
#: wherever PDLP stops).
CC_ITERATIONS = 40000
CC_WORK = 4.0e9
#: PDLP's relative and absolute optimality tolerance.
CC_TOLERANCE = 1e-4
#: Seconds the cycle-cover programme may take inside :func:`turn_lower_bound`.
CC_SECONDS = 120.0


@dataclass(frozen=True)
class CycleCoverProgramme:
    """``min c x  s.t.  A x = b, 0 <= x <= 1`` over the passages of a grid.

    A *passage* is what a path does at one cell: it enters from the
    neighbour in direction ``first`` and leaves towards ``second`` (the pair
    is unordered), or, at a path end, uses the single direction ``first``
    (``second == -1``). ``cell`` holds the passage's cell.
    """

    c: np.ndarray
    a: sparse.csr_matrix
    b: np.ndarray
    cell: np.ndarray
    first: np.ndarray
    second: np.ndarray


def cycle_cover_programme(grid: Grid, ends: tuple[int, int] | None) -> CycleCoverProgramme:
    """The cycle-cover relaxation with turn costs (Fekete and Krupke 2019).

    Every cell takes exactly one passage; where a passage at ``u`` uses the
    edge to its neighbour ``v``, the passage at ``v`` uses it too. A coverage
    path is such a choice, with the take-off and landing cells (any two
    cells, where ``ends`` is ``None``) taking single-direction passages, and
    its turns are the passages that do not go straight on; the other
    choices add disjoint cycles. The cost of a passage is 1 unless it is
    straight, so the programme's optimum is at most any path's turns.
    """
    nb = grid.neighbours
    n = grid.n
    dirs = [d for d in range(8) if grid.connectivity == 8 or d % 2 == 0]
    cells = np.arange(n)
    is_end = np.zeros(n, dtype=bool)
    if ends is not None:
        is_end[list(ends)] = True
    cell, first, second, cost = [], [], [], []
    for i, a in enumerate(dirs):
        for b in dirs[i + 1:]:
            ok = (nb[:, a] >= 0) & (nb[:, b] >= 0) & ~is_end
            idx = cells[ok]
            cell.append(idx)
            first.append(np.full(len(idx), a))
            second.append(np.full(len(idx), b))
            cost.append(np.full(len(idx), 0.0 if b - a == 4 else 1.0))
    single = is_end if ends is not None else np.ones(n, dtype=bool)
    for a in dirs:
        idx = cells[single & (nb[:, a] >= 0)]
        cell.append(idx)
        first.append(np.full(len(idx), a))
        second.append(np.full(len(idx), -1))
        cost.append(np.zeros(len(idx)))
    cell = np.concatenate(cell)
    first = np.concatenate(first)
    second = np.concatenate(second)
    m = len(cell)
    # one row per cell, one per undirected edge (+1 from its lower direction code's side)
    edge = np.full((n, 8), -1, dtype=np.int64)
    count = n
    for d in dirs:
        if d >= 4:
            continue
        v = nb[:, d]
        ok = v >= 0
        ids = count + np.arange(int(ok.sum()))
        count += len(ids)
        edge[ok, d] = ids
        edge[v[ok], d + 4] = ids
    rows = [cell]
    cols = [np.arange(m)]
    vals = [np.ones(m)]
    for d in (first, second):
        used = d >= 0
        rows.append(edge[cell[used], d[used]])
        cols.append(np.flatnonzero(used))
        vals.append(np.where(d[used] < 4, 1.0, -1.0))
    b = np.zeros(count)
    b[:n] = 1.0
    if ends is None:  # exactly two path ends somewhere
        rows.append(np.full(int((second < 0).sum()), count))
        cols.append(np.flatnonzero(second < 0))
        vals.append(np.ones(int((second < 0).sum())))
        b = np.append(b, 2.0)
        count += 1
    a = sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(count, m)
    )
    return CycleCoverProgramme(np.concatenate(cost), a, b, cell, first, second)


def lagrangian_bound(prog: CycleCoverProgramme, y: np.ndarray) -> float:
    """A valid lower bound from any multipliers ``y`` of the equality rows.

    For ``0 <= x <= 1`` and ``A x = b``: ``c x = b y + (c - A^T y) x >= b y +
    sum(min(0, c - A^T y))``, whatever ``y`` is, so an approximate dual
    from any solver gives a bound that is exact arithmetic away from valid.
    """
    reduced = prog.c - prog.a.T @ y
    return float(prog.b @ y + np.minimum(reduced, 0.0).sum())


def _pdlp_duals(prog: CycleCoverProgramme, tolerance: float, time_limit: float) -> np.ndarray:
    from ortools.pdlp import solvers_pb2
    from ortools.pdlp.python import pdlp

    qp = pdlp.QuadraticProgram()
    qp.objective_vector = prog.c
    qp.constraint_lower_bounds = prog.b
    qp.constraint_upper_bounds = prog.b
    qp.variable_lower_bounds = np.zeros(len(prog.c))
    qp.variable_upper_bounds = np.ones(len(prog.c))
    qp.constraint_matrix = prog.a.tocsc()
    params = solvers_pb2.PrimalDualHybridGradientParams()
    crit = params.termination_criteria
    crit.simple_optimality_criteria.eps_optimal_relative = tolerance
    crit.simple_optimality_criteria.eps_optimal_absolute = tolerance
    crit.iteration_limit = int(max(200, min(CC_ITERATIONS, CC_WORK // max(prog.a.nnz, 1))))
    crit.time_sec_limit = time_limit
    params.num_threads = 2
    result = pdlp.primal_dual_hybrid_gradient(qp, params)
    return np.asarray(result.dual_solution, dtype=float)


def _integer_cycle_bound(prog: CycleCoverProgramme, time_limit: float) -> float:
    """CP-SAT's proven lower bound on the integer cycle-cover programme (unit costs)."""
    from ortools.sat.python import cp_model

    model = cp_model.CpModel()
    x = [model.NewBoolVar("") for _ in range(len(prog.c))]
    a = prog.a.tocsr()
    for i in range(a.shape[0]):
        lo, hi = a.indptr[i], a.indptr[i + 1]
        model.Add(sum(int(v) * x[j] for j, v in zip(a.indices[lo:hi], a.data[lo:hi])) == int(prog.b[i]))
    model.Minimize(sum(x[j] for j in np.flatnonzero(prog.c)))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = CC_IP_WORK
    solver.parameters.linearization_level = 2
    with solving(solver):
        code = solver.Solve(model)
    return float(solver.BestObjectiveBound()) if code in (cp_model.OPTIMAL, cp_model.FEASIBLE) else 0.0


@functools.lru_cache(maxsize=64)
def _cycle_bound(grid: Grid, time_limit: float, ends: tuple[int, int] | None) -> int:
    if grid.n <= 2 or grid.n > LP_MAX_CELLS:  # beyond, PDLP takes minutes: the counting bound stands alone
        return 0
    prog = cycle_cover_programme(grid, ends)
    if grid.n <= CC_SIMPLEX_CELLS:
        res = linprog(prog.c, A_eq=prog.a, b_eq=prog.b, bounds=(0, 1), method="highs-ds")
        if res.status != 0:
            return 0
        best = lagrangian_bound(prog, np.asarray(res.eqlin.marginals, dtype=float))
        if grid.n <= CC_IP_CELLS:
            best = max(best, _integer_cycle_bound(prog, time_limit))
    else:
        best = lagrangian_bound(prog, _pdlp_duals(prog, CC_TOLERANCE, max(time_limit, 1.0)))
    return max(math.ceil(best - 1e-6), 0)


def cycle_cover_bound(grid: Grid, time_limit: float = CC_SECONDS, ends: tuple[int, int] | None = None) -> int:
    """The cycle-cover bound on turns (:func:`cycle_cover_programme`).

    Solved by HiGHS on small areas (with the integer programme, by CP-SAT
    for a fixed amount of deterministic work, on the smallest) and by PDLP
    (Applegate et al. 2021, "Practical large-scale linear programming using
    primal-dual hybrid gradient") on large ones, within ``time_limit``
    seconds; the bound is always :func:`lagrangian_bound` of the duals found,
    so it stays valid however early the solver stops.

    Examples
    --------
    >>> cycle_cover_bound(Grid.from_strings(["......"] * 4))
    6
    """
    return _cycle_bound(grid, float(time_limit), _ends(ends))
