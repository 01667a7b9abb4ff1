"""Lower bounds on turns: valid on every area, fast on large ones."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aerocover import CostModel, Grid, NoPathError, Stop, make_problem
from aerocover.bounds import (
    CC_SIMPLEX_CELLS,
    LP_CELLS,
    corner_cells,
    cycle_cover_bound,
    cycle_cover_programme,
    lagrangian_bound,
    line_cover_bound,
    lines,
    turn_lower_bound,
)
from aerocover.planners.exact import plan_exact
from aerocover.problem import Problem

from tests.helpers import boundary_cells, largest_part, polygon_masks


def _lines_by_walking(grid: Grid):
    """The maximal runs by walking each one from its head: the plain definition."""
    orients = (0, 6, 7, 5) if grid.connectivity == 8 else (0, 6)
    nb = grid.neighbours
    line_of = np.full((grid.n, len(orients)), -1)
    count = 0
    for k, d in enumerate(orients):
        for head in np.flatnonzero(nb[:, (d + 4) % 8] < 0):
            c = head
            while c >= 0:
                line_of[c, k] = count
                c = nb[c, d]
            count += 1
    return line_of


@settings(max_examples=30, deadline=None)
@given(mask=polygon_masks(max_side=14), conn=st.sampled_from([4, 8]))
def test_lines_match_the_plain_definition(mask, conn):
    grid = Grid.from_mask(mask, conn)
    line_of, orientation = lines(grid)
    assert np.array_equal(line_of, _lines_by_walking(grid))
    assert len(orientation) == line_of.max() + 1


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mask=polygon_masks(max_side=7), data=st.data())
def test_never_above_the_exact_planners_path_on_random_areas(mask, data):
    grid = largest_part(Grid.from_mask(mask, 8))
    ends = boundary_cells(grid)
    if grid.n < 4 or len(ends) < 2:
        return
    a, b = data.draw(st.lists(st.sampled_from(ends.tolist()), min_size=2, max_size=2, unique=True))
    problem = Problem(grid=grid, start=a, end=b, cost=CostModel(objective="turns"))
    try:
        r = plan_exact(problem, rng=np.random.default_rng(0), stop=Stop(time_limit=10))
    except NoPathError as e:
        assert e.proven  # where a path exists CP-SAT finds one at once
        return
    # a bound lies below every path, proven optimal or not; CP-SAT nearly
    # always proves these small areas, which makes the comparison tight
    assert line_cover_bound(grid, ends=(a, b))[0] <= r.turns
    assert turn_lower_bound(grid) <= r.turns
    assert turn_lower_bound(grid, ends=(a, b)) <= r.turns


def test_corner_cells_need_a_turn():
    grid = Grid.from_strings(["....", "....", "...."])
    # the four corners of a rectangle: no two opposite neighbours in any orientation
    assert sorted(grid.cell_rc[corner_cells(grid)].tolist()) == [[0, 0], [0, 3], [2, 0], [2, 3]]


def test_rectangles_get_the_back_and_forth_bound():
    assert turn_lower_bound(Grid.from_strings(["......"] * 4)) == 6
    assert turn_lower_bound(Grid.from_strings(["......"] * 3, 4)) == 4


def test_large_areas_use_the_relaxation_and_stay_fast():
    yy, xx = np.mgrid[0:80, 0:100]
    mask = ((xx - 50) / 51.0) ** 2 + ((yy - 40) / 41.0) ** 2 <= 1.0
    grid = Grid.from_mask(mask, 8)
    assert grid.n > LP_CELLS
    t = time.perf_counter()
    bound, proven = line_cover_bound(grid)
    assert time.perf_counter() - t < 60  # a guard against the integer programme (it takes well under a second)
    assert not proven
    # positive, and below the turns of a real path
    rc = grid.cell_rc
    problem = make_problem(grid, tuple(rc[0].tolist()), tuple(rc[-1].tolist()), CostModel(objective="turns"))
    from aerocover.planners.construct import construct_paths

    path = construct_paths(problem, np.random.default_rng(0), deadline=time.perf_counter())[0]
    assert 60 < bound <= problem.evaluate(path).turns


# --- the cycle-cover bound --------------------------------------------------


@pytest.mark.parametrize("name", ["vineyard-area3", "T-63", "holes-60-s11", "star-30-s11", "blocks-40-s11"])
def test_cycle_cover_bound_reaches_proven_optima(name, load):
    inst = load(name)
    assert inst.reference["proven"]
    optimum = inst.reference["turns"]
    problem = inst.problem()
    ends = (problem.start, problem.end)
    assert cycle_cover_bound(inst.grid, ends=ends) == optimum
    assert turn_lower_bound(inst.grid, ends=ends) == optimum
    # the line cover alone is weaker on every one of these
    assert line_cover_bound(inst.grid, ends=ends)[0] < optimum


def test_a_path_is_a_feasible_point_of_the_cycle_cover_programme(load):
    # the programme's rows hold for the passages of a real path, at the path's turns
    inst = load("holes-60-s11")
    problem = inst.problem(CostModel(objective="turns"))
    path = plan_exact(problem, rng=np.random.default_rng(0), stop=Stop(time_limit=20)).path
    prog = cycle_cover_programme(problem.grid, (problem.start, problem.end))
    nb = problem.grid.neighbours
    code = {(int(u), int(v)): d for u in range(problem.n) for d in range(8) if (v := nb[u, d]) >= 0}
    x = np.zeros(len(prog.c))
    index = {(int(c), int(a), int(b)): i for i, (c, a, b) in enumerate(zip(prog.cell, prog.first, prog.second))}
    for k, c in enumerate(path):
        dirs = sorted(code[(int(c), int(w))] for w in (path[k - 1] if k else -1, path[k + 1] if k + 1 < len(path) else -1)
                      if w >= 0)
        x[index[(int(c), dirs[0], dirs[1] if len(dirs) == 2 else -1)]] = 1.0
    assert np.allclose(prog.a @ x, prog.b)
    assert prog.c @ x == problem.evaluate(path).turns


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mask=polygon_masks(max_side=9), conn=st.sampled_from([4, 8]), seed=st.integers(0, 2**16))
def test_any_multipliers_give_a_bound_below_every_path(mask, conn, seed):
    grid = largest_part(Grid.from_mask(mask, conn))
    if grid.n < 3 or grid.n > 40:
        return
    cells = boundary_cells(grid)
    a, b = int(cells[0]), int(cells[len(cells) // 2])
    if a == b:
        return
    problem = make_problem(grid, tuple(grid.cell_rc[a]), tuple(grid.cell_rc[b]), CostModel(objective="turns"))
    try:
        turns = plan_exact(problem, rng=np.random.default_rng(0), stop=Stop(time_limit=10)).turns
    except NoPathError:
        return
    prog = cycle_cover_programme(grid, (a, b))
    y = np.random.default_rng(seed).normal(0.0, 1.0, size=len(prog.b))
    assert lagrangian_bound(prog, y) <= turns + 1e-9
    assert cycle_cover_bound(grid, ends=(a, b)) <= turns


def test_large_areas_get_the_cycle_cover_bound_from_pdlp():
    yy, xx = np.mgrid[0:40, 0:50]
    grid = Grid.from_mask(((xx - 25) / 25.5) ** 2 + ((yy - 20) / 20.5) ** 2 <= 1.0, 8)
    assert grid.n > CC_SIMPLEX_CELLS
    rc = grid.cell_rc
    problem = make_problem(grid, tuple(rc[0].tolist()), tuple(rc[-1].tolist()), CostModel(objective="turns"))
    ends = (problem.start, problem.end)
    t = time.perf_counter()
    bound = cycle_cover_bound(grid, ends=ends)  # PDLP stops at its tolerance or iteration cap, not its clock
    assert time.perf_counter() - t < 60  # a guard, not a benchmark: it takes about 4 s
    from aerocover.planners.construct import construct_paths

    path = construct_paths(problem, np.random.default_rng(0), deadline=time.perf_counter())[0]
    # the line-cover bound beside it, its integer programme cut short: its dual bound (59 here, 60 after its 20 s
    # guard, 58 the relaxation's), all well below the cycle-cover bound (74)
    assert line_cover_bound(grid, time_limit=0.05, ends=ends)[0] < bound <= problem.evaluate(path).turns
