"""An anytime improver: large neighbourhood search with exact window re-solves.

Given a coverage path, :func:`improve` repeatedly frees a *window* of it (the
cells inside a square of the grid) and re-solves that part exactly with
OR-Tools CP-SAT while everything outside stays as it is. The path crosses
the window in ``k`` segments; segment ``j`` enters at cell ``e_j`` and leaves
at ``x_j``. In the window model those crossings become fixed arcs
``x_j -> D_j -> e_{j+1}`` through one dummy node per outside stretch (the
last one closes ``x_k -> D_k -> e_1`` over the take-off and landing), and all
moves between window cells are free, in one ``AddCircuit``. Any single
circuit is again one coverage path: the outside stretches keep their order
inside but may be joined up in another order, which is what lets a window
swap a few U-turns for straight runs. The headings into every ``e_j`` and
out of every ``x_j`` are fixed, so the turns there are costed exactly and
nothing outside changes cost.

The window's objective is the surrogate of :class:`~aerocover.cost.CostModel`
(:meth:`~aerocover.cost.CostModel.move_weights`,
:meth:`~aerocover.cost.CostModel.turn_weights`), its turns in the form of
the exact model (:func:`aerocover.planners.cpsat.add_turns`; a cell where
the path enters or leaves the window has its fixed heading on that side);
a re-solved window replaces
the old one when it is no worse (sideways moves let the search drift off
plateaus; the model itself forbids worse). Windows are rectangles of random
aspect ratio, centred on turning cells two times in three; their size grows
while CP-SAT proves windows optimal quickly and shrinks when it does not.
Windows are drawn in rounds of two on disjoint cells and solved at once,
each in its own thread; the answers are applied in the order the windows
were drawn, the second re-linked into the path the first changed
(:func:`resplice`) and kept only if that is still one path (measured with
answers applied as they came, 25 s from the same start: 659 windows
instead of 333 on big-holes-5001, 376 turns instead of 395). The search
ends by its work: each window's CP-SAT deterministic time plus a fixed
cost of building it, so that a seed gives the same path on any machine,
busy or idle, with one thread or two.
Every reported cost comes from :func:`~aerocover.cost.evaluate`.

Shaw (1998), "Using constraint programming and local search methods to solve
vehicle routing problems", CP 1998, doi:10.1007/3-540-49481-2_30 (LNS);
Pisinger and Ropke (2010), Handbook of Metaheuristics,
doi:10.1007/978-1-4419-1665-5_13.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from ortools.sat.python import cp_model

from ..jit import njit
from ..errors import InputError
from ..problem import Problem
from . import register
from .base import Callback, History, Result, Stop, make_result
from .construct import ConstructParams, construct_paths, surrogate_cost
from .cpsat import FREE, NO_HEADING, SCALE, circuit_with_turns, heading_change, hint_path
from ..stopping import by_work, solving, threads



@dataclass(frozen=True)
class LnsParams:
    """Settings of :func:`plan_lns` and :func:`improve`.

    Parameters
    ----------
    work : float
        Work-seconds of :func:`plan_lns` where the :class:`~aerocover.planners.Stop`
        gives none: the windows' deterministic time plus
        :data:`WINDOW_WORK` each.
    window : int
        Initial side of the square window, in cells.
    min_window, max_window : int
        Range the adaptive side stays in. Many small windows beat fewer
        large ones (measured under ``turns``, 30 s from the same two starts
        on nl-arable-5m: 294 turns with sides up to 6, 7, 8 or 10 alike, 298
        and 296 up to 12; 7 s on big-blocks-997: 154 up to 6 to 8, 155 up
        to 10, 157 and 158 up to 12).
    window_time : float
        CP-SAT deterministic time (about seconds) a window should take,
        measured in deterministic time so that a seed gives the same windows
        on any machine: the side grows while CP-SAT proves
        windows optimal in less than half of it and shrinks when a window
        takes more than twice as long or is not proven. Small windows prove
        far faster per cell (measured: 16 cells in 0.03 s, 36 in 0.3 s).
    window_cap : float
        CP-SAT deterministic time limit per window (about seconds on these
        models; a wall-clock cap of three times as much guards it).
    num_workers : int
        CP-SAT workers per window. One worker is deterministic and, on
        windows this small, faster than a portfolio; several are
        interleaved in one thread so that a seed still gives the same search.
    turn_bias : float
        Share of windows centred on a turning cell (the rest: any cell).
    parallel : int
        Windows drawn in each round, on disjoint cells, solved at once each
        in its own thread (CP-SAT releases the interpreter while it
        searches; :func:`aerocover.stopping.set_threads` may run them one
        after the other, with the same answers) and applied in the order
        drawn, each kept only if it still makes one path with those applied
        before it (:func:`resplice`).
    whole_cells : int
        Areas up to this many cells are solved as one window (exactly).
    construct : ConstructParams or None
        Settings of the constructor that gives the first path.
    """

    work: float = 30.0
    window: int = 5
    min_window: int = 4
    max_window: int = 8
    window_time: float = 0.12
    window_cap: float = 1.0
    num_workers: int = 1
    turn_bias: float = 2.0 / 3.0
    parallel: int = 2
    whole_cells: int = 30
    construct: ConstructParams | None = None

    def __post_init__(self) -> None:
        if not self.work > 0:
            raise InputError(f"work must be positive, not {self.work!r}")
        if not 2 <= self.min_window <= self.window <= self.max_window:
            raise InputError("window sizes must satisfy 2 <= min_window <= window <= max_window")
        if not (self.window_time > 0 and self.window_cap > 0):
            raise InputError("window_time and window_cap must be positive")
        if self.num_workers < 1:
            raise InputError("num_workers must be at least 1")
        if self.parallel < 1:
            raise InputError("parallel must be at least 1")
        if not 0.0 <= self.turn_bias <= 1.0:
            raise InputError("turn_bias must lie in [0, 1]")


def _directions(nb: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Direction code of every move of a path of cell indices."""
    return np.argmax(nb[path[:-1]] == path[1:, None], axis=1).astype(np.int64)


@dataclass
class _Window:
    """One window's model and what is needed to splice its answer back."""

    model: cp_model.CpModel
    cells: np.ndarray  # global indices of the window cells
    arcs: dict[tuple[int, int], cp_model.IntVar]  # (local cell, direction) -> literal
    neighbours: np.ndarray  # (m, 8) local neighbour indices, -1 outside the window
    segments: list[tuple[int, int]]  # (first, last) path positions of each crossing
    entries: np.ndarray  # local index of e_j
    exits: np.ndarray  # local index of x_j


def window_model(problem: Problem, path: np.ndarray, moves: np.ndarray, inside: np.ndarray) -> _Window:
    """The CP-SAT model of the path's crossings of the cells flagged ``inside``.

    ``moves`` holds the direction codes of ``path``'s moves. See the module
    docstring for the formulation.
    """
    grid = problem.grid
    nb = grid.neighbours
    n = len(path)
    turn_w = np.rint(problem.cost.turn_weights() * SCALE).astype(np.int64)
    move_w = np.rint(problem.cost.move_weights() * SCALE).astype(np.int64)
    flag = inside[path]
    edges = np.diff(np.concatenate(([0], flag.astype(np.int8), [0])))
    firsts = np.flatnonzero(edges == 1)
    lasts = np.flatnonzero(edges == -1) - 1
    cells = path[flag]
    local = np.full(grid.n, -1, dtype=np.int64)
    local[cells] = np.arange(len(cells))
    m = len(cells)
    k = len(firsts)
    entries = local[path[firsts]]
    exits = local[path[lasts]]
    fixed_in = np.full(m, FREE, dtype=np.int64)  # else the heading of the move in, or none at the take-off
    fixed_out = np.full(m, FREE, dtype=np.int64)
    for j in range(k):
        fixed_in[entries[j]] = moves[firsts[j] - 1] if firsts[j] > 0 else NO_HEADING
        fixed_out[exits[j]] = moves[lasts[j]] if lasts[j] < n - 1 else NO_HEADING

    model = cp_model.CpModel()
    neighbours = np.where(nb[cells] >= 0, local[np.maximum(nb[cells], 0)], -1)
    links = [(exits[j], entries[(j + 1) % k]) for j in range(k)]
    arcs, terms, turns = circuit_with_turns(model, neighbours, fixed_in, fixed_out, links, turn_w, move_w)
    # the current crossings cost this much in the model's units: ask for no worse
    current = 0
    for i in range(n - 1):
        if flag[i] and flag[i + 1]:
            current += int(move_w[moves[i]])
    for i in np.flatnonzero(flag).tolist():
        if 0 < i < n - 1 and not (fixed_in[local[path[i]]] != FREE and fixed_out[local[path[i]]] != FREE):
            current += int(turn_w[heading_change(int(moves[i - 1]), int(moves[i]))])
    objective = sum(terms)
    model.Add(objective <= current)
    model.Minimize(objective)
    # hint the current path, with both arcs of every edge it uses on: measured
    # on the passage form, 30 s of windows from two starts on nl-arable-5m reach 296 turns
    # each, where hinting only the path's own arcs reaches 302 and 303
    inner = np.flatnonzero(flag[:-1] & flag[1:])
    on = set(zip(local[path[inner]].tolist(), moves[inner].tolist()))
    hint_path(model, neighbours, arcs, turns, on | {(int(neighbours[a, d]), (d + 4) % 8) for a, d in on})
    return _Window(model, cells, arcs, neighbours, list(zip(firsts.tolist(), lasts.tolist())), entries, exits)


def splice(path: np.ndarray, win: _Window, solver: cp_model.CpSolver) -> np.ndarray:
    """The whole path with the window's crossings replaced by the solver's answer."""
    m = len(win.cells)
    succ = np.full(m, -1, dtype=np.int64)
    for (a, d), x in win.arcs.items():
        if solver.BooleanValue(x):
            succ[a] = win.neighbours[a, d]
    segment_of_exit = {int(x): j for j, x in enumerate(win.exits)}
    segs = win.segments
    k = len(segs)
    pieces = [path[: segs[0][0]]]
    a = int(win.entries[0])
    for _ in range(k):
        run = [a]
        while run[-1] not in segment_of_exit:
            run.append(int(succ[run[-1]]))
        pieces.append(win.cells[np.asarray(run, dtype=np.int64)])
        j = segment_of_exit[run[-1]]
        if j == k - 1:
            pieces.append(path[segs[-1][1] + 1 :])
            break
        pieces.append(path[segs[j][1] + 1 : segs[j + 1][0]])
        a = int(win.entries[j + 1])
    return np.concatenate(pieces).astype(np.int64)


def _window_at(rng: np.random.Generator, grid, best: np.ndarray, moves: np.ndarray, side: int,
               bias: float) -> np.ndarray:
    """Flags of the cells of one random window of about ``side x side`` cells."""
    rc = grid.cell_rc
    turning = np.flatnonzero(moves[1:] != moves[:-1]) + 1
    if len(turning) and rng.random() < bias:
        centre = best[turning[rng.integers(len(turning))]]
    else:
        centre = rng.integers(grid.n)
    # a rectangle of about side x side cells, squat, square or tall
    aspect = float(np.exp(rng.uniform(-1.1, 1.1)))
    hh = max(2, int(round(side * math.sqrt(aspect))))
    ww = max(2, int(round(side * side / hh)))
    r0, c0 = rc[centre]
    r0 = int(r0) - hh // 2 + int(rng.integers(-1, 2))
    c0 = int(c0) - ww // 2 + int(rng.integers(-1, 2))
    return (rc[:, 0] >= r0) & (rc[:, 0] < r0 + hh) & (rc[:, 1] >= c0) & (rc[:, 1] < c0 + ww)


@njit
def _walk(succ, start, end):
    """The path that follows ``succ`` from ``start``; empty unless it covers every cell and ends at ``end``."""
    n = len(succ)
    out = np.empty(n, dtype=np.int64)
    c = start
    for i in range(n):
        if c < 0:
            return out[:0]
        out[i] = c
        c = succ[c]
    if c != -1 or out[n - 1] != end:
        return out[:0]
    return out


def resplice(path: np.ndarray, win: _Window, solver: cp_model.CpSolver) -> np.ndarray | None:
    """``path`` with the window's cells re-linked as the solver says, or ``None`` if that is not one path.

    The window was built on an earlier path that differs from ``path`` only
    outside the window (another window, disjoint from it, was applied since),
    so the crossings' headings, and with them the window's costs, still hold;
    only how the outside stretches join up may have changed, which the walk
    checks.
    """
    succ = np.full(len(path), -1, dtype=np.int64)
    succ[path[:-1]] = path[1:]
    for (a, d), x in win.arcs.items():
        if solver.BooleanValue(x):
            succ[win.cells[a]] = win.cells[win.neighbours[a, d]]
    out = _walk(succ, int(path[0]), int(path[-1]))
    return out if len(out) else None


#: Work-seconds a window costs beyond CP-SAT's deterministic time: building its model and splicing its answer
#: (measured: 0.02 to 0.04 s of wall clock a window on windows of 16 to 64 cells).
WINDOW_WORK = 0.03

#: CP-SAT workers (interleaved) on an area small enough to be one window.
WHOLE_WORKERS = 4


def improve(
    problem: Problem,
    path: np.ndarray,
    *,
    rng: np.random.Generator,
    work: float = math.inf,
    deadline: float = math.inf,
    params: LnsParams | None = None,
    target: float | None = None,
    max_windows: int | None = None,
    callback: Callback | None = None,
    enough: Callable[[float], bool] | None = None,
) -> tuple[np.ndarray, dict]:
    """Improve ``path`` by window re-solves until ``work`` work-seconds are spent.

    Stops early after ``max_windows`` windows, once the surrogate cost is
    at most ``target``, once ``enough`` (called with the best surrogate cost
    before each round) says so, or at ``deadline`` (``time.perf_counter``; a
    caller's time limit, the one thing here that depends on the machine:
    ``stats["time_limit_bound"]`` says whether it ended the search). Every
    window ends by CP-SAT's deterministic time, and the windows of a round
    are applied in the order drawn, so that a seed and ``work`` give the
    same path on any machine.

    Returns the best path and statistics (windows tried, improved, proven,
    work spent, final window side, surrogate cost history by window).
    """
    params = params or LnsParams()
    grid = problem.grid
    nb = grid.neighbours
    best = np.asarray(path, dtype=np.int64).copy()
    best_cost = surrogate_cost(problem, best)
    side = params.window
    stats = {"windows": 0, "improved": 0, "proven": 0, "whole": False, "work": 0.0, "time_limit_bound": False}
    trace_w = [0]
    trace_v = [best_cost]
    whole = grid.n <= params.whole_cells
    seed_stream = rng.spawn(1)[0]
    per_round = 1 if whole else params.parallel
    pool = ThreadPoolExecutor(threads(per_round)) if threads(per_round) > 1 else None

    def solve_window(base: np.ndarray, moves: np.ndarray, inside: np.ndarray, seed: int):
        win = window_model(problem, base, moves, inside)
        solver = cp_model.CpSolver()
        if whole:
            by_work(solver, max(work - stats["work"], 0.05), deadline, workers=WHOLE_WORKERS)
        else:
            by_work(solver, params.window_cap, deadline, workers=params.num_workers)
            # presolve costs more than it saves on windows this small (measured:
            # 36-cell windows proven in 0.17 s without it, 1.2 s with it)
            solver.parameters.cp_model_presolve = False
        solver.parameters.random_seed = seed
        with solving(solver):
            return base, win, solver, solver.Solve(win.model)

    def stopping() -> bool:
        if time.perf_counter() >= deadline:
            stats["time_limit_bound"] = True
            return True
        return (stats["work"] >= work
                or (target is not None and best_cost <= target + 1e-9)
                or (enough is not None and enough(best_cost))
                or (max_windows is not None and stats["windows"] >= max_windows)
                or stats["whole"])

    moves = _directions(nb, best)  # of the best path, kept with it
    try:
        while not stopping():
            drawn: list[np.ndarray] = []
            tries = 0
            while len(drawn) < per_round and tries < 4 * per_round:
                if max_windows is not None and stats["windows"] + len(drawn) >= max_windows:
                    break
                tries += 1
                if whole:
                    inside = np.ones(grid.n, dtype=bool)
                else:
                    inside = _window_at(rng, grid, best, moves, side, params.turn_bias)
                    if inside.sum() < 4:
                        continue
                    # the windows of a round are disjoint, so each answer can be applied after the others
                    if any((inside & other).any() for other in drawn):
                        break
                drawn.append(inside)
            if not drawn:
                stats["work"] += WINDOW_WORK  # a round that drew nothing still counts, so the search ends
                continue
            seeds = [int(seed_stream.integers(0, 2**31 - 1)) for _ in drawn]
            if pool is None:
                answers = [solve_window(best, moves, inside, seed) for inside, seed in zip(drawn, seeds)]
            else:
                answers = list(pool.map(lambda a: solve_window(best, moves, *a), zip(drawn, seeds)))
            for base, win, solver, code in answers:  # in the order drawn
                took = solver.deterministic_time  # not the wall clock, so that a seed gives the same windows anywhere
                stats["windows"] += 1
                stats["work"] += took + WINDOW_WORK
                if code == cp_model.OPTIMAL:
                    stats["proven"] += 1
                if not whole:
                    if code == cp_model.OPTIMAL and took < 0.5 * params.window_time:
                        side = min(side + 1, params.max_window)
                    elif code != cp_model.OPTIMAL or took > 2 * params.window_time:
                        side = max(side - 1, params.min_window)
                if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                    continue
                candidate = splice(best, win, solver) if best is base else resplice(best, win, solver)
                if candidate is None:
                    continue
                cost = surrogate_cost(problem, candidate)
                if cost <= best_cost + 1e-9:
                    if cost < best_cost - 1e-9:
                        stats["improved"] += 1
                        trace_w.append(stats["windows"])
                        trace_v.append(cost)
                        if callback is not None:
                            callback(stats["windows"], cost)
                    best, best_cost = candidate, cost
                    moves = _directions(nb, best)
                if whole and code == cp_model.OPTIMAL:
                    stats["whole"] = True
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    stats["side"] = side
    stats["trace"] = (np.asarray(trace_w), np.asarray(trace_v))
    return best, stats


@register("lns")
def plan_lns(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: LnsParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """The constructor's best path, then :func:`improve` until its work is spent.

    ``stop.work`` (else ``params.work``) is the work budget, ``stop.max_iterations``
    bounds the number of windows; ``stop.target`` and ``stop.time_limit``
    end it early.

    Status ``optimal`` only where one window held the whole area and CP-SAT
    proved it for an exact objective (``turns`` or ``weighted``).

    Examples
    --------
    >>> from aerocover.grid import Grid
    >>> from aerocover.problem import make_problem
    >>> p = make_problem(Grid.from_strings(["....."] * 4), (0, 0), (3, 0))
    >>> plan_lns(p, rng=np.random.default_rng(0), stop=Stop(time_limit=2)).turns
    6
    """
    params = params or LnsParams()
    stop = stop or Stop()
    deadline = stop.deadline()
    work = stop.work if stop.work is not None else params.work
    streams = rng.spawn(2)
    # the constructor may spend a tenth of the work on more sweep variants
    # under a time limit the restarts get their share of it too (a sweep of a large area can take seconds)
    restarts_end = deadline if stop.time_limit is None else time.perf_counter() + 0.1 * stop.time_limit
    paths = construct_paths(problem, streams[0], params.construct, deadline=restarts_end, work=0.1 * work)
    target = None
    if stop.target is not None:
        target = stop.target  # the surrogate equals the objective for turns (and weighted up to K2)
        if problem.cost.objective == "weighted":
            target -= problem.cost.k2
        elif problem.cost.objective == "time":
            target = None
    path, stats = improve(problem, paths[0], rng=streams[1], work=0.9 * work, deadline=deadline, params=params,
                          target=target, max_windows=stop.max_iterations, callback=callback)
    exact = problem.cost.objective in ("turns", "weighted")
    status = "optimal" if stats["whole"] and exact else "feasible"
    t, v = stats.pop("trace")
    stats["constructed_cost"] = surrogate_cost(problem, paths[0])
    return make_result(
        problem, path, planner="lns", status=status, params=params,
        history=History(best=v, mean=v),
        message=f"sweep construction + LNS: {stats['windows']} windows, {stats['improved']} improving",
        extra={**stats, "trace_windows": t.tolist()},
    )
