"""A fleet over a real field: one mission per vehicle, a map, a fleet summary.

:func:`plan_fleet_field` is the fleet's :func:`aerocover.mission.plan_field`:

1. the camera, the field and its grid exactly as for one vehicle (survey
   geometry, UTM projection, the grid angle with the shortest estimated
   flight time);
2. every vehicle's take-off and landing cells: the cells nearest to its
   points that no earlier vehicle has (vehicles sharing a yard get
   neighbouring cells);
3. the split of :mod:`aerocover.fleet` with each vehicle's own speed and
   its transit legs (take-off point to first cell, last cell to landing
   point) counted in the balance; each part is flown with
   :func:`aerocover.mission.route.plan_route`, so a part with dead-end
   cells still gets a flight (with transit cells), and the split is
   balanced on those flights' times;
4. one :class:`~aerocover.mission.plan.FieldPlan` per vehicle, which the
   single-vehicle exporters write to ``uav1/``, ``uav2/`` ... .

:func:`write_fleet_outputs` writes those folders, a ``map.png`` with one
colour per vehicle and ``summary.json`` with every vehicle's figures, the
makespan and the totals; all files appear together or none do.

Vehicles come from ``--uav LON,LAT:LON,LAT`` options (:func:`parse_uav`) or
a fleet file (:func:`read_fleet_file`), TOML or JSON::

    [[vehicle]]
    name = "north"
    takeoff = [3.1968, 43.3808]
    landing = [3.1964, 43.3818]    # optional: the take-off point
    speed = 6.0                    # m/s, optional
    endurance_min = 20             # or endurance_s, optional
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, NamedTuple, Sequence

import numpy as np

from ..camera import Survey
from ..cost import CostModel, flight_time, path_xy
from ..errors import AerocoverWarning, BoundaryWarning, InputError, NoPathError, ScheduleWarning, SortiesWarning
from ..field import Field
from ..field.gridding import AngleChoice, Coverage, FieldGrid, coverage, edge_bearings
from ..io import AtomicDir, OutputFolder, check_input_file, write_text_atomic, write_with_atomic
from ..mission.assemble import boundary_warnings, make_field_plan, mission_views, no_fly_zones, views_warnings
from ..mission.choose import fastest, lay_grid, mower_candidates
from ..mission.export.write import field_identity, parse_formats, write_plan_files
from ..mission.ground import follow_dem
from ..mission.plan import FieldPlan, least_wind
from ..mission.pipeline import plan_flight, plan_speed
from ..mission.points import check_clear, check_near, default_point, field_for, parse_point, survey_for
from ..mission.replay import Photos
from ..mission.report import views_lines, wind_lines
from ..mission.route import plan_route
from ..mission.waypoints import flown_turns
from ..options import OUTPUTS, PlanOptions, TerrainOptions, Vehicle, plan_options, reserve_seconds
from ..planners import Stop
from ..views import Samples, ViewStats, view_stats
from .model import FleetProblem, make_fleet
from .bands import FLEET_ANGLE_STEP_DEG, band_splits, ends_in_areas, fleet_grid
from .schedule import Schedule, fly_together, schedule_summary, schedule_warning, scheduled, vehicle_note
from .plan import FleetParams, _child_seeds, _Planner, search_split
from .split import SplitParams, polish, split_score
from .report import split_strings

#: Refinement on real flights is costly on fields (every try plans two parts).
FIELD_PARAMS = FleetParams(refine_rounds=4, refine_tries=2, candidates=2)
#: The split by bands (.bands) is not repaired by diagnosis, whose moves toward a coverage path trade the
#: bands' balance away (a part's route flies transit cells where it must), and is refined a little longer.
BAND_PARAMS = FleetParams(repair_tries=0, refine_rounds=6, refine_tries=2, candidates=1)


#: The name fleets have used for :class:`aerocover.options.Vehicle`.
VehicleSpec = Vehicle


#: The files a fleet writes beside its vehicles' folders: no vehicle may take one's name.
FLEET_FILES = ("summary.json", "map.png", ".aerocover.json")


def parse_uav(text: str, index: int = 1) -> VehicleSpec:
    """A vehicle from ``LON,LAT`` or ``LON,LAT:LON,LAT`` (take-off:landing).

    >>> parse_uav("3.19,43.38:3.20,43.38")
    Vehicle(takeoff=(3.19, 43.38), landing=(3.2, 43.38), speed=None, endurance_s=None, name='uav1')
    """
    parts = text.split(":")
    if len(parts) not in (1, 2) or not all(p.strip() for p in parts):
        raise InputError(f"--uav must be LON,LAT or LON,LAT:LON,LAT (take-off:landing), not {text!r}")
    takeoff = parse_point(parts[0], f"vehicle {index} take-off")
    landing = parse_point(parts[1], f"vehicle {index} landing") if len(parts) == 2 else None
    return VehicleSpec(takeoff=takeoff, landing=landing, name=f"uav{index}")


def _spec_from(entry: Any, index: int, where: str) -> VehicleSpec:
    if not isinstance(entry, dict):
        raise InputError(f"{where}: vehicle {index} must be a table/object with takeoff, landing, speed, endurance")
    known = {"name", "takeoff", "landing", "speed", "endurance_s", "endurance_min", "max_airspeed"}
    unknown = sorted(set(entry) - known)
    if unknown:
        raise InputError(f"{where}: vehicle {index} has unknown key(s) {', '.join(unknown)}; use {', '.join(sorted(known))}")

    def point(key):
        value = entry.get(key)
        if value is None:
            return None
        if isinstance(value, (list, tuple)) and len(value) == 2:
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
                raise InputError(f"{where}: vehicle {index} {key} must be two numbers [lon, lat]")
            value = f"{value[0]},{value[1]}"
        if not isinstance(value, str):
            raise InputError(f"{where}: vehicle {index} {key} must be [lon, lat] or \"LON,LAT\"")
        return parse_point(value, f"{where}: vehicle {index} {key}")

    def number(key, scale=1.0):
        value = entry.get(key)
        if value is None:
            return None
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not (value > 0 and math.isfinite(value)):
            raise InputError(f"{where}: vehicle {index} {key} must be a positive number, not {value!r}")
        return float(value) * scale

    if "endurance_s" in entry and "endurance_min" in entry:
        raise InputError(f"{where}: vehicle {index} gives both endurance_s and endurance_min")
    endurance = number("endurance_s") if "endurance_s" in entry else number("endurance_min", 60.0)
    name = entry.get("name", f"uav{index}")
    if not isinstance(name, str) or not name or any(ch in name for ch in "/\\:") or name.startswith("."):
        raise InputError(f"{where}: vehicle {index} name must be a plain folder name, not {name!r}")
    if name.lower() in FLEET_FILES:
        raise InputError(f"{where}: vehicle {index} name {name!r} is the name of a file the fleet writes beside the"
                         " vehicles' folders; give it another")
    return VehicleSpec(takeoff=point("takeoff"), landing=point("landing"), speed=number("speed"),
                       endurance_s=endurance, name=name, max_airspeed=number("max_airspeed"))


def read_fleet_file(path: str | os.PathLike) -> tuple[VehicleSpec, ...]:
    """Vehicles from a TOML (``[[vehicle]]`` tables) or JSON (``{"vehicles": [...]}``) fleet file."""
    path = Path(path)
    if path.exists():  # a device or a pipe would be read without end
        check_input_file(path, "a fleet file")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such fleet file") from None
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.__class__.__name__})") from None
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(raw.decode("utf-8"))
        else:
            data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        raise InputError(f"{path}: not a TOML or JSON fleet file ({e})") from None
    except RecursionError:
        raise InputError(f"{path}: not a fleet file: nested too deeply to read") from None
    if isinstance(data, dict):
        entries = data.get("vehicle", data.get("vehicles"))
    else:
        entries = data
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: a fleet file lists its vehicles as [[vehicle]] tables (TOML) or a 'vehicles' list (JSON)")
    specs = tuple(_spec_from(e, i + 1, str(path)) for i, e in enumerate(entries))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise InputError(f"{path}: two vehicles share a name; each gets its own mission folder")
    return specs


@dataclass(frozen=True, eq=False)
class FleetFieldPlan:
    """A planned fleet over a field: one :class:`FieldPlan` per vehicle and the fleet's figures.

    Every time is a vehicle's whole mission, take-off point to landing
    point, from :func:`aerocover.cost.flight_time` with its own speed; the
    makespan is the slowest vehicle's, the totals are sums over vehicles.
    """

    field: Field
    survey: Survey
    grid: FieldGrid
    angle: AngleChoice | None
    coverage: Coverage
    fleet: FleetProblem
    owner: np.ndarray
    plans: tuple[FieldPlan, ...]
    names: tuple[str, ...]
    endurance_s: tuple[float | None, ...]
    seed: int
    runtime: float
    stats: dict
    warnings: tuple[AerocoverWarning, ...] = ()
    photos: Photos | None = None
    views: ViewStats | None = None
    view_samples: Samples | None = None
    view_counts: np.ndarray | None = None
    makespan_bound_s: float | None = None
    schedule: Schedule | None = None

    @property
    def times_s(self) -> list[float]:
        return [p.mission_time_s() for p in self.plans]

    @property
    def makespan_s(self) -> float:
        return max(self.times_s)

    @property
    def total_time_s(self) -> float:
        return float(sum(self.times_s))

    @property
    def sorties(self) -> list[int]:
        return [len(p.sorties) for p in self.plans]

    def vehicle_summary(self, k: int) -> dict:
        p = self.plans[k]
        r = p.route
        return {
            "vehicle": self.names[k],
            "folder": self.names[k],
            "cells": int(p.grid.n),
            "photos": r.photos,
            "transit_cells": r.transit,
            "turns": flown_turns(p.waypoints.xy)[0],
            "turns_by_angle": {str(a): v for a, v in flown_turns(p.waypoints.xy)[1].items()},
            "path_length_m": r.cost.length_m,
            "mission_length_m": p.mission_length_m(),
            "flight_time_s": p.mission_time_s(),
            "speed_m_s": p.mission.speed_m_s,
            "endurance_s": p.endurance_s,
            "reserve_s": p.reserve_s,
            "sorties": self.sorties[k],
            "takeoff": list(p.mission.takeoff),
            "landing": list(p.mission.landing),
            "start_rc": p.grid.grid.cell_rc[r.start].tolist(),
            "end_rc": p.grid.grid.cell_rc[r.end].tolist(),
            "planner": r.planner,
            "status": r.status,
        }

    def wind_summary(self) -> dict:
        """The wind assumed, and the strongest in which every vehicle's every sortie still keeps its reserve."""
        return least_wind(self.plans)

    def summary(self) -> dict:
        """``summary.json`` of the fleet: the field, the grid, every vehicle, makespan and totals."""
        vehicles = [self.vehicle_summary(k) for k in range(len(self.plans))]
        one = self.plans[0].summary()
        slowest = int(np.argmax(self.times_s))
        return {
            "field": one["field"],
            "camera": one["camera"],
            "survey": one["survey"],
            "grid": {**one["grid"], "cells": int(self.grid.n), "rows": int(self.grid.grid.shape[0]),
                     "cols": int(self.grid.grid.shape[1])},
            "coverage": self.coverage.as_dict(),
            "views": dict(self.views.as_dict(), min_views=self.grid.min_views, cells_added=self.grid.added,
                          grid_least_views=self.grid.least_views, grid_short_m2=self.grid.short_m2)
            if self.views is not None else None,
            "fleet": {
                "vehicles": vehicles,
                "makespan_s": self.makespan_s,
                "makespan_bound_s": self.makespan_bound_s,
                "slowest_vehicle": self.names[slowest],
                "total_time_s": self.total_time_s,
                "total_length_m": float(sum(v["mission_length_m"] for v in vehicles)),
                "total_turns": int(sum(v["turns"] for v in vehicles)),
                "total_photos": int(sum(v["photos"] for v in vehicles)),
                "total_cells": int(sum(v["cells"] for v in vehicles)),
                "over_endurance": [v["vehicle"] for v in vehicles if v["sorties"] > 1],
                "split": split_strings(self.fleet, self.owner),
                "schedule": schedule_summary(self.schedule, self.names, self.plans),
                "search": self.stats,
                "wind": self.wind_summary(),
            },
            "seed": self.seed,
            "runtime_s": self.runtime,
            "warnings": list(self.warnings),
        }


def _leg_s(flight, length_m: float) -> float:
    """Seconds of the quickest straight leg of ``length_m`` metres from rest to rest, over eight bearings (the wind)."""
    if length_m <= 0:
        return 0.0
    out = math.inf
    for a in np.radians(np.arange(0.0, 360.0, 45.0)):
        out = min(out, float(flight.time(np.array([[0.0, 0.0], [length_m * math.cos(a), length_m * math.sin(a)]]))))
    return out


def makespan_bound(centres_m: np.ndarray, points_m, flights, spacing_m: float) -> float:
    """A lower bound on the makespan (take-off point to landing point, the climb and descent left out).

    The larger of two, each holding however the cells are shared:

    - **the work**: vehicle ``k`` flies from its take-off point to its first
      cell, through its ``m_k`` cells, whose centres lie at least
      ``spacing_m`` apart, and from its last cell to its landing point: at
      least ``L_k = d_in_k + (m_k - 1) * spacing_m + d_out_k`` metres, with
      ``d_in_k`` and ``d_out_k`` the distances from its points to the
      field's nearest cell. Under the flight model no path of ``L`` metres
      is quicker than one straight leg of ``L`` metres from rest to rest,
      whose time grows with ``L``; so the slowest vehicle takes at least the
      fastest vehicle's straight leg of ``sum(L_k) / k = ((n - k) *
      spacing_m + sum(d_in_k + d_out_k)) / k`` metres.
    - **the reach**: some vehicle photographs the cell farthest from the
      spot, flying from its take-off point to it and on to its landing
      point: at least the straight leg of ``|takeoff - c| + |c - landing|``
      metres of the vehicle for which that is quickest, for the cell ``c``
      where it is longest. On a long field flown from one end no number of
      vehicles is quicker than that round trip.

    Each leg is timed at its quickest bearing (in a wind, the one with it).
    """
    k = len(points_m)
    n = len(centres_m)
    to_field = sum(float(np.hypot(*(centres_m - np.asarray(p).reshape(1, 2)).T).min()) for tk, ld in points_m for p in (tk, ld))
    length = (max(n - k, 0) * float(spacing_m) + to_field) / k
    work = min(_leg_s(f, length) for f in flights)
    # every vehicle's way to each cell and on to its landing point; the farthest cells (by the nearest vehicle) timed
    via = np.array([np.hypot(*(centres_m - np.asarray(tk).reshape(1, 2)).T) + np.hypot(*(centres_m - np.asarray(ld).reshape(1, 2)).T)
                    for tk, ld in points_m])
    far = np.argsort(-via.min(axis=0), kind="stable")[:8]
    round_trip = max(min(_leg_s(f, float(via[v, c])) for v, f in enumerate(flights)) for c in far.tolist())
    return float(max(work, round_trip))


def alone_warning(fg: FieldGrid, plans, timetable: Schedule, names, points_m, flights, altitude_m: float,
                  terrain: bool) -> ScheduleWarning | None:
    """A warning where one vehicle alone would be done sooner than the fleet flown at once, else ``None``.

    The fleet flown at once lasts from the first arming to the last
    disarming: the schedule's makespan (climbs, waits, holds, descents) and
    the time on the ground (:data:`~aerocover.mission.sorties.GROUND_S`).
    One vehicle alone is estimated by the lawnmower over the whole grid from
    its points (:func:`~aerocover.field.gridding.lawnmower_time`, no faster
    than what plan would fly) and its climb and descent. Only in one battery
    each (a fleet of several sorties, or a field one battery cannot hold,
    saves battery changes a flight time does not show), and not over a DEM.
    """
    from ..field.gridding import lawnmower_time
    from ..mission.sorties import GROUND_S, vertical_time

    if terrain or any(len(p.sorties) > 1 for p in plans):
        return None
    together = timetable.makespan_s + GROUND_S
    best = None
    for v, ((tk, ld), f) in enumerate(zip(points_m, flights)):
        alone = lawnmower_time(fg, f, tk, ld) + vertical_time(altitude_m)
        usable = plans[v].usable_s  # its battery less the reserve
        if usable is not None and alone > usable:
            continue
        if best is None or alone < best[0]:
            best = (alone, v)
    if best is None or best[0] > together:
        return None
    return ScheduleWarning(
        f"flown together, the {len(plans)} vehicles take {together / 60:.1f} min from the first arming to the last"
        f" disarming; {names[best[1]]} alone would fly the whole field in about {best[0] / 60:.1f} min (a lawnmower"
        f" from its take-off point, in one battery): fewer vehicles would be done sooner"
    )


def _vehicle_cells(fg: FieldGrid, points: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[int, int]]:
    """Take-off and landing cells (indices): the nearest to each point that no earlier vehicle has."""
    if 2 * len(points) > fg.n:
        raise InputError(
            f"{len(points)} vehicles but the grid has only {fg.n} cells; each vehicle needs its own take-off and landing cell"
        )
    used: set[int] = set()
    pairs = []
    for tk, ld in points:
        s = next(int(c) for c in fg.nearest_cells(tk) if int(c) not in used)
        used.add(s)
        e = next(int(c) for c in fg.nearest_cells(ld) if int(c) not in used)
        used.add(e)
        pairs.append((s, e))
    return pairs


class _Tried(NamedTuple):
    """A split the fleet planned: its grid and choice, its fleet and planner, the owner of each cell, and every
    vehicle's part flown (``(seconds, ...)`` of ``fly``)."""

    label: str
    grid: FieldGrid
    choice: Any
    fleet: FleetProblem
    plans: _Planner
    owner: np.ndarray
    stats: dict
    parts: list

    @property
    def times(self) -> list[float]:
        return [t for t, _ in self.parts]


def plan_fleet_field(
    field: Field | str | os.PathLike,
    vehicles: Sequence[VehicleSpec],
    options: PlanOptions | None = None,
    *,
    terrain: TerrainOptions | None = None,
    params: FleetParams | None = None,
    callback: Callable[[int, float], None] | None = None,
    split: str = "balanced",
    separation_m: float = 15.0,
    **keywords,
) -> FleetFieldPlan:
    """Split a field among ``vehicles`` and plan one mission each.

    ``options`` and ``terrain`` (or ``keywords`` by name) are those of
    :func:`aerocover.mission.plan_field` (:class:`~aerocover.options.PlanOptions`);
    ``speed`` is the default for vehicles without their own, and
    ``waypoint_limit`` and ``geoid_height_m`` are not used. ``work`` (work-seconds)
    and ``time_limit`` (a cap) apply to every planner run (the search plans
    each part a few times);
    ``callback`` is passed to every planner run. ``split`` is that of
    :func:`aerocover.fleet.plan_fleet` (the nearest-site baselines are for
    benchmarks). With a DEM every vehicle flies its part at the height
    above the ground (its altitudes relative to its own take-off point's
    ground, or AMSL), its route chosen and timed with the climbs and
    descents; the split itself is balanced on level flight times.

    ``separation_m`` is the least 3-D distance any two vehicles keep while
    airborne, flown at once: :func:`aerocover.fleet.schedule.schedule`
    staggers their take-offs, gives them transit heights or a landing order
    where they would come closer, whichever costs least, and writes it into
    their missions (0: none; a fleet of one needs none).

    Raises
    ------
    InputError
        Bad input with a one-line reason (as :func:`plan_field`), no
        vehicle, more vehicles than the grid has room for.
    """
    t0 = time.perf_counter()
    if not vehicles:
        raise InputError("a fleet needs at least one vehicle")
    if isinstance(separation_m, bool) or not isinstance(separation_m, (int, float)) or not (
            separation_m >= 0 and math.isfinite(separation_m)):
        raise InputError(f"--separation must be a non-negative number of metres, not {separation_m!r}")
    o, terrain = plan_options(options, terrain, keywords, what="plan_fleet_field")
    names = [v.name or f"uav{i + 1}" for i, v in enumerate(vehicles)]
    if len(set(names)) != len(names):
        raise InputError("two vehicles share a name; each gets its own mission folder")
    for name, v in zip(names, vehicles):  # each battery keeps the reserve: refused before any planning where it cannot
        if v.endurance_s is not None and reserve_seconds(o.reserve_min, v.endurance_s) >= v.endurance_s:
            raise InputError(f"--reserve {reserve_seconds(o.reserve_min, v.endurance_s) / 60:g} min leaves nothing of"
                             f" {name}'s endurance of {v.endurance_s / 60:g} min to fly")
    surv = survey_for(o.camera, o.altitude_m, o.gsd_cm, o.front_overlap, o.side_overlap, o.allow_high)
    base_speed = plan_speed(surv, o)
    base_flight = plan_flight(o, base_speed)
    speeds = [plan_speed(surv, o, v.speed, v.max_airspeed) for v in vehicles]
    flights = [plan_flight(o, c) for c in speeds]
    fld = field_for(field, surv, exclude=o.exclude, repair=o.repair)
    proj = fld.projection
    points_m = []
    notes = []
    for i, v in enumerate(vehicles):
        tk, ld = v.takeoff, v.landing or v.takeoff
        if tk is None:
            tk_m, note = default_point(fld)
            ld_m = tk_m if ld is None else np.array([float(a[0]) for a in proj.forward([ld[0]], [ld[1]])])
        else:
            tk_m = np.array([float(a[0]) for a in proj.forward([tk[0]], [tk[1]])])
            ld_m = np.array([float(a[0]) for a in proj.forward([ld[0]], [ld[1]])])
            note = "take-off and landing points as given" if v.landing else "take-off and landing at the one point given"
        check_near(fld, tk_m, f"{names[i]}'s take-off", o.max_point_distance_m)
        check_near(fld, ld_m, f"{names[i]}'s landing", o.max_point_distance_m)
        check_clear(fld, tk_m, f"{names[i]}'s take-off", o.holes)
        check_clear(fld, ld_m, f"{names[i]}'s landing", o.holes)
        points_m.append((tk_m, ld_m))
        notes.append(note)
    terrains = [follow_dem(terrain.dem, fld, surv, tk_m, ld_m, tolerance_m=terrain.tolerance_m,
                           min_clearance_m=terrain.min_clearance_m, frame=terrain.frame) if terrain is not None else None
                for tk_m, ld_m in points_m]
    cell = surv.cell_size
    fg, choice = lay_grid(fld, surv, o.grid_angle, base_flight, connectivity=o.connectivity, max_cells=o.max_cells,
                          cells=o.cells, min_views=o.min_views)

    def costs_on(g: FieldGrid) -> list[CostModel]:
        return [CostModel(objective="time", cell_size=cell, flight=f, waypoints=o.waypoints, grid_angle=g.angle_deg)
                for f in flights]

    def fleet_with(pairs: list[tuple[int, int]], g: FieldGrid | None = None) -> FleetProblem:
        """The fleet on grid ``g`` (the fleet's) with these take-off and landing cells, its transit legs timed."""
        g = fg if g is None else g
        on = costs_on(g)
        overhead = [flight_time(np.vstack([tk_m, g.centres_m[s]]), f) + flight_time(np.vstack([g.centres_m[e], ld_m]), f)
                    for (tk_m, ld_m), (s, e), f in zip(points_m, pairs, flights)]
        rc = g.grid.cell_rc
        return make_fleet(
            g.grid, [(tuple(rc[s].tolist()), tuple(rc[e].tolist())) for s, e in pairs], on[0], costs=on,
            overhead_s=overhead, names=names, endurance_s=[None if v.endurance_s is None else v.endurance_s - reserve_seconds(o.reserve_min, v.endurance_s)
                         for v in vehicles], name=fld.name,
        )

    def sub_grid(problem, g: FieldGrid | None = None) -> tuple[np.ndarray, FieldGrid]:
        g = fg if g is None else g
        rc = problem.grid.cell_rc
        cells = g.grid.index[rc[:, 0], rc[:, 1]]
        sub = dataclasses.replace(
            g, grid=problem.grid, centres_m=g.centres_m[cells], lonlat=g.lonlat[cells],
            inside_share=g.inside_share[cells],
        )
        return cells, sub

    params = params or FIELD_PARAMS
    split_params = params.split or SplitParams()

    def fly(k: int, problem, sub: FieldGrid, candidates):
        """Vehicle ``k``'s part flown by the fastest of ``candidates``, timed as its mission flies: ``(seconds, ...)``."""
        endurance_s = vehicles[k].endurance_s if vehicles[k].endurance_s is not None else o.endurance_s
        reserve_s = 0.0 if endurance_s is None else reserve_seconds(o.reserve_min, endurance_s)
        batteries = dict(altitude_m=surv.altitude_m, max_items=o.max_items, split=o.split_missions,
                         endurance_s=None if endurance_s is None else endurance_s - reserve_s)
        route, tried = fastest(sub, problem.cost, *points_m[k], no_fly_zones(fld, o.holes), candidates, batteries,
                               terrain=terrains[k], held=o.heading == "grid")
        seconds = next(c["flight_time_s"] for c in tried if c["chosen"])
        return seconds, (problem, route, sub, tried, endurance_s, reserve_s)

    def flown(k: int, plans_k, owner_k):
        """Vehicle ``k``'s part flown as fast as it goes: the planner's path or the lawnmower over the part."""
        problem, (_, (route, sub)) = plans_k.plan(k, owner_k)
        candidates = [] if o.pattern == "lawnmower" else [("planner's path over the vehicle's part", route)]
        if o.pattern != "planner":
            candidates += mower_candidates(sub, problem.cost, columns=True)
        return fly(k, problem, sub, candidates)

    mown: dict[tuple[int, bytes], list[float]] = {}
    mown_on: list[FieldGrid] = []  # the grids of mown's keys, kept alive so that their ids stay theirs

    def mowed(owner_c, g: FieldGrid | None = None) -> list[float]:
        """Every vehicle's seconds over a split of bands on grid ``g`` (the fleet's), flying the lawnmower over its part.

        No planner runs; each part is timed as its mission flies (:func:`fastest`); ``inf`` where the split
        cannot be flown so. Cached.
        """
        g = fg if g is None else g
        key = (id(g), np.asarray(owner_c).tobytes())
        if key not in mown:
            mown_on.append(g)
            try:
                fleet_c = fleet_with(ends_in_areas(owner_c, g.nearest_cells, points_m), g)
                times = []
                for k in range(fleet_c.k):
                    problem = fleet_c.subproblem(k, np.flatnonzero(owner_c == k))
                    sub = sub_grid(problem, g)[1]
                    times.append(fly(k, problem, sub, mower_candidates(sub, problem.cost, columns=True))[0])
                mown[key] = times
            except (ValueError, InputError):  # an area of one cell; no leg with headway in the wind
                mown[key] = [math.inf] * len(vehicles)
        return mown[key]

    grids = None  # the grids to split by bands and their splits, where the fleet's choice of the grid made them
    if choice is not None and len(vehicles) > 1:
        # the angle for the fleet: its split by bands, estimated on grids at other angles (.bands.fleet_grid)
        def lay_at(angle: float) -> FieldGrid | None:
            try:
                return lay_grid(fld, surv, angle, base_flight, connectivity=o.connectivity, max_cells=o.max_cells,
                                cells=o.cells, min_views=o.min_views)[0]
            except InputError:  # lines that cannot be flown in the wind, too many cells, no cell
                return None

        angles = edge_bearings(fld.utm, count=3) + [float(a) for a in np.arange(0.0, 180.0, FLEET_ANGLE_STEP_DEG)]
        as_mowers = None if o.pattern == "planner" else (
            lambda g, splits: min(max(mowed(owner_c, g)) for _, owner_c in splits))
        fg, choice, banded, other = fleet_grid((fg, choice), lay_at, angles, points_m, costs_on, judge=as_mowers)
        grids = [(fg, choice, banded)] + ([other] if other is not None else [])

    fleet = fleet_with(_vehicle_cells(fg, points_m))
    _, seeds = _child_seeds(o.seed, fleet.k)
    stop = Stop(time_limit=o.time_limit or None, work=o.work)

    def part_planner(g: FieldGrid):
        """The planner of a vehicle's part of grid ``g``: its route from its take-off point to its landing point."""
        def plan_part(k: int, problem):
            cells, sub = sub_grid(problem, g)
            tk_m, ld_m = points_m[k]
            by_takeoff = sub.nearest_cells(tk_m)
            by_landing = sub.nearest_cells(ld_m)
            start_order = np.concatenate(([problem.start], by_takeoff[by_takeoff != problem.start]))
            end_order = np.concatenate(([problem.end], by_landing[by_landing != problem.end]))
            landing_xy = path_xy(sub.m_to_rc(ld_m), problem.cost)[0]
            route = plan_route(problem.grid, start_order, end_order, problem.cost, planner=o.planner, rng=seeds[k],
                               stop=stop, callback=callback, landing_xy=landing_xy)
            seconds = flight_time(np.vstack([tk_m, sub.centres_m[route.cells], ld_m]), problem.cost.flight,
                                  problem.cost.waypoints)
            return seconds, (route, sub)

        return plan_part

    # Every split is judged by its missions as they are flown (the planner's path or the lawnmower over each
    # part, whichever is faster), not by the planner's paths alone: a band of whole lines flown as a lawnmower
    # is often faster than any path the refinement of its borders leads to.
    tried_splits: list[_Tried] = []

    def judge(label: str, g: FieldGrid, g_choice, fleet_c, plans_c, owner_c, stats_c) -> list[float]:
        parts = [flown(k, plans_c, owner_c) for k in range(fleet_c.k)]
        tried_splits.append(_Tried(label, g, g_choice, fleet_c, plans_c, owner_c, stats_c, parts))
        return tried_splits[-1].times

    plans = _Planner(fleet, part_planner(fg), strict=False, name=str(o.planner))
    failures = []

    def nearest() -> None:
        """The split grown from every vehicle's take-off and landing cells nearest its points (.plan)."""
        try:
            owner, how, stats_ = search_split(fleet, plans, split=split, params=params)
            judge("nearest", fg, choice, fleet, plans, owner, dict(stats_, split=how, ends="nearest"))
        except (InputError, NoPathError) as e:  # from one spot the nearest cells may not even be joined
            if split != "balanced" or fleet.k == 1:
                raise
            failures.append(e)

    def bands_on(g: FieldGrid, g_choice, splits, tag: str = "") -> None:
        """The splits of ``g`` by bands planned as cut, and the faster of them as flown refined."""
        # planned as cut: the best by its estimate and, where lawnmowers may fly the parts, the one they fly
        # fastest (planning all four with the planner was no faster, and four times as long)
        cuts = [("bands as cut", splits[0][1])]
        if o.pattern != "planner" and len(splits) > 1:
            mown_best = min((owner_c for _, owner_c in splits),
                            key=lambda owner_c: split_score(mowed(owner_c, g), split_params.lam))
            if not np.array_equal(mown_best, cuts[0][1]):
                cuts.append(("bands as cut, fastest as lawnmowers", mown_best))
        refine = None
        for label, cut in cuts:
            try:
                fleet_b = fleet_with(ends_in_areas(cut, g.nearest_cells, points_m), g)
            except ValueError:  # an area of one cell
                continue
            plans_b = _Planner(fleet_b, part_planner(g), strict=False, name=str(o.planner))
            try:
                owner_b, _, stats_b = search_split(fleet_b, plans_b, split=cut, params=BAND_PARAMS, improve=False)
                times = judge(label + tag, g, g_choice, fleet_b, plans_b, owner_b,
                              dict(stats_b, split="balanced", ends=label + tag))
                score = split_score(times, split_params.lam)
            except (InputError, NoPathError):  # no path found over a band
                score = math.inf
            if refine is None or score < refine[0]:
                refine = (score, cut, fleet_b, plans_b)
        if refine is not None:
            _, cut, fleet_b, plans_b = refine
            try:
                owner_b, _, stats_b = search_split(fleet_b, plans_b, split=polish(fleet_b, cut, lam=split_params.lam)[0],
                                                   params=BAND_PARAMS, improve=True)
                judge("bands" + tag, g, g_choice, fleet_b, plans_b, owner_b, dict(stats_b, split="balanced", ends="bands" + tag))
            except (InputError, NoPathError):
                pass

    # Launched from one spot (every take-off point within a cell's length of the others), the nearest cells all
    # lie in one corner, and the split grown from them lost to the bands on every field of the one-spot
    # benchmark; it is searched there only where no split by bands can be planned.
    spread = max((float(np.hypot(*(a[0] - b[0]))) for a, b in itertools.combinations(points_m, 2)), default=0.0)
    one_spot = split == "balanced" and fleet.k > 1 and spread <= max(cell)
    if not one_spot:
        nearest()
    if split == "balanced" and fleet.k > 1:
        # the split by bands of lines, each vehicle's ends then chosen in its band (.bands): from one spot the
        # nearest cells can wall a vehicle in. They are planned beside the nearest ends' split, on the grid of
        # the best estimate and on the one whose bands fly fastest as lawnmowers where that is another; the split
        # whose missions have the shortest makespan is flown.
        if grids is None:
            grids = [(fg, choice, band_splits(fg.grid, fg.centres_m, fg.m_to_rc, points_m, costs_on(fg)))]
        for i, (g, g_choice, splits) in enumerate(grids):
            if splits:
                bands_on(g, g_choice, splits, "" if i == 0 else f", lines at {g.angle_deg:g} deg")
        if not tried_splits and one_spot:
            nearest()
        if not tried_splits:
            raise failures[0]
    scores = [split_score(t.times, split_params.lam) for t in tried_splits]
    best = int(np.argmin(scores))  # the first of equals: the nearest ends, then the bands as cut
    _, fg, choice, fleet, plans, owner, stats_, parts = tried_splits[best]
    stats_ = dict(stats_, plans=int(sum({id(t.plans): t.plans.plans for t in tried_splits}.values())))
    stats_["splits_tried"] = [{"ends": t.label, "makespan_s": max(t.times), "times_s": t.times, "chosen": i == best}
                              for i, t in enumerate(tried_splits)]
    if failures:
        stats_["nearest_ends"] = str(failures[0])
    elif one_spot and all(t.label != "nearest" for t in tried_splits):
        stats_["nearest_ends"] = f"not searched: every take-off point within {spread:.0f} m of the others"
    centres = fg.centres_m
    field_plans = []
    warnings = []
    for k, v in enumerate(vehicles):
        _, (problem, route, sub, tried, endurance_s, reserve_s) = parts[k]
        part = make_field_plan(
            fld, surv, sub, choice, route, problem.cost, takeoff=v.takeoff, landing=v.landing or v.takeoff,
            takeoff_m=points_m[k][0], landing_m=points_m[k][1], note=notes[k], trigger=o.trigger, seed=seeds[k],
            started=t0, name=f"{fld.name} {names[k]}", style=o.waypoints, holes=o.holes,
            endurance_s=endurance_s, reserve_s=reserve_s, max_items=o.max_items, split=o.split_missions,
            options={"planner": str(o.planner), "time_limit": o.time_limit, "work": o.work,
                     "time_limit_bound": any(c["time_limit_bound"] for c in tried), "vehicle": names[k],
                     "pattern": o.pattern, "holes": o.holes, "candidates": tried},
            terrain=terrains[k], heading=o.heading, views=False, speed=speeds[k],
        )
        part_warnings = [w for w in part.warnings if not isinstance(w, BoundaryWarning)]  # the fleet says them once
        if len(part.sorties) > 1:
            part_warnings.append(SortiesWarning(
                f"{names[k]} flies {len(part.sorties)} sorties of at most {part.endurance_s / 60:.1f} min each"
                f" ({part.total_time_s() / 60:.1f} min from arming to disarming)"
            ))
        # the fleet's summary says whose each warning is; the sorties' already does
        warnings.extend(w if isinstance(w, SortiesWarning) else w.reworded(f"{names[k]}: {w}") for w in part_warnings)
        field_plans.append(dataclasses.replace(part, warnings=tuple(part_warnings)))
    timetable = None
    if len(field_plans) > 1 and separation_m > 0:
        timetable = fly_together(field_plans, separation_m, heights=all(t is None for t in terrains))
        told = schedule_summary(timetable, names, field_plans)
        field_plans = [scheduled(p, slot, dict(told["vehicles"][k], takeoff_order=told["takeoff_order"],
                                               separation_m=separation_m, least_m=timetable.least_m),
                                 vehicle_note(timetable, names, k))
                       for k, (p, slot) in enumerate(zip(field_plans, timetable.slots))]
        warnings.append(schedule_warning(timetable, names, [len(p.sorties) for p in field_plans]))
        alone = alone_warning(fg, field_plans, timetable, names, points_m, flights, surv.altitude_m,
                              any(t is not None for t in terrains))
        if alone is not None:
            warnings.append(alone)
    # the views of the fleet: every vehicle's photos, as its mission files take them
    photos, samples, counts = mission_views(fld, surv, [m for p in field_plans for m in p.sortie_missions])
    stats = view_stats(counts, samples.spacing_m, asked=fg.min_views)
    full_cov = coverage(fg, fld.utm, surv.footprint_along_m, surv.footprint_across_m, photos=photos)
    warnings += views_warnings(fld, surv, fg, stats, o.heading == "grid")
    warnings[:0] = boundary_warnings(fld)
    return FleetFieldPlan(
        field=fld, survey=surv, grid=fg, angle=choice, coverage=full_cov, fleet=fleet, owner=owner,
        plans=tuple(field_plans), names=tuple(names), endurance_s=tuple(v.endurance_s for v in vehicles),
        seed=o.seed, runtime=time.perf_counter() - t0, stats=stats_, warnings=tuple(warnings),
        photos=photos, views=stats, view_samples=samples, view_counts=counts,
        makespan_bound_s=makespan_bound(centres, points_m, flights, min(cell)), schedule=timetable,
    )


def write_fleet_outputs(
    plan: FleetFieldPlan, out: str | os.PathLike, formats: Iterable[str] | str | None = None, *, geofence: bool = False,
    overwrite: bool = False, inputs: Iterable[str | os.PathLike] = (),
) -> list[Path]:
    """Write ``uav1/`` ... (each vehicle's mission files), ``map.png`` and ``summary.json`` to ``out``.

    ``formats`` chooses the files as for one vehicle; ``png`` and
    ``summary`` also choose the fleet's map and summary. All files appear
    together, or none; files in the way are refused as for one vehicle
    (:func:`~aerocover.mission.write_outputs`).
    """
    from .plot import save_fleet_map

    fmts = parse_formats(formats, plan.survey.camera)
    out = Path(out)
    if plan.field.source:
        inputs = [plan.field.source, *inputs]
    folder = OutputFolder(out, field_identity(plan.field), overwrite=overwrite, inputs=inputs)
    folder.check([f"{name}/{OUTPUTS[k]}" for name in plan.names for k in fmts if k in OUTPUTS]
                 + [n for k, n in (("summary", "summary.json"), ("png", "map.png")) if k in fmts])
    written = []
    with AtomicDir(out, folder) as stage:
        for name, p in zip(plan.names, plan.plans):
            for path in write_plan_files(p, stage / name, fmts, geofence=geofence):
                written.append(out / path.relative_to(stage))
        if "summary" in fmts:
            write_text_atomic(stage / "summary.json", json.dumps(plan.summary(), indent=1) + "\n")
            written.append(out / "summary.json")
        if "png" in fmts:
            write_with_atomic(stage / "map.png", lambda tmp: save_fleet_map(plan, tmp))
            written.append(out / "map.png")
    return written


def fleet_field_text(plan: FleetFieldPlan) -> str:
    """The printed summary: the field and grid, one line per vehicle, makespan and totals."""
    s = plan.summary()
    f, g, sv, fl = s["field"], s["grid"], s["survey"], s["fleet"]
    lines = [
        f"{f['name']}: {f['area_ha']:.2f} ha, {f['holes']} hole(s), {f['utm']}; {len(plan.plans)} vehicles",
        f"  grid       {g['cells']} cells at {g['angle_deg']:.1f} deg, {sv['trigger_distance_m']:.1f} x {sv['line_spacing_m']:.1f} m; "
        f"{100 * s['coverage']['photo_coverage_share']:.2f} % of the field photographed",
        *[line.replace("  views        ", "  views      ") for line in views_lines(s["views"])],
        f"  {'vehicle':<10}{'cells':>6}{'photos':>7}{'transit':>8}{'turns':>6}{'length m':>10}{'time min':>9}{'speed':>6}{'sorties':>8}",
    ]
    for v in fl["vehicles"]:
        lines.append(
            f"  {v['vehicle']:<10}{v['cells']:>6}{v['photos']:>7}{v['transit_cells']:>8}{v['turns']:>6}"
            f"{v['mission_length_m']:>10.0f}{v['flight_time_s'] / 60:>9.1f}{v['speed_m_s']:>6g}{v['sorties']:>8}"
        )
    lines.append(
        f"  {'total':<10}{fl['total_cells']:>6}{fl['total_photos']:>7}{sum(v['transit_cells'] for v in fl['vehicles']):>8}"
        f"{fl['total_turns']:>6}{fl['total_length_m']:>10.0f}{fl['total_time_s'] / 60:>9.1f}"
    )
    bound = f", at least {fl['makespan_bound_s'] / 60:.1f} min" if fl.get("makespan_bound_s") is not None else ""
    lines.append(f"  makespan   {fl['makespan_s'] / 60:.1f} min ({fl['slowest_vehicle']}{bound}); seed {s['seed']}; "
                 f"{s['runtime_s']:.1f} s in all")
    sched = fl.get("schedule")
    if sched is not None:
        lines.append(f"  together   {sched['makespan_s'] / 60:.1f} min from the first start to the last landing"
                     f" ({sched['separation_cost_s']:.0f} s for {sched['separation_m']:g} m apart:"
                     f" {', '.join(sched['measures']) or 'nothing needed'}); least separation {sched['least_m']:.1f} m")
        for v in sched["vehicles"]:
            lines.append(f"    {v['vehicle']:<10}starts {v['start_s']:>5.0f} s, transit at {v['transit_alt_m']:g} m,"
                         f" survey at {v['survey_alt_m']:g} m, holds {v['landing_hold_s']:.0f} s, lands {v['lands_s']:.0f} s")
    lines += [line.replace("  wind         ", "  wind       ") for line in wind_lines(fl["wind"], "every vehicle's every sortie")]
    lines += [f"  warning    {w}" for w in s["warnings"]]
    return "\n".join(lines)
