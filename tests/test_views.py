"""Views per point: counted against hand-made layouts, replayed against the autopilot's own photos, guaranteed.

- :func:`aerocover.views.count_views` on footprints whose counts are known by
  hand: a lattice, a rotated footprint at a corner;
- :func:`aerocover.field.completion.complete`: the least views it reports are
  those a dense sampling finds, and it reaches what it is asked;
- :func:`aerocover.mission.replay.replay` reproduces where ArduPilot Copter
  SITL took each photo and which way the camera faced
  (``tests/data/flight/views``, CAMERA_FEEDBACK);
- ``--min-views`` and ``--heading`` end to end: a thin strip, a field beside
  a hole and a no-fly zone, the items a held heading takes.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
import shapely.geometry
from shapely.geometry import Point, box

from aerocover.cli import main
from aerocover.field import from_geometry
from aerocover.field.completion import complete
from aerocover.field.projection import utm_for
from aerocover.mission import plan_field
from aerocover.mission.model import CONDITION_YAW
from aerocover.mission.replay import replay
from aerocover.mission.wpl import read_wpl
from aerocover.views import count_views, field_samples, field_views, footprints, view_stats

from tests.helpers import DATA, EXAMPLE

VIEWS = DATA / "flight" / "views"
SITL_FIELDS = ["us_ca_vineyard_scm2023_5500077", "bf_cotton_jecam_8408", "rw_field_nasaharvest2021_8",
               "za_wc_wheat_fusion2017_81178"]


# ---------------------------------------------------------------- counting


def test_a_lattice_of_footprints_gives_the_counts_worked_out_by_hand():
    # photos every 10 m along x and 20 m along y, each 20 m along its heading (north, y) and 40 m across it (x):
    # a point is held by the photos within 10 m of it in y and 20 m in x
    field = box(0, 0, 100, 100)
    xs, ys = np.meshgrid(np.arange(-30.0, 131.0, 10.0), np.arange(-30.0, 131.0, 20.0))
    photos = np.column_stack((xs.ravel(), ys.ravel()))
    samples = field_samples(field, 1.0)  # points at x.5, y.5: never on an edge
    counts = count_views(samples, photos, 0.0, along_m=20.0, across_m=40.0)
    xy = samples.xy
    # by hand: photos whose |dx| <= 20 and |dy| <= 10
    along = np.floor((xy[:, 1] + 10 + 30) / 20) - np.ceil((xy[:, 1] - 10 + 30) / 20) + 1
    across = np.floor((xy[:, 0] + 20 + 30) / 10) - np.ceil((xy[:, 0] - 20 + 30) / 10) + 1
    assert np.array_equal(counts, (along * across).astype(int))
    assert set(counts.tolist()) == {4}  # 1 along (20 m steps, 20 m long, no point on an edge) x 4 across
    st = view_stats(counts, 1.0, asked=5)
    assert (st.min, st.p5, st.median, st.short_share) == (4, 4, 4, 1.0)
    assert st.share_at_least == {3: 1.0, 5: 0.0, 9: 0.0}


def test_headings_turn_the_footprint_and_a_corner_loses_what_it_should():
    # one photo 30 x 10 m centred on the corner of a 100 m square. Facing east (90 degrees) a quarter of it lies in
    # the field: 75 m2. Turned to face north-east, its long side runs into the field: with a along and b across,
    # the field holds a > |b|, the area of 15 - |b| for |b| <= 5, 125 m2
    field = box(0, 0, 100, 100)
    samples = field_samples(field, 0.25)
    seen = count_views(samples, [[0.0, 0.0]], [45.0], along_m=30.0, across_m=10.0)
    flat = count_views(samples, [[0.0, 0.0]], [90.0], along_m=30.0, across_m=10.0)
    assert seen.sum() * 0.25**2 == pytest.approx(125.0, rel=0.02)
    assert flat.sum() * 0.25**2 == pytest.approx(75.0, rel=0.02)
    assert footprints([[0.0, 0.0]], [45.0], 30.0, 10.0)[0].intersection(field).area == pytest.approx(125.0)
    on_diagonal = np.abs(samples.xy[:, 0] - samples.xy[:, 1]) < 1.0
    assert seen[on_diagonal & (samples.xy[:, 0] < 10)].all() and not flat[on_diagonal & (samples.xy[:, 0] > 6)].any()


def test_completion_reports_the_least_views_a_dense_sampling_finds():
    rng = np.random.default_rng(4)
    for _ in range(5):
        pts = rng.uniform(0, 200, size=(7, 2))
        field = shapely.convex_hull(shapely.multipoints(pts)).buffer(8.0).difference(Point(100, 100).buffer(12.0))
        dx, dy, fa, fc = 15.0, 27.0, 58.0, 86.0
        s = np.arange(-80.0, 290.0, dx)
        t = np.arange(290.0, -80.0, -dy)
        S, T = np.meshgrid(s, t)
        inside = shapely.contains_xy(field, S, T)
        for k in (1, 3, 5):
            done = complete(field, s, t, inside, np.ones_like(inside), (dx, dy), (fa, fc), k)
            assert done.least >= k and done.short_m2 == 0.0
            photos = np.column_stack((S[done.chosen], T[done.chosen]))
            counts = count_views(field_samples(field, 0.5), photos, 90.0, along_m=fa, across_m=fc)
            assert counts.min() >= done.least  # every point sampled sees at least what the exact count says


def test_completion_stays_out_of_no_fly_cells_and_says_what_falls_short():
    field = box(0, 0, 120, 60)
    s, t = np.arange(-60.0, 181.0, 15.0), np.arange(120.0, -61.0, -27.0)
    S, T = np.meshgrid(s, t)
    inside = shapely.contains_xy(field, S, T)
    # nothing west of the field may be flown: a point on its western edge is seen by two photos along its row
    # (within 29 m east of it) in each of the rows within 43 m, three or four: seven cannot be had everywhere
    banned = S < 0
    done = complete(field, s, t, inside, ~banned, (15.0, 27.0), (58.0, 86.0), 7)
    assert not (done.chosen & banned).any()
    assert done.least == 6 and done.short_m2 > 0 and done.short_xy[0] < 15


# ---------------------------------------------------------------- the replay against the autopilot


def _sitl(name: str):
    return np.array(json.loads((VIEWS / f"{name}.json").read_text()))


@pytest.mark.parametrize("waypoints, flown, behaviour, held", [
    ("heading-every-waypoint", "heading-every-waypoint-defaults", 2, True),
    ("heading-once", "heading-once-wp_yaw_behavior0", 0, True),
    ("heading-once", "heading-once-defaults", 2, False),
    *[(f"{f}-aero", f"{f}-aero", 2, False) for f in SITL_FIELDS],
    *[(f"{f}-qgc", f"{f}-qgc", 2, False) for f in SITL_FIELDS[:3]],
])
def test_the_replay_takes_the_photos_where_and_as_the_autopilot_did(waypoints, flown, behaviour, held):
    items = read_wpl((VIEWS / f"{waypoints}.waypoints").read_text())
    proj = utm_for(items[0].params[5], items[0].params[4])
    photos = replay(items, proj, speed_m_s=5.0, yaw_behavior=behaviour)
    sitl = _sitl(flown)
    assert len(photos) == len(sitl)
    x, y = proj.forward(sitl[:, 1], sitl[:, 0])
    off = np.hypot(photos.xy[:, 0] - x, photos.xy[:, 1] - y)
    assert off.max() <= 3.0, off.max()
    turn = np.abs((photos.true_heading_deg - sitl[:, 2] + 180.0) % 360.0 - 180.0)
    assert photos.held.all() == held
    if held:
        assert turn.max() <= 5.0
    else:
        # facing along the path: on the grid's rows the heading is the run's, at corners rotated part way
        assert np.median(turn) <= 2.0 and turn.max() <= 70.0


def test_the_replayed_views_are_those_of_the_autopilots_photos():
    # views under the photos of bf_cotton's mission with the heading held, as the autopilot reported them and as
    # replayed from the file flown: the same but where a footprint's edge moved by the metre or two between them
    items = read_wpl((VIEWS / "heading-every-waypoint.waypoints").read_text())
    proj = utm_for(items[0].params[5], items[0].params[4])
    photos = replay(items, proj)
    sitl = _sitl("heading-every-waypoint-defaults")
    x, y = proj.forward(sitl[:, 1], sitl[:, 0])
    field = shapely.convex_hull(shapely.multipoints(np.column_stack((x, y))))  # the ground the photos stand over
    _, mine = field_views(field, photos.xy, photos.heading_deg, along_m=80.0, across_m=120.0)
    conv = proj.convergence(x, y)
    _, theirs = field_views(field, np.column_stack((x, y)), sitl[:, 2] - conv, along_m=80.0, across_m=120.0)
    assert np.mean(mine == theirs) > 0.85 and np.abs(mine - theirs).max() <= 3
    a, b = view_stats(mine), view_stats(theirs)
    assert abs(a.min - b.min) <= 1 and abs(a.p5 - b.p5) <= 1 and abs(a.median - b.median) <= 1


# ---------------------------------------------------------------- min views and the heading, end to end


def _metres_field(geom, name: str):
    proj = utm_for(4.6, 44.1)
    x0, y0 = proj.forward([4.6], [44.1])
    return from_geometry(proj.to_lonlat(shapely.affinity.translate(geom, float(x0[0]), float(y0[0]))), name=name)


@pytest.mark.parametrize("k", [3, 5, 9])
def test_min_views_on_a_thin_strip(k):
    strip = _metres_field(box(0, 0, 400, 12), "strip")  # 12 m wide: far thinner than a line spacing at 60 m
    plan = plan_field(strip, altitude_m=60, grid_angle=90, pattern="lawnmower", min_views=k)
    assert plan.views.min >= k and plan.grid.least_views >= k
    assert plan.summary()["views"]["min_views"] == k
    outside = ~shapely.contains_xy(strip.utm, *plan.grid.centres_m.T)
    assert outside.any()  # a line of cells cannot see a strip k times from inside it alone
    assert not any("fewer than" in w for w in plan.warnings)


def test_min_views_beside_a_hole_and_a_no_fly_zone(tmp_path):
    field = _metres_field(box(0, 0, 240, 160).difference(box(90, 50, 150, 110)), "holed")
    # the views of the photos a mission takes: the lawnmower's (every cell once), no planner needed
    plan = plan_field(field, altitude_m=60, pattern="lawnmower", grid_angle=0)
    assert plan.views.min >= 5
    in_hole = shapely.contains_xy(field.holes[0], *plan.grid.centres_m.T)
    assert not in_hole.any()  # the ground around the hole is seen from around it
    # a no-fly zone along the western and southern sides, 300 m deep: the south-western corner cannot be seen five times
    west = shapely.affinity.translate(shapely.union_all([box(-300, -300, 0, 460), box(-300, -300, 540, 0)]), *_origin())
    zone = tmp_path / "west.geojson"
    zone.write_text(json.dumps({"type": "Feature", "properties": {},
                                "geometry": shapely.geometry.mapping(field.projection.to_lonlat(west))}))
    from aerocover.field import read_field

    src = tmp_path / "holed.geojson"
    src.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(field.lonlat)}))
    fenced = read_field(src, exclude=[zone])
    short = plan_field(fenced, altitude_m=60, pattern="lawnmower", grid_angle=0)
    assert not shapely.intersects_xy(fenced.no_fly[0], *short.grid.centres_m.T).any()
    assert short.grid.short_m2 > 0 and short.views.min < 5
    warned = [w for w in short.warnings if "seen by fewer than 5 photos" in w]
    assert len(warned) == 1 and "no photo may be taken where more would see it" in warned[0]
    lon, lat = (float(v) for v in warned[0].split(" near ")[1].split(":")[0].split(","))
    x, y = fenced.projection.forward([lon], [lat])
    assert math.hypot(float(x[0]) - fenced.utm.bounds[0], float(y[0]) - fenced.utm.bounds[1]) < 50  # near that corner


def _origin():
    proj = utm_for(4.6, 44.1)
    x0, y0 = proj.forward([4.6], [44.1])
    return float(x0[0]), float(y0[0])


def test_the_heading_held_or_left_to_the_autopilot(tmp_path, capsys):
    words = ["plan", str(EXAMPLE), "--takeoff", "3.19680,43.38079", "--grid-angle", "30", "--planner", "construct",
             "--work", "0.5", "--format", "waypoints,summary", "--json"]
    assert main([*words, "--out", str(tmp_path / "grid")]) == 0
    grid = json.loads(capsys.readouterr().out)
    assert main([*words, "--out", str(tmp_path / "track"), "--heading", "track"]) == 0
    track = json.loads(capsys.readouterr().out)
    held = read_wpl((tmp_path / "grid" / "mission.waypoints").read_text())
    free = read_wpl((tmp_path / "track" / "mission.waypoints").read_text())
    yaws = [it for it in held if it.command == CONDITION_YAW]
    waypoints = sum(it.command == 16 for it in held) - 1  # less the one above the landing point
    assert len(yaws) == waypoints + 1 and not any(it.command == CONDITION_YAW for it in free)
    assert grid["route"]["heading"] == "grid" and track["route"]["heading"] == "track"
    assert grid["mission"]["items"] == len(held) + 1 == track["mission"]["items"] + waypoints + 1
    # the grid's bearing on the ground: its angle on the zone's grid, turned by the meridian convergence
    proj = utm_for(3.1968, 43.3808)
    conv = float(proj.convergence(*proj.forward([3.1968], [43.3808]))[0])
    assert yaws[0].params[0] == pytest.approx(30.0 + conv, abs=0.05)
    photos = replay(held, proj)
    assert photos.held.all() and np.allclose(photos.heading_deg % 180.0, 30.0, atol=1e-3)


@pytest.mark.parametrize("value", ["0", "-1", "101", "five"])
def test_bad_min_views_is_one_line(tmp_path, capsys, value):
    assert main(["plan", str(EXAMPLE), "--out", str(tmp_path / "m"), "--min-views", value]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--min-views" in err
    assert not (tmp_path / "m").exists()
