"""Checks that a boundary is a field in WGS84 lon/lat, with one-line reasons.

What is refused (:class:`~aerocover.errors.InputError`, exit code 2):

- coordinates that are not numbers or are out of range, with a hint when they
  look like projected metres or like latitude and longitude swapped;
- a boundary that spans more than :data:`MAX_EXTENT_M` (a field does not
  span continents: swapped or mixed-up coordinates do), or that lies in the
  sea around lon 0, lat 0 (missing or non-degree coordinates);
- an invalid polygon (self-intersection, ring crossing a hole, ...), with the
  place of the problem in lon/lat; ``repair=True`` applies
  :func:`shapely.make_valid` and keeps the polygonal part instead.
"""

from __future__ import annotations

import re

import numpy as np
import pyproj
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..errors import InputError, OptionError

#: Largest east-west or north-south extent of a field, in metres.
MAX_EXTENT_M = 30_000.0

#: Within this many degrees of lon 0, lat 0 there is only sea (the nearest land,
#: Sao Tome and the coast of Gabon, lies more than 6 degrees east): a field there
#: has zero or small projected coordinates, not lon/lat.
NULL_ISLAND_DEG = 2.0


def check_coordinates(geom, where: str) -> None:
    """Refuse coordinates that are not finite WGS84 lon/lat degrees."""
    xy = shapely.get_coordinates(geom)
    if len(xy) == 0:
        raise InputError(f"{where}: the boundary has no coordinates")
    if not np.isfinite(xy).all():
        raise InputError(f"{where}: the boundary has coordinates that are not finite numbers")
    lon, lat = xy[:, 0], xy[:, 1]
    if (np.abs(xy) > 1000).any():
        k = int(np.argmax((np.abs(xy) > 1000).any(axis=1)))
        raise InputError(
            f"{where}: coordinate ({lon[k]:.1f}, {lat[k]:.1f}) is not lon/lat degrees; it looks like projected metres, give WGS84 lon/lat"
        )
    if (np.abs(lat) > 90).any() or (np.abs(lon) > 180).any():
        bad = (np.abs(lat) > 90) | (np.abs(lon) > 180)
        k = int(np.argmax(bad))
        hint = ""
        if (np.abs(lat) > 90).any() and (np.abs(lon) <= 90).all():
            hint = "; latitude and longitude look swapped (the order is lon, lat)"
        raise InputError(f"{where}: coordinate (lon {lon[k]:.6f}, lat {lat[k]:.6f}) is out of range{hint}")
    if (np.abs(lat) > 84).any() or (lat < -80).any():
        raise InputError(f"{where}: the field lies beyond 84 N or 80 S, outside the UTM zones aerocover plans in")
    west, south, east, north = lon.min(), lat.min(), lon.max(), lat.max()
    if max(abs(west), abs(east)) < NULL_ISLAND_DEG and max(abs(south), abs(north)) < NULL_ISLAND_DEG:
        raise InputError(
            f"{where}: the field lies at lon {lon.mean():.4f}, lat {lat.mean():.4f}, in the open sea of the Gulf of Guinea;"
            " coordinates missing (0, 0) or not in lon/lat degrees?"
        )
    if east - west > 180:
        raise InputError(f"{where}: the boundary crosses the antimeridian or spans the globe (lon {west:.3f} to {east:.3f})")
    geod = pyproj.Geod(ellps="WGS84")
    mid_lat = (south + north) / 2
    _, _, ew = geod.inv(west, mid_lat, east, mid_lat)
    _, _, ns = geod.inv(west, south, west, north)
    extent = max(ew, ns)
    if extent > MAX_EXTENT_M:
        raise InputError(
            f"{where}: the boundary spans {extent / 1000:.0f} km, more than a field's {MAX_EXTENT_M / 1000:.0f} km"
            " (latitude and longitude swapped, or points of different places?)"
        )


_REASON = re.compile(r"^(?P<what>[^\[]+)\[(?P<x>[-0-9.eE+]+) (?P<y>[-0-9.eE+]+)\]")


def invalid_reason(geom) -> str | None:
    """Why a polygon is invalid, with the place in lon/lat, or ``None`` if valid."""
    if shapely.is_valid(geom):
        return None
    reason = shapely.is_valid_reason(geom)
    m = _REASON.match(reason)
    if m:
        what = m.group("what").strip().lower()
        return f"{what} at lon {float(m.group('x')):.7f}, lat {float(m.group('y')):.7f}"
    return reason.lower()


def polygonal(geom) -> Polygon | MultiPolygon | None:
    """The polygonal part of a geometry (``make_valid`` may return collections)."""
    if geom is None or geom.is_empty:
        return None
    if isinstance(geom, (Polygon, MultiPolygon)):
        return geom
    parts: list[Polygon] = []
    for g in getattr(geom, "geoms", []):
        sub = polygonal(g)
        if isinstance(sub, Polygon):
            parts.append(sub)
        elif isinstance(sub, MultiPolygon):
            parts.extend(sub.geoms)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


def check_valid(geom, where: str, *, repair: bool = False) -> tuple[Polygon | MultiPolygon, str | None]:
    """The geometry, valid; with ``repair`` a :func:`shapely.make_valid` of it and what was repaired."""
    reason = invalid_reason(geom)
    if reason is None:
        return geom, None
    if not repair:
        raise OptionError(f"{where}: the boundary is not a valid polygon: {reason}; repair=True applies make_valid", "repair=True")
    fixed = polygonal(shapely.make_valid(geom))
    if fixed is None or fixed.area <= 0:
        raise InputError(f"{where}: the boundary is not a valid polygon ({reason}) and make_valid leaves no area")
    fixed = shapely.orient_polygons(fixed)
    return fixed, reason


def area_ha(geom_m) -> float:
    """Area of a geometry in metres, in hectares."""
    return float(geom_m.area) / 10_000.0

