"""The sweep constructor: valid paths on any area, the reason where there is none."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aerocover import CostModel, Grid, NoPathError, Stop, check_path, make_problem, solve
from aerocover.planners.construct import ConstructParams, construct_paths, surrogate_cost
from aerocover.problem import Problem

from tests.helpers import boundary_cells, largest_part, polygon_masks


def _problem(mask, connectivity, pick) -> Problem | None:
    grid = largest_part(Grid.from_mask(mask, connectivity))
    ends = boundary_cells(grid)
    if grid.n < 3 or len(ends) < 2:
        return None
    a, b = pick(ends)
    return Problem(grid=grid, start=int(a), end=int(b), cost=CostModel(objective="turns"))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mask=polygon_masks(), data=st.data())
def test_never_an_invalid_path_on_random_8_connected_areas(mask, data):
    problem = _problem(mask, 8, lambda ends: data.draw(st.lists(st.sampled_from(ends.tolist()), min_size=2, max_size=2, unique=True)))
    if problem is None:
        return
    try:
        paths = construct_paths(problem, np.random.default_rng(0))
    except NoPathError as e:
        assert e.reason and e.proven  # small areas: CP-SAT decides when the sweeps fail
        return
    for path in paths:
        check_path(problem, path)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mask=polygon_masks(max_side=9), data=st.data())
def test_never_an_invalid_path_on_random_4_connected_areas(mask, data):
    problem = _problem(mask, 4, lambda ends: data.draw(st.lists(st.sampled_from(ends.tolist()), min_size=2, max_size=2, unique=True)))
    if problem is None:
        return
    try:
        result = solve(problem, "construct", rng=0)
    except NoPathError as e:
        assert e.reason and e.proven
        return
    rc = check_path(problem, result.path)
    steps = np.abs(np.diff(problem.grid.cell_rc[rc], axis=0)).sum(axis=1)
    assert (steps == 1).all()


def test_a_large_field_is_covered_fast():
    # a 120 x 90 lens-shaped field of about 8,000 cells
    yy, xx = np.mgrid[0:90, 0:120]
    mask = ((xx - 60) / 62.0) ** 2 + ((yy - 45) / 47.0) ** 2 <= 1.0
    grid = Grid.from_mask(mask, 8)
    rc = grid.cell_rc
    start = rc[np.argmin(rc[:, 1])]
    end = rc[np.argmax(rc[:, 1])]
    problem = make_problem(grid, tuple(start.tolist()), tuple(end.tolist()), CostModel(objective="turns"))
    # the first round of sweeps only, ended by its count (a Stop with max_iterations), not by the clock
    result = solve(problem, "construct", rng=0, params=ConstructParams(attempts=0),
                   stop=Stop(max_iterations=1, time_limit=60), bound=False)
    assert len(result.path) == grid.n > 7000
    assert result.runtime < 60  # a guard against a search that has lost its step budget; it takes a few seconds


def test_the_reason_is_given_where_no_path_exists():
    spur = make_problem(Grid.from_strings(["...#.", "....#", "....."]), (0, 0), (2, 0))
    with pytest.raises(NoPathError, match="dead-end"):
        construct_paths(spur, np.random.default_rng(0))
    parity = make_problem(Grid.from_strings(["...", "...", "..."], 4), (0, 0), (0, 1))
    with pytest.raises(NoPathError, match="parity"):
        construct_paths(parity, np.random.default_rng(0))


def test_cp_sat_decides_small_areas_the_sweeps_cannot():
    # a ring of ten cells: no dead end, no cut cell, yet no path joins these two cells;
    # no cheap test sees it, the sweeps fail, CP-SAT proves it
    problem = make_problem(Grid.from_strings(["....", ".##.", "...."]), (0, 1), (1, 3))
    from aerocover import diagnose

    assert diagnose(problem) is None
    with pytest.raises(NoPathError, match="CP-SAT proved") as e:
        construct_paths(problem, np.random.default_rng(0), ConstructParams(attempts=1))
    assert e.value.proven


def test_rectangles_get_the_back_and_forth():
    problem = make_problem(Grid.from_strings(["." * 9] * 6), (0, 0), (5, 0), CostModel(objective="turns"))
    result = solve(problem, "construct", rng=0)
    assert result.turns == 2 * 6 - 2


def test_the_surrogate_is_the_turn_count_for_the_turns_objective(load):
    problem = load("star-30-s11").problem(CostModel(objective="turns"))
    for path in construct_paths(problem, np.random.default_rng(1)):
        assert surrogate_cost(problem, path) == problem.evaluate(path).turns


def test_the_same_seed_gives_the_same_path(load):
    problem = load("holes-60-s11").problem()
    a = construct_paths(problem, np.random.default_rng(5))
    b = construct_paths(problem, np.random.default_rng(5))
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


def test_bad_parameters_are_input_errors():
    from aerocover import InputError

    with pytest.raises(InputError):
        ConstructParams(axes=(5,))
    with pytest.raises(InputError):
        ConstructParams(attempts=-1)
