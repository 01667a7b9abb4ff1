"""From the cell visits of a route to the waypoints a mission flies, and where it photographs.

Two forms of the same flight:

``per-cell``
    A waypoint at every cell visit (and every detour point around a hole),
    a photo command after each photographed one. What cameras that must be
    told to shoot at each point need; it costs the autopilot about a second
    for every waypoint on a closely spaced line (ArduPilot Copter in the
    loop, ``shared/flight``).
``compact`` (the default)
    A waypoint only where the flight changes heading, where a run of photos
    begins or ends, and at the ends of a jump between parts of the grid.
    A straight run of photographed cells is one leg: the camera is started
    at its first cell by distance (``DO_SET_CAM_TRIGG_DIST`` with the run's
    step and an immediate first shot) and stopped at its last with one more
    shot (``DO_SET_CAM_TRIGG_DIST(0, 0, 1)``), as QGroundControl's survey
    does, so the photos still fall on the cell centres. Where the flight
    turns at a photographed cell and goes on photographing, the command that
    starts the next run takes that cell's photo. A photographed cell alone
    on its leg gets one shot. Flown in ArduPilot Copter SITL, stopping a run
    with ``DO_SET_CAM_TRIGG_DIST(0, 0, 0)`` lost the last photo of every run
    (the waypoint is reached about 2 m early); with the shot, 25 of 25
    photos, each within 1.8 m of its cell centre.

Both forms photograph the same cells in the same order (:attr:`Waypoints.shots`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..options import STYLES, WaypointLimit, check_style  # noqa: F401 - by their old path here

#: What a waypoint does with the camera: nothing, one shot, start shooting by distance (with a first shot),
#: stop (with a last shot), or resume shooting by distance without a shot (a sortie that goes on with a run
#: whose first photo an earlier sortie took).
NONE, SHOT, RUN_START, RUN_END, RUN_RESUME = 0, 1, 2, 3, 4

#: The cell of a waypoint that is no cell's visit: a detour point around a no-fly hole, a point added
#: where the ground under a leg departs from it (:mod:`aerocover.terrain`), or a point above a parcel's entry
#: or exit where a tour climbs to or descends from its transit altitude (:mod:`aerocover.tour`).
DETOUR, TERRAIN, TRANSIT = -1, -2, -3

# relative tolerance of "the same heading": grid moves are exact up to rounding of the projection
_COLLINEAR = 1e-6


@dataclass(frozen=True, eq=False)
class Waypoints:
    """The positions between take-off and landing, in flight order, and the camera's actions.

    Attributes
    ----------
    xy : (k, 2) float array
        Metres in the field's UTM zone.
    cells : (k,) int array
        The cell at each waypoint, :data:`DETOUR` (-1) for a detour point around a no-fly hole,
        :data:`TERRAIN` (-2) for one added to follow the ground, :data:`TRANSIT` (-3) for one where a tour
        changes to or from its transit altitude.
    action : (k,) int array
        :data:`NONE`, :data:`SHOT`, :data:`RUN_START`, :data:`RUN_END` or :data:`RUN_RESUME`.
    step_m : (k,) float array
        At a :data:`RUN_START` or :data:`RUN_RESUME`, the distance between the run's photos (0 elsewhere).
    jump : (k - 1,) bool array
        Legs that join two parts of the grid that are not neighbours.
    shots : (m,) int array
        The cells photographed, in the order the photos are taken.
    shots_xy : (m, 2) float array
        Where each photo is taken (the cell centres).
    style : {"compact", "per-cell"}
    held : bool
        Whether the camera's heading is held on the grid's bearing, by a
        ``CONDITION_YAW`` after every waypoint (and one before the first):
        one more mission item each.
    """

    xy: np.ndarray
    cells: np.ndarray
    action: np.ndarray
    step_m: np.ndarray
    jump: np.ndarray
    shots: np.ndarray
    shots_xy: np.ndarray
    style: str
    held: bool = False

    def __len__(self) -> int:
        return len(self.xy)

    @property
    def photo(self) -> np.ndarray:
        """Whether the camera takes a photo at each waypoint."""
        return shoots(self.action)

    @property
    def items(self) -> int:
        """Mission items these waypoints take: one each, one more where the camera acts, one more each where the heading is held."""
        return item_count(self.action, self.held)

    @property
    def detours(self) -> int:
        return int((self.cells == DETOUR).sum())

    @property
    def terrain(self) -> int:
        """Waypoints added to follow the ground."""
        return int((self.cells == TERRAIN).sum())


#: Mission items besides the waypoints': home, take-off, speed, the approach above the landing point, land.
FIXED_ITEMS = 5


def shoots(action: np.ndarray) -> np.ndarray:
    """Whether each camera action takes a photo where it is given (all but :data:`NONE` and :data:`RUN_RESUME`)."""
    action = np.asarray(action)
    return (action != NONE) & (action != RUN_RESUME)


def item_count(action: np.ndarray, held: bool = False) -> int:
    """Items of a mission whose waypoints have these camera actions, home included.

    ``held``: a ``CONDITION_YAW`` after every waypoint and one before the first.
    """
    action = np.asarray(action)
    return FIXED_ITEMS + int(held) + len(action) * (1 + int(held)) + int((action != NONE).sum())




def same_heading(xy: np.ndarray) -> np.ndarray:
    """For each inner point of a polyline, whether the legs into and out of it keep one heading."""
    d = np.diff(xy, axis=0)
    a, b = d[:-1], d[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = (a * b).sum(axis=1)
    scale = np.hypot(*a.T) * np.hypot(*b.T)
    return (np.abs(cross) <= _COLLINEAR * np.maximum(scale, 1e-12)) & (dot > 0)


def flown_turns(xy: np.ndarray) -> tuple[int, dict[int, int]]:
    """The turns of a flown polyline (metres): its inner points where the heading changes, and how many of each size.

    Every route counts its turns this way, the lawnmower's U-turns and the
    detours round holes included (``summary.json``, the printed summary,
    ``batch.csv`` and ``map.png``). A turn's size is its heading change
    rounded to a multiple of 45 degrees (at least 45).

    >>> flown_turns(np.array([[0, 0], [10, 0], [10, 5], [0, 5], [0, 10]], float))
    (3, {90: 3})
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < 3:
        return 0, {}
    d = np.diff(xy, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) < 2:
        return 0, {}
    h = np.arctan2(d[:, 1], d[:, 0])
    change = np.degrees(np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi))
    turned = change[change > 1e-4]
    sizes = np.clip(np.round(turned / 45.0) * 45, 45, 180).astype(int)
    return int(len(turned)), {int(k): int((sizes == k).sum()) for k in sorted(set(sizes.tolist()))}


def photo_runs(xy: np.ndarray, photo: np.ndarray, jump: np.ndarray) -> list[tuple[int, int]]:
    """Maximal ``(first, last)`` visits of photographed cells flown in one straight line, in order.

    Where the flight turns at a photographed cell and goes on photographing,
    the corner cell is the last of one run and the first of the next: its
    one photo is taken by the command that starts the next run.
    """
    k = len(xy)
    straight = np.zeros(k, dtype=bool)
    if k > 2:
        straight[1:-1] = same_heading(xy)
    runs: list[tuple[int, int]] = []
    i = 0
    while i < k:
        if not photo[i]:
            i += 1
            continue
        j = i
        while j + 1 < k and photo[j + 1] and not jump[j] and (j == i or straight[j]):
            j += 1
        runs.append((i, j))
        turns_on = j > i and j + 1 < k and photo[j + 1] and not jump[j]
        i = j if turns_on else j + 1
    return runs


def build(xy: np.ndarray, cells: np.ndarray, photo: np.ndarray, jump: np.ndarray, style: str = "compact",
          held: bool = False) -> Waypoints:
    """The waypoints of a flight given visit by visit.

    Parameters
    ----------
    xy : (k, 2) array
        Every visit and detour point in flight order, metres.
    cells : (k,) int array
        Cell of each visit, -1 for a detour point.
    photo : (k,) bool array
        Visits that photograph their cell.
    jump : (k - 1,) bool array
        Steps between parts of the grid.
    style : {"compact", "per-cell"}
    held : bool
        The heading held on the grid's bearing (:attr:`Waypoints.held`).

    Examples
    --------
    A row of four photos, a step to the next line, two more photos back:
    three legs, four waypoints, each corner starting the next run.

    >>> xy = np.array([[0, 0], [15, 0], [30, 0], [45, 0], [45, 27], [30, 27]], float)
    >>> w = build(xy, np.arange(6), np.ones(6, bool), np.zeros(5, bool))
    >>> w.cells.tolist(), w.action.tolist(), w.step_m.tolist(), w.shots.tolist()
    ([0, 3, 4, 5], [2, 2, 2, 3], [15.0, 27.0, 15.0, 0.0], [0, 1, 2, 3, 4, 5])
    """
    check_style(style)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    cells = np.asarray(cells, dtype=np.int64)
    photo = np.asarray(photo, dtype=bool)
    jump = np.asarray(jump, dtype=bool)
    shots = np.flatnonzero(photo)
    k = len(xy)
    if style == "per-cell":
        action = np.where(photo, SHOT, NONE).astype(np.int8)
        return Waypoints(xy, cells, action, np.zeros(k), jump, cells[shots], xy[shots], style, held)
    action = np.zeros(k, dtype=np.int8)
    step = np.zeros(k)
    keep = np.zeros(k, dtype=bool)
    if k:
        keep[[0, k - 1]] = True
    if k > 2:
        keep[1:-1] = ~same_heading(xy)
    keep[:-1] |= jump
    keep[1:] |= jump
    for i, j in photo_runs(xy, photo, jump):
        keep[[i, j]] = True
        if i == j:
            action[i] = SHOT
        else:
            # a later run that starts at this one's last cell replaces the stop by its start
            action[i], action[j] = RUN_START, RUN_END
            step[i], step[j] = float(np.hypot(*(xy[i + 1] - xy[i]))), 0.0
    idx = np.flatnonzero(keep)
    # a compact leg is a jump where any step inside it was
    leg_of_step = np.searchsorted(idx, np.arange(k - 1), side="right") - 1
    compact_jump = np.zeros(max(len(idx) - 1, 0), dtype=bool)
    if jump.any():
        compact_jump[np.unique(leg_of_step[jump])] = True
    return Waypoints(xy[idx], cells[idx], action[idx], step[idx], compact_jump, cells[shots], xy[shots], style, held)
