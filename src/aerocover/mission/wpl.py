"""``QGC WPL 110`` waypoint files, as Mission Planner and QGroundControl read them.

One header line ``QGC WPL 110``, then one line per item with TAB-separated
fields: index, current, frame, command, param1-4, latitude, longitude,
altitude, autocontinue. Row 0 is the home position (the take-off point,
frame 0: its elevation above sea level where a DEM gives it, else 0).
Written by hand with 8 decimals for coordinates (about 1 mm): pymavlink's
own ``MAVWPLoader.save`` writes 6 (about 0.1 m), and QGroundControl splits
lines on tabs only.
"""

from __future__ import annotations

from .model import NAV_WAYPOINT, Mission, finite

HEADER = "QGC WPL 110"


def wpl_text(mission: Mission, decimals: int = 8) -> str:
    """The WPL 110 text; ``decimals`` (at least 8) for latitude and longitude."""
    if decimals < 8:
        raise ValueError("write at least 8 decimals: 6 lose about 0.1 m")
    lon0, lat0 = mission.takeoff
    rows = [[0, 1, 0, NAV_WAYPOINT, 0.0, 0.0, 0.0, 0.0, lat0, lon0, float(mission.home_alt_m), 1]]
    for k, it in enumerate(mission.items(), start=1):
        p = it.params
        rows.append([k, 0, it.frame, it.command, p[0], p[1], p[2], p[3], p[4], p[5], p[6], 1])
    lines = [HEADER]
    for r in rows:
        fields = [str(r[0]), str(r[1]), str(r[2]), str(r[3])]
        fields += [f"{finite(v):.6f}" for v in r[4:8]]
        fields += [f"{finite(r[8]):.{decimals}f}", f"{finite(r[9]):.{decimals}f}", f"{finite(r[10]):.6f}", str(r[11])]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"

