"""Flying a fleet at once: trajectories in time, and the schedule that keeps the vehicles apart."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from aerocover.flight import AutopilotModel
from aerocover.fleet.schedule import STEP_S, Flight, Slot, schedule, track
from aerocover.mission.sorties import vertical_time

MODEL = AutopilotModel()


def _out_and_back(x0: float, y0: float, far: float = 200.0) -> Flight:
    """From (x0, y0) east ``far`` metres, 30 m north, and back: a little survey."""
    pts = np.array([[x0, y0], [x0 + 20, y0], [x0 + far, y0], [x0 + far, y0 + 30], [x0 + 20, y0 + 30], [x0, y0]])
    return Flight(pts, 60.0, MODEL)


def _positions(flights, slots):
    """Every vehicle's track on the common clock, rebuilt from its slot, and whether it is airborne."""
    tracks = [track(f, s.transit_alt_m, s.hold_s).xyz for f, s in zip(flights, slots)]
    starts = [int(round(s.wait_s / STEP_S)) for s in slots]
    n = max(a + len(t) for a, t in zip(starts, tracks))
    xyz = np.full((len(flights), n, 3), np.nan)
    for k, (a, t) in enumerate(zip(starts, tracks)):
        xyz[k, a : a + len(t)] = t
    return xyz


def _least(xyz) -> float:
    least = np.inf
    for i, j in itertools.combinations(range(len(xyz)), 2):
        d = np.linalg.norm(xyz[i] - xyz[j], axis=1)
        least = min(least, np.nanmin(d) if np.isfinite(d).any() else np.inf)
    return float(least)


def test_a_track_lasts_the_climb_the_flight_model_and_the_descent():
    f = _out_and_back(0, 0)
    tr = track(f)
    # airborne: from arming to disarming less the time on the ground (GROUND_S) around the take-off and landing
    assert tr.duration_s == pytest.approx(vertical_time(60.0, ground=0) + MODEL.time(f.points), abs=1e-9)
    assert tr.xyz[0].tolist() == [0.0, 0.0, 0.0] and tr.xyz[-1] == pytest.approx([0.0, 0.0, 0.0])
    assert tr.xyz[:, 2].max() == pytest.approx(60.0)
    # the positions follow the legs: never further from the start than the far corner
    assert np.hypot(*tr.xyz[:, :2].T).max() <= np.hypot(200, 30) + 1e-6


def test_vehicles_launched_5_m_apart_are_kept_15_m_apart():
    flights = [_out_and_back(0, 0), _out_and_back(0, 5), _out_and_back(0, 10)]
    s = schedule(flights, 15.0)
    assert s.unscheduled_least_m < 6  # flown at once as planned they would all but touch
    assert s.least_m >= 15.0 and s.kept
    # the schedule's own figure, recomputed from the slots alone
    xyz = _positions(flights, s.slots)
    assert _least(xyz) == pytest.approx(s.least_m, abs=1e-6)
    assert s.makespan_s >= s.unscheduled_s and s.cost_s == pytest.approx(s.makespan_s - s.unscheduled_s)
    assert max(s.ends_s) == pytest.approx(s.makespan_s)
    assert s.order[0] == next(v for v in range(3) if s.slots[v].wait_s == 0)


def test_the_separation_holds_when_a_vehicle_runs_a_little_late():
    flights = [_out_and_back(0, 0), _out_and_back(0, 5)]
    s = schedule(flights, 15.0, slack_s=3.0)
    for late in (-3.0, 3.0):
        slots = [s.slots[0], Slot(s.slots[1].wait_s + late if s.slots[1].wait_s + late >= 0 else 0.0,
                                  s.slots[1].transit_alt_m, s.slots[1].hold_s)]
        if s.slots[1].wait_s + late < 0:  # shift the other one instead
            slots = [Slot(s.slots[0].wait_s - late, s.slots[0].transit_alt_m, s.slots[0].hold_s), s.slots[1]]
        assert _least(_positions(flights, slots)) >= 15.0 - 1e-6


def test_transit_heights_keep_the_survey_at_its_altitude():
    f = _out_and_back(0, 0)
    tr = track(f, transit_alt=90.0)
    z = tr.xyz[:, 2]
    assert z.max() == pytest.approx(90.0)
    far = np.hypot(*(tr.xyz[:, :2] - [200, 0]).T) < 1.0  # at the far end, inside the survey
    assert z[far] == pytest.approx(np.full(far.sum(), 60.0))
    # climbing 30 m more, descending 30 m to the survey and the same back: the extra seconds
    extra = 30 / 2.5 + 30 / 1.5
    pieces = MODEL.time(f.points[:2]) + MODEL.time(f.points[1:-1]) + MODEL.time(f.points[-2:])
    assert tr.duration_s == pytest.approx(vertical_time(60.0, ground=0) + pieces + 2 * extra, abs=1e-9)


def test_one_vehicle_needs_no_schedule_and_bad_separations_are_refused():
    s = schedule([_out_and_back(0, 0)], 15.0)
    assert s.least_m == np.inf and s.cost_s == 0 and s.slots == (Slot(),)
    with pytest.raises(ValueError):
        schedule([_out_and_back(0, 0)], -1.0)


def test_a_vehicle_given_a_transit_height_draws_its_detours_where_its_mission_flies_them(tmp_path):
    # the map marked the detours round a hole on the plan's waypoints by the mission's cells, which a transit
    # height lengthens by a waypoint at each end: an IndexError, and no map, for ee_field_130_holes's four
    # vehicles from one spot
    from pathlib import Path

    from aerocover.fleet.schedule import scheduled
    from aerocover.mission import plan_field
    from aerocover.mission.export.map import save_map
    from aerocover.mission.waypoints import DETOUR

    field = Path(__file__).parents[1] / "data" / "ee_field_130_holes.geojson"
    plan = plan_field(field, pattern="lawnmower", takeoff=(23.80505, 58.84381), altitude_m=80, grid_angle=45)
    assert (plan.mission.cells == DETOUR).any()
    raised = scheduled(plan, Slot(transit_alt_m=95.0))
    assert len(raised.mission.cells) == len(plan.mission.cells) + 2
    save_map(raised, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 0
