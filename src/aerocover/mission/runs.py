"""The photo runs of a mission as DJI's ground stations shoot them: what :mod:`.dji` and :mod:`.litchi` share.

A MAVLink mission (:mod:`.model`) starts its distance trigger at a
waypoint (``RUN_START``, with a first photo there, or ``RUN_RESUME``,
whose first photo an earlier sortie took) and stops it at a later one
(``RUN_END``, with one last photo, or a ``RUN_START`` that takes that photo
and goes on with the next run round a corner). DJI's wayline files and
Litchi's CSV shoot "every ``d`` metres from this point": their first photo
is where the interval starts, and whether one falls exactly on the point
where it ends is a matter of rounding. So that every photo is taken once:

- a resumed run starts its interval one step on, at the point where the
  whole mission takes its next photo (a point added to the flight there, on
  the straight line it flies anyway);
- where a run ends with a photo of its own, that photo is taken by a
  take-photo action on arrival, and the interval is stretched a little so
  that its next photo would fall :data:`END_MARGIN_M` beyond the end
  (``n`` intervals of ``(L + END_MARGIN_M) / n`` over a run of length
  ``L = n d``; each photo moves at most that far from its cell's centre);
- where a run ends at a corner that starts the next one, the next
  interval's first photo is the corner's.

Distances are geodesic on the WGS84 ellipsoid (:class:`pyproj.Geod`),
what the aircraft measures on the ground; heights are interpolated along
each leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .waypoints import NONE, RUN_END, RUN_RESUME, RUN_START, SHOT

#: Metres beyond the end of a run at which the stretched interval's next photo would fall: never taken twice.
END_MARGIN_M = 0.25

#: Metres within which an added point is an existing one.
_SAME_M = 0.01


@dataclass(frozen=True)
class Run:
    """A straight run of photos by distance, between two points of a :class:`Path`.

    Attributes
    ----------
    start, end : int
        Points of the path where the interval starts (with its first photo) and ends.
    interval_m : float
        Metres between photos as the file gives them (stretched, see the module).
    photos : int
        Photos the interval takes: at ``start`` and every ``interval_m`` after, before ``end``.
    end_photo : bool
        Whether ``end`` takes a photo of its own on arrival (the run's last).
    """

    start: int
    end: int
    interval_m: float
    photos: int
    end_photo: bool


@dataclass(frozen=True, eq=False)
class Path:
    """The points a DJI wayline or a Litchi mission flies: the mission's waypoints, the points added where an
    interval starts inside a leg (a resumed run; with ``restart``, a run going on across a point off its step),
    and the one above the landing point.

    Attributes
    ----------
    lonlat : (n, 2) array
    height_m : (n,) array
        Height above the take-off point.
    source : (n,) int array
        The mission's waypoint at each point, -1 for an added one and the landing point's.
    shots : (n,) bool array
        Points that take a photo on arrival (a lone photo, a run's last, per-cell photos).
    runs : tuple of Run
    """

    lonlat: np.ndarray
    height_m: np.ndarray
    source: np.ndarray
    shots: np.ndarray
    runs: tuple[Run, ...]

    def __len__(self) -> int:
        return len(self.lonlat)

    @property
    def photos(self) -> int:
        return int(self.shots.sum()) + sum(r.photos for r in self.runs)


def _geod():
    import pyproj

    return pyproj.Geod(ellps="WGS84")


def leg_lengths(lonlat: np.ndarray) -> np.ndarray:
    """Geodesic length of each leg of a lon/lat polyline, metres."""
    p = np.asarray(lonlat, dtype=float)
    if len(p) < 2:
        return np.zeros(0)
    _, _, d = _geod().inv(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1])
    return np.asarray(d, dtype=float)


def heights_above_takeoff(mission) -> tuple[np.ndarray, float]:
    """Each waypoint's height above the take-off point, and that of the approach above the landing point.

    The mission's altitudes are relative to the take-off point (frame 3)
    or above mean sea level (frame 0, a mission that follows a DEM); then
    the take-off point's elevation (``home_alt_m``) is taken off.
    """
    from .model import FRAME_GLOBAL

    shift = float(mission.home_alt_m) if mission.frame == FRAME_GLOBAL else 0.0
    z = mission.waypoint_altitudes() - shift
    above = float(mission.altitude_m) if mission.approach_alt_m is None else float(mission.approach_alt_m) - shift
    return z, above


def mission_path(mission, *, restart: bool = False, landing: bool = True) -> Path:
    """The points to fly and the photos to take for ``mission``, as interval-shooting ground stations need them.

    ``restart``: the interval starts again at every point (Litchi's
    ``photo_distinterval`` holds for one leg), so that a run that goes on
    across a point off its step (one added to follow the terrain) needs
    a point added at its next photo; without, one interval spans the run
    (DJI's ``multipleDistance`` group from one waypoint to another).
    ``landing``: end with a point above the landing point (both DJI's files and Litchi's do).
    """
    z, above = heights_above_takeoff(mission)
    action = np.asarray(mission.action)
    step = np.asarray(mission.step_m, dtype=float)
    pts = [tuple(p) for p in np.asarray(mission.lonlat, dtype=float).tolist()]
    hs = [float(v) for v in z]
    src = list(range(len(pts)))
    if landing:
        pts.append(tuple(float(v) for v in mission.landing))
        hs.append(above)
        src.append(-1)
    shots = [bool(a in (SHOT, RUN_END)) for a in action.tolist()] + ([False] if landing else [])
    legs = leg_lengths(np.array(pts))
    gone = np.concatenate(([0.0], np.cumsum(legs)))  # distance flown to each point

    # the runs in the mission's waypoints: (start, end, step, resumed); a run left open ends at the last waypoint
    spans, open_at = [], None
    for k, a in enumerate(action.tolist()):
        if a == NONE:
            continue
        if open_at is not None:
            spans.append((open_at[0], k, open_at[1], open_at[2]))
            open_at = None
        if a in (RUN_START, RUN_RESUME):
            open_at = (k, float(step[k]), a == RUN_RESUME)
    if open_at is not None:
        spans.append((open_at[0], len(action) - 1, open_at[1], open_at[2]))

    # each run's intervals: (first photo's distance from the start of the flight, the point it ends at, photos)
    segments = []  # (distance where the interval starts, end point index, photos, step)
    for s0, e, d, resumed in spans:
        L = gone[e] - gone[s0]
        n = int(round(L / d)) if d > 0 else 0  # photos of the run before its end point
        at = [gone[s0] + j * d for j in range(1 if resumed else 0, n)]
        if not at:
            continue
        if not restart:
            segments.append((at[0], e, len(at), d))
            continue
        for i in range(s0, e):  # one interval per leg that has a photo on it
            here = [t for t in at if gone[i] - _SAME_M <= t < gone[i + 1] - _SAME_M]
            if here:
                segments.append((here[0], i + 1, len(here), d))

    # the points added where an interval starts inside a leg
    geod = _geod()
    added = {}
    for t, _, _, _ in segments:
        i = int(np.searchsorted(gone, t + _SAME_M, side="right")) - 1
        along = t - gone[i]
        if along > _SAME_M and (i + 1 >= len(gone) or gone[i + 1] - t > _SAME_M):
            added[(i, round(along, 6))] = along
    out_pts, out_h, out_src, out_shot = [], [], [], []
    at_point, at_added = {}, {}
    for k in range(len(pts)):
        at_point[k] = len(out_pts)
        out_pts.append(pts[k])
        out_h.append(hs[k])
        out_src.append(src[k])
        out_shot.append(shots[k])
        for key in sorted(x for x in added if x[0] == k):
            along = added[key]
            az, _, _ = geod.inv(pts[k][0], pts[k][1], pts[k + 1][0], pts[k + 1][1])
            lon, lat, _ = geod.fwd(pts[k][0], pts[k][1], az, along)
            f = along / legs[k] if legs[k] > 0 else 0.0
            at_added[key] = len(out_pts)
            out_pts.append((float(lon), float(lat)))
            out_h.append(hs[k] + f * (hs[k + 1] - hs[k]))
            out_src.append(-1)
            out_shot.append(False)

    out_gone = np.concatenate(([0.0], np.cumsum(leg_lengths(np.array(out_pts)))))
    runs = []
    for t, end, n, d in segments:
        i = int(np.searchsorted(gone, t + _SAME_M, side="right")) - 1
        key = (i, round(t - gone[i], 6))
        a = at_added[key] if key in at_added else at_point[i if t - gone[i] <= _SAME_M else i + 1]
        b = at_point[end]
        length = out_gone[b] - out_gone[a]
        # stretched where the next photo would fall on the end point, so that it is never taken there twice
        interval = max(d, (length + END_MARGIN_M) / n)
        runs.append(Run(start=a, end=b, interval_m=float(interval), photos=n, end_photo=bool(out_shot[b])))
    return Path(np.array(out_pts, dtype=float).reshape(-1, 2), np.array(out_h, dtype=float),
                np.array(out_src, dtype=np.int64), np.array(out_shot, dtype=bool), tuple(runs))


def held_headings(mission, path: Path) -> np.ndarray | None:
    """The bearing the camera faces on arrival at each point of ``path`` (degrees in [0, 360)), ``None`` along the track.

    A mission held on one grid's bearing faces it everywhere. A tour's
    (:attr:`~.model.Mission.headings_deg`, a bearing per waypoint, held on
    the leg that leaves it) faces, at each point, the bearing of the leg it
    arrives by: a parcel's last photo still faces its own grid, and the
    turn to the next parcel's bearing is flown on the transit after it,
    where no photo is taken. Added points face their leg's bearing.
    """
    if mission.heading_deg is None:
        return None
    first = float(mission.heading_deg) % 360.0
    if getattr(mission, "headings_deg", None) is None:
        return np.full(len(path), first)
    after = np.asarray(mission.headings_deg, dtype=float) % 360.0
    out = np.empty(len(path))
    held = first
    for i, s in enumerate(path.source.tolist()):
        out[i] = held
        if s >= 0:
            held = float(after[s])
    return out


def collinear(lonlat: np.ndarray, tol: float = 1e-4) -> np.ndarray:
    """For each point of a lon/lat polyline, whether the path goes straight on through it (the ends: never).

    Headings compared by their geodesic azimuths: straight on where the leg
    out keeps the leg in's bearing within ``tol`` radians.
    """
    p = np.asarray(lonlat, dtype=float)
    out = np.zeros(len(p), dtype=bool)
    if len(p) < 3:
        return out
    g = _geod()
    _, back_in, L_in = g.inv(p[:-2, 0], p[:-2, 1], p[1:-1, 0], p[1:-1, 1])
    fwd_out, _, L_out = g.inv(p[1:-1, 0], p[1:-1, 1], p[2:, 0], p[2:, 1])
    heading_in = (np.asarray(back_in) + 180.0) % 360.0  # the bearing on arrival at the middle point
    turn = (np.asarray(fwd_out) - heading_in + 180.0) % 360.0 - 180.0
    ok = (np.asarray(L_in) > _SAME_M) & (np.asarray(L_out) > _SAME_M)
    out[1:-1] = ok & (np.abs(np.radians(turn)) <= tol)
    return out


def wrap180(deg: float) -> float:
    """An angle in degrees as [-180, 180)."""
    return (float(deg) + 180.0) % 360.0 - 180.0


def bearings(lonlat: np.ndarray) -> np.ndarray:
    """The bearing from true north of the leg out of each point (the last: the leg into it), degrees in [0, 360)."""
    p = np.asarray(lonlat, dtype=float)
    if len(p) < 2:
        return np.zeros(len(p))
    az, _, _ = _geod().inv(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1])
    az = np.asarray(az, dtype=float) % 360.0
    return np.concatenate([az, az[-1:]])
