"""Detours around no-fly holes that fall between two waypoints.

A hole smaller than a photo cell holds no cell centre, so no waypoint lies
in it, but the straight leg between two neighbouring cells (or the take-off
and landing legs) may still pass over it. :func:`detour` replaces such a leg
by the shorter way around the hole's smallest enclosing rectangle, grown
by a margin: the rectangle contains the hole, so the new legs, which run
along its edges, stay out of it, and a detour adds at most six waypoints
(where it meets the rectangle and its corners). Detour points are transit
waypoints (no photo).

>>> from shapely.geometry import LineString, box
>>> hole = box(4, -1, 6, 2)
>>> pts = detour(np.array([0.0, 0.0]), np.array([10.0, 0.0]), [hole], margin=1.0)
>>> np.round(pts, 3).tolist()
[[3.0, 0.0], [3.0, -2.0], [7.0, -2.0], [7.0, 0.0]]
>>> LineString([(0, 0), *pts, (10, 0)]).intersects(hole)
False
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

#: Metres kept between a detour and the hole.
MARGIN_M = 3.0


def _box(geom, margin: float, hull: bool = False) -> Polygon:
    # mitred joins keep a rectangle a rectangle
    base = shapely.convex_hull(geom) if hull else shapely.oriented_envelope(geom)
    return base.buffer(margin, join_style="mitre")


def _zones(holes, margin: float, hull: bool = False) -> list[Polygon]:
    """Enclosing rectangles (or hulls) of the holes grown by ``margin``; overlapping ones merged.

    Overlaps are found with a spatial index (shapely's STRtree) and merged a
    group at a time, until none is left: with hundreds of holes this takes
    a few passes, not a pass per pair.
    """
    zones = [_box(h, margin, hull) for h in holes]
    while len(zones) > 1:
        tree = shapely.STRtree(zones)
        a, b = tree.query(zones, predicate="intersects")
        keep = a < b
        a, b = a[keep], b[keep]
        if len(a) == 0:
            break
        parent = list(range(len(zones)))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for i, j in zip(a.tolist(), b.tolist()):
            ri, rj = root(i), root(j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
        groups: dict[int, list[int]] = {}
        for i in range(len(zones)):
            groups.setdefault(root(i), []).append(i)
        zones = [zones[g[0]] if len(g) == 1 else _box(shapely.union_all([zones[i] for i in g]), 0.0, hull)
                 for _, g in sorted(groups.items())]
    return zones


class Zones:
    """The no-fly zones of :func:`detour` at each margin it tries, merged once and indexed, for many legs.

    :meth:`of` gives the same object for the same holes, so that the routes
    a plan compares and the sorties it cuts share the zones, and the
    detours of the legs they have in common (``legs``).
    """

    _made: "dict[tuple, Zones]" = {}

    def __init__(self, holes, margin: float = MARGIN_M):
        self.holes = list(holes)
        self.margin = margin
        self._sets: dict[tuple[bool, float], tuple[list[Polygon], shapely.STRtree]] = {}
        self.legs: dict[tuple, list[np.ndarray]] = {}

    @classmethod
    def of(cls, holes, margin: float = MARGIN_M) -> "Zones":
        """The :class:`Zones` of these holes (by their geometry), made once; the last few are kept."""
        holes = list(holes)
        key = (margin, hash(tuple(shapely.to_wkb(holes).tolist())) if holes else 0, len(holes))
        if key not in cls._made:
            if len(cls._made) >= 8:
                cls._made.pop(next(iter(cls._made)))
            cls._made[key] = cls(holes, margin)
        return cls._made[key]

    @property
    def union(self):
        """Every hole grown by the margin, as one prepared geometry: whether a leg comes near any."""
        if "union" not in self.__dict__:
            u = shapely.union_all(self.holes).buffer(self.margin, join_style="mitre")
            shapely.prepare(u)
            self.__dict__["union"] = u
        return self.__dict__["union"]

    def at(self, hull: bool, margin: float) -> tuple[list[Polygon], shapely.STRtree]:
        key = (hull, margin)
        if key not in self._sets:
            zones = _zones(self.holes, margin, hull)
            self._sets[key] = (zones, shapely.STRtree(zones))
        return self._sets[key]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _around(a: np.ndarray, b: np.ndarray, zone: Polygon) -> list[np.ndarray] | None:
    """Points that lead from ``a`` around ``zone`` towards ``b``, or ``None`` if the leg misses it.

    The leg's first and last crossings of the zone's ring, and the shorter
    way round the ring between them, worked out on the ring's coordinates
    (arrays, not a shapely call per vertex: a leg may pass hundreds of holes).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ring = np.asarray(zone.exterior.coords, dtype=float)
    p, q = ring[:-1], ring[1:]
    r, e = b - a, q - p
    denom = _cross(np.broadcast_to(r, e.shape), e)
    ok = np.abs(denom) > 1e-12
    safe = np.where(ok, denom, 1.0)
    t = _cross(p - a, e) / safe  # along the leg
    u = _cross(p - a, np.broadcast_to(r, e.shape)) / safe  # along each ring edge
    hit = ok & (t >= -1e-12) & (t <= 1 + 1e-12) & (u >= -1e-12) & (u <= 1 + 1e-12)
    if hit.sum() < 2:
        return None
    th, uh, edges = t[hit], u[hit], np.flatnonzero(hit)
    k_in, k_out = int(np.argmin(th)), int(np.argmax(th))
    if (th[k_out] - th[k_in]) * float(np.hypot(*r)) <= 1e-6:
        return None  # the leg only touches the zone
    if shapely.contains_xy(zone, a[0], a[1]) or shapely.contains_xy(zone, b[0], b[1]):
        return None  # an end inside the margin (a take-off beside a hole): nothing sensible to go around
    p_in, p_out = a + th[k_in] * r, a + th[k_out] * r
    lengths = np.hypot(*e.T)
    cum = np.concatenate(([0.0], np.cumsum(lengths)))
    total = cum[-1]
    d_in = cum[edges[k_in]] + uh[k_in] * lengths[edges[k_in]]
    d_out = cum[edges[k_out]] + uh[k_out] * lengths[edges[k_out]]
    coords, dist = p, cum[:-1]

    def walk(forward: bool) -> tuple[float, list[np.ndarray]]:
        if forward:
            span = (d_out - d_in) % total
            key = (dist - d_in) % total
        else:
            span = (d_in - d_out) % total
            key = (d_in - dist) % total
        mid = [coords[i] for i in np.argsort(key, kind="stable") if 0 < key[i] < span]
        path = [p_in, *mid, p_out]
        return float(sum(np.hypot(*(q_ - p_)) for p_, q_ in zip(path, path[1:]))), path

    return min(walk(True), walk(False), key=lambda w: w[0])[1]


def detour(a: np.ndarray, b: np.ndarray, holes, margin: float = MARGIN_M, zones: Zones | None = None) -> list[np.ndarray]:
    """Points to insert between ``a`` and ``b`` (metres) so that the legs avoid every hole.

    Where ``a`` or ``b`` lies within the margin of a hole's rectangle (a cell
    centre just beside a hole), smaller margins and then the holes' convex
    hulls are tried; if no zone leaves both ends outside, the leg is kept.
    ``zones`` (:class:`Zones` of the same holes) saves merging them again
    for every leg.
    """
    if zones is None:
        zones = Zones(holes, margin)
    key = (round(float(a[0]), 6), round(float(a[1]), 6), round(float(b[0]), 6), round(float(b[1]), 6))
    if key in zones.legs:
        return [p.copy() for p in zones.legs[key]]
    out = _detour(np.asarray(a, dtype=float), np.asarray(b, dtype=float), zones, margin)
    if len(zones.legs) < 200_000:
        zones.legs[key] = [p.copy() for p in out]
    return out


def _detour(a: np.ndarray, b: np.ndarray, zones: Zones, margin: float) -> list[np.ndarray]:
    ends = shapely.points([a, b])
    for hull, m in ((False, margin), (False, margin / 3), (True, margin / 3), (True, 0.1)):
        found, tree = zones.at(hull, m)
        if len(tree.query(ends, predicate="within")[0]) == 0:
            break
    else:
        return []
    # merged zones are disjoint and convex: the leg crosses each over its own stretch, one after the other, and a
    # way round one ends where the leg leaves it, on the leg, so the others are met as the straight leg meets them
    ways = []
    for k in tree.query(LineString([a, b]), predicate="intersects").tolist():
        way = _around(a, b, found[k])
        if way is not None:
            ways.append((float(np.hypot(*(way[0] - a))), k, way))
    out: list[np.ndarray] = []
    for _, _, way in sorted(ways, key=lambda w: (w[0], w[1])):
        out.extend(way)
    return out


def add_detours(points: np.ndarray, holes, margin: float = MARGIN_M, zones: Zones | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``points`` with detour points inserted; and for each output point the index of its input point or -1.

    ``zones``: the holes' :class:`Zones`, made once for many calls.
    """
    if not holes or len(points) < 2:
        return np.asarray(points, dtype=float), np.arange(len(points))
    zones = zones if zones is not None else Zones.of(holes, margin)
    pts = np.asarray(points, dtype=float)
    legs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    touched = shapely.intersects(zones.union, legs)
    out = [pts[0]]
    source = [0]
    for k in range(len(pts) - 1):
        if touched[k] and np.hypot(*(pts[k + 1] - pts[k])) > 1e-9:
            extra = detour(pts[k], pts[k + 1], holes, margin, zones)
            out.extend(extra)
            source.extend([-1] * len(extra))
        out.append(pts[k + 1])
        source.append(k + 1)
    return np.array(out), np.array(source, dtype=np.int64)
