"""What the field and mission tests share: paths and the planner to use (not a test module)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from aerocover.planners import available

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
EXAMPLE = ROOT / "examples" / "fr_vineyard_rpg2022_846.geojson"
HOLES = DATA / "ee_field_130_holes.geojson"


def _shared_fields() -> Path:
    # the shared folder sits beside the repository (or beside the folder of its work trees)
    for base in (ROOT.parent, ROOT.parent.parent):
        if (base / "shared" / "fields").is_dir():
            return base / "shared" / "fields"
    return ROOT.parent / "shared" / "fields"


#: The shared real fields (the tests that need them skip without).
SHARED_FIELDS = _shared_fields()


def planner() -> str:
    """The default planner where registered, else the exact one (fine for the small grids of the tests)."""
    return "auto" if "auto" in available() else "exact"


def camera_replay(loader) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints and photo positions (lon, lat) of a WPL mission, as ArduPilot's camera takes them.

    ``IMAGE_START_CAPTURE`` and ``DO_DIGICAM_CONTROL`` shoot once at the
    waypoint before them; ``DO_SET_CAM_TRIGG_DIST(d, 0, 1)`` (206) shoots there
    (with ``d, 0, 0``: no shot there) and then every ``d`` metres along the
    flight (ground distance) until the
    next ``206``; the waypoint is reached, and its command
    run, 2 m early (WPNAV_RADIUS), so a distance shot due at the waypoint is
    the command's.
    """
    import pyproj

    geod = pyproj.Geod(ellps="WGS84")
    wps, shots = [], []
    step, travelled = 0.0, 0.0
    for k in range(1, loader.count()):
        it = loader.wp(k)
        if it.command == 16:
            here = (it.y, it.x)
            if wps and step > 0:
                az, _, leg = geod.inv(*wps[-1], *here)
                while travelled + step < leg - 2.0:
                    travelled += step
                    lon, lat, _ = geod.fwd(*wps[-1], az, travelled)
                    shots.append((lon, lat))
                travelled -= leg
            wps.append(here)
        elif it.command in (2000, 203):
            shots.append(wps[-1])
        elif it.command == 206:
            assert it.param2 == 0 and it.param3 in (0, 1)  # shutter default; shoot now or not
            if it.param3 == 1:
                shots.append(wps[-1])
            step, travelled = float(it.param1), 0.0
    return np.array(wps), np.array(shots)
