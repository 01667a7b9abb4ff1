"""Terrain following over the shared real fields: a synthetic slope under each, planned with and without ``--dem``.

    python benchmarks/terrain.py [--fields DIR] [--grade 0.15] [--bearings 0,45,90] [--hill]
                                 [--speed 5] [--time-limit 5] [--out docs/terrain.md] [--section terrain]

For every field it plans the mission without a DEM (every waypoint at the
altitude above the take-off point: level flight), and then, for each
bearing, over a plane rising ``--grade`` (15 %) towards that bearing
(degrees clockwise from north), written as a GeoTIFF in the field's UTM
zone with 2 m pixels; with ``--hill`` also over a round hill 40 m high
(a Gaussian whose sigma is a quarter of the field's larger side, so the
smaller the field the steeper its flanks) centred on the field. Each row: photos, waypoints added for the terrain, mission
items, flight minutes (climb and descent included) without and with
terrain following, the grid angle each chose, the seconds the vertical
speed limits add, and the height above the ground of the photos: for the
level mission over that ground (what flying without the DEM would give)
and for the terrain mission. Camera Phantom 4 RTK at 60 m, 75/70 %
overlap, the default route choice (``--pattern auto``) with a short
planner time limit, seed 0. The level mission does not depend on the
ground, so it is planned once per field.

The DEMs are written to a temporary folder and removed; nothing else is
written except the ``--out`` section.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from aerocover.errors import AerocoverError  # noqa: E402
from aerocover.field import read_field  # noqa: E402
from aerocover.mission import plan_field  # noqa: E402


def write_dem(path: Path, field, ground, res: float = 2.0, pad: float = 300.0) -> None:
    """A GeoTIFF of ``ground(x, y)`` (UTM metres) over the field and ``pad`` metres around it."""
    import rasterio
    from rasterio.transform import from_origin

    x0, y0, x1, y1 = field.utm.bounds
    left, top = x0 - pad, y1 + pad
    w, h = int(math.ceil((x1 - x0 + 2 * pad) / res)), int(math.ceil((y1 - y0 + 2 * pad) / res))
    X, Y = np.meshgrid(left + res * (np.arange(w) + 0.5), top - res * (np.arange(h) + 0.5))
    with rasterio.open(path, "w", driver="GTiff", width=w, height=h, count=1, dtype="float32",
                       crs=f"EPSG:{field.projection.epsg}", transform=from_origin(left, top, res, res)) as dst:
        dst.write(np.asarray(ground(X, Y), dtype="float32"), 1)


def slope(field, grade: float, bearing: float):
    cx, cy = field.utm.centroid.x, field.utm.centroid.y
    b = math.radians(bearing)
    return lambda x, y: 200.0 + grade * ((x - cx) * math.sin(b) + (y - cy) * math.cos(b))


def hill(field) -> tuple[str, object]:
    """A round hill 40 m high on the field's centroid, sigma a quarter of the field's larger side, and its name."""
    cx, cy = field.utm.centroid.x, field.utm.centroid.y
    x0, y0, x1, y1 = field.utm.bounds
    sigma = max(x1 - x0, y1 - y0) / 4
    steepest = 40.0 / sigma * math.exp(-0.5)  # at sigma from the top
    name = f"hill 40 m, sigma {sigma:.0f} m (up to {100 * steepest:.0f} %)"
    return name, lambda x, y: 200.0 + 40.0 * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sigma**2))


def level_heights(plan, ground) -> tuple[float, float]:
    """Height above ``ground`` of the photos of a mission flown level at its altitude above the take-off point."""
    shots = np.vstack([s.waypoints.shots_xy for s in plan.sorties])
    tk = plan.takeoff_m
    agl = plan.survey.altitude_m + ground(tk[0], tk[1]) - ground(shots[:, 0], shots[:, 1])
    return float(agl.min()), float(agl.max())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fields", type=Path, default=ROOT.parent / "shared" / "fields")
    ap.add_argument("--grade", type=float, default=0.15, help="rise of the plane per metre (default 0.15)")
    ap.add_argument("--bearings", default="0,45,90", help="bearings of the uphill direction, degrees (default 0,45,90)")
    ap.add_argument("--hill", action="store_true", help="also a round hill 40 m high under each field")
    ap.add_argument("--speed", type=float, default=5.0)
    ap.add_argument("--time-limit", type=float, default=5.0)
    ap.add_argument("--out", type=Path, default=None, help="markdown file whose section to replace")
    ap.add_argument("--section", default="terrain", help="the tagged section of --out to replace (default terrain)")
    args = ap.parse_args(argv)
    paths = sorted(args.fields.glob("*.geojson"))
    if not paths:
        print(f"no *.geojson fields in {args.fields}", file=sys.stderr)
        return 2
    bearings = [float(b) for b in args.bearings.split(",") if b.strip()]
    kw = dict(camera="phantom4rtk", altitude_m=60.0, time_limit=args.time_limit, seed=0, speed=args.speed)
    lines: list[str] = []

    def emit(line: str) -> None:
        print(line, flush=True)
        lines.append(line)

    t_all = time.perf_counter()
    emit("| field | ha | ground | photos | added waypoints | items | min level | min terrain | change |"
         " angle level | angle terrain | vertical limits s | photos above ground, level m | photos above ground, terrain m | plan s |")
    emit("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for p in paths:
            field = read_field(p)
            t0 = time.perf_counter()
            try:
                level = plan_field(field, **kw)
            except AerocoverError as e:
                emit(f"| {p.stem} | {field.area_ha:.2f} | | error: {e} |" + " |" * 11)
                continue
            t_level = time.perf_counter() - t0
            ls = level.summary()
            grounds = [(f"{100 * args.grade:g} % up {b:g} deg", slope(field, args.grade, b)) for b in bearings]
            if args.hill:
                grounds.append(hill(field))
            for name, ground in grounds:
                dem = Path(tmp) / f"{p.stem}.tif"
                write_dem(dem, field, ground)
                t0 = time.perf_counter()
                try:
                    plan = plan_field(field, dem=dem, **kw)
                except AerocoverError as e:
                    emit(f"| {p.stem} | {field.area_ha:.2f} | {name} | error: {e} |" + " |" * 11)
                    continue
                seconds = time.perf_counter() - t0
                s = plan.summary()
                t = s["terrain"]
                lo, hi = level_heights(level, ground)
                before, after = level.total_time_s() / 60, plan.total_time_s() / 60
                change = 100 * (after / before - 1)
                emit(
                    f"| {p.stem} | {field.area_ha:.2f} | {name} | {s['route']['photos']} | {t['waypoints_added']} |"
                    f" {s['mission']['items']} | {before:.2f} | {after:.2f} | {change if abs(change) >= 0.05 else 0.0:+.1f} % |"
                    f" {ls['grid']['angle_deg']:.0f} | {s['grid']['angle_deg']:.0f} | {t['vertical_limit_s']:.1f} |"
                    f" {lo:.1f} - {hi:.1f} | {t['photo_height_above_ground_m']['min']:.1f} -"
                    f" {t['photo_height_above_ground_m']['max']:.1f} | {t_level:.0f} + {seconds:.0f} |"
                )
    total = time.perf_counter() - t_all
    print(f"\n{total:.0f} s in all", flush=True)
    if args.out is not None:
        from docs_section import replace_section

        command = (f"python benchmarks/terrain.py --grade {args.grade:g} --bearings {args.bearings}"
                   f"{' --hill' if args.hill else ''} --speed {args.speed:g} --time-limit {args.time_limit:g}"
                   f" --out docs/{args.out.name}{'' if args.section == 'terrain' else ' --section ' + args.section}")
        body = "\n".join([
            f"Made by `{command}` in {total:.0f} s on 2 cores shared with other work. Minutes are whole"
            " flights, the take-off climb and the landing included; *level* is the mission planned without a DEM"
            " (flown at 60 m above the take-off point whatever the ground), *terrain* the one planned with it.",
            "", *lines])
        replace_section(args.out, args.section, body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
