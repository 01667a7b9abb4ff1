"""Fit :class:`aerocover.flight.AutopilotModel` to the ArduPilot Copter SITL flight times.

Usage: python benchmarks/fit_flight.py [path/to/ardupilot-copter-sitl.json]

The default path is ``../shared/flight/ardupilot-copter-sitl.json`` relative
to the repository root (``tests/data/flight/`` holds a copy). Only the two
parameters the autopilot does not fix, ``overhead`` and ``turn_accel``, are
fitted, by least squares (a scan of turn_accel, the overhead in closed form) on the shapes flown at 5 m/s; the 3 and 8 m/s shapes
and the field missions are held out. Prints one row per record and the
fitted values (the defaults of ``AutopilotModel``). Not needed at run time.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from aerocover.flight import AutopilotModel

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / ".." / "shared" / "flight" / "ardupilot-copter-sitl.json"
EARTH_RADIUS_M = 6378137.0


def read_wpl(path: Path) -> tuple[list[tuple[float, float]], float | None]:
    """Take-off point, every NAV_WAYPOINT and the NAV_LAND point (local metres), and the mission speed."""
    latlon, speed = [], None
    for line in path.read_text().splitlines()[1:]:
        cols = line.split("\t")
        if len(cols) < 12 or int(cols[0]) == 0:  # row 0 is home
            continue
        command = int(cols[3])
        if command in (16, 21, 22):
            latlon.append((float(cols[8]), float(cols[9])))
        elif command == 178:
            speed = float(cols[5])
    lat0, lon0 = latlon[0]
    k = math.radians(1.0) * EARTH_RADIUS_M
    xy = [((lon - lon0) * k * math.cos(math.radians(lat0)), (lat - lat0) * k) for lat, lon in latlon]
    return xy, speed


def records(path: Path):
    data = json.loads(path.read_text())
    for r in data["shapes"]["records"]:
        yield "shape", r["name"], r["speed_m_s"], r["points"], r["seconds"]
    for r in data["fields"]["records"]:
        if r["sitl_seconds"] is None:
            continue
        xy, speed = read_wpl(path.parent / r["file"])
        yield "field", Path(r["file"]).stem, speed, xy, r["sitl_seconds"]


def main(argv: list[str]) -> int:
    path = Path(argv[1]) if len(argv) > 1 else DEFAULT
    recs = list(records(path))
    fit = [r for r in recs if r[0] == "shape" and r[2] == 5.0]

    def residuals(turn_accel):
        # the overhead enters every record once: its least-squares value is the mean residual
        r = np.array([AutopilotModel(speed=v, turn_accel=turn_accel).time(p) - s for _, _, v, p, s in fit])
        r -= AutopilotModel().overhead
        return r, -r.mean()

    def sse(turn_accel):
        r, overhead = residuals(turn_accel)
        return float(((r + overhead) ** 2).sum())

    # the time is piecewise smooth in turn_accel: scan, then refine the best bracket
    grid = np.arange(0.8, 4.01, 0.05)
    best = grid[int(np.argmin([sse(a) for a in grid]))]
    sol = minimize_scalar(sse, bounds=(best - 0.05, best + 0.05), method="bounded")
    turn_accel = round(float(sol.x), 2)
    overhead = round(float(residuals(turn_accel)[1]), 2)

    print(f"{'kind':6s} {'name':50s} {'m/s':>4s} {'measured':>9s} {'model':>8s} {'error':>7s} {'%':>6s}")
    groups: dict[str, list[tuple[float, float]]] = {}
    for kind, name, v, p, s in recs:
        m = AutopilotModel(speed=v, overhead=overhead, turn_accel=turn_accel).time(p)
        key = f"{kind} {v:g} m/s" + (" (fit)" if kind == "shape" and v == 5.0 else " (held out)")
        groups.setdefault(key, []).append((m - s, 100.0 * (m - s) / s))
        print(f"{kind:6s} {name:50s} {v:4g} {s:9.2f} {m:8.2f} {m - s:+7.2f} {100 * (m - s) / s:+6.2f}")
    print()
    for key, errs in groups.items():
        e = np.array(errs)
        print(
            f"{key:26s} n={len(e):3d}  max |e| {abs(e[:, 0]).max():.2f} s ({abs(e[:, 1]).max():.2f} %)"
            f"  mean |e| {abs(e[:, 0]).mean():.2f} s ({abs(e[:, 1]).mean():.2f} %)"
        )
    print(f"\nfitted: overhead = {overhead} s, turn_accel = {turn_accel} m/s^2 (least squares on the 5 m/s shapes)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
