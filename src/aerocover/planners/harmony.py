"""Harmony Search for coverage paths, as in Valente et al. (2013).

Valente, J., Del Cerro, J., Barrientos, A., Sanz, D. (2013). Aerial coverage
optimization in precision agriculture management: a musical harmony inspired
approach. Computers and Electronics in Agriculture 99, 153-159,
doi:10.1016/j.compag.2013.09.008. Harmony Search itself: Geem, Kim and
Loganathan (2001), Simulation 76(2), 60-68, doi:10.1177/003754970107600201.

A harmony is a permutation of the cells, the order in which they are
photographed, with the take-off cell first and the landing cell last. The
harmony memory (HM) holds HMS of them as an ``(HMS, n)`` integer array with
their costs.

1. **Initialisation** (section 3.3.1, Algorithm 1, Random Breadth Coverage):
   from the take-off cell, repeatedly step to a random unvisited neighbour
   until there is none. A vector that has not reached every cell is
   discarded and a new one drawn, until the memory is full.
2. **Improvisation** (section 3.3.2, Eq. 5): the new harmony is built cell by
   cell from the take-off cell. With probability HMCR the next cell is drawn
   from the *i*-th column of the memory among the unvisited neighbours of the
   current cell; if that column holds none of them, from the unvisited
   neighbours found anywhere in the memory (every cell is in the memory, so
   these are all unvisited neighbours). With probability 1 - HMCR it is a
   random unvisited neighbour. A cell drawn from memory is then pitch
   adjusted with probability PAR (Eq. 6): it is shifted by one, up or down at
   random, in the current cell's list of unvisited neighbours ordered by
   direction, that is, to the neighbouring candidate.
3. **Update** (section 3.3.3): the new harmony replaces the worst one in the
   memory if it costs less.
4. **Stop** (section 3.3.4): after ``max_iterations`` improvisations (the
   paper: 100), at a target cost, or at the time limit.

Continuity and the permutation hold by construction: only unvisited
neighbours are ever chosen, so no move jumps and no cell is visited twice.
Two situations remain that the paper leaves open:

- *Arriving at the landing cell early.* A path must end on the landing cell,
  so a vector that steps on it before the last cell can never be completed.
  The landing cell is therefore not a candidate until it is the only cell
  left; this removes only vectors that would be discarded anyway.
- *A dead end* (no unvisited neighbour while cells remain). The vector cannot
  become a coverage path without a jump or a revisit, both forbidden, and
  repairing it would make it something other than an improvisation of the
  memory. It is discarded, as the paper does with incomplete RBC vectors,
  and the improvisation is drawn again, up to ``improvise_attempts`` times
  per iteration; an iteration whose attempts all fail leaves the memory
  unchanged.

Costs are the problem's objective from :func:`aerocover.cost.evaluate`; the
paper minimises the number of turns.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NoPathError
from ..problem import Problem
from . import register
from .base import Callback, History, Result, Stop, make_result


@dataclass(frozen=True)
class HarmonyParams:
    """Harmony Search settings; the defaults are the paper's.

    Parameters
    ----------
    hms : int
        Harmony memory size (paper: 10).
    hmcr : float
        Harmony memory considering rate (paper: 0.9).
    par : float
        Pitch adjusting rate (paper: 0.3).
    max_iterations : int
        Improvisations (paper: 100).
    init : {"rbc", "auto", "construct"}
        How the memory is filled. ``"rbc"`` (the paper's, the default):
        Random Breadth Coverage only. ``"auto"``: Random Breadth Coverage,
        and where it cannot fill the memory within ``rbc_attempts``, the rest
        from the sweep constructor (:mod:`aerocover.planners.construct`),
        which finds paths where random walks almost never do (areas of more
        than about 40 cells). ``"construct"``: the constructor's distinct
        paths first, topped up by Random Breadth Coverage. When neither
        yields HMS distinct vectors, the constructed ones are repeated.
    rbc_attempts : int
        Random Breadth Coverage draws allowed to fill the memory.
    improvise_attempts : int
        Draws of one improvisation before the iteration is given up.
    """

    hms: int = 10
    hmcr: float = 0.9
    par: float = 0.3
    max_iterations: int = 100
    init: str = "rbc"
    rbc_attempts: int = 200_000
    improvise_attempts: int = 2_000

    def __post_init__(self) -> None:
        if self.hms < 1:
            raise InputError("HMS must be at least 1")
        for name in ("hmcr", "par"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"{name.upper()} must lie in [0, 1], not {v!r}")
        if self.init not in ("rbc", "auto", "construct"):
            raise InputError(f"init must be rbc, auto or construct, not {self.init!r}")
        if self.max_iterations < 0 or self.rbc_attempts < 1 or self.improvise_attempts < 1:
            raise InputError("iteration and attempt limits must be positive")


class _Walker:
    """Adjacency of the problem in the form the random walks need.

    Besides the candidate lists it tracks, for every cell, how many of its
    neighbours are still unvisited. A cell other than the landing cell that
    can no longer be entered and left again dooms the walk to a dead end, so
    the walk is abandoned at once. The random numbers of a walk are drawn
    before it starts, so abandoning it early changes no result, only the time.
    """

    def __init__(self, problem: Problem):
        nb = problem.grid.neighbours
        self.n = problem.n
        self.start = problem.start
        self.end = problem.end
        # neighbours ordered by direction code: the "neighbour set" of Eq. 6
        self.adj = [[int(v) for v in row if v >= 0] for row in nb]
        self.degree = [len(a) for a in self.adj]

    def begin(self) -> tuple[list[bool], list[int]]:
        visited = [False] * self.n
        free = self.degree.copy()
        self.visit(self.start, visited, free)
        return visited, free

    def visit(self, c: int, visited: list[bool], free: list[int]) -> None:
        visited[c] = True
        for v in self.adj[c]:
            free[v] -= 1

    def doomed(self, cur: int, prev: int, visited: list[bool], free: list[int]) -> bool:
        """Whether an unvisited cell next to the last move can no longer be passed through."""
        adj = self.adj
        for w in adj[cur] + adj[prev]:
            if not visited[w] and free[w] + (cur in adj[w]) < (1 if w == self.end else 2):
                return True
        return False

    def candidates(self, cur: int, visited: list[bool], depth: int) -> list[int]:
        """Unvisited neighbours of ``cur``; the landing cell only as the last cell."""
        end = self.end if depth != self.n - 1 else -1
        return [v for v in self.adj[cur] if not visited[v] and v != end]


def random_breadth_coverage(walker: _Walker, rng: np.random.Generator) -> np.ndarray | None:
    """One draw of Algorithm 1: a random self-avoiding walk; ``None`` if incomplete."""
    n = walker.n
    visited, free = walker.begin()
    path = [walker.start]
    draws = rng.random(n).tolist()
    for depth in range(1, n):
        cand = walker.candidates(path[-1], visited, depth)
        if not cand:
            return None
        v = cand[int(draws[depth] * len(cand))]
        walker.visit(v, visited, free)
        if depth < n - 1 and walker.doomed(v, path[-1], visited, free):
            return None
        path.append(v)
    return np.asarray(path, dtype=np.int64)


def improvise(
    walker: _Walker, columns: list[set[int]], params: HarmonyParams, rng: np.random.Generator
) -> np.ndarray | None:
    """One improvisation (Eq. 5 and 6) from the memory's columns; ``None`` at a dead end."""
    n = walker.n
    visited, free = walker.begin()
    path = [walker.start]
    u = rng.random((n, 4)).tolist()
    hmcr, par = params.hmcr, params.par
    for i in range(1, n):
        cand = walker.candidates(path[-1], visited, i)
        if not cand:
            return None
        r_mem, r_pick, r_par, r_sign = u[i]
        if r_mem < hmcr:
            column = columns[i]
            pool = [v for v in cand if v in column] or cand  # else: any unvisited neighbour in the memory
            v = pool[int(r_pick * len(pool))]
            if r_par < par and len(cand) > 1:
                k = cand.index(v) + (1 if r_sign < 0.5 else -1)
                v = cand[k % len(cand)]
        else:
            v = cand[int(r_pick * len(cand))]
        walker.visit(v, visited, free)
        if i < n - 1 and walker.doomed(v, path[-1], visited, free):
            return None
        path.append(v)
    return np.asarray(path, dtype=np.int64)


def _initial_memory(
    problem: Problem, walker: _Walker, params: HarmonyParams, rng: np.random.Generator, deadline: float
) -> tuple[np.ndarray, int, int]:
    """The initial harmony memory: ``(memory, random walks drawn, constructed vectors used)``."""
    vectors: list[np.ndarray] = []
    constructed: list[np.ndarray] = []
    # child streams keep the random walks' draws the same whatever the constructor does
    walk_rng, build_rng = rng.spawn(2) if params.init != "rbc" else (rng, None)

    def construct(k: int) -> list[np.ndarray]:
        from .construct import ConstructParams, construct_paths

        # the first path of each sweep is enough to fill the memory
        return construct_paths(problem, build_rng, ConstructParams(attempts=12, restarts=0), deadline=deadline)[:k]

    if params.init == "construct":
        constructed = construct(params.hms)
        vectors.extend(constructed)
    attempts = 0
    while len(vectors) < params.hms:
        if attempts >= params.rbc_attempts or (attempts % 256 == 0 and time.perf_counter() > deadline):
            break
        attempts += 1
        vec = random_breadth_coverage(walker, walk_rng)
        if vec is not None:
            vectors.append(vec)
    if len(vectors) < params.hms and params.init == "auto":
        constructed = construct(params.hms - len(vectors))
        vectors.extend(constructed)
    if len(vectors) < params.hms:
        if not constructed:
            raise NoPathError(
                f"random breadth coverage completed {len(vectors)} of {params.hms} harmonies in {attempts} "
                "random walks; the area is too large or constrained for random initialisation "
                "(HarmonyParams(init='auto') takes the rest from the constructor)",
                proven=False,
            )
        k = 0
        while len(vectors) < params.hms:  # repeat constructed vectors to fill the memory
            vectors.append(constructed[k % len(constructed)])
            k += 1
    return np.array(vectors, dtype=np.int64), attempts, len(constructed)


@register("harmony")
def plan_harmony(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: HarmonyParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """Harmony Search initialised by Random Breadth Coverage (the paper's planner).

    ``stop.max_iterations`` overrides ``params.max_iterations``. The result
    has a :class:`~aerocover.planners.History` of the best and mean memory
    cost after the initialisation (entry 0) and after every improvisation.
    Raises :class:`~aerocover.errors.NoPathError` when Random Breadth
    Coverage cannot fill the memory within its attempts or the time limit.

    Examples
    --------
    >>> from aerocover.problem import read_instance                      # doctest: +SKIP
    >>> r = plan_harmony(read_instance("vineyard-area3.json").problem(), rng=np.random.default_rng(1))
    >>> r.cost.turns, len(r.history.best)                                # doctest: +SKIP
    (12, 101)
    """
    params = params or HarmonyParams()
    stop = stop or Stop()
    deadline = stop.deadline()
    iterations = params.max_iterations if stop.max_iterations is None else stop.max_iterations
    walker = _Walker(problem)
    if problem.n == 1:
        return make_result(problem, [problem.start], planner="harmony", params=params)

    memory, attempts, constructed = _initial_memory(problem, walker, params, rng, deadline)
    cost = np.array([problem.objective(h) for h in memory])
    best_hist = [cost.min()]
    mean_hist = [cost.mean()]
    columns = [set(memory[:, i].tolist()) for i in range(problem.n)]
    failed = 0
    done = 0
    for it in range(1, iterations + 1):
        if stop.reached(cost.min()) or time.perf_counter() > deadline:
            break
        new = None
        for _ in range(params.improvise_attempts):
            new = improvise(walker, columns, params, rng)
            if new is not None:
                break
        if new is None:
            failed += 1
        else:
            value = problem.objective(new)
            worst = int(np.argmax(cost))
            if value < cost[worst]:
                memory[worst] = new
                cost[worst] = value
                columns = [set(memory[:, i].tolist()) for i in range(problem.n)]
        best_hist.append(cost.min())
        mean_hist.append(cost.mean())
        done = it
        if callback is not None:
            callback(it, float(cost.min()))
    best = int(np.argmin(cost))
    return make_result(
        problem,
        memory[best],
        planner="harmony",
        status="feasible",
        params=params,
        history=History(best=np.asarray(best_hist), mean=np.asarray(mean_hist)),
        message=f"{done} improvisations, {attempts} random walks"
        + (f" and {constructed} constructed paths" if constructed else "")
        + " to fill the memory",
        extra={
            "iterations": done,
            "rbc_attempts": attempts,
            "constructed": constructed,
            "failed_improvisations": failed,
        },
    )
