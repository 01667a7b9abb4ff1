"""``aerocover batch`` on a generated layer: parcels per minute, speed-up, client memory, one core against two.

    python benchmarks/batch.py [--parcels 200] [--dry-parcels 10000] [--time-limit 2] [--out docs/batch.md]

The layer is reproducible without downloads: a seeded farmland of parcels
cut from a grid of blocks in western France (lon -0.3), each block split
into two to four strips of 0.3 to 2.5 ha, a few with a pond (a hole),
written as a GeoPackage in Lambert-93 as a register publishes it. Then

1. the same ``--parcels`` planned with 1 and with 2 worker processes (one
   solver thread each): parcels per minute and the speed-up;
2. the same planned with 1 worker and 2 solver threads per parcel: the
   flight minutes in total against those of one thread per parcel;
3. a dry run over ``--dry-parcels`` (read and gridded at a fixed grid angle,
   not planned) with 2 workers: the peak memory of the client process, which
   holds the scheduler of the local cluster too.

Each run is ``aerocover batch`` as a user types it, on a fresh cluster, its
client's memory sampled every 0.2 s (psutil, which Dask depends on); the
machine should be otherwise idle. "batch seconds" are those of the parcels
(``batch.json``), "wall seconds" include starting and stopping the cluster.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyogrio.raw
import pyproj
import shapely
from shapely.geometry import Polygon, box


LON0, LAT0 = -0.30, 45.40


def farmland(n: int, seed: int = 7) -> list[Polygon]:
    """``n`` parcels: blocks of about 250 x 160 m in rows, cut into 2 to 4 strips, a few with a pond."""
    rng = np.random.default_rng(seed)
    m_lon = 1 / (111_320 * np.cos(np.radians(LAT0)))
    m_lat = 1 / 111_130
    parcels: list[Polygon] = []
    block = 0
    while len(parcels) < n:
        row, col = divmod(block, 40)
        x0, y0 = col * 270.0, row * 180.0
        w, h = rng.uniform(180, 250), rng.uniform(110, 160)
        cuts = np.sort(rng.uniform(0.2, 0.8, size=int(rng.integers(1, 4))))
        edges = np.concatenate([[0.0], cuts, [1.0]]) * w
        for a, b in zip(edges[:-1], edges[1:]):
            if b - a < 40:
                continue
            p = box(x0 + a, y0, x0 + b, y0 + h)
            skew = rng.uniform(-12, 12)
            p = shapely.affinity.skew(p, xs=skew * 0.2, origin=(x0, y0))
            if rng.random() < 0.1 and b - a > 90:
                cx, cy = x0 + (a + b) / 2, y0 + h / 2
                p = Polygon(p.exterior.coords, [box(cx - 12, cy - 9, cx + 12, cy + 9).exterior.coords])
            parcels.append(shapely.transform(p, lambda xy: np.column_stack([LON0 + xy[:, 0] * m_lon, LAT0 + xy[:, 1] * m_lat])))
            if len(parcels) == n:
                break
        block += 1
    return parcels


def write_layer(path: Path, parcels: list[Polygon]) -> Path:
    tr = pyproj.Transformer.from_crs(4326, 2154, always_xy=True)
    geoms = np.array([shapely.to_wkb(shapely.transform(p, lambda xy: np.column_stack(tr.transform(xy[:, 0], xy[:, 1]))))
                      for p in parcels], dtype=object)
    codes = np.array([f"P{k + 1:05d}" for k in range(len(parcels))], dtype=object)
    pyogrio.raw.write(str(path), geoms, [codes], fields=["code"], geometry_type="Polygon", crs="EPSG:2154", driver="GPKG",
                      layer="parcels")
    return path


def run(layer: Path, out: Path, *, workers: int, threads: int, limit: int, time_limit: float, dry_run: bool = False) -> dict:
    """``aerocover batch`` as a user runs it; its numbers, and the peak memory of its own process (the client)."""
    import psutil

    words = [sys.executable, "-m", "aerocover", "batch", str(layer), "--out", str(out), "--workers", str(workers),
             "--threads", str(threads), "--limit", str(limit), "--id-field", "code", "--altitude", "60",
             "--time-limit", f"{time_limit:g}", "--format", "plan,waypoints,summary", "-q"]
    if dry_run:
        words += ["--dry-run", "--grid-angle", "0"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(words)
    client = psutil.Process(proc.pid)
    peak = 0
    while proc.poll() is None:
        try:
            peak = max(peak, client.memory_info().rss)
        except psutil.NoSuchProcess:
            break
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 5):
        raise SystemExit(f"aerocover batch exited with {proc.returncode}")
    doc = json.loads((out / "batch.json").read_text())
    ok = [r for r in doc["rows"] if r["status"] in ("planned", "gridded")]
    return {
        "workers": workers, "threads": threads, "parcels": doc["parcels"], "ok": len(ok), "failed": doc["failed"],
        "seconds": doc["seconds"], "wall": wall, "per_min": 60 * doc["parcels"] / doc["seconds"],
        "flight_min": sum(r.get("flight_min") or 0 for r in ok), "cells": sum(r.get("cells") or 0 for r in ok),
        "rss_mb": peak / 2**20,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parcels", type=int, default=200)
    ap.add_argument("--dry-parcels", type=int, default=10_000)
    ap.add_argument("--time-limit", type=float, default=2.0)
    ap.add_argument("--out", type=Path, help="write the tables (Markdown) here")
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="aerocover-batch-"))
    try:
        layer = write_layer(work / "farmland.gpkg", farmland(max(args.parcels, args.dry_parcels)))
        ha = [abs(pyproj.Geod(ellps="WGS84").geometry_area_perimeter(shapely.orient_polygons(p))[0]) / 1e4
              for p in farmland(args.parcels)]
        runs = []
        for workers, threads in ((1, 1), (2, 1), (1, 2)):
            r = run(layer, work / f"w{workers}t{threads}", workers=workers, threads=threads, limit=args.parcels,
                    time_limit=args.time_limit)
            runs.append(r)
            print(r, file=sys.stderr, flush=True)
        dry = run(layer, work / "dry", workers=2, threads=1, limit=args.dry_parcels, time_limit=args.time_limit, dry_run=True)
        print(dry, file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    one, two, wide = runs
    lines = [
        f"Layer: {args.parcels} generated parcels of {min(ha):.2f} to {max(ha):.2f} ha ({sum(ha):.0f} ha in all), GeoPackage in"
        f" Lambert-93; Phantom 4 RTK at 60 m, planner auto, --time-limit {args.time_limit:g}, seed 0.",
        "",
        "| workers | solver threads per parcel | parcels | failed | batch seconds | wall seconds | parcels per minute | flight minutes in all |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in runs:
        lines.append(f"| {r['workers']} | {r['threads']} | {r['parcels']} | {r['failed']} | {r['seconds']:.0f} | {r['wall']:.0f} |"
                     f" {r['per_min']:.1f} | {r['flight_min']:.1f} |")
    lines += [
        "",
        f"- speed-up of 2 workers over 1: **{two['per_min'] / one['per_min']:.2f}** (target at least 1.8)",
        f"- flight minutes, 2 solver threads per parcel against 1: **{100 * (wide['flight_min'] / one['flight_min'] - 1):+.2f} %**"
        " (target within 2 %)",
        f"- dry run over {dry['parcels']} parcels (read and gridded at a fixed angle, 2 workers): {dry['seconds']:.0f} s,"
        f" {dry['cells']} cells; peak memory of the client process (the scheduler of the local cluster included, the workers"
        f" not) **{dry['rss_mb']:.0f} MB**"
        " (target below 500 MB)",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text("## Batches on Dask (`benchmarks/batch.py`)\n\n"
                            f"    python benchmarks/batch.py --parcels {args.parcels} --dry-parcels {args.dry_parcels}"
                            f" --time-limit {args.time_limit:g}\n\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
