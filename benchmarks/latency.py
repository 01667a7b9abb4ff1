"""How long ``aerocover`` takes as a whole process: the quick commands, and small fields planned end to end.

    python benchmarks/latency.py [--runs 7] [--fields FILE ...] [--time-limit 30] [--out docs/benchmarks.md]

Each command is run as a user runs it, ``python -m aerocover ...`` in a
fresh process (the aerocover of this checkout), once to warm the caches
(numba's compiled kernels, the operating system's file cache) and then
``--runs`` times: the median, least and most wall-clock seconds, and the
median CPU seconds of the process (user and system), which other jobs on the
machine inflate less than the wall clock.

The commands: ``aerocover --help``, ``aerocover plan --help``,
``aerocover cameras``, ``aerocover --version``, and ``aerocover plan`` over
each field of ``--fields`` (default the bundled example) with the demo's
options (``--camera phantom4rtk --altitude 60``; the bundled example with
the demo's take-off and landing points, other fields with the default one,
the boundary vertex nearest the centroid), every file and the map written to
a temporary folder. A field file is read where it is (``../shared/fields``
and ``../shared/fields-world`` name the sources and licences of theirs).

For the plans, a second table splits the median run into stages, from
``-v``'s log and ``summary.json``: the grid search, the route and mission
(planners, views, sorties), writing the files and the map, and the rest
(the interpreter's start and end, imports, reading the field).

Two more measures say where a plan's time goes: the bundled example
planned with neither the grid search nor a planner (``--grid-angle 140
--pattern lawnmower``: the interpreter, the imports, reading the field, one
grid, the views, the files and the map), and each field planned again and
again in one process, as the Python API and a batch's workers plan
(``plan_field`` and ``write_outputs``, after one plan that loads the
modules): the same work without the imports.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

SECTION_TAG = "latency"
SECTION_TITLE = "## How long a command takes"

EXAMPLE = ROOT / "examples" / "fr_vineyard_rpg2022_846.geojson"
#: The demo's take-off and landing points (``make demo``), for the bundled example.
DEMO_POINTS = {EXAMPLE.name: ["--takeoff", "3.19680,43.38079", "--landing", "3.19636,43.38180"]}

QUICK = [["--help"], ["plan", "--help"], ["cameras"], ["--version"]]

_GRID = re.compile(r"aerocover: grid: (\d+) cells .*\(([\d.]+) s\)$", re.M)
_FIELD = re.compile(r"aerocover: field .*\(([\d.]+) s\)$", re.M)
_WROTE = re.compile(r"aerocover: wrote \d+ file\(s\) to .*\(([\d.]+) s\)$", re.M)


@dataclass
class Timing:
    """The runs of one command."""

    label: str
    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    stages: list[dict] = field(default_factory=list)  # plans only, one per run

    def median_run(self) -> int:
        order = sorted(range(len(self.wall)), key=self.wall.__getitem__)
        return order[len(order) // 2]


def run_once(argv: list[str], env: dict) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall and CPU seconds of one ``python -m aerocover ARGV`` process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "aerocover", *argv], capture_output=True, text=True, env=env,
                          cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"aerocover {' '.join(argv)} failed ({proc.returncode}):\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc


def plan_stages(stderr: str, out: Path, wall: float) -> dict:
    """Seconds of the stages of one plan, from its ``-v`` log and its ``summary.json``."""
    grid, fld, wrote = _GRID.search(stderr), _FIELD.search(stderr), _WROTE.search(stderr)
    if not (grid and fld and wrote):
        raise SystemExit(f"the -v log lacks a stage line:\n{stderr}")
    planned = float(json.loads((out / "summary.json").read_text())["timing"]["runtime_s"])
    grid_s = float(grid.group(2)) - float(fld.group(1))  # the log's times count from the start of planning
    return {
        "cells": int(grid.group(1)),
        "grid": grid_s,
        "route": planned - float(grid.group(2)),
        "files": float(wrote.group(1)),
        "rest": wall - planned - float(wrote.group(1)) + float(fld.group(1)),
    }


def measure(label: str, argv: list[str], runs: int, env: dict, out: Path | None = None) -> Timing:
    t = Timing(label)
    run_once(argv, env)  # warm-up, not counted
    for _ in range(runs):
        wall, cpu, proc = run_once(argv, env)
        t.wall.append(wall)
        t.cpu.append(cpu)
        if out is not None:
            t.stages.append(plan_stages(proc.stderr, out, wall))
    print(f"{label}: median {statistics.median(t.wall):.3f} s", file=sys.stderr, flush=True)
    return t


#: Plans a field ``runs`` times in one process after one that loads the modules, and prints each one's seconds.
WARM = """
import json, sys, tempfile, time
from aerocover import plan_field, write_outputs
path, runs, points = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
times = []
with tempfile.TemporaryDirectory() as tmp:
    for k in range(runs + 1):
        t = time.perf_counter()
        plan = plan_field(path, camera="phantom4rtk", altitude_m=60, **points)
        write_outputs(plan, f"{tmp}/{k}", ["all"])
        times.append(time.perf_counter() - t)
print(json.dumps(times[1:]))
"""


def warm(path: Path, runs: int, env: dict) -> list[float]:
    """Seconds of each plan of ``path`` in one process, after the first (:data:`WARM`)."""
    a = DEMO_POINTS.get(path.name, [])
    points = dict(zip(("takeoff", "landing"), a[1::2])) if a else {}
    proc = subprocess.run([sys.executable, "-c", WARM, str(path), str(runs), json.dumps(points)], capture_output=True,
                          text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"planning {path} in one process failed:\n{proc.stderr}")
    times = json.loads(proc.stdout)
    print(f"{path.stem} in one process: median {statistics.median(times):.3f} s", file=sys.stderr, flush=True)
    return times


def field_area_ha(path: Path) -> float | None:
    """The area the field's file declares (``area_ha`` in its properties), if any."""
    try:
        feats = json.loads(path.read_text()).get("features") or []
        return float(feats[0]["properties"]["area_ha"])
    except (ValueError, KeyError, IndexError, TypeError, AttributeError):
        return None


def shown(path: Path) -> str:
    """``path`` as typed from the checkout's root."""
    return os.path.relpath(path.resolve(), ROOT)


def tables(timings: list[Timing], plans: list[tuple[Timing, Path]], warms: list[tuple[Path, list[float]]] = ()) -> list[str]:
    lines = [
        "| command | runs | wall s, median | wall s, least - most | CPU s, median |",
        "|---|---|---|---|---|",
    ]
    for t in timings:
        lines.append(f"| `{t.label}` | {len(t.wall)} | {statistics.median(t.wall):.2f} | {min(t.wall):.2f} - "
                     f"{max(t.wall):.2f} | {statistics.median(t.cpu):.2f} |")
    if plans:
        lines += [
            "",
            "The plans' median runs, by stage (seconds):",
            "",
            "| field | ha | cells | wall | grid search | route and mission | files and map | the rest |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for t, path in plans:
            k = t.median_run()
            s = t.stages[k]
            ha = field_area_ha(path)
            lines.append(f"| {path.stem} | {'' if ha is None else f'{ha:.2f}'} | {s['cells']} | {t.wall[k]:.2f} | "
                         f"{s['grid']:.2f} | {s['route']:.2f} | {s['files']:.2f} | {s['rest']:.2f} |")
    if warms:
        lines += [
            "",
            "Each field planned again in one process (the Python API: `plan_field` and `write_outputs`, every file and "
            "the map), after a first plan:",
            "",
            "| field | runs | wall s, median | wall s, least - most |",
            "|---|---|---|---|",
        ]
        for path, t in warms:
            lines.append(f"| {path.stem} | {len(t)} | {statistics.median(t):.2f} | {min(t):.2f} - {max(t):.2f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=7, help="timed runs per command, after one warm-up (default 7)")
    ap.add_argument("--fields", type=Path, nargs="*", default=[EXAMPLE],
                    help="field files to plan, relative to the checkout or absolute (default: the bundled example)")
    ap.add_argument("--time-limit", type=float, default=None, metavar="S",
                    help="--time-limit of each plan (default: the command's own)")
    ap.add_argument("--out", type=Path, default=None, help="markdown file whose 'latency' section to write")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    fields = [p if p.is_absolute() else ROOT / p for p in args.fields]
    for p in fields:
        if not p.is_file():
            ap.error(f"{p}: no such field file")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT / "src"), os.environ.get("PYTHONPATH")]))}
    load0 = os.getloadavg()
    t_all = time.perf_counter()
    timings = [measure("aerocover " + " ".join(a), a, args.runs, env) for a in QUICK]
    plans: list[tuple[Timing, Path]] = []
    with tempfile.TemporaryDirectory(prefix="aerocover-latency-") as tmp:
        for p in fields:
            out = Path(tmp) / p.stem
            opts = DEMO_POINTS.get(p.name, []) + ["--camera", "phantom4rtk", "--altitude", "60"]
            if args.time_limit is not None:
                opts += ["--time-limit", f"{args.time_limit:g}"]
            t = measure(f"aerocover plan {shown(p)} {' '.join(opts)}", ["plan", str(p), *opts, "--out", str(out),
                                                                          "--overwrite", "-v"], args.runs, env, out)
            timings.append(t)
            plans.append((t, p))
        floor = DEMO_POINTS[EXAMPLE.name] + ["--camera", "phantom4rtk", "--altitude", "60", "--grid-angle", "140",
                                             "--pattern", "lawnmower"]
        out = Path(tmp) / "floor"
        timings.append(measure(f"aerocover plan {shown(EXAMPLE)} {' '.join(floor)}",
                               ["plan", str(EXAMPLE), *floor, "--out", str(out), "--overwrite"], args.runs, env))
    warms = [(p, warm(p, args.runs, env)) for p in fields]
    total = time.perf_counter() - t_all
    load1 = os.getloadavg()
    body = tables(timings, plans, warms)
    print("\n".join(body))
    if args.out is None:
        return 0
    from docs_section import replace_section

    command = "python benchmarks/latency.py"
    if args.runs != 7:
        command += f" --runs {args.runs}"
    if fields != [EXAMPLE]:
        command += " --fields " + " ".join(shown(p) for p in fields)
    if args.time_limit is not None:
        command += f" --time-limit {args.time_limit:g}"
    command += f" --out {shown(args.out)}"
    lines = [
        SECTION_TITLE,
        "",
        f"Made by `{command}` in {total:.0f} s on {platform.machine()} with {platform.python_implementation()} "
        f"{platform.python_version()}, {os.cpu_count()} cores, load average {load0[0]:.2f} at the start and "
        f"{load1[1]:.2f} over the last 5 minutes at the end (above 1, other jobs shared the cores: the wall clock "
        "is pessimistic, the CPU seconds less so).",
        "",
        "Each command is a fresh `python -m aerocover` process, run once to warm the caches (numba's kernels, the "
        "file cache) and then timed; the plans write every file and the map into a temporary folder, with `-v` for "
        "their stage times. The stages: the grid search (every grid angle tried), the route and mission (the "
        "planners, their imports and numba's kernels, the views, the sorties), writing the files and the map "
        "(matplotlib's import included), and the rest: the interpreter's start and end, the imports of the command "
        "line and the field readers, reading the field. The plan with `--grid-angle 140 --pattern lawnmower` "
        "searches no grid and runs no planner: what every plan of the example pays besides them. The last table "
        "plans each field again and again in one process, as the Python API and a batch's workers do: the same "
        "work without the interpreter's start and the imports (numpy, shapely, pyproj, GDAL, OR-Tools with "
        "pandas, numba, matplotlib).",
        "",
        *body,
    ]
    replace_section(args.out, SECTION_TAG, "\n".join(lines))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
