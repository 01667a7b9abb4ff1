"""The same field, options and seed give the same mission: on an idle or a busy machine, with one thread or more.

The searches end by the work they have done (CP-SAT's deterministic time,
counts of windows and sweep steps), never by the clock unless a time limit
is asked for; the timing figures of ``summary.json`` are kept under its
``timing`` key, left out of the comparison.
"""

from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys

import pytest

from aerocover.cli import main

from tests.helpers import DATA, EXAMPLE

POINTS = ["--takeoff", "3.19680,43.38079", "--landing", "3.19636,43.38180"]
# the default planner and grid search, on a smaller work budget than the default; the mission files and the summary
# (the map is drawn from the same plan)
OPTIONS = ["--camera", "phantom4rtk", "--altitude", "60", "--work", "1", "--format", "plan,waypoints,kml,geojson,csv,summary",
           "-q"]


def _burn(seconds: float) -> None:
    import time

    end = time.perf_counter() + seconds
    x = 0
    while time.perf_counter() < end:
        x += 1


def _files(folder) -> dict[str, bytes]:
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and f.name != ".aerocover.json":
            data = f.read_bytes()
            if f.name == "summary.json":
                summary = json.loads(data)
                summary.pop("timing")
                data = json.dumps(summary, sort_keys=True).encode()
            out[str(f.relative_to(folder))] = data
    return out


def _plan(out, *extra) -> dict[str, bytes]:
    code = subprocess.run([sys.executable, "-m", "aerocover", "plan", str(EXAMPLE), *POINTS, *OPTIONS, *extra,
                           "--out", str(out)], capture_output=True, text=True)
    assert code.returncode == 0, code.stderr
    return _files(out)


@pytest.fixture(scope="module")
def idle(tmp_path_factory) -> dict[str, bytes]:
    """The example planned here, with nothing else running and every thread a search asks for."""
    out = tmp_path_factory.mktemp("idle")
    assert main(["plan", str(EXAMPLE), *POINTS, *OPTIONS, "--out", str(out)]) == 0
    return _files(out)


def test_the_same_mission_on_an_idle_and_a_busy_machine(idle, tmp_path):
    # planned again in a process of its own (nothing it worked out before), beside a burner on each core
    ctx = multiprocessing.get_context("spawn")
    burners = [ctx.Process(target=_burn, args=(60.0,), daemon=True) for _ in range(2)]
    for b in burners:
        b.start()
    try:
        busy = _plan(tmp_path / "busy")
    finally:
        for b in burners:
            b.terminate()
            b.join()
    assert idle.keys() == busy.keys() and "mission.plan" in idle
    for name in idle:
        assert idle[name] == busy[name], name
    summary = json.loads((tmp_path / "busy" / "summary.json").read_text())
    assert summary["planner"]["time_limit_bound"] is False and summary["planner"]["time_limit_s"] is None
    assert summary["timing"]["runtime_s"] > 0


def test_the_same_mission_with_one_thread_or_more(idle, tmp_path, capsys):
    from aerocover.stopping import set_threads

    set_threads(1)
    try:
        assert main(["plan", str(EXAMPLE), *POINTS, *OPTIONS, "--out", str(tmp_path / "one")]) == 0
    finally:
        set_threads(None)
    capsys.readouterr()
    assert _files(tmp_path / "one") == idle


def test_a_time_limit_that_ends_a_search_is_said(tmp_path, capsys):
    # a work budget no machine finishes in a hundredth of a second
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), *POINTS, "--camera", "phantom4rtk", "--altitude", "30", "--grid-angle", "0",
                 "--work", "200", "--time-limit", "0.01", "--pattern", "planner", "--format", "summary", "--out", str(out),
                 "-q"]) == 0
    capsys.readouterr()
    planner = json.loads((out / "summary.json").read_text())["planner"]
    assert planner["time_limit_s"] == 0.01 and planner["time_limit_bound"] is True


@pytest.mark.parametrize("planner", ["auto", "lns", "construct", "exact", "wavefront", "harmony", "cover"])
def test_solve_gives_the_same_path_twice(planner, capsys):
    # the time objective (a cell size): CP-SAT's interleaved search, deterministic for its worker count
    runs = []
    for _ in range(2):
        instance = DATA / ("vineyard-area2.json" if planner == "harmony" else "holes-60-s11.json")
        assert main(["solve", str(instance), "--planner", planner, "--work", "0.5",
                     "--cell-size", "20", "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        runs.append((result["path"], result["objective_value"], result["status"]))
    assert runs[0] == runs[1]
