"""``auto``: exact where it proves quickly, else constructor + improver, and says which."""

from __future__ import annotations

import numpy as np
import pytest

from aerocover import CostModel, Grid, InputError, Stop, available, make_problem, solve
from aerocover.planners.auto import AutoParams, _axis_starts, default_work, sweep_axis
from aerocover.planners.construct import construct_paths


def test_auto_is_registered_with_its_parts():
    assert {"auto", "construct", "lns"} <= set(available())


#: Where CP-SAT is to prove an area, it may take this long (a safety net: it takes well under a second).
SAFETY = 60.0


def test_small_areas_are_proven_by_cp_sat(load):
    inst = load("vineyard-area3")
    problem = inst.problem(CostModel(objective="turns"))
    # the head start is long enough that the proof, not the clock, ends it
    result = solve(problem, "auto", rng=0, params=AutoParams(head_start=SAFETY), stop=Stop(time_limit=SAFETY))
    assert result.planner == "auto"
    assert result.status == "optimal" and result.turns == inst.reference["turns"]
    assert result.extra["ran"] == ["construct", "exact"]
    assert "CP-SAT proved optimal" in result.message


def test_areas_above_exact_cells_skip_cp_sat(load):
    inst = load("vineyard-area3")
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "auto", rng=0, params=AutoParams(exact_cells=10),
                   stop=Stop(time_limit=SAFETY, max_iterations=1))
    assert result.extra["ran"] == ["construct", "lns"]
    # 25 cells: LNS's one window is the whole area, solved exactly
    assert result.extra["windows"] == 1
    assert result.status == "optimal" and result.turns == inst.reference["turns"]


def test_large_areas_are_constructed_and_improved():
    # an ellipse of 309 cells, above exact_cells (200); the turn bound's integer programme takes seconds on it
    yy, xx = np.mgrid[0:16, 0:22]
    mask = ((xx - 11) / 12.0) ** 2 + ((yy - 8) / 9.0) ** 2 <= 1.0
    grid = Grid.from_mask(mask, 8)
    rc = grid.cell_rc
    start = tuple(rc[np.argmin(rc[:, 1])].tolist())
    end = tuple(rc[np.argmax(rc[:, 1])].tolist())
    problem = make_problem(grid, start, end, CostModel(objective="turns"))
    result = solve(problem, "auto", rng=0, stop=Stop(work=2))  # no iteration limit: the heats run
    assert grid.n > AutoParams().exact_cells
    assert result.extra["ran"] == ["construct", "lns"]
    assert "LNS" in result.message
    assert result.lower_bound is not None and result.gap is not None and 0 <= result.gap < 1
    assert result.cost.turns <= result.extra["start_cost"]
    # LNS first tried the best start of each sweep axis, then went on from the best of them
    assert result.extra["heats"] >= 2
    again = solve(problem, "auto", rng=0, stop=Stop(max_iterations=3))
    assert again.extra["heats"] == 1  # a reproducible run goes on from the cheapest start at once


def test_one_start_per_sweep_axis_the_cheapest_first(load):
    problem = load("ring-84").problem(CostModel(objective="turns"))
    candidates = construct_paths(problem, np.random.default_rng(0))
    starts = _axis_starts(problem, candidates)
    axis = [sweep_axis(problem, p) for p in starts]
    assert len(starts) >= 2 and len(set(axis)) == len(axis)
    for p, a in zip(starts, axis):  # the first candidate along its axis
        assert p is next(c for c in candidates if sweep_axis(problem, c) == a)
    rows = problem.grid.cell_rc[:, 0] * 100 + problem.grid.cell_rc[:, 1]
    assert sweep_axis(problem, np.argsort(rows)[: 5]) == 0  # five cells of the top row, west to east


def test_a_target_stops_the_search_early(load):
    # the constructed path CP-SAT starts from already has rect-8x20's optimum
    # of 14 turns; without a target CP-SAT takes about 2 s to prove it
    inst = load("rect-8x20")
    optimum = inst.reference["turns"]
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "auto", rng=0, params=AutoParams(head_start=SAFETY),
                   stop=Stop(time_limit=SAFETY, target=optimum), bound=False)
    assert result.turns == optimum
    assert result.status == "feasible" and "reached the target" in result.message


def test_the_default_budget_grows_with_the_area():
    assert default_work(60) == 3 and default_work(100) == 3 and default_work(180) == pytest.approx(5)
    assert default_work(360) == default_work(1200) == 10
    assert default_work(6000) == pytest.approx(50)
    assert default_work(10**6) == 300


def test_bad_parameters_are_input_errors():
    with pytest.raises(InputError):
        AutoParams(race_share=1.0)
    with pytest.raises(InputError):
        AutoParams(exact_share=0)
    with pytest.raises(InputError):
        AutoParams(exact_workers=0)


def test_cp_sat_runs_beside_lns_after_its_head_start(load):
    # holes-60 takes CP-SAT about a second, so it cannot be done before LNS starts
    inst = load("holes-60-s11")
    optimum = inst.reference["turns"]
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "auto", rng=0, params=AutoParams(head_start=0.0), stop=Stop(time_limit=SAFETY))
    assert result.extra["ran"] == ["construct", "exact", "lns"]
    assert "beside" in result.message
    assert result.status == "optimal" and result.turns == optimum  # by CP-SAT, or by LNS meeting its bound
    assert result.runtime < SAFETY / 2  # the proof ends the run, not the time limit


def test_a_reproducible_run_keeps_cp_sat_alone(load):
    inst = load("star-30-s11")
    problem = inst.problem(CostModel(objective="turns"))
    # CP-SAT alone gets min(exact_share x time limit, exact_time): a safety net here
    result = solve(problem, "auto", rng=0, params=AutoParams(head_start=0.0, exact_time=SAFETY),
                   stop=Stop(time_limit=2 * SAFETY, max_iterations=5))
    assert "beside" not in result.message
    assert result.extra["ran"] == ["construct", "exact"]
    assert result.status == "optimal" and result.turns == inst.reference["turns"]


def test_the_lower_bound_is_cp_sats_where_it_is_higher(load):
    from aerocover.bounds import turn_lower_bound

    inst = load("L-48")
    optimum = inst.reference["turns"]
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "exact", rng=0, stop=Stop(time_limit=SAFETY))
    assert result.status == "optimal" and result.turns == optimum
    assert result.lower_bound == optimum > turn_lower_bound(problem.grid, ends=(problem.start, problem.end))


def test_a_plans_default_work_is_capped_by_max_work(monkeypatch):
    """A plan's planner runs share at most the 30 work-seconds its searches had as a time limit: auto's default for a
    larger area is cut to ``max_work``, a given work is not."""
    from aerocover.grid import Grid
    from aerocover.planners import auto
    from aerocover.problem import make_problem

    p = make_problem(Grid.from_strings(["." * 18] * 10), (0, 0), (9, 0))  # 180 cells: a default of 5
    assert default_work(p.n) == pytest.approx(5)
    budgets = []
    construct = auto.construct_paths

    def counted(*args, work, **kwargs):
        budgets.append(work)
        return construct(*args, work=work, **kwargs)

    monkeypatch.setattr(auto, "construct_paths", counted)
    solve(p, "auto", rng=0, stop=Stop(max_work=0.2))
    solve(p, "auto", rng=0, stop=Stop(work=0.3, max_work=0.2))
    assert len(budgets) == 2 and budgets[1] / budgets[0] == pytest.approx(0.3 / 0.2)  # the constructor's share of each
