"""From a field boundary to a mission: :func:`plan_field` and :func:`write_outputs`.

The stages, each done once around the planner (STYLE.md, "the wrapper owns
pre- and post-processing"):

1. camera and overlaps -> survey geometry and the cell size
   (:mod:`aerocover.camera`, QGroundControl's formulas);
2. the field read, validated and projected to its UTM zone
   (:mod:`aerocover.field`);
3. the grid laid at the grid angle, given or the one with the shortest
   estimated flight time (:mod:`aerocover.field.gridding`);
4. the start and end cells nearest the take-off and landing points, and the
   flight over every cell (:mod:`aerocover.mission.route`, which calls
   :func:`aerocover.planners.solve` with the ``time`` objective and the cell
   size);
5. the mission items and the files (:mod:`aerocover.mission`), every one
   written atomically: all appear or none.

With a DEM (``dem``), the altitude is the height above the ground:
:mod:`aerocover.terrain` reads the ground, gives every waypoint its
altitude, adds waypoints where a leg would depart from the height by more
than the tolerance, and times the flight with its climbs and descents; the
grid angle search, the choice of the route and the sorties all see that
time. Without one, nothing of it runs.

>>> plan = plan_field("examples/fr_vineyard_rpg2022_857.geojson", camera="phantom4rtk",
...                   altitude_m=60, planner="exact")          # doctest: +SKIP
>>> write_outputs(plan, "out")                                 # doctest: +SKIP
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from dataclasses import dataclass, field as dc_field, replace
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry import Point

from ..camera import Camera, Survey, camera_from_arg, check_altitude, survey
from ..cost import CostModel, make_flight
from ..errors import InputError
from ..field import Field, read_field
from ..field.gridding import AngleChoice, Coverage, FieldGrid, coverage, grid_field, search_grid
from ..grid import components
from ..io import AtomicDir, OutputFolder, write_bytes_atomic, write_text_atomic, write_with_atomic
# the limits, defaults and choice lists the command line offers: see aerocover.options
from ..options import CELL_RULES, DRONE_OUTPUTS, ENDURANCE_MIN, HEADINGS, HOLES, MAX_CELLS, MAX_ITEMS, MIN_VIEWS, OUTPUTS, PATTERNS
from ..planners import Stop
from ..terrain import TOLERANCE_M, TerrainFlight, TerrainFollowing, check_following, read_dem
from ..views import Samples, ViewStats, count_views, field_samples, view_stats
from .replay import Photos, replay
from .detour import MARGIN_M, add_detours
from .model import FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, TRIGGERS, Mission
from ..errors import NoPathError
from .lawnmower import lawnmowers
from .route import Route, plan_route
from .sorties import Sortie, plan_sorties, vertical_time
from .waypoints import TERRAIN, WaypointLimit, Waypoints, check_style, flown_turns, item_count
from .waypoints import build as build_waypoints

log = logging.getLogger(__name__)

#: Farthest a take-off or landing point may be from the field, metres.
MAX_POINT_DISTANCE_M = 3000.0

#: Metres by which a photo may lie off its cell's centre as the autopilot takes it: within 1.9 m in ArduPilot
#: Copter SITL (shared/flight/views). The grid's views are counted on footprints this much smaller all round.
PHOTO_MARGIN_M = 2.0


@dataclass(frozen=True, eq=False)
class FieldPlan:
    """Everything :func:`plan_field` worked out; the exporters read it."""

    field: Field
    survey: Survey
    grid: FieldGrid
    angle: AngleChoice | None
    route: Route
    mission: Mission
    coverage: Coverage
    cost: CostModel
    takeoff_m: np.ndarray
    landing_m: np.ndarray
    waypoints: Waypoints
    sorties: tuple[Sortie, ...]
    sortie_missions: tuple[Mission, ...]
    endurance_s: float | None
    takeoff_note: str
    seed: int
    runtime: float
    options: dict = dc_field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    terrain: TerrainFollowing | None = None
    photos: Photos | None = None
    views: ViewStats | None = None
    view_samples: Samples | None = None
    view_counts: np.ndarray | None = None

    @property
    def flight(self):
        """The flight model that times the mission: :attr:`cost`'s, with the climbs and descents where a DEM is followed."""
        return mission_flight(self.cost, self.terrain)

    @property
    def waypoints_m(self) -> np.ndarray:
        """The mission's waypoints in UTM metres, take-off and landing excluded."""
        return self.waypoints.xy

    @property
    def mission_points_m(self) -> np.ndarray:
        """The flown polyline in UTM metres: take-off, the waypoints, landing."""
        return np.vstack([self.takeoff_m, self.waypoints.xy, self.landing_m])

    def mission_time_s(self) -> float:
        """Estimated flight time from above the take-off point to above the landing point, over every sortie.

        The take-off climb and the landing are not counted; the climbs and
        descents over the terrain between them are, where a DEM is followed.
        """
        return sorties_seconds(self.sorties, self.takeoff_m, self.landing_m, self.flight)

    def total_time_s(self) -> float:
        """Estimated flight time of every sortie, climbs and descents included."""
        return float(sum(s.time_s for s in self.sorties))

    def mission_length_m(self) -> float:
        p = self.mission_points_m
        return float(np.hypot(*np.diff(p, axis=0).T).sum())

    def summary(self) -> dict:
        """The numbers an operator checks before flying (``summary.json``)."""
        f, s, g, r, c = self.field, self.survey, self.grid, self.route, self.coverage
        rc = g.grid.cell_rc
        path_cost = r.cost
        turns, by_angle = flown_turns(self.waypoints.xy)
        out = {
            "field": {
                "name": f.name,
                "source": Path(f.source).name if f.source else "",
                "area_ha": f.area_ha,
                "area_m2": f.area_m2,
                "holes": len(f.holes),
                "excluded_zones": f.excluded,
                "repaired": f.repaired,
                "crs": f.crs,
                "feature": f.feature,
                "cleaned": list(f.notes),
                "utm_epsg": f.projection.epsg,
                "utm": f.projection.name,
            },
            "camera": s.camera.as_dict(),
            "survey": s.as_dict(),
            "grid": {
                "angle_deg": g.angle_deg,
                "angle_mode": "auto" if self.angle is not None else "given",
                "angle_estimated_time_s": self.angle.estimated_time_s if self.angle else None,
                "angles_tried": len(self.angle.tried) if self.angle else 0,
                "grids_tried": self.angle.grids if self.angle else 0,
                "phase": list(self.angle.phase) if self.angle else None,
                "cells": g.n,
                "rows": int(g.grid.shape[0]),
                "cols": int(g.grid.shape[1]),
                "cell_size_m": list(g.cell_size),
                "connectivity": g.grid.connectivity,
            },
            "coverage": c.as_dict(),
            "views": self.views_summary(),
            "route": {
                "start_cell": int(r.start),
                "start_rc": rc[r.start].tolist(),
                "end_cell": int(r.end),
                "end_rc": rc[r.end].tolist(),
                "end_choice": r.end_note,
                "takeoff_landing": self.takeoff_note,
                "waypoints": len(self.waypoints),
                "waypoint_style": self.waypoints.style,
                "photos": self.mission.photos,
                "transit_cells": r.transit,
                "detour_waypoints": self.waypoints.detours,
                "transit_reason": r.transit_reason,
                "methods": r.extra.get("methods", []),
                "parts": int(components(g.grid).max()) + 1 if g.n else 0,
                "heading": "grid" if self.mission.heading_deg is not None else "track",
                "heading_deg": self.mission.heading_deg,
            },
            "path": {
                "turns": turns,
                "turns_by_angle": {str(k): v for k, v in by_angle.items()},
                "turns_note": "heading changes of the flown waypoints (the lawnmower's U-turns and the detours included)",
                "length_m": path_cost.length_m,
                "flight_time_s": path_cost.flight_time_s,
            },
            "mission": {
                "takeoff": list(self.mission.takeoff),
                "landing": list(self.mission.landing),
                "altitude_m": self.mission.altitude_m,
                "speed_m_s": self.mission.speed_m_s,
                "trigger": self.mission.trigger,
                "length_m": self.mission_length_m(),
                "flight_time_s": self.mission_time_s(),
                "items": max(m.item_count for m in self.sortie_missions),
                "items_total": sum(m.item_count for m in self.sortie_missions),
                "total_time_s": self.total_time_s(),
                "endurance_min": None if self.endurance_s is None else self.endurance_s / 60.0,
                "endurance_note": "usable flight per battery, climb and descent included; the battery's own reserve"
                                  " comes on top (20 min usable of a Phantom 4 RTK's 30 keeps a third in reserve)",
                "reserve_min": None if self.endurance_s is None else (self.endurance_s - max(s.time_s for s in self.sorties)) / 60.0,
                "sorties": [
                    {"sortie": k + 1, "folder": f"sortie{k + 1}" if len(self.sorties) > 1 else ".", "time_s": s.time_s,
                     "items": m.item_count, "photos": m.photos, "waypoints": len(s.waypoints)}
                    for k, (s, m) in enumerate(zip(self.sorties, self.sortie_missions))
                ],
            },
            "planner": {
                "name": r.planner,
                "status": r.status,
                "objective": self.cost.objective,
                "seed": self.seed,
                "pattern": self.options.get("pattern"),
                "holes": self.options.get("holes", "avoid"),
                "candidates": self.options.get("candidates", []),
                "work": self.options.get("work"),
                "time_limit_s": self.options.get("time_limit"),
                "time_limit_bound": bool(self.options.get("time_limit_bound", False)),
                "time_limit_note": "the searches end by the work they have done, so that the same field, options and"
                                   " seed give the same mission on any machine; a time limit that ended one first"
                                   " (time_limit_bound) makes it depend on the machine",
            },
            "warnings": list(self.warnings),
            "timing": {"runtime_s": self.runtime, "planner_runtime_s": r.extra.get("planner_runtime_s", 0.0)},
        }
        if self.terrain is not None:
            out["route"]["terrain_waypoints"] = sum(sw.waypoints.terrain for sw in self.sorties)
            tail = {k: out.pop(k) for k in ("warnings", "timing")}
            out["terrain"] = self.terrain_summary()
            out.update(tail)
        stations = self.ground_stations_summary()
        if stations:
            tail = {k: out.pop(k) for k in ("warnings", "timing")}
            out["ground_stations"] = stations
            out.update(tail)
        return out

    def ground_stations_summary(self) -> dict:
        """How DJI's ground stations fly the mission (:mod:`.dji`, :mod:`.litchi`), for a camera whose drone flies them."""
        drone = self.survey.camera.drone
        out = {}
        if drone is not None and drone.flies_wpml:
            from . import dji

            out["dji"] = dji.describe(self)
        if drone is not None and drone.litchi:
            from . import litchi

            out["litchi"] = litchi.describe(self)
        return out

    def views_summary(self) -> dict | None:
        """How many photos see each point of the field, from the photos the mission files take (:mod:`aerocover.views`)."""
        if self.views is None:
            return None
        g = self.grid
        return dict(self.views.as_dict(), min_views=g.min_views, cells_added=g.added,
                    grid_least_views=g.least_views, grid_short_m2=g.short_m2,
                    note="photos replayed from the mission items as ArduPilot takes them, each footprint centred and"
                         " oriented as the camera faces there; points of the field (holes excluded) every"
                         f" {self.views.spacing_m:g} m")

    def terrain_summary(self) -> dict:
        """The ground, and the heights above it the mission flies (the summary's ``terrain``)."""
        t = self.terrain
        flight = self.flight
        photo_agl, lows, highs, climb, descent, extra = [], [], [], 0.0, 0.0, 0.0
        for sw in self.sorties:
            pts = flight.points(np.vstack([self.takeoff_m, sw.waypoints.xy, self.landing_m]))
            z = t.amsl(pts)
            lo, hi = t.clearance(pts, z)
            lows.append(lo)
            highs.append(hi)
            dz, _ = flight.vertical(pts)
            climb += float(dz[dz > 0].sum())
            descent += float(-dz[dz < 0].sum())
            extra += flight.vertical_extra(pts)
            shots = sw.waypoints.shots_xy
            if len(shots):
                photo_agl.append(flown_altitudes(pts, z, shots) - t.ground(shots, "a photo"))
        agl = np.concatenate(photo_agl) if photo_agl else np.zeros(0)
        ground = field_ground(t, self.field, self.grid)
        terrain = t.terrain
        return {
            "dem": terrain.name,
            "dem_crs": terrain.crs,
            "dem_resolution_m": terrain.resolution_m,
            "altitude_frame": t.frame,
            "mav_frame": FRAME_GLOBAL_RELATIVE_ALT if t.frame == "relative" else FRAME_GLOBAL,
            "height_above_ground_m": float(t.height_m),
            "tolerance_m": float(t.tolerance_m),
            "min_clearance_m": float(t.min_clearance_m),
            "takeoff_elevation_m": t.takeoff_ground_m,
            "landing_elevation_m": float(t.ground(self.landing_m.reshape(1, 2), "the landing point")[0]),
            "ground_elevation_m": {"min": float(ground.min()), "max": float(ground.max())},
            "photo_height_above_ground_m": {"min": float(agl.min()) if len(agl) else None,
                                            "max": float(agl.max()) if len(agl) else None},
            "clearance_m": {"min": float(min(lows)), "max": float(max(highs)),
                            "note": "height above the ground along every leg, sampled every metre"},
            "climb_m": climb,
            "descent_m": descent,
            "climb_note": "along the legs from above the take-off point to above the landing point; each sortie's take-off"
                          " climb and landing descent of the height above the ground come on top",
            "vertical_limit_s": extra,
            "waypoints_added": sum(sw.waypoints.terrain for sw in self.sorties),
        }


def parse_point(value, what: str) -> tuple[float, float] | None:
    if value is None:
        return None
    if isinstance(value, str):
        parts = value.split(",")
        if len(parts) != 2:
            raise InputError(f"{what} must be LON,LAT, not {value!r}")
        try:
            value = (float(parts[0]), float(parts[1]))
        except ValueError:
            raise InputError(f"{what} must be two numbers LON,LAT, not {value!r}") from None
    lon, lat = float(value[0]), float(value[1])
    if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180 and -90 <= lat <= 90):
        hint = " (latitude and longitude swapped? the order is LON,LAT)" if abs(lat) > 90 and abs(lon) <= 90 else ""
        raise InputError(f"{what} {lon}, {lat} is not a lon/lat in range{hint}")
    return lon, lat


def check_near(field: Field, xy: np.ndarray, what: str, limit: float) -> None:
    """Refuse a point (metres) farther than ``limit`` from the field, saying so when it was given LAT,LON."""
    d = float(field.outline.distance(Point(*xy)))
    if d <= limit:
        return
    lon, lat = (float(v) for v in field.projection.inverse(xy[0], xy[1]))
    swapped = np.array([float(v) for v in field.projection.forward(lat, lon)]) if abs(lon) <= 90 else None
    if swapped is not None and np.isfinite(swapped).all() and field.outline.distance(Point(*swapped)) <= limit:
        raise InputError(
            f"{what} point {lon:.6f},{lat:.6f} is {d / 1000:.1f} km from the field, but {lat:.6f},{lon:.6f} is near it:"
            " latitude and longitude given the wrong way round (the order is LON,LAT)"
        )
    raise InputError(
        f"{what} point is {d / 1000:.1f} km from the field, more than {limit / 1000:g} km (lat/lon swapped? the order is LON,LAT)"
    )


def default_point(field: Field) -> tuple[np.ndarray, str]:
    """The outer-boundary vertex nearest to the field's centroid (metres), and a note."""
    verts = field.boundary_vertices_m()
    c = np.array(field.utm.centroid.coords[0])
    k = int(np.argmin(np.hypot(*(verts - c).T)))
    return verts[k], "take-off and landing at the field's boundary vertex nearest to its centroid (none given)"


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
        The most waypoints a ground station's file holds (:func:`waypoint_limit`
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
    held = heading == "grid"
    surv = survey_for(camera, altitude_m, gsd_cm, front_overlap, side_overlap, allow_high)
    flight = make_flight(flight_model, speed, accel)
    tk = parse_point(takeoff, "take-off")
    ld = parse_point(landing, "landing")
    fld = field_for(field, surv, exclude=exclude, repair=repair)
    log.info("field %s: %.2f ha, %d hole(s), %s; photos %.1f x %.1f m, cells %.1f x %.1f m (%.2f s)", fld.name, fld.area_ha,
             len(fld.holes), fld.projection.name, surv.footprint_along_m, surv.footprint_across_m, *surv.cell_size,
             time.perf_counter() - t0)
    proj = fld.projection
    note = "take-off and landing points as given"
    if tk is None and ld is None:
        tk_m, note = default_point(fld)
        ld_m = tk_m
    else:
        if tk is None or ld is None:
            given = tk or ld
            tk, ld = tk or given, ld or given
            note = "take-off and landing at the one point given"
        tk_m = np.array([float(v[0]) for v in proj.forward([tk[0]], [tk[1]])])
        ld_m = np.array([float(v[0]) for v in proj.forward([ld[0]], [ld[1]])])
    check_near(fld, tk_m, "the take-off", max_point_distance_m)
    check_near(fld, ld_m, "the landing", max_point_distance_m)
    cell = surv.cell_size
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
    cost = CostModel(objective="time", cell_size=cell, flight=flight, waypoints=waypoints)
    zones = no_fly_zones(fld, holes)
    batteries = dict(altitude_m=surv.altitude_m, endurance_s=endurance_seconds(endurance_min), max_items=max_items,
                     split=split_missions, max_waypoints=waypoint_limit.waypoints if waypoint_limit else None)
    route, tried = best_route(fg, cost, tk_m, ld_m, zones, pattern=pattern, planner=planner, rng=seed,
                              time_limit=time_limit, work=work, callback=callback, batteries=batteries, terrain=terrain,
                              held=held)
    for t in tried:
        log.info("route %s: %.1f s of flight%s", t["route"], t["flight_time_s"], " (chosen)" if t["chosen"] else "")
    plan = make_field_plan(
        fld, surv, fg, choice, route, cost, takeoff=tk, landing=ld, takeoff_m=tk_m, landing_m=ld_m,
        note=note, trigger=trigger, seed=seed, started=t0, style=waypoints, holes=holes,
        endurance_s=batteries["endurance_s"], max_items=max_items, split=split_missions,
        options={"planner": planner if isinstance(planner, str) else getattr(planner, "__name__", "custom"),
                 "time_limit": time_limit, "work": work, "time_limit_bound": any(c["time_limit_bound"] for c in tried),
                 "pattern": pattern, "holes": holes, "candidates": tried, "geoid_height_m": geoid_height_m},
        terrain=terrain, heading=heading, waypoint_limit=waypoint_limit,
    )
    return plan


def follow_dem(dem: str | os.PathLike, fld: Field, surv: Survey, takeoff_m: np.ndarray, landing_m: np.ndarray, *,
               tolerance_m: float = TOLERANCE_M, min_clearance_m: float | None = None,
               frame: str = "relative") -> TerrainFollowing:
    """The DEM read over the whole flight, and the survey's height above its ground (:mod:`aerocover.terrain`).

    The options are checked before the DEM is read. The DEM must cover the
    convex hull of the field, grown by how far a photo cell's centre (half
    a photo's diagonal, for the views at the edges) or a detour may lie
    outside it, and of the take-off and landing points: wherever a leg may
    go.
    """
    check_following(surv.altitude_m, tolerance_m, min_clearance_m, frame)
    # a photo cell beyond the edge (for the views) lies within half a footprint's diagonal of the field
    margin = max(math.hypot(surv.footprint_along_m, surv.footprint_across_m) / 2.0, MARGIN_M) + 1.0
    area = shapely.convex_hull(shapely.union_all([fld.utm.buffer(margin), Point(*takeoff_m), Point(*landing_m)]))
    terrain = read_dem(dem, fld.projection, area, field_m=fld.utm, margin_m=margin,
                       points_m=[("take-off", takeoff_m), ("landing", landing_m)])
    return TerrainFollowing(terrain, surv.altitude_m, tuple(takeoff_m), tolerance_m=tolerance_m,
                            min_clearance_m=min_clearance_m, frame=frame)


def mission_flight(cost: CostModel, terrain: TerrainFollowing | None):
    """The flight model that times missions: ``cost.flight``, with the climbs and descents over ``terrain``."""
    return cost.flight if terrain is None else TerrainFlight(cost.flight, terrain)


def mission_waypoints(fg: FieldGrid, route: Route, takeoff_m: np.ndarray, landing_m: np.ndarray, zones, style: str,
                      terrain: TerrainFollowing | None = None, held: bool = False) -> Waypoints:
    """:func:`flown_waypoints`, and where a DEM is followed the waypoints the ground needs."""
    wps = flown_waypoints(fg, route, takeoff_m, landing_m, zones, style, held)
    return wps if terrain is None else terrain.waypoints(wps, takeoff_m, landing_m)


def flown_altitudes(points_m: np.ndarray, altitudes: np.ndarray, query_m: np.ndarray, tol_m: float = 0.01) -> np.ndarray:
    """Altitude of the straight legs of a flown polyline at points on it, taken in flight order (photos)."""
    pts = np.asarray(points_m, dtype=float)
    z = np.asarray(altitudes, dtype=float)
    a, b = pts[:-1], pts[1:]
    d = b - a
    L2 = np.maximum((d * d).sum(axis=1), 1e-18)
    out = np.empty(len(query_m))
    leg = 0

    def on(i, q):
        f = float(np.clip(((q - a[i]) * d[i]).sum() / L2[i], 0.0, 1.0))
        return float(np.hypot(*(a[i] + f * d[i] - q))), f

    for k, q in enumerate(np.asarray(query_m, dtype=float)):
        i = leg
        while i < len(a) and on(i, q)[0] > tol_m:
            i += 1
        if i == len(a):  # not ahead on the path: the nearest leg
            i = min(range(len(a)), key=lambda j: on(j, q)[0])
        else:
            leg = i
        f = on(i, q)[1]
        out[k] = z[i] + f * (z[i + 1] - z[i])
    return out


def field_ground(terrain: TerrainFollowing, fld: Field, fg: FieldGrid) -> np.ndarray:
    """Ground elevations over the field: at the DEM's nodes inside it and at the cell centres inside it."""
    t = terrain.terrain
    xs, ys = t.node_xy
    X, Y = np.meshgrid(xs, ys)
    shapely.prepare(fld.utm)
    inside = shapely.contains_xy(fld.utm, X, Y) & np.isfinite(t.z)
    cells = fg.centres_m[shapely.contains_xy(fld.utm, fg.centres_m[:, 0], fg.centres_m[:, 1])]
    return np.concatenate([t.z[inside], terrain.ground(cells, "a photo cell") if len(cells) else np.zeros(0)])


def endurance_seconds(endurance_min: float | None) -> float | None:
    """Seconds of usable flight per battery from ``--endurance`` minutes, checked (``None``: no limit)."""
    if endurance_min is None:
        return None
    if isinstance(endurance_min, bool) or not (isinstance(endurance_min, (int, float)) and math.isfinite(endurance_min)
                                              and endurance_min > 0):
        raise InputError(f"--endurance must be positive minutes, not {endurance_min!r}")
    return float(endurance_min) * 60.0


def check_choice(value: str, choices: tuple[str, ...], what: str) -> None:
    if value not in choices:
        raise InputError(f"{what} must be one of {', '.join(choices)}, not {value!r}")


def no_fly_zones(fld: Field, holes: str = "avoid") -> list:
    """What no leg may cross, in metres: the ``exclude`` zones, and the field's holes unless they are overflown."""
    return (fld.holes if holes == "avoid" else []) + list(fld.no_fly)


def flown_waypoints(fg: FieldGrid, route: Route, takeoff_m: np.ndarray, landing_m: np.ndarray, zones,
                    style: str, held: bool = False) -> Waypoints:
    """The waypoints a mission flies over ``route``: detours round the no-fly ``zones``, then ``style``
    (``held``: the heading held at every waypoint, :attr:`~.waypoints.Waypoints.held`)."""
    flown, source = add_detours(np.vstack([takeoff_m, fg.centres_m[route.cells], landing_m]), zones)
    inner = slice(1, len(flown) - 1)
    visit = source[inner] - 1  # index into route.cells, or -2 for a detour point
    is_visit = visit >= 0
    visit_cells = np.where(is_visit, route.cells[np.maximum(visit, 0)], -1)
    visit_photo = is_visit & route.photo[np.maximum(visit, 0)]
    a, b = visit_cells[:-1], visit_cells[1:]
    jump = (a >= 0) & (b >= 0) & ~(fg.grid.neighbours[np.maximum(a, 0)] == b[:, None]).any(axis=1)
    return build_waypoints(flown[inner], visit_cells, visit_photo, jump, style, held)


def mission_seconds(wps: Waypoints, takeoff_m: np.ndarray, landing_m: np.ndarray, flight) -> float:
    """Flight time of a mission from the take-off point through ``wps`` to the landing point."""
    return float(flight.time(np.vstack([takeoff_m, wps.xy, landing_m])))


def cut_sorties(wps: Waypoints, takeoff_m: np.ndarray, landing_m: np.ndarray, flight, *, altitude_m: float,
                endurance_s: float | None, max_items: int | None, split: bool = False, zones=(),
                max_waypoints: int | None = None) -> tuple[Sortie, ...]:
    """The sorties a mission is flown in (:func:`~.sorties.plan_sorties`): one, unless a battery or the items say otherwise.

    Over the endurance, every sortie is kept within the items (and the
    waypoints of ``max_waypoints``) too; within it, a mission over them is
    cut only where asked (``split``), and otherwise left whole for
    :func:`check_items` and :func:`check_waypoints` to refuse.
    """
    def cut(limit_items, limit_waypoints):
        return tuple(plan_sorties(wps, takeoff_m, landing_m, flight, altitude_m=altitude_m, endurance_s=endurance_s,
                                  max_items=limit_items, holes=zones, max_waypoints=limit_waypoints))

    sorties = cut(max_items, max_waypoints) if split else cut(None, None)
    over = ((max_items is not None and max(s.items for s in sorties) > max_items)
            or (max_waypoints is not None and max(len(s.waypoints) for s in sorties) > max_waypoints))
    if len(sorties) > 1 and not split and over:
        sorties = cut(max_items, max_waypoints)
    return sorties


def follow_sorties(wps: Waypoints, takeoff_m: np.ndarray, landing_m: np.ndarray, flight, terrain: TerrainFollowing | None,
                   *, altitude_m: float, endurance_s: float | None, max_items: int | None, split: bool = False,
                   zones=(), max_waypoints: int | None = None) -> tuple[Sortie, ...]:
    """:func:`cut_sorties`, and where a DEM is followed each sortie's own legs adjusted to the ground.

    A sortie's legs from the take-off point and to the landing point, and
    the legs beside a cut inside a leg, are new: the ground under them gets
    its waypoints too (the legs the whole mission already flies need none
    more). Where that takes a sortie over the endurance or the items, the
    mission is cut again within limits tightened by the excess.
    """
    limit_s, limit_items, limit_w = endurance_s, max_items, max_waypoints
    for _ in range(6):
        sorties = cut_sorties(wps, takeoff_m, landing_m, flight, altitude_m=altitude_m, endurance_s=limit_s,
                              max_items=limit_items, split=split, zones=zones, max_waypoints=limit_w)
        if terrain is None or len(sorties) == 1:
            return sorties
        followed = []
        for sw in sorties:
            w = terrain.waypoints(sw.waypoints, takeoff_m, landing_m)
            t = vertical_time(altitude_m) + flight.time(np.vstack([takeoff_m, w.xy, landing_m]))
            followed.append(replace(sw, waypoints=w, time_s=t, items=item_count(w.action, w.held)))
        over_s = max(sw.time_s for sw in followed) - endurance_s if endurance_s is not None else 0.0
        over_items = max(sw.items for sw in followed) - max_items if max_items is not None else 0
        over_w = max(len(sw.waypoints) for sw in followed) - max_waypoints if max_waypoints is not None else 0
        if over_s <= 1e-9 and over_items <= 0 and over_w <= 0:
            break
        if over_s > 1e-9:
            limit_s = limit_s - over_s - 1.0
        if over_items > 0:
            limit_items = limit_items - over_items
        if over_w > 0:
            limit_w = max(limit_w - over_w, 2)
    return tuple(followed)


def sorties_seconds(sorties, takeoff_m: np.ndarray, landing_m: np.ndarray, flight) -> float:
    """Horizontal flight time of every sortie, from the take-off point to the landing point each."""
    return float(sum(flight.time(np.vstack([takeoff_m, s.waypoints.xy, landing_m])) for s in sorties))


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
        stop = Stop(time_limit=limit or None, work=work)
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


def mower_candidates(fg: FieldGrid, cost: CostModel) -> list[tuple[str, Route]]:
    """The lawnmower over ``fg`` from each corner, named for :func:`fastest`."""
    return [(f"lawnmower, {r.extra['entry']}", r) for r in lawnmowers(fg.grid, cost)]


def fastest(fg: FieldGrid, cost: CostModel, takeoff_m: np.ndarray, landing_m: np.ndarray, zones,
            candidates: list[tuple[str, Route]], batteries: dict | None = None,
            terrain: TerrainFollowing | None = None, held: bool = False) -> tuple[Route, list[dict]]:
    """The candidate route whose mission flies fastest from take-off to landing, and each one's time.

    With ``batteries`` (the keywords of :func:`cut_sorties` after the
    flight), each is timed as flown in its sorties, transits included.
    With ``terrain``, each is flown at the height above the ground, with
    the waypoints that needs, and timed with its climbs and descents.
    """
    flight = mission_flight(cost, terrain)

    def seconds(route: Route) -> float:
        wps = mission_waypoints(fg, route, takeoff_m, landing_m, zones, cost.waypoints, terrain, held)
        if batteries is None:
            return mission_seconds(wps, takeoff_m, landing_m, flight)
        try:
            sorties = cut_sorties(wps, takeoff_m, landing_m, flight, zones=zones, **batteries)
        except InputError:
            return math.inf  # no sorties fit: another candidate may, else the chosen one says why
        return sorties_seconds(sorties, takeoff_m, landing_m, flight)

    timed = [(seconds(r), name, r) for name, r in candidates]
    best = min(range(len(timed)), key=lambda k: timed[k][0])
    tried = [{"route": name, "flight_time_s": t, "planner": r.planner, "chosen": k == best,
              "time_limit_bound": bool(r.extra.get("time_limit_bound", False))}
             for k, (t, name, r) in enumerate(timed)]
    return timed[best][2], tried


def check_min_views(min_views) -> None:
    if isinstance(min_views, bool) or not isinstance(min_views, (int, np.integer)) or not 1 <= min_views <= 100:
        raise InputError(f"--min-views must be a whole number of photos from 1 to 100, not {min_views!r}")


def mission_views(fld: Field, surv: Survey, missions) -> tuple[Photos, Samples, np.ndarray]:
    """The photos ``missions`` take, replayed from their items as ArduPilot flies them, and how many see each
    point of the field (:mod:`aerocover.views`)."""
    photos = Photos.join(replay(m.items(), fld.projection, speed_m_s=m.speed_m_s) for m in missions)
    samples = field_samples(fld.utm)
    counts = count_views(samples, photos.xy, photos.heading_deg, along_m=surv.footprint_along_m,
                         across_m=surv.footprint_across_m)
    return photos, samples, counts


def check_max_items(max_items: int | None) -> None:
    if max_items is not None and (not isinstance(max_items, int) or isinstance(max_items, bool) or max_items < 8):
        raise InputError(f"--max-items must be a whole number of at least 8, not {max_items!r}")


def check_items(mission: Mission, max_items: int | None, what: str = "the mission") -> None:
    """Refuse a mission the autopilot cannot store (more than ``max_items`` items, home included)."""
    n = mission.item_count
    if max_items is not None and n > max_items:
        hint = "; per-cell waypoints take two items a photo, --waypoints compact far fewer" if mission.style == "per-cell" else ""
        added = int((mission.cells == TERRAIN).sum())
        if added:
            hint += f"; {added} of its waypoints follow the terrain, fewer with a larger --terrain-tolerance"
        raise InputError(
            f"{what} has {n} mission items, more than --max-items {max_items} that the autopilot stores{hint};"
            " fly higher, split the field among vehicles (--uav) or raise --max-items if the autopilot stores more"
        )


def check_waypoints(mission: Mission, limit: WaypointLimit | None, what: str = "the mission") -> None:
    """Refuse a mission of more waypoints than a ground station's file holds (``limit``), naming ``--split``."""
    n = len(mission.lonlat)
    if limit is None or n <= limit.waypoints:
        return
    hint = "; --waypoints compact needs far fewer" if mission.style == "per-cell" else ""
    raise InputError(f"{what} has {n} waypoints, more than {limit.who}{hint}; --split cuts it into sorties that each fit")


def waypoint_limit(formats: Iterable[str]) -> WaypointLimit | None:
    """The tightest limit on waypoints of the ground stations' files among ``formats`` (``None``: no limit)."""
    from . import dji, litchi

    limits = [m.WAYPOINT_LIMIT for key, m in (("dji", dji), ("litchi", litchi)) if key in formats]
    return min(limits, key=lambda w: w.waypoints) if limits else None


def check_geoid_height(value: float | None) -> None:
    """The geoid's height above the ellipsoid, metres: EGM96 spans -107 to +86 m."""
    if value is None:
        return
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and -110 <= value <= 90):
        raise InputError(f"--geoid-height must be the geoid's height above the WGS84 ellipsoid, -110 to 90 m, not {value!r}")


def survey_for(camera: Camera | str, altitude_m: float | None, gsd_cm: float | None, front_overlap: float,
               side_overlap: float, allow_high: bool = False) -> Survey:
    """The survey geometry of :func:`plan_field` (default altitude 60 m), checked."""
    cam = camera if isinstance(camera, Camera) else camera_from_arg(str(camera))
    if altitude_m is None and gsd_cm is None:
        altitude_m = 60.0
    surv = survey(cam, altitude_m=altitude_m, gsd_cm=gsd_cm, front_overlap=front_overlap, side_overlap=side_overlap)
    check_altitude(surv, allow_high=allow_high)
    return surv


def field_for(field: Field | str | os.PathLike, surv: Survey, *, exclude: Iterable[str | os.PathLike] = (),
              repair: bool = False) -> Field:
    """The field of :func:`plan_field`, read if need be.

    A field smaller than one photo is planned all the same: its photos
    overlap as asked (a warning says so).
    """
    return field if isinstance(field, Field) else read_field(field, exclude=exclude, repair=repair)


def lay_grid(fld: Field, surv: Survey, grid_angle: float | str, flight, *, connectivity: int = 8,
             max_cells: int = MAX_CELLS, takeoff_m=None, landing_m=None,
             cells: str = "photos", min_views: int = MIN_VIEWS) -> tuple[FieldGrid, AngleChoice | None]:
    """The grid of :func:`plan_field`: at the given angle, or the angle and offset of the fastest lawnmower.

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
        raise InputError(
            f"the grid would need at least {math.ceil(area_cells)} cells, more than --max-cells {max_cells}; fly higher, use a coarser GSD or raise --max-cells"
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
    fg = grid_field(fld.utm, cell, angle, connectivity=connectivity, projection=fld.projection, max_cells=max_cells,
                    footprint=footprint, min_views=min_views, no_fly=fld.no_fly)
    return fg, None


def make_field_plan(
    fld: Field,
    surv: Survey,
    fg: FieldGrid,
    choice: AngleChoice | None,
    route: Route,
    cost: CostModel,
    *,
    takeoff: tuple[float, float] | None,
    landing: tuple[float, float] | None,
    takeoff_m: np.ndarray,
    landing_m: np.ndarray,
    note: str,
    trigger: str,
    seed: int,
    started: float,
    options: dict,
    name: str | None = None,
    style: str = "compact",
    holes: str = "avoid",
    endurance_s: float | None = None,
    max_items: int | None = None,
    split: bool = False,
    terrain: TerrainFollowing | None = None,
    heading: str = "track",
    views: bool = True,
    waypoint_limit: WaypointLimit | None = None,
) -> FieldPlan:
    """The :class:`FieldPlan` of a route over ``fg``: detours round holes, the mission, coverage, warnings.

    ``takeoff``/``landing`` are the lon/lat the user gave (``None``: from
    the metres); the speed is ``cost.flight.speed``. A fleet calls this once
    per vehicle with the vehicle's part of the grid. A flight longer than
    ``endurance_s`` (climb and descent included) is cut into sorties
    (:func:`~.sorties.plan_sorties`), and with ``split`` one of more than
    ``max_items`` mission items too; a mission or sortie that is still over
    ``max_items`` is refused. With ``terrain``, every waypoint flies at the
    height above its ground, with the waypoints the legs need
    (:func:`follow_sorties`). ``heading="grid"`` holds the camera on the
    grid's bearing (:data:`HEADINGS`). ``views``: count the photos that see
    each point of the field (a fleet counts them over all its vehicles).
    ``waypoint_limit``: the waypoints a ground station's file holds, cut
    into sorties with ``split`` and otherwise refused (:func:`check_waypoints`).
    """
    proj = fld.projection
    tk, ld, tk_m, ld_m = takeoff, landing, takeoff_m, landing_m
    speed = cost.flight.speed
    tk_ll = tuple(float(v[0]) for v in proj.inverse([tk_m[0]], [tk_m[1]]))
    ld_ll = tuple(float(v[0]) for v in proj.inverse([ld_m[0]], [ld_m[1]]))
    # legs that would cross a no-fly zone go around it instead (detour waypoints)
    zones = no_fly_zones(fld, holes)
    held = heading == "grid"
    wps = mission_waypoints(fg, route, tk_m, ld_m, zones, style, terrain, held)
    heading_deg = grid_heading(fld, fg) if held else None
    heights = {}
    if terrain is not None:
        g_ld = float(terrain.ground(ld_m.reshape(1, 2), "the landing point")[0])
        heights = dict(
            takeoff_alt_m=terrain.in_frame(terrain.takeoff_ground_m + surv.altitude_m),
            approach_alt_m=terrain.in_frame(g_ld + surv.altitude_m),
            land_alt_m=terrain.in_frame(g_ld),
            frame=FRAME_GLOBAL_RELATIVE_ALT if terrain.frame == "relative" else FRAME_GLOBAL,
            home_alt_m=round(terrain.takeoff_ground_m, 2),
        )

    scale = proj.scale(*fg.lonlat[wps.shots[0]]) if len(wps.shots) else 1.0

    def mission_of(w: Waypoints, label: str) -> Mission:
        return mission_from(w, label, projection=proj, lonlat=fg.lonlat, altitude_m=surv.altitude_m, speed=speed,
                            takeoff=tk_ll if tk is None else tk, landing=ld_ll if ld is None else ld, trigger=trigger,
                            style=style, heading_deg=heading_deg, scale=scale,
                            extra=None if terrain is None else dict(heights, altitudes_m=terrain.altitudes(w.xy)))

    label = name or fld.name
    mission = mission_of(wps, label)
    sorties = follow_sorties(wps, tk_m, ld_m, mission_flight(cost, terrain), terrain, altitude_m=surv.altitude_m,
                             endurance_s=endurance_s, max_items=max_items, split=split, zones=zones,
                             max_waypoints=waypoint_limit.waypoints if waypoint_limit else None)
    if len(sorties) == 1:
        sortie_missions = (mission,)
    else:
        sortie_missions = tuple(mission_of(s.waypoints, f"{label} sortie {k + 1}") for k, s in enumerate(sorties))
    for k, m in enumerate(sortie_missions):
        what = f"{label}'s mission" if len(sorties) == 1 else f"{label}'s sortie {k + 1}"
        check_items(m, max_items, what)
        check_waypoints(m, waypoint_limit, what)
    photos = samples = counts = stats = None
    if views:
        photos, samples, counts = mission_views(fld, surv, sortie_missions)
        stats = view_stats(counts, samples.spacing_m, asked=fg.min_views)
        log.info("views of the %d photos as flown: min %d, 5th percentile %d, median %d over %d points",
                 len(photos), stats.min, stats.p5, stats.median, stats.points)
    log.info("mission: %d waypoint(s), %d sortie(s), at most %d items", len(wps), len(sorties),
             max(m.item_count for m in sortie_missions))
    cov = coverage(fg, fld.utm, surv.footprint_along_m, surv.footprint_across_m, photos=photos)
    warnings = []
    crossing = hole_crossings(np.vstack([tk_m, wps.xy, ld_m]), zones)
    if crossing:
        warnings.append(
            f"{crossing} leg(s) of the flight still pass over a no-fly hole (a take-off or landing point beside a hole?); check them on map.png"
        )
    warnings += [f"reading the boundary: {n}" for n in fld.notes]
    if fld.repaired:
        warnings.append(f"the boundary was repaired with make_valid ({fld.repaired})")
    if fld.area_m2 < surv.photo_area_m2:
        warnings.append(
            f"the field ({fld.area_m2:.4g} m2) is smaller than one photo ({surv.footprint_along_m:.1f} x {surv.footprint_across_m:.1f} m"
            f" at {surv.altitude_m:.0f} m): {len(wps.shots)} overlapping photos; fly lower for a finer GSD"
        )
    if views:
        warnings += views_warnings(fld, surv, fg, stats, held)
    return FieldPlan(
        field=fld,
        survey=surv,
        grid=fg,
        angle=choice,
        route=route,
        mission=mission,
        coverage=cov,
        cost=cost,
        takeoff_m=tk_m,
        landing_m=ld_m,
        waypoints=wps,
        sorties=sorties,
        sortie_missions=sortie_missions,
        endurance_s=endurance_s,
        takeoff_note=note,
        seed=seed,
        runtime=time.perf_counter() - started,
        options=options,
        warnings=tuple(warnings),
        terrain=terrain,
        photos=photos,
        views=stats,
        view_samples=samples,
        view_counts=counts,
    )


def grid_heading(fld: Field, fg: FieldGrid) -> float:
    """The grid's bearing from true north at the field's centroid, degrees: what the autopilot's yaw speaks of."""
    centre = np.array(fld.utm.centroid.coords[0])
    return (fg.angle_deg + float(np.atleast_1d(fld.projection.convergence([centre[0]], [centre[1]]))[0])) % 360.0


def mission_from(w: Waypoints, label: str, *, projection, lonlat: np.ndarray, altitude_m: float, speed: float,
                 takeoff: tuple[float, float], landing: tuple[float, float], trigger: str, style: str,
                 heading_deg: float | None, scale: float, extra: dict | None = None) -> Mission:
    """The :class:`~.model.Mission` that flies ``w``: its waypoints in lon/lat, a cell's exactly as gridded.

    ``lonlat`` is the grid's table of cell centres (``FieldGrid.lonlat``) that
    ``w.cells`` and ``w.shots`` index; ``scale`` the projection's scale
    factor, which turns the photos' step in metres of the zone into metres on
    the ground; ``extra`` more fields of the mission (a DEM's altitudes, the
    headings of a tour's parcels).
    """
    lon, lat = projection.inverse(w.xy[:, 0], w.xy[:, 1])
    wp_ll = np.column_stack((lon, lat))
    on_cell = w.cells >= 0
    wp_ll[on_cell] = lonlat[w.cells[on_cell]]  # cell centres exactly as gridded
    return Mission(
        name=label,
        takeoff=takeoff,
        landing=landing,
        altitude_m=altitude_m,
        speed_m_s=speed,
        lonlat=wp_ll,
        cells=w.cells,
        action=w.action,
        step_m=w.step_m / scale,  # on the ground
        shots_lonlat=lonlat[w.shots],
        trigger=trigger,
        style=style,
        heading_deg=heading_deg,
        **(extra or {}),
    )


def lattice_views(surv: Survey, cell_size: tuple[float, float]) -> int:
    """The most photos of a lattice of cells that can see one point: as many as fit in a footprint (2 m smaller
    all round, as the grid counts them) along the rows, times across."""
    a = surv.footprint_along_m - 2 * PHOTO_MARGIN_M
    c = surv.footprint_across_m - 2 * PHOTO_MARGIN_M
    return (int(math.floor(a / cell_size[0])) + 1) * (int(math.floor(c / cell_size[1])) + 1)


def views_warnings(fld: Field, surv: Survey, fg: FieldGrid, stats: ViewStats, held: bool) -> list[str]:
    """Where the field is seen fewer times than asked: by the grid (no cell could help), or by the photos as flown."""
    out = []
    if fg.min_views and fg.short_m2 > 0.5:
        lon, lat = (float(np.asarray(v).ravel()[0]) for v in fld.projection.inverse([fg.short_at_m[0]], [fg.short_at_m[1]]))
        most = lattice_views(surv, fg.cell_size)
        why = (f"the overlaps let at most {most} photos see a point; raise --front-overlap or --side-overlap"
               if most < fg.min_views else
               "no photo may be taken where more would see it (a no-fly zone beside it, or the field too thin or too small)")
        out.append(f"{fg.short_m2:.0f} m2 of the field is seen by fewer than {fg.min_views} photos (at least {fg.least_views}),"
                   f" the most of it near {lon:.6f},{lat:.6f}: {why}")
    if stats.asked and stats.short_share > 0 and fg.short_m2 <= 0.5:
        why = ("photos turned with the vehicle; --heading grid holds them on the grid's bearing" if not held
               else "photos taken off their cells")
        out.append(f"{100 * stats.short_share:.2f} % of the field is seen by fewer than {stats.asked} photos as flown"
                   f" (at least {stats.min}): {why}")
    return out


def hole_crossings(points_m: np.ndarray, holes, tolerance_m: float = 0.5) -> int:
    """How many legs of a polyline in metres run more than ``tolerance_m`` through a hole."""
    if not holes or len(points_m) < 2:
        return 0
    legs = shapely.linestrings(np.stack([points_m[:-1], points_m[1:]], axis=1))
    zone = shapely.union_all(holes)
    shapely.prepare(zone)
    hit = shapely.intersects(zone, legs)
    if not hit.any():
        return 0
    inside = shapely.length(shapely.intersection(legs[hit], zone))
    return int((inside > tolerance_m).sum())


def _fence(plan: FieldPlan) -> tuple[list, list]:
    parts = list(plan.field.lonlat.geoms) if hasattr(plan.field.lonlat, "geoms") else [plan.field.lonlat]
    inclusion = [list(p.exterior.coords) for p in parts]
    exclusion = [list(r.coords) for p in parts for r in p.interiors]
    return inclusion, exclusion


def parse_formats(value: str | Iterable[str] | None, camera: Camera | str | None = None) -> list[str]:
    """The output formats named in ``"plan,kml,png"`` (default: all).

    ``all`` is the MAVLink files, the map and the summary, with
    :data:`DRONE_OUTPUTS` where ``camera``'s drone flies them: ``dji`` for
    a DJI Pilot 2 aircraft (WPML enums in its preset), ``litchi`` for a
    drone Litchi flies. ``dji`` named for a camera whose drone flies no
    DJI wayline file is refused, saying which presets do.
    """
    cam = camera if isinstance(camera, Camera) or camera is None else camera_from_arg(str(camera))
    drone = cam.drone if cam is not None else None
    names = ["all"] if value is None else [v.strip().lower() for v in (value.split(",") if isinstance(value, str) else value) if v.strip()]
    if names == ["all"]:
        flown = {"dji": drone is not None and drone.flies_wpml, "litchi": drone is not None and drone.litchi}
        return [n for n in OUTPUTS if n not in DRONE_OUTPUTS or flown[n]]
    bad = [n for n in names if n not in OUTPUTS]
    if bad or not names:
        raise InputError(f"unknown output format {', '.join(bad) or '(none)'}; choose from {', '.join(OUTPUTS)} or all")
    if "dji" in names and cam is not None and not (drone is not None and drone.flies_wpml):
        raise InputError(no_wpml_drone(cam))
    return [n for n in OUTPUTS if n in names]


def no_wpml_drone(cam: Camera) -> str:
    """Why ``--format dji`` is refused for ``cam``: its drone flies no DJI wayline file (:func:`.dji.no_wpml_drone`)."""
    from .dji import no_wpml_drone as why

    return why(cam)


def field_identity(fld: Field) -> dict:
    """Which field a mission folder holds: its name and its boundary's fingerprint (with holes and exclusions)."""
    import hashlib

    return {"name": fld.name, "boundary_sha256": hashlib.sha256(shapely.to_wkb(fld.lonlat)).hexdigest()}


def write_outputs(plan: FieldPlan, out: str | os.PathLike, formats: Iterable[str] | str | None = None,
                  *, geofence: bool = False, overwrite: bool = False, inputs: Iterable[str | os.PathLike] = (),
                  extra: dict[str, str] | None = None) -> list[Path]:
    """Write the mission files to ``out``: all of them or, if anything fails, none.

    ``geofence=True`` puts the field boundary into the ``.plan`` geofence as
    an inclusion polygon and its holes as exclusion polygons. A folder that
    holds another field's mission is refused unless ``overwrite``; a file in
    the way that aerocover did not write (or that was changed since), or one
    of ``inputs`` (the files the plan was made from), is always refused; the
    files an earlier run of the same field left there and this one does not
    write are removed (:class:`~aerocover.io.OutputFolder`). ``extra`` maps
    more file names to their texts, written with the mission's files (a
    batch's ``parcel.json``).
    """
    fmts = parse_formats(formats, plan.survey.camera)
    out = Path(out)
    if plan.field.source:
        inputs = [plan.field.source, *inputs]
    folder = OutputFolder(out, field_identity(plan.field), overwrite=overwrite, inputs=inputs)
    folder.check([OUTPUTS[k] for k in fmts] + list(extra or {}))
    t0 = time.perf_counter()
    written = write_plan_files(plan, out, fmts, geofence=geofence, guard=folder.guard, extra=extra)
    folder.finish(written)
    log.info("wrote %d file(s) to %s (%.2f s)", len(written), out, time.perf_counter() - t0)
    return written


def write_plan_files(plan: FieldPlan, out: Path, fmts: list[str], *, geofence: bool, guard=None,
                     extra: dict[str, str] | None = None) -> list[Path]:
    """The files of ``plan`` in ``out``, all or none (no folder bookkeeping: :func:`write_outputs`).

    ``guard`` is :class:`~aerocover.io.AtomicDir`'s: it sees the files before they are moved into ``out``.
    """
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    if len(plan.sorties) > 1:
        return _write_sorties(plan, out, fmts, geofence=geofence, guard=guard, extra=extra)
    from . import geojson, kml, mapfig, qgc, table, wpl

    texts = {}
    if "plan" in fmts:
        inc, exc = _fence(plan) if geofence else ([], [])
        texts["plan"] = qgc.plan_text(plan.mission, fence=inc, exclusions=exc)
    if "waypoints" in fmts:
        texts["waypoints"] = wpl.wpl_text(plan.mission)
    if "kml" in fmts:
        texts["kml"] = kml.kml_text(plan)
    if "geojson" in fmts:
        texts["geojson"] = geojson.geojson_text(plan)
    if "csv" in fmts:
        texts["csv"] = table.csv_text(plan)
    if "summary" in fmts:
        texts["summary"] = json.dumps(plan.summary(), indent=1) + "\n"
    # --- DJI's ground stations (issue 23): a wayline KMZ (bytes) and Litchi's CSV, each built from plan.mission
    blobs = {}
    if "dji" in fmts:
        from . import dji

        blobs["dji"] = dji.kmz_bytes(plan)
    if "litchi" in fmts:
        from . import litchi

        texts["litchi"] = litchi.litchi_csv_text(plan)
    written = []
    with AtomicDir(out, guard) as stage:
        for key, text in texts.items():
            write_text_atomic(stage / OUTPUTS[key], text)
        for key, data in blobs.items():
            write_bytes_atomic(stage / OUTPUTS[key], data)
        for name, text in (extra or {}).items():
            write_text_atomic(stage / name, text)
        if "png" in fmts:
            write_with_atomic(stage / OUTPUTS["png"], lambda p: mapfig.save_map(plan, p))
    for key in fmts:
        written.append(out / OUTPUTS[key])
    written += [out / name for name in extra or {}]
    return written


def sortie_plan(plan: FieldPlan, k: int) -> FieldPlan:
    """Sortie ``k`` of a plan as a plan of its own, whose files are those of that sortie's mission."""
    s, m = plan.sorties[k], plan.sortie_missions[k]
    return replace(plan, mission=m, waypoints=s.waypoints, sorties=(s,), sortie_missions=(m,))


def _write_sorties(plan: FieldPlan, out: Path, fmts: list[str], *, geofence: bool, guard=None,
                   extra: dict[str, str] | None = None) -> list[Path]:
    """``sortie1/``, ``sortie2/``, ... with each sortie's mission files; the map and summary of the whole."""
    from . import mapfig

    written = []
    per_sortie = [f for f in fmts if f != "summary"]
    with AtomicDir(out, guard) as stage:
        for k in range(len(plan.sorties)):
            for path in write_plan_files(sortie_plan(plan, k), stage / f"sortie{k + 1}", per_sortie, geofence=geofence):
                written.append(out / path.relative_to(stage))
        if "summary" in fmts:
            write_text_atomic(stage / OUTPUTS["summary"], json.dumps(plan.summary(), indent=1) + "\n")
            written.append(out / OUTPUTS["summary"])
        if "png" in fmts:
            write_with_atomic(stage / OUTPUTS["png"], lambda p: mapfig.save_map(plan, p))
            written.append(out / OUTPUTS["png"])
        for name, text in (extra or {}).items():
            write_text_atomic(stage / name, text)
            written.append(out / name)
    return written


def views_lines(v: dict | None, route: dict | None = None) -> list[str]:
    """The printed summary's views line."""
    if not v:
        return []
    shares = ", ".join(f">= {k}: {100 * x:.1f} %" for k, x in v["share_at_least"].items())
    held = "" if route is None else (", heading held on the grid" if route.get("heading") == "grid" else ", heading along the path")
    return [f"  views        min {v['min']}, 5th percentile {v['p5']}, median {v['median']} photos a point"
            f" (asked {v['min_views']}{held}); seen {shares}"]


def summary_text(plan: FieldPlan) -> str:
    """The printed summary of a plan."""
    s = plan.summary()
    f, sv, g, c, r, p, m, pl = (s[k] for k in ("field", "survey", "grid", "coverage", "route", "path", "mission", "planner"))
    angles = ", ".join(f"{v} x {k}" for k, v in p["turns_by_angle"].items()) or "none"
    lines = [
        f"{f['name']}: {f['area_ha']:.2f} ha, {f['holes']} hole(s), {f['utm']}" + (f"; repaired: {f['repaired']}" if f["repaired"] else ""),
        f"  camera       {s['camera']['name']} at {sv['altitude_m']:.1f} m: GSD {sv['gsd_cm']:.2f} cm/px, photo {sv['footprint_along_m']:.1f} x {sv['footprint_across_m']:.1f} m",
        f"  overlaps     front {sv['front_overlap_pct']:g} %, side {sv['side_overlap_pct']:g} %: trigger every {sv['trigger_distance_m']:.1f} m, lines {sv['line_spacing_m']:.1f} m apart",
        f"  grid         {g['cells']} cells ({g['rows']} x {g['cols']}) at {g['angle_deg']:.1f} deg ({g['angle_mode']})",
        f"  coverage     {100 * c['photo_coverage_share']:.2f} % of the field photographed; {100 * c['photo_area_outside_share']:.1f} % of photo area outside it",
        *views_lines(s["views"], r),
        f"  photos       {r['photos']} at {r['waypoints']} {r['waypoint_style']} waypoints, "
        + (f"{m['items_total']} mission items in {len(m['sorties'])} missions (at most {m['items']} each);"
           if len(m["sorties"]) > 1 else f"{m['items']} mission items;")
        + f" {r['transit_cells']} transit cell(s)"
        + (f", {r['detour_waypoints']} detour waypoint(s) around no-fly holes" if r["detour_waypoints"] else ""),
    ]
    if r["transit_reason"]:
        lines.append(f"  why transit  {r['transit_reason']}")
    if "terrain" in s:
        t = s["terrain"]
        frame = "relative to the take-off point" if t["altitude_frame"] == "relative" else "above mean sea level"
        lines += [
            f"  terrain      {t['dem']}: ground {t['ground_elevation_m']['min']:.1f} to {t['ground_elevation_m']['max']:.1f} m"
            f" over the field, take-off at {t['takeoff_elevation_m']:.1f} m; altitudes {frame}",
            f"  above ground photos at {t['photo_height_above_ground_m']['min']:.1f} to {t['photo_height_above_ground_m']['max']:.1f} m,"
            f" legs {t['clearance_m']['min']:.1f} to {t['clearance_m']['max']:.1f} m (tolerance {t['tolerance_m']:g} m);"
            f" {t['waypoints_added']} waypoint(s) added; climb {t['climb_m']:.0f} m, descent {t['descent_m']:.0f} m"
            + (f", {t['vertical_limit_s']:.0f} s added by the vertical speed limits" if t["vertical_limit_s"] > 0.05 else ""),
        ]
    lines += [
        f"  path         {p['length_m']:.0f} m over the cells, {p['turns']} turns ({angles} deg)",
        f"  flight time  {m['flight_time_s'] / 60:.1f} min estimated at {m['speed_m_s']:g} m/s ({m['length_m']:.0f} m from take-off to landing),"
        f" {m['total_time_s'] / 60:.1f} min with climbs and descents",
        f"  ends         start cell {r['start_rc']}, end cell {r['end_rc']}: {r['end_choice']}",
        f"  planner      {pl['name']} ({pl['status']}), objective {pl['objective']}, seed {pl['seed']}; {s['timing']['runtime_s']:.2f} s in all",
    ]
    if m["endurance_min"] is not None:
        n = len(m["sorties"])
        lines.append(
            f"  batteries    {n} sortie{'s' if n > 1 else ''} of at most {m['endurance_min']:g} min"
            f" ({m['reserve_min']:.1f} min to spare on the longest)"
            + (": " + ", ".join(f"{q['folder']}/ {q['time_s'] / 60:.1f} min, {q['items']} items" for q in m["sorties"]) if n > 1 else "")
        )
    stations = s.get("ground_stations", {})
    if "dji" in stations:
        d = stations["dji"]
        lines.append(f"  DJI          {d['drone']} (WPML drone {'/'.join(map(str, d['drone_enum']))}, payload"
                     f" {d['payload_enum']}): heights {d['heights']}")
    if "litchi" in stations:
        lines.append(f"  Litchi       altitudes {stations['litchi']['altitudes']}; {stations['litchi']['heading']}")
    lines += [f"  warning      {w}" for w in s["warnings"]]
    return "\n".join(lines)
