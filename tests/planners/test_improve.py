"""The LNS improver: exact window re-solves that keep the path a coverage path."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aerocover import CostModel, Grid, InputError, Stop, check_path, make_problem, solve
from aerocover.planners.construct import construct_paths, surrogate_cost
from aerocover.planners.improve import LnsParams, _directions, _walk, improve, resplice, splice, window_model
from aerocover.problem import Problem

from tests.helpers import boundary_cells, largest_part, polygon_masks

#: Seconds after which a run stopped by its window count would give up (a
#: safety net: every run here ends by its count or target in a few seconds).
SAFETY = 60.0


def _column_sweep(grid: Grid, rows: int, cols: int) -> np.ndarray:
    path = []
    for c in range(cols):
        order = range(rows) if c % 2 == 0 else range(rows - 1, -1, -1)
        path += [grid.cell(r, c) for r in order]
    return np.asarray(path)


def test_windows_turn_a_bad_sweep_into_a_better_one():
    grid = Grid.from_strings(["." * 8] * 5)
    problem = make_problem(grid, (0, 0), (0, 7), CostModel(objective="turns"))
    path = check_path(problem, _column_sweep(grid, 5, 8))  # 14 turns; rows would need about 8
    best, stats = improve(problem, path, rng=np.random.default_rng(0), deadline=time.perf_counter() + SAFETY,
                          params=LnsParams(whole_cells=0), max_windows=15)
    check_path(problem, best)
    assert problem.evaluate(best).turns < 14
    assert stats["windows"] == 15 and stats["improved"] >= 1
    costs = stats["trace"][1]
    assert (np.diff(costs) < 0).all()  # the trace records strict improvements only


def test_a_window_with_several_crossings_is_spliced_into_one_path(load):
    problem = load("holes-60-s11").problem(CostModel(objective="turns"))
    path = construct_paths(problem, np.random.default_rng(0))[0]
    moves = _directions(problem.grid.neighbours, path)
    rc = problem.grid.cell_rc
    inside = (rc[:, 0] >= 1) & (rc[:, 0] < 6) & (rc[:, 1] >= 2) & (rc[:, 1] < 8)
    win = window_model(problem, path, moves, inside)
    assert len(win.segments) >= 2
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    assert solver.Solve(win.model) == cp_model.OPTIMAL
    new = splice(path, win, solver)
    check_path(problem, new)
    # outside the window every move of the old path is still made
    old_moves = {(int(a), int(b)) for a, b in zip(path[:-1], path[1:]) if not (inside[a] and inside[b])}
    new_moves = {(int(a), int(b)) for a, b in zip(new[:-1], new[1:])}
    assert old_moves <= new_moves
    assert surrogate_cost(problem, new) <= surrogate_cost(problem, path)


def _solved(win):
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    assert solver.Solve(win.model) == cp_model.OPTIMAL
    return solver


def test_two_disjoint_windows_drawn_on_one_path_apply_one_after_the_other(load):
    problem = load("ring-84").problem(CostModel(objective="turns"))
    path = construct_paths(problem, np.random.default_rng(0))[0]
    moves = _directions(problem.grid.neighbours, path)
    rc = problem.grid.cell_rc
    boxes = [((2, 7), (0, 5)), ((2, 7), (6, 10))]  # save 4 and 5 turns on their own
    wins = []
    for (r0, r1), (c0, c1) in boxes:
        inside = (rc[:, 0] >= r0) & (rc[:, 0] < r1) & (rc[:, 1] >= c0) & (rc[:, 1] < c1)
        wins.append(window_model(problem, path, moves, inside))
    solvers = [_solved(w) for w in wins]
    base = surrogate_cost(problem, path)
    saving = [base - surrogate_cost(problem, splice(path, w, s)) for w, s in zip(wins, solvers)]
    assert min(saving) > 0  # both windows improve the path on their own
    first = splice(path, wins[0], solvers[0])
    both = resplice(first, wins[1], solvers[1])
    assert both is not None
    check_path(problem, both)
    # the windows are disjoint, so their savings add up
    assert surrogate_cost(problem, both) == pytest.approx(base - sum(saving))
    # on the path it was drawn on, re-linking gives what splicing gives
    assert np.array_equal(resplice(path, wins[1], solvers[1]), splice(path, wins[1], solvers[1]))


def test_a_walk_that_is_not_one_whole_path_is_refused():
    succ = np.array([1, 2, 3, -1])
    assert _walk(succ, 0, 3).tolist() == [0, 1, 2, 3]
    assert len(_walk(succ, 0, 2)) == 0  # ends elsewhere
    assert len(_walk(np.array([1, 3, 1, -1]), 0, 3)) == 0  # cell 2 left out
    assert len(_walk(np.array([1, 0, 3, -1]), 0, 3)) == 0  # a cycle


def test_windows_in_flight_at_once_keep_one_valid_path(load):
    # two windows at a time happen only under a deadline (not a window count);
    # the run ends at the target, which LNS reaches from 30 turns in well under a second
    problem = load("ring-84").problem(CostModel(objective="turns"))
    start = construct_paths(problem, np.random.default_rng(0))[0]
    assert surrogate_cost(problem, start) == 30
    best, stats = improve(problem, start, rng=np.random.default_rng(0), deadline=time.perf_counter() + SAFETY,
                          params=LnsParams(parallel=2), target=18)
    check_path(problem, best)
    assert surrogate_cost(problem, best) <= 18
    assert stats["windows"] > 2  # no window has saved more than 8 turns here


@pytest.mark.parametrize("name", ["vineyard-area1", "vineyard-area2", "vineyard-area3", "star-30-s11"])
def test_small_areas_are_solved_exactly_in_one_window(name, load):
    inst = load(name)
    assert inst.grid.n <= LnsParams().whole_cells
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "lns", rng=0, stop=Stop(time_limit=SAFETY, max_iterations=1))
    assert result.extra["windows"] == 1 and result.extra["whole"]
    assert result.status == "optimal" and result.turns == inst.reference["turns"]


@pytest.mark.parametrize("objective", ["turns", "weighted", "time"])
def test_every_objective_never_gets_worse_than_the_start(objective, load):
    problem = load("rect-6x6").problem(CostModel(objective=objective, cell_size=(10.0, 10.0)))
    start = construct_paths(problem, np.random.default_rng(0))[0]
    best, _ = improve(problem, start, rng=np.random.default_rng(0), deadline=time.perf_counter() + SAFETY,
                      params=LnsParams(whole_cells=0), max_windows=6)
    assert surrogate_cost(problem, best) <= surrogate_cost(problem, start) + 1e-9
    result = solve(problem, "lns", rng=0, stop=Stop(time_limit=SAFETY, max_iterations=4))
    assert result.cost.objective == objective
    assert surrogate_cost(problem, result.path) <= result.extra["constructed_cost"] + 1e-9


def test_the_same_seed_gives_the_same_path(load):
    problem = load("holes-60-s11").problem(CostModel(objective="turns"))
    stop = Stop(time_limit=SAFETY, max_iterations=8)
    a = solve(problem, "lns", rng=4, stop=stop)
    b = solve(problem, "lns", rng=4, stop=stop)
    assert np.array_equal(a.path, b.path)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mask=polygon_masks(max_side=10), data=st.data())
def test_never_an_invalid_path_on_random_areas(mask, data):
    grid = largest_part(Grid.from_mask(mask, 8))
    ends = boundary_cells(grid)
    if grid.n < 8 or len(ends) < 2:
        return
    a, b = data.draw(st.lists(st.sampled_from(ends.tolist()), min_size=2, max_size=2, unique=True))
    problem = Problem(grid=grid, start=a, end=b, cost=CostModel(objective="turns"))
    from aerocover import NoPathError

    try:
        start = construct_paths(problem, np.random.default_rng(0))[0]
    except NoPathError:
        return
    best, _ = improve(problem, start, rng=np.random.default_rng(1), deadline=time.perf_counter() + SAFETY,
                      params=LnsParams(whole_cells=0), max_windows=4)
    check_path(problem, best)
    assert surrogate_cost(problem, best) <= surrogate_cost(problem, start)


def test_bad_parameters_are_input_errors():
    with pytest.raises(InputError):
        LnsParams(window=1)
    with pytest.raises(InputError):
        LnsParams(turn_bias=2.0)
    with pytest.raises(InputError):
        LnsParams(parallel=0)
