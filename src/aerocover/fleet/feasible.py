"""A necessary condition for a coverage path that :func:`~aerocover.problem.diagnose` does not test: cut cells.

A coverage path is a Hamiltonian path from the take-off cell ``s`` to the
landing cell ``e``. It passes through every cell once, so at a cut cell
``v`` (one whose removal splits the area) it can cross from one piece to
another only once. Hence:

- a cut cell other than ``s`` and ``e`` must split the area into exactly
  two pieces, with ``s`` in one and ``e`` in the other;
- ``s`` and ``e`` themselves must not be cut cells: the path leaves ``s``
  into one piece and never comes back.

Splits grown cell by cell make exactly this defect: a lobe hanging on a
one-cell neck, on the far side of the neck from both ends. ``diagnose``
passes such a part (it has no dead end), and an exact planner then has to
prove the infeasibility. :func:`cut_obstruction` finds it in linear time
per cut cell and counts the cells stranded beyond such necks, which tells a
repair that moving a lobe's cells to a neighbour helps, one cell at a time.
(Hamiltonian paths in grid graphs: Itai, Papadimitriou and Szwarcfiter,
SIAM J. Comput. 11, 1982, doi:10.1137/0211056.)
"""

from __future__ import annotations

import numpy as np

from ..grid import Grid, components
from ..problem import Problem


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


def cut_obstruction(problem: Problem, cuts: np.ndarray | None = None) -> tuple[str | None, int]:
    """A cut-cell reason the problem has no coverage path, and the cells stranded.

    Returns ``(None, 0)`` where every cut cell is crossed as a path must
    cross it; otherwise the first reason found and the number of cells a
    path could not reach, summed over the offending cut cells (a cell
    beyond two such cells counts twice). Assumes the area is connected
    (``diagnose`` says so first). ``cuts``: the area's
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
