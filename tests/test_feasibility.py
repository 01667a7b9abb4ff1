"""The cut-cell test: right cut cells, never wrong about a path, and the repair it guides."""

from __future__ import annotations

import numpy as np
import pytest

from aerocover.cost import CostModel
from aerocover.errors import NoPathError
from aerocover.fleet import FleetParams, make_fleet, plan_fleet
from aerocover.fleet.feasible import articulation_cells, cut_obstruction
from aerocover.grid import Grid, components
from aerocover.planners import Stop
from aerocover.problem import Problem, check_path, diagnose, read_instance

from tests.helpers import instance_path


def random_cases(count, seed=7):
    """Small connected grids with random holes and random distinct ends."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        conn = int(rng.choice([4, 8]))
        mask = rng.random((4, 5)) > 0.25
        if mask.sum() < 4:
            continue
        grid = Grid.from_mask(mask, conn)
        if components(grid).max() > 0:
            continue
        s, e = rng.choice(grid.n, size=2, replace=False)
        out.append(Problem(grid=grid, start=int(s), end=int(e), cost=CostModel(objective="turns")))
    return out


@pytest.mark.parametrize("problem", random_cases(12), ids=lambda p: f"{p.grid.connectivity}c{p.n}")
def test_articulation_cells_are_the_cells_that_split_the_area(problem):
    grid = problem.grid
    expected = []
    for v in range(grid.n):
        keep = np.ones(grid.n, dtype=bool)
        keep[v] = False
        if grid.n > 1 and components(grid.subgrid(np.flatnonzero(keep))).max() > 0:
            expected.append(v)
    assert articulation_cells(grid).tolist() == expected


def test_a_cut_reason_is_never_wrong():
    """Where the cut test is diagnose's reason, the exact model (run past diagnose) proves it."""
    from aerocover.planners.exact import plan_exact

    flagged = 0
    for problem in random_cases(300, seed=11):
        found = diagnose(problem)
        if found is None:
            assert cut_obstruction(problem) == (None, 0)
            continue
        reason, stranded = cut_obstruction(problem) if "disconnected" not in found else (None, 0)
        if reason is None or reason != found:
            continue  # an earlier, cheaper reason
        flagged += 1
        assert stranded > 0
        with pytest.raises(NoPathError) as e:
            plan_exact(problem, rng=np.random.default_rng(0), stop=Stop(time_limit=20))
        assert e.value.proven
    assert flagged >= 3  # the cases exercise the test


def test_a_lobe_beyond_a_neck_is_repaired():
    # Two vehicles on the non-convex Dutch field: the grown split leaves vehicle 2
    # a lobe behind a one-cell neck, which the repair hands to vehicle 1.
    grid = read_instance(instance_path("nl-nonconvex-12m")).grid
    fleet = make_fleet(
        grid, [((5, 1), (5, 2)), ((6, 10), (6, 9))], CostModel(objective="time", cell_size=(12.0, 12.0))
    )
    result = plan_fleet(fleet, "wavefront", rng=0, params=FleetParams(refine_rounds=0))
    assert result.stats["repair_moves"] >= 1
    for part in result.vehicles:
        check_path(part.problem, part.result.path)
        assert cut_obstruction(part.problem) == (None, 0)
    assert sum(len(p.cells) for p in result.vehicles) == grid.n
