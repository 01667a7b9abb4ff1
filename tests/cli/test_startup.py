"""The command line starts at once: its parser and ``--help`` load none of the heavy libraries.

OR-Tools, numba, SciPy's optimiser, pandas and matplotlib take seconds to
import; numpy, shapely and pyproj a good part of one. They are imported where
a command uses them, so that ``aerocover --help``, ``aerocover plan --help``
and ``aerocover cameras`` print in a fraction of a second. Counted in
``sys.modules`` of a fresh interpreter, not timed.

A single field's plan needs neither SciPy's optimiser (the lower bound on
turns, which a mission does not report) nor the fleet's split. And the
process ends without Python's last garbage collections over all of it.
"""

from __future__ import annotations

import gc
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import aerocover
from aerocover import cost, options
from aerocover.cli import main
from aerocover.planners import BUILTIN, PLANNERS

from tests.helpers import EXAMPLE

HEAVY = ("ortools", "numba", "scipy.optimize", "pandas", "matplotlib", "numpy", "shapely", "pyproj")

# run in a fresh interpreter: the modules loaded by importing the command line, building its parser and running
# each command given, printed as JSON
PROBE = """
import contextlib, io, json, sys
from aerocover.cli import build_parser, main
build_parser()
for argv in json.loads(sys.argv[1]):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(argv)
        except SystemExit:
            pass
heavy = json.loads(sys.argv[2])
print(json.dumps(sorted(m for m in sys.modules if any(m == h or m.startswith(h + ".") for h in heavy))))
"""


def loaded_by(*commands: list[str], heavy: tuple[str, ...] = HEAVY) -> list[str]:
    src = str(Path(aerocover.__file__).parents[1])  # the aerocover under test, in the child too
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.run([sys.executable, "-c", PROBE, json.dumps(commands), json.dumps(heavy)], capture_output=True,
                          text=True, env=env, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("commands", [
    [],
    [["--help"], ["--version"]],
    [["plan", "--help"], ["solve", "--help"], ["batch", "--help"], ["cameras", "--help"]],
    [["cameras"], ["cameras", "--json"]],
], ids=["parser", "help", "command-help", "cameras"])
def test_the_command_line_starts_without_the_heavy_libraries(commands):
    assert loaded_by(*commands) == []


def test_a_single_field_plan_loads_neither_the_optimiser_nor_the_fleet_split(tmp_path):
    plan = ["plan", str(EXAMPLE), "--takeoff", "3.19680,43.38079", "--landing", "3.19636,43.38180", "--time-limit", "2",
            "--format", "summary", "--out", str(tmp_path / "out"), "-q"]
    assert loaded_by(plan, heavy=("scipy.optimize", "scipy.sparse.csgraph", "aerocover.fleet.split")) == []
    assert (tmp_path / "out" / "summary.json").is_file()


def test_every_builtin_planner_is_registered_by_the_module_named():
    for name, module in BUILTIN.items():
        importlib.import_module(f"aerocover.planners.{module}")
        assert PLANNERS[name].__module__ == f"aerocover.planners.{module}", name
    assert set(BUILTIN) <= set(aerocover.available())


def test_the_command_line_offers_the_flight_models_there_are():
    assert tuple(cost.FLIGHT_MODELS) == options.FLIGHT_MODEL_NAMES


def test_only_the_process_command_line_leaves_its_objects_to_the_system(monkeypatch, capsys):
    # main() of the console script collects garbage less often and freezes the collector as the process ends;
    # a caller's main([...]) leaves the collector alone
    monkeypatch.setattr(sys, "argv", ["aerocover", "cameras"])
    frozen, threshold = gc.get_freeze_count(), gc.get_threshold()
    assert main(["cameras"]) == 0 and gc.get_freeze_count() == frozen and gc.get_threshold() == threshold
    try:
        assert main() == 0
        assert gc.get_freeze_count() > frozen and gc.get_threshold()[0] > threshold[0]
    finally:
        gc.unfreeze()
        gc.set_threshold(*threshold)
    assert "phantom4rtk" in capsys.readouterr().out
