"""Gridding a field: cells, holes, the grid angle, coverage, cell -> place."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from aerocover.errors import InputError
from aerocover.field import read_field
from aerocover.field.gridding import auto_angle, coverage, edge_bearings, grid_field, serpentine_time

from tests.helpers import EXAMPLE, HOLES


def test_rectangle_exact_tiling():
    g = grid_field(box(0, 0, 100, 40), (10.0, 20.0), 90.0)
    assert g.grid.shape == (2, 10) and g.n == 20
    # row 0 is the northern row at 90 degrees, column 0 the western column
    assert g.centres_m[g.grid.cell(0, 0)] == pytest.approx([5.0, 30.0])
    assert g.centres_m[g.grid.cell(1, 9)] == pytest.approx([95.0, 10.0])
    assert g.inside_share == pytest.approx(np.ones(20))


def test_angle_zero_rows_run_north():
    g = grid_field(box(0, 0, 100, 40), (10.0, 20.0), 0.0)
    # rows run north-south: 4 cells of 10 m along each, 5 rows 20 m apart
    assert g.grid.shape == (5, 4)
    a, b = g.centres_m[g.grid.cell(0, 0)], g.centres_m[g.grid.cell(0, 1)]
    assert b - a == pytest.approx([0.0, 10.0])  # along a row: north
    c = g.centres_m[g.grid.cell(1, 0)]
    assert c - a == pytest.approx([20.0, 0.0])  # next row: to the right of the flight direction


def test_partial_cells_are_included_so_the_field_is_covered():
    g = grid_field(box(0, 0, 95, 35), (10.0, 20.0), 90.0)
    union = shapely.union_all(g.rectangles())
    assert box(0, 0, 95, 35).difference(union).area < 1e-6
    assert g.n == 20  # 10 x 2 cells, the last column and row partly outside


def test_rotated_grid_maps_back():
    poly = shapely.affinity.rotate(box(0, 0, 300, 60), 30, origin=(0, 0))
    g = grid_field(poly, (15.0, 27.0), 60.0)  # rows along the long side (bearing 60)
    rc = g.m_to_rc(g.centres_m)
    assert rc == pytest.approx(g.grid.cell_rc.astype(float), abs=1e-9)
    assert g.rc_to_m(g.grid.cell_rc) == pytest.approx(g.centres_m)
    # along one row the cells step 15 m at bearing 60
    a, b = g.centres_m[g.grid.cell(0, 0)], g.centres_m[g.grid.cell(0, 1)]
    assert math.degrees(math.atan2(*(b - a))) == pytest.approx(60.0)
    assert np.hypot(*(b - a)) == pytest.approx(15.0)


def test_no_cell_centre_in_a_hole_and_photos_cover_the_field():
    f = read_field(HOLES)
    g = grid_field(f.utm, (10.0, 18.0), 30.0, projection=f.projection)
    holes = shapely.union_all(f.holes)
    assert not shapely.contains_xy(holes, g.centres_m[:, 0], g.centres_m[:, 1]).any()
    cov = coverage(g, f.utm, 40.0, 60.0)
    assert cov.photo_coverage_share == pytest.approx(1.0, abs=1e-9)
    assert 0 < cov.photo_area_outside_share < 1
    # the cells' own rectangles tile the field except where a hole took a cell's centre
    assert cov.cell_coverage_share > 0.97


def test_lonlat_of_cells():
    f = read_field(EXAMPLE)
    g = grid_field(f.utm, (15.0, 27.0), 147.0, projection=f.projection)
    x, y = f.projection.forward(g.lonlat[:, 0], g.lonlat[:, 1])
    assert np.column_stack((x, y)) == pytest.approx(g.centres_m, abs=1e-6)
    assert f.lonlat.buffer(0.001).contains(shapely.MultiPoint(g.lonlat))


def test_cells_overlap_field():
    f = read_field(EXAMPLE)
    g = grid_field(f.utm, (15.0, 27.0), 10.0)
    assert (shapely.area(shapely.intersection(g.rectangles(), f.utm)) > 0).all()
    assert (g.inside_share > 0).all() and (g.inside_share <= 1 + 1e-12).all()


def test_max_cells():
    with pytest.raises(InputError, match=r"would need \d+ cells, more than max_cells 10"):
        grid_field(box(0, 0, 100, 100), (10.0, 10.0), 90.0, max_cells=10)


def test_edge_bearings_longest_first():
    poly = Polygon([(0, 0), (400, 0), (400, 50), (0, 50)])
    assert edge_bearings(poly)[:2] == [90.0, 0.0]


def test_auto_angle_follows_a_long_thin_field():
    # a 600 m x 50 m strip at bearing 35: two lines along it, against 23 short ones across
    # (at 60 m wide three lines along it take longer than 23 across: corners cost ArduPilot little)
    poly = shapely.affinity.rotate(box(0, 0, 600, 50), 90 - 35, origin=(0, 0))
    choice = auto_angle(poly, (15.0, 27.0))
    assert choice.angle_deg == pytest.approx(35.0, abs=0.01)
    times = {round(a, 3): t for a, t, _ in choice.tried}
    assert times[round(choice.angle_deg, 3)] == min(times.values())
    across = grid_field(poly, (15.0, 27.0), 125.0)
    assert choice.estimated_time_s < serpentine_time(across.grid, (15.0, 27.0))


def test_phase_search_never_adds_cells():
    f = read_field(HOLES)
    a = grid_field(f.utm, (12.0, 20.0), 75.0, search_phase=False)
    b = grid_field(f.utm, (12.0, 20.0), 75.0)
    assert b.n <= a.n
