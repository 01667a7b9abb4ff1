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

from ..model import NAV_WAYPOINT, Item, Mission, finite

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



def read_wpl(text: str) -> list[Item]:
    """The mission items of a WPL 110 text, home (row 0) left out: what :func:`~.replay.replay` flies.

    Raises :class:`ValueError` on a text that is not WPL 110.
    """
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines or not lines[0].startswith(HEADER):
        raise ValueError("not a QGC WPL 110 file")
    items = []
    for line in lines[2:]:
        f = line.split("\t")
        if len(f) < 12:
            raise ValueError(f"a WPL row has {len(f)} fields, not 12: {line!r}")
        frame, command = int(f[2]), int(f[3])
        params = tuple(float(v) for v in f[4:11])
        items.append(Item(command, frame, params, "file"))
    return items
