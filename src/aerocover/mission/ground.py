"""The ground under a mission, where a DEM is followed: the glue between :mod:`aerocover.terrain` and the mission.

:mod:`aerocover.terrain` reads the DEM and works out the heights along a polyline; here the DEM is read over
wherever the flight may go (:func:`follow_dem`), the waypoints the ground needs are added to a mission's
(:func:`terrain_waypoints`), and the flight is timed with its climbs and descents (:func:`mission_flight`).
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Point

from ..terrain import TOLERANCE_M, TerrainFlight, TerrainFollowing, check_following, read_dem
from .detour import MARGIN_M
from .waypoints import NONE, TERRAIN, Waypoints

if TYPE_CHECKING:
    from ..camera import Survey
    from ..cost import CostModel
    from ..field import Field
    from ..field.gridding import FieldGrid


def follow_dem(dem: str | os.PathLike, fld: Field, surv: Survey, takeoff_m: np.ndarray, landing_m: np.ndarray, *,
               tolerance_m: float = TOLERANCE_M, min_clearance_m: float | None = None,
               frame: str = "relative") -> TerrainFollowing:
    """The DEM read over the whole flight, and the survey's height above its ground (:mod:`aerocover.terrain`).

    The options are checked before the DEM is read. The DEM must cover the
    convex hull of the field, grown by how far a photo cell's centre (half
    a photo's diagonal, for the views at the edges) or a detour may lie
    outside it, and of the take-off and landing points: wherever a leg may
    go.
    """
    check_following(surv.altitude_m, tolerance_m, min_clearance_m, frame)
    # a photo cell beyond the edge (for the views) lies within half a footprint's diagonal of the field
    margin = max(math.hypot(surv.footprint_along_m, surv.footprint_across_m) / 2.0, MARGIN_M) + 1.0
    area = shapely.convex_hull(shapely.union_all([fld.utm.buffer(margin), Point(*takeoff_m), Point(*landing_m)]))
    terrain = read_dem(dem, fld.projection, area, field_m=fld.utm, margin_m=margin,
                       points_m=[("take-off", takeoff_m), ("landing", landing_m)])
    return TerrainFollowing(terrain, surv.altitude_m, tuple(takeoff_m), tolerance_m=tolerance_m,
                            min_clearance_m=min_clearance_m, frame=frame)


def terrain_waypoints(terrain: TerrainFollowing, wps: Waypoints, takeoff_xy, landing_xy) -> Waypoints:
    """``wps`` with the waypoints the ground under them needs (:meth:`~aerocover.terrain.TerrainFollowing.polyline`).

    The legs from the take-off point and to the landing point included;
    added waypoints have cell :data:`~aerocover.mission.waypoints.TERRAIN`
    and no camera action, and a photo run goes on across them (the
    camera shoots by distance, whatever the waypoints).
    """
    pts = np.vstack([np.asarray(takeoff_xy, dtype=float).reshape(1, 2), wps.xy.reshape(-1, 2),
                     np.asarray(landing_xy, dtype=float).reshape(1, 2)])
    flown, source = terrain.polyline(pts)
    flown, source = flown[1:-1], source[1:-1]
    if len(flown) == len(wps):
        return wps
    added = source < 0
    idx = np.where(added, 0, source - 1)
    cells = np.where(added, TERRAIN, wps.cells[idx]).astype(np.int64)
    action = np.where(added, NONE, wps.action[idx]).astype(np.int8)
    step = np.where(added, 0.0, wps.step_m[idx])
    # each new leg belongs to the old leg that starts at the last old waypoint before it
    last_old = np.maximum.accumulate(np.where(added, -1, source - 1))
    k = len(wps)
    jump = np.zeros(max(len(flown) - 1, 0), dtype=bool)
    if len(wps.jump):
        o = last_old[:-1]
        inside = (o >= 0) & (o < k - 1)
        jump[inside] = wps.jump[o[inside]]
    return Waypoints(flown, cells, action, step, jump, wps.shots, wps.shots_xy, wps.style, wps.held)


def mission_flight(cost: CostModel, terrain: TerrainFollowing | None):
    """The flight model that times missions: ``cost.flight``, with the climbs and descents over ``terrain``."""
    return cost.flight if terrain is None else TerrainFlight(cost.flight, terrain)


def flown_altitudes(points_m: np.ndarray, altitudes: np.ndarray, query_m: np.ndarray, tol_m: float = 0.01) -> np.ndarray:
    """Altitude of the straight legs of a flown polyline at points on it, taken in flight order (photos)."""
    pts = np.asarray(points_m, dtype=float)
    z = np.asarray(altitudes, dtype=float)
    a, b = pts[:-1], pts[1:]
    d = b - a
    L2 = np.maximum((d * d).sum(axis=1), 1e-18)
    out = np.empty(len(query_m))
    leg = 0

    def on(i, q):
        f = float(np.clip(((q - a[i]) * d[i]).sum() / L2[i], 0.0, 1.0))
        return float(np.hypot(*(a[i] + f * d[i] - q))), f

    for k, q in enumerate(np.asarray(query_m, dtype=float)):
        i = leg
        while i < len(a) and on(i, q)[0] > tol_m:
            i += 1
        if i == len(a):  # not ahead on the path: the nearest leg
            i = min(range(len(a)), key=lambda j: on(j, q)[0])
        else:
            leg = i
        f = on(i, q)[1]
        out[k] = z[i] + f * (z[i + 1] - z[i])
    return out


def field_ground(terrain: TerrainFollowing, fld: Field, fg: FieldGrid) -> np.ndarray:
    """Ground elevations over the field: at the DEM's nodes inside it and at the cell centres inside it."""
    t = terrain.terrain
    xs, ys = t.node_xy
    X, Y = np.meshgrid(xs, ys)
    shapely.prepare(fld.utm)
    inside = shapely.contains_xy(fld.utm, X, Y) & np.isfinite(t.z)
    cells = fg.centres_m[shapely.contains_xy(fld.utm, fg.centres_m[:, 0], fg.centres_m[:, 1])]
    return np.concatenate([t.z[inside], terrain.ground(cells, "a photo cell") if len(cells) else np.zeros(0)])

