"""Plan a whole fleet: split the area, make every part flyable, balance on real paths.

:func:`plan_fleet` is the fleet's counterpart of :func:`aerocover.planners.solve`:

1. **split** the area: :func:`~aerocover.fleet.split.balanced_splits` gives
   a few candidate splits (``FleetParams.candidates``), each taken through
   steps 2 and 3;
2. **repair by diagnosis**: where :func:`aerocover.feasibility.diagnose`, which
   ends with the cut-cell test, finds a reason a part has no coverage
   path (a dead-end cell, a 4-connected parity conflict, a lobe beyond a
   one-cell neck), move border cells in or out of that part, always the
   move that removes the most of the defect, until no part has one; then
   polish the borders again with the estimate, allowing only moves that
   leave both parts as flyable as they were;
3. **plan every part** with the chosen planner (one call of
   :func:`~aerocover.planners.solve` per vehicle, each with its own seed
   derived from the fleet's) and **repair by planning**: a part the planner
   finds no path for gets the nearby changes of the split tried, best
   estimate first, until both parts touched plan;
4. **refine on real paths** the candidate with the shortest planned
   makespan: the slowest vehicle gives one border cell to a neighbour when
   the paths planned for the two changed parts lower the makespan (ties
   broken toward less total flight time).

Every time reported comes from :func:`aerocover.cost.evaluate` of the planned
paths, plus each vehicle's transit time outside the grid. Plans are cached
by (vehicle, cells), so the same seed gives the same fleet whatever order the
search visits the areas in.

A vehicle whose time exceeds its endurance is flagged with the number of
sorties it would need: at least ``ceil(time / endurance)`` (the transits back
to the landing point between sorties come on top).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import InputError, NoPathError
from ..grid import components
from ..planners import Result, Stop, solve
from ..planners.base import make_rng
from ..feasibility import cut_obstruction, diagnose
from ..problem import Problem
from .model import FleetProblem, Vehicle
from .split import (
    SplitParams,
    area_times,
    balanced_splits,
    border_moves,
    check_split,
    polish,
    split_score,
    sweep_time,
    voronoi_split,
)


@dataclass(frozen=True)
class FleetParams:
    """Settings of :func:`plan_fleet`.

    Parameters
    ----------
    split : SplitParams or None
        Settings of the balanced split (``None``: its defaults).
    repair_tries : int
        Changes of the split tried to give a part without a path one.
    refine_rounds : int
        Accepted moves at most in the refinement on planned paths (0: none).
    refine_tries : int
        Candidate moves planned per refinement round, best estimate first.
    candidates : int
        Balanced splits repaired and planned; the one with the best planned
        makespan is refined.
    """

    split: SplitParams | None = None
    repair_tries: int = 60
    refine_rounds: int = 12
    refine_tries: int = 4
    candidates: int = 3

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise InputError("candidates must be >= 1")
        for name in ("repair_tries", "refine_rounds", "refine_tries"):
            if getattr(self, name) < 0:
                raise InputError(f"{name} must be >= 0")


@dataclass(frozen=True, eq=False)
class VehiclePlan:
    """One vehicle's part of a :class:`FleetResult`.

    Attributes
    ----------
    index : int
        Position of the vehicle in the fleet (from 0).
    vehicle : Vehicle
    cells : (m,) int array
        The vehicle's cells, as indices into the fleet's grid.
    problem : Problem
        The vehicle's single-vehicle problem on its sub-grid.
    result : Result
        The planned path (``result.path_rc`` in the fleet grid's rows and columns).
    time_s : float
        Flight time of the path plus the transit outside the grid.
    sorties : int
        Sorties needed: 1, or at least ``ceil(time_s / endurance_s)``.
    """

    index: int
    vehicle: Vehicle
    cells: np.ndarray
    problem: Problem
    result: Result
    time_s: float
    sorties: int

    @property
    def name(self) -> str:
        return self.vehicle.name

    @property
    def over_endurance(self) -> bool:
        return self.sorties > 1

    @property
    def path_cells(self) -> np.ndarray:
        """The path as indices into the fleet's grid.

        Both grids number their cells in row-major order, so the sub-grid's
        cell ``i`` is the fleet grid's ``cells[i]``.
        """
        return self.cells[self.result.path]


@dataclass(frozen=True, eq=False)
class FleetResult:
    """A planned fleet: the split, one :class:`VehiclePlan` per vehicle, the totals.

    Every total is the sum (``makespan_s`` the maximum) of the vehicles'
    figures, each of which comes from :func:`aerocover.cost.evaluate`.

    Attributes
    ----------
    fleet : FleetProblem
    owner : (n,) int array
        Vehicle of every cell of the fleet's grid.
    vehicles : tuple of VehiclePlan
    makespan_s : float
        Time of the slowest vehicle: the fleet's mission time.
    total_time_s, total_length_m : float
    total_turns, total_cells : int
    planner : str
    seed : int or None
    runtime : float
        Seconds for the split, the repairs, the refinement and all plans.
    split : str
        How the split was made (``balanced``, ``voronoi``, ``given``).
    stats : dict
        Counts of the search: balance iterations, polish, repair and
        refinement moves, plans made.
    """

    fleet: FleetProblem
    owner: np.ndarray
    vehicles: tuple[VehiclePlan, ...]
    makespan_s: float
    total_time_s: float
    total_length_m: float
    total_turns: int
    total_cells: int
    planner: str
    seed: int | None
    runtime: float
    split: str
    stats: dict = field(default_factory=dict)

    @property
    def results(self) -> tuple[Result, ...]:
        """The vehicles' planner results, in fleet order."""
        return tuple(v.result for v in self.vehicles)

    @property
    def over_endurance(self) -> list[VehiclePlan]:
        """Vehicles whose mission does not fit in one battery."""
        return [v for v in self.vehicles if v.over_endurance]


def sorties_needed(time_s: float, endurance_s: float | None) -> int:
    """Sorties for a mission of ``time_s`` seconds: 1 if it fits or is unknown.

    >>> sorties_needed(700.0, 300.0)
    3
    """
    if endurance_s is None or time_s <= endurance_s:
        return 1
    return math.ceil(time_s / endurance_s - 1e-9)


#: A part planner: ``plan_part(k, problem)`` gives ``(seconds, payload)`` or the reason it has none.
PartPlanner = Callable[[int, Problem], "tuple[float, Any] | str"]


def solve_parts(
    fleet: FleetProblem, planner: Any, seeds: list[int], params: Any = None, stop: Stop | None = None
) -> PartPlanner:
    """The part planner of :func:`plan_fleet`: one :func:`~aerocover.planners.solve` per part.

    Its seconds are the path's flight time plus the vehicle's transit time.
    """

    def plan_part(k: int, problem: Problem):
        try:
            result = solve(problem, planner, rng=seeds[k], params=params, stop=stop, bound=False)
        except NoPathError as e:
            return e.reason
        return result.cost.flight_time_s + fleet.vehicles[k].overhead_s, result

    return plan_part


class _Planner:
    """Plans of vehicle areas, cached by (vehicle, cells); a failure is cached as its reason.

    With ``strict``, a part that :func:`why_no_path` rejects is not planned.
    """

    def __init__(self, fleet: FleetProblem, plan_part: PartPlanner, strict: bool = True, name: str = ""):
        self.fleet = fleet
        self.plan_part = plan_part
        self.strict = strict
        self.name = name
        self.cache: dict[tuple[int, bytes], tuple[Problem, Any]] = {}
        self.plans = 0

    def problem(self, k: int, owner: np.ndarray) -> Problem:
        return self.fleet.subproblem(k, np.flatnonzero(owner == k))

    def plan(self, k: int, owner: np.ndarray) -> tuple[Problem, Any]:
        """The part's problem and ``(seconds, payload)``, or its reason for having no plan."""
        cells = np.flatnonzero(owner == k)
        key = (k, cells.tobytes())
        if key not in self.cache:
            problem = self.fleet.subproblem(k, cells)
            reason = why_no_path(problem) if self.strict else None
            if reason is None:
                self.plans += 1
                out = self.plan_part(k, problem)
            else:
                out = reason
            self.cache[key] = (problem, out)
        return self.cache[key]

    def time(self, k: int, owner: np.ndarray) -> float:
        """Seconds of vehicle ``k``'s area, ``inf`` where it has no plan."""
        _, out = self.plan(k, owner)
        return math.inf if isinstance(out, str) else float(out[0])


def why_no_path(problem: Problem) -> str | None:
    """:func:`~aerocover.feasibility.diagnose`, which ends with the cut-cell test."""
    return diagnose(problem)


def _badness(problem: Problem) -> int:
    """How far a part is from passing :func:`why_no_path` (0 when it passes).

    1 for failing at all, plus one per dead-end cell that is not an end, per
    extra component, per cell of 4-connected colour imbalance and per cell
    stranded beyond a cut cell, so that a repair move can be seen to help
    before the part is fixed.
    """
    if diagnose(problem) is None:
        return 0
    grid = problem.grid
    extra = int(components(grid).max())
    stranded = cut_obstruction(problem)[1] if extra == 0 else 0
    ends = {problem.start, problem.end}
    dead = sum(1 for c in np.flatnonzero(grid.degree() <= 1).tolist() if c not in ends)
    bad = 1 + dead + extra + stranded
    if problem.start == problem.end and grid.n > 1:
        bad += 1
    if grid.connectivity == 4:
        colour = grid.cell_rc.sum(axis=1) % 2
        black = int(colour.sum())
        bad += max(0, abs(grid.n - 2 * black) - 1)
    return bad


def _candidate_moves(fleet: FleetProblem, owner: np.ndarray, k: int) -> list[tuple[int, int, int]]:
    """``(cell, from, to)`` border moves out of area ``k`` and into it."""
    out = [(c, k, j) for c, j in border_moves(fleet, owner, k)]
    neighbours = sorted({j for _, _, j in out})
    for j in neighbours:
        out.extend((c, j, k) for c, to in border_moves(fleet, owner, j) if to == k)
    return out


def _estimated_rank(fleet, owner, times, moves, lam):
    """Moves sorted by the split score they would give under the sweep estimate."""
    grid = fleet.grid
    base = {}

    def est(k, o):
        v = fleet.vehicles[k]
        return sweep_time(grid, np.flatnonzero(o == k), v.cost) + v.overhead_s

    ranked = []
    for c, a, b in moves:
        for k in (a, b):
            if k not in base:
                base[k] = est(k, owner)
        o = owner.copy()
        o[c] = b
        trial = np.array(times, dtype=float)
        trial[a] = times[a] + est(a, o) - base[a]
        trial[b] = times[b] + est(b, o) - base[b]
        if not np.isfinite(trial).all():
            trial = np.where(np.isfinite(trial), trial, 0.0)
        ranked.append((split_score(trial, lam), c, a, b))
    ranked.sort()
    return [(c, a, b) for _, c, a, b in ranked]


def _cached_badness(fleet: FleetProblem):
    """``bad(k, owner)``: :func:`_badness` of vehicle ``k``'s part, memoised by its cells."""
    cache: dict[tuple[int, bytes], int] = {}

    def bad(k: int, owner: np.ndarray) -> int:
        cells = np.flatnonzero(owner == k)
        key = (k, cells.tobytes())
        if key not in cache:
            cache[key] = _badness(fleet.subproblem(k, cells))
        return cache[key]

    return bad


def _repair_diagnosed(
    fleet: FleetProblem, owner: np.ndarray, planner: _Planner, tries: int, lam: float, strict: bool = True
) -> int:
    """Step 2: moves until every part passes :func:`why_no_path`; returns the moves made.

    Where no move helps any more, ``strict`` raises :class:`NoPathError`;
    otherwise the split is left as good as it got (a part planner that
    flies transit cells copes with the rest).
    """
    bad = _cached_badness(fleet)

    moves = 0
    for _ in range(tries):
        badness = [bad(k, owner) for k in range(fleet.k)]
        if sum(badness) == 0:
            return moves
        k = int(np.argmax(np.array(badness) > 0))
        best = None
        times = area_times(fleet, owner)
        for c, a, b in _candidate_moves(fleet, owner, k):
            o = owner.copy()
            o[c] = b
            total = sum(badness) - badness[a] - badness[b] + bad(a, o) + bad(b, o)
            t = times.copy()
            t[a], t[b] = (sweep_time(fleet.grid, np.flatnonzero(o == x), fleet.vehicles[x].cost) + fleet.vehicles[x].overhead_s for x in (a, b))
            key = (total, split_score(t, lam), c, b)
            if best is None or key < best[0]:
                best = (key, c, b)
        if best is None or best[0][0] >= sum(badness):
            break
        owner[best[1]] = best[2]
        moves += 1
    badness = [bad(k, owner) for k in range(fleet.k)]
    if sum(badness) and strict:
        k = int(np.argmax(np.array(badness) > 0))
        reason = why_no_path(planner.problem(k, owner))
        raise NoPathError(
            f"no split found in which every vehicle's area has a coverage path: vehicle {k + 1}'s area: {reason}",
            proven=False,
        )
    return moves


def _repolish(fleet: FleetProblem, owner: np.ndarray, lam: float, budget: int | None) -> tuple[np.ndarray, int]:
    """The border polish again after a repair, never making a part worse by :func:`_badness`.

    Repairs trade balance for flyability; this wins balance back wherever a
    move leaves both parts as flyable as they were.
    """
    bad = _cached_badness(fleet)

    before = owner.copy()

    def accept(o, k, j):
        return bad(k, o) <= bad(k, before) and bad(j, o) <= bad(j, before)

    def tracking_accept(o, k, j):
        ok = accept(o, k, j)
        if ok:
            before[:] = o
        return ok

    return polish(fleet, owner, lam=lam, max_evaluations=budget, accept=tracking_accept)


def _repair_planned(fleet: FleetProblem, owner: np.ndarray, planner: _Planner, tries: int, lam: float) -> int:
    """Step 3: give parts the planner found no path for a nearby split that plans."""
    moves = 0
    while True:
        failing = [k for k in range(fleet.k) if not math.isfinite(planner.time(k, owner))]
        if not failing:
            return moves
        k = failing[0]
        times = np.array([planner.time(j, owner) for j in range(fleet.k)])
        fixed = False
        for c, a, b in _estimated_rank(fleet, owner, times, _candidate_moves(fleet, owner, k), lam)[:tries]:
            o = owner.copy()
            o[c] = b
            if math.isfinite(planner.time(a, o)) and math.isfinite(planner.time(b, o)):
                owner[c] = b
                moves += 1
                fixed = True
                break
        if not fixed:
            _, reason = planner.plan(k, owner)
            raise NoPathError(
                f"vehicle {k + 1}'s area of {int((owner == k).sum())} cells has no path from planner "
                f"{planner.name!r} ({reason}) and no nearby change of the split gave it one",
                proven=False,
            )


def _refine(fleet: FleetProblem, owner: np.ndarray, planner: _Planner, rounds: int, tries: int, lam: float) -> int:
    """Step 4: border moves out of the slowest area, accepted on planned times."""
    moves = 0
    times = np.array([planner.time(k, owner) for k in range(fleet.k)])
    score = split_score(times, lam)
    for _ in range(rounds):
        k = int(np.argmax(times))
        candidates = [(c, k, j) for c, j in border_moves(fleet, owner, k)]
        accepted = False
        for c, a, b in _estimated_rank(fleet, owner, times, candidates, lam)[:tries]:
            o = owner.copy()
            o[c] = b
            trial = times.copy()
            trial[a], trial[b] = planner.time(a, o), planner.time(b, o)
            s = split_score(trial, lam)
            if np.isfinite(trial).all() and s < score - 1e-6:
                owner[c] = b
                times, score = trial, s
                moves += 1
                accepted = True
                break
        if not accepted:
            break
    return moves


def _dead_end_check(fleet: FleetProblem) -> None:
    """No split helps a cell with a single neighbour that is no vehicle's end."""
    grid = fleet.grid
    ends = set(fleet.endpoints().reshape(-1).tolist())
    dead = [c for c in np.flatnonzero(grid.degree() <= 1).tolist() if c not in ends]
    if dead:
        cells = ", ".join(str(grid.cell_rc[c].tolist()) for c in dead[:3]) + (" ..." if len(dead) > 3 else "")
        raise NoPathError(
            f"{len(dead)} dead-end cell(s) with a single neighbour, {cells}, would have to be a vehicle's "
            "take-off or landing cell",
            proven=True,
        )


def _child_seeds(rng: int | np.random.Generator | None, k: int) -> tuple[int | None, list[int]]:
    """The fleet's seed and one derived seed per vehicle."""
    if isinstance(rng, np.random.Generator):
        base = int(rng.integers(0, 2**63 - 1))
        seed = None
    else:
        make_rng(rng)  # validates
        seed = 0 if rng is None else int(rng)
        base = seed
    states = [int(np.random.SeedSequence([base, i]).generate_state(1)[0]) for i in range(k)]
    return seed, states


def plan_fleet(
    fleet: FleetProblem,
    planner: Any = "auto",
    *,
    rng: int | np.random.Generator | None = None,
    split: str | np.ndarray = "balanced",
    params: FleetParams | None = None,
    planner_params: Any = None,
    stop: Stop | None = None,
    improve: bool | None = None,
) -> FleetResult:
    """Split ``fleet``'s area and plan every vehicle's part.

    Parameters
    ----------
    fleet : FleetProblem
    planner : str or callable
        Any planner :func:`aerocover.planners.solve` accepts, used for every part.
    rng : int or Generator
        The fleet's seed; each vehicle's planner gets its own derived seed.
    split : {"balanced", "voronoi", "voronoi-both"} or (n,) int array
        ``balanced`` is the split of :mod:`aerocover.fleet.split`, repaired
        and refined; ``voronoi`` the nearest-take-off baseline,
        ``voronoi-both`` the nearest take-off-or-landing one
        (:func:`~aerocover.fleet.split.voronoi_split`) and an array a given
        owner per cell, all three planned as they are unless ``improve``.
    params : FleetParams
    planner_params, stop
        Passed to the planner for every part.
    improve : bool or None
        Repair and refine the split (steps 2 to 4 of the module docstring);
        ``None``: only for the balanced split.

    Returns
    -------
    FleetResult

    Raises
    ------
    InputError
        A given split is not a valid one.
    NoPathError
        A part has no coverage path and could not be repaired (or, for a
        given split, is not repaired).

    Examples
    --------
    >>> from aerocover.fleet import make_fleet          # doctest: +SKIP
    >>> from aerocover.grid import Grid                  # doctest: +SKIP
    >>> f = make_fleet(Grid.from_strings(["......"] * 4), [((0, 0), (3, 0)), ((0, 5), (3, 5))])  # doctest: +SKIP
    >>> plan_fleet(f, "exact", rng=1).makespan_s        # doctest: +SKIP
    """
    t0 = time.perf_counter()
    seed, seeds = _child_seeds(rng, fleet.k)
    name = planner if isinstance(planner, str) else getattr(planner, "__name__", "custom")
    plans = _Planner(fleet, solve_parts(fleet, planner, seeds, planner_params, stop), strict=True, name=name)
    owner, how, stats = search_split(fleet, plans, split=split, params=params, improve=improve)
    return _fleet_result(fleet, owner, plans, seed, time.perf_counter() - t0, how, stats)


def search_split(
    fleet: FleetProblem,
    plans: _Planner,
    *,
    split: str | np.ndarray = "balanced",
    params: FleetParams | None = None,
    improve: bool | None = None,
) -> tuple[np.ndarray, str, dict]:
    """Steps 1 to 4 of the module docstring with any part planner.

    Returns the owner of every cell, how the split was made and the
    search's statistics; every part of the returned split has a plan in
    ``plans``. With a non-strict ``plans`` (a part planner that flies
    transit where no coverage path exists) the repairs are best effort.
    """
    params = params or FleetParams()
    split_params = params.split or SplitParams()
    lam = split_params.lam
    strict = plans.strict
    stats: dict = {}
    if isinstance(split, str):
        if split == "balanced":
            if strict:
                _dead_end_check(fleet)
            owners, stats = balanced_splits(fleet, split_params, params.candidates)
        elif split in ("voronoi", "voronoi-both"):
            owners = [voronoi_split(fleet, "both" if split == "voronoi-both" else "takeoff")]
        else:
            raise InputError(f"split must be 'balanced', 'voronoi', 'voronoi-both' or an owner array, not {split!r}")
        how = split
    else:
        owners = [np.asarray(split, dtype=np.int64).copy()]
        reason = check_split(fleet, owners[0])
        if reason is not None:
            raise InputError(f"the given split is not valid: {reason}")
        how = "given"
    repairable = (how == "balanced") if improve is None else bool(improve)
    if how.startswith("voronoi"):
        reason = check_split(fleet, owners[0])
        if reason is not None:
            raise NoPathError(f"the nearest-site split is not flyable: {reason}", proven=True)
    if not repairable:
        owner = owners[0]
        for k in range(fleet.k):
            _, out = plans.plan(k, owner)
            if isinstance(out, str):
                raise NoPathError(f"vehicle {k + 1}'s area ({how} split) has no path: {out}", proven=False)
    else:
        if how != "balanced" and strict:
            _dead_end_check(fleet)
        best = None
        failure = None
        for i, owner in enumerate(owners):
            counts = {}
            try:
                counts["repair_moves"] = _repair_diagnosed(fleet, owner, plans, params.repair_tries, lam, strict)
                if counts["repair_moves"]:
                    owner[:], counts["repolish_moves"] = _repolish(fleet, owner, lam, split_params.polish_evaluations)
                counts["replan_moves"] = _repair_planned(fleet, owner, plans, params.repair_tries, lam)
            except NoPathError as e:
                failure = failure or e
                continue
            score = split_score([plans.time(k, owner) for k in range(fleet.k)], lam)
            if best is None or score < best[0] - 1e-9:
                best = (score, i, owner, counts)
        if best is None:
            assert failure is not None
            raise failure
        _, chosen, owner, counts = best
        stats.update(counts)
        stats["chosen_candidate"] = chosen
        stats["refine_moves"] = _refine(fleet, owner, plans, params.refine_rounds, params.refine_tries, lam)
    stats["plans"] = plans.plans
    assert check_split(fleet, owner) is None
    return owner, how, stats


def _fleet_result(fleet, owner, plans: _Planner, seed, runtime, how, stats) -> FleetResult:
    from ..bounds import turn_lower_bound

    parts = []
    for k, v in enumerate(fleet.vehicles):
        problem, (t, result) = plans.plan(k, owner)
        result = dataclasses.replace(result, lower_bound=turn_lower_bound(problem.grid))
        parts.append(
            VehiclePlan(
                index=k,
                vehicle=v,
                cells=np.flatnonzero(owner == k),
                problem=problem,
                result=result,
                time_s=t,
                sorties=sorties_needed(t, v.endurance_s),
            )
        )
    owner = owner.copy()
    owner.setflags(write=False)
    name = parts[0].result.planner if parts else plans.name
    return FleetResult(
        fleet=fleet,
        owner=owner,
        vehicles=tuple(parts),
        makespan_s=max(p.time_s for p in parts),
        total_time_s=sum(p.time_s for p in parts),
        total_length_m=sum(p.result.cost.length_m for p in parts),
        total_turns=sum(p.result.cost.turns for p in parts),
        total_cells=sum(len(p.result.path) for p in parts),
        planner=name,
        seed=seed,
        runtime=runtime,
        split=how,
        stats=stats,
    )
