"""The flight over a grid: coverage paths, and walks with transit where none exists."""

import numpy as np
import pytest
import shapely

from aerocover.cost import CostModel, evaluate
from aerocover.errors import InvalidPathError
from aerocover.grid import Grid
from aerocover.mission.route import END_CANDIDATES, Segment, check_walk, greedy_walk, peel, plan_route, splice_spurs
from aerocover.planners import Stop
from aerocover.problem import Problem, check_path

COST = CostModel(objective="time", cell_size=(10.0, 15.0))
STOP = Stop(time_limit=5)


def _orders(g, start, end):
    s, e = g.cell(*start), g.cell(*end)
    rest = lambda c: [c] + [k for k in range(g.n) if k != c]  # noqa: E731
    return np.array(rest(s)), np.array(rest(e))


def _photographed_once(g, route):
    shots = np.bincount(route.cells[route.photo], minlength=g.n)
    assert (shots == 1).all()
    assert route.transit == len(route.cells) - g.n


def test_rectangle_is_a_coverage_path():
    g = Grid.from_strings(["....", "....", "...."])
    so, eo = _orders(g, (0, 0), (2, 3))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    assert r.transit == 0 and r.transit_reason is None
    check_path(Problem(g, r.start, r.end, COST), r.cells)
    assert r.cost.flight_time_s == pytest.approx(evaluate(g.cell_rc[r.cells], COST).flight_time_s)


def test_same_nearest_cell_for_both_ends_picks_another_end():
    g = Grid.from_strings(["....", "...."])
    so, _ = _orders(g, (0, 0), (0, 0))
    r = plan_route(g, so, so, COST, planner="exact", stop=STOP)
    assert r.start == g.cell(0, 0) and r.end != r.start
    assert "other than the start cell" in r.end_note
    assert r.transit == 0


def test_end_moves_to_the_dead_end_when_that_makes_a_path():
    # one spike: its tip is a dead end, so the path must end there
    g = Grid.from_strings(["#.##", "#.##", "....", "...."])
    so, eo = _orders(g, (3, 0), (3, 3))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    assert r.transit == 0
    assert r.end == g.cell(0, 1)
    assert "leaves a path" in r.end_note


SPIKES = [
    "#.###.#",
    "#.###.#",
    ".......",
    ".......",
    ".......",
    "###.###",
    "###.###",
]


def test_dead_end_spurs_fly_out_and_back():
    g = Grid.from_strings(SPIKES)
    so, eo = _orders(g, (2, 0), (4, 6))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    _photographed_once(g, r)
    # three spike tips, each a dead end: at least one transit each, and no more here
    assert r.transit == 3
    assert "dead-end" in r.transit_reason
    assert r.extra["methods"] == ["core path with spurs out and back"]
    moves = np.abs(np.diff(g.cell_rc[r.cells], axis=0))
    assert (moves.max(axis=1) == 1).all()
    assert r.cells[0] == g.cell(2, 0) and r.cells[-1] == g.cell(4, 6)


def test_peel_keeps_ends_and_builds_a_forest():
    g = Grid.from_strings(SPIKES)
    core, parent = peel(g, {g.cell(2, 0), g.cell(4, 6)})
    peeled = set(np.flatnonzero(~core).tolist())
    assert peeled == {g.cell(0, 1), g.cell(0, 5), g.cell(6, 3)}
    for c in peeled:
        assert core[parent[c]] or parent[c] in peeled


def test_splice_inserts_the_tour_where_the_spur_hangs():
    g = Grid.from_strings(["...", "#.#", "#.#"])  # a T: the stem's tip is a dead end
    core, parent = peel(g, {g.cell(0, 0), g.cell(0, 2)})
    assert np.flatnonzero(~core).tolist() == [g.cell(2, 1)] and parent[g.cell(2, 1)] == g.cell(1, 1)
    path = np.array([g.cell(0, 0), g.cell(0, 1), g.cell(1, 1), g.cell(0, 2)])
    cells, photo = splice_spurs(path, core, parent, g)
    rc = g.cell_rc[cells].tolist()
    assert rc == [[0, 0], [0, 1], [1, 1], [2, 1], [1, 1], [0, 2]]  # back over [1, 1], then on
    assert photo.tolist() == [True, True, True, True, False, True]
    # 4-connected, the whole stem is a spur of the top row; the way back skips [0, 1]
    g4 = Grid.from_strings(["...", "#.#", "#.#"], connectivity=4)
    core, parent = peel(g4, {g4.cell(0, 0), g4.cell(0, 2)})
    assert core.sum() == 3
    cells, photo = splice_spurs(np.array([g4.cell(0, 0), g4.cell(0, 1), g4.cell(0, 2)]), core, parent, g4)
    assert g4.cell_rc[cells].tolist() == [[0, 0], [0, 1], [1, 1], [2, 1], [1, 1], [0, 1], [0, 2]]
    assert int((~photo).sum()) == 2


def test_greedy_walk_covers_everything():
    g = Grid.from_strings(["..#..", ".....", "..#..", ".#..."], connectivity=4)
    start, end = g.cell(0, 0), g.cell(0, 4)
    cells, photo = greedy_walk(g, start, end)
    assert cells[0] == start and cells[-1] == end
    assert (np.bincount(cells[photo], minlength=g.n) == 1).all()
    nb = g.neighbours[cells[:-1]]
    assert (nb == cells[1:, None]).any(axis=1).all()


def test_disconnected_parts_are_flown_one_after_the_other():
    g = Grid.from_strings(["...#...", "...#...", "...#..."])
    so, eo = _orders(g, (0, 0), (2, 6))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    _photographed_once(g, r)
    assert r.extra["parts"] == 2 and len(r.segments) == 2
    assert "2 parts" in r.transit_reason
    assert r.cells[0] == g.cell(0, 0)
    left = set(r.segments[0].cells.tolist())
    assert left == {g.cell(i, j) for i in range(3) for j in range(3)}


def test_check_walk_catches_a_dropped_cell():
    g = Grid.from_strings(["..."])
    seg = Segment(np.array([0, 1]), np.array([True, True]), None, "test")
    with pytest.raises(InvalidPathError, match="photographed 0 times"):
        check_walk(g, (seg,))
    bad = Segment(np.array([0, 2, 1]), np.array([True, True, True]), None, "test")
    with pytest.raises(InvalidPathError, match="not neighbours"):
        check_walk(g, (bad,))


def test_same_seed_same_route():
    # wavefront is deterministic whatever the machine's load (CP-SAT's parallel workers need not be)
    g = Grid.from_strings(SPIKES)
    so, eo = _orders(g, (2, 0), (4, 6))
    a = plan_route(g, so, eo, COST, planner="wavefront", rng=3, stop=STOP)
    b = plan_route(g, so, eo, COST, planner="wavefront", rng=3, stop=STOP)
    assert np.array_equal(a.cells, b.cells) and np.array_equal(a.photo, b.photo)


def test_long_spurs_do_not_recurse():
    # two 600-cell strips hanging off a small block: two dead ends, so both are flown out and back
    n = 600
    rows = ["#...#"] * 3 + [".###."] * n
    g = Grid.from_strings(rows)
    so, eo = _orders(g, (1, 2), (0, 2))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    _photographed_once(g, r)
    assert r.end == g.cell(0, 2)
    assert 2 * n - 2 <= r.transit <= 2 * n


def test_one_far_dead_end_becomes_the_end():
    n = END_CANDIDATES + 100  # the tip lies beyond the end cells tried nearest the landing point first
    g = Grid.from_strings(["#...#"] * 3 + ["#.###"] * n)
    so, eo = _orders(g, (1, 2), (0, 2))
    r = plan_route(g, so, eo, COST, planner="exact", stop=STOP)
    assert r.transit == 0 and r.end == g.cell(2 + n, 1)


def test_far_feasible_end_against_near_end_with_transit():
    # a 4 x 6 block with a 2-cell spike far from the landing point: ending at its tip means a long way back
    g = Grid.from_strings(["#####.", "#####.", "......", "......", "......", "......"])
    so, eo = _orders(g, (5, 0), (5, 1))
    landing = np.array([0.0, -5 * 15.0])  # at cell [5, 0] in the grid's metric frame (x = col * dx, y = -row * dy)
    r = plan_route(g, so, eo, COST, planner="wavefront", stop=STOP, landing_xy=landing)
    _photographed_once(g, r)
    assert r.end == g.cell(5, 1) and r.transit >= 1
    assert "would reach the landing point" in r.end_note
    # with the landing point beyond the spike's tip, ending there is quicker and needs no transit
    far = np.array([5 * 10.0, 2 * 15.0])
    r2 = plan_route(g, so, eo, COST, planner="wavefront", stop=STOP, landing_xy=far)
    assert r2.transit == 0 and r2.end == g.cell(0, 5)


def test_detours_go_around_holes():
    from shapely.geometry import LineString, box

    from aerocover.mission.detour import add_detours, detour

    hole = box(4, -1, 6, 1)
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    out, source = add_detours(pts, [hole, box(9, 4, 11, 5)], margin=1.0)
    assert source[0] == 0 and source[-1] == 3 and (source == -1).sum() == len(out) - 4
    assert not LineString(out).intersects(hole) and not LineString(out).intersects(box(9, 4, 11, 5))
    # a UTM-sized offset must not hide a short leg (coordinates of millions of metres)
    big = np.array([600_000.0, 6_500_000.0])
    out2, _ = add_detours(pts + big, [shapely.affinity.translate(hole, *big)], margin=1.0)
    assert len(out2) > 4
    # an end inside the margin: smaller margins, then the hull
    assert not LineString([(4.5, 1.5), *detour(np.array([4.5, 1.5]), np.array([5.5, -3.0]), [hole]), (5.5, -3.0)]).intersects(hole)
