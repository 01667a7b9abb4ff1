"""The frozen :class:`Problem` a planner sees, the instance file, and the validator.

A problem is a :class:`~aerocover.grid.Grid`, a take-off cell, a landing
cell and a :class:`~aerocover.cost.CostModel`. A coverage path visits every
cell exactly once, starts at ``start``, ends at ``end`` and moves only
between neighbours; :func:`check_path` is the one place that says whether a
path does, and :func:`~aerocover.feasibility.diagnose` (re-exported here)
gives a reason none can exist.

Instance files are the JSON format of the shared grid benchmarks::

    {"name": "...", "connectivity": 8, "grid": ["..#", "..."],
     "start": [row, col], "end": [row, col],
     "uavs": [{"start": [r, c], "end": [r, c]}, ...],     # optional
     "reference": {"turns": 11, "proven": true, "lower_bound": 11}}

Row 0 is the northern row, column 0 the western one. ``cell_size`` (metres,
a number or ``[dx, dy]``) is an optional extension that aerocover writes for
gridded fields; where present, flight times use it.
"""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .cost import CostBreakdown, CostModel, evaluate
from .errors import InputError, InvalidPathError
from .feasibility import CUT_CHECK_WORK, diagnose  # re-exported: callers import them from here
from .grid import Grid


@dataclass(frozen=True, eq=False)
class Problem:
    """One vehicle's coverage problem: grid, take-off and landing cells, costs.

    Build one with :func:`make_problem` (from ``(row, col)``) or
    :meth:`Instance.problem`; change it with :func:`dataclasses.replace`,
    for example ``replace(problem, cost=CostModel(objective="time"))``.
    """

    grid: Grid
    start: int
    end: int
    cost: CostModel = field(default_factory=CostModel)
    name: str = ""

    def __post_init__(self) -> None:
        n = self.grid.n
        if n == 0:
            raise InputError("the area has no cells")
        for what, c in (("start", self.start), ("end", self.end)):
            if not (0 <= c < n):
                raise InputError(f"{what} cell {c} is not a cell of the area")

    @property
    def n(self) -> int:
        return self.grid.n

    def rc(self, path: Sequence[int] | np.ndarray) -> np.ndarray:
        """``(row, col)`` of the cells of a path."""
        return self.grid.cell_rc[np.asarray(path, dtype=np.int64)]

    def evaluate(self, path: Sequence[int] | np.ndarray) -> CostBreakdown:
        """:func:`aerocover.cost.evaluate` of a path of cell indices."""
        return evaluate(self.rc(path), self.cost)

    def objective(self, path: Sequence[int] | np.ndarray) -> float:
        """The value of the problem's objective for a path of cell indices."""
        return self.evaluate(path).value


def make_problem(
    grid: Grid,
    start: Sequence[int],
    end: Sequence[int],
    cost: CostModel | None = None,
    name: str = "",
) -> Problem:
    """A :class:`Problem` with take-off and landing given as ``(row, col)``."""
    return Problem(
        grid=grid,
        start=_cell_of(grid, start, "start"),
        end=_cell_of(grid, end, "end"),
        cost=cost or CostModel(),
        name=name,
    )


def _cell_of(grid: Grid, rc: Any, what: str) -> int:
    if (
        not isinstance(rc, (list, tuple, np.ndarray))
        or len(rc) != 2
        or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in rc)
    ):
        raise InputError(f"{what} must be [row, col] integers, not {rc!r}")
    r, c = int(rc[0]), int(rc[1])
    h, w = grid.shape
    if not (0 <= r < h and 0 <= c < w) or grid.index[r, c] < 0:
        raise InputError(f"{what} [{r}, {c}] is not a cell of the area")
    return int(grid.index[r, c])


# ----------------------------------------------------------------------------
# validation (whether a path can exist at all: :mod:`aerocover.feasibility`)


def check_path(problem: Problem, path: Sequence[int] | np.ndarray) -> np.ndarray:
    """Raise :class:`InvalidPathError` unless ``path`` is a coverage path.

    A coverage path visits every cell exactly once, starts at the take-off
    cell, ends at the landing cell and moves only between neighbours (8 or
    4 of them, by the grid's connectivity). Returns the path as an int array.
    """
    p = np.asarray(path, dtype=np.int64).reshape(-1)
    n = problem.n
    if len(p) != n:
        raise InvalidPathError(f"the path has {len(p)} cells, the area {n}")
    if p.min() < 0 or p.max() >= n:
        raise InvalidPathError("the path names a cell outside the area")
    seen = np.bincount(p, minlength=n)
    if (seen != 1).any():
        twice = int(np.argmax(seen > 1)) if (seen > 1).any() else int(np.argmax(seen == 0))
        kind = "twice" if seen[twice] > 1 else "never"
        raise InvalidPathError(f"cell {problem.grid.cell_rc[twice].tolist()} is visited {kind}")
    if p[0] != problem.start:
        raise InvalidPathError("the path does not start at the take-off cell")
    if p[-1] != problem.end:
        raise InvalidPathError("the path does not end at the landing cell")
    if n > 1:
        nb = problem.grid.neighbours[p[:-1]]
        ok = (nb == p[1:, None]).any(axis=1)
        if not ok.all():
            k = int(np.argmin(ok))
            a, b = problem.grid.cell_rc[p[k]].tolist(), problem.grid.cell_rc[p[k + 1]].tolist()
            raise InvalidPathError(f"move {k} jumps from {a} to {b}, which are not neighbours")
    return p


# ----------------------------------------------------------------------------
# instance files


@dataclass(frozen=True, eq=False)
class Instance:
    """A grid coverage instance as stored in the benchmark JSON format."""

    name: str
    grid: Grid
    start: tuple[int, int] | None = None
    end: tuple[int, int] | None = None
    uavs: tuple[tuple[tuple[int, int], tuple[int, int]], ...] = ()
    reference: dict | None = None
    source: str | None = None
    cell_size: tuple[float, float] | None = None
    extra: dict = field(default_factory=dict)

    def problem(self, cost: CostModel | None = None, uav: int | None = None) -> Problem:
        """The single-vehicle problem (or vehicle ``uav``'s take-off and landing)."""
        if cost is None:
            cost = CostModel(cell_size=self.cell_size)
        elif cost.cell_size is None and self.cell_size is not None:
            cost = dataclasses.replace(cost, cell_size=self.cell_size)
        if uav is not None:
            if not 0 <= uav < len(self.uavs):
                raise InputError(f"the instance has {len(self.uavs)} vehicles, there is no vehicle {uav}")
            start, end = self.uavs[uav]
        else:
            if self.start is None or self.end is None:
                raise InputError(f"instance {self.name!r} has no single start and end (a fleet instance)")
            start, end = self.start, self.end
        return make_problem(self.grid, start, end, cost, self.name)

    def to_json(self) -> dict:
        d: dict[str, Any] = {"name": self.name, "connectivity": self.grid.connectivity, "grid": self.grid.to_strings()}
        if self.start is not None:
            d["start"] = list(self.start)
            d["end"] = list(self.end) if self.end is not None else None
        if self.uavs:
            d["uavs"] = [{"start": list(s), "end": list(e)} for s, e in self.uavs]
        if self.cell_size is not None:
            d["cell_size"] = list(self.cell_size)
        if self.source:
            d["source"] = self.source
        if self.reference is not None:
            d["reference"] = self.reference
        d.update(self.extra)
        return d


def _rc_pair(value: Any, what: str) -> tuple[int, int]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise InputError(f"{what} must be [row, col] integers, not {value!r}")
    return int(value[0]), int(value[1])


def parse_instance(data: Any, name: str = "instance") -> Instance:
    """An :class:`Instance` from decoded JSON, with a one-line error if malformed."""
    if not isinstance(data, dict):
        raise InputError(f"{name}: an instance is a JSON object")
    if "grid" not in data:
        raise InputError(f"{name}: the instance has no 'grid'")
    rows = data["grid"]
    if not isinstance(rows, list) or not all(isinstance(r, str) for r in rows):
        raise InputError(f"{name}: 'grid' must be a list of strings")
    conn = data.get("connectivity", 8)
    if conn not in (4, 8) or isinstance(conn, bool):
        raise InputError(f"{name}: 'connectivity' must be 4 or 8, not {conn!r}")
    try:
        grid = Grid.from_strings(rows, conn)
    except InputError as e:
        raise InputError(f"{name}: {e}") from None
    if grid.n == 0:
        raise InputError(f"{name}: the grid has no '.' cells")
    start = end = None
    if "start" in data or "end" in data:
        start = _rc_pair(data.get("start"), "start")
        end = _rc_pair(data.get("end"), "end")
    uavs = []
    raw_uavs = data.get("uavs") or []
    if not isinstance(raw_uavs, list):
        raise InputError(f"{name}: 'uavs' must be a list")
    for i, u in enumerate(raw_uavs):
        if not isinstance(u, dict):
            raise InputError(f"{name}: uavs[{i}] must be an object with start and end")
        uavs.append((_rc_pair(u.get("start"), f"uavs[{i}].start"), _rc_pair(u.get("end"), f"uavs[{i}].end")))
    if start is None and not uavs:
        raise InputError(f"{name}: the instance has neither start/end nor uavs")
    for what, rc in [("start", start), ("end", end)] + [
        (f"uavs[{i}].{k}", p) for i, u in enumerate(uavs) for k, p in zip(("start", "end"), u)
    ]:
        if rc is not None:
            try:
                _cell_of(grid, list(rc), what)
            except InputError as e:
                raise InputError(f"{name}: {e}") from None
    cell_size = data.get("cell_size")
    if cell_size is not None:
        if isinstance(cell_size, (int, float)) and not isinstance(cell_size, bool):
            cell_size = (float(cell_size), float(cell_size))
        elif (
            isinstance(cell_size, list)
            and len(cell_size) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in cell_size)
        ):
            cell_size = (float(cell_size[0]), float(cell_size[1]))
        else:
            raise InputError(f"{name}: 'cell_size' must be metres, a number or [dx, dy]")
        if min(cell_size) <= 0:
            raise InputError(f"{name}: 'cell_size' must be positive")
    reference = data.get("reference")
    if reference is not None and not isinstance(reference, dict):
        raise InputError(f"{name}: 'reference' must be an object")
    known = {"name", "connectivity", "grid", "start", "end", "uavs", "reference", "source", "cell_size"}
    return Instance(
        name=str(data.get("name") or name),
        grid=grid,
        start=start,
        end=end,
        uavs=tuple(uavs),
        reference=reference,
        source=data.get("source"),
        cell_size=cell_size,
        extra={k: v for k, v in data.items() if k not in known},
    )


def read_instance(path: str | os.PathLike) -> Instance:
    """Read an instance file; :class:`InputError` with the reason if it is not one."""
    from .io import check_input_file

    path = Path(path)
    st = check_input_file(path, "an instance file")
    if st.st_size > MAX_INSTANCE_BYTES:
        raise InputError(f"{path}: {st.st_size / 1e6:.0f} MB is too large for a grid instance file (at most {MAX_INSTANCE_BYTES // 10**6} MB)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot be read ({e.__class__.__name__})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    except RecursionError:
        raise InputError(f"{path}: not an instance file: its JSON is nested too deeply to read") from None
    return parse_instance(data, name=path.stem)


#: The largest instance file read: a 300 x 300 grid with its reference path is about 2 MB.
MAX_INSTANCE_BYTES = 64 * 10**6


def write_instance(instance: Instance, path: str | os.PathLike) -> None:
    """Write an instance file atomically."""
    from .io import write_text_atomic

    write_text_atomic(path, json.dumps(instance.to_json(), indent=1) + "\n")
