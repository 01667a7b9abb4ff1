"""From a field boundary to a mission: :func:`plan_field`, the stages in the order the data flows through them.

Each stage is done once around the planner (STYLE.md, "the wrapper owns pre- and post-processing"), in a module
of its own:

1. the inputs checked: the camera and overlaps -> survey geometry and the cell size
   (:mod:`aerocover.camera`, QGroundControl's formulas), the field read, validated and projected to its UTM zone
   (:mod:`aerocover.field`), the take-off and landing points (:mod:`.points`);
2. with a DEM, the ground under the whole flight (:mod:`.ground`);
3. the grid laid at the grid angle, given or the one with the shortest estimated flight time, and the route over
   it whose mission flies fastest among the lawnmowers and the planner's paths (:mod:`.choose`, which calls
   :func:`aerocover.planners.solve` through :mod:`.route`);
4. the mission assembled: waypoints, detours round the no-fly zones, sorties (:mod:`.sorties`), the mission
   items, the views, the warnings (:mod:`.assemble`), as a :class:`~.plan.FieldPlan` (:mod:`.plan`);
5. the files (:mod:`.export`), every one written atomically: all appear or none; the printed summary
   (:mod:`.report`).

With a DEM (``dem``), the altitude is the height above the ground:
:mod:`aerocover.terrain` reads the ground, gives every waypoint its
altitude, adds waypoints where a leg would depart from the height by more
than the tolerance, and times the flight with its climbs and descents; the
grid angle search, the choice of the route and the sorties all see that
time. Without one, nothing of it runs.

The names this module held before it was split into stages are imported here from theirs, so that old imports
keep working.

>>> plan = plan_field("examples/fr_vineyard_rpg2022_857.geojson", camera="phantom4rtk",
...                   altitude_m=60, planner="exact")          # doctest: +SKIP
>>> write_outputs(plan, "out")                                 # doctest: +SKIP
"""

from __future__ import annotations

import logging
import os
import time
from typing import Callable, Iterable, Sequence

from ..camera import Camera
from ..cost import CostModel, make_flight
from ..errors import InputError
from ..field import Field
from ..options import ENDURANCE_MIN, HEADINGS, HOLES, MAX_CELLS, MAX_ITEMS, MIN_VIEWS, PATTERNS
from ..terrain import TOLERANCE_M, TerrainFlight
from .assemble import make_field_plan, no_fly_zones
from .choose import best_route, lay_grid
from .ground import follow_dem
from .model import TRIGGERS
from .plan import FieldPlan
from .points import (MAX_POINT_DISTANCE_M, check_choice, check_geoid_height, check_max_items, check_min_views,
                     endurance_seconds, field_for, mission_ends, parse_point, survey_for)
from .waypoints import WaypointLimit, check_style

# the other names this module held, by their old path (aerocover.mission.pipeline.X)
from ..options import CELL_RULES, DRONE_OUTPUTS, OUTPUTS  # noqa: F401
from .assemble import (PHOTO_MARGIN_M, check_items, check_waypoints, flown_waypoints, grid_heading,  # noqa: F401
                       hole_crossings, lattice_views, mission_from, mission_views, mission_waypoints, views_warnings)
from .choose import fastest, mower_candidates, route_candidates  # noqa: F401
from .export.write import (field_identity, no_wpml_drone, parse_formats, sortie_plan, waypoint_limit,  # noqa: F401
                           write_outputs, write_plan_files)
from .ground import field_ground, flown_altitudes, mission_flight  # noqa: F401
from .points import check_near, default_point  # noqa: F401
from .report import summary_text, views_lines  # noqa: F401
from .sorties import cut_sorties, follow_sorties, mission_seconds, sorties_seconds  # noqa: F401

log = logging.getLogger(__name__)


def plan_field(
    field: Field | str | os.PathLike,
    *,
    camera: Camera | str = "phantom4rtk",
    altitude_m: float | None = None,
    gsd_cm: float | None = None,
    front_overlap: float = 75.0,
    side_overlap: float = 70.0,
    grid_angle: float | str = "auto",
    takeoff: Sequence[float] | str | None = None,
    landing: Sequence[float] | str | None = None,
    speed: float = 5.0,
    accel: float | None = None,
    flight_model: str = "arducopter",
    planner="auto",
    seed: int = 0,
    time_limit: float | None = None,
    work: float | None = None,
    max_cells: int = MAX_CELLS,
    allow_high: bool = False,
    connectivity: int = 8,
    trigger: str = "image",
    waypoints: str = "compact",
    max_items: int | None = MAX_ITEMS,
    pattern: str = "auto",
    holes: str = "avoid",
    cells: str = "photos",
    endurance_min: float | None = ENDURANCE_MIN,
    split_missions: bool = False,
    exclude: Iterable[str | os.PathLike] = (),
    repair: bool = False,
    max_point_distance_m: float = MAX_POINT_DISTANCE_M,
    callback: Callable[[int, float], None] | None = None,
    dem: str | os.PathLike | None = None,
    terrain_tolerance_m: float = TOLERANCE_M,
    min_clearance_m: float | None = None,
    altitude_frame: str = "relative",
    heading: str = "grid",
    min_views: int = MIN_VIEWS,
    waypoint_limit: WaypointLimit | None = None,
    geoid_height_m: float | None = None,
) -> FieldPlan:
    """Plan a photo-survey mission over a field.

    Parameters
    ----------
    field : Field or path
        A :class:`~aerocover.field.Field` or a boundary file to read
        (with ``exclude`` and ``repair``).
    camera : Camera or str
        A preset name, a custom ``"W,H,PXW,PXH,F"`` sensor or a :class:`Camera`.
    altitude_m, gsd_cm : float
        One of them (default altitude 60 m).
    front_overlap, side_overlap : float
        Percent, in ``[0, 95)``.
    grid_angle : float or "auto"
        Bearing of the flight lines, degrees clockwise from north.
    takeoff, landing : (lon, lat) or "LON,LAT"
        Default: the field's boundary vertex nearest to its centroid, both.
    speed, accel : float
        Flight model for the ``time`` objective and the estimates.
    planner, seed, callback
        For :func:`aerocover.planners.solve`.
    work : float or None
        Work-seconds of each planner run (:class:`~aerocover.planners.Stop`);
        ``None``: the planner's default for the grid's size. The searches end
        by their work, so that the same field, options and seed give the same
        mission on any machine.
    time_limit : float or None
        Seconds of planning at most, shared by the planner runs; where it ends
        a search first, the mission may depend on the machine and the summary
        says so (``planner.time_limit_bound``).
    max_cells : int
        Refuse grids with more cells.
    allow_high : bool
        Allow altitudes above 120 m.
    trigger : {"image", "digicam"}
        ``IMAGE_START_CAPTURE`` or ``DO_DIGICAM_CONTROL`` at each photo.
    dem : path, optional
        A raster of ground elevations (:func:`aerocover.terrain.read_dem`):
        the altitude becomes the height above the ground, which every
        waypoint keeps, with waypoints added where a leg departs from it by
        more than ``terrain_tolerance_m`` (metres) or would come nearer the
        ground than ``min_clearance_m`` (default: the height less the
        tolerance); the flight is timed with its climbs and descents.
    altitude_frame : {"relative", "amsl"}
        With ``dem``: mission altitudes relative to the take-off point's
        ground (``MAV_FRAME_GLOBAL_RELATIVE_ALT``) or above mean sea level
        (``MAV_FRAME_GLOBAL``).
    heading : {"grid", "track"}
        ``grid``: the camera held on the grid's bearing, a ``CONDITION_YAW``
        after every waypoint (each one more mission item), so that every
        photo's footprint lies along the rows; ``track``: the vehicle faces
        along its path as ArduPilot does by default, and photos on diagonal
        and cross runs and at corners are rotated with it.
    min_views : int
        Photos that must see every point of the field (holes excluded):
        cells are added inside it, then beyond its edges, never over a
        no-fly zone, until they do (with ``cells="photos"``); a field too
        small or too thin for it is planned with a warning saying where.
    waypoint_limit : WaypointLimit, optional
        The most waypoints a ground station's file holds (:func:`~.export.write.waypoint_limit`
        of the formats: Litchi's 99): a mission over it is refused, or with
        ``split_missions`` cut into sorties that each fit.
    geoid_height_m : float, optional
        The geoid's (EGM96's) height above the WGS84 ellipsoid at the field, metres:
        with ``dem`` and ``altitude_frame="amsl"``, DJI's wayline file
        (:mod:`.dji`) then gives heights above the ellipsoid, as its absolute
        mode wants; without it, heights relative to the take-off point.

    Raises
    ------
    InputError
        Bad input, with a one-line reason; nothing is written.
    """
    t0 = time.perf_counter()
    if trigger not in TRIGGERS:
        raise InputError(f"camera trigger must be one of {', '.join(TRIGGERS)}, not {trigger!r}")
    if not isinstance(max_cells, int) or max_cells < 1:
        raise InputError(f"max cells must be a positive whole number, not {max_cells!r}")
    check_style(waypoints)
    check_max_items(max_items)
    check_choice(pattern, PATTERNS, "pattern")
    check_choice(holes, HOLES, "holes")
    check_choice(heading, HEADINGS, "heading")
    check_min_views(min_views)
    check_geoid_height(geoid_height_m)
    surv = survey_for(camera, altitude_m, gsd_cm, front_overlap, side_overlap, allow_high)
    flight = make_flight(flight_model, speed, accel)
    tk = parse_point(takeoff, "take-off")
    ld = parse_point(landing, "landing")
    fld = field_for(field, surv, exclude=exclude, repair=repair)
    log.info("field %s: %.2f ha, %d hole(s), %s; photos %.1f x %.1f m, cells %.1f x %.1f m (%.2f s)", fld.name, fld.area_ha,
             len(fld.holes), fld.projection.name, surv.footprint_along_m, surv.footprint_across_m, *surv.cell_size,
             time.perf_counter() - t0)
    tk, ld, tk_m, ld_m, note = mission_ends(fld, tk, ld, max_point_distance_m)
    terrain = None
    if dem is not None:
        terrain = follow_dem(dem, fld, surv, tk_m, ld_m, tolerance_m=terrain_tolerance_m,
                             min_clearance_m=min_clearance_m, frame=altitude_frame)
    # the grid angle search times each lawnmower over the ground, its terrain waypoints added
    search_flight = flight if terrain is None else TerrainFlight(flight, terrain, insert=True)
    fg, choice = lay_grid(fld, surv, grid_angle, search_flight, connectivity=connectivity, max_cells=max_cells,
                          takeoff_m=tk_m, landing_m=ld_m, cells=cells, min_views=min_views)
    log.info("grid: %d cells at %.1f deg (%s), %d added for %d views at every point, least %d (%.2f s)", fg.n,
             fg.angle_deg, f"{choice.grids} grids tried" if choice else "given", fg.added, fg.min_views or 0,
             fg.least_views, time.perf_counter() - t0)
    cost = CostModel(objective="time", cell_size=surv.cell_size, flight=flight, waypoints=waypoints)
    batteries = dict(altitude_m=surv.altitude_m, endurance_s=endurance_seconds(endurance_min), max_items=max_items,
                     split=split_missions, max_waypoints=waypoint_limit.waypoints if waypoint_limit else None)
    route, tried = best_route(fg, cost, tk_m, ld_m, no_fly_zones(fld, holes), pattern=pattern, planner=planner,
                              rng=seed, time_limit=time_limit, work=work, callback=callback, batteries=batteries,
                              terrain=terrain, held=heading == "grid")
    for t in tried:
        log.info("route %s: %.1f s of flight%s", t["route"], t["flight_time_s"], " (chosen)" if t["chosen"] else "")
    return make_field_plan(
        fld, surv, fg, choice, route, cost, takeoff=tk, landing=ld, takeoff_m=tk_m, landing_m=ld_m,
        note=note, trigger=trigger, seed=seed, started=t0, style=waypoints, holes=holes,
        endurance_s=batteries["endurance_s"], max_items=max_items, split=split_missions,
        options={"planner": planner if isinstance(planner, str) else getattr(planner, "__name__", "custom"),
                 "time_limit": time_limit, "work": work, "time_limit_bound": any(c["time_limit_bound"] for c in tried),
                 "pattern": pattern, "holes": holes, "candidates": tried, "geoid_height_m": geoid_height_m},
        terrain=terrain, heading=heading, waypoint_limit=waypoint_limit,
    )
