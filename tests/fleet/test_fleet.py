"""The fleet split and the fleet planner: partition, connectivity, valid paths, totals, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerocover.cost import CostModel, FlightModel, flight_time, path_xy
from aerocover.errors import InputError, NoPathError
from aerocover.fleet import (
    balanced_split,
    check_split,
    fleet_from_instance,
    make_fleet,
    plan_fleet,
    sorties_needed,
    sweep_time,
    voronoi_split,
)
from aerocover.fleet.report import fleet_summary, split_strings
from aerocover.grid import Grid, components
from aerocover.problem import check_path, diagnose, read_instance

from tests.helpers import instance_path



def vineyard():
    """The vineyard case study of Valente et al. (2013) as one field, three vehicles."""
    return fleet_from_instance(read_instance(instance_path("vineyard-field")))


def paper_owner(fleet):
    """The paper's 14 / 15 / 25 split: vehicle k owns the cells of vineyard-area{k+1}."""
    owner = np.full(fleet.grid.n, -1)
    for k in range(3):
        rc = read_instance(instance_path(f"vineyard-area{k + 1}")).grid.cell_rc
        owner[fleet.grid.index[rc[:, 0], rc[:, 1]]] = k
    assert (owner >= 0).all()
    return owner


def assert_valid_split(fleet, owner):
    """Every cell once, each area connected and holding its vehicle's two cells."""
    owner = np.asarray(owner)
    assert owner.shape == (fleet.grid.n,)
    assert set(np.unique(owner).tolist()) == set(range(fleet.k))
    for k, v in enumerate(fleet.vehicles):
        assert owner[v.start] == k and owner[v.end] == k
        sub = fleet.grid.subgrid(np.flatnonzero(owner == k))
        assert components(sub).max() == 0, f"area {k + 1} is not connected"


@pytest.fixture(scope="module")
def planned():
    return plan_fleet(vineyard(), "exact", rng=3)


# ----------------------------------------------------------------------------
# the split


def test_balanced_split_is_a_connected_partition():
    fleet = vineyard()
    owner, stats = balanced_split(fleet)
    assert_valid_split(fleet, owner)
    assert check_split(fleet, owner) is None
    assert stats["balance_iterations"] >= 1


def test_symmetric_rectangle_is_cut_in_halves():
    fleet = make_fleet(Grid.from_strings(["......"] * 4), [((0, 0), (3, 0)), ((0, 5), (3, 5))])
    owner, _ = balanced_split(fleet)
    assert_valid_split(fleet, owner)
    assert split_strings(fleet, owner) == ["111222"] * 4


def test_balance_is_by_time_not_by_cells():
    grid = Grid.from_strings(["........"] * 6)
    slow = CostModel(objective="time", flight=FlightModel(speed=2.0))
    fast = CostModel(objective="time", flight=FlightModel(speed=8.0))
    fleet = make_fleet(grid, [((0, 0), (5, 0)), ((0, 7), (5, 7))], costs=[slow, fast])
    owner, _ = balanced_split(fleet)
    assert_valid_split(fleet, owner)
    cells = np.bincount(owner)
    assert cells[1] > cells[0] + 6, cells  # the faster vehicle takes the larger share


def test_sweep_time_is_the_flight_time_of_a_back_and_forth():
    grid = Grid.from_strings(["...", "..."])
    cost = CostModel(objective="time")
    serpentine = np.array([[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]])
    assert sweep_time(grid, np.arange(grid.n), cost) == pytest.approx(flight_time(path_xy(serpentine, cost)))


def test_voronoi_split_gives_cells_to_the_nearest_takeoff():
    fleet = make_fleet(Grid.from_strings(["........"]), [((0, 0), (0, 1)), ((0, 7), (0, 6))])
    assert split_strings(fleet, voronoi_split(fleet)) == ["11112222"]


def test_check_split_names_what_is_wrong():
    fleet = vineyard()
    owner, _ = balanced_split(fleet)
    bad = owner.copy()
    bad[fleet.vehicles[0].end] = 1
    assert "landing" in check_split(fleet, bad)
    assert "cells" in check_split(fleet, owner[:-1])


# ----------------------------------------------------------------------------
# impossible requests


@pytest.mark.parametrize(
    "grid, uavs, words",
    [
        (["...."], [((0, 0), (0, 1)), ((0, 0), (0, 3))], "share cell"),
        (["...."], [((0, 0), (0, 1)), ((0, 2), (0, 3)), ((0, 1), (0, 2))], "only 4 cells"),
        (["....", ".#..", "...."], [((1, 1), (0, 0))], "not a cell of the area"),
        (["...."], [((0, 0), (0, 9))], "outside the grid"),
        (["...."], [((0, 0), (0, 0))], "same cell"),
        (["..#..", "..#.."], [((0, 0), (0, 3))], "different parts"),
        (["..#..", "..#.."], [((0, 0), (1, 1))], "no vehicle takes off in"),
    ],
)
def test_impossible_requests_are_input_errors(grid, uavs, words):
    with pytest.raises(InputError, match=words):
        make_fleet(Grid.from_strings(grid), uavs)


def test_crossing_vehicles_on_a_strip_cannot_be_split():
    fleet_grid = Grid.from_strings(["......"])
    with pytest.raises(InputError, match="cannot be joined"):
        balanced_split(make_fleet(fleet_grid, [((0, 0), (0, 3)), ((0, 1), (0, 5))]))


def test_a_dead_end_that_is_nobodys_end_has_no_path():
    grid = Grid.from_strings(["....#", ".....", "....#"], connectivity=4)
    with pytest.raises(NoPathError, match="dead-end"):
        plan_fleet(make_fleet(grid, [((0, 0), (2, 0)), ((0, 3), (2, 3))]), "exact")


# ----------------------------------------------------------------------------
# planning every part


def test_every_path_is_valid_and_covers_its_area(planned):
    fleet = planned.fleet
    assert_valid_split(fleet, planned.owner)
    seen = np.zeros(fleet.grid.n, dtype=int)
    for part in planned.vehicles:
        check_path(part.problem, part.result.path)
        assert diagnose(part.problem) is None
        assert sorted(part.path_cells.tolist()) == part.cells.tolist()
        assert part.path_cells[0] == part.vehicle.start and part.path_cells[-1] == part.vehicle.end
        assert (fleet.grid.cell_rc[part.path_cells] == part.result.path_rc).all()
        seen[part.path_cells] += 1
    assert (seen == 1).all()


def test_fleet_totals_are_the_sums_of_the_parts(planned):
    parts = planned.vehicles
    assert planned.makespan_s == max(p.time_s for p in parts)
    assert planned.total_time_s == pytest.approx(sum(p.result.cost.flight_time_s for p in parts))
    assert planned.total_length_m == pytest.approx(sum(p.result.cost.length_m for p in parts))
    assert planned.total_turns == sum(p.result.cost.turns for p in parts)
    assert planned.total_cells == planned.fleet.grid.n
    for p in parts:  # every figure is the one cost function's
        b = p.problem.evaluate(p.result.path)
        assert b.flight_time_s == p.result.cost.flight_time_s and b.turns == p.result.cost.turns
    s = fleet_summary(planned)
    assert s["makespan_s"] == planned.makespan_s
    assert sum(v["cells"] for v in s["vehicles"]) == s["total_cells"]
    assert sum(v["time_s"] for v in s["vehicles"]) == pytest.approx(s["total_time_s"])


def test_balanced_split_beats_the_paper_split(planned):
    fleet = planned.fleet
    paper = plan_fleet(fleet, "exact", rng=3, split=paper_owner(fleet))
    assert [len(p.cells) for p in paper.vehicles] == [14, 15, 25]
    assert planned.makespan_s < paper.makespan_s
    cells = [len(p.cells) for p in planned.vehicles]
    assert max(cells) - min(cells) <= 6


def test_same_seed_same_fleet():
    # with a deterministic planner: CP-SAT with several workers may return any of several
    # equally good paths, which is the planner's freedom, not the split's
    one, two = (plan_fleet(vineyard(), "wavefront", rng=5) for _ in range(2))
    assert (one.owner == two.owner).all()
    for a, b in zip(one.vehicles, two.vehicles):
        assert a.result.path.tolist() == b.result.path.tolist()
        assert a.result.seed == b.result.seed


def test_a_given_split_with_a_dead_end_is_repaired():
    grid = Grid.from_strings(["......"] * 4, connectivity=4)
    fleet = make_fleet(grid, [((0, 0), (3, 0)), ((0, 5), (3, 5))])
    owner = np.array([0 if c < 3 else 1 for _, c in grid.cell_rc])
    owner[grid.index[0, 3]] = 0  # a spur with one neighbour in area 1
    assert check_split(fleet, owner) is None
    assert "dead-end" in diagnose(fleet.subproblem(0, np.flatnonzero(owner == 0)))
    with pytest.raises(NoPathError):
        plan_fleet(fleet, "exact", split=owner)
    result = plan_fleet(fleet, "exact", split=owner, improve=True)
    assert_valid_split(fleet, result.owner)
    assert result.stats["repair_moves"] >= 1
    for part in result.vehicles:
        check_path(part.problem, part.result.path)


def test_endurance_gives_sorties():
    grid = Grid.from_strings(["......"] * 4)
    fleet = make_fleet(grid, [((0, 0), (3, 0)), ((0, 5), (3, 5))], endurance_s=[10.0, None])
    result = plan_fleet(fleet, "exact", rng=0)
    first, second = result.vehicles
    assert first.sorties == math.ceil(first.time_s / 10.0) and first.sorties > 1
    assert second.sorties == 1
    assert result.over_endurance == [first]
    assert sorties_needed(30.0, 30.0) == 1 and sorties_needed(30.1, 30.0) == 2


def test_transit_time_counts_in_the_balance_and_the_makespan():
    grid = Grid.from_strings(["........"] * 4)
    fleet = make_fleet(grid, [((0, 0), (3, 0)), ((0, 7), (3, 7))], overhead_s=[40.0, 0.0])
    result = plan_fleet(fleet, "exact", rng=0)
    first, second = result.vehicles
    assert len(first.cells) < len(second.cells)
    assert first.time_s == pytest.approx(first.result.cost.flight_time_s + 40.0)
    assert result.makespan_s == max(first.time_s, second.time_s)
