"""Points typed on the command line as people type them: negative, with spaces, the wrong way round.

Every field west of Greenwich or south of the equator has a negative
longitude or latitude, which argparse would take for an option.
"""

import json

import pytest
import shapely

from aerocover.cli import join_point_values, main

from tests.helpers import DATA, EXAMPLE

WEST = DATA / "fr_vineyard_rpg2022_346.geojson"  # western France, longitude -0.29
SOUTH_OF_WEST = "-0.29400,45.51854"  # about 30 m south of the vineyard
EAST_OF_WEST = "-0.29244,45.52030"  # about 30 m east of it
# the points are what is tested: a small grid (41 cells at 120 m), a given angle, the constructor ended by its work
FAST = ["--altitude", "120", "--grid-angle", "0", "--planner", "construct", "--work", "0.5", "--format", "summary", "--json", "-q"]


def _plan(capsys, tmp_path, field, *words):
    out = tmp_path / "m"
    code = main(["plan", str(field), *words, "--out", str(out), *FAST])
    stdout, err = capsys.readouterr()
    return code, (json.loads(stdout) if code == 0 else None), err, out


@pytest.mark.parametrize("words", [
    ["--takeoff", SOUTH_OF_WEST, "--landing", EAST_OF_WEST],
    ["--takeoff", "-0.29400,", "45.51854", "--landing", "-0.29244,", "45.52030"],  # a space after the comma
    ["--takeoff", "-0.29400", ",45.51854", "--landing", "-0.29244 ,", " 45.52030"],
    [f"--takeoff={SOUTH_OF_WEST}", f"--landing={EAST_OF_WEST}"],
])
def test_negative_longitude_as_typed(capsys, tmp_path, words):
    code, s, err, _ = _plan(capsys, tmp_path, WEST, *words)
    assert code == 0, err
    assert s["mission"]["takeoff"] == [-0.294, 45.51854]
    assert s["mission"]["landing"] == [-0.29244, 45.5203]
    assert s["route"]["takeoff_landing"] == "take-off and landing points as given"


def test_negative_points_for_each_vehicle(capsys, tmp_path):
    code, s, err, out = _plan(capsys, tmp_path, WEST, "--uav", f"{SOUTH_OF_WEST}:{EAST_OF_WEST}",
                              "--uav", "-0.29244,", "45.52030")
    assert code == 0, err
    vehicles = s["fleet"]["vehicles"]
    assert [v["takeoff"] for v in vehicles] == [[-0.294, 45.51854], [-0.29244, 45.5203]]
    assert [v["landing"] for v in vehicles] == [[-0.29244, 45.5203], [-0.29244, 45.5203]]
    assert sorted(p.name for p in out.iterdir()) == [".aerocover.json", "summary.json", "uav1", "uav2"]


def test_south_and_west_of_both_lines(capsys, tmp_path):
    # the bundled vineyard mirrored into the southern and western hemispheres (Argentina's latitudes)
    mirrored = shapely.transform(shapely.from_geojson(EXAMPLE.read_text()), lambda xy: -xy)
    field = tmp_path / "mirrored.geojson"
    field.write_text(shapely.to_geojson(mirrored))
    code, s, err, _ = _plan(capsys, tmp_path, field, "--takeoff", "-3.19680,", "-43.38079",
                            "--landing", "-3.19636,-43.38180")
    assert code == 0, err
    assert s["mission"]["takeoff"] == [-3.1968, -43.38079]
    assert s["field"]["utm"] == "WGS 84 / UTM zone 30S"


@pytest.mark.parametrize("words, message", [
    (["--takeoff", "45.51854,-0.29400"], "latitude and longitude given the wrong way round"),
    (["--landing", "45.52030,", "-0.29244"], "latitude and longitude given the wrong way round"),
    (["--takeoff", "-33.87,151.21"], "latitude and longitude swapped"),
    (["--takeoff", "-0.29400"], "must be LON,LAT"),
    (["--takeoff", "-0.29400,45.51854,12"], "must be LON,LAT"),
    (["--takeoff"], "expected one argument"),
])
def test_bad_points_are_refused_with_one_line(capsys, tmp_path, words, message):
    code, _, err, out = _plan(capsys, tmp_path, WEST, *words)
    assert code == 2
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_join_point_values_leaves_other_words_alone():
    words = ["plan", "f.geojson", "--grid-angle", "-30", "--out", "m", "--", "--takeoff", "-1,2"]
    assert join_point_values(words) == words
    assert join_point_values(["--uav", "-1,", "2:", "-1.5,", "2.5", "-q"]) == ["--uav=-1,2:-1.5,2.5", "-q"]
    assert join_point_values(["--takeoff", "--out", "m"]) == ["--takeoff", "--out", "m"]
