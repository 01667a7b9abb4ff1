"""The wavefront planner with backtracking of Barrientos et al. (2011).

A distance transform (the "wavefront") gives every cell its number of moves
from the landing cell. From the take-off cell the path always moves to the
unvisited neighbour farthest from the landing cell, so that it sweeps away
from the goal first and arrives there last; ties go to the neighbour that
needs the smallest heading change, which means fewer and gentler turns.
Where this greedy walk gets stuck with cells left over, it backtracks:
a depth-first search undoes its last choices and takes the next-best
neighbour, so the path that comes out has no jumps and visits every cell
once.

Two cheap tests cut hopeless branches early (without changing which path
the greedy order finds first): an unvisited cell that can no longer be
entered and left again, and an unvisited area split in two.

Barrientos, A., Colorado, J., del Cerro, J., Martinez, A., Rossi, C.,
Sanz, D., Valente, J. (2011). Aerial remote sensing in agriculture: a
practical approach to area coverage and path planning for fleets of mini
aerial robots. Journal of Field Robotics 28(5), 667-689, doi:10.1002/rob.20403.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NoPathError
from ..problem import Problem
from . import register
from .base import Callback, Result, Stop, make_result


@dataclass(frozen=True)
class WavefrontParams:
    """Limits of the backtracking search.

    Parameters
    ----------
    work : float
        Work-seconds, used when the :class:`~aerocover.planners.Stop` gives
        none: the search gives up after :data:`STEPS_PER_SECOND` moves and
        undos a work-second, so that it fails or succeeds alike on any
        machine.
    max_backtracks : int or None
        Give up after this many undone moves (``None``: only the work budget).
    """

    work: float = 30.0
    max_backtracks: int | None = None

    def __post_init__(self) -> None:
        if not self.work > 0:
            raise InputError("the work budget must be positive")


#: Moves and undos of the search in one work-second (about a second of one core).
STEPS_PER_SECOND = 200_000


def wavefront_distances(problem: Problem) -> np.ndarray:
    """Moves from every cell to the landing cell (breadth-first distance transform)."""
    nb = problem.grid.neighbours
    dist = np.full(problem.n, -1, dtype=np.int64)
    dist[problem.end] = 0
    queue = deque([problem.end])
    while queue:
        u = queue.popleft()
        for v in nb[u]:
            if v >= 0 and dist[v] < 0:
                dist[v] = dist[u] + 1
                queue.append(int(v))
    return dist


def _ordered_moves(problem: Problem, dist: np.ndarray) -> list[list[list[tuple[int, int]]]]:
    """For each cell and incoming heading (8 = none), its moves in preference order."""
    nb = problem.grid.neighbours
    order: list[list[list[tuple[int, int]]]] = []
    for c in range(problem.n):
        per_heading = []
        for h in range(9):
            moves = []
            for d in range(8):
                v = int(nb[c, d])
                if v < 0:
                    continue
                turn = 0 if h == 8 else min((d - h) % 8, (h - d) % 8)
                moves.append((-int(dist[v]), turn, d, v))
            moves.sort()
            per_heading.append([(d, v) for _, _, d, v in moves])
        order.append(per_heading)
    return order


@register("wavefront")
def plan_wavefront(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: WavefrontParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """The first path of the wavefront's greedy order, found by backtracking.

    Deterministic (``rng`` is not used). Raises
    :class:`~aerocover.errors.NoPathError` when the search space is exhausted
    (no path exists, ``proven=True``) or the limits are reached.
    """
    params = params or WavefrontParams()
    stop = stop or Stop()
    work = stop.work if stop.work is not None else params.work
    max_steps = int(work * STEPS_PER_SECOND)
    deadline = stop.deadline()
    n = problem.n
    start, end = problem.start, problem.end
    if n == 1:
        return make_result(problem, [start], planner="wavefront", status="feasible")
    nb = problem.grid.neighbours
    dist = wavefront_distances(problem)
    order = _ordered_moves(problem, dist)

    visited = np.zeros(n, dtype=bool)
    # free[c]: unvisited neighbours of c
    free = (nb >= 0).sum(axis=1).astype(np.int64)
    adjacency = [[int(v) for v in row if v >= 0] for row in nb]

    def visit(c: int) -> None:
        visited[c] = True
        for v in adjacency[c]:
            free[v] -= 1

    def unvisit(c: int) -> None:
        visited[c] = False
        for v in adjacency[c]:
            free[v] += 1

    def hopeless(cur: int, prev: int) -> bool:
        """An unvisited cell near the last move that can no longer be passed through."""
        for w in adjacency[cur] + adjacency[prev]:
            if visited[w]:
                continue
            # w must still be entered (from cur or an unvisited cell) and, unless
            # it is the landing cell, left again to an unvisited cell
            have = free[w] + (1 if cur in adjacency[w] else 0)
            if have < (1 if w == end else 2):
                return True
        return False

    def split(cur: int, remaining: int) -> bool:
        """Whether the unvisited cells (with the landing cell) fall apart."""
        nbrs = [w for w in adjacency[cur] if not visited[w]]
        if len(nbrs) <= 1:
            return False
        seed = nbrs[0]
        seen = {seed}
        queue = [seed]
        while queue:
            u = queue.pop()
            for v in adjacency[u]:
                if not visited[v] and v not in seen:
                    seen.add(v)
                    queue.append(v)
        return len(seen) != remaining

    visit(start)
    path = [start]
    heading = [8]
    choice = [0]  # index of the next move to try at each depth
    backtracks = 0
    steps = 0
    while True:
        steps += 1
        if steps > max_steps or (steps % 1024 == 0 and time.perf_counter() > deadline):
            within = (f"{stop.time_limit:g} s" if steps <= max_steps else f"{max_steps} steps")
            raise NoPathError(
                f"the wavefront search found no path within {within} ({backtracks} backtracks)",
                proven=False,
            )
        cur = path[-1]
        if len(path) == n:
            if cur == end:
                break
        moves = order[cur][heading[-1]]
        k = choice[-1]
        advanced = False
        while k < len(moves):
            d, v = moves[k]
            k += 1
            if visited[v] or (v == end and len(path) != n - 1):
                continue
            visit(v)
            remaining = n - len(path) - 1
            if remaining and (hopeless(v, cur) or split(v, remaining)):
                unvisit(v)
                continue
            choice[-1] = k
            path.append(v)
            heading.append(d)
            choice.append(0)
            advanced = True
            break
        if advanced:
            continue
        # dead end: undo the last move
        if len(path) == 1:
            raise NoPathError("the wavefront search exhausted every choice: no coverage path exists", proven=True)
        unvisit(path.pop())
        heading.pop()
        choice.pop()
        backtracks += 1
        if params.max_backtracks is not None and backtracks > params.max_backtracks:
            raise NoPathError(f"the wavefront search gave up after {backtracks} backtracks", proven=False)
    if callback is not None:
        callback(steps, float("nan"))
    return make_result(
        problem,
        path,
        planner="wavefront",
        status="feasible",
        params=params,
        message=f"{backtracks} backtracks",
        extra={"backtracks": backtracks},
    )
