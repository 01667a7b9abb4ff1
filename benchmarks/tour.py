"""``aerocover tour`` on layers of 8, 15 and 30 real parcels round one base, against two baselines.

    python benchmarks/tour.py [--sizes 8,15,30] [--work W] [--time-limit S] [--out docs/benchmarks.md]

The layers are made from real boundaries, without downloads: the shared
fields and the world fields of at most 3.5 ha (the size of vineyard, orchard
and smallholding parcels), each read with :func:`aerocover.field.read_field`,
kept whole (no scaling, no clipping) and moved in metres (translated, and
each use of a boundary after its first turned by a further quarter turn)
to lie within 500 m of a base, at least 10 m apart. Positions are
taken nearest the base first, on a spiral of candidates, so that the layer
is a compact holding as the French RPG shows them. Each layer is a
GeoPackage (pyogrio) whose attributes keep every parcel's source file,
licence and attribution.

Each layer is planned once by :func:`aerocover.tour.plan_tour` (camera
phantom4rtk at 60 m, 25-minute batteries of which 5 are kept, the planner
``auto`` with ``--time-limit``, seed 0). From the same run:

- *alone*: each parcel flown alone from the base, as ``aerocover plan
  --takeoff BASE --landing BASE`` (and ``aerocover batch`` with the base as
  every parcel's take-off and landing) flies it: the same grid, routes and
  sortie cutter;
- *nearest neighbour*: from the base, always on to the nearest entry of a
  parcel not yet flown, a new battery when the next would not fit, each
  sortie then flown and timed exactly as the tour's are;
- *tour*: PyVRP's routes.

Batteries are sorties; minutes are the flight model's, climbs and descents
included. The lower bound and its gap are on the router's times (each piece
timed from rest to rest, an upper bound of the flown time): the least
coverage of every parcel, half its cheapest transits in and out, a climb and
a descent per battery. The machine should be otherwise idle.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyogrio.raw
import shapely
from shapely import affinity

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from aerocover.field import read_field, utm_for  # noqa: E402
from docs_section import replace_section  # noqa: E402

#: The base: in the vineyards of the Hérault (where the shared RPG vineyards lie), lon/lat.
BASE = (3.1968, 43.3808)
#: Farthest point of a parcel from the base: 500 m less the half diagonal of a photo at 60 m (cells beyond the edges).
REACH_M = 440.0
GAP_M = 10.0
MAX_HA = 3.5


def pool() -> list[tuple[str, object, dict]]:
    """The real boundaries of at most :data:`MAX_HA` ha, smallest first: (file name, metres polygon about its centroid, properties)."""
    out = []
    shared = ROOT.parent / "shared"
    if not shared.is_dir():
        shared = ROOT.parent.parent / "shared"
    for folder in ("fields", "fields-world"):
        for path in sorted((shared / folder).glob("*.geojson")):
            f = read_field(path)
            if f.area_ha > MAX_HA:
                continue
            c = f.utm.centroid
            local = affinity.translate(f.utm, -c.x, -c.y)
            props = f.properties
            out.append((path.name, local, {"source": f"shared/{folder}/{path.name}",
                                            "licence": str(props.get("licence") or props.get("license") or ""),
                                            "attribution": str(props.get("attribution") or "")}))
    return sorted(out, key=lambda t: t[1].area)


def layout(n: int) -> list[tuple[str, object, dict]]:
    """``n`` parcels: the pool's boundaries in turn (a further quarter turn for each use after the first),
    placed nearest the base first, whole and apart, within :data:`REACH_M` of it.

    Beyond 15 parcels only the boundaries of at most 1.5 ha are used again and again: 30 parcels of the whole
    pool would not fit in the disk of 500 m.
    """
    boundaries = pool()
    if n > 15:
        boundaries = [b for b in boundaries if b[1].area <= 1.5e4]
    chosen = []
    for k in range(n):
        name, poly, props = boundaries[k % len(boundaries)]
        turn = 90 * (k // len(boundaries))
        chosen.append((name, affinity.rotate(poly, turn, origin=(0, 0)) if turn else poly, props, turn))
    chosen.sort(key=lambda t: -t[1].area)  # the largest placed first
    placed: list = []
    out = []
    # candidate centres on rings out from the base, 6 m apart
    cand = []
    for r in np.arange(0.0, REACH_M, 6.0):
        m = max(1, int(2 * math.pi * r / 6.0))
        for a in np.arange(m) * 2 * math.pi / m:
            cand.append((r * math.cos(a), r * math.sin(a)))
    for name, poly, props, turn in chosen:
        for turn_try in (0, 90, 180, 270):
            shape = affinity.rotate(poly, turn_try, origin=(0, 0)) if turn_try else poly
            spot = None
            reach = float(np.hypot(*np.asarray(shape.exterior.coords).T).max())
            taken = shapely.union_all(placed).buffer(GAP_M) if placed else None
            if taken is not None:
                shapely.prepare(taken)
            for x, y in cand:
                if math.hypot(x, y) - reach > REACH_M:
                    break  # the rings only grow
                g = affinity.translate(shape, x, y)
                if float(np.hypot(*np.asarray(g.exterior.coords).T).max()) > REACH_M:
                    continue
                if taken is None or not taken.intersects(g):
                    spot = g
                    break
            if spot is not None:
                break
        if spot is None:
            raise SystemExit(f"no room within {REACH_M:g} m for {n} parcels ({name} left over)")
        placed.append(spot)
        out.append((name, spot, dict(props, turned_deg=(turn + turn_try) % 360)))
    return out


def write_layer(path: Path, parcels) -> None:
    """The parcels as a GeoPackage in lon/lat, each with its source, licence and attribution."""
    proj = utm_for(*BASE)
    bx, by = (float(np.asarray(v).ravel()[0]) for v in proj.forward([BASE[0]], [BASE[1]]))
    geoms = [shapely.to_wkb(proj.to_lonlat(affinity.translate(p, bx, by))) for _, p, _ in parcels]
    cols = {"code": [f"P{k + 1:02d}" for k in range(len(parcels))], "boundary": [n for n, _, _ in parcels],
            "source": [p["source"] for _, _, p in parcels], "licence": [p["licence"] for _, _, p in parcels],
            "attribution": [p["attribution"] for _, _, p in parcels],
            "turned_deg": [str(p["turned_deg"]) for _, _, p in parcels]}
    pyogrio.raw.write(str(path), np.array(geoms, dtype=object), [np.array(v, dtype=object) for v in cols.values()],
                      fields=list(cols), geometry_type="Polygon", crs="EPSG:4326", driver="GPKG", layer="parcels")


def nearest_neighbour_exact(tour) -> tuple[int, float]:
    """The nearest-neighbour baseline on the tour's own options, each sortie flown and timed as the tour's."""
    from aerocover.tour.assemble import assemble
    from aerocover.tour.plan import route_legs, transit_zones
    from aerocover.tour.route import nearest_neighbour

    model, services, setup = tour.model, list(tour.services), tour.setup
    zones = transit_zones(list(tour.parcels), setup)
    batteries, seconds = 0, 0.0
    for r in nearest_neighbour(model):
        s = assemble(route_legs(model, services, r), setup, zones)
        assert s.time_s <= setup.usable_s + 1e-6
        batteries += 1
        seconds += s.time_s
        for c in r:
            si, k = model.options[c]
            opt = services[si].options[k]
            batteries += len(opt.fixed)
            seconds += opt.fixed_s
    return batteries, seconds


def run(n: int, work_s: float | None, time_limit: float | None, work: Path) -> dict:
    from aerocover.tour import plan_tour

    parcels = layout(n)
    layer = work / f"holding-{n}.gpkg"
    write_layer(layer, parcels)
    t0 = time.perf_counter()
    tour = plan_tour(layer, BASE, id_field="code", altitude_m=60.0, endurance_min=25.0, reserve_min=5.0,
                     planner="auto", work=work_s, time_limit=time_limit, seed=0)
    seconds = time.perf_counter() - t0
    nn_b, nn_s = nearest_neighbour_exact(tour)
    lb_b, lb_s = tour.bound
    better = min(tour.alone_s, nn_s)
    return {
        "parcels": n, "ha": sum(p.area for _, p, _ in parcels) / 1e4, "boundaries": len({b for b, _, _ in parcels}),
        "alone_b": tour.alone_batteries, "alone_min": tour.alone_s / 60, "nn_b": nn_b, "nn_min": nn_s / 60,
        "tour_b": tour.batteries, "tour_min": tour.total_s / 60,
        "fewer_pct": 100 * (1 - tour.batteries / tour.alone_batteries),
        "vs_better_pct": 100 * (tour.total_s / better - 1),
        "pyvrp_s": tour.routing.runtime_s, "iterations": tour.routing.iterations, "clients": tour.model.n,
        "lb_b": lb_b, "lb_min": lb_s / 60, "routed_min": tour.routed_s / 60,
        "gap_pct": 100 * (tour.routed_s / lb_s - 1), "seconds": seconds,
        "reach_m": max(s.max_distance_m for s in tour.sorties),
    }


def table(rows: list[dict], command: str) -> str:
    lines = [
        "## Many small parcels from one base (`benchmarks/tour.py`)",
        "",
        f"`{command}` ({platform.python_implementation()} {platform.python_version()}, 2 shared cores). Layers of real",
        "boundaries of at most 3.5 ha (the shared and world fields; for 30 parcels the five of at most 1.5 ha, thirty",
        "larger ones do not fit), each kept whole, moved to lie within 500 m of a base and at least 10 m apart, each use",
        "of a boundary after its first turned by a further quarter turn; camera",
        "phantom4rtk at 60 m, 25-minute batteries with 5 kept (20 min a sortie, climb and descent included), the planner",
        "`auto` ending by its work (`--work`; default the planner's, by the grid's size), seed 0. *Alone*: each parcel",
        "flown alone from the base, as `aerocover plan --takeoff BASE --landing BASE` (and `batch` with the base as every",
        "take-off and landing) flies it. *NN*: the parcels taken",
        "in nearest-neighbour order from the base, packed greedily into batteries, flown through the same corners and",
        "timed as the tour's. Minutes are the flight model's (ArduPilot Copter, climbs and descents included).",
        "",
        "| parcels | ha | alone: batteries, min | NN: batteries, min | tour: batteries, min | fewer batteries than alone | time against the better baseline | PyVRP s (iterations, clients) | lower bound: batteries, min | gap | farthest waypoint m | planning s |",
        "|---:|---:|---|---|---|---:|---:|---|---|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['parcels']} ({r['boundaries']} boundaries) | {r['ha']:.1f} | {r['alone_b']}, {r['alone_min']:.1f} |"
            f" {r['nn_b']}, {r['nn_min']:.1f} | **{r['tour_b']}, {r['tour_min']:.1f}** | {r['fewer_pct']:.0f} % |"
            f" {r['vs_better_pct']:+.1f} % | {r['pyvrp_s']:.1f} ({r['iterations']}, {r['clients']}) |"
            f" {r['lb_b']}, {r['lb_min']:.1f} | {r['gap_pct']:.1f} % | {r['reach_m']:.0f} | {r['seconds']:.0f} |")
    lines += [
        "",
        "The target was at least 25 % fewer batteries than the parcels flown alone and a total time within 5 % of the",
        "better baseline or under it. The lower bound and the gap are on the router's times (every piece timed from rest",
        "to rest, which bounds the flown time from above: the tour flies {:.1f} to {:.1f} % faster than they say);".format(
            min(100 * (1 - r["tour_min"] / r["routed_min"]) for r in rows),
            max(100 * (1 - r["tour_min"] / r["routed_min"]) for r in rows)),
        "the bound is each parcel's least coverage, half its cheapest transits in and out and a climb and descent per",
        "battery, so part of the gap is the bound's.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="8,15,30")
    ap.add_argument("--work", type=float, default=None,
                    help="work-seconds of each planner run (default: the planner's, by the grid's size)")
    ap.add_argument("--time-limit", type=float, default=None, help="seconds of each planner run at most (default: none)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"))
    args = ap.parse_args()
    command = "python benchmarks/tour.py " + " ".join(sys.argv[1:]) if sys.argv[1:] else "python benchmarks/tour.py"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(s) for s in args.sizes.split(",")):
            row = run(n, args.work, args.time_limit, Path(tmp))
            print(row, flush=True)
            rows.append(row)
    text = table(rows, command.strip())
    print(text)
    replace_section(Path(args.out), "tour", text)


if __name__ == "__main__":
    main()
