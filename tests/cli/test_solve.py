"""The command line: exit codes, JSON output, pictures, nothing written on errors."""

from __future__ import annotations

import json
import subprocess
import sys
from types import SimpleNamespace

import pytest

from aerocover.cli import main

from tests.helpers import DATA


def run(*args: str) -> subprocess.CompletedProcess:
    """``python -m aerocover ARGS``: a process of its own."""
    return subprocess.run([sys.executable, "-m", "aerocover", *args], capture_output=True, text=True, timeout=120)


def here(capsys, *args: str) -> SimpleNamespace:
    """``aerocover ARGS`` in this process: the exit code ``main`` returns, what it printed."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return SimpleNamespace(returncode=code, stdout=out, stderr=err)


def test_solve_prints_json_with_the_documented_fields(tmp_path):
    # through the entry point a user runs, in a process of its own
    plot, conv = tmp_path / "path.png", tmp_path / "run.png"
    p = run("solve", str(DATA / "vineyard-area2.json"), "--planner", "harmony", "--seed", "4",
            "--objective", "turns", "--json", "--plot", str(plot), "--convergence-plot", str(conv))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("instance", "planner", "seed", "status", "path", "turns", "turns_by_angle", "weighted",
                "length", "flight_time_s", "runtime_s", "lower_bound"):
        assert key in out
    assert out["instance"] == "vineyard-area2" and out["planner"] == "harmony" and out["seed"] == 4
    assert len(out["path"]) == 15 and out["path"][0] == [2, 1] and out["path"][-1] == [2, 5]
    assert sum(out["turns_by_angle"].values()) == out["turns"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert conv.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_readable_summary(capsys):
    assert main(["solve", str(DATA / "vineyard-area1.json"), "--planner", "exact", "--objective", "turns"]) == 0
    out = capsys.readouterr().out
    assert "turns          6" in out and "optimal" in out


@pytest.mark.parametrize(
    "content, message",
    [("{not json", "not JSON"), ('{"grid": 3}', "list of strings"), ("[]", "JSON object")],
)
def test_malformed_files_exit_2_with_one_line(tmp_path, capsys, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    plot = tmp_path / "never.png"
    p = here(capsys, "solve", str(bad), "--plot", str(plot))
    assert p.returncode == 2
    assert message in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not plot.exists()


def test_bad_options_exit_2(tmp_path, capsys):
    p = here(capsys, "solve", str(DATA / "vineyard-area1.json"), "--planner", "nonsense")
    assert p.returncode == 2 and "unknown planner" in p.stderr
    p = here(capsys, "solve", str(DATA / "vineyard-area1.json"), "--objective", "speed")
    assert p.returncode == 2
    p = here(capsys, "solve", str(tmp_path / "missing.json"))
    assert p.returncode == 2 and "no such file" in p.stderr


def test_an_instance_without_path_exits_3_with_the_reason(tmp_path, capsys):
    spur = tmp_path / "spur.json"
    spur.write_text(json.dumps({"name": "spur", "grid": ["...#.", "....#", "....."], "start": [0, 0], "end": [2, 0]}))
    plot = tmp_path / "never.png"
    p = here(capsys, "solve", str(spur), "--planner", "exact", "--plot", str(plot))
    assert p.returncode == 3
    assert "dead-end" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not plot.exists()


def test_four_connected_parity_conflict_exits_3(tmp_path, capsys):
    f = tmp_path / "parity.json"
    f.write_text(json.dumps({"grid": ["...", "..."], "connectivity": 4, "start": [0, 0], "end": [1, 1]}))
    p = here(capsys, "solve", str(f))
    assert p.returncode == 3 and "parity" in p.stderr
