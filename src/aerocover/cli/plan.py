"""``aerocover plan``: from a field boundary to the mission files a ground station flies.

    aerocover plan FIELD --takeoff LON,LAT --landing LON,LAT --camera NAME --altitude 60 --out DIR

A thin layer over :func:`aerocover.mission.plan_field` and
:func:`aerocover.mission.write_outputs`: the files appear in ``--out`` all
together, or not at all.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from pathlib import Path

from ..errors import InputError
from ..options import (CELL_RULES, ENDURANCE_MIN, FLIGHT_MODEL_NAMES, FRAMES, HEADINGS, HOLES, MAX_CELLS, MAX_ITEMS,
                       MIN_VIEWS, OUTPUTS, PATTERNS, STYLES, TOLERANCE_M, TRIGGERS)
from . import add_verbosity
from .plan_fleet import add_fleet_arguments, run_fleet_plan, wants_fleet

DESCRIPTION = """From a field boundary to the mission files a ground station flies:
QGroundControl .plan, QGC WPL 110 waypoints, KML, GeoJSON, CSV, map.png and summary.json;
with a DJI camera preset, DJI's wayline file mission.kmz (DJI Pilot 2, FlightHub 2) or
Litchi's mission.litchi.csv, as its drone flies them.

example:
  aerocover plan examples/fr_vineyard_rpg2022_846.geojson --takeoff 3.19680,43.38079 \\
      --landing 3.19636,43.38180 --camera phantom4rtk --altitude 60 --out out/vineyard
"""


def positive_int(text: str) -> int:
    """An argparse type: a whole number from 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} is not a number from 1")
    return n


def add_survey_arguments(p: argparse.ArgumentParser) -> None:
    """The camera, survey, planning and mission options that ``plan`` and ``batch`` share."""
    g = p.add_argument_group("camera and survey")
    g.add_argument("--camera", default="phantom4rtk", help="preset name (see 'aerocover cameras') or W,H,PXW,PXH,F (default phantom4rtk)")
    alt = g.add_mutually_exclusive_group()
    alt.add_argument("--altitude", type=float, metavar="M",
                     help="survey altitude above take-off (default 60); with --dem, the height above the ground")
    alt.add_argument("--gsd", type=float, metavar="CM", help="ground sample distance in cm/px; the altitude follows")
    g.add_argument("--front-overlap", type=float, default=75.0, metavar="PCT", help="front overlap, percent (default 75)")
    g.add_argument("--side-overlap", type=float, default=70.0, metavar="PCT", help="side overlap, percent (default 70)")
    g.add_argument("--allow-high", action="store_true", help="allow altitudes above 120 m")
    g.add_argument("--grid-angle", default="auto", metavar="DEG|auto", help="bearing of the flight lines, degrees from north (default auto)")
    g.add_argument("--connectivity", type=int, choices=(4, 8), default=8, help="moves between cells (default 8)")
    g.add_argument("--cells", choices=CELL_RULES, default="photos",
                   help="photos: cells whose centres lie in the field, and more inside and beyond its edges until --min-views"
                        " photos see every point (default); overlap: every cell that overlaps the field")
    g.add_argument("--min-views", type=positive_int, default=MIN_VIEWS, metavar="K",
                   help=f"photos that must see every point of the field, edges and corners included (default {MIN_VIEWS},"
                        " the usual floor for a photogrammetric reconstruction)")
    g.add_argument("--heading", choices=HEADINGS, default="grid",
                   help="grid: the camera held on the grid's bearing by a CONDITION_YAW after every waypoint (default);"
                        " track: the vehicle faces along its path (the autopilot's default), photos rotated with it")
    g.add_argument("--max-cells", type=int, default=MAX_CELLS, metavar="N", help=f"refuse grids with more cells (default {MAX_CELLS})")
    pl = p.add_argument_group("planning")
    pl.add_argument("--planner", default="auto", help="planner name (default auto)")
    pl.add_argument("--pattern", choices=PATTERNS, default="auto",
                    help="auto: the fastest of the lawnmower over the grid and the planner's paths (default);"
                         " lawnmower: the survey a ground station draws, over the same cells; planner: the planner's path alone")
    pl.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pl.add_argument("--time-limit", type=float, default=None, metavar="S",
                    help="seconds of planning at most (default: none; the searches end by their work, so that the"
                         " same field gives the same mission on any machine; a limit that ends one makes it depend"
                         " on the machine, and the summary says so)")
    pl.add_argument("--work", type=float, default=None, metavar="W",
                    help="work-seconds of each planner run, about seconds of one idle core (default: by the grid's"
                         " size, 10 to 300)")
    pl.add_argument("--speed", type=float, default=5.0, metavar="M/S", help="cruise speed (default 5)")
    pl.add_argument("--endurance", type=float, default=ENDURANCE_MIN, metavar="MIN",
                    help=f"usable minutes of flight per battery, climb and descent included (default {ENDURANCE_MIN:g});"
                         " a longer flight is cut into sorties, sortie1/, sortie2/, ...")
    pl.add_argument("--split", action="store_true",
                    help="cut a mission of more than --max-items (or more waypoints than a DJI wayline or Litchi mission"
                         " holds) into sorties flown one after the other, instead of refusing it")
    pl.add_argument("--accel", type=float, default=None, metavar="M/S2", help="acceleration for flight times (default: the flight model's)")
    pl.add_argument("--flight-model", choices=list(FLIGHT_MODEL_NAMES), default="arducopter",
                    help="flight times: arducopter (fitted to ArduPilot Copter, default) or point-mass (the earlier IRIS+ model)")
    o = p.add_argument_group("mission")
    o.add_argument("--waypoints", choices=STYLES, default="compact",
                   help="compact: a waypoint where the heading changes, photos by distance (default); per-cell: a waypoint and a photo command at every cell")
    o.add_argument("--max-items", type=int, default=MAX_ITEMS, metavar="N",
                   help=f"refuse a mission of more items than the autopilot stores (default {MAX_ITEMS}, ArduPilot's)")
    o.add_argument("--trigger", choices=TRIGGERS, default="image",
                   help="camera command of per-cell waypoints: IMAGE_START_CAPTURE (image) or DO_DIGICAM_CONTROL")


def add_terrain_arguments(p: argparse.ArgumentParser) -> None:
    """The options of terrain following: the DEM, the tolerance, the clearance, the altitude frame."""
    t = p.add_argument_group("terrain (fly at a constant height above the ground)")
    t.add_argument("--dem", metavar="FILE",
                   help="elevation model (GeoTIFF or any raster GDAL reads, any CRS) covering the field and the take-off"
                        " and landing points: --altitude becomes the height above the ground, kept at every waypoint")
    t.add_argument("--terrain-tolerance", type=float, metavar="M",
                   help=f"with --dem: how far the flight may depart from that height along a leg before a waypoint is"
                        f" added (default {TOLERANCE_M:g})")
    t.add_argument("--min-clearance", type=float, metavar="M",
                   help="with --dem: the flight never comes nearer the ground (default: the altitude less the tolerance)")
    t.add_argument("--altitude-frame", choices=FRAMES,
                   help="with --dem: mission altitudes relative to the take-off point's ground (relative, default) or"
                        " above mean sea level (amsl)")
    t.add_argument("--geoid-height", type=float, metavar="M",
                   help="with --altitude-frame amsl: the geoid's (EGM96's) height above the WGS84 ellipsoid at the field;"
                        " mission.kmz then gives DJI's absolute heights (EGM96, and above the ellipsoid), else heights"
                        " relative to the take-off point")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan a photo-survey mission over a field boundary", description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("field", help="field boundary: any vector file GDAL reads (GeoPackage, shapefile or .zip, KML/KMZ, GeoJSON,"
                                 " FlatGeobuf, File Geodatabase, GML, DXF, ...) in the CRS it declares, or WKT")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the mission files")
    p.add_argument("--takeoff", metavar="LON,LAT", help="take-off point (default: the boundary vertex nearest the centroid)")
    p.add_argument("--landing", metavar="LON,LAT", help="landing point (default: the take-off point)")
    f = p.add_argument_group("field")
    f.add_argument("--feature", type=positive_int, metavar="N",
                   help="the parcel to plan in a file of several: its number from 1, in the layer's order")
    f.add_argument("--where", metavar="SQL", help="the parcel to plan, by an OGR SQL clause on its attributes (\"ID_PARCEL = '123'\")")
    f.add_argument("--layer", metavar="NAME", help="the layer to read, in a file of several (a GeoPackage, a File Geodatabase)")
    f.add_argument("--crs", metavar="CRS", help="coordinate system of a file that declares none (EPSG:2154, ...); default lon/lat")
    f.add_argument("--exclude", action="append", default=[], metavar="FILE", help="more no-fly zones (repeatable), never flown over")
    f.add_argument("--holes", choices=HOLES, default="avoid",
                   help="the field's own holes: avoid (no-fly, legs go round them; default) or overfly (no photos needed, legs may cross)")
    f.add_argument("--repair", action="store_true", help="repair an invalid boundary with make_valid instead of refusing it")
    add_survey_arguments(p)
    add_terrain_arguments(p)
    o = p.add_argument_group("output")
    o.add_argument("--format", default="all", metavar="LIST",
                   help=f"comma-separated subset of: {', '.join(OUTPUTS)} (default all: the MAVLink files, the map and the"
                        " summary, with dji (mission.kmz) for a camera on a DJI Pilot 2 drone and litchi"
                        " (mission.litchi.csv) for one Litchi flies)")
    o.add_argument("--geofence", action="store_true", help="put the field boundary into the plan's geofence (holes as exclusions)")
    o.add_argument("--overwrite", action="store_true",
                   help="replace the mission of another field in --out (by default such a folder is refused); files aerocover did not write are never replaced")
    o.add_argument("--json", action="store_true", help="print summary.json on stdout instead of the text summary")
    o.add_argument("--progress", choices=("auto", "always", "never"), default="auto",
                   help="progress bar on stderr while planning takes over a second (auto: on a terminal)")
    add_fleet_arguments(p)
    add_verbosity(p)
    p.set_defaults(run=run)


class Progress:
    """A one-line progress bar on stderr, shown once planning has run for ``delay`` seconds.

    The planners report ``callback(iteration, best)``; a timer thread calls
    :meth:`tick` every ``every`` seconds, so that a planner that is quiet for
    a while still shows time passing. Time spent is read from ``clock``
    (seconds; tests pass a clock of their own).
    """

    def __init__(self, limit: float | None, stream=None, delay: float = 1.0, every: float = 0.25,
                 clock=time.perf_counter):
        self.limit = limit
        self.stream = stream or sys.stderr
        self.delay = delay
        self.every = every
        self.best: float | None = None
        self.iterations = 0
        self.shown = False
        self._clock = clock
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._t0 = clock()

    def callback(self, iteration: int, best: float) -> None:
        self.iterations = iteration
        self.best = best

    def __enter__(self) -> "Progress":
        self._t0 = self._clock()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()

    def line(self) -> str:
        t = self._clock() - self._t0
        width = 24
        if self.limit:
            done = min(t / self.limit, 1.0)
            bar = "#" * int(done * width) + "." * (width - int(done * width))
            head = f"[{bar}] {t:5.1f} / {self.limit:g} s"
        else:
            head = f"{t:5.1f} s"
        best = f", best {self.best:.1f}" if self.best is not None else ""
        return f"\raerocover: planning {head}{best}   "

    def tick(self) -> None:
        """Redraw the line, once planning has run for ``delay`` seconds."""
        if self._clock() - self._t0 < self.delay:
            return
        self.shown = True
        self.stream.write(self.line())
        self.stream.flush()

    def _loop(self) -> None:
        while not self._stop.wait(self.every):
            self.tick()


def survey_options(args: argparse.Namespace, progress: "Progress | None") -> dict:
    """The keyword arguments a single mission and a fleet share, from the options."""
    return dict(
        camera=args.camera,
        altitude_m=args.altitude,
        gsd_cm=args.gsd,
        front_overlap=args.front_overlap,
        side_overlap=args.side_overlap,
        grid_angle=args.grid_angle,
        speed=args.speed,
        accel=args.accel,
        flight_model=args.flight_model,
        planner=args.planner,
        seed=args.seed,
        time_limit=args.time_limit,
        work=args.work,
        max_cells=args.max_cells,
        allow_high=args.allow_high,
        connectivity=args.connectivity,
        trigger=args.trigger,
        waypoints=args.waypoints,
        max_items=args.max_items,
        pattern=args.pattern,
        holes=args.holes,
        cells=args.cells,
        min_views=args.min_views,
        heading=args.heading,
        endurance_min=args.endurance,
        split_missions=args.split,
        exclude=args.exclude,
        repair=args.repair,
        callback=progress.callback if progress else None,
    )


def plan_options(args: argparse.Namespace, terrain: dict | None = None, extra: dict | None = None):
    """The :class:`~aerocover.options.PlanOptions` of the options (:func:`survey_options`, and ``extra``), and the
    :class:`~aerocover.options.TerrainOptions` of ``terrain`` (:func:`terrain_options`), checked."""
    from ..options import plan_options as make

    keywords = survey_options(args, None)
    del keywords["callback"]
    return make(None, None, {**keywords, **(extra or {}), **(terrain or {})})


def terrain_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of terrain following, from ``--dem`` and the options that need it."""
    given = [name for name, value in (("--terrain-tolerance", args.terrain_tolerance), ("--min-clearance", args.min_clearance),
                                      ("--altitude-frame", args.altitude_frame), ("--geoid-height", args.geoid_height))
             if value is not None]
    if args.dem is None:
        if given:
            raise InputError(f"{given[0]} needs --dem, an elevation model to follow")
        return {}
    if args.geoid_height is not None and args.altitude_frame != "amsl":
        raise InputError("--geoid-height needs --altitude-frame amsl: relative altitudes need no vertical datum")
    out = dict(dem=args.dem, terrain_tolerance_m=TOLERANCE_M if args.terrain_tolerance is None else args.terrain_tolerance,
               min_clearance_m=args.min_clearance, altitude_frame=args.altitude_frame or "relative")
    if args.geoid_height is not None:
        out["geoid_height_m"] = args.geoid_height
    return out


def input_files(args: argparse.Namespace) -> list[str]:
    """The files a plan is made from (the field, its exclusions, the DEM, the fleet file): no output may replace one."""
    return [str(p) for p in (args.field, *args.exclude, getattr(args, "dem", None), getattr(args, "fleet", None)) if p]


def check_limits(args: argparse.Namespace) -> None:
    """Refuse a ``--time-limit`` or ``--work`` that is not a positive number (plan, batch and tour)."""
    if args.time_limit is not None and not args.time_limit > 0:
        raise InputError("--time-limit must be positive seconds")
    if args.work is not None and not (args.work > 0 and math.isfinite(args.work)):
        raise InputError("--work must be positive work-seconds")


def with_progress(progress: "Progress | None", func, *args, **kwargs):
    """``func(*args, **kwargs)``, with the progress bar shown while it runs."""
    if progress is None:
        return func(*args, **kwargs)
    with progress:
        return func(*args, **kwargs)


def ground_station_options(args: argparse.Namespace, formats: list[str]) -> dict:
    """What DJI's ground stations need of the plan, checked before planning: the waypoints their files hold
    (cut into sorties with ``--split``), and the speeds they fly."""
    if "dji" in formats or "litchi" in formats:
        from ..mission.export import dji, litchi

        lo, hi = dji.SPEED_RANGE_M_S
        if "dji" in formats and not lo <= args.speed <= hi:
            raise InputError(f"--format dji: DJI's waylines fly {lo:g} to {hi:g} m/s (WPML autoFlightSpeed), not --speed {args.speed:g}")
        if "litchi" in formats and not 0 < args.speed <= litchi.MAX_SPEED_M_S:
            raise InputError(f"--format litchi: Litchi flies waypoint missions at up to {litchi.MAX_SPEED_M_S:g} m/s,"
                             f" not --speed {args.speed:g}")
    from ..mission.export.write import waypoint_limit

    limit = waypoint_limit(formats)
    return {"waypoint_limit": limit} if limit is not None else {}


def run(args: argparse.Namespace) -> int:
    # the field pipeline (shapely, pyproj, the planners, matplotlib) is loaded only to plan, not for --help
    from ..field import read_field
    from ..io import MANIFEST, FolderLock, OutputFolder, check_path, refuse_inputs
    from ..mission import parse_formats, plan_field, summary_text, write_outputs
    from ..mission.export.write import field_identity

    formats = parse_formats(args.format, args.camera)
    show = args.progress == "always" or (args.progress == "auto" and sys.stderr.isatty() and not args.quiet)
    check_limits(args)
    progress = Progress(args.time_limit) if show else None
    terrain = terrain_options(args)
    # the field read, and the output folder checked, before any planning
    check_path(args.out, "--out")
    args.inputs = input_files(args)
    fleet = wants_fleet(args)
    names = [OUTPUTS[k] for k in formats if not fleet or k in ("png", "summary")]
    refuse_inputs(args.inputs, [Path(args.out) / n for n in [*names, MANIFEST]])
    args.field = read_field(args.field, exclude=args.exclude, repair=args.repair,
                            layer=args.layer, feature=args.feature, where=args.where, crs=args.crs)
    with FolderLock(args.out):  # one run at a time writes to a folder
        OutputFolder(args.out, field_identity(args.field), overwrite=args.overwrite, inputs=args.inputs).check(names)
        if fleet:
            return run_fleet_plan(args, formats, progress, terrain)
        options, following = plan_options(args, terrain, ground_station_options(args, formats))
        plan = with_progress(progress, plan_field, args.field, options, takeoff=args.takeoff, landing=args.landing,
                             terrain=following, callback=progress.callback if progress else None)
        write_outputs(plan, args.out, formats, geofence=args.geofence, overwrite=args.overwrite, inputs=args.inputs)
    if args.json:
        json.dump(plan.summary(), sys.stdout, indent=1)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(summary_text(plan))
        if len(plan.sorties) > 1:
            tops = [OUTPUTS[k] for k in formats if k in ("png", "summary")]
            print(f"  files        sortie1/ ... sortie{len(plan.sorties)}/ (one mission each){''.join(', ' + t for t in tops)} in {args.out}")
        else:
            print(f"  files        {', '.join(OUTPUTS[k] for k in formats)} in {args.out}")
    return 0
