"""A constructor that finds a coverage path fast on areas of any size.

The search is a depth-first walk from the take-off cell that prefers the
moves of a back-and-forth sweep along a chosen axis: straight on while it
can, one step across when blocked, then straight on the other way. Three
rules keep it out of dead ends, so that on the fields tried it runs without
backtracking more than a few cells:

* *dead ends* (Warnsdorff 1823's rule in its pruning form): after a move,
  every unvisited cell needs two unvisited-or-current neighbours (the landing
  cell one), else the move is undone;
* *connectivity*: the cells still to visit must stay one connected region
  with the landing cell in it. Removing the current cell can only split that
  region where its unvisited ring neighbours fall into two or more groups, so
  the breadth-first check runs only then;
* the landing cell is entered last and only last.

Backtracking is bounded (``max_steps``); each attempt sweeps along another
axis (rows, columns and, on 8-connected grids, the two diagonals) and both
ways, with ties broken by an independent child random stream, and the path of
lowest surrogate cost (:meth:`CostModel.move_weights`,
:meth:`CostModel.turn_weights`) is kept. The walk is a numba kernel over the
grid's neighbour table; a 19,000-cell field takes well under a second.

Warnsdorff, H. C. (1823), *Des Rösselsprunges einfachste und allgemeinste
Lösung*; depth-first Hamiltonian-path search with such prunings goes back to
Rubin (1974), "A search procedure for Hamilton paths and circuits", J. ACM
21(4). Back-and-forth sweeps: Choset (2001), "Coverage for robotics - a
survey of recent results", Ann. Math. Artif. Intell. 31.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..jit import njit
from ..errors import InputError, NoPathError
from ..grid import DIRECTIONS
from ..problem import Problem, diagnose
from . import register
from .base import Result, Stop, make_result
from ..stopping import by_work, solving

#: Sweep axes as a direction code: rows (E-W), columns (N-S), the diagonals.
AXES_8 = (0, 2, 1, 3)
AXES_4 = (0, 2)


@dataclass(frozen=True)
class ConstructParams:
    """Settings of :func:`plan_construct`.

    Parameters
    ----------
    axes : tuple of int or None
        Sweep axes to try, as direction codes (0 rows, 2 columns, 1 and 3 the
        diagonals); ``None`` means all the grid's connectivity allows.
    attempts : int
        Random tie-break restarts per axis and sweep sense after the first.
        Tie-breaks change the whole sweep: on nl-arable-5m, 20 restarts of
        the column sweep range from 325 to over 900 turns (median 652), so
        every sweep that gets through keeps restarting until ``attempts``
        or the work budget is spent, and the best path is kept. (An attempt
        that succeeds needs about ``n`` steps; one that does not rarely
        recovers by backtracking, so restarts beat a larger step budget.)
    restarts : int or None
        Paths each sweep collects after its first before it stops (``None``:
        no limit but ``attempts``); 0 keeps only the first path of each.
    give_up : int
        Once some path is found, a sweep that has failed this many attempts
        without one success is not tried again.
    max_steps : int or None
        Moves plus undos one attempt may take; ``None`` means ``2 n + 2000``.
    cp_sat_cells : int
        On areas up to this many cells, CP-SAT decides when every sweep fails.
    work : float
        Work-seconds after which no new attempt starts once a path is found:
        the sweeps' moves, undos and the cells their connectivity checks
        visit, counted in units of :data:`SWEEP_WORK_PER_SECOND` (so that
        the same paths come on any machine; a
        :class:`~aerocover.planners.Stop`'s time limit may end them sooner).
    """

    axes: tuple[int, ...] | None = None
    attempts: int = 40
    restarts: int | None = None
    give_up: int = 3
    max_steps: int | None = None
    cp_sat_cells: int = 400
    work: float = 5.0

    def __post_init__(self) -> None:
        if self.axes is not None and not all(a in (0, 1, 2, 3) for a in self.axes):
            raise InputError(f"sweep axes must be direction codes 0 to 3, not {self.axes!r}")
        if self.attempts < 0:
            raise InputError(f"attempts must be >= 0, not {self.attempts!r}")
        if self.restarts is not None and self.restarts < 0:
            raise InputError(f"restarts must be >= 0, not {self.restarts!r}")
        if self.give_up < 1:
            raise InputError(f"give_up must be >= 1, not {self.give_up!r}")
        if not self.work > 0:
            raise InputError(f"work must be positive, not {self.work!r}")
        if self.max_steps is not None and self.max_steps < 1:
            raise InputError(f"max_steps must be positive, not {self.max_steps!r}")


def _ring_tables(grid) -> np.ndarray:
    """``ring[c, d]``: the cell in direction ``d`` of ``c`` regardless of connectivity (or -1)."""
    h, w = grid.shape
    rc = grid.cell_rc
    ring = np.full((grid.n, 8), -1, dtype=np.int64)
    for d, (dr, dc) in enumerate(DIRECTIONS):
        r = rc[:, 0] + dr
        c = rc[:, 1] + dc
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        ring[inside, d] = grid.index[r[inside], c[inside]]
    return ring


@njit
def _splits(u, ring, visited, conn8, head):
    """Whether removing ``u`` may split the region around it (a local test).

    The region is the unvisited cells plus ``head`` (``-1`` for none). Counts
    the groups of region cells among the 8 around ``u`` that hold a neighbour
    of ``u``; consecutive ring cells touch, and on 8-connected grids so do two
    orthogonal ones a diagonal apart. One group means ``u`` is no cut vertex.
    """
    free = np.zeros(8, dtype=np.bool_)
    for d in range(8):
        v = ring[u, d]
        free[d] = v >= 0 and (not visited[v] or v == head)
    label = np.full(8, -1, dtype=np.int64)
    groups = 0
    for d0 in range(8):
        if not free[d0] or label[d0] >= 0:
            continue
        stack = [d0]
        label[d0] = groups
        touches = False
        while len(stack) > 0:
            d = stack.pop()
            if conn8 or d % 2 == 0:
                touches = True
            for step in (1, 7, 2, 6):
                if step in (2, 6) and not (conn8 and d % 2 == 0):
                    continue
                e = (d + step) % 8
                if free[e] and label[e] < 0:
                    label[e] = groups
                    stack.append(e)
        if touches:
            groups += 1
        else:
            # a group of diagonal cells only (4-connected): not joined through u
            for d in range(8):
                if label[d] == groups:
                    label[d] = 99
    return groups >= 2


@njit
def _reach(nb, visited, src, excl, head, queue, mark, stamp):
    """Cells reached from ``src`` in the region (unvisited plus ``head``) without ``excl``."""
    head_i = 0
    tail = 1
    queue[0] = src
    mark[src] = stamp
    while head_i < tail:
        v = queue[head_i]
        head_i += 1
        for d in range(8):
            w = nb[v, d]
            if w >= 0 and w != excl and (not visited[w] or w == head) and mark[w] != stamp:
                mark[w] = stamp
                queue[tail] = w
                tail += 1
    return tail


@njit
def _neck_ok(nb, visited, w, u, end, size, queue, mark, stamp):
    """May the path from head ``u`` to ``end`` still pass a would-be cut cell ``w``?

    In the region ``R`` (unvisited cells plus ``u``, ``size`` cells), a path
    from ``u`` through all of ``R`` to ``end`` can pass a cut cell ``w`` only
    if ``R - w`` falls into exactly two parts, one holding ``u`` and the other
    ``end``; ``end`` itself must be no cut cell.
    """
    if w == end:
        return _reach(nb, visited, u, w, u, queue, mark, stamp) == size - 1
    got = _reach(nb, visited, end, w, u, queue, mark, stamp)
    if got == size - 1:
        return True
    if mark[u] == stamp:
        return False
    return got + _reach(nb, visited, u, w, u, queue, mark, stamp + 1) == size - 1


@njit
def _sweep_dfs(nb, ring, conn8, start, end, axis, first_sign, noise, max_steps):
    """Depth-first sweep with pruning; returns ``(path, work)``, path empty on failure.

    ``work`` counts the cells set up, the moves and undos, and the cells the
    connectivity checks visited: a measure of the time taken that does not
    depend on the machine.

    ``axis`` is the sweep's direction code (its reverse is the other sweep
    direction); ``first_sign`` +1 prefers ``axis`` on the first move along
    the axis, -1 its reverse; ``noise`` (one value per cell, below 1 keeps
    the rule classes apart) breaks ties; ``max_steps`` bounds moves plus undos.
    """
    n = nb.shape[0]
    visited = np.zeros(n, dtype=np.bool_)
    fdeg = np.zeros(n, dtype=np.int64)
    for v in range(n):
        for d in range(8):
            if nb[v, d] >= 0:
                fdeg[v] += 1
    path = np.empty(n, dtype=np.int64)
    cands = np.empty((n, 8), dtype=np.int64)
    ncand = np.zeros(n, dtype=np.int64)
    nexti = np.zeros(n, dtype=np.int64)
    lastaxis = np.zeros(n, dtype=np.int64)  # last axis direction used up to depth k
    queue = np.empty(n, dtype=np.int64)
    mark = np.zeros(n, dtype=np.int64)
    keys = np.empty(8, dtype=np.float64)
    stamp = 0
    opp_axis = (axis + 4) % 8
    work = n

    path[0] = start
    visited[start] = True
    for d in range(8):
        w = nb[start, d]
        if w >= 0:
            fdeg[w] -= 1
    lastaxis[0] = opp_axis if first_sign > 0 else axis  # the first axis move reverses it
    ncand[0] = -1
    k = 0
    steps = 0
    if n == 1:
        return path, work
    while True:
        if steps > max_steps:
            return np.empty(0, dtype=np.int64), work + steps
        c = path[k]
        if ncand[k] < 0:
            # fresh node: rank the candidate moves
            ld = -1
            if k > 0:
                for d in range(8):
                    if nb[path[k - 1], d] == c:
                        ld = d
            m = 0
            for d in range(8):
                u = nb[c, d]
                if u < 0 or visited[u]:
                    continue
                if u == end and k != n - 2:
                    continue
                on_axis = d == axis or d == opp_axis
                if on_axis and d == ld:
                    score = 0.0
                elif on_axis and d != lastaxis[k]:
                    score = 1.0
                elif on_axis:
                    score = 2.0
                else:
                    score = 4.0 + fdeg[u]
                keys[m] = score + 0.5 * noise[u]
                cands[k, m] = u
                m += 1
            # insertion sort of the few candidates by key
            for i in range(1, m):
                kk = keys[i]
                cc = cands[k, i]
                j = i - 1
                while j >= 0 and keys[j] > kk:
                    keys[j + 1] = keys[j]
                    cands[k, j + 1] = cands[k, j]
                    j -= 1
                keys[j + 1] = kk
                cands[k, j + 1] = cc
            ncand[k] = m
            nexti[k] = 0
        advanced = False
        while nexti[k] < ncand[k]:
            u = cands[k, nexti[k]]
            nexti[k] += 1
            steps += 1
            # tentatively visit u
            visited[u] = True
            for d in range(8):
                w = nb[u, d]
                if w >= 0:
                    fdeg[w] -= 1
            remaining = n - (k + 2)
            ok = True
            if remaining > 0:
                if fdeg[u] == 0:
                    ok = False
                # dead ends around the old and the new head
                for src in (c, u):
                    if not ok:
                        break
                    for d in range(8):
                        w = nb[src, d]
                        if w < 0 or visited[w]:
                            continue
                        avail = fdeg[w]
                        for e in range(8):
                            if nb[w, e] == u:
                                avail += 1
                                break
                        if w == end:
                            if avail < 1 or (fdeg[end] == 0 and remaining > 1):
                                ok = False
                                break
                        elif avail < 2:
                            ok = False
                            break
                if ok and _splits(u, ring, visited, conn8, -1):
                    stamp += 1
                    ok = _reach(nb, visited, end, -1, -1, queue, mark, stamp) == remaining
                    work += remaining
                # cells beside u that just became necks of the region
                for d in range(8):
                    if not ok:
                        break
                    w = nb[u, d]
                    if w < 0 or visited[w] or not _splits(w, ring, visited, conn8, u):
                        continue
                    stamp += 2
                    ok = _neck_ok(nb, visited, w, u, end, remaining + 1, queue, mark, stamp)
                    work += remaining
            if ok:
                k += 1
                path[k] = u
                ncand[k] = -1
                # remember the last axis direction for the snake's reversal
                du = -1
                for d in range(8):
                    if nb[c, d] == u:
                        du = d
                lastaxis[k] = du if (du == axis or du == opp_axis) else lastaxis[k - 1]
                if k == n - 1:
                    return path, work + steps
                advanced = True
                break
            visited[u] = False
            for d in range(8):
                w = nb[u, d]
                if w >= 0:
                    fdeg[w] += 1
        if advanced:
            continue
        # no candidate left: undo the head
        if k == 0:
            return np.empty(0, dtype=np.int64), work + steps
        steps += 1
        visited[c] = False
        for d in range(8):
            w = nb[c, d]
            if w >= 0:
                fdeg[w] += 1
        k -= 1


#: Units of :func:`_sweep_dfs`'s work in one work-second (measured: 1.2e6 to 2.9e6 a second on one core of
#: the benchmark machine, on big-blocks-997, big-star-2498 and nl-arable-5m).
SWEEP_WORK_PER_SECOND = 2.0e6


def surrogate_cost(problem: Problem, path: np.ndarray) -> float:
    """The planners' linear surrogate of the objective for a path of cell indices.

    Sum of :meth:`CostModel.move_weights` over the moves and
    :meth:`CostModel.turn_weights` over the heading changes; exact for the
    ``turns`` and ``weighted`` objectives up to the constant K2.
    """
    nb = problem.grid.neighbours
    p = np.asarray(path, dtype=np.int64)
    if len(p) < 2:
        return 0.0
    codes = np.argmax(nb[p[:-1]] == p[1:, None], axis=1)
    delta = np.abs(np.diff(codes)) % 8
    steps = np.minimum(delta, 8 - delta)
    mw = problem.cost.move_weights()
    tw = problem.cost.turn_weights()
    return float(mw[codes].sum() + tw[steps].sum())


#: CP-SAT's deterministic time for any path where every sweep failed.
CP_SAT_PATH_WORK = 30.0


def _cp_sat_path(problem: Problem, deadline: float) -> np.ndarray | None:
    """Any coverage path by CP-SAT (small areas where the sweeps all failed)."""
    from ortools.sat.python import cp_model

    from .cpsat import INFEASIBLE_REASON, build_model, read_path

    cm = build_model(problem)
    cm.model.ClearObjective()
    solver = cp_model.CpSolver()
    by_work(solver, CP_SAT_PATH_WORK, deadline, workers=8)
    with solving(solver):
        code = solver.Solve(cm.model)
    if code == cp_model.INFEASIBLE:
        raise NoPathError(INFEASIBLE_REASON, proven=True)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None
    return read_path(problem, cm, solver)


def construct_paths(problem: Problem, rng: np.random.Generator, params: ConstructParams | None = None,
                    deadline: float = float("inf"), work: float | None = None) -> list[np.ndarray]:
    """The distinct coverage paths the sweep attempts found, best surrogate cost first.

    Each axis and sweep sense is tried first with ties broken by direction
    code, then with random tie-breaks (one child stream each), round after
    round, until ``params.attempts`` rounds are spent or, once a path is
    found, ``work`` work-seconds (``params.work`` if ``None``) of sweeping
    are done, or ``deadline`` (``time.perf_counter``; a caller's time
    limit, the only thing here that depends on the machine) has passed.
    Raises :class:`NoPathError` with the reason where :func:`diagnose` finds
    one; on areas of up to ``params.cp_sat_cells`` cells where every attempt
    failed, CP-SAT decides.
    """
    params = params or ConstructParams()
    reason = diagnose(problem)
    if reason is not None:
        raise NoPathError(reason, proven=True)
    grid = problem.grid
    n = grid.n
    if n == 1:
        return [np.array([problem.start], dtype=np.int64)]
    conn8 = grid.connectivity == 8
    axes = params.axes or (AXES_8 if conn8 else AXES_4)
    if not conn8:
        axes = tuple(a for a in axes if a % 2 == 0) or AXES_4
    ring = _ring_tables(grid)
    nb = np.ascontiguousarray(grid.neighbours)
    max_steps = params.max_steps or 2 * n + 2000
    # each axis from the take-off cell, and from the landing cell with the path reversed
    variants = [(a, rev) for a in axes for rev in (False, True)]
    streams = rng.spawn(len(variants))
    budget = (params.work if work is None else work) * SWEEP_WORK_PER_SECOND
    spent = 0

    def enough() -> bool:
        return bool(found) and (spent >= budget or time.perf_counter() > deadline)

    found: dict[bytes, tuple[float, int, np.ndarray]] = {}
    wins = np.zeros(len(variants), dtype=np.int64)
    tries = np.zeros(len(variants), dtype=np.int64)
    for round_ in range(1 + params.attempts):
        for i, (axis, rev) in enumerate(variants):
            if enough():
                break
            if found and wins[i] == 0 and tries[i] >= params.give_up:
                continue  # this sweep does not get through here; the others do
            if params.restarts is not None and wins[i] > params.restarts:
                continue
            noise = streams[i].random(n) if round_ > 0 else np.zeros(n)
            a, b = (problem.end, problem.start) if rev else (problem.start, problem.end)
            path, took = _sweep_dfs(nb, ring, conn8, a, b, axis, 1, noise, max_steps)
            spent += took
            tries[i] += 1
            if len(path) == n:
                if rev:
                    path = np.ascontiguousarray(path[::-1])
                wins[i] += 1
                key = path.tobytes()
                if key not in found:
                    found[key] = (surrogate_cost(problem, path), i, path)
        if enough():
            break
    paths = sorted(found.values(), key=lambda t: (t[0], t[1]))
    if not paths and n <= params.cp_sat_cells:
        path = _cp_sat_path(problem, deadline)
        if path is not None:
            return [path]
    if not paths:
        raise NoPathError(
            "the sweep search found no coverage path within its step budget (none may exist)", proven=False
        )
    return [p for _, _, p in paths]


@register("construct")
def plan_construct(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: ConstructParams | None = None,
    stop: Stop | None = None,
    callback=None,
) -> Result:
    """A coverage path from the pruned sweep search (see the module docstring).

    Examples
    --------
    >>> from aerocover.grid import Grid
    >>> from aerocover.problem import make_problem
    >>> p = make_problem(Grid.from_strings(["....", "....", "...."]), (0, 0), (2, 0))
    >>> plan_construct(p, rng=np.random.default_rng(0)).turns
    4
    """
    params = params or ConstructParams()
    stop = stop or Stop()
    paths = construct_paths(problem, rng, params, deadline=stop.deadline(), work=stop.work)
    if callback is not None:
        callback(0, problem.objective(paths[0]))
    return make_result(
        problem, paths[0], planner="construct", status="feasible", params=params,
        message=f"best of {len(paths)} sweep paths",
    )
