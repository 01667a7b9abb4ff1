"""The lawnmower over a field's own grid: the survey a ground station draws, as a candidate route.

QGroundControl's survey flies parallel lines back and forth. Over aerocover's
grid that is: the rows of cells one after the other, each from one end to
the other, every other row the other way. A row that a concavity or a hole
cuts into several runs of cells is still flown as one line; its gaps are
transit (no photo), flown straight where holes may be overflown and around
them otherwise (:mod:`.detour`, applied to every leg of a mission). The
step from the end of one row to the start of the next is a straight
transit leg too. Entered at either end of the first or of the last row,
that is four routes; the pipeline times each as the mission flies it and
keeps the fastest of them and the planners' routes, so that no mission is
slower than the lawnmower over the same cells.
"""

from __future__ import annotations

import time

import numpy as np

from ..cost import CostModel, evaluate
from ..grid import Grid
from .route import Route, Segment, _sum_breakdowns, check_walk

#: The four entries: (rows from the first, first row flown towards increasing columns).
ENTRIES = ((True, True), (True, False), (False, True), (False, False))


def lawnmower(grid: Grid, cost: CostModel, from_first: bool = True, east_first: bool = True,
              columns: bool = False) -> Route:
    """The lawnmower route over ``grid`` entered at one of its four corners.

    With ``columns``, it flies the grid's columns instead of its rows
    (``from_first``: from the first column; ``east_first``: each first
    column flown towards increasing rows): a fleet's band of columns is
    flown along them.

    Examples
    --------
    >>> from aerocover.grid import Grid
    >>> g = Grid.from_mask(np.ones((2, 3), dtype=bool))
    >>> lawnmower(g, CostModel()).cells.tolist()
    [0, 1, 2, 5, 4, 3]
    >>> lawnmower(g, CostModel(), columns=True).cells.tolist()
    [0, 3, 4, 1, 2, 5]
    """
    t0 = time.perf_counter()
    rows = grid.col_runs() if columns else grid.row_runs()
    if not from_first:
        rows = rows[::-1]
    segments = []
    forward = east_first
    for runs in rows:
        for run in runs if forward else [r[::-1] for r in runs[::-1]]:
            segments.append(Segment(cells=run, photo=np.ones(len(run), dtype=bool), result=None, method="lawnmower"))
        forward = not forward
    segs = tuple(segments)
    check_walk(grid, segs)
    cells = np.concatenate([s.cells for s in segs])
    total = _sum_breakdowns([evaluate(grid.cell_rc[s.cells], cost) for s in segs], cost)
    if columns:
        entry = f"{'first' if from_first else 'last'} column, {'top' if east_first else 'bottom'} end"
    else:
        entry = f"{'first' if from_first else 'last'} row, {'west' if east_first else 'east'} end"
    return Route(
        cells=cells,
        photo=np.ones(len(cells), dtype=bool),
        segments=segs,
        start=int(cells[0]),
        end=int(cells[-1]),
        end_note=f"the lawnmower's: rows one after the other, entered at the {entry}",
        transit=0,
        transit_reason=None,
        cost=total,
        planner="lawnmower",
        runtime=time.perf_counter() - t0,
        status="heuristic",
        extra={"methods": ["lawnmower"], "parts": 1, "planner_runtime_s": 0.0, "entry": entry},
    )


def lawnmowers(grid: Grid, cost: CostModel, columns: bool = False) -> list[Route]:
    """The lawnmower entered at each of the four corners; with ``columns``, also along the columns from each."""
    return [lawnmower(grid, cost, a, b, c) for c in ((False, True) if columns else (False,)) for a, b in ENTRIES]
