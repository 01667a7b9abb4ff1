"""Whether a coverage path can exist: the cheap necessary conditions, cut cells last.

:func:`diagnose` gives a reason no coverage path exists, or ``None``. Its
last test is the cut cells. A coverage path is a Hamiltonian path from the
take-off cell ``s`` to the landing cell ``e``. It passes through every cell
once, so at a cut cell ``v`` (one whose removal splits the area) it can
cross from one piece to another only once. Hence:

- a cut cell other than ``s`` and ``e`` must split the area into exactly
  two pieces, with ``s`` in one and ``e`` in the other;
- ``s`` and ``e`` themselves must not be cut cells: the path leaves ``s``
  into one piece and never comes back.

Splits grown cell by cell make exactly this defect: a lobe hanging on a
one-cell neck, on the far side of the neck from both ends. Such a part has
no dead end, and without this test an exact planner would have to prove the
infeasibility. :func:`cut_obstruction` finds it in linear time per cut cell
and counts the cells stranded beyond such necks, which tells a fleet's
repair that moving a lobe's cells to a neighbour helps, one cell at a time.
(Hamiltonian paths in grid graphs: Itai, Papadimitriou and Szwarcfiter,
SIAM J. Comput. 11, 1982, doi:10.1137/0211056.)

The tests read a problem's grid and its two ends only (:class:`Ends`), so
that this module sits below both :mod:`aerocover.problem` and
:mod:`aerocover.fleet`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from .grid import Grid, components


class Ends(Protocol):
    """What the tests read of an :class:`aerocover.problem.Problem`: the area and its two end cells."""

    @property
    def grid(self) -> Grid: ...

    @property
    def start(self) -> int: ...

    @property
    def end(self) -> int: ...


def diagnose(problem: Ends) -> str | None:
    """A reason no coverage path can exist, or ``None`` if none is evident.

    Checks the necessary conditions that are cheap to test: take-off and
    landing distinct, one connected area, no dead-end cell (one neighbour)
    other than the two ends, on 4-connected grids the chessboard parity, and
    the cut cells (:func:`cut_obstruction`: a
    path crosses a cell that splits the area only once, so such a cell must
    separate the take-off from the landing and nothing else). ``None`` does
    not prove that a path exists.
    """
    grid = problem.grid
    n = grid.n
    rc = lambda c: grid.cell_rc[c].tolist()  # noqa: E731
    if n == 1:
        return None
    if problem.start == problem.end:
        return f"take-off and landing are the same cell {rc(problem.start)}; a path through every cell once cannot return to it"
    label = components(grid)
    k = int(label.max()) + 1
    if k > 1:
        return f"the area is in {k} disconnected parts (cells {rc(int(np.argmax(label == 1)))} and {rc(0)} are not joined)"
    deg = grid.degree()
    ends = {problem.start, problem.end}
    dead = [c for c in np.flatnonzero(deg <= 1).tolist() if c not in ends]
    if dead:
        cells = ", ".join(str(rc(c)) for c in dead[:3]) + (" ..." if len(dead) > 3 else "")
        return f"{len(dead)} dead-end cell(s) with a single neighbour, {cells}, can only be the first or last cell of a path"
    if grid.connectivity == 4:
        colour = grid.cell_rc.sum(axis=1) % 2
        black = int(colour.sum())
        white = n - black
        cs, ce = int(colour[problem.start]), int(colour[problem.end])
        if abs(black - white) > 1:
            return f"4-connected parity: the chessboard colours have {white} and {black} cells; a path alternates colours, so they may differ by one at most"
        if black == white and cs == ce:
            return "4-connected parity: with equal colour counts the take-off and landing cells must have different chessboard colours"
        if black != white:
            major = 1 if black > white else 0
            if cs != major or ce != major:
                return "4-connected parity: with an odd cell count both take-off and landing must lie on the majority chessboard colour"
    cuts = articulation_cells(grid)
    if len(cuts) * n <= CUT_CHECK_WORK:  # one labelling of the area per cut cell
        return cut_obstruction(problem, cuts)[0]
    return None


#: Cut cells times cells above which :func:`diagnose` skips the cut-cell test.
CUT_CHECK_WORK = 50_000_000


def articulation_cells(grid: Grid) -> np.ndarray:
    """Cut cells of a connected grid (Hopcroft-Tarjan, iterative), sorted."""
    n = grid.n
    nb = grid.neighbours
    disc = np.full(n, -1, dtype=np.int64)
    low = np.zeros(n, dtype=np.int64)
    parent = np.full(n, -1, dtype=np.int64)
    cut = np.zeros(n, dtype=bool)
    t = 0
    for root in range(n):
        if disc[root] >= 0:
            continue
        disc[root] = low[root] = t
        t += 1
        children = 0
        stack = [(root, 0)]
        while stack:
            u, i = stack[-1]
            if i < 8:
                stack[-1] = (u, i + 1)
                v = int(nb[u, i])
                if v < 0:
                    continue
                if disc[v] < 0:
                    parent[v] = u
                    disc[v] = low[v] = t
                    t += 1
                    if u == root:
                        children += 1
                    stack.append((v, 0))
                elif v != parent[u]:
                    low[u] = min(low[u], disc[v])
            else:
                stack.pop()
                p = int(parent[u])
                if p >= 0:
                    low[p] = min(low[p], low[u])
                    if p != root and low[u] >= disc[p]:
                        cut[p] = True
        if children > 1:
            cut[root] = True
    return np.flatnonzero(cut)


def cut_obstruction(problem: Ends, cuts: np.ndarray | None = None) -> tuple[str | None, int]:
    """A cut-cell reason the problem has no coverage path, and the cells stranded.

    Returns ``(None, 0)`` where every cut cell is crossed as a path must
    cross it; otherwise the first reason found and the number of cells a
    path could not reach, summed over the offending cut cells (a cell
    beyond two such cells counts twice). Assumes the area is connected
    (:func:`diagnose` says so first). ``cuts``: the area's
    :func:`articulation_cells`, where the caller has them.

    Examples
    --------
    A lobe of three cells hanging on the neck ``[1, 3]``, both ends on the
    other side:

    >>> from aerocover.problem import make_problem
    >>> g = Grid.from_strings(["##...##", "###.###", ".......", "......."])
    >>> reason, stranded = cut_obstruction(make_problem(g, (3, 0), (3, 6)))
    >>> reason.split(";")[0], stranded
    ("cell [1, 3] is the only link to 3 cell(s) on neither the take-off's nor the landing's side", 3)
    """
    grid = problem.grid
    if grid.n <= 2:
        return None, 0
    s, e = problem.start, problem.end
    reason = None
    stranded = 0
    for v in (articulation_cells(grid) if cuts is None else cuts).tolist():
        label = components(grid, without=v)
        sizes = np.bincount(label[label >= 0])
        rc = grid.cell_rc[v].tolist()
        if v in (s, e):
            other = e if v == s else s
            lost = int(sizes.sum() - sizes[label[other]])
            what = "take-off" if v == s else "landing"
            why = f"the {what} cell {rc} joins {len(sizes)} pieces of the area; a path leaving it reaches only one"
        else:
            keep = {int(label[s]), int(label[e])}
            lost = int(sizes.sum() - sum(sizes[k] for k in keep))
            why = (
                f"cell {rc} is the only link to {lost} cell(s) on neither the take-off's nor the landing's side; "
                "a path through every cell once cannot go there and come back"
            )
        if lost > 0:
            stranded += lost
            reason = reason or why
    return reason, stranded
