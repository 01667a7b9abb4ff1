import json

import numpy as np
import pytest

from aerocover import (
    Grid,
    InputError,
    InvalidPathError,
    check_path,
    diagnose,
    make_problem,
    read_instance,
    write_instance,
)
from aerocover.problem import parse_instance


def square(rows=3, cols=3, conn=8, start=(0, 0), end=(2, 0)):
    return make_problem(Grid.from_strings(["." * cols] * rows, conn), start, end)


def test_instance_files_round_trip(tmp_path, load):
    inst = load("vineyard-area3")
    out = tmp_path / "copy.json"
    write_instance(inst, out)
    again = read_instance(out)
    assert again.grid.to_strings() == inst.grid.to_strings()
    assert (again.start, again.end, again.reference) == (inst.start, inst.end, inst.reference)
    assert again.extra == inst.extra


def test_fleet_instances_read_their_vehicles(load):
    inst = load("vineyard-field")
    assert inst.start is None and len(inst.uavs) == 3
    p = inst.problem(uav=2)
    assert p.grid.cell_rc[p.start].tolist() == [6, 4]
    with pytest.raises(InputError, match="fleet instance"):
        inst.problem()


@pytest.mark.parametrize(
    "data, message",
    [
        ([], "JSON object"),
        ({"grid": ".."}, "list of strings"),
        ({"grid": [".."], "start": [0, 0]}, "end must be"),
        ({"grid": [".."], "start": [0, 0], "end": [0, 5]}, "not a cell"),
        ({"grid": ["#."], "start": [0, 0], "end": [0, 1]}, "not a cell"),
        ({"grid": [".."], "start": [0, 0], "end": [0, 1], "connectivity": 6}, "connectivity"),
        ({"grid": ["##"], "start": [0, 0], "end": [0, 1]}, "no '.' cells"),
        ({"grid": [".."]}, "neither start/end nor uavs"),
        ({"grid": [".."], "start": [0, True], "end": [0, 1]}, "integers"),
    ],
)
def test_malformed_instances_say_why(data, message):
    with pytest.raises(InputError, match=message):
        parse_instance(data)


def test_unreadable_files_say_why(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_instance(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="not JSON"):
        read_instance(bad)


def test_validator_accepts_a_coverage_path():
    p = square()
    path = [p.grid.cell(r, c) for r, c in [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0), (2, 1), (2, 2), (2, 0)]]
    with pytest.raises(InvalidPathError, match="not neighbours"):
        check_path(p, path)
    path = [p.grid.cell(r, c) for r, c in [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (1, 1), (1, 0), (2, 0)]]
    assert check_path(p, path).tolist() == path


@pytest.mark.parametrize(
    "cells, message",
    [
        ([(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (1, 1), (2, 0)], "has 8 cells"),
        ([(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (1, 1), (1, 1), (2, 0)], "twice"),
        ([(1, 0), (0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (1, 1), (2, 0)], "start"),
        ([(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0), (1, 1)], "end"),
    ],
)
def test_validator_rejects_each_broken_rule(cells, message):
    p = square()
    with pytest.raises(InvalidPathError, match=message):
        check_path(p, [p.grid.cell(r, c) for r, c in cells])


def test_diagnose_finds_dead_ends_and_disconnection():
    spur = make_problem(Grid.from_strings(["...#.", "....#", "....."]), (0, 0), (2, 0))
    assert "dead-end" in diagnose(spur)
    apart = make_problem(Grid.from_strings(["..#..", "..#.."]), (0, 0), (1, 0))
    assert "disconnected" in diagnose(apart)
    same = make_problem(Grid.from_strings(["..."]), (0, 0), (0, 0))
    assert "same cell" in diagnose(same)
    assert diagnose(square()) is None


def test_diagnose_checks_four_connected_parity():
    # 3x3, 4-connected: 5 "black" (even) cells, 4 white; ends must both be black
    assert diagnose(square(conn=4, start=(0, 0), end=(2, 2))) is None
    assert "parity" in diagnose(square(conn=4, start=(0, 0), end=(0, 1)))
    # 2x3: equal colours, ends must differ
    assert "parity" in diagnose(square(2, 3, 4, (0, 0), (1, 1)))
    assert diagnose(square(2, 3, 4, (0, 0), (1, 0))) is None


def test_diagnose_finds_lobes_behind_a_cut_cell():
    # three cells hang on the neck [1, 3]; both ends lie on the other side
    lobe = make_problem(Grid.from_strings(["##...##", "###.###", ".......", "......."]), (3, 0), (3, 6))
    assert "only link to 3 cell(s)" in diagnose(lobe)
    # the same neck between take-off and landing is crossed once, as a path must
    through = make_problem(Grid.from_strings(["##...##", "###.###", ".......", "......."]), (0, 2), (3, 6))
    assert diagnose(through) is None
    # a take-off cell that joins two pieces
    hub = make_problem(Grid.from_strings(["..#..", "..#..", "....."]), (2, 2), (0, 0))
    assert "take-off cell [2, 2] joins 2 pieces" in diagnose(hub)
