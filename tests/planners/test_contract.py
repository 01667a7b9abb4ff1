"""The contract every registered planner keeps, on the small shared instances.

Each planner is called through its own entry point, not through
:func:`~aerocover.solve`, so that nothing has checked its answer before the
test does: the path must pass the one validator (:func:`check_path`), its
reported costs must be the cost function's (:func:`evaluate`), and it can
have no fewer turns than the instance's known optimum. ``MUST_FIND`` names
the planners that must find a path on each instance; ``PROVERS`` those that
must prove the optimum there. A planner registered later fails
:func:`test_every_planner_is_in_the_table` until it is named in them.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from aerocover import CostModel, Grid, NoPathError, Stop, available, check_path, diagnose, evaluate, make_problem, solve
from aerocover.bounds import turn_lower_bound
from aerocover.planners import get_planner
from aerocover.problem import Problem

#: Iterations bound every run (Harmony Search improvisations, LNS windows),
#: so that a seed gives the same answer on any machine; the time limit is a
#: safety net only (the slowest planner here takes about 3 s).
STOP = Stop(max_iterations=10, time_limit=60)

ALL = frozenset(available())
#: instance -> the planners that must find a path there with ``STOP`` (the
#: back-and-forth needs its take-off and landing at the ends of a sweep)
MUST_FIND = {
    "vineyard-area1": ALL,
    "vineyard-area2": ALL - {"boustrophedon"},
    "vineyard-area3": ALL - {"boustrophedon"},
    "rect-6x6": ALL,
    "star-30-s11": ALL - {"boustrophedon"},
}
#: planners that must prove the optimum (status ``optimal``, the known optimum's turns) on every instance above
PROVERS = frozenset({"exact", "cover"})
#: planners that must prove a refusal (``NoPathError.proven``) where no path exists
PROVE_NO_PATH = frozenset({"auto", "construct", "cover", "exact", "lns", "wavefront"})


def _run(problem: Problem, planner: str, seed: int, stop: Stop = STOP):
    """The planner's own answer, with no check of :func:`solve` in between."""
    _, func = get_planner(planner)
    return func(problem, rng=np.random.default_rng(seed), params=None, stop=stop, callback=None)


def _optimum(inst) -> int:
    ref = inst.reference
    assert ref and ref.get("proven"), f"{inst.name}: the contract needs an instance with a proven optimum"
    return ref["turns"]


def _check_answer(problem: Problem, result) -> None:
    """The path is a coverage path and every reported cost is the cost function's."""
    path = check_path(problem, result.path)
    assert result.path_rc.tolist() == problem.grid.cell_rc[path].tolist()
    assert result.cost == evaluate(problem.grid.cell_rc[path], problem.cost)
    assert result.status in ("optimal", "feasible")


def test_every_planner_is_in_the_table():
    assert set().union(*MUST_FIND.values()) == set(available())
    assert PROVERS | PROVE_NO_PATH <= set(available())


@pytest.mark.parametrize("planner", available())
@pytest.mark.parametrize("name", sorted(MUST_FIND))
def test_paths_are_valid_and_no_better_than_the_optimum(planner, name, load):
    inst = load(name)
    problem = inst.problem(CostModel(objective="turns"))
    optimum = _optimum(inst)
    try:
        result = _run(problem, planner, seed=3)
    except NoPathError as e:
        assert planner not in MUST_FIND[name], f"{planner} gave up on {name}: {e.reason}"
        assert e.reason  # a planner that may give up here says why
        return
    _check_answer(problem, result)
    assert result.turns >= optimum
    if planner in PROVERS:
        assert result.status == "optimal"
    if result.status == "optimal":  # a proof must agree with the known optimum
        assert result.turns == optimum
    if result.bound is not None:  # a planner's own bound holds for every path
        assert result.bound <= optimum + 1e-9


@pytest.mark.parametrize("planner", available())
def test_solve_adds_a_valid_bound_the_seed_and_the_time(planner, load):
    name = "vineyard-area3" if planner in MUST_FIND["vineyard-area3"] else "vineyard-area1"
    inst = load(name)
    problem = inst.problem(CostModel(objective="turns"))
    t0 = time.perf_counter()
    result = solve(problem, planner, rng=3, stop=STOP)
    elapsed = time.perf_counter() - t0
    assert result.lower_bound is not None and result.lower_bound <= _optimum(inst)
    assert result.planner == planner and result.seed == 3
    assert 0 < result.runtime <= elapsed


@pytest.fixture(scope="module")
def weighted_optimum(load):
    """The least J on vineyard-area2, proven by the cycle-cover programme (the exact planner's is compared to it)."""
    problem = load("vineyard-area2").problem(CostModel(objective="weighted", cell_size=(20.0, 20.0)))
    result = _run(problem, "cover", seed=0)
    assert result.status == "optimal"
    return result.cost.weighted


@pytest.mark.parametrize("planner", sorted(MUST_FIND["vineyard-area2"]))
@pytest.mark.parametrize("objective", ["turns", "weighted", "time"])
def test_every_objective_is_accepted(planner, objective, load, weighted_optimum):
    inst = load("vineyard-area2")
    problem = inst.problem(CostModel(objective=objective, cell_size=(20.0, 20.0)))
    result = _run(problem, planner, seed=0)
    _check_answer(problem, result)
    assert result.cost.objective == objective
    assert result.turns >= _optimum(inst)
    if objective == "weighted":
        assert result.cost.weighted >= weighted_optimum - 1e-9
        if planner in PROVERS:
            assert result.status == "optimal" and result.cost.weighted == pytest.approx(weighted_optimum)


@pytest.mark.parametrize("planner", available())
def test_the_same_seed_gives_the_same_path(planner, load):
    name = "vineyard-area3" if planner in MUST_FIND["vineyard-area3"] else "vineyard-area1"
    problem = load(name).problem()
    a = _run(problem, planner, seed=11)
    b = _run(problem, planner, seed=11)
    if a.status == "optimal":  # several CP-SAT workers may find another optimum
        assert b.status == "optimal" and a.cost.value == b.cost.value
    else:
        assert np.array_equal(a.path, b.path)


def _has_coverage_path(problem: Problem) -> bool:
    """Whether any coverage path exists, by trying every one (small areas only)."""
    nb = problem.grid.neighbours
    seen = np.zeros(problem.n, dtype=bool)

    def extend(cell: int, left: int) -> bool:
        if left == 0:
            return cell == problem.end
        seen[cell] = True
        found = any(v >= 0 and not seen[v] and extend(int(v), left - 1) for v in nb[cell])
        seen[cell] = False
        return found

    return extend(problem.start, problem.n - 1)


#: A ring of ten cells with no dead end and no cut cell, so that :func:`diagnose`
#: sees nothing, yet no path joins these two cells.
RING = make_problem(Grid.from_strings(["....", ".##.", "...."]), (0, 1), (1, 3), CostModel(objective="turns"))


def test_the_ring_has_no_path_that_diagnose_sees():
    assert diagnose(RING) is None
    assert not _has_coverage_path(RING)
    assert _has_coverage_path(make_problem(RING.grid, (0, 1), (0, 2)))  # the search does find paths


@pytest.mark.parametrize("planner", available())
def test_a_problem_without_path_is_refused_by_the_planner_itself(planner):
    with pytest.raises(NoPathError) as e:
        _run(RING, planner, seed=0)
    assert e.value.reason
    if planner in PROVE_NO_PATH:
        assert e.value.proven


#: 4 x 6 cells, 4-connected, take-off and landing at the ends of a row-by-row sweep
FOUR = make_problem(Grid.from_strings(["......"] * 4, 4), (0, 0), (3, 0), CostModel(objective="turns"))


@pytest.mark.parametrize("planner", available())
def test_four_connected_grids(planner):
    result = _run(FOUR, planner, seed=0)
    _check_answer(FOUR, result)
    rc = result.path_rc
    assert (np.abs(np.diff(rc, axis=0)).sum(axis=1) == 1).all()  # no diagonal moves
    optimum = 2 * 4 - 2  # the back-and-forth along the rows
    assert result.turns >= turn_lower_bound(FOUR.grid, ends=(FOUR.start, FOUR.end)) == optimum
    if planner in PROVERS:
        assert result.status == "optimal" and result.turns == optimum
