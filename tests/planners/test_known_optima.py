"""Known optima: proven ones from the instance files, and closed forms."""

from __future__ import annotations

import pytest

from aerocover import CostModel, Grid, Stop, make_problem, read_instance, solve
from aerocover.bounds import turn_lower_bound

from tests.helpers import DATA

#: The instance files that carry a reference (turns known, perhaps proven optimal).
REFERENCED = [p.stem for p in sorted(DATA.glob("*.json")) if "turns" in (read_instance(p).reference or {})]

#: A safety net only: CP-SAT proves each of these areas in well under a second.
SAFETY = Stop(time_limit=60)


@pytest.mark.parametrize("name", ["vineyard-area1", "vineyard-area2", "vineyard-area3"])
def test_exact_proves_the_vineyard_optima(name, load):
    inst = load(name)
    assert inst.reference["proven"]
    optimum = inst.reference["turns"]
    result = solve(inst.problem(CostModel(objective="turns")), "exact", rng=0, stop=SAFETY)
    assert result.status == "optimal"
    assert result.cost.turns == optimum
    assert result.bound == optimum


@pytest.mark.parametrize("rows, cols", [(2, 5), (3, 3), (4, 7), (6, 6), (8, 20)])
def test_boustrophedon_makes_two_min_minus_two_turns_on_rectangles(rows, cols):
    short = min(rows, cols)
    # take-off and landing at the two corners a sweep along the short side joins
    if rows <= cols:
        end = (rows - 1, 0) if rows % 2 == 0 else (rows - 1, cols - 1)
    else:
        end = (0, cols - 1) if cols % 2 == 0 else (rows - 1, cols - 1)
    problem = make_problem(Grid.from_strings(["." * cols] * rows), (0, 0), end, CostModel(objective="turns"))
    result = solve(problem, "boustrophedon")
    assert result.cost.turns == 2 * short - 2


def test_exact_agrees_with_boustrophedon_on_a_small_rectangle():
    problem = make_problem(Grid.from_strings(["....."] * 4), (0, 0), (3, 0), CostModel(objective="turns"))
    exact = solve(problem, "exact", stop=SAFETY)
    assert exact.status == "optimal"
    assert exact.cost.turns == solve(problem, "boustrophedon").cost.turns == 2 * 4 - 2


@pytest.mark.parametrize("name", REFERENCED)
def test_lower_bounds_never_exceed_known_optima(name, load):
    inst = load(name)
    ref = inst.reference
    # the file's own bound lies below its turns, and meets them where it says the turns are optimal
    assert ref["lower_bound"] <= ref["turns"]
    assert ref["proven"] == (ref["lower_bound"] == ref["turns"])
    problem = inst.problem()
    assert turn_lower_bound(inst.grid) <= ref["turns"]
    assert turn_lower_bound(inst.grid, ends=(problem.start, problem.end)) <= ref["turns"]


def test_exact_weighted_optimum_carries_its_proven_bound(load):
    inst = load("vineyard-area3")
    result = solve(inst.problem(CostModel(objective="weighted")), "exact", stop=SAFETY)
    assert result.status == "optimal"
    assert result.bound == pytest.approx(result.cost.weighted)
    assert result.cost.turns >= inst.reference["turns"]
    # the weighted optimum is no worse in J than the turn-count optimum
    turns_opt = solve(inst.problem(CostModel(objective="turns")), "exact", stop=SAFETY)
    assert turns_opt.status == "optimal" and turns_opt.cost.turns == inst.reference["turns"]
    assert result.cost.weighted <= turns_opt.cost.weighted


def test_exact_stops_at_a_target(load):
    # the sweep path CP-SAT starts from already has rect-8x20's optimum of 14
    # turns; proving it takes CP-SAT about 2 s, so a run that stops at once
    # with those turns, unproven, stopped at the target
    inst = load("rect-8x20")
    optimum = inst.reference["turns"]
    problem = inst.problem(CostModel(objective="turns"))
    result = solve(problem, "exact", rng=0, stop=Stop(time_limit=60, target=optimum), bound=False)
    assert result.cost.turns == optimum
    assert result.status == "feasible" and result.extra["cp_sat_status"] == "FEASIBLE"
