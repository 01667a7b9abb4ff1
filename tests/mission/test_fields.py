"""End to end on real fields: every shared field, and a field with dead-end spikes."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from aerocover.field import from_geometry, read_field
from aerocover.field.projection import utm_for
from aerocover.mission import plan_field, write_outputs

from tests.helpers import SHARED_FIELDS, camera_replay, planner

FIELDS = sorted(SHARED_FIELDS.glob("*.geojson")) if SHARED_FIELDS.is_dir() else []
TARGET_CELLS = 30


def _altitude_for(field, cells=TARGET_CELLS):
    # Phantom 4 RTK, 75 / 70 %: a cell is 0.25 h by 0.45 h at altitude h (GSD * pixels = h * 1.0 and h * 1.5)
    return max(10.0, math.sqrt(field.area_m2 / (cells * 0.25 * 0.45)))


def _check(plan):
    f, g, r = plan.field, plan.grid, plan.route
    assert r.photos == g.n  # every cell photographed once, none dropped
    assert np.bincount(r.cells[r.photo], minlength=g.n).tolist() == [1] * g.n
    assert plan.coverage.photo_coverage_share == pytest.approx(1.0, abs=1e-6)
    pts = shapely.points(g.centres_m[r.cells])
    for hole in f.holes:
        assert not shapely.contains(hole, pts).any()
    # every photo sees some of the field (none beyond it for nothing), and every point is seen as often as asked
    photos = g.footprints(plan.survey.footprint_along_m, plan.survey.footprint_across_m)
    assert (shapely.area(shapely.intersection(photos, f.utm)) > 1.0).all()
    if g.min_views:
        assert plan.views.min >= g.min_views or g.short_m2 > 0
    if r.transit:
        assert r.transit_reason


@pytest.mark.skipif(not FIELDS, reason="the shared fields are not beside the repository")
@pytest.mark.parametrize("path", FIELDS, ids=[p.stem for p in FIELDS])
def test_every_shared_field(path, tmp_path):
    field = read_field(path)
    # the pipeline end to end, the angle searched; the sweep constructor (the planners have a contract suite of their own)
    plan = plan_field(field, camera="phantom4rtk", altitude_m=_altitude_for(field), allow_high=True,
                      planner="construct", work=0.5)
    _check(plan)
    assert 10 <= plan.grid.n <= 80
    write_outputs(plan, tmp_path, "plan,waypoints,geojson,summary")
    assert len(list(tmp_path.iterdir())) == 5  # and the folder's manifest


def _spiky_field():
    # a 180 m x 81 m block with three 8 m wide spikes, 60 m long: each becomes a line of cells with a dead-end tip
    block = box(0, 0, 180, 81)
    spikes = [box(20, 81, 28, 141), box(120, 81, 128, 141), box(80, -60, 88, 0)]
    metres = shapely.union_all([block, *spikes])
    lon0, lat0 = 4.6, 44.1
    proj = utm_for(lon0, lat0)
    x0, y0 = proj.forward([lon0], [lat0])
    moved = shapely.affinity.translate(metres, float(x0[0]), float(y0[0]))
    return from_geometry(proj.to_lonlat(moved), name="spikes")


def test_dead_end_spikes_fly_with_transit(tmp_path):
    field = _spiky_field()
    # every cell that overlaps the field: the spikes are lines of cells with dead-end tips
    plan = plan_field(field, camera="phantom4rtk", altitude_m=60, grid_angle=90, planner=planner(), work=1.0,
                      cells="overlap")
    _check(plan)
    deg = plan.grid.grid.degree()
    assert (deg == 1).sum() >= 3
    r = plan.route
    assert r.transit >= 1
    assert "dead-end" in r.transit_reason
    s = plan.summary()
    assert s["route"]["transit_cells"] == r.transit and s["route"]["waypoints"] == len(plan.waypoints)
    assert len(plan.waypoints) < plan.grid.n + r.transit  # compact: waypoints only where the heading changes
    write_outputs(plan, tmp_path, "plan,waypoints")
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    loader.load(str(tmp_path / "mission.waypoints"))
    cmds = [loader.wp(i).command for i in range(loader.count())]
    assert cmds.count(16) == 1 + len(plan.waypoints) + 1
    _, shots = camera_replay(loader)  # one photo on each cell centre, none on a transit pass
    x, y = plan.field.projection.forward(shots[:, 0], shots[:, 1])
    d = np.hypot(x[:, None] - plan.grid.centres_m[:, 0], y[:, None] - plan.grid.centres_m[:, 1])
    assert len(shots) == plan.grid.n and d.min(axis=1).max() < 0.5
    assert sorted(d.argmin(axis=1).tolist()) == list(range(plan.grid.n))


def test_photo_cells_see_the_spikes_from_the_block():
    # cells whose centres lie in the field: the block's photos (60 x 90 m) already see the 8 m spikes once
    field = _spiky_field()
    plan = plan_field(field, camera="phantom4rtk", altitude_m=60, grid_angle=90, planner="construct", work=0.5,
                      min_views=1)
    _check(plan)
    overlap = plan_field(field, camera="phantom4rtk", altitude_m=60, grid_angle=90, pattern="lawnmower", cells="overlap")
    assert plan.grid.n < overlap.grid.n
    # a cell whose centre lies outside the field is there because the others' photos leave part of it unseen
    outside = np.flatnonzero(~shapely.contains_xy(field.utm, *plan.grid.centres_m.T))
    assert 0 < len(outside) <= 4
    photos = plan.grid.footprints(plan.survey.footprint_along_m, plan.survey.footprint_across_m)
    for c in outside:
        others = shapely.union_all(np.delete(photos, c))
        assert field.utm.difference(others).area > 1.0
    # five views asked for: the spikes' tips, 60 m out of the block, need photos beyond them
    five = plan_field(field, camera="phantom4rtk", altitude_m=60, grid_angle=90, planner="construct", work=0.5)
    _check(five)
    assert five.views.min >= 5 and five.grid.least_views >= 5 and five.grid.n > plan.grid.n


def test_field_in_two_parts():
    a = box(0, 0, 90, 54)
    b = box(150, 0, 240, 54)
    lon0, lat0 = 4.6, 44.1
    proj = utm_for(lon0, lat0)
    x0, y0 = proj.forward([lon0], [lat0])
    two = shapely.affinity.translate(shapely.MultiPolygon([a, b]), float(x0[0]), float(y0[0]))
    field = from_geometry(proj.to_lonlat(two), name="two parts")
    plan = plan_field(field, camera="phantom4rtk", altitude_m=60, grid_angle=90, planner="construct", work=0.5)
    _check(plan)
    assert plan.route.extra["parts"] == 2
    assert "2 parts" in plan.route.transit_reason


def test_hole_crossings_are_counted():
    from aerocover.mission.pipeline import hole_crossings

    hole = box(4, -1, 6, 1)
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    assert hole_crossings(pts, [hole]) == 1
    assert hole_crossings(pts, []) == 0
    assert hole_crossings(pts, [box(9.8, 4, 10.3, 4.4)]) == 0  # under half a metre of the leg inside
