"""CSV of the waypoints: one row per take-off, waypoint and landing.

``role`` is ``takeoff``, ``photo`` (the camera acts there: a photo, and in
a compact mission the start or stop of shooting by distance), ``transit``
(no photo; in a tour also where it climbs to or descends from its transit altitude), ``detour`` (around a no-fly hole), ``terrain`` (added to follow
the ground, no photo) or ``landing``; ``trigger_step_m`` is the distance
between photos of the run a waypoint starts; ``altitude_m`` is in the
mission's frame. A mission that follows a DEM has two more columns, the
``ground_m`` elevation and the ``height_above_ground_m``.
"""

from __future__ import annotations

import csv
import io
from typing import TYPE_CHECKING

import numpy as np

from ..model import FRAME_GLOBAL_RELATIVE_ALT
from ..waypoints import TERRAIN, TRANSIT

if TYPE_CHECKING:
    from ..plan import FieldPlan

COLUMNS = ["index", "role", "latitude", "longitude", "altitude_m", "cell", "row", "col", "photo", "trigger_step_m", "x_m", "y_m"]


def csv_text(plan: "FieldPlan") -> str:
    """Waypoints with lat/lon (8 decimals), altitude, cell and UTM metres."""
    mission, fg, proj = plan.mission, plan.grid, plan.field.projection
    follow = plan.terrain
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS + (["ground_m", "height_above_ground_m"] if follow is not None else []))
    rc = fg.grid.cell_rc

    def row(k, role, lon, lat, alt, cell=None, step=0.0):
        x, y = proj.forward([lon], [lat])
        cells = ["", "", ""] if cell is None or cell < 0 else [cell, int(rc[cell, 0]), int(rc[cell, 1])]
        photo = "" if cell is None else int(role == "photo")
        extra = []
        if follow is not None:
            g = float(follow.ground(np.column_stack((x, y)), f"the {role} point")[0])
            extra = [f"{g:.2f}", f"{float(mission.amsl(alt)) - g:.2f}"]
        w.writerow([k, role, f"{lat:.8f}", f"{lon:.8f}", f"{alt:.2f}", *cells, photo, f"{step:.3f}" if step else "",
                    f"{x[0]:.3f}", f"{y[0]:.3f}", *extra])

    # the take-off and landing rows on the ground, in the mission's frame
    takeoff_alt = 0.0 if mission.frame == FRAME_GLOBAL_RELATIVE_ALT else float(mission.home_alt_m)
    landing_alt = float(mission.items()[-1].params[6])
    row(0, "takeoff", *mission.takeoff, takeoff_alt)
    rows = zip(mission.lonlat.tolist(), mission.cells.tolist(), mission.photo.tolist(), mission.step_m.tolist(),
               mission.waypoint_altitudes().tolist())
    for k, ((lon, lat), cell, shot, step, z) in enumerate(rows, start=1):
        role = "photo" if shot else ("transit" if cell >= 0 or cell == TRANSIT else ("terrain" if cell == TERRAIN else "detour"))
        row(k, role, lon, lat, z, cell, step)
    row(len(mission.cells) + 1, "landing", *mission.landing, landing_alt)
    return buf.getvalue()
