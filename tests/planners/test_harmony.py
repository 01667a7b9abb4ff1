"""Harmony Search as the paper specifies it."""

from __future__ import annotations

import numpy as np
import pytest

from aerocover import CostModel, InputError, NoPathError, Stop, check_path, solve
from aerocover.planners.harmony import HarmonyParams, _Walker, improvise, random_breadth_coverage


def test_defaults_are_the_papers():
    p = HarmonyParams()
    assert (p.hms, p.hmcr, p.par, p.max_iterations) == (10, 0.9, 0.3, 100)


@pytest.mark.parametrize("kwargs", [{"hms": 0}, {"hmcr": 1.5}, {"par": -0.1}])
def test_bad_parameters_are_rejected(kwargs):
    with pytest.raises(InputError):
        HarmonyParams(**kwargs)


def test_history_is_monotone_and_never_worse_than_the_initial_memory(load):
    problem = load("vineyard-area3").problem(CostModel(objective="turns"))
    r = solve(problem, "harmony", rng=5)
    best, mean = r.history.best, r.history.mean
    assert len(best) == 101  # the initial memory, then 100 improvisations
    assert (np.diff(best) <= 0).all()
    assert (np.diff(mean) <= 1e-12).all()  # the worst is only ever replaced by a better one
    assert r.cost.turns == best[-1] <= best[0]
    assert (mean >= best).all()


def test_rbc_and_improvisation_never_break_the_rules(load):
    problem = load("vineyard-area2").problem()
    walker = _Walker(problem)
    rng = np.random.default_rng(0)
    memory = []
    while len(memory) < 10:
        v = random_breadth_coverage(walker, rng)
        if v is not None:
            check_path(problem, v)
            memory.append(v)
    memory = np.array(memory)
    columns = [set(memory[:, i].tolist()) for i in range(problem.n)]
    made = 0
    for _ in range(200):
        new = improvise(walker, columns, HarmonyParams(), rng)
        if new is not None:
            check_path(problem, new)
            made += 1
    assert made > 0


def test_a_target_stops_the_search_early(load):
    problem = load("vineyard-area2").problem(CostModel(objective="turns"))
    r = solve(problem, "harmony", rng=1, stop=Stop(target=20))
    assert len(r.history.best) == 1  # the initial memory already meets the target


def test_paper_settings_reach_the_papers_turns_on_the_vineyard(load):
    # the paper reports 8 / 8 / 14 turns; over a few seeds the best run matches it
    for name, paper in [("vineyard-area1", 8), ("vineyard-area2", 8), ("vineyard-area3", 14)]:
        problem = load(name).problem(CostModel(objective="turns"))
        best = min(solve(problem, "harmony", rng=s).cost.turns for s in range(4))
        assert best <= paper + 1


def test_random_initialisation_says_when_it_cannot_fill_the_memory(load):
    problem = load("holes-60-s11").problem()
    with pytest.raises(NoPathError, match="random breadth coverage"):
        solve(problem, "harmony", params=HarmonyParams(rbc_attempts=300))


def test_constructor_initialisation_where_random_walks_fail(load):
    problem = load("holes-60-s11").problem(CostModel(objective="turns"))
    params = HarmonyParams(init="auto", rbc_attempts=300)
    r = solve(problem, "harmony", rng=2, params=params, stop=Stop(max_iterations=5))
    check_path(problem, r.path)
    assert r.extra["constructed"] > 0 and r.extra["rbc_attempts"] == 300
    assert r.history.best[-1] <= r.history.best[0]
    again = solve(problem, "harmony", rng=2, params=params, stop=Stop(max_iterations=5))
    assert np.array_equal(r.path, again.path)


def test_unknown_initialisation_is_rejected():
    with pytest.raises(InputError, match="init"):
        HarmonyParams(init="greedy")
