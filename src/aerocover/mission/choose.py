"""The grid and the route: the grid laid at the angle of the fastest lawnmower (:func:`lay_grid`), and among the
candidate routes over it, the one whose mission flies fastest from take-off to landing (:func:`best_route`).

Each candidate is timed as its mission flies: its waypoints, its detours round the no-fly zones, its sorties and,
where a DEM is followed, its climbs and descents (:mod:`.assemble`, :mod:`.sorties`, :mod:`.ground`).
"""

from __future__ import annotations

import math

import numpy as np

from ..camera import Survey
from ..cost import CostModel, headway_error, slow_leg
from ..errors import InputError, NoPathError, OptionError
from ..field import Field
from ..field.gridding import AngleChoice, FieldGrid, grid_field, search_grid
from ..options import CELL_RULES, MAX_CELLS, MIN_VIEWS
from ..planners import Stop
from ..terrain import TerrainFollowing
from .assemble import PHOTO_MARGIN_M, mission_waypoints
from .ground import mission_flight
from .lawnmower import lawnmowers
from .points import check_choice
from .route import Route, plan_route
from .sorties import cut_sorties, mission_seconds, sorties_seconds


def lay_grid(fld: Field, surv: Survey, grid_angle: float | str, flight, *, connectivity: int = 8,
             max_cells: int = MAX_CELLS, takeoff_m=None, landing_m=None,
             cells: str = "photos", min_views: int = MIN_VIEWS) -> tuple[FieldGrid, AngleChoice | None]:
    """The grid of :func:`~aerocover.mission.plan_field`: at the given angle, or the angle and offset of the fastest lawnmower.

    The search (:func:`~aerocover.field.gridding.search_grid`) times the
    lawnmower over each grid from ``takeoff_m`` to ``landing_m``. ``cells``:
    ``"photos"``, the cells whose centres lie in the field and those more,
    inside it and beyond its edges, until every point is seen ``min_views``
    times; ``"overlap"``, every cell that overlaps the field.
    """
    check_choice(cells, CELL_RULES, "cells")
    cell = surv.cell_size
    if isinstance(grid_angle, str):
        if grid_angle.strip().lower() != "auto":
            try:
                grid_angle = float(grid_angle)
            except ValueError:
                raise InputError(f"grid angle must be degrees or 'auto', not {grid_angle!r}") from None
    # a quick count before any search: an oversized grid is refused at once
    area_cells = fld.area_m2 / (cell[0] * cell[1])
    if area_cells > max_cells:
        raise OptionError(
            f"the grid would need at least {math.ceil(area_cells)} cells, more than max_cells {max_cells}; fly higher,"
            " use a coarser GSD or raise max_cells", "max_cells",
        )
    # the views are counted on footprints a little smaller than the photos': the autopilot takes them up to a
    # couple of metres off their cells' centres (it reaches a waypoint early), and they must still see K times
    m = 2.0 * PHOTO_MARGIN_M
    footprint = (surv.footprint_along_m - m, surv.footprint_across_m - m) if cells == "photos" else None
    if isinstance(grid_angle, str):
        return search_grid(fld.utm, cell, flight=flight, takeoff_xy=takeoff_m, landing_xy=landing_m,
                           connectivity=connectivity, projection=fld.projection, max_cells=max_cells,
                           footprint=footprint, min_views=min_views, no_fly=fld.no_fly)
    else:
        if not math.isfinite(grid_angle):
            raise InputError("grid angle must be a finite number of degrees")
        angle = float(grid_angle) % 180.0
    lines = np.array([[0.0, 0.0], [math.sin(math.radians(angle)), math.cos(math.radians(angle))], [0.0, 0.0]])
    leg = slow_leg(flight, lines)
    if leg is not None:  # the lines of a given angle cannot be turned
        raise headway_error(flight, leg, f"a flight line of --grid-angle {angle:g}")
    fg = grid_field(fld.utm, cell, angle, connectivity=connectivity, projection=fld.projection, max_cells=max_cells,
                    footprint=footprint, min_views=min_views, no_fly=fld.no_fly)
    return fg, None


def best_route(fg: FieldGrid, cost: CostModel, takeoff_m: np.ndarray, landing_m: np.ndarray, zones, *,
               pattern: str = "auto", planner="auto", rng: int = 0, time_limit: float | None = None,
               work: float | None = None, callback=None, batteries: dict | None = None,
               terrain: TerrainFollowing | None = None, held: bool = False) -> tuple[Route, list[dict]]:
    """The route whose mission, take-off to landing, flies fastest, and what was tried.

    The candidates are :func:`route_candidates`'; each is timed as its
    mission flies (:func:`fastest`), so that no mission is slower than the
    lawnmower over the same cells. ``batteries`` and ``terrain``: see
    :func:`fastest`.
    """
    candidates = route_candidates(fg, cost, takeoff_m, landing_m, zones, pattern=pattern, planner=planner, rng=rng,
                                  time_limit=time_limit, work=work, callback=callback, terrain=terrain, held=held)
    return fastest(fg, cost, takeoff_m, landing_m, zones, candidates, batteries, terrain=terrain, held=held)


#: Work-seconds the planner runs of one plan share at most by default (``auto``'s default grows with the area):
#: the 30 seconds a plan's searches had before they ended by their work.
PLAN_WORK = 30.0


def route_candidates(fg: FieldGrid, cost: CostModel, takeoff_m: np.ndarray, landing_m: np.ndarray, zones, *,
                     pattern: str = "auto", planner="auto", rng: int = 0, time_limit: float | None = None,
                     work: float | None = None, callback=None, terrain: TerrainFollowing | None = None,
                     held: bool = False) -> list[tuple[str, Route]]:
    """The routes :func:`best_route` chooses from, each with its name.

    ``pattern="lawnmower"``: the lawnmower over the grid entered at each
    corner (:mod:`.lawnmower`); ``"planner"``: the planner's coverage path
    between the cells nearest the take-off and landing points; ``"auto"``:
    the lawnmowers, the planner's path between the nearest cells and its
    path between the best lawnmower's end cells. Each planner run ends by
    ``work`` (:class:`~aerocover.planners.Stop`); a ``time_limit``, a cap,
    is shared between the two.
    """
    grid = fg.grid
    cell = cost.size

    ld_rc = fg.m_to_rc(landing_m)[0]

    def planned(start_order, end_order, limit) -> Route:
        stop = Stop(time_limit=limit or None, work=work, max_work=PLAN_WORK / max(runs, 1))
        return plan_route(grid, start_order, end_order, cost, planner=planner, rng=rng, stop=stop, callback=callback,
                          landing_xy=np.array([ld_rc[1] * cell[0], -ld_rc[0] * cell[1]]))

    def first(cell_index: int, order: np.ndarray) -> np.ndarray:
        return np.concatenate(([cell_index], order[order != cell_index]))

    candidates: list[tuple[str, Route]] = []
    if pattern in ("auto", "lawnmower"):
        mowers = mower_candidates(fg, cost)
        candidates.extend(mowers)
    runs = 1 if pattern == "planner" else (2 if pattern == "auto" else 0)
    limit = time_limit / runs if (time_limit and runs) else time_limit
    if runs:
        near_start, near_end = fg.nearest_cells(takeoff_m), fg.nearest_cells(landing_m)
        try:
            candidates.append(("planner between the nearest cells", planned(near_start, near_end, limit)))
        except NoPathError:
            if pattern == "planner":
                raise
    if pattern == "auto":
        best_mower = fastest(fg, cost, takeoff_m, landing_m, zones, mowers, terrain=terrain, held=held)[0]
        s, e = best_mower.start, best_mower.end
        if len(candidates) == len(mowers) or (s, e) != (candidates[-1][1].start, candidates[-1][1].end):
            try:
                candidates.append(("planner between the lawnmower's end cells",
                                   planned(first(s, fg.nearest_cells(takeoff_m)), first(e, fg.nearest_cells(landing_m)), limit)))
            except NoPathError:
                pass
    return candidates


def mower_candidates(fg: FieldGrid, cost: CostModel, columns: bool = False) -> list[tuple[str, Route]]:
    """The lawnmower over ``fg`` from each corner (with ``columns``, along its columns too), named for :func:`fastest`."""
    return [(f"lawnmower, {r.extra['entry']}", r) for r in lawnmowers(fg.grid, cost, columns)]


def fastest(fg: FieldGrid, cost: CostModel, takeoff_m: np.ndarray, landing_m: np.ndarray, zones,
            candidates: list[tuple[str, Route]], batteries: dict | None = None,
            terrain: TerrainFollowing | None = None, held: bool = False) -> tuple[Route, list[dict]]:
    """The candidate route whose mission flies fastest from take-off to landing, and each one's time.

    With ``batteries`` (the keywords of :func:`~.sorties.cut_sorties` after the
    flight), each is timed as flown in its sorties, transits included.
    With ``terrain``, each is flown at the height above the ground, with
    the waypoints that needs, and timed with its climbs and descents.
    """
    flight = mission_flight(cost, terrain)
    slow: list[tuple[float, float]] = []

    def headway(points) -> bool:
        """Whether every leg keeps a safe headway in the wind (else the first slow one is kept, to say why)."""
        leg = slow_leg(flight, np.vstack(points))
        if leg is not None:
            slow.append(leg)
        return leg is None

    def seconds(route: Route) -> float:
        wps = mission_waypoints(fg, route, takeoff_m, landing_m, zones, cost.waypoints, terrain, held)
        if batteries is None:
            return mission_seconds(wps, takeoff_m, landing_m, flight) if headway([takeoff_m, wps.xy, landing_m]) else math.inf
        try:
            sorties = cut_sorties(wps, takeoff_m, landing_m, flight, zones=zones, **batteries)
        except InputError:
            return math.inf  # no sorties fit: another candidate may, else the chosen one says why
        if not all(headway([takeoff_m, s.waypoints.xy, landing_m]) for s in sorties):
            return math.inf
        return sorties_seconds(sorties, takeoff_m, landing_m, flight)

    timed = [(seconds(r), name, r) for name, r in candidates]
    best = min(range(len(timed)), key=lambda k: timed[k][0])
    if slow and not math.isfinite(timed[best][0]):
        raise headway_error(flight, slow[0], "a leg of every route")
    tried = [{"route": name, "flight_time_s": t, "planner": r.planner, "chosen": k == best,
              "time_limit_bound": bool(r.extra.get("time_limit_bound", False))}
             for k, (t, name, r) in enumerate(timed)]
    return timed[best][2], tried

