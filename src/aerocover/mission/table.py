"""CSV of the waypoints: one row per take-off, waypoint and landing.

``role`` is ``takeoff``, ``photo`` (the camera acts there: a photo, and in
a compact mission the start or stop of shooting by distance), ``transit``
(no photo), ``detour`` (around a no-fly hole) or ``landing``;
``trigger_step_m`` is the distance between photos of the run a waypoint
starts.
"""

from __future__ import annotations

import csv
import io
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .pipeline import FieldPlan

COLUMNS = ["index", "role", "latitude", "longitude", "altitude_m", "cell", "row", "col", "photo", "trigger_step_m", "x_m", "y_m"]


def csv_text(plan: "FieldPlan") -> str:
    """Waypoints with lat/lon (8 decimals), altitude, cell and UTM metres."""
    mission, fg, proj = plan.mission, plan.grid, plan.field.projection
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    rc = fg.grid.cell_rc

    def row(k, role, lon, lat, alt, cell=None, step=0.0):
        x, y = proj.forward([lon], [lat])
        cells = ["", "", ""] if cell is None or cell < 0 else [cell, int(rc[cell, 0]), int(rc[cell, 1])]
        photo = "" if cell is None else int(role == "photo")
        w.writerow([k, role, f"{lat:.8f}", f"{lon:.8f}", f"{alt:.2f}", *cells, photo, f"{step:.3f}" if step else "",
                    f"{x[0]:.3f}", f"{y[0]:.3f}"])

    row(0, "takeoff", *mission.takeoff, 0.0)
    rows = zip(mission.lonlat.tolist(), mission.cells.tolist(), mission.photo.tolist(), mission.step_m.tolist())
    for k, ((lon, lat), cell, shot, step) in enumerate(rows, start=1):
        row(k, "photo" if shot else ("transit" if cell >= 0 else "detour"), lon, lat, mission.altitude_m, cell, step)
    row(len(mission.cells) + 1, "landing", *mission.landing, 0.0)
    return buf.getvalue()
