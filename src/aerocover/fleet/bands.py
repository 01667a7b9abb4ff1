"""A split of a field by bands of grid lines, and each vehicle's ends chosen in its band.

Vehicles launched together from one spot beside a field all have their
nearest cells in the same corner. Taking each vehicle's take-off and landing
cells there first, and splitting around them (:mod:`.split`), walls one
vehicle in behind the cells of another: on a 2.5 ha cotton field two
vehicles 16 m apart beside its eastern edge got 2 and 67 cells, because the
second vehicle's two cells closed the only way out of the corner the first
one's stood in. No offset of the competitive growth can open it.

Here the split comes first and the ends after it. The grid's lines (its rows,
or its columns) are cut into ``k`` bands of consecutive lines, a band per
vehicle, in the order of the vehicles' take-off points along the lines'
normal, with the cuts where the longest estimated flight is shortest: each
band's :func:`~.split.sweep_time` plus the vehicle's flights from its
take-off point to the band's nearest cell and from the band's cell nearest
its landing point back (:func:`aerocover.cost.flight_time`, the one flight
model). A back-and-forth sweep over consecutive lines is what the survey
flies anyway, so the bands keep its turns: a split across the lines would
add a turn per line to every vehicle. The cuts are found by bisection on the
makespan, every band taken as long as it fits (the estimate of a band grows
with its lines). Where a band falls apart (a concave field, a hole), its
largest piece seeds it and the rest of its cells go to the nearest seed
through neighbours, as the competitive growth does, so every area is
connected.

Only then does every vehicle get its take-off cell, the cell of its area
nearest its take-off point, and its landing cell, the one nearest its landing
point; the fleet's repair and refinement (:func:`~.plan.search_split`) start
from there.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..cost import CostModel, flight_time
from ..grid import Grid, components
from .split import _graph, _grow, sweep_order


def tour_time(grid: Grid, centres: np.ndarray, cells: np.ndarray, takeoff: np.ndarray, landing: np.ndarray,
              cost: CostModel) -> float:
    """Estimated seconds from the take-off point over ``cells`` by a back-and-forth sweep to the landing point.

    The sweep is that of :func:`~.split.sweep_time` (line by line, the
    direction alternating), flown from either end, by rows or by columns;
    the take-off and landing legs join its own first and last cells, so a
    band of an odd number of long lines pays for the way back from its far
    end. The fastest of the eight is returned (the one flight model,
    :func:`aerocover.cost.flight_time`, on the cells' centres in metres).
    """
    cells = np.asarray(cells, dtype=np.int64)
    if len(cells) == 0:
        return 0.0
    rc = grid.cell_rc[cells]
    xy = centres[cells]
    best = np.inf
    for axis in (0, 1):
        for first in (0, 1):
            order = sweep_order(rc, axis, first)
            for way in (order, order[::-1]):
                pts = np.vstack([takeoff, xy[way], landing])
                best = min(best, flight_time(pts, cost.flight, cost.waypoints))
    return float(best)


class _Bands:
    """Estimated seconds of vehicle ``v`` flying the cells of units ``i .. j-1``, cached.

    A unit is a line of the grid (its rows, ``axis`` 0, or its columns), or
    with ``serpentine`` one cell, the cells in the order a back-and-forth
    sweep over those lines visits them, so that a cut may fall inside a line.
    """

    def __init__(self, grid: Grid, centres: np.ndarray, axis: int, points, costs: Sequence[CostModel],
                 serpentine: bool = False):
        self.grid, self.centres, self.points, self.costs = grid, centres, points, costs
        if serpentine:
            self.rank = np.empty(grid.n, dtype=np.int64)
            self.rank[sweep_order(grid.cell_rc, axis)] = np.arange(grid.n)
        else:
            self.rank = np.unique(grid.cell_rc[:, axis], return_inverse=True)[1]
        self.count = int(self.rank.max()) + 1
        self.cache: dict[tuple[int, int, int], float] = {}

    def __len__(self) -> int:
        return self.count

    def cells(self, i: int, j: int) -> np.ndarray:
        return np.flatnonzero((self.rank >= i) & (self.rank < j))

    def seconds(self, v: int, i: int, j: int) -> float:
        key = (v, i, j)
        if key not in self.cache:
            cells = self.cells(i, j)
            if len(cells) == 0:
                self.cache[key] = 0.0
            else:
                tk, ld = self.points[v]
                self.cache[key] = tour_time(self.grid, self.centres, cells, tk, ld, self.costs[v])
        return self.cache[key]

    def cuts(self, order: Sequence[int], limit: float) -> list[int] | None:
        """Band ends, each band as long as fits within ``limit`` (vehicles in ``order``), or ``None``."""
        n, k = len(self), len(order)
        ends, i = [], 0
        for pos, v in enumerate(order[:-1]):
            lo, hi = i + 1, n - (k - pos - 1)  # leave a line for every vehicle after this one
            if lo > hi or self.seconds(v, i, lo) > limit:
                return None
            while lo < hi:  # the longest band i .. j-1 within the limit
                mid = (lo + hi + 1) // 2
                if self.seconds(v, i, mid) <= limit:
                    lo = mid
                else:
                    hi = mid - 1
            ends.append(lo)
            i = lo
        if self.seconds(order[-1], i, n) > limit:
            return None
        return ends + [n]

    def balance(self, order: Sequence[int], rounds: int = 30) -> list[int] | None:
        """The band ends with the least estimated makespan the bisection finds."""
        if len(self) < len(order):
            return None
        lo = 0.0
        hi = max(self.seconds(v, 0, len(self)) for v in order)
        best = self.cuts(order, hi)
        for _ in range(rounds):
            mid = 0.5 * (lo + hi)
            ends = self.cuts(order, mid)
            if ends is None:
                lo = mid
            else:
                hi, best = mid, ends
            if hi - lo < 0.05:
                break
        return best


def _connected_owner(grid: Grid, cost: CostModel, owner: np.ndarray, k: int) -> np.ndarray:
    """``owner`` with every area cut down to its largest connected piece, the rest regrown through neighbours."""
    seeded = np.full(grid.n, -1, dtype=np.int64)
    for v in range(k):
        cells = np.flatnonzero(owner == v)
        if len(cells) == 0:
            continue
        label = components(grid.subgrid(cells))
        keep = cells[label == np.argmax(np.bincount(label))]
        seeded[keep] = v
    g = _graph(grid, cost)
    dist = np.vstack([dijkstra(g, indices=np.flatnonzero(seeded == v), min_only=True) if (seeded == v).any()
                      else np.full(grid.n, np.inf) for v in range(k)])
    return _grow(grid, seeded, dist, np.zeros(k))


def band_splits(grid: Grid, centres_m: np.ndarray, rc_of, points_m, costs: Sequence[CostModel]) -> list[tuple[float, np.ndarray]]:
    """Splits by bands of rows and by bands of columns, best estimate first: ``(estimate_s, owner)``.

    Parameters
    ----------
    grid : Grid
    centres_m : (n, 2) array
        Cell centres in metres (the field's UTM).
    rc_of : callable
        Fractional ``(row, col)`` of UTM points (:meth:`~aerocover.field.gridding.FieldGrid.m_to_rc`).
    points_m : sequence of (takeoff, landing)
        Every vehicle's take-off and landing point in metres.
    costs : sequence of CostModel
        Every vehicle's cost model (its flight model times the estimate).

    Every area of a returned split is connected; the estimate is the
    largest of the vehicles' band estimates before the regrowth.

    Examples
    --------
    >>> g = Grid.from_strings(["......"] * 4)
    >>> centres = np.column_stack((g.cell_rc[:, 1] * 10.0, -g.cell_rc[:, 0] * 10.0))
    >>> rc_of = lambda xy: np.column_stack((-xy[:, 1] / 10.0, xy[:, 0] / 10.0))
    >>> spot = np.array([-20.0, -15.0])
    >>> cost = CostModel(objective="time", cell_size=(10.0, 10.0))
    >>> _, owner = band_splits(g, centres, rc_of, [(spot, spot), (spot, spot)], [cost, cost])[0]
    >>> np.bincount(owner).tolist()
    [12, 12]
    """
    k = len(points_m)
    out = []
    for axis in (0, 1):
        # vehicles in the order of their take-off points across the lines (rows go south, columns east)
        across = [float(rc_of(np.asarray(tk, dtype=float).reshape(1, 2))[0, axis]) for tk, _ in points_m]
        order = sorted(range(k), key=lambda v: (across[v], v))
        for serpentine in (False, True):
            bands = _Bands(grid, centres_m, axis, points_m, costs, serpentine=serpentine)
            ends = bands.balance(order)
            if ends is None:
                continue
            owner = np.empty(grid.n, dtype=np.int64)
            start = 0
            for v, end in zip(order, ends):
                owner[bands.cells(start, end)] = v
                start = end
            estimate = max(bands.seconds(v, s, e) for v, s, e in zip(order, [0, *ends[:-1]], ends))
            out.append((float(estimate), _connected_owner(grid, costs[0], owner, k)))
    out.sort(key=lambda t: t[0])
    return out


#: Grid angles the fleet's choice tries beside the lawnmower search's: every this many degrees, and the field's
#: longest edges.
FLEET_ANGLE_STEP_DEG = 15.0
#: How much faster (a share) another grid's estimate must be to win over the lawnmower search's. The estimate is
#: a sweep's, not the planned paths': at 1 %, four vehicles over fr_cocksfoot_rpg2022_364 took a grid estimated
#: 1.3 % faster and planned at 129 s against 115 s on the search's; at 3 %, three of four such close calls planned
#: faster (129 to 115 s, 60 to 57 s, 213 to 188 s) and one slower (241 to 249 s).
FLEET_ANGLE_MARGIN = 0.03


def band_estimate(splits) -> float:
    """The least estimated makespan of :func:`band_splits`' splits (``inf`` where no band split fits)."""
    return splits[0][0] if splits else math.inf


def fleet_grid(laid, lay, angles: Sequence[float], points_m, costs_for, margin: float = FLEET_ANGLE_MARGIN,
               judge=None):
    """The grid whose split by bands promises the fleet the shortest makespan.

    ``laid`` is the lawnmower search's grid (``(FieldGrid, AngleChoice)``,
    :func:`aerocover.mission.choose.lay_grid`): the fastest for one vehicle
    from the spot, not for a fleet, whose far band pays the transit across
    the near ones and whose bands must each come back. ``lay(angle)`` lays
    the grid at a given angle (``None`` where it cannot be flown);
    ``costs_for(fg)`` gives every vehicle's cost model on a grid. Each
    grid is scored by :func:`band_estimate`; another wins only where it
    is more than ``margin`` faster than the search's
    (:data:`FLEET_ANGLE_MARGIN`). A grid in more pieces than the search's
    is not tried: a piece apart may hold no vehicle's take-off.

    The estimate sweeps each band straight through, which a band broken by
    a hole or a concavity does not fly. So with ``judge(fg, splits)``, the
    makespan of a grid's best split flown as lawnmowers over its bands, the
    grid that flies fastest so is returned too where it is another and
    more than ``margin`` faster so than the estimate's: both are worth
    planning (lawnmowers are no bound either way: a planner's path may do
    better, as zigzagging over two lines at once).

    Returns ``(FieldGrid, AngleChoice, splits, other)``: the choice naming
    what the fleet compared, the chosen grid's :func:`band_splits`, and
    ``other`` ``None`` or the lawnmowers' ``(FieldGrid, AngleChoice, splits)``.
    """
    def scored(fg):
        splits = band_splits(fg.grid, fg.centres_m, fg.m_to_rc, points_m, costs_for(fg))
        return band_estimate(splits), fg, splits

    fg0, choice = laid
    grids = [scored(fg0)]
    pieces = int(components(fg0.grid).max()) + 1
    for a in angles:
        fg = lay(a)
        # a grid in more pieces than the search's may leave one with no vehicle's take-off in it
        if fg is not None and int(components(fg.grid).max()) + 1 <= pieces:
            grids.append(scored(fg))
    tried = tuple((g.angle_deg, est, g.grid.n) for est, g, _ in grids)

    def chosen(est, fg, splits, score):
        return fg, dataclasses.replace(choice, angle_deg=fg.angle_deg, estimated_time_s=float(score), tried=tried,
                                       fleet=True, grids=choice.grids + len(tried) - 1,
                                       phase=choice.phase if fg is fg0 else (0.0, 0.0), cells=fg.grid.n), splits

    own = grids[0]
    best = min(grids[1:], key=lambda t: t[0], default=own)
    if not best[0] < own[0] * (1 - margin):
        best = own
    other = None
    if judge is not None:
        flown = [(judge(g, splits) if splits else math.inf, i) for i, (_, g, splits) in enumerate(grids)]
        mine = next(f for f, i in flown if grids[i] is best)
        fastest, i = min(flown)
        if grids[i] is not best and fastest < mine * (1 - margin):
            other = chosen(*grids[i], fastest)
    return (*chosen(*best, best[0]), other)


def ends_in_areas(owner: np.ndarray, nearest_to, points_m) -> list[tuple[int, int]]:
    """Every vehicle's take-off and landing cell: the cells of its own area nearest its two points.

    ``nearest_to(xy)`` lists the grid's cells by increasing distance to a
    point (:meth:`~aerocover.field.gridding.FieldGrid.nearest_cells`). An
    area of one cell cannot hold both; ``ValueError`` then.
    """
    pairs = []
    for v, (tk, ld) in enumerate(points_m):
        mine = lambda cells: [int(c) for c in cells if owner[c] == v]  # noqa: E731
        s = mine(nearest_to(tk))[0]
        e = next((c for c in mine(nearest_to(ld)) if c != s), None)
        if e is None:
            raise ValueError(f"vehicle {v + 1}'s area has one cell")
        pairs.append((s, e))
    return pairs
