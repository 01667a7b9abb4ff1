"""The CP-SAT models (credit and passage forms) against exhaustive enumeration on tiny areas."""

from __future__ import annotations

import numpy as np
import pytest

from aerocover import CostModel, Grid, NoPathError, Stop, make_problem, solve
from aerocover.planners.construct import surrogate_cost
from aerocover.planners.improve import improve
from aerocover.problem import Problem

from tests.helpers import largest_part


def _all_paths(problem: Problem):
    """Every coverage path from take-off to landing, by depth-first search."""
    nb = problem.grid.neighbours
    n = problem.n
    seen = np.zeros(n, dtype=bool)
    path = [problem.start]
    seen[problem.start] = True

    def extend():
        here = path[-1]
        if len(path) == n:
            if here == problem.end:
                yield np.asarray(path, dtype=np.int64)
            return
        for v in nb[here]:
            if v >= 0 and not seen[v] and (v != problem.end or len(path) == n - 1):
                seen[v] = True
                path.append(int(v))
                yield from extend()
                path.pop()
                seen[v] = False

    yield from extend()


def _tiny_problems(count: int, objective: str):
    rng = np.random.default_rng(11)
    made = 0
    while made < count:
        mask = rng.random((3, 4)) < 0.8
        if mask.sum() < 5:
            continue
        grid = largest_part(Grid.from_mask(mask, 8 if rng.random() < 0.8 else 4))
        if grid.n < 5:
            continue
        a, b = rng.choice(grid.n, size=2, replace=False)
        rc = grid.cell_rc
        problem = make_problem(grid, tuple(rc[a].tolist()), tuple(rc[b].tolist()),
                               CostModel(objective=objective, cell_size=(10.0, 10.0)))
        paths = list(_all_paths(problem))
        if paths:
            made += 1
            yield problem, paths


@pytest.mark.parametrize("objective", ["turns", "weighted", "time"])
def test_cp_sat_finds_the_enumerated_optimum(objective):
    for problem, paths in _tiny_problems(8, objective):
        result = solve(problem, "exact", rng=0, stop=Stop(time_limit=20))
        if objective == "time":  # optimal for the surrogate, which is what the model weighs
            best = min(surrogate_cost(problem, p) for p in paths)
            assert surrogate_cost(problem, result.path) == pytest.approx(best, abs=1e-3)
        else:
            best = min(problem.objective(p) for p in paths)
            assert result.status == "optimal"
            assert problem.objective(result.path) == pytest.approx(best, abs=1e-6)
            assert result.bound == pytest.approx(best, abs=1e-3)


@pytest.mark.parametrize("objective", ["turns", "weighted"])
def test_a_window_over_the_whole_area_reaches_the_enumerated_optimum(objective):
    for problem, paths in _tiny_problems(6, objective):
        worst = max(paths, key=problem.objective)
        best = min(problem.objective(p) for p in paths)
        path, stats = improve(problem, worst, rng=np.random.default_rng(0), deadline=float("inf"))
        assert stats["whole"]
        assert problem.objective(path) == pytest.approx(best, abs=1e-6)


def test_no_path_is_proven_where_enumeration_finds_none():
    problem = make_problem(Grid.from_strings(["...", "...", "..."], 4), (0, 0), (0, 1))
    # coloured like a chessboard, a 3 x 3 grid needs both ends on the majority colour
    assert not list(_all_paths(problem))
    with pytest.raises(NoPathError):
        solve(problem, "exact", rng=0, stop=Stop(time_limit=10))


def test_the_turn_form_follows_the_weights():
    from aerocover.planners.exact import build_model

    grid = Grid.from_strings(["....", "....", "...."])
    for objective, kind in (("turns", "credits"), ("weighted", "passages"), ("time", "passages")):
        problem = make_problem(grid, (0, 0), (2, 0), CostModel(objective=objective, cell_size=(10.0, 10.0)))
        assert build_model(problem).turns.kind == kind


@pytest.mark.parametrize("objective", ["turns", "weighted"])
def test_a_window_costs_its_crossings_exactly(objective):
    # what the window model says a re-solve saves is what the path really saves,
    # so the fixed headings at the window's entries and exits are costed right
    from ortools.sat.python import cp_model

    from aerocover.planners.construct import construct_paths
    from aerocover.planners.exact import SCALE
    from aerocover.planners.improve import _directions, splice, window_model

    grid = Grid.from_strings(["..........", "..........", "...#......", "..........", "....##....",
                              "..........", ".........."])
    problem = make_problem(grid, (0, 0), (6, 9), CostModel(objective=objective))
    path = construct_paths(problem, np.random.default_rng(0))[-1]  # the worst sweep: room to improve
    moves = _directions(grid.neighbours, path)
    rng = np.random.default_rng(5)
    rc = grid.cell_rc
    saved_somewhere = False
    for _ in range(12):
        r0, c0 = int(rng.integers(0, 4)), int(rng.integers(0, 6))
        inside = (rc[:, 0] >= r0) & (rc[:, 0] < r0 + 4) & (rc[:, 1] >= c0) & (rc[:, 1] < c0 + 5)
        values = []
        for forced in (True, False):
            win = window_model(problem, path, moves, inside)
            if forced:  # the current path's own crossings
                local = {int(g): i for i, g in enumerate(win.cells)}
                own = {(local[int(path[i])], int(moves[i])) for i in range(len(path) - 1)
                       if inside[path[i]] and inside[path[i + 1]]}
                for key, x in win.arcs.items():
                    win.model.Add(x == int(key in own))
            solver = cp_model.CpSolver()
            solver.parameters.num_workers = 1
            assert solver.Solve(win.model) == cp_model.OPTIMAL
            values.append(solver.ObjectiveValue())
        new = splice(path, win, solver)
        real = (surrogate_cost(problem, path) - surrogate_cost(problem, new)) * SCALE
        assert real == pytest.approx(values[0] - values[1], abs=1e-6 * SCALE)
        saved_somewhere |= real > 0
    assert saved_somewhere
