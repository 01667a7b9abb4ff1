"""Photo cells added to a lattice until every point of the field is seen by at least K photos.

The photos of a grid lie on a lattice, ``dx`` apart along the rows and
``dy`` across, and with the heading held on the grid's bearing each one's
footprint is the same rectangle, ``A`` along and ``C`` across, centred on
its cell. How many photos see a point is then constant over the
rectangles the footprints' edges cut the plane into: along the rows the
edges lie at ``c dx +- A / 2`` for every column ``c``, so each column's
width holds at most two such intervals, and likewise across. Over each of
these *elementary rectangles* the views are one box sum of the chosen
cells (a summed-area table), so the least views anywhere in the field are
known exactly, not sampled: a rectangle counts where its interior meets
the field's (holes excluded).

:func:`complete` starts from the cells whose centres lie in the field
(inside first) and adds lattice cells, inside or beyond the boundary but
never over a no-fly zone, until every elementary rectangle of the field
is seen ``K`` times or no cell can help. Each round scores every cell by
the field it would bring nearer K (the area of short rectangles its
footprint holds) over a rough cost of flying it: a cell that lengthens a
row's run costs least, one that starts a run in a row already flown more,
one beside the grid more again, a lone one most (and is taken only where
no cell beside the grid helps, so that the grid grows from its edge); the
best cells are taken whose footprints do not overlap, and the views
counted again. Last, an added cell whose photo the field no longer needs
(later ones see what it saw) is taken out again.

>>> import numpy as np, shapely
>>> field = shapely.box(0, 0, 60, 60)
>>> s, t = np.arange(-60.0, 121.0, 20.0), np.arange(120.0, -61.0, -20.0)  # columns, rows (t falls)
>>> S, T = np.meshgrid(s, t)
>>> inside = shapely.contains_xy(field, S, T)
>>> done = complete(field, s, t, inside, np.ones_like(inside), (20.0, 20.0), (40.0, 40.0), 4)
>>> done.least, int(done.chosen.sum()) >= int(inside.sum())
(4, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

#: Metres by which an elementary rectangle is shrunk before asking whether it meets the field: a piece of
#: the field narrower than this inside it is a numerical sliver, not ground.
SLIVER_EDGE_M = 1e-3
#: Gains smaller than this (square metres) are no gain.
SLIVER_M2 = 1e-4

#: Rough relative costs of flying one more cell (:func:`complete`): lengthening a run, a new run in a row
#: already flown, a cell beside the grid, a lone one.
COST_EXTEND, COST_ROW, COST_BESIDE, COST_ALONE = 1.0, 2.0, 3.0, 5.0


@dataclass(frozen=True, eq=False)
class Completion:
    """The cells chosen and what their photos see.

    ``least`` is the fewest views any part of the field has (exact for
    footprints on the grid's bearing); ``short_m2`` the area seen fewer than
    the asked times, with ``short_xy`` (local frame) a point of the largest
    such piece; ``added`` how many cells were added.
    """

    chosen: np.ndarray
    least: int
    short_m2: float
    short_xy: tuple[float, float] | None
    added: int


def _intervals(n: int, half: float, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Elementary intervals over ``[lo, hi]`` (in units of the lattice step, sites at 0..n-1), and each one's sites.

    Returns the breaks (k + 1,) and, per interval, the first and last site
    whose footprint (``half`` either side) holds it (first > last: none).
    """
    c = np.arange(n, dtype=float)
    breaks = np.concatenate((c - half, c + half, [lo, hi]))
    breaks = np.unique(np.round(_clip(breaks, lo, hi), 9))
    mid = (breaks[:-1] + breaks[1:]) / 2.0
    first = _clip(np.ceil(mid - half - 1e-9), 0, n).astype(np.int64)
    last = _clip(np.floor(mid + half + 1e-9), -1, n - 1).astype(np.int64)
    return breaks, first, last


def _clip(a, lo, hi):
    """``np.clip(a, lo, hi)`` without its argument checks, which cost more than the clipping on these small arrays."""
    return np.minimum(np.maximum(a, lo), hi)


class _Boxes:
    """Boxes of a (rows, cols) array, rows r0..r1 and columns c0..c1 (inclusive; empty where r0 > r1 or
    c0 > c1), whose sums :meth:`sums` reads off a summed-area table (:func:`_prefix`): the corners' flat
    indices are worked out once, since :func:`complete` sums the same boxes every round."""

    def __init__(self, shape: tuple[int, int], r0, r1, c0, c1):
        r0, r1, c0, c1 = (np.asarray(x, dtype=np.int64) for x in (r0, r1, c0, c1))
        self.empty = (r1 < r0) | (c1 < c0)
        rows, cols = shape[0] + 1, shape[1] + 1
        r0, r1 = _clip(r0, 0, rows - 1), _clip(r1 + 1, 0, rows - 1)
        c0, c1 = _clip(c0, 0, cols - 1), _clip(c1 + 1, 0, cols - 1)
        self.corners = (r1 * cols + c1, r0 * cols + c1, r1 * cols + c0, r0 * cols + c0)

    def sums(self, prefix: np.ndarray) -> np.ndarray:
        p = prefix.ravel()
        a, b, c, d = self.corners
        out = p[a] - p[b] - p[c] + p[d]
        out[self.empty] = 0.0
        return out


def _prefix(a: np.ndarray) -> np.ndarray:
    p = np.zeros((a.shape[0] + 1, a.shape[1] + 1), dtype=np.float64)
    p[1:, 1:] = np.cumsum(np.cumsum(a, axis=0), axis=1)
    return p


def complete(field, cols_s: np.ndarray, rows_t: np.ndarray, chosen: np.ndarray, allowed: np.ndarray,
             cell_size: tuple[float, float], footprint: tuple[float, float], views: int) -> Completion:
    """Add cells of ``allowed`` to ``chosen`` until every part of ``field`` is seen ``views`` times.

    Parameters
    ----------
    field : Polygon or MultiPolygon
        The field in the lattice's local frame (``s`` along the rows, ``t`` across), holes excluded.
    cols_s, rows_t : arrays
        ``s`` of each column's centres and ``t`` of each row's (``t`` falling row by row).
    chosen, allowed : (rows, cols) bool arrays
        The cells taken so far, and those that may be added (none over a no-fly zone).
    cell_size, footprint : (along, across)
        The lattice's steps, and the photo footprint, metres.
    views : int
        The least views asked for every point (at least 1).
    """
    dx, dy = cell_size
    h, w = chosen.shape
    a, b = footprint[0] / (2.0 * dx), footprint[1] / (2.0 * dy)
    x0, y0, x1, y1 = field.bounds
    s0, t0 = float(cols_s[0]), float(rows_t[0])
    # the field's extent in lattice units: u = (s - s0) / dx along, v = (t0 - t) / dy across
    ub, c_first, c_last = _intervals(w, a, (x0 - s0) / dx, (x1 - s0) / dx)
    vb, r_first, r_last = _intervals(h, b, (t0 - y1) / dy, (t0 - y0) / dy)
    # elementary rectangles: which of them hold some of the field
    need, inner = _classify(field, ub, vb, s0, t0, dx, dy)
    area = (np.diff(ub) * dx)[None, :] * np.diff(vb)[:, None] * dy
    # the weight of each rectangle in a cell's score: its area, half of it at the field's edge
    part = np.where(inner, area, np.where(need, 0.5 * area, 0.0))
    # the cells whose footprints hold each interval, and the intervals each cell's footprint holds
    i_lo = np.searchsorted(c_last, np.arange(w), side="left")
    i_hi = np.searchsorted(c_first, np.arange(w), side="right") - 1
    j_lo = np.searchsorted(r_last, np.arange(h), side="left")
    j_hi = np.searchsorted(r_first, np.arange(h), side="right") - 1
    # the cells that see each elementary rectangle, and the elementary rectangles each cell's footprint holds
    views_of = _Boxes((h, w), r_first[:, None], r_last[:, None], c_first[None, :], c_last[None, :])
    gain_of = _Boxes(part.shape, j_lo[:, None], j_hi[:, None], i_lo[None, :], i_hi[None, :])
    # each row's and column's footprint as the (first, last) rectangles it holds, None for none
    rows = [(p, q) if p <= q else None for p, q in zip(j_lo.tolist(), j_hi.tolist())]
    cols = [(p, q) if p <= q else None for p, q in zip(i_lo.tolist(), i_hi.tolist())]
    chosen = chosen.copy()
    start = int(chosen.sum())
    order_added: list[tuple[int, int]] = []
    allowed = allowed & ~chosen
    while True:
        seen = views_of.sums(_prefix(chosen.astype(np.float64)))
        short = need & (seen < views)
        if not short.any() or not allowed.any():
            break
        gain = gain_of.sums(_prefix(np.where(short, part, 0.0)))
        cost, beside = _costs(chosen)
        useful = allowed & (gain > SLIVER_M2)
        if (useful & beside).any():  # the grid grows from its edge: a lone cell only where none beside it helps
            useful &= beside
        score = np.where(useful, gain, 0.0) / cost
        order = np.argsort(-score, axis=None, kind="stable")
        order = order[score.ravel()[order] > 0]
        if len(order) == 0:
            break
        picked = []
        boxes = []  # the footprints taken this round, as (first, last) rows and columns of rectangles
        for k in order.tolist():
            r, c = divmod(k, w)
            box = (rows[r], cols[c])
            if box[0] is None or box[1] is None:  # a footprint that holds no rectangle overlaps none
                picked.append((r, c))
                continue
            (a0, a1), (b0, b1) = box
            if any(a0 <= p1 and p0 <= a1 and b0 <= q1 and q0 <= b1 for (p0, p1), (q0, q1) in boxes):
                continue
            boxes.append(box)
            picked.append((r, c))
        for r, c in picked:
            chosen[r, c] = True
            allowed[r, c] = False
            order_added.append((r, c))
    seen = views_of.sums(_prefix(chosen.astype(np.float64)))
    # a cell added early may no longer be needed once later ones came: the last added are kept first
    for r, c in reversed(order_added):
        box = (slice(j_lo[r], j_hi[r] + 1), slice(i_lo[c], i_hi[c] + 1))
        if not (need[box] & (seen[box] - 1 < views)).any():
            chosen[r, c] = False
            seen[box] -= 1
    least = int(seen[need].min()) if need.any() else 0
    short = need & (seen < views)
    short_m2, where = 0.0, None
    if short.any():
        jj, ii = np.nonzero(short)
        boxes = shapely.box(s0 + dx * ub[ii], t0 - dy * vb[jj + 1], s0 + dx * ub[ii + 1], t0 - dy * vb[jj])
        pieces = shapely.intersection(boxes, field)
        areas = shapely.area(pieces)
        short_m2 = float(areas.sum())
        k = int(np.argmax(areas))
        p = pieces[k].representative_point() if not pieces[k].is_empty else boxes[k].centroid
        where = (float(p.x), float(p.y))
    return Completion(chosen=chosen, least=least, short_m2=short_m2, short_xy=where, added=int(chosen.sum()) - start)


def _classify(field, ub: np.ndarray, vb: np.ndarray, s0: float, t0: float, dx: float, dy: float):
    """Which elementary rectangles need views (their interior meets the field's) and which lie wholly inside.

    The rectangles the field's boundary passes through are found strip by
    strip (a segment's extent within a strip of rows is exactly the run of
    rectangles it crosses there) and tested one by one; every other one
    lies wholly inside or wholly outside, as its centre does.
    """
    nj, ni = len(vb) - 1, len(ub) - 1
    parts = getattr(field, "geoms", [field])
    rings = [np.asarray(r.coords) for p in parts for r in (p.exterior, *p.interiors)]
    seg = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in rings])  # (k, 2 ends, 2)
    u = (seg[..., 0] - s0) / dx
    v = (t0 - seg[..., 1]) / dy
    j_lo = _clip(np.searchsorted(vb, v.min(axis=1), side="right") - 1, 0, nj - 1)
    j_hi = _clip(np.searchsorted(vb, v.max(axis=1), side="left") - 1, 0, nj - 1)
    # every (segment, strip) pair it passes through, and the segment clipped to the strip vb[j] <= v <= vb[j + 1]
    k = np.repeat(np.arange(len(seg)), j_hi - j_lo + 1)
    j = j_lo[k] + (np.arange(len(k)) - np.repeat(np.cumsum(j_hi - j_lo + 1) - (j_hi - j_lo + 1), j_hi - j_lo + 1))
    ua, ub_, va, vb_ = u[k, 0], u[k, 1], v[k, 0], v[k, 1]
    dv = vb_ - va
    flat = np.abs(dv) < 1e-12
    f0 = np.where(flat, 0.0, (vb[j] - va) / np.where(flat, 1.0, dv))
    f1 = np.where(flat, 1.0, (vb[j + 1] - va) / np.where(flat, 1.0, dv))
    lo = _clip(np.minimum(f0, f1), 0.0, 1.0)
    hi = _clip(np.maximum(f0, f1), 0.0, 1.0)
    x0 = ua + lo * (ub_ - ua)
    x1 = ua + hi * (ub_ - ua)
    i0 = _clip(np.searchsorted(ub, np.minimum(x0, x1), side="right") - 1, 0, ni - 1)
    i1 = _clip(np.searchsorted(ub, np.maximum(x0, x1), side="left") - 1, 0, ni - 1)
    marks = np.zeros((nj, ni + 1), dtype=np.int64)
    np.add.at(marks, (j, i0), 1)
    np.add.at(marks, (j, i1 + 1), -1)
    edge = np.cumsum(marks, axis=1)[:, :ni] > 0
    um, vm = (ub[:-1] + ub[1:]) / 2.0, (vb[:-1] + vb[1:]) / 2.0
    S, T = np.meshgrid(s0 + dx * um, t0 - dy * vm)
    shapely.prepare(field)
    centre_in = shapely.contains_xy(field, S, T)
    need = centre_in & ~edge
    inner = need.copy()
    if edge.any():
        jj, ii = np.nonzero(edge)
        e = SLIVER_EDGE_M
        x0, y0 = s0 + dx * ub[ii], t0 - dy * vb[jj + 1]
        x1, y1 = s0 + dx * ub[ii + 1], t0 - dy * vb[jj]
        wide = (x1 - x0 > 2 * e) & (y1 - y0 > 2 * e)
        # a rectangle needs views where its interior meets the field's: shrunk by a sliver, it still meets it
        need[edge] = wide & shapely.intersects(field, shapely.box(x0 + e, y0 + e, x1 - e, y1 - e))
        inner[edge] = False
    return need, inner


def _costs(chosen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:data:`COST_EXTEND` ... :data:`COST_ALONE` for every cell, from the cells chosen around it, and which
    cells have a chosen one among their eight neighbours."""
    h, w = chosen.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = chosen
    beside_row = pad[1:-1, :-2] | pad[1:-1, 2:]
    around = beside_row | pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[:-2, :-2] | pad[:-2, 2:] | pad[2:, :-2] | pad[2:, 2:]
    row_flown = chosen.any(axis=1)[:, None]
    cost = np.full((h, w), COST_ALONE)
    cost = np.where(around, COST_BESIDE, cost)
    cost = np.where(row_flown, np.minimum(cost, COST_ROW), cost)
    return np.where(beside_row, COST_EXTEND, cost), around


def lattice_reach(cell_size: tuple[float, float], footprint: tuple[float, float]) -> tuple[int, int]:
    """How many cells beyond the field a footprint reaches, along and across: the lattice's padding."""
    return (int(math.ceil(footprint[0] / (2.0 * cell_size[0]))) + 1,
            int(math.ceil(footprint[1] / (2.0 * cell_size[1]))) + 1)
