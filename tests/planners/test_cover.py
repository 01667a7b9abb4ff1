"""``cover``: the cycle-cover integer programme with subtour cuts proves optima."""

from __future__ import annotations

import time

import numpy as np
import pytest

from aerocover import CostModel, Grid, NoPathError, Stop, make_problem, solve
from aerocover.planners.cover import CoverParams, plan_cover, solve_cover
from aerocover.planners.exact import plan_exact

#: A safety net only: HiGHS closes each of these programmes in under two seconds.
SAFETY = Stop(time_limit=60)


@pytest.mark.parametrize("name", ["vineyard-area3", "T-63", "holes-60-s11", "ring-84", "star-30-s11"])
def test_proves_the_known_optima(name, load):
    inst = load(name)
    assert inst.reference["proven"]
    optimum = inst.reference["turns"]
    result = solve(inst.problem(CostModel(objective="turns")), "cover", rng=0, stop=SAFETY)
    assert result.status == "optimal"
    assert result.turns == optimum == result.bound


def test_subtours_are_cut_until_one_path_is_left(load):
    # ring-84's cycle cover alone is a path plus cycles round the ring
    inst = load("ring-84")
    problem = inst.problem(CostModel(objective="turns"))
    out = solve_cover(problem, time.perf_counter() + SAFETY.time_limit)
    assert out.path is not None and out.cuts >= 1 and out.rounds >= 2
    assert problem.evaluate(out.path).turns == inst.reference["turns"]


@pytest.mark.parametrize("objective", ["weighted", "time"])
def test_other_objectives_agree_with_cp_sat(objective, load):
    problem = load("vineyard-area2").problem(CostModel(objective=objective, cell_size=(10.0, 10.0)))
    a = plan_cover(problem, rng=np.random.default_rng(0), stop=SAFETY)
    b = plan_exact(problem, rng=np.random.default_rng(0), stop=SAFETY)
    if objective == "weighted":
        assert a.status == b.status == "optimal"
        assert a.cost.weighted == pytest.approx(b.cost.weighted)
        assert a.bound == pytest.approx(a.cost.weighted)
    else:  # both proven best for the same surrogate
        from aerocover.planners.construct import surrogate_cost

        assert surrogate_cost(problem, a.path) == pytest.approx(surrogate_cost(problem, b.path))


def test_out_of_time_it_returns_the_constructors_path_and_says_so(load):
    # no programme starts with less than 10 ms left, so with a millisecond none is solved on any machine
    problem = load("rect-8x20").problem(CostModel(objective="turns"))
    r = plan_cover(problem, rng=np.random.default_rng(0), stop=Stop(time_limit=1e-3))
    assert r.status == "feasible"
    assert "not closed" in r.message


def test_out_of_rounds_it_returns_the_constructors_path_with_the_bound(load):
    # ring-84 needs a second programme, after the first one's subtour cuts
    inst = load("ring-84")
    problem = inst.problem(CostModel(objective="turns"))
    r = plan_cover(problem, rng=np.random.default_rng(0), params=CoverParams(max_rounds=1), stop=SAFETY)
    assert r.status == "feasible" and "not closed" in r.message and r.extra["rounds"] == 1
    assert r.bound is not None and r.bound <= inst.reference["turns"] <= r.turns


def test_no_path_is_reported_with_its_reason():
    # 4-connected 3x3 from a corner to an edge middle: parity rules every path out
    grid = Grid.from_strings(["...", "...", "..."], connectivity=4)
    problem = make_problem(grid, (0, 0), (0, 1), CostModel(objective="turns"))
    with pytest.raises(NoPathError):
        plan_cover(problem, rng=np.random.default_rng(0))


def test_same_seed_same_path(load):
    problem = load("ring-84").problem(CostModel(objective="turns"))
    a = plan_cover(problem, rng=np.random.default_rng(3), stop=SAFETY)
    b = plan_cover(problem, rng=np.random.default_rng(3), stop=SAFETY)
    assert np.array_equal(a.path, b.path)


def test_params_are_checked():
    from aerocover import InputError

    with pytest.raises(InputError):
        CoverParams(work=0)
    with pytest.raises(InputError):
        CoverParams(max_rounds=0)
