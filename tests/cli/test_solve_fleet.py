"""``aerocover solve`` on fleet instances: one path per vehicle, exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aerocover.cli import main
from aerocover.grid import Grid
from aerocover.problem import check_path, make_problem

from tests.helpers import instance_path

VINEYARD = json.loads(instance_path("vineyard-field").read_text())


def write(tmp_path, data, name="fleet.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return str(path)


def test_fleet_instance_gives_one_path_per_vehicle(tmp_path, capsys):
    path = write(tmp_path, VINEYARD)
    assert main(["solve", path, "--planner", "construct", "--seed", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["instance"] == "vineyard-field" and out["objective"] == "time"
    vehicles = out["vehicles"]
    assert len(vehicles) == 3
    grid = Grid.from_strings(VINEYARD["grid"])
    seen = []
    for v, uav in zip(vehicles, VINEYARD["uavs"]):
        path_rc = v["path"]
        assert path_rc[0] == uav["start"] and path_rc[-1] == uav["end"]
        mask = np.zeros(grid.shape, dtype=bool)
        for r, c in path_rc:
            mask[r, c] = True
        problem = make_problem(Grid.from_mask(mask, 8), uav["start"], uav["end"])
        check_path(problem, problem.grid.index[tuple(np.array(path_rc).T)])
        assert v["cells"] == len(path_rc)
        seen.extend(map(tuple, path_rc))
    assert sorted(seen) == sorted(map(tuple, grid.cell_rc.tolist()))
    assert out["makespan_s"] == max(v["time_s"] for v in vehicles)
    assert out["total_turns"] == sum(v["turns"] for v in vehicles)
    assert out["total_cells"] == 54


def test_fleet_summary_and_plot(tmp_path, capsys):
    png = tmp_path / "fleet.png"
    assert main(["solve", write(tmp_path, VINEYARD), "--planner", "construct", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "makespan" in text and "uav3" in text and "split:" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_uav_option_still_plans_one_vehicle_on_the_whole_grid(tmp_path, capsys):
    small = {"grid": ["....", "...."], "uavs": [{"start": [0, 0], "end": [1, 0]}, {"start": [0, 3], "end": [1, 3]}]}
    assert main(["solve", write(tmp_path, small), "--planner", "exact", "--uav", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cells"] == 8 and out["path"][0] == [0, 3]


@pytest.mark.parametrize(
    "uavs, words",
    [
        ([{"start": [0, 0], "end": [1, 0]}, {"start": [0, 0], "end": [1, 3]}], "share cell"),
        ([{"start": a, "end": b} for a, b in [([0, 0], [0, 1]), ([0, 2], [0, 3]), ([1, 0], [1, 2]),
                                             ([1, 3], [2, 0]), ([2, 1], [2, 2]), ([2, 3], [0, 0])]],
         "6 vehicles but the area has only 11 cells"),
        ([{"start": [1, 1], "end": [0, 0]}], "not a cell of the area"),
    ],
)
def test_impossible_fleet_requests_exit_2(tmp_path, capsys, uavs, words):
    data = {"grid": ["....", ".#..", "...."], "uavs": uavs}
    out_png = tmp_path / "never.png"
    assert main(["solve", write(tmp_path, data), "--planner", "exact", "--plot", str(out_png)]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert not out_png.exists()
