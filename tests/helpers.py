"""What the tests share (not a test module): the data's paths, the planner to use, missions and fields read back
without aerocover, and random areas for property tests.

The test modules import it as ``tests.helpers``; ``conftest.py`` holds the fixtures.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from hypothesis import strategies as st

from aerocover import Grid
from aerocover.planners import available

ROOT = Path(__file__).resolve().parents[1]
#: tests/data: the small benchmark instances, fields and recorded flights the tests read.
DATA = Path(__file__).resolve().parent / "data"
EXAMPLE = ROOT / "examples" / "fr_vineyard_rpg2022_846.geojson"
HOLES = DATA / "ee_field_130_holes.geojson"


def child_pids(pid: int) -> set[int]:
    """The processes ``pid`` has started and not yet reaped (Linux's /proc; empty once ``pid`` is gone)."""
    tasks = f"/proc/{pid}/task"
    try:
        return {int(k) for t in os.listdir(tasks) for k in open(f"{tasks}/{t}/children").read().split()}
    except OSError:
        return set()


def instance_path(name: str) -> Path:
    """The benchmark instance ``name`` in tests/data."""
    return DATA / f"{name}.json"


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


@dataclass(frozen=True)
class FieldTruth:
    """A field as its GeoJSON file gives it, projected by pyproj alone: what mission files are checked against.

    ``lonlat`` is the file's polygon (holes included), ``epsg`` its UTM zone
    as pyproj's database names it for the centroid, ``m`` the polygon in
    metres of that zone; none of it comes from aerocover.
    """

    lonlat: object
    epsg: int
    m: object

    def to_m(self, lon, lat) -> np.ndarray:
        """``(n, 2)`` metres of lon/lat degrees."""
        x, y = _transformer(4326, self.epsg).transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.column_stack((np.atleast_1d(x), np.atleast_1d(y)))

    def to_lonlat(self, xy) -> np.ndarray:
        """``(n, 2)`` lon/lat degrees of metres in the zone."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        lon, lat = _transformer(self.epsg, 4326).transform(xy[:, 0], xy[:, 1])
        return np.column_stack((lon, lat))

    @property
    def holes_m(self) -> list:
        parts = getattr(self.m, "geoms", [self.m])
        return [shapely.Polygon(r) for p in parts for r in p.interiors]


def _transformer(src: int, dst: int):
    import pyproj

    return pyproj.Transformer.from_crs(src, dst, always_xy=True)


def field_truth(path: Path) -> FieldTruth:
    """The field of a one-feature GeoJSON file, read with json and shapely and projected with pyproj."""
    from pyproj.aoi import AreaOfInterest
    from pyproj.database import query_utm_crs_info
    from shapely.geometry import shape

    data = json.loads(Path(path).read_text())
    geom = data["features"][0]["geometry"] if data.get("type") == "FeatureCollection" else data
    lonlat = shape(geom)
    c = lonlat.centroid
    zones = query_utm_crs_info(datum_name="WGS 84", area_of_interest=AreaOfInterest(c.x, c.y, c.x, c.y))
    epsg = int(zones[0].code)
    fwd = _transformer(4326, epsg)
    m = shapely.transform(lonlat, lambda xy: np.column_stack(fwd.transform(xy[:, 0], xy[:, 1])))
    return FieldTruth(lonlat=lonlat, epsg=epsg, m=m)


def footprints(xy_m: np.ndarray, along_m: float, across_m: float, angle_deg: float) -> np.ndarray:
    """Rectangles (shapely, metres) ``along_m`` along the bearing ``angle_deg`` (clockwise from north) and
    ``across_m`` across it, centred on each point: the photos a camera takes there, flying that way."""
    import math

    b = math.radians(angle_deg)
    u = np.array([math.sin(b), math.cos(b)])
    v = np.array([-u[1], u[0]])
    c = np.asarray(xy_m, float).reshape(-1, 2)
    corners = [c + sa * along_m / 2 * u + sb * across_m / 2 * v for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return shapely.polygons(np.stack(corners, axis=1))


class MissionItems:
    """MAVSDK's imported mission items behind pymavlink's loader interface (``count``, ``wp``), for
    :func:`camera_replay`: row 0 stands for home, which MAVSDK's import leaves out; positions in degrees."""

    def __init__(self, items):
        from types import SimpleNamespace

        rows = [SimpleNamespace(command=16, frame=0, x=0.0, y=0.0, z=0.0, param1=0.0, param2=0.0, param3=0.0, param4=0.0)]
        for i in items:
            pos = i.frame == 3
            rows.append(SimpleNamespace(command=i.command, frame=i.frame, x=i.x * 1e-7 if pos else i.x,
                                        y=i.y * 1e-7 if pos else i.y, z=i.z, param1=i.param1, param2=i.param2,
                                        param3=i.param3, param4=i.param4))
        self._rows = rows

    def count(self) -> int:
        return len(self._rows)

    def wp(self, k: int):
        return self._rows[k]


def mavsdk_import(path):
    """What MAVSDK's ``MissionRaw.import_qgroundcontrol_mission`` reads from a ``.plan`` file (mission, fence, rally)."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw
    from pymavlink.dialects.v20 import common as mavlink2

    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection("raw://")
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    heartbeat = mav.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_PX4, 0, 0, 0).pack(mav)
    sdk.pass_received_raw_bytes(bytes(heartbeat))
    system = sdk.first_autopilot(timeout_s=5.0)
    assert system is not None
    return MissionRaw(system).import_qgroundcontrol_mission(str(path))


# Random irregular areas for property tests: random polygons gridded into masks.


@st.composite
def polygon_masks(draw, max_side: int = 12, min_cells: int = 6):
    """A boolean mask: cell centres inside a random star-shaped polygon, maybe with a hole."""
    k = draw(st.integers(5, 11))
    radii = draw(st.lists(st.floats(0.35, 1.0), min_size=k, max_size=k))
    turn = draw(st.floats(0.0, 2 * np.pi))
    side = draw(st.integers(5, max_side))
    angles = turn + np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    r = np.asarray(radii) * side / 2
    ring = np.column_stack((side / 2 + r * np.cos(angles), side / 2 + r * np.sin(angles)))
    poly = shapely.Polygon(ring)
    if draw(st.booleans()):
        hole = shapely.Point(side / 2, side / 2).buffer(draw(st.floats(0.5, side / 6)))
        poly = poly.difference(hole)
    yy, xx = np.mgrid[0:side, 0:side] + 0.5
    mask = shapely.contains_xy(poly, xx, yy)
    if mask.sum() < min_cells:
        mask[: 2, : 3] = True
    return mask


def largest_part(grid: Grid) -> Grid:
    """The grid of the largest connected part of ``grid``."""
    from aerocover.grid import components

    label = components(grid)
    keep = np.flatnonzero(label == np.bincount(label).argmax())
    return grid.subgrid(keep.tolist())


def boundary_cells(grid: Grid) -> np.ndarray:
    """Cells with fewer neighbours than the connectivity allows."""
    return np.flatnonzero(grid.degree() < grid.connectivity)
