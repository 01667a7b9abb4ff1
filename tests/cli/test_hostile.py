"""What a hostile user tried: one run per folder, nothing trusted that is not whole, no traceback, limits kept.

Each test is one of the findings it answers: two runs into one folder, a
resume over broken files, a killed planning process, small and thin fields,
turns on every route, inputs that gave tracebacks, inputs that ran for
minutes, and the smaller ones (zipped shapefiles in folders, ``--out ""``,
speeds past the autopilot's, NULL ids, ``-v``, ...).
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
import zipfile

import numpy as np
import pytest
import shapely
import shapely.geometry
from shapely.geometry import Point, box

from aerocover.cli import main
from aerocover.field import read_field
from aerocover.field.projection import utm_for
from aerocover.io import FolderLock

from tests.helpers import DATA, EXAMPLE

FAST = ["--planner", "construct", "--work", "0.5", "--grid-angle", "0", "-q"]


def _geojson(path, geom, props=None):
    path.write_text(json.dumps({"type": "Feature", "properties": props or {}, "geometry": shapely.geometry.mapping(geom)}))
    return path


def _metres(geom, lon0=4.6, lat0=44.1):
    proj = utm_for(lon0, lat0)
    x0, y0 = proj.forward([lon0], [lat0])
    return proj.to_lonlat(shapely.affinity.translate(geom, float(x0[0]), float(y0[0])))


# ---------------------------------------------------------------- one run per folder


def test_a_second_run_into_a_folder_being_written_is_refused_at_once(tmp_path, capsys):
    out = tmp_path / "m"
    with FolderLock(out):
        t0 = time.monotonic()
        assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 2
        assert time.monotonic() - t0 < 10
        err = capsys.readouterr().err
        assert "another aerocover run is writing to" in err and err.count("\n") == 1
        assert main(["batch", str(EXAMPLE), "--out", str(out), "--grid-angle", "0", "-q"]) == 2
        assert "another aerocover run is writing to" in capsys.readouterr().err
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
    assert not (out / ".aerocover.lock").exists()


def test_the_lock_goes_with_a_killed_process(tmp_path, capsys):
    out = tmp_path / "m"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from aerocover.io import FolderLock\n"
        f"lock = FolderLock({str(out)!r}).__enter__(); print('held', flush=True); time.sleep(120)")],
        stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 2
    capsys.readouterr()
    holder.send_signal(signal.SIGKILL)
    holder.wait(30)
    assert (out / ".aerocover.lock").exists()  # left behind by the killed run, and no longer held
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0


def _staging(out) -> tuple[subprocess.Popen, str]:
    """A process that stages a half-written mission for ``out`` and waits, and its staging folder."""
    child = subprocess.Popen([sys.executable, "-c", (
        "import time; from aerocover.io import AtomicDir\n"
        f"stage = AtomicDir({str(out)!r}).__enter__(); (stage / 'mission.plan').write_text('half');"
        " print(stage, flush=True); time.sleep(120)")], stdout=subprocess.PIPE, text=True)
    stage = child.stdout.readline().strip()
    assert stage.endswith(".part") and os.path.isdir(stage)
    return child, stage


def test_a_killed_runs_staging_folder_is_removed_by_the_next_run(tmp_path, capsys):
    out = tmp_path / "m"
    child, stage = _staging(out)
    child.send_signal(signal.SIGKILL)
    child.wait(30)
    users = tmp_path / ".m.mine.part"  # a folder of the same pattern without aerocover's mark
    users.mkdir()
    assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
    capsys.readouterr()
    assert not os.path.exists(stage) and users.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".m.mine.part", "m"]


def test_a_killed_runs_staging_folder_is_removed_even_before_its_parent_reaps_it(tmp_path, capsys):
    # a batch's worker killed while it stages a parcel, its task already given to another worker: the nanny may not
    # yet have reaped it, and a zombie still answers os.kill(pid, 0)
    out = tmp_path / "m"
    child, stage = _staging(out)
    child.send_signal(signal.SIGKILL)
    deadline = time.monotonic() + 30
    while b") Z " not in open(f"/proc/{child.pid}/stat", "rb").read() and time.monotonic() < deadline:
        time.sleep(0.01)
    try:
        assert main(["plan", str(EXAMPLE), "--out", str(out), *FAST]) == 0
        capsys.readouterr()
        assert not os.path.exists(stage)
    finally:
        child.wait(30)


def test_a_refused_run_leaves_no_folder_of_its_making(tmp_path, capsys):
    out = tmp_path / "new"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--speed", "50", *FAST]) == 2
    assert not out.exists()
    capsys.readouterr()


# ---------------------------------------------------------------- small fields, turns


@pytest.mark.parametrize("geom, words", [
    (box(0, 0, 20, 20), []),  # a 20 m square
    (box(0, 0, 500, 1), []),  # a strip a metre wide
    (box(0, 0, 60, 50), ["--altitude", "120"]),  # one photo would see it: five are taken
])
def test_small_and_thin_fields_are_planned_with_five_views(tmp_path, capsys, geom, words):
    path = _geojson(tmp_path / "f.geojson", _metres(geom))
    out = tmp_path / "m"
    assert main(["plan", str(path), "--out", str(out), "--format", "summary,waypoints", *FAST, *words]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["views"]["min"] >= 5 and s["coverage"]["photo_coverage_share"] == pytest.approx(1.0)
    capsys.readouterr()


def test_overlaps_too_low_for_five_views_are_planned_and_said(tmp_path, capsys):
    # 1.5 % side overlap: the lines lie almost a footprint apart, no point is seen from two of them
    path = _geojson(tmp_path / "f.geojson", _metres(box(0, 0, 120, 80)))
    assert main(["plan", str(path), "--out", str(tmp_path / "m"), "--format", "summary", "--json", "--side-overlap",
                 "1.5", *FAST[:-1]]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["coverage"]["photo_coverage_share"] == pytest.approx(1.0) and s["views"]["min"] < 5
    assert any("the overlaps let at most 4 photos see a point; raise --front-overlap or --side-overlap" in w
               for w in s["warnings"])


def test_a_line_drawn_as_a_parcel_is_refused_for_its_zero_area(tmp_path, capsys):
    path = _geojson(tmp_path / "f.geojson", _metres(box(0, 0, 100, 1e-6)))
    assert main(["plan", str(path), "--out", str(tmp_path / "m"), *FAST]) == 2
    assert "encloses no area" in capsys.readouterr().err


def test_lawnmower_turns_are_counted_as_the_map_and_the_file_have_them(tmp_path, capsys):
    from pymavlink import mavwp

    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--pattern", "lawnmower", "--grid-angle", "0", "-q"]) == 0
    s = json.loads((out / "summary.json").read_text())
    loader = mavwp.MAVWPLoader()
    loader.load(str(out / "mission.waypoints"))
    wps = [loader.wp(k) for k in range(2, loader.count() - 2) if loader.wp(k).command == 16]
    proj = utm_for(wps[0].y, wps[0].x)
    xy = np.column_stack(proj.forward([w.y for w in wps], [w.x for w in wps]))
    h = np.degrees(np.arctan2(*np.diff(xy, axis=0).T[::-1]))
    by_hand = int((np.abs((np.diff(h) + 180) % 360 - 180) > 0.5).sum())  # (the file rounds to a millimetre)
    assert s["path"]["turns"] == by_hand >= 4  # a U-turn at every row's end
    assert sum(s["path"]["turns_by_angle"].values()) == by_hand
    capsys.readouterr()


def test_parts_are_counted_on_every_route(tmp_path, capsys):
    two = shapely.MultiPolygon([box(0, 0, 90, 54), box(300, 0, 390, 54)])
    path = _geojson(tmp_path / "two.geojson", _metres(two))
    assert main(["plan", str(path), "--out", str(tmp_path / "m"), "--pattern", "lawnmower", "--format", "summary",
                 "--json", *FAST[:-1]]) == 0
    assert json.loads(capsys.readouterr().out)["route"]["parts"] == 2


# ---------------------------------------------------------------- no traceback on any input


def test_no_traceback_on_inputs_that_gave_one(tmp_path, capsys):
    deep = 100_000
    geo = tmp_path / "deep.geojson"
    geo.write_text('{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":'
                   + "[" * deep + "]" * deep + "}}")
    inst = tmp_path / "deep.json"
    inst.write_text("[" * deep + "]" * deep)
    cases = [
        (["plan", str(geo), "--out", str(tmp_path / "a")], "nested too deeply"),
        (["solve", str(inst)], "nested too deeply"),
        (["plan", str(EXAMPLE), "--out", str(tmp_path / ("x" * 300))], "more than the 255"),
        (["plan", str(EXAMPLE), "--out", ""], "--out is empty"),
        (["batch", str(EXAMPLE), "--out", str(tmp_path / "b"), "--scheduler", "garbage"], "not a scheduler address"),
        (["plan", "/dev/zero", "--out", str(tmp_path / "c")], "not a regular file"),
        (["solve", "/dev/zero"], "not a regular file"),
        (["plan", str(EXAMPLE), "--fleet", "/dev/zero", "--out", str(tmp_path / "h")], "not a regular file"),
        (["batch", str(EXAMPLE), "--out", str(tmp_path / "i"), "--work", "-1"], "--work must be positive"),
        (["plan", str(EXAMPLE), "--out", str(tmp_path / "d"), "--speed", "200"], "more than the 20 m/s"),
        (["plan", str(EXAMPLE), "--out", str(tmp_path / "e"), "--accel", "1e9"], "more than the 5 m/s2"),
        (["plan", str(EXAMPLE), "--out", str(tmp_path / "f"), "--crs", "EPSG:nonsense"], "not a coordinate system"),
        (["plan", str(EXAMPLE), "--out", str(tmp_path / "g"), "--crs", "EPSG:2154"], "declares its coordinate system"),
    ]
    for words, message in cases:
        assert main(words) == 2, words
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and "Traceback" not in err, (words, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.geojson", "deep.json"]  # nothing written


def test_numpy_warnings_stay_off_the_error_line(tmp_path):
    path = tmp_path / "nan.geojson"
    path.write_text('{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[[3.19,43.38],'
                    '[NaN,43.38],[3.20,43.39],[3.19,43.39],[3.19,43.38]]]}}')
    run = subprocess.run([sys.executable, "-m", "aerocover", "plan", str(path), "--out", str(tmp_path / "m")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == ["aerocover: error: " + f"{path}: the boundary has coordinates that are not finite numbers"]


def test_numba_compiles_without_a_cache_where_none_can_be_written(monkeypatch):
    import numba
    import numba.core.caching as caching

    from aerocover.jit import njit

    monkeypatch.setattr(caching.CacheImpl, "_locator_classes", [])
    with pytest.raises(RuntimeError, match="cannot cache"):
        numba.njit(cache=True)(lambda x: x + 1)

    def inc(x):
        return x + 1

    assert njit(inc)(41) == 42


# ---------------------------------------------------------------- bounded by the limits a user gives


def test_a_boundary_of_200000_vertices_is_simplified_and_said(tmp_path, capsys):
    a = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
    circle = shapely.Polygon(np.column_stack((150 * np.cos(a), 150 * np.sin(a))))  # a vertex every 5 mm
    assert shapely.get_num_coordinates(circle) > 199_000
    path = _geojson(tmp_path / "round.geojson", _metres(circle))
    t0 = time.monotonic()
    assert main(["plan", str(path), "--out", str(tmp_path / "m"), "--format", "summary", "--json", *FAST[:-1]]) == 0
    assert time.monotonic() - t0 < 60
    s = json.loads(capsys.readouterr().out)
    said = [c for c in s["field"]["cleaned"] if c.startswith("simplified the boundary")]
    assert said and "within 0.05 m" in said[0]
    assert s["field"]["area_m2"] == pytest.approx(math.pi * 150.0**2, rel=1e-3)


def test_many_holes_are_gone_round_with_an_index():
    from aerocover.mission.detour import add_detours

    holes = [Point(20 + 19.5 * i, 20 + 19.5 * j).buffer(1.5, quad_segs=4) for i in range(30) for j in range(30)]
    legs = np.array([[0.0, 10.0 + 19.5 * k] for k in range(30)] + [[600.0, 10.0 + 19.5 * k] for k in range(30)])
    pts = np.vstack([legs[:30], legs[30:]])[np.argsort(np.r_[np.arange(30) * 2, np.arange(30) * 2 + 1])]
    t0 = time.monotonic()
    flown, source = add_detours(pts, holes)
    assert time.monotonic() - t0 < 20
    lines = shapely.linestrings(np.stack([flown[:-1], flown[1:]], axis=1))
    assert shapely.length(shapely.intersection(lines, shapely.union_all(holes))).max() < 1e-6


def test_one_parcel_of_a_large_layer_is_read_without_the_others(tmp_path, monkeypatch, capsys):
    import pyogrio.raw

    from aerocover.field import readers

    features = [{"type": "Feature", "properties": {"id": k}, "geometry": shapely.geometry.mapping(
        box(3.19 + 0.002 * (k % 100), 43.38 + 0.001 * (k // 100), 3.1915 + 0.002 * (k % 100), 43.3805 + 0.001 * (k // 100)))}
        for k in range(10_000)]
    path = tmp_path / "register.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    real, asked = pyogrio.raw.read, []

    def spy(*args, **kw):
        asked.append(kw.get("max_features"))
        return real(*args, **kw)

    monkeypatch.setattr(pyogrio.raw, "read", spy)
    monkeypatch.setattr(readers, "FEATURE_CHUNK", 500)
    fld = read_field(path, feature=2345)
    assert asked and all(m == 500 for m in asked) and len(asked) == 5  # five chunks of 500 to reach it
    assert fld.area_ha == pytest.approx(read_field(path, where="id = 2344").area_ha)
    assert main(["plan", str(path), "--feature", "10001", "--out", str(tmp_path / "m"), *FAST]) == 2
    assert "--feature 10001 does not exist; the layer holds 10000 parcel(s)" in capsys.readouterr().err


def test_solve_on_a_large_open_grid_keeps_to_its_time_limit(tmp_path, capsys):
    n = 300
    inst = tmp_path / "open.json"
    inst.write_text(json.dumps({"name": "open", "connectivity": 8, "grid": ["." * n] * n, "start": [0, 0], "end": [n - 1, 0]}))
    t0 = time.monotonic()
    assert main(["solve", str(inst), "--time-limit", "3", "--json"]) == 0
    wall = time.monotonic() - t0
    r = json.loads(capsys.readouterr().out)
    assert wall < 30 and r["cells"] == n * n and r["lower_bound"] >= n - 1
    assert r["wall_s"] >= r["runtime_s"]


# ---------------------------------------------------------------- the smaller ones


def test_zipped_shapefiles_in_a_folder_and_gdal_virtual_paths(tmp_path, capsys):
    import pyogrio

    shp = tmp_path / "src" / "field.shp"
    shp.parent.mkdir()
    fld = read_field(EXAMPLE)
    pyogrio.raw.write(str(shp), np.array([shapely.to_wkb(fld.lonlat)], dtype=object), [], fields=[],
                      geometry_type="Polygon", crs="EPSG:4326", driver="ESRI Shapefile")
    archive = tmp_path / "field.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for p in shp.parent.iterdir():
            z.write(p, f"parcels/{p.name}")
    for given in (str(archive), f"/vsizip/{archive}/parcels/field.shp"):
        got = read_field(given)
        assert got.area_ha == pytest.approx(fld.area_ha, rel=1e-6)
    assert main(["plan", f"/vsizip/{archive}/parcels/field.shp", "--out", str(tmp_path / "m"), *FAST]) == 0
    capsys.readouterr()


def test_a_vehicle_named_as_the_fleets_own_file_is_refused(tmp_path, capsys):
    fleet = tmp_path / "fleet.toml"
    fleet.write_text('[[vehicle]]\nname = "summary.json"\ntakeoff = [3.19680, 43.38079]\n')
    assert main(["plan", str(EXAMPLE), "--fleet", str(fleet), "--out", str(tmp_path / "m"), *FAST]) == 2
    err = capsys.readouterr().err
    assert "is the name of a file the fleet writes" in err and ".part" not in err


def test_null_parcel_ids_name_their_folders_by_number(tmp_path):
    import pyogrio

    from aerocover.batch import iter_parcels

    path = tmp_path / "farm.gpkg"
    geoms = np.array([shapely.to_wkb(box(3.19 + 0.002 * k, 43.38, 3.1915 + 0.002 * k, 43.3805)) for k in range(3)], dtype=object)
    pyogrio.raw.write(str(path), geoms, [np.array(["A", None, ""], dtype=object)], fields=["code"],
                      geometry_type="Polygon", crs="EPSG:4326", driver="GPKG")
    assert [p.id for p in iter_parcels(path, id_field="code")] == ["A", "parcel-2", "parcel-3"]


def test_verbose_says_what_each_stage_did(tmp_path):
    run = subprocess.run([sys.executable, "-m", "aerocover", "plan", str(EXAMPLE), "--out", str(tmp_path / "m"),
                          "--format", "summary", "-v", *FAST[:-1]], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.startswith("aerocover: ")]
    for word in ("field fr_vineyard_rpg2022_846", "grid:", "route lawnmower", "views of the", "mission:", "wrote 1 file"):
        assert any(word in line for line in lines), (word, lines)


def test_the_split_headline_gives_every_missions_items(tmp_path, capsys):
    assert main(["plan", str(EXAMPLE), "--out", str(tmp_path / "m"), "--altitude", "30", "--endurance", "3",
                 "--format", "summary", *FAST[:-1]]) == 0
    text = capsys.readouterr().out
    s = json.loads((tmp_path / "m" / "summary.json").read_text())
    m = s["mission"]
    assert len(m["sorties"]) >= 2 and m["items_total"] == sum(q["items"] for q in m["sorties"])
    assert f"{m['items_total']} mission items in {len(m['sorties'])} missions (at most {m['items']} each)" in text


# ---------------------------------------------------------------- batches: resume what is whole, survive a kill


def _layer(path, n=4):
    import pyogrio

    geoms = np.array([shapely.to_wkb(_metres(box(0, 0, 90, 50), lon0=-0.295 + 0.0016 * k, lat0=45.515)) for k in range(n)],
                     dtype=object)
    pyogrio.raw.write(str(path), geoms, [np.array([f"P{k + 1}" for k in range(n)], dtype=object)], fields=["code"],
                      geometry_type="Polygon", crs="EPSG:4326", driver="GPKG")
    return path


BATCH = ["--id-field", "code", "--altitude", "80", "--grid-angle", "0", "--planner", "construct", "--work", "0.5",
         "--format", "plan,waypoints,summary", "-q"]


def _rows(out):
    with open(out / "batch.csv", newline="") as f:
        return {r["id"]: r for r in csv.DictReader(f)}


def test_a_resume_replans_what_is_not_whole_and_keeps_what_the_user_changed(tmp_path, batch_client):
    layer = _layer(tmp_path / "farm.gpkg")
    out = tmp_path / "b"
    on = ["--scheduler", batch_client.scheduler.address]
    assert main(["batch", str(layer), "--out", str(out), *on, *BATCH]) == 0
    (out / "P1" / "mission.plan").unlink()
    (out / "P2" / "mission.waypoints").write_text("")
    summary = out / "P3" / "summary.json"
    summary.write_text(summary.read_text()[:100])
    assert main(["batch", str(layer), "--out", str(out), *on, *BATCH]) == 0
    rows = json.loads((out / "batch.json").read_text())["rows"]
    resumed = {r["id"]: bool(r.get("resumed")) for r in rows}
    assert resumed == {"P1": False, "P2": False, "P3": False, "P4": True}
    notes = _rows(out)
    assert "mission.plan missing" in notes["P1"]["note"]
    assert "mission.waypoints changed" in notes["P2"]["note"] and "kept as mission.waypoints.changed" in notes["P2"]["note"]
    assert (out / "P2" / "mission.waypoints.changed").read_text() == ""  # the user's version, never destroyed
    assert (out / "P2" / "mission.waypoints").stat().st_size > 100 and (out / "P1" / "mission.plan").exists()
    assert json.loads((out / "P3" / "summary.json").read_text())["field"]["name"]


def _parcel_processes():
    """The processes a batch plans its parcels in: children of a worker's fork server."""
    import psutil

    found = []
    for p in psutil.Process().children(recursive=True):
        try:
            parent = p.parent()
            if parent is not None and any("forkserver" in part for part in parent.cmdline()):
                found.append(p)
        except psutil.Error:
            continue
    return found


def test_a_killed_planning_process_is_tried_again(tmp_path, batch_client):
    import pyogrio

    from aerocover.batch import Job, iter_parcels, options_sha, run_batch

    path = tmp_path / "two.gpkg"
    big = _metres(box(0, 0, 200, 150), lon0=-0.30, lat0=45.51)  # 180 cells: some seconds of planning
    small = _metres(box(0, 0, 90, 50), lon0=-0.28, lat0=45.51)
    pyogrio.raw.write(str(path), np.array([shapely.to_wkb(big), shapely.to_wkb(small)], dtype=object),
                      [np.array(["BIG", "SMALL"], dtype=object)], fields=["code"], geometry_type="Polygon",
                      crs="EPSG:4326", driver="GPKG")
    kwargs = dict(camera="phantom4rtk", altitude_m=40.0, grid_angle=0.0, planner="construct", work=0.5, seed=0)
    formats = ("waypoints", "summary")
    job = Job(out=str(tmp_path / "k"), plan_kwargs=kwargs, formats=formats, options_sha=options_sha(kwargs, formats),
              timeout_s=120.0)

    killed, done = [], threading.Event()

    def kill_one():  # the first planning process seen is killed, as the out-of-memory killer would
        while not done.is_set() and not killed:
            procs = _parcel_processes()
            if procs:
                procs[0].send_signal(signal.SIGKILL)
                killed.append(procs[0].pid)
            time.sleep(0.1)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    try:
        result = run_batch(iter_parcels(path, id_field="code"), job, batch_client)
    finally:
        done.set()
    assert killed
    rows = {r["id"]: r for r in result.rows}
    assert {r["status"] for r in rows.values()} == {"planned"}
    assert max(r["tries"] for r in rows.values()) == 2


def test_a_cluster_started_by_hand_plans_every_parcel_with_a_worker_killed(tmp_path, capsys):
    layer = _layer(tmp_path / "farm.gpkg")
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    procs = [subprocess.Popen([dask, "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--dashboard-address", ":0"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                                           "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / "c"
        done = threading.Event()

        def kill_a_worker():  # once the first parcel is done: a worker dies mid-batch
            while not done.is_set() and not list(out.glob("*/parcel.json")):
                time.sleep(0.05)
            procs[1].send_signal(signal.SIGKILL)

        killer = threading.Thread(target=kill_a_worker, daemon=True)
        killer.start()
        try:  # the batch planned from this process: the cluster's own processes are the ones killed
            code = main(["batch", str(layer), "--out", str(out), "--scheduler", address, *BATCH, "--grid-angle", "auto"])
        finally:
            done.set()
            killer.join(30)
        assert code == 0, capsys.readouterr().err
        rows = _rows(out)
        assert len(rows) == 4 and {r["status"] for r in rows.values()} == {"planned"}
    finally:
        for p in procs:
            p.kill()
            p.wait(30)
