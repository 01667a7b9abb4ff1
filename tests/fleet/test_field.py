"""Fleet missions over a real field: one mission folder per vehicle, the fleet map and summary."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

pytest.importorskip("aerocover.mission.pipeline", reason="the field pipeline is not installed")

from aerocover.cli import main  # noqa: E402
from aerocover.errors import InputError  # noqa: E402
from aerocover.fleet.field import (  # noqa: E402
    VehicleSpec,
    parse_uav,
    plan_fleet_field,
    read_fleet_file,
    write_fleet_outputs,
)
from aerocover.grid import components  # noqa: E402

from tests.helpers import EXAMPLE, camera_replay, field_truth, planner  # noqa: E402

# Two yards beside the bundled vineyard (fr_vineyard_rpg2022_846, 0.78 ha).
NORTH = "3.19636,43.38180"
SOUTH = "3.19680,43.38079"


@pytest.fixture(scope="module")
def fleet_plan():
    vehicles = [parse_uav(SOUTH, 1), parse_uav(f"{NORTH}:{NORTH}", 2)]
    return plan_fleet_field(EXAMPLE, vehicles, altitude_m=60, planner=planner(), work=1.0)


def test_every_cell_is_flown_by_exactly_one_vehicle(fleet_plan):
    grid = fleet_plan.grid.grid
    owner = fleet_plan.owner
    assert owner.shape == (grid.n,) and set(owner.tolist()) == {0, 1}
    seen = np.zeros(grid.n, dtype=int)
    for k, p in enumerate(fleet_plan.plans):
        rc = p.grid.grid.cell_rc
        cells = grid.index[rc[:, 0], rc[:, 1]]
        assert (owner[cells] == k).all()
        assert components(p.grid.grid).max() == 0  # one connected area
        photographed = p.route.cells[p.route.photo]
        assert sorted(photographed.tolist()) == list(range(p.grid.n))  # every cell of the area photographed once
        seen[cells] += 1
        v = fleet_plan.fleet.vehicles[k]
        assert owner[v.start] == k and owner[v.end] == k
    assert (seen == 1).all()


def test_fleet_figures_are_the_sums_of_the_vehicles(fleet_plan):
    s = fleet_plan.summary()["fleet"]
    times = [p.mission_time_s() for p in fleet_plan.plans]
    assert s["makespan_s"] == max(times)
    assert s["total_time_s"] == pytest.approx(sum(times))
    assert s["total_cells"] == fleet_plan.grid.n
    assert s["total_photos"] == sum(v["photos"] for v in s["vehicles"])
    # the turns each vehicle's mission flies (its own summary's), not its grid path's: a lawnmower's waypoints turn
    # where the path of cells steps diagonally
    assert s["total_turns"] == sum(p.summary()["path"]["turns"] for p in fleet_plan.plans)
    assert [v["vehicle"] for v in s["vehicles"]] == ["uav1", "uav2"]


def test_same_seed_same_missions():
    # with a planner that is itself deterministic (CP-SAT with several workers may return any of
    # several equally good paths, and time-limited searches stop where the clock says)
    vehicles = [parse_uav(SOUTH, 1), parse_uav(f"{NORTH}:{NORTH}", 2)]
    one, two = (plan_fleet_field(EXAMPLE, vehicles, altitude_m=60, planner="wavefront", seed=4) for _ in range(2))
    assert (one.owner == two.owner).all()
    for a, b in zip(one.plans, two.plans):
        assert a.route.cells.tolist() == b.route.cells.tolist()


def test_outputs_one_folder_per_vehicle(fleet_plan, tmp_path):
    written = write_fleet_outputs(fleet_plan, tmp_path / "out")
    out = tmp_path / "out"
    for name in ("uav1", "uav2"):
        plan = json.loads((out / name / "mission.plan").read_text())
        assert plan["fileType"] == "Plan" and plan["mission"]["items"]
        assert (out / name / "mission.waypoints").read_text().startswith("QGC WPL 110")
        assert json.loads((out / name / "summary.json").read_text())["route"]["photos"] > 0
    assert (out / "map.png").read_bytes()[:4] == b"\x89PNG"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fleet"]["makespan_s"] == pytest.approx(fleet_plan.makespan_s)
    assert all(p.exists() for p in written)


def test_waypoints_read_back_with_pymavlink(fleet_plan, tmp_path):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    write_fleet_outputs(fleet_plan, tmp_path, "waypoints")
    for k, p in enumerate(fleet_plan.plans):
        loader = mavwp.MAVWPLoader()
        count = loader.load(str(tmp_path / f"uav{k + 1}" / "mission.waypoints"))
        rows = [loader.wp(i) for i in range(count)]
        wps = np.array([(w.y, w.x) for w in rows[1:] if w.command == 16])[:-1]  # less the approach above landing
        assert wps == pytest.approx(p.mission.lonlat, abs=1e-7)
        on_cells = p.mission.cells >= 0
        assert wps[on_cells] == pytest.approx(p.grid.lonlat[p.mission.cells[on_cells]], abs=1e-7)
        camera = [w for w in rows if w.command == 206]
        assert len(camera) == int(p.mission.photo.sum()) and all(w.param3 == 1 for w in camera)
        assert (rows[0].x, rows[0].y) == pytest.approx((p.mission.takeoff[1], p.mission.takeoff[0]), abs=1e-7)


def test_waypoint_files_photograph_every_cell_once(fleet_plan, tmp_path):
    # the photos each vehicle's file takes (read by pymavlink, replayed as the camera takes them) against the
    # fleet's grid put through pyproj: each cell once, by the vehicle that owns it, and nowhere else
    mavwp = pytest.importorskip("pymavlink.mavwp")
    truth = field_truth(EXAMPLE)
    centres = truth.to_m(*truth.to_lonlat(fleet_plan.grid.centres_m).T)
    write_fleet_outputs(fleet_plan, tmp_path, "waypoints")
    seen = []
    for k, (takeoff, landing) in enumerate([(SOUTH, SOUTH), (NORTH, NORTH)]):
        loader = mavwp.MAVWPLoader()
        loader.load(str(tmp_path / f"uav{k + 1}" / "mission.waypoints"))
        _, shots = camera_replay(loader)
        d = np.linalg.norm(truth.to_m(shots[:, 0], shots[:, 1])[:, None] - centres[None], axis=2)
        cells = d.argmin(axis=1)
        assert d.min(axis=1).max() <= 0.002
        assert sorted(cells.tolist()) == np.flatnonzero(fleet_plan.owner == k).tolist()
        seen += cells.tolist()
        rows = [loader.wp(i) for i in range(loader.count())]
        for row, point in ((rows[1], takeoff), (rows[-1], landing)):
            lon, lat = map(float, point.split(","))
            assert np.hypot(*(truth.to_m(row.y, row.x) - truth.to_m(lon, lat))[0]) <= 0.002
    assert sorted(seen) == list(range(fleet_plan.grid.n))


def test_endurance_from_a_fleet_file_gives_sorties(tmp_path):
    fleet_file = tmp_path / "fleet.toml"
    fleet_file.write_text(
        f'[[vehicle]]\nname = "slow"\ntakeoff = [{SOUTH}]\nspeed = 2.0\nendurance_min = 3.5\n\n'
        f'[[vehicle]]\nname = "fast"\ntakeoff = [{NORTH}]\nlanding = "{NORTH}"\nspeed = 8.0\n'
    )
    specs = read_fleet_file(fleet_file)
    assert [s.name for s in specs] == ["slow", "fast"] and specs[0].endurance_s == 210.0
    # at 35 m on a given grid angle with the sweep constructor: 72 cells, the slow vehicle's 21 in two sorties
    plan = plan_fleet_field(EXAMPLE, specs, altitude_m=35, grid_angle=0.0, planner="construct", work=0.5, reserve_min=0.0)
    slow, fast = plan.summary()["fleet"]["vehicles"]
    assert slow["sorties"] >= 2 and fast["sorties"] == 1  # the fast one has the default 20 min
    sorties = plan.plans[0].sorties
    assert all(s.time_s <= 210.0 for s in sorties) and sum(s.time_s for s in sorties) > 210.0
    shots = np.concatenate([s.waypoints.shots for s in sorties])
    assert sorted(shots.tolist()) == list(range(plan.plans[0].grid.n))  # each of its cells photographed once
    written = write_fleet_outputs(plan, tmp_path / "out", "waypoints,summary")
    names = sorted(str(p.relative_to(tmp_path / "out")) for p in written)
    assert names == sorted([f"slow/sortie{k + 1}/mission.waypoints" for k in range(len(sorties))]
                           + ["fast/mission.waypoints", "slow/summary.json", "fast/summary.json", "summary.json"])
    assert slow["cells"] < fast["cells"]  # balanced by time: the slow vehicle gets less
    assert any("sorties" in w for w in plan.warnings)
    from aerocover.errors import SortiesWarning

    said = [w for w in plan.warnings if isinstance(w, SortiesWarning)]
    assert said and all(w.startswith("slow flies") for w in said)  # the vehicle's name once, not twice


def test_the_boundary_is_warned_of_once_by_the_fleet_not_by_its_vehicles(tmp_path):
    from aerocover.errors import BoundaryWarning

    data = json.loads(EXAMPLE.read_text())
    ring = data["features"][0]["geometry"]["coordinates"][0]
    ring.insert(1, ring[0])  # a repeated vertex, which reading the boundary removes and says so
    path = tmp_path / "repeated.geojson"
    path.write_text(json.dumps(data))
    plan = plan_fleet_field(path, [parse_uav(SOUTH, 1), parse_uav(NORTH, 2)], altitude_m=60, grid_angle=0.0,
                            planner="construct", work=0.5)
    boundary = [w for w in plan.warnings if isinstance(w, BoundaryWarning)]
    assert boundary == ["reading the boundary: removed 1 repeated vertice"] and plan.warnings[0] is boundary[0]
    assert not any(isinstance(w, BoundaryWarning) for p in plan.plans for w in p.warnings)


def test_cli_plans_a_fleet(tmp_path, capsys):
    out = tmp_path / "mission"
    code = main(["plan", str(EXAMPLE), "--uav", SOUTH, "--uav", f"{NORTH}:{NORTH}", "--altitude", "60",
                 "--planner", planner(), "--work", "1", "--out", str(out), "--format", "plan,kml,summary", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["fleet"]["vehicles"]) == 2
    assert (out / "uav1" / "mission.plan").exists() and (out / "uav2" / "mission.kml").exists()
    assert (out / "summary.json").exists() and not (out / "map.png").exists()


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--uav", "3.19,43.38:3.19"], "LON,LAT"),
        (["--uav", SOUTH, "--takeoff", SOUTH], "drop --takeoff"),
        (["--uav", "43.38,3.19"], "km from the field"),
        (["--fleet", "missing.toml"], "no such fleet file"),
        (["--uav", SOUTH, "--uav", NORTH, "--separation", "-5"], "--separation"),
        (["--uav", SOUTH, "--uav", NORTH, "--separation", "nan"], "--separation"),
    ],
)
def test_cli_bad_fleet_requests_exit_2(tmp_path, capsys, extra, words):
    out = tmp_path / "never"
    code = main(["plan", str(EXAMPLE), "--altitude", "60", "--out", str(out), *extra])
    assert code == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_more_vehicles_than_the_grid_holds():
    vehicles = [VehicleSpec(takeoff=(3.1968, 43.3808), name=f"v{i}") for i in range(40)]
    with pytest.raises(InputError, match="vehicles but the grid has only"):
        plan_fleet_field(EXAMPLE, vehicles, altitude_m=60, planner=planner())


def test_bad_fleet_files(tmp_path):
    for text, words in [
        ("[[vehicle]]\ntakeof = [3.19, 43.38]\n", "unknown key"),
        ("[[vehicle]]\ntakeoff = [3.19]\n", "LON,LAT"),
        ('[[vehicle]]\nname = "a/b"\n', "plain folder name"),
        ("vehicles = 3\n", "[[vehicle]]"),
        ("not toml at all [", "not a TOML or JSON"),
    ]:
        path = tmp_path / "f.toml"
        path.write_text(text)
        with pytest.raises(InputError, match=words.replace("[", r"\[")):
            read_fleet_file(path)


# Three vehicles launched 5 m apart at the south yard of the bundled vineyard.
SPOT = [(3.19680, 43.38079 + i * 5 / 111_200) for i in range(3)]


@pytest.fixture(scope="module")
def one_spot():
    from aerocover.mission import plan_field

    # at 5 m/s, the speed these shares were measured at: at the camera's 7.5 m/s the half minute on the ground and
    # the climbs, which no split shares, weigh more on this 0.8 ha field
    single = plan_field(EXAMPLE, takeoff=SPOT[0], altitude_m=60, planner="wavefront", seed=0, speed=5.0)
    fleets = {k: plan_fleet_field(EXAMPLE, [VehicleSpec(takeoff=p, name=f"uav{i + 1}") for i, p in enumerate(SPOT[:k])],
                                  altitude_m=60, planner="wavefront", seed=0, speed=5.0) for k in (2, 3)}
    return single, fleets


def test_a_fleet_from_one_spot_shares_the_field(one_spot):
    # the nearest cells to one spot walled the first vehicle in behind the others' (2, 13 and 12 cells:
    # 21, 79 and 79 s against one vehicle's 127 s)
    single, fleets = one_spot
    for k, plan in fleets.items():
        assert min(plan.times_s) >= 0.5 * plan.makespan_s, (k, plan.times_s)
        assert plan.makespan_s <= {2: 0.67, 3: 0.58}[k] * single.mission_time_s(), (k, plan.times_s)


def test_the_split_flown_is_the_best_of_those_tried_as_their_missions_fly(one_spot):
    # the splits are compared by the missions flown (the planner's path or the lawnmower over each part), not by
    # the planner's paths: fr_vineyard_rpg2022_346's two vehicles flew its band split refined by the planner's
    # times in 231 s, the bands as cut, flown as lawnmowers, in 213 s
    from aerocover.fleet.split import SplitParams, split_score

    lam = SplitParams().lam
    for k, plan in one_spot[1].items():
        tried = plan.stats["splits_tried"]
        assert {t["ends"] for t in tried} >= {"bands as cut", "bands"}, k
        chosen = [t for t in tried if t["chosen"]]
        assert len(chosen) == 1 and chosen[0]["ends"] == plan.stats["ends"]
        assert chosen[0]["times_s"] == pytest.approx(plan.times_s, abs=1e-6), k
        assert all(split_score(chosen[0]["times_s"], lam) <= split_score(t["times_s"], lam) for t in tried), tried


def test_the_makespan_bound_holds_below_the_makespan(one_spot):
    single, fleets = one_spot
    for k, plan in fleets.items():
        s = plan.summary()["fleet"]
        assert 0 < s["makespan_bound_s"] <= s["makespan_s"]
        assert plan.views.min >= plan.grid.min_views  # the views floor over the whole field
    # one vehicle: its own flight is no faster than the bound either
    from aerocover.fleet.field import makespan_bound

    tk = single.takeoff_m
    assert makespan_bound(single.grid.centres_m, [(tk, tk)], [single.cost.flight], min(single.survey.cell_size)) \
        <= single.mission_time_s()


def _slots_of(mission):
    """The wait, the transit height and the hold a mission's items say (NAV_DELAY, NAV_TAKEOFF's altitude, the hold)."""
    items = mission.items()
    wait = items[0].params[0] if items[0].command == 93 else 0.0
    up = next(it for it in items if it.command == 22).params[6]
    hold = next(it for it in items if it.kind == "approach").params[0]
    return wait, up, hold


def test_a_fleet_from_one_spot_keeps_its_separation_as_its_missions_say(one_spot):
    from aerocover.fleet.schedule import Flight, STEP_S, track

    _, fleets = one_spot
    for k, plan in fleets.items():
        s = plan.summary()["fleet"]["schedule"]
        assert s["separation_m"] == 15.0 and s["least_m"] >= 15.0 and s["unscheduled_least_m"] < 15.0
        assert s["makespan_s"] == pytest.approx(s["unscheduled_makespan_s"] + s["separation_cost_s"])
        # rebuilt from the mission files' items alone, the flights keep 15 m apart
        tracks = []
        for p, v in zip(plan.plans, s["vehicles"]):
            wait, up, hold = _slots_of(p.mission)
            assert (wait, hold) == (v["start_s"], v["landing_hold_s"]) and up == v["transit_alt_m"]
            f = Flight(np.vstack([p.takeoff_m, p.sorties[0].waypoints.xy, p.landing_m]), p.survey.altitude_m, p.flight)
            xyz = track(f, None if up == p.survey.altitude_m else up, hold).xyz
            tracks.append((int(round(wait / STEP_S)), xyz))
        least = np.inf
        for (a0, a), (b0, b) in itertools.combinations(tracks, 2):
            lo, hi = max(a0, b0), min(a0 + len(a), b0 + len(b))
            least = min(least, np.linalg.norm(a[lo - a0:hi - a0] - b[lo - b0:hi - b0], axis=1).min())
        assert least == pytest.approx(s["least_m"], abs=1e-6)
        said = [w for w in plan.warnings if getattr(w, "kind", "") == "schedule"]
        assert len(said) == 1 and "arm " in said[0] and "together" in said[0]


def test_waits_and_holds_in_every_format(one_spot):
    import csv
    import io
    import zipfile

    from aerocover.camera import get_camera
    from aerocover.fleet.schedule import Slot, scheduled
    from aerocover.mission.export.dji import kmz_bytes
    from aerocover.mission.export.litchi import litchi_csv_text

    _, fleets = one_spot
    p = scheduled(fleets[2].plans[0], Slot(wait_s=12.0, transit_alt_m=75.0, hold_s=40.0))
    items = p.mission.items()
    assert (items[0].command, items[0].params[:4]) == (93, (12.0, -1.0, -1.0, -1.0))
    assert items[1].command == 22 and items[1].params[6] == 75.0
    wps = [it for it in items if it.command == 16]
    assert wps[0].params[6] == 75.0 and wps[1].params[6] == 60.0 and wps[1].params[4:6] == wps[0].params[4:6]
    assert wps[-2].params[6] == 75.0 and wps[-1].kind == "approach" and wps[-1].params[0] == 40.0
    assert p.mission.item_count == len(items) + 1  # home
    rows = list(csv.reader(io.StringIO(litchi_csv_text(p))))
    last = rows[-1]
    actions = [(last[8 + 2 * i], last[9 + 2 * i]) for i in range(15)]
    assert actions[:2] == [("0", "32000"), ("0", "8000")] and float(last[2]) == 75.0
    with zipfile.ZipFile(io.BytesIO(kmz_bytes(p.mission, drone=get_camera("mavic3e").drone))) as z:
        text = z.read("wpmz/waylines.wpml").decode()
    assert "<wpml:actionActuatorFunc>hover</wpml:actionActuatorFunc>" in text and "<wpml:hoverTime>40</wpml:hoverTime>" in text


def test_every_vehicle_folder_says_its_part_of_the_schedule(one_spot, tmp_path):
    _, fleets = one_spot
    plan = fleets[3]
    write_fleet_outputs(plan, tmp_path / "out")
    fleet = json.loads((tmp_path / "out" / "summary.json").read_text())
    sched = fleet["fleet"]["schedule"]
    assert sorted(sched["takeoff_order"]) == ["uav1", "uav2", "uav3"]
    assert any(w.startswith("fly together: arm ") for w in fleet["warnings"])
    assert (tmp_path / "out" / "map.png").stat().st_size > 0
    for v in sched["vehicles"]:
        folder = tmp_path / "out" / v["vehicle"]
        own = json.loads((folder / "summary.json").read_text())
        assert own["mission"]["schedule"]["start_s"] == v["start_s"]
        assert own["mission"]["schedule"]["takeoff_order"] == sched["takeoff_order"]
        assert any("arm together" in w for w in own["warnings"])
        items = json.loads((folder / "mission.plan").read_text())["mission"]["items"]
        assert (items[0]["command"] == 93) == (v["start_s"] > 0)
        if v["start_s"] > 0:
            assert items[0]["params"][0] == v["start_s"]
        for name in ("mission.waypoints", "mission.kml", "mission.geojson", "waypoints.csv", "map.png"):
            assert (folder / name).exists(), name


def test_separation_0_flies_them_unscheduled():
    plan = plan_fleet_field(EXAMPLE, [VehicleSpec(takeoff=p, name=f"uav{i + 1}") for i, p in enumerate(SPOT[:2])],
                            altitude_m=60, planner="wavefront", seed=0, separation_m=0)
    assert plan.schedule is None and plan.summary()["fleet"]["schedule"] is None
    assert not any(getattr(w, "kind", "") == "schedule" for w in plan.warnings)
    for p in plan.plans:
        items = p.mission.items()
        assert items[0].command == 22 and "schedule" not in p.summary()["mission"]


def test_the_bound_counts_the_round_trip_to_the_farthest_cell():
    # a strip 400 m long flown from one end: some vehicle flies to its far end and back, however many share it
    from aerocover.flight import AutopilotModel
    from aerocover.fleet.field import makespan_bound

    centres = np.column_stack((np.arange(0.0, 401.0, 20.0), np.zeros(21)))
    spot = np.array([-10.0, 0.0])
    f = AutopilotModel()
    there_and_back = f.time(np.array([[0.0, 0.0], [820.0, 0.0]]))
    for k in (1, 2, 3):
        assert makespan_bound(centres, [(spot, spot)] * k, [f] * k, 20.0) == pytest.approx(there_and_back)


def test_a_fleet_slower_than_one_vehicle_alone_is_said(fleet_plan):
    # four vehicles 5 m apart over the 0.8 ha example: they take off and land one after another, and no split
    # shares the climbs and the time on the ground, so one vehicle alone is done first
    spot = [(3.19680, 43.38079 + i * 5 / 111_200) for i in range(4)]
    plan = plan_fleet_field(EXAMPLE, [VehicleSpec(takeoff=p, name=f"uav{i + 1}") for i, p in enumerate(spot)],
                            altitude_m=60, planner="wavefront", seed=0)
    said = [w for w in plan.warnings if "alone would fly the whole field" in w]
    assert len(said) == 1 and "fewer vehicles would be done sooner" in said[0]
    together = plan.schedule.makespan_s + 31.7
    assert f"take {together / 60:.1f} min from the first arming to the last disarming" in said[0]
    assert said[0] in plan.summary()["warnings"]
    # two vehicles from the field's two ends share it and are done sooner: nothing to say
    assert not [w for w in fleet_plan.warnings if "alone would fly" in w]


def test_the_map_gives_each_vehicle_the_turns_its_summary_gives(one_spot):
    # the legend counted the grid path's turns: a lawnmower over a band, whose U-turns are no turns of its path of
    # cells, was drawn with "0 turns" beside a summary of 8
    from aerocover.fleet.plot import vehicle_label

    for plan in one_spot[1].values():
        s = plan.summary()["fleet"]
        for k, v in enumerate(s["vehicles"]):
            assert f", {v['turns']} turns," in vehicle_label(plan, k, s["schedule"])
    routes = [(p.route.cost.turns, v["turns"]) for plan in one_spot[1].values()
              for p, v in zip(plan.plans, plan.summary()["fleet"]["vehicles"])]
    assert any(a != b for a, b in routes), routes  # the case the legend got wrong is among them


def test_the_fleets_grid_is_never_in_more_pieces_than_the_searchs():
    # cz_silagemaize_lpis2023_44528299's four vehicles from one spot were given a grid with a piece of two cells
    # apart from the rest, which no vehicle took off in: no fleet at all ("the area is not connected")
    import dataclasses

    from aerocover.fleet.bands import fleet_grid
    from aerocover.grid import components
    from aerocover.mission import plan_field

    one = plan_field(EXAMPLE, takeoff=SPOT[0], altitude_m=60, pattern="lawnmower")
    fg0 = one.grid
    assert components(fg0.grid).max() == 0
    # the same grid with its middle column taken out: two pieces
    keep = np.flatnonzero(fg0.grid.cell_rc[:, 1] != fg0.grid.shape[1] // 2)
    torn = dataclasses.replace(fg0, grid=fg0.grid.subgrid(keep), centres_m=fg0.centres_m[keep],
                               lonlat=fg0.lonlat[keep], inside_share=fg0.inside_share[keep])
    assert components(torn.grid).max() == 1
    points = [(np.asarray(one.takeoff_m), np.asarray(one.takeoff_m))] * 2
    fg, choice, _, _ = fleet_grid((fg0, one.angle), lambda a: torn, [0.0, 90.0], points, lambda g: [one.cost] * 2)
    assert fg is fg0 and len(choice.tried) == 1
