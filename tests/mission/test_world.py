"""Fields anywhere on Earth: all four quadrants, southern and high-latitude UTM zones, a zone border, and the limits.

Each mission is checked from the files a ground station loads (the WPL file
read back by pymavlink) against the field and the points asked for: the photos
the camera takes cover the field, none is taken in a hole, the take-off and
the landing are where they were asked, to 1e-7 degrees.
"""

import json

import numpy as np
import pyproj
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from pymavlink import mavwp
from shapely.geometry import Polygon, box

from aerocover.cli import main
from aerocover.errors import InputError
from aerocover.field import from_geometry, utm_for
from aerocover.mission import plan_field, write_outputs

from tests.helpers import camera_replay, footprints

# where the planner and the grid's angle are not what is tested: the sweep constructor on a given angle, at 60 m
FAST = dict(camera="phantom4rtk", altitude_m=60, planner="construct", work=0.5, grid_angle=0.0)
NAV_TAKEOFF, NAV_LAND = 22, 21


def _metres_to_lonlat(metres, lon0, lat0):
    """A boundary drawn in metres, placed with its origin at lon0, lat0 (in that point's UTM zone)."""
    proj = utm_for(lon0, lat0)
    x0, y0 = proj.forward([lon0], [lat0])
    return proj.to_lonlat(shapely.affinity.translate(metres, float(x0[0]), float(y0[0])))


def _parcel_metres(w=160.0, h=110.0, hole=True):
    """An irregular parcel: a quadrilateral with a cut corner and, if asked, a 24 x 18 m hole (a pond, a pylon)."""
    outer = [(0, 0), (w, 8), (w - 6, h), (0.35 * w, h - 4), (0, 0.7 * h)]
    holes = [box(0.55 * w, 0.35 * h, 0.55 * w + 24, 0.35 * h + 18).exterior.coords] if hole else []
    return Polygon(outer, holes)


def _read_wpl(path):
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    items = [loader.wp(k) for k in range(loader.count())]
    return loader, items


def _footprints_cover(field, shots, angle_deg, along_m, across_m) -> float:
    """The share of the field (holes excepted) inside the union of the photos' footprints, built from the shots."""
    x, y = field.projection.forward(shots[:, 0], shots[:, 1])
    photos = shapely.union_all(footprints(np.column_stack([x, y]), along_m, across_m, angle_deg))
    return 1.0 - field.utm.difference(photos).area / field.utm.area


def _check_mission(field, summary, out, takeoff, landing, centres_m=None, cells=None):
    """The exported mission against the field and the points asked for (and the grid's cells, where given)."""
    loader, items = _read_wpl(out / "mission.waypoints")
    tk = next(it for it in items if it.command == NAV_TAKEOFF)
    ld = next(it for it in items if it.command == NAV_LAND)
    assert abs(tk.x - takeoff[1]) < 1e-7 and abs(tk.y - takeoff[0]) < 1e-7
    assert abs(ld.x - landing[1]) < 1e-7 and abs(ld.y - landing[0]) < 1e-7
    _, shots = camera_replay(loader)
    assert len(shots) >= summary["grid"]["cells"]
    x, y = field.projection.forward(shots[:, 0], shots[:, 1])
    for hole in field.holes:
        assert not shapely.contains_xy(hole, x, y).any()
    survey = summary["survey"]
    assert _footprints_cover(field, shots, summary["grid"]["angle_deg"], survey["footprint_along_m"], survey["footprint_across_m"]) > 0.999
    if centres_m is None:
        return
    # row by row, each waypoint read back that stands on a cell is that cell's centre, to 1e-7 degrees (1 cm)
    lon, lat = field.projection.inverse(centres_m[:, 0], centres_m[:, 1])
    wps = np.array([(it.y, it.x) for it in items[1:] if it.command == 16])[:-1]  # after home; the last is the approach
    assert len(wps) == len(cells)
    on = cells >= 0
    assert on.sum() >= 2
    assert np.abs(wps[on, 0] - lon[cells[on]]).max() < 1e-7 and np.abs(wps[on, 1] - lat[cells[on]]).max() < 1e-7


PLACES = [
    # (where, lon, lat, UTM EPSG)
    ("Iowa, USA", -93.652, 42.034, 32615),
    ("Mato Grosso, Brazil", -55.903, -12.612, 32721),
    ("Tierra del Fuego, Argentina", -68.31, -54.81, 32719),
    ("Western Cape, South Africa", 18.861, -33.934, 32734),
    ("Riverina, Australia", 146.402, -34.712, 32755),
    ("Canterbury, New Zealand", 172.214, -43.615, 32759),
    ("Finnmark, Norway (70.6 N)", 25.81, 70.63, 32635),
    ("Svalbard (78.2 N, zone 33 exception)", 15.62, 78.22, 32633),
]


@pytest.mark.parametrize("where, lon, lat, epsg", PLACES, ids=[p[0] for p in PLACES])
def test_field_planned_from_the_command_line_anywhere(tmp_path, capsys, where, lon, lat, epsg):
    lonlat = _metres_to_lonlat(_parcel_metres(), lon, lat)
    path = tmp_path / "parcel.wkt"
    path.write_text(lonlat.wkt)
    x0, y0 = lonlat.exterior.coords[0]
    x2, y2 = lonlat.exterior.coords[2]
    takeoff, landing = (round(x0, 7), round(y0, 7)), (round(x2, 7), round(y2, 7))
    out = tmp_path / "m"
    # typed as a person types it: separate words, negative numbers as they come
    words = ["plan", str(path), "--takeoff", f"{takeoff[0]},{takeoff[1]}", "--landing", f"{landing[0]},", f"{landing[1]}",
             "--altitude", "60", "--grid-angle", "0", "--planner", "construct", "--work", "0.5", "--format", "waypoints",
             "--out", str(out), "--json"]
    assert main(words) == 0
    summary = json.loads(capsys.readouterr().out)
    field = from_geometry(lonlat)
    assert field.projection.epsg == epsg and summary["field"]["utm_epsg"] == epsg
    _check_mission(field, summary, out, takeoff, landing)


def test_a_field_across_a_utm_zone_border(tmp_path):
    # 6 E is the border of zones 31 and 32: the field is planned in its centroid's zone, its area kept
    geod = pyproj.Geod(ellps="WGS84")
    lonlat = box(5.998, 45.100, 6.003, 45.1012)
    field = from_geometry(lonlat)
    assert field.projection.epsg == 32632  # the centroid lies east of 6 E
    truth = abs(geod.geometry_area_perimeter(shapely.orient_polygons(lonlat))[0])
    assert field.area_m2 == pytest.approx(truth, rel=1.5e-3)  # UTM's scale three degrees from the central meridian
    takeoff, landing = (5.998, 45.100), (6.003, 45.1012)
    plan = plan_field(field, takeoff=takeoff, landing=landing, **FAST)
    out = tmp_path / "m"
    write_outputs(plan, out, ["waypoints"])
    _check_mission(field, plan.summary(), out, takeoff, landing, plan.grid.centres_m, plan.waypoints.cells)


@pytest.mark.parametrize(
    "coords, message",
    [
        ([(20.0, 84.1), (20.01, 84.1), (20.01, 84.101), (20.0, 84.101)], "beyond 84 N or 80 S"),
        ([(166.0, -80.2), (166.01, -80.2), (166.01, -80.201), (166.0, -80.201)], "beyond 84 N or 80 S"),
        ([(179.999, -16.8), (-179.999, -16.8), (-179.999, -16.801), (179.999, -16.801)], "crosses the antimeridian"),
        ([(179.999, -16.8), (180.001, -16.8), (180.001, -16.801), (179.999, -16.801)], "out of range"),
    ],
    ids=["north of 84 N", "south of 80 S", "across the antimeridian", "past 180"],
)
def test_beyond_utm_or_across_the_antimeridian_is_refused_in_one_line(tmp_path, capsys, coords, message):
    path = tmp_path / "far.wkt"
    path.write_text(Polygon(coords).wkt)
    with pytest.raises(InputError, match=message):
        from_geometry(Polygon(coords))
    out = tmp_path / "m"
    assert main(["plan", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_beside_the_antimeridian_on_either_side(tmp_path):
    for lon in (179.996, -179.9995):  # Taveuni, Fiji: east and west of 180
        lonlat = box(lon, -16.80, lon + 0.0015, -16.799)
        field = from_geometry(lonlat)
        assert field.projection.epsg == (32760 if lon > 0 else 32701)
        plan = plan_field(field, **FAST, pattern="lawnmower")
        assert plan.grid.n > 0
        lons = plan.mission.lonlat[:, 0]
        assert ((lons > 179.99) if lon > 0 else (lons < -179.99)).all()


# --------------------------------------------------------------------------
# the property, over random fields anywhere between 80 S and 84 N


@st.composite
def fields_on_earth(draw):
    n = draw(st.integers(5, 8))
    pts = draw(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=n, max_size=n, unique=True))
    w, h = draw(st.floats(70, 200)), draw(st.floats(70, 200))
    hull = shapely.convex_hull(shapely.multipoints([(x * w, y * h) for x, y in pts]))
    assume(isinstance(hull, Polygon) and hull.area > 0.25 * w * h)
    if draw(st.booleans()):  # a hole, where it fits well inside
        cx, cy = hull.centroid.x, hull.centroid.y
        hole = box(cx - 9, cy - 7, cx + 9, cy + 7)
        if hull.buffer(-25).contains(hole):
            hull = Polygon(hull.exterior.coords, [hole.exterior.coords])
    lon = draw(st.floats(-179.99, 179.99))
    lat = draw(st.floats(-79.99, 83.99))
    assume(abs(lon) > 3 or abs(lat) > 3)  # not the sea at (0, 0), which the reader refuses as missing coordinates
    return hull, lon, lat


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(fields_on_earth(), st.integers(0, 4), st.integers(0, 4))
def test_missions_anywhere_cover_the_field_and_start_and_end_as_asked(tmp_path_factory, drawn, k_takeoff, k_landing):
    metres, lon, lat = drawn
    lonlat = _metres_to_lonlat(metres, lon, lat)
    xs, ys = shapely.get_coordinates(lonlat.exterior).T
    assume(ys.max() < 84.0 and ys.min() > -80.0 and xs.max() - xs.min() < 180)
    field = from_geometry(lonlat)
    ring = list(lonlat.exterior.coords)[:-1]
    takeoff, landing = ring[k_takeoff % len(ring)], ring[k_landing % len(ring)]
    plan = plan_field(field, takeoff=takeoff, landing=landing, **FAST)
    out = tmp_path_factory.mktemp("m")
    write_outputs(plan, out, ["waypoints"])
    _check_mission(field, plan.summary(), out, takeoff, landing, plan.grid.centres_m, plan.waypoints.cells)
