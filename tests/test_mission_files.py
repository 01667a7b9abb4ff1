"""Mission files read back by real parsers: pymavlink, MAVSDK, fastkml/lxml, shapely, csv."""

import csv
import json
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import shape

from aerocover.mission import plan_field, write_outputs
from aerocover.mission.model import (
    DO_DIGICAM_CONTROL,
    DO_SET_CAM_TRIGG_DIST,
    IMAGE_START_CAPTURE,
    NAV_LAND,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)

from fieldplan_support import HOLES, camera_replay

TAKEOFF = (23.80505, 58.84381)  # 60 m south-west of the field


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("mission")
    # wavefront: deterministic whatever the machine's load, so every run checks the same mission (with detours)
    plan = plan_field(HOLES, camera="phantom4rtk", altitude_m=80, planner="wavefront", time_limit=5, takeoff=TAKEOFF,
                      waypoints="per-cell")
    write_outputs(plan, out, geofence=True)
    return plan, out


@pytest.fixture(scope="module")
def compacted(tmp_path_factory):
    out = tmp_path_factory.mktemp("compact")
    plan = plan_field(HOLES, camera="phantom4rtk", altitude_m=80, planner="wavefront", time_limit=5, takeoff=TAKEOFF)
    write_outputs(plan, out, geofence=True)
    return plan, out


def test_all_files_written(planned):
    plan, out = planned
    names = sorted(p.name for p in out.iterdir())
    assert names == [".aerocover.json", "map.png", "mission.geojson", "mission.kml", "mission.plan", "mission.waypoints",
                     "summary.json", "waypoints.csv"]
    assert (out / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_wpl_read_by_pymavlink(planned):
    from pymavlink import mavwp

    plan, out = planned
    items = plan.mission.items()
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(out / "mission.waypoints"))
    assert n == len(items) + 1  # home row first
    home = loader.wp(0)
    assert (home.x, home.y) == pytest.approx((TAKEOFF[1], TAKEOFF[0]), abs=1e-7)
    for k, it in enumerate(items, start=1):
        wp = loader.wp(k)
        assert (wp.command, wp.frame) == (it.command, it.frame)
        if it.is_position:
            assert wp.x == pytest.approx(it.params[4], abs=1e-7)
            assert wp.y == pytest.approx(it.params[5], abs=1e-7)
            assert wp.z == pytest.approx(it.params[6], abs=1e-4)


def test_wpl_layout(planned):
    _, out = planned
    lines = (out / "mission.waypoints").read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    for line in lines[1:]:
        fields = line.split("\t")
        assert len(fields) == 12
        assert len(fields[8].split(".")[1]) >= 8 and len(fields[9].split(".")[1]) >= 8
    assert lines[1].split("\t")[:4] == ["0", "1", "0", "16"]


def _mavsdk_import(path):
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


def test_plan_imported_by_mavsdk(planned):
    plan, out = planned
    data = _mavsdk_import(out / "mission.plan")
    items = plan.mission.items()
    assert len(data.mission_items) == len(items)
    for got, it in zip(data.mission_items, items):
        assert (got.command, got.frame) == (it.command, it.frame)
        if it.is_position:
            assert abs(got.x - it.params[4] * 1e7) <= 1.0
            assert abs(got.y - it.params[5] * 1e7) <= 1.0
            assert got.z == pytest.approx(it.params[6], abs=1e-3)
    # the field as an inclusion fence and its three holes as exclusions
    assert len(data.geofence_items) > 0


def test_plan_layout(planned):
    plan, out = planned
    d = json.loads((out / "mission.plan").read_text())
    assert d["fileType"] == "Plan" and d["version"] == 1
    m = d["mission"]
    assert m["version"] == 2 and m["plannedHomePosition"][:2] == pytest.approx([TAKEOFF[1], TAKEOFF[0]])
    assert d["geoFence"]["version"] == 2 and d["rallyPoints"]["version"] == 2
    fence = d["geoFence"]["polygons"]
    assert [p["inclusion"] for p in fence] == [True, False, False, False]
    items = m["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    assert all(len(it["params"]) == 7 for it in items)
    cmds = [it["command"] for it in items]
    assert cmds[0] == NAV_TAKEOFF and cmds[1] == 178 and cmds[-1] == NAV_LAND and cmds[-2] == NAV_WAYPOINT
    assert cmds.count(IMAGE_START_CAPTURE) == plan.grid.n  # one photo per cell
    assert cmds.count(NAV_WAYPOINT) == len(plan.mission.cells) + 1
    for a, b in zip(items, items[1:]):
        if b["command"] == IMAGE_START_CAPTURE:
            assert a["command"] == NAV_WAYPOINT and b["params"][2] == 1  # a single shot after the waypoint
    alts = [it["params"][6] for it in items if it["command"] == NAV_WAYPOINT]
    assert alts == pytest.approx([80.0] * len(alts))


def test_kml_keeps_every_hole(planned):
    from fastkml import kml
    from lxml import etree

    plan, out = planned
    raw = (out / "mission.kml").read_bytes()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    tree = etree.fromstring(raw)
    polys = tree.findall(".//k:Polygon", ns)
    assert len(polys) == 1
    assert len(polys[0].findall("k:innerBoundaryIs", ns)) == 3
    doc = kml.KML.from_string(raw).features[0]
    placemarks = {f.name: f for f in doc.features if type(f).__name__ == "Placemark"}
    field = shape(placemarks["field"].geometry)
    assert len(field.interiors) == 3
    assert field.area == pytest.approx(plan.field.lonlat.area, rel=1e-6)
    folders = {f.name: f for f in doc.features if type(f).__name__ == "Folder"}
    assert len(folders["waypoints"].features) == len(plan.mission.cells)


def test_geojson_waypoints_and_photo_coverage(planned):
    plan, out = planned
    d = json.loads((out / "mission.geojson").read_text())
    by_role = {}
    for f in d["features"]:
        by_role.setdefault(f["properties"]["role"], []).append(f)
    field = shape(by_role["field"][0]["geometry"])
    assert len(field.interiors) == 3
    wps = by_role["waypoint"]
    assert [w["properties"]["index"] for w in wps] == list(range(1, len(wps) + 1))
    assert len(by_role["cell"]) == plan.grid.n
    proj = plan.field.projection
    field_m = proj.to_utm(field)
    pts = np.array([w["geometry"]["coordinates"] for w in wps])
    x, y = proj.forward(pts[:, 0], pts[:, 1])
    holes = shapely.union_all([shapely.Polygon(r) for r in field_m.interiors])
    assert not shapely.contains_xy(holes, x, y).any()
    s = plan.survey
    half = 0.5 * min(s.footprint_along_m, s.footprint_across_m)
    assert shapely.distance(field_m, shapely.points(x, y)).max() <= half
    # the photos taken at the waypoints cover the whole field less its holes
    shots = np.array([w["properties"]["photo"] for w in wps])
    u = np.array([math.sin(math.radians(plan.grid.angle_deg)), math.cos(math.radians(plan.grid.angle_deg))])
    v = np.array([-u[1], u[0]])
    a, b = s.footprint_along_m / 2, s.footprint_across_m / 2
    centres = np.column_stack((x, y))[shots]
    corners = [centres + sa * a * u + sb * b * v for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    photos = shapely.polygons(np.stack(corners, axis=1))
    assert field_m.difference(shapely.union_all(photos)).area < 1e-3


def test_csv_rows(planned):
    plan, out = planned
    with open(out / "waypoints.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(plan.mission.cells) + 2
    assert rows[0]["role"] == "takeoff" and rows[-1]["role"] == "landing"
    lat = np.array([float(r["latitude"]) for r in rows[1:-1]])
    assert lat == pytest.approx(plan.mission.lonlat[:, 1], abs=1e-8)
    assert sum(r["photo"] == "1" for r in rows) == plan.grid.n


def test_no_leg_over_a_hole(planned):
    # the holes of this field are smaller than a cell: the legs that would cross them go around
    from aerocover.mission.pipeline import hole_crossings

    plan, _ = planned
    assert hole_crossings(plan.mission_points_m, plan.field.holes) == 0
    straight = np.vstack([plan.takeoff_m, plan.grid.centres_m[plan.route.cells], plan.landing_m])
    detours = int((plan.mission.cells < 0).sum())
    if hole_crossings(straight, plan.field.holes) > 0:
        assert detours > 0  # (legs that only pass near a hole may get detours too)
    assert plan.summary()["route"]["detour_waypoints"] == detours
    legs = shapely.linestrings(np.stack([plan.mission_points_m[:-1], plan.mission_points_m[1:]], axis=1))
    inside = shapely.length(shapely.intersection(legs, shapely.union_all(plan.field.holes)))
    assert inside.max() <= 0.5 and not plan.warnings


def test_summary(planned):
    plan, out = planned
    s = json.loads((out / "summary.json").read_text())
    assert s["grid"]["cells"] == plan.grid.n
    assert s["route"]["photos"] == plan.grid.n
    assert s["coverage"]["photo_coverage_share"] == pytest.approx(1.0)
    assert s["field"]["holes"] == 3 and s["field"]["area_ha"] == pytest.approx(1.963, abs=0.001)
    assert s["path"]["flight_time_s"] == pytest.approx(plan.route.cost.flight_time_s)
    assert s["mission"]["flight_time_s"] >= s["path"]["flight_time_s"] - 1e-6
    assert s["planner"]["seed"] == 0 and s["runtime_s"] > 0
    assert set(s["path"]["turns_by_angle"]) >= {"45", "90", "135"}


def test_digicam_trigger_and_format_subset(planned, tmp_path):
    plan, _ = planned
    from dataclasses import replace

    other = replace(plan, mission=replace(plan.mission, trigger="digicam"))
    write_outputs(other, tmp_path, "plan,waypoints")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".aerocover.json", "mission.plan", "mission.waypoints"]
    items = json.loads((tmp_path / "mission.plan").read_text())["mission"]["items"]
    cmds = [it["command"] for it in items]
    assert IMAGE_START_CAPTURE not in cmds and cmds.count(DO_DIGICAM_CONTROL) == plan.grid.n
    assert all(it["params"][4] == 1 for it in items if it["command"] == DO_DIGICAM_CONTROL)
    data = _mavsdk_import(tmp_path / "mission.plan")
    assert [i.command for i in data.mission_items] == cmds


# ----------------------------------------------------------------------------
# compact missions: the photos an autopilot takes, from the items read back


def test_compact_and_per_cell_photograph_the_same_places(planned, compacted):
    from pymavlink import mavwp
    import pyproj

    geod = pyproj.Geod(ellps="WGS84")
    got = {}
    for name, (plan, out) in (("per-cell", planned), ("compact", compacted)):
        loader = mavwp.MAVWPLoader()
        loader.load(str(out / "mission.waypoints"))
        got[name] = camera_replay(loader)
    (wp_cell, shots_cell), (wp_compact, shots_compact) = got["per-cell"], got["compact"]
    assert len(shots_cell) == len(shots_compact) == planned[0].grid.n
    _, _, d = geod.inv(shots_cell[:, 0], shots_cell[:, 1], shots_compact[:, 0], shots_compact[:, 1])
    assert d.max() <= 0.5
    # the photos fall on the cell centres, each cell once
    centres = planned[0].grid.lonlat
    _, _, near = geod.inv(*np.repeat(shots_compact[:, None], len(centres), 1).reshape(-1, 2).T,
                          *np.tile(centres, (len(shots_compact), 1)).T)
    near = near.reshape(len(shots_compact), len(centres))
    assert near.min(axis=1).max() <= 0.5
    assert sorted(near.argmin(axis=1).tolist()) == list(range(len(centres)))
    # every compact waypoint is a per-cell one (or its detour point), fewer of them
    assert len(wp_compact) < len(wp_cell)
    for lon, lat in wp_compact:
        _, _, dd = geod.inv(np.full(len(wp_cell), lon), np.full(len(wp_cell), lat), wp_cell[:, 0], wp_cell[:, 1])
        assert dd.min() < 1e-3


def test_compact_plan_imported_by_mavsdk(compacted):
    plan, out = compacted
    data = _mavsdk_import(out / "mission.plan")
    cmds = [i.command for i in data.mission_items]
    assert IMAGE_START_CAPTURE not in cmds and DO_SET_CAM_TRIGG_DIST in cmds
    n_wp = cmds.count(NAV_WAYPOINT) - 1  # less the approach above the landing point
    assert n_wp == len(plan.waypoints) < len(plan.route.cells)
    steps = [i.param1 for i in data.mission_items if i.command == DO_SET_CAM_TRIGG_DIST and i.param1 > 0]
    dx, dy = plan.grid.cell_size
    assert all(min(abs(s - dx), abs(s - dy), abs(s - math.hypot(dx, dy))) < 0.02 for s in steps)
    assert len(cmds) + 1 == plan.mission.item_count == plan.summary()["mission"]["items"]
    assert hole_crossings_of(plan) == 0


def hole_crossings_of(plan) -> int:
    from aerocover.mission.pipeline import hole_crossings

    return hole_crossings(plan.mission_points_m, plan.field.holes)


def test_max_items_refuses_with_one_line(tmp_path):
    from aerocover.errors import InputError

    with pytest.raises(InputError, match=r"mission items, more than --max-items 20 .*per-cell waypoints take two items"):
        plan_field(HOLES, camera="phantom4rtk", altitude_m=80, planner="wavefront", takeoff=TAKEOFF,
                   waypoints="per-cell", max_items=20)
