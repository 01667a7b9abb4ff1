"""An --out folder that exists: the same field replanned leaves no stale file; another field is refused."""

import json

from aerocover.cli import main

from fieldplan_support import DATA, EXAMPLE

OTHER = DATA / "fr_vineyard_rpg2022_346.geojson"
FAST = ["--planner", "construct", "--time-limit", "1", "-q"]


def _names(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def test_replanning_the_same_field_leaves_no_stale_file(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
    assert "map.png" in _names(out)
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--format", "plan,summary", *FAST]) == 0
    assert _names(out) == [".aerocover.json", "mission.plan", "summary.json"]
    # sorties replace the single mission, and the other way round
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--altitude", "25", "--endurance", "2.5", *FAST]) == 0
    names = _names(out)
    assert "sortie1/mission.plan" in names and "mission.plan" not in names
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
    assert not any(n.startswith("sortie") for n in _names(out)) and "mission.plan" in _names(out)
    capsys.readouterr()


def test_another_field_is_refused_before_planning_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
    before = {n: (out / n).read_bytes() for n in _names(out)}
    capsys.readouterr()
    assert main(["plan", str(OTHER), "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err
    assert "holds the mission of fr_vineyard_rpg2022_846" in err and "--overwrite" in err and err.count("\n") == 1
    assert {n: (out / n).read_bytes() for n in _names(out)} == before
    assert main(["plan", str(OTHER), "--out", str(out), "--overwrite", *FAST]) == 0
    assert json.loads((out / "summary.json").read_text())["field"]["name"] == "fr_vineyard_rpg2022_346"


def test_a_folder_of_unrecorded_mission_files_is_refused(tmp_path, capsys):
    out = tmp_path / "m"
    out.mkdir()
    (out / "mission.plan").write_text("{}")
    (out / "notes.txt").write_text("the farmer's notes")
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 2
    assert "did not record (mission.plan)" in capsys.readouterr().err
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--overwrite", *FAST]) == 0
    assert (out / "notes.txt").read_text() == "the farmer's notes"  # never touched
