"""The photos an exported mission takes cover its field: rebuilt from the file, never from the grid.

:func:`aerocover.field.gridding.coverage` unions the footprints of every
grid cell, so a route or a writer that drops photos would still report
100 %. Here the photos come from the ``mission.waypoints`` files as
pymavlink reads them, replayed as ArduPilot's camera takes them
(:func:`tests.helpers.camera_replay`: a shot after each
``IMAGE_START_CAPTURE``; for compact missions a shot where a
``DO_SET_CAM_TRIGG_DIST`` asks for one and then one every trigger distance
along the flight from the run's start), and the field from its GeoJSON file
projected by pyproj. Footprints come from the camera's datasheet, not from
aerocover: the Phantom 4 RTK's 13.2 x 8.8 mm sensor behind an 8.8 mm lens,
landscape (the long side across the flight), sees ``1.5 h`` across and
``h`` along at height ``h``.

What a survey owes its field (:func:`photo_check`), from the rules the
README and :mod:`aerocover.field.gridding` document:

- the footprints, oriented along the grid angle asked for (the heading is
  held on it), cover the field less its holes (99.9 % at least; every run
  here finds 100 %), and every point of it, sampled every metre, lies in
  at least five of them (the default ``--min-views``), even with each
  footprint 2 m smaller all round: the autopilot takes a photo up to 1.9 m
  from its waypoint (SITL, ``shared/flight/views``);
- the photos stand on one lattice, the trigger distance along the flight
  lines and the line spacing across (the overlaps asked for), and every
  lattice site inside the field and more than 1 m from its holes has its
  photo (the grid keeps the cells whose centres lie in the field);
- no photo in a hole, none whose footprint misses the field.

Dropping any one photo from a file breaks one of these
(:func:`test_dropping_any_photo_fails_the_check`,
:func:`test_an_edge_photo_left_out_fails_the_views`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import shapely

from aerocover.mission import plan_field, write_outputs

from tests.helpers import DATA, SHARED_FIELDS, camera_replay, field_truth, footprints

#: DJI Phantom 4 RTK: sensor width and height and focal length, mm (dji.com/phantom-4-rtk/info).
SENSOR_W_MM, SENSOR_H_MM, FOCAL_MM = 13.2, 8.8, 8.8
FRONT, SIDE = 75.0, 70.0  # overlaps asked for, percent

#: Lattice sites this close to a hole need no photo (README: no waypoint on a hole's edge).
HOLE_CLEARANCE_M = 1.0

#: The views every point is owed (aerocover's default), and how far a photo may lie off its waypoint.
VIEWS, OFF_M = 5, 2.0


@dataclass(frozen=True)
class Seen:
    """What :func:`photo_check` found."""

    photos: int
    uncovered_share: float  # of the field less its holes, outside every footprint
    off_lattice_m: float  # farthest photo from the lattice of the first
    missing: int  # lattice sites in the field without their photo
    in_holes: int  # photos inside a hole
    wasted: int  # photos whose footprint misses the field
    least_views: int  # the fewest footprints (2 m smaller all round) over a point of the field, sampled every metre

    def ok(self, views: int = VIEWS) -> bool:
        return (self.uncovered_share <= 1e-3 and self.off_lattice_m <= 0.05 and self.missing == 0
                and self.in_holes == 0 and self.wasted == 0 and self.least_views >= views)


def least_views(field, shots, step_m: float = 1.0) -> int:
    """The fewest of ``shots`` (rectangles) any point of ``field`` lies in, the points every ``step_m`` metres."""
    x0, y0, x1, y1 = field.bounds
    X, Y = np.meshgrid(np.arange(x0 + step_m / 2, x1, step_m), np.arange(y0 + step_m / 2, y1, step_m))
    keep = shapely.contains_xy(field, X, Y)
    X, Y = X[keep], Y[keep]
    counts = np.zeros(len(X), dtype=int)
    for shot in shots:
        counts += shapely.contains_xy(shot, X, Y)
    return int(counts.min()) if len(counts) else 0


def photo_check(truth, photos_m: np.ndarray, altitude_m: float, angle_deg: float) -> Seen:
    """How the photos (metres in ``truth``'s zone) at ``altitude_m``, flown along ``angle_deg``, cover the field."""
    across = altitude_m * SENSOR_W_MM / FOCAL_MM
    along = altitude_m * SENSOR_H_MM / FOCAL_MM
    step, spacing = along * (1 - FRONT / 100), across * (1 - SIDE / 100)
    field = truth.m
    shots = footprints(photos_m, along, across, angle_deg)
    uncovered = shapely.difference(field, shapely.union_all(shots)).area / field.area
    b = math.radians(angle_deg)
    u, v = np.array([math.sin(b), math.cos(b)]), np.array([-math.cos(b), math.sin(b)])
    # lattice coordinates from the first photo: sites along the flight lines, and lines across
    o = photos_m[0]
    st = np.column_stack(((photos_m - o) @ u / step, (photos_m - o) @ v / spacing))
    sites = np.round(st)
    off = float(np.max(np.hypot((st - sites)[:, 0] * step, (st - sites)[:, 1] * spacing)))
    reach = math.dist(field.bounds[:2], field.bounds[2:]) + along + across
    c = np.array(field.centroid.coords[0])
    cs, ct = (c - o) @ u / step, (c - o) @ v / spacing
    S, T = np.meshgrid(np.arange(math.floor(cs - reach / step), math.ceil(cs + reach / step) + 1),
                       np.arange(math.floor(ct - reach / spacing), math.ceil(ct + reach / spacing) + 1))
    S, T = S.ravel(), T.ravel()
    P = o + np.outer(S * step, u) + np.outer(T * spacing, v)
    need = shapely.contains_xy(field, P[:, 0], P[:, 1])
    holes = shapely.union_all(truth.holes_m) if truth.holes_m else None
    if holes is not None:
        need &= ~shapely.dwithin(holes, shapely.points(P), HOLE_CLEARANCE_M)
    have = set(map(tuple, sites.astype(int).tolist()))
    missing = sum((s, t) not in have for s, t in zip(S[need].tolist(), T[need].tolist()))
    in_holes = int(shapely.intersects_xy(holes, photos_m[:, 0], photos_m[:, 1]).sum()) if holes is not None else 0
    smaller = footprints(photos_m, along - 2 * OFF_M, across - 2 * OFF_M, angle_deg)
    return Seen(len(photos_m), float(uncovered), off, int(missing), in_holes, int((~shapely.intersects(shots, field)).sum()),
                least_views(field, smaller))


def read_photos(path: Path, truth) -> np.ndarray:
    """Photo positions in metres of one WPL file, as pymavlink reads it and the camera takes them."""
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    _, shots = camera_replay(loader)
    return truth.to_m(shots[:, 0], shots[:, 1]) if len(shots) else np.zeros((0, 2))


def mission_photos(out: Path, truth) -> np.ndarray:
    """Every photo of the missions written to ``out`` (one mission, or ``sortie1/``, ``sortie2/``, ...)."""
    files = sorted(out.glob("sortie*/mission.waypoints"), key=lambda p: int(p.parent.name[6:])) or [out / "mission.waypoints"]
    return np.vstack([read_photos(f, truth) for f in files])


EE = DATA / "ee_field_130_holes.geojson"  # three holes
FR = DATA / "fr_vineyard_rpg2022_346.geojson"


def field(path: Path, *values, id: str | None = None):
    """A test case on a field; the shared ones are skipped where the shared folder is not."""
    here = path.exists() or not path.is_relative_to(SHARED_FIELDS)
    return pytest.param(path, *values, id=id or path.stem,
                        marks=pytest.mark.skipif(not here, reason=f"shared field {path.stem} not here"))


FIELDS = [field(EE), field(FR)] + [
    field(SHARED_FIELDS / f"{name}.geojson")
    for name in ("nl_field_188_nonconvex", "es_cat_orchard_dun2023_99", "fr_vineyard_rpg2022_846")
]


def plan_and_write(path: Path, out: Path, **kw):
    # per-cell missions with the heading held take three items a photo: no item limit here
    plan = plan_field(path, camera="phantom4rtk", front_overlap=FRONT, side_overlap=SIDE, max_items=None, **kw)
    write_outputs(plan, out, "waypoints")
    return plan


@pytest.mark.parametrize("angle", [0.0, 37.5, 90.0, 143.0])
@pytest.mark.parametrize("path", FIELDS)
def test_lawnmower_photos_cover_the_field(path, angle, tmp_path):
    # compact and per-cell missions in turn, at 40 and 60 m
    k = [0.0, 37.5, 90.0, 143.0].index(angle)
    altitude = (40.0, 60.0)[k % 2]
    plan_and_write(path, tmp_path, altitude_m=altitude, grid_angle=angle, pattern="lawnmower",
                   waypoints=("compact", "per-cell")[k // 2], endurance_min=None)
    truth = field_truth(path)
    seen = photo_check(truth, mission_photos(tmp_path, truth), altitude, angle)
    assert seen.ok(), seen
    assert seen.uncovered_share < 1e-6  # (every one of these sees all of it)


@pytest.mark.parametrize(
    "path, options",
    [
        # the planner's route: diagonal runs, photos every sqrt(dx^2 + dy^2) along them
        field(EE, dict(pattern="planner", planner="wavefront", work=1.0, grid_angle=20.0), id="planner-diagonals"),
        # holes overflown: legs cross them, photos still stay out
        field(EE, dict(holes="overfly", grid_angle=120.0, pattern="lawnmower"), id="overfly-ee"),
        field(SHARED_FIELDS / "es_cat_orchard_dun2023_99.geojson", dict(holes="overfly", grid_angle=65.0,
                                                                        pattern="lawnmower"), id="overfly-es99"),
        # sorties: runs cut between batteries are resumed without a second photo
        field(FR, dict(endurance_min=5.0, grid_angle=10.0, pattern="lawnmower"), id="sorties"),
        # the grid angle searched
        field(SHARED_FIELDS / "nl_field_188_nonconvex.geojson", dict(grid_angle="auto", pattern="lawnmower"),
              id="auto-angle"),
        # a corner that only a photo whose centre lies outside the field sees (5 % of the field)
        field(SHARED_FIELDS / "nl_field_188_nonconvex.geojson", dict(altitude_m=100.0, grid_angle=90.0,
                                                                     pattern="lawnmower"), id="corner-photo"),
    ],
)
def test_other_missions_cover_the_field(path, options, tmp_path):
    options = dict(options)
    altitude = options.pop("altitude_m", 50.0)
    plan = plan_and_write(path, tmp_path, altitude_m=altitude, **options)
    if options.get("endurance_min"):
        assert len(plan.sorties) > 1
    angle = options["grid_angle"] if options["grid_angle"] != "auto" else plan.grid.angle_deg
    truth = field_truth(path)
    seen = photo_check(truth, mission_photos(tmp_path, truth), altitude, angle)
    assert seen.ok(), seen


# ----------------------------------------------------------------------------
# the check itself


def _rows(text: str) -> list[list[str]]:
    return [line.split("\t") for line in text.splitlines()[1:]]


def _text(rows: list[list[str]]) -> str:
    return "\n".join(["QGC WPL 110"] + ["\t".join([str(k)] + r[1:]) for k, r in enumerate(rows)]) + "\n"


@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    """A per-cell and a compact mission over the field with holes, at 60 m along 30 degrees."""
    out = {}
    for style in ("per-cell", "compact"):
        folder = tmp_path_factory.mktemp(style)
        plan_and_write(EE, folder, altitude_m=60.0, grid_angle=30.0,
                       pattern="lawnmower", waypoints=style, endurance_min=None)
        out[style] = (folder / "mission.waypoints").read_text()
    return out


def _check_text(text: str, tmp_path: Path, truth) -> Seen:
    path = tmp_path / "m.waypoints"
    path.write_text(text)
    return photo_check(truth, read_photos(path, truth), 60.0, 30.0)


@pytest.mark.parametrize("style", ["per-cell", "compact"])
def test_dropping_any_photo_fails_the_check(missions, style, tmp_path):
    # per-cell: each IMAGE_START_CAPTURE left out in turn; compact: each DO_SET_CAM_TRIGG_DIST that shoots
    # where it is given (the first photo of a run, the last, a lone one) told not to (param 3 = 0)
    truth = field_truth(EE)
    rows = _rows(missions[style])
    whole = _check_text(missions[style], tmp_path, truth)
    assert whole.ok(), whole
    shooting = [k for k, r in enumerate(rows) if r[3] == "2000" or (r[3] == "206" and float(r[6]) == 1.0)]
    assert len(shooting) >= (whole.photos if style == "per-cell" else 10)
    for k in shooting:
        if style == "per-cell":
            broken = rows[:k] + rows[k + 1:]
        else:
            broken = [r if j != k else r[:6] + ["0.000000"] + r[7:] for j, r in enumerate(rows)]
        seen = _check_text(_text(broken), tmp_path, truth)
        assert seen.photos == whole.photos - 1
        assert not seen.ok(), (k, seen)


def test_half_the_photos_leave_the_field_unseen(missions, tmp_path):
    truth = field_truth(EE)
    path = tmp_path / "m.waypoints"
    path.write_text(missions["per-cell"])
    photos = read_photos(path, truth)
    assert photo_check(truth, photos, 60.0, 30.0).ok()
    half = photo_check(truth, photos[: len(photos) // 2], 60.0, 30.0)
    assert half.uncovered_share > 0.2 and half.missing > 0 and not half.ok()


def test_a_photo_off_its_place_or_a_longer_step_fails_the_check(missions, tmp_path):
    truth = field_truth(EE)
    rows = _rows(missions["per-cell"])
    k = next(j for j, r in enumerate(rows) if r[3] == "16" and rows[j + 1][3] == "2000")
    moved = [r.copy() for r in rows]
    moved[k][8] = f"{float(rows[k][8]) + 0.5 / 111_000:.8f}"  # half a metre north
    assert not _check_text(_text(moved), tmp_path, truth).ok()
    rows = _rows(missions["compact"])
    # the run with the most photos by distance: its step 5 % longer
    def run_length(j: int) -> float:
        wps = [r for r in rows[:j] if r[3] == "16"][-1:] + [r for r in rows[j:] if r[3] == "16"][:1]
        (a, b), (c, d) = ((float(r[8]), float(r[9])) for r in wps)
        return math.hypot(c - a, (d - b) * math.cos(math.radians(a)))

    k = max((j for j, r in enumerate(rows) if r[3] == "206" and float(r[4]) > 0), key=run_length)
    longer = [r if j != k else r[:4] + [f"{float(r[4]) * 1.05:.6f}"] + r[5:] for j, r in enumerate(rows)]
    assert not _check_text(_text(longer), tmp_path, truth).ok()


def test_an_edge_photo_left_out_fails_the_views(missions, tmp_path):
    # the photo beyond the field nearest one of its corners: the field's lattice sites all keep their photos, its
    # footprints still cover the field, but the corner is seen by fewer than five
    truth = field_truth(EE)
    rows = _rows(missions["per-cell"])
    whole = _check_text(missions["per-cell"], tmp_path, truth)
    assert whole.ok() and whole.least_views >= VIEWS
    path = tmp_path / "m.waypoints"
    path.write_text(missions["per-cell"])
    photos = read_photos(path, truth)
    outside = np.flatnonzero(~shapely.contains_xy(truth.m, photos[:, 0], photos[:, 1]))
    assert len(outside) > 0  # the edges need photos beyond them
    corners = np.asarray(truth.m.exterior.coords)
    edge = int(outside[np.argmin([np.hypot(*(corners - photos[k]).T).min() for k in outside])])
    shots = [k for k, r in enumerate(rows) if r[3] == "2000"]
    broken = rows[:shots[edge]] + rows[shots[edge] + 1:]
    seen = _check_text(_text(broken), tmp_path, truth)
    assert seen.photos == whole.photos - 1 and seen.missing == 0 and seen.uncovered_share < 1e-6
    assert seen.least_views < VIEWS and not seen.ok()
