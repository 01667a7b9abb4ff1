"""The cruise speed chosen from the camera, the drone and the airframe (aerocover.speed), and the files that carry it."""

from __future__ import annotations

import json
import math
import zipfile

import numpy as np
import pytest

from aerocover.camera import custom_camera, get_camera, presets, survey
from aerocover.cli import main
from aerocover.errors import InputError, OptionError, SpeedWarning
from aerocover.options import FLAGS, PlanOptions, Vehicle
from aerocover.speed import ARDUPILOT_AIRSPEED_M_S, LIMITS, choose_speed

from tests.helpers import EXAMPLE

#: The example without a planner: the route's choice is not what these tests are about.
QUICK = ["--pattern", "lawnmower", "--grid-angle", "140", "-q"]


@pytest.mark.parametrize("name", list(presets()))
@pytest.mark.parametrize("altitude", [20, 60, 120])
def test_the_chosen_speed_keeps_every_limit_of_every_preset(name, altitude):
    cam = get_camera(name)
    s = survey(cam, altitude_m=altitude)
    c = choose_speed(s)
    v = c.speed_m_s
    assert v > 0 and c.warnings == ()
    if cam.photo_interval_s is not None:
        # (a) no two photos closer in time than the camera's interval (to the float noise of the survey's lengths:
        # 20 m of footprint at 75 % come out as 4.999999999999999 m, and 2.5 m/s is the exact bound)
        assert s.trigger_distance_m / v >= cam.photo_interval_s * (1 - 1e-12)
        assert c.limited_by in LIMITS
    else:
        assert c.limited_by == "interval_unknown" or v < 5.0
    assert v * 1e-3 <= 0.5 * s.gsd_cm / 100.0 * (1 + 1e-12)  # (b) within half a pixel at 1/1000 s
    if cam.drone is not None and cam.drone.max_speed_m_s is not None:
        assert v <= cam.drone.max_speed_m_s  # (c)
    assert v <= c.limits["airspeed"]  # (d)
    # the fastest that keeps them: 0.1 m/s more breaks the limit that set it (the unknown interval keeps 5 m/s)
    bound = 5.0 if c.limited_by == "interval_unknown" else c.limits[c.limited_by]
    assert v <= bound * (1 + 1e-12) and bound < v + 0.1 + 1e-9


@pytest.mark.parametrize("camera, altitude, speed, limited_by", [
    ("phantom4rtk", 60, 7.5, "photo_interval"),  # 15 m between photos, 2 s apart
    ("mavic3e", 60, 7.9, "blur"),  # 1.6 cm GSD: 8.0 m/s at half a pixel in 1/1000 s
    ("mavic3e", 120, 15.0, "drone"),  # DJI's waylines fly 15 m/s at most
    ("rededge-mx", 80, 10.0, "airspeed"),  # an ArduPilot copter at ANGLE_MAX 30 degrees
    ("sony-qx1", 60, 5.0, "interval_unknown"),
])
def test_each_limit_sets_the_speed_where_it_is_the_lowest(camera, altitude, speed, limited_by):
    c = choose_speed(survey(get_camera(camera), altitude_m=altitude))
    assert (c.speed_m_s, c.limited_by) == (speed, limited_by)


def test_the_options_of_the_limits_move_them():
    s = survey(get_camera("mavic3e"), altitude_m=60)
    assert choose_speed(s).speed_m_s == 7.9
    # a shutter twice as fast, or twice the blur, doubles (b); then the drone's 15 m/s binds
    assert choose_speed(s, shutter_s=1 / 2000).speed_m_s == 15.0
    assert choose_speed(s, max_blur_px=1.0).limited_by == "drone"
    r = survey(get_camera("rededge-mx"), altitude_m=80)
    assert choose_speed(r).limits["airspeed"] == ARDUPILOT_AIRSPEED_M_S
    faster = choose_speed(r, max_airspeed=12.0)
    assert (faster.speed_m_s, faster.limited_by) == (12.0, "airspeed")
    assert choose_speed(r, max_airspeed=20.0).limited_by == "photo_interval"  # 13.3 m/s: 13.3 m a second


def test_a_custom_camera_gives_its_interval_or_keeps_5_m_s():
    without = custom_camera("13.2,8.8,5472,3648,8.8")
    given = custom_camera("13.2,8.8,5472,3648,8.8,2")
    assert without.photo_interval_s is None and given.photo_interval_s == 2.0
    assert choose_speed(survey(without, altitude_m=60)).limited_by == "interval_unknown"
    c = choose_speed(survey(given, altitude_m=60))
    assert (c.speed_m_s, c.limited_by, c.photo_interval_s) == (7.5, "photo_interval", 2.0)
    with pytest.raises(InputError, match="least photo interval"):
        custom_camera("13.2,8.8,5472,3648,8.8,0")


def test_a_given_speed_that_breaks_the_interval_or_the_blur_is_flown_with_warnings():
    s = survey(get_camera("phantom4rtk"), altitude_m=60)  # interval 7.5 m/s, blur 8.2 m/s
    assert choose_speed(s, 7.0).warnings == ()
    c = choose_speed(s, 9.0)
    assert (c.speed_m_s, c.limited_by) == (9.0, "given")
    assert len(c.warnings) == 2
    assert "less than the camera's 2 s" in c.warnings[0] and "blurs the photos by 0.55 px" in c.warnings[1]


def test_a_given_speed_over_the_drone_or_the_airspeed_is_refused_naming_the_option():
    with pytest.raises(OptionError, match="more than the 13.9 m/s DJI Phantom 4 RTK flies") as e:
        choose_speed(survey(get_camera("phantom4rtk"), altitude_m=60), 15.0)
    assert e.value.naming(FLAGS).startswith("--speed 15 m/s")
    r = survey(get_camera("rededge-mx"), altitude_m=60)
    with pytest.raises(OptionError, match="greatest airspeed, 10 m/s") as e:
        choose_speed(r, 12.0)
    assert "give --max-airspeed where" in e.value.naming(FLAGS)
    assert choose_speed(r, 12.0, max_airspeed=13.0).speed_m_s == 12.0


@pytest.mark.parametrize("bad, match", [
    (dict(speed="fast"), "speed must be a positive number of m/s or 'auto'"),
    (dict(speed=-1.0), "speed must be a positive"),
    (dict(shutter_s=0), "shutter_s must be a positive"),
    (dict(shutter_s=2.0), "shutter_s 2 is more than 1"),
    (dict(max_blur_px=float("nan")), "max_blur_px must be a positive"),
    (dict(max_airspeed=0), "max_airspeed must be a positive"),
])
def test_plan_options_refuse_bad_speed_options_by_name(bad, match):
    with pytest.raises(OptionError, match=match):
        PlanOptions(**bad)


def test_the_default_plan_flies_at_the_chosen_speed_and_its_files_say_it(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--format", "plan,waypoints,summary", *QUICK[:-1]]) == 0
    printed = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    m = s["mission"]
    assert (m["speed_m_s"], m["speed_limited_by"], m["photo_interval_s"]) == (7.5, "photo_interval", 2.0)
    assert "speed        7.5 m/s, set by the camera's 2 s between photos" in printed
    plan = json.loads((out / "mission.plan").read_text())
    assert [i["params"][1] for i in plan["mission"]["items"] if i["command"] == 178] == [7.5]  # DO_CHANGE_SPEED
    assert plan["mission"]["cruiseSpeed"] == 7.5
    rows = [line.split("\t") for line in (out / "mission.waypoints").read_text().splitlines()[1:]]
    assert [float(r[5]) for r in rows if r[3] == "178"] == [7.5]
    # by default no two photos of a run closer in time than the camera's interval, flown at most at cruise speed
    # between them (the photos replayed from the mission items, those beside a waypoint left out: the vehicle
    # slows there for the corner)
    from aerocover.mission import plan_field

    p = plan_field(EXAMPLE, PlanOptions(pattern="lawnmower", grid_angle=140))
    xy = p.photos.xy
    inner = np.array([np.hypot(*(p.waypoints.xy - q).T).min() > 3.0 for q in xy])
    both = inner[:-1] & inner[1:]
    gaps = np.hypot(*np.diff(xy, axis=0).T)[both]
    assert both.sum() > 10
    assert gaps.min() / p.mission.speed_m_s >= get_camera("phantom4rtk").photo_interval_s - 1e-6


def test_speed_5_still_forces_it_and_a_forced_speed_over_the_airspeed_exits_2(tmp_path, capsys):
    assert main(["plan", str(EXAMPLE), "--out", str(tmp_path / "a"), "--format", "summary", "--speed", "5", *QUICK]) == 0
    m = json.loads((tmp_path / "a" / "summary.json").read_text())["mission"]
    assert (m["speed_m_s"], m["speed_limited_by"]) == (5.0, "given")
    capsys.readouterr()
    assert main(["plan", str(EXAMPLE), "--out", str(tmp_path / "b"), "--camera", "rededge-mx", "--speed", "12", *QUICK]) == 2
    err = capsys.readouterr().err
    assert "--speed 12 m/s is more than the vehicle's greatest airspeed, 10 m/s; give --max-airspeed" in err
    assert not (tmp_path / "b").exists()
    assert main(["plan", str(EXAMPLE), "--out", str(tmp_path / "c"), "--camera", "rededge-mx", "--speed", "12",
                 "--max-airspeed", "13", "--format", "summary", *QUICK]) == 0
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["mission"]["speed_m_s"] == 12.0


def test_a_forced_speed_that_blurs_is_planned_with_a_speed_warning(tmp_path):
    from aerocover.mission import plan_field

    p = plan_field(EXAMPLE, PlanOptions(pattern="lawnmower", grid_angle=140, speed=9.0))
    speed = [w for w in p.warnings if isinstance(w, SpeedWarning)]
    assert len(speed) == 2 and p.mission.speed_m_s == 9.0
    assert p.summary()["mission"]["speed_limited_by"] == "given"


def test_shutter_and_blur_on_the_command_line(tmp_path):
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--camera", "mavic3e", "--shutter", "1/2000", "--max-blur", "0.5",
                 "--format", "summary", *QUICK]) == 0
    m = json.loads((out / "summary.json").read_text())["mission"]
    assert m["speed_limited_by"] == "drone" and m["speed_m_s"] == 15.0
    assert math.isclose(m["speed_limits_m_s"]["blur"], 2 * 0.5 * get_camera("mavic3e").gsd_cm(60) / 100 / 1e-3, rel_tol=1e-3)


def test_dji_and_litchi_files_fly_the_chosen_speed(tmp_path):
    out = tmp_path / "m"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--camera", "mavic3e", "--format", "dji,summary", *QUICK]) == 0
    m = json.loads((out / "summary.json").read_text())["mission"]
    with zipfile.ZipFile(out / "mission.kmz") as z:
        wayline = z.read("wpmz/waylines.wpml").decode()
    assert m["speed_m_s"] == 7.9
    assert "<wpml:autoFlightSpeed>7.9</wpml:autoFlightSpeed>" in wayline
    speeds = [part.split("<")[0] for part in wayline.split("<wpml:waypointSpeed>")[1:]]
    assert len(speeds) == wayline.count("<Placemark>") > 2 and set(speeds) == {"7.9"}
    out = tmp_path / "l"
    assert main(["plan", str(EXAMPLE), "--out", str(out), "--camera", "mini4pro", "--format", "litchi,summary", *QUICK]) == 0
    m = json.loads((out / "summary.json").read_text())["mission"]
    rows = (out / "mission.litchi.csv").read_text().splitlines()
    col = rows[0].split(",").index("speed(m/s)")
    assert m["speed_m_s"] == 7.8 and {r.split(",")[col] for r in rows[1:]} == {"7.8"}


def test_a_fleet_vehicle_with_its_own_airspeed(tmp_path):
    from aerocover.fleet.field import plan_fleet_field, read_fleet_file

    fleet = tmp_path / "fleet.toml"
    fleet.write_text('[[vehicle]]\ntakeoff = [3.19680, 43.38079]\nmax_airspeed = 6\n\n'
                     '[[vehicle]]\ntakeoff = [3.19636, 43.38180]\n')
    vehicles = read_fleet_file(fleet)
    assert vehicles[0].max_airspeed == 6.0 and vehicles[1].max_airspeed is None
    # the split by the take-off points alone (the balanced split's search is not what this is about)
    plan = plan_fleet_field(EXAMPLE, vehicles, PlanOptions(camera="rededge-mx", pattern="lawnmower", grid_angle=140,
                                                           work=0.3), split="voronoi")
    speeds = [(v.mission.speed_m_s, v.summary()["mission"]["speed_limited_by"]) for v in plan.plans]
    assert speeds == [(6.0, "airspeed"), (10.0, "airspeed")]
    assert Vehicle(max_airspeed=6.0).max_airspeed == 6.0
