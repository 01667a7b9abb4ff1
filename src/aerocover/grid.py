"""The cell grid a coverage path runs on.

A :class:`Grid` is a boolean mask of photo cells (row 0 is the northern row,
column 0 the western one) with everything a planner needs precomputed once as
read-only numpy arrays: the ``(row, col)`` of every cell, the cell index of
every mask position and an ``(n, 8)`` neighbour table indexed by move
direction.

Directions are numbered counter-clockwise from east, 45 degrees apart::

    3 2 1        NW N NE
    4 . 0   =    W  .  E
    5 6 7        SW S SE

so the heading change between two moves with codes ``a`` and ``b`` is
``45 * min((a - b) % 8, (b - a) % 8)`` degrees. On a 4-connected grid only the
even codes (E, N, W, S) are moves; the diagonal slots of the neighbour table
hold ``-1``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from .errors import InputError

#: ``(drow, dcol)`` of each direction code, counter-clockwise from east.
DIRECTIONS = np.array(
    [(0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1)],
    dtype=np.int64,
)
DIRECTIONS.setflags(write=False)

#: Direction code of a unit move, looked up as ``_CODE[drow + 1, dcol + 1]``.
_CODE = np.full((3, 3), -1, dtype=np.int64)
for _d, (_dr, _dc) in enumerate(DIRECTIONS):
    _CODE[_dr + 1, _dc + 1] = _d
_CODE.setflags(write=False)

#: Direction names, for messages and plots.
DIRECTION_NAMES = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Grid:
    """Photo cells on a regular lattice, with their neighbourhoods.

    Build one with :meth:`Grid.from_mask` or :meth:`Grid.from_strings`; the
    arrays are computed there once and are read-only.

    Attributes
    ----------
    mask : (H, W) bool array
        ``True`` where there is a cell to photograph.
    connectivity : {4, 8}
        Which moves are allowed.
    cell_rc : (n, 2) int array
        ``(row, col)`` of each cell, in row-major order.
    index : (H, W) int array
        Cell index at each mask position, ``-1`` outside the area.
    neighbours : (n, 8) int array
        ``neighbours[c, d]`` is the cell reached from ``c`` by direction
        ``d``, or ``-1``.

    Examples
    --------
    >>> g = Grid.from_strings(["..#", "..."], connectivity=8)
    >>> g.n, g.cell(1, 2), int(g.neighbours[g.cell(1, 1), 0])
    (5, 4, 4)
    """

    mask: np.ndarray
    connectivity: int
    cell_rc: np.ndarray
    index: np.ndarray
    neighbours: np.ndarray

    @classmethod
    def from_mask(cls, mask: np.ndarray, connectivity: int = 8) -> "Grid":
        """Build a grid from a boolean ``(H, W)`` mask."""
        if connectivity not in (4, 8):
            raise InputError(f"connectivity must be 4 or 8, not {connectivity!r}")
        mask = np.asarray(mask, dtype=bool)
        if mask.ndim != 2:
            raise InputError("the grid mask must be two-dimensional")
        cell_rc = np.argwhere(mask).astype(np.int64)
        n = len(cell_rc)
        index = np.full(mask.shape, -1, dtype=np.int64)
        index[cell_rc[:, 0], cell_rc[:, 1]] = np.arange(n)
        neighbours = np.full((n, 8), -1, dtype=np.int64)
        h, w = mask.shape
        for d, (dr, dc) in enumerate(DIRECTIONS):
            if connectivity == 4 and d % 2 == 1:
                continue
            r = cell_rc[:, 0] + dr
            c = cell_rc[:, 1] + dc
            inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
            neighbours[inside, d] = index[r[inside], c[inside]]
        return cls(
            mask=_frozen(mask),
            connectivity=connectivity,
            cell_rc=_frozen(cell_rc),
            index=_frozen(index),
            neighbours=_frozen(neighbours),
        )

    @classmethod
    def from_strings(cls, rows: Sequence[str], connectivity: int = 8) -> "Grid":
        """Build a grid from rows of ``.`` (cell) and ``#`` (no cell)."""
        if not rows:
            raise InputError("the grid has no rows")
        width = len(rows[0])
        for i, row in enumerate(rows):
            if not isinstance(row, str):
                raise InputError(f"grid row {i} is not a string")
            if len(row) != width:
                raise InputError(
                    f"grid row {i} has {len(row)} characters, row 0 has {width}"
                )
            bad = set(row) - {".", "#"}
            if bad:
                raise InputError(
                    f"grid row {i} has characters {''.join(sorted(bad))!r}; only '.' and '#' are allowed"
                )
        mask = np.array([[ch == "." for ch in row] for row in rows], dtype=bool)
        return cls.from_mask(mask, connectivity)

    @property
    def n(self) -> int:
        """Number of cells."""
        return len(self.cell_rc)

    @property
    def shape(self) -> tuple[int, int]:
        return self.mask.shape  # type: ignore[return-value]

    def cell(self, row: int, col: int) -> int:
        """Index of the cell at ``(row, col)``; :class:`InputError` if none."""
        h, w = self.mask.shape
        if not (0 <= row < h and 0 <= col < w) or self.index[row, col] < 0:
            raise InputError(f"[{row}, {col}] is not a cell of the area")
        return int(self.index[row, col])

    def row_runs(self) -> list[list[np.ndarray]]:
        """Per row that has cells, its runs of side-by-side cells (cell indices by increasing column)."""
        out = []
        for r in range(self.shape[0]):
            cols = np.flatnonzero(self.mask[r])
            if len(cols):
                breaks = np.flatnonzero(np.diff(cols) > 1) + 1
                out.append([self.index[r, run] for run in np.split(cols, breaks)])
        return out

    def col_runs(self) -> list[list[np.ndarray]]:
        """Per column that has cells, its runs of cells one above the other (cell indices by increasing row)."""
        out = []
        for c in range(self.shape[1]):
            rows = np.flatnonzero(self.mask[:, c])
            if len(rows):
                breaks = np.flatnonzero(np.diff(rows) > 1) + 1
                out.append([self.index[run, c] for run in np.split(rows, breaks)])
        return out

    def degree(self) -> np.ndarray:
        """Number of neighbours of every cell."""
        return (self.neighbours >= 0).sum(axis=1)

    def to_strings(self) -> list[str]:
        """The mask as rows of ``.`` and ``#``."""
        return ["".join("." if v else "#" for v in row) for row in self.mask]

    def subgrid(self, cells: Iterable[int]) -> "Grid":
        """A grid of only ``cells`` (same shape, same connectivity)."""
        mask = np.zeros(self.mask.shape, dtype=bool)
        cells = np.fromiter(cells, dtype=np.int64)
        rc = self.cell_rc[cells]
        mask[rc[:, 0], rc[:, 1]] = True
        return Grid.from_mask(mask, self.connectivity)


def move_codes(path_rc: np.ndarray) -> np.ndarray:
    """Direction code of each move of a path of ``(row, col)``; -1 if not a unit move."""
    path_rc = np.asarray(path_rc, dtype=np.int64).reshape(-1, 2)
    step = np.diff(path_rc, axis=0)
    ok = (np.abs(step) <= 1).all(axis=1) & (step != 0).any(axis=1)
    codes = np.full(len(step), -1, dtype=np.int64)
    codes[ok] = _CODE[step[ok, 0] + 1, step[ok, 1] + 1]
    return codes


def turn_steps(codes: np.ndarray) -> np.ndarray:
    """Heading change at each inner vertex, in steps of 45 degrees (0 to 4)."""
    codes = np.asarray(codes, dtype=np.int64)
    delta = np.abs(np.diff(codes)) % 8
    return np.minimum(delta, 8 - delta)


def components(grid: Grid, without: int = -1) -> np.ndarray:
    """Label of the connected component of every cell (0, 1, ...).

    With ``without``, that cell is left out (its label is -1), which tells
    whether it is a cut cell and which pieces it separates.
    """
    label = np.full(grid.n, -1, dtype=np.int64)
    nb = grid.neighbours
    current = 0
    for seed in range(grid.n):
        if seed == without or label[seed] >= 0:
            continue
        label[seed] = current
        stack = [seed]
        while stack:
            u = stack.pop()
            for v in nb[u]:
                if v >= 0 and v != without and label[v] < 0:
                    label[v] = current
                    stack.append(int(v))
        current += 1
    return label
