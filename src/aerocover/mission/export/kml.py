"""KML 2.2 of a mission: the field with its holes, the flight path, the waypoints.

Written by hand with the standard library: each hole gets its own
``innerBoundaryIs`` as the KML 2.2 schema requires (simplekml puts every
hole in one ``innerBoundaryIs``, and readers then see a single hole).
Coordinates are ``lon,lat,alt`` with 8 decimals; altitudes are relative to
the ground, or, for a mission that follows a DEM, above mean sea level
(``absolute``, the DEM's elevations plus the height), so that a viewer
draws the flight as it climbs and descends.
"""

from __future__ import annotations

from typing import TYPE_CHECKING
from xml.sax.saxutils import escape

import numpy as np
from shapely.geometry import MultiPolygon

from ..waypoints import TERRAIN, TRANSIT

if TYPE_CHECKING:
    from ..plan import FieldPlan


def _coords(points, alt=None) -> str:
    if alt is None:
        return " ".join(f"{lon:.8f},{lat:.8f}" for lon, lat in points)
    alts = np.broadcast_to(np.asarray(alt, dtype=float), (len(points),)).tolist()
    return " ".join(f"{lon:.8f},{lat:.8f},{a:.2f}" for (lon, lat), a in zip(points, alts))


def _polygon(poly) -> str:
    out = ["<Polygon><outerBoundaryIs><LinearRing><coordinates>", _coords(poly.exterior.coords), "</coordinates></LinearRing></outerBoundaryIs>"]
    for ring in poly.interiors:
        out += ["<innerBoundaryIs><LinearRing><coordinates>", _coords(ring.coords), "</coordinates></LinearRing></innerBoundaryIs>"]
    out.append("</Polygon>")
    return "".join(out)


def _placemark(name: str, body: str, style: str | None = None, description: str | None = None) -> str:
    s = f"<Placemark><name>{escape(name)}</name>"
    if description:
        s += f"<description>{escape(description)}</description>"
    if style:
        s += f"<styleUrl>#{style}</styleUrl>"
    return s + body + "</Placemark>"


def kml_text(plan: "FieldPlan") -> str:
    """The KML document of a planned mission."""
    field, mission, fg = plan.field, plan.mission, plan.grid
    parts = list(field.lonlat.geoms) if isinstance(field.lonlat, MultiPolygon) else [field.lonlat]
    if len(parts) == 1:
        geom = _polygon(parts[0])
    else:
        geom = "<MultiGeometry>" + "".join(_polygon(p) for p in parts) + "</MultiGeometry>"
    alt = mission.altitude_m
    path = [mission.takeoff] + [tuple(p) for p in mission.lonlat.tolist()] + [mission.landing]
    if mission.follows_terrain:
        mode = "absolute"
        items = mission.items()
        ground = (float(mission.home_alt_m), float(mission.amsl(items[-1].params[6])))  # take-off, landing
        heights = mission.amsl(mission.waypoint_altitudes())
    else:
        mode, ground, heights = "relativeToGround", (0.0, 0.0), np.full(len(mission.lonlat), float(alt))
    line = (
        f"<LineString><tessellate>1</tessellate><altitudeMode>{mode}</altitudeMode><coordinates>"
        + _coords(path[:1], ground[0]) + " " + _coords(path[1:-1], heights) + " " + _coords(path[-1:], ground[1])
        + "</coordinates></LineString>"
    )
    rc = fg.grid.cell_rc
    wps = []
    rows = zip(mission.lonlat.tolist(), mission.cells.tolist(), mission.photo.tolist(), heights.tolist())
    for k, ((lon, lat), cell, shot, z) in enumerate(rows):
        point = f"<Point><altitudeMode>{mode}</altitudeMode><coordinates>{lon:.8f},{lat:.8f},{z:.2f}</coordinates></Point>"
        if cell == TERRAIN:
            wps.append(_placemark(str(k + 1), point, "transit", "added to follow the terrain, no photo"))
        elif cell == TRANSIT:
            wps.append(_placemark(str(k + 1), point, "transit", "to or from the transit altitude between parcels, no photo"))
        elif cell < 0:
            wps.append(_placemark(str(k + 1), point, "transit", "detour around a no-fly hole, no photo"))
        else:
            what = "photo" if shot else "transit, no photo"
            wps.append(_placemark(str(k + 1), point, "photo" if shot else "transit", f"cell {rc[cell].tolist()}, {what}"))
    ends = []
    for name, (lon, lat), z in (("take-off", mission.takeoff, ground[0]), ("landing", mission.landing, ground[1])):
        where = f"{lon:.8f},{lat:.8f},0" if mode != "absolute" else f"{lon:.8f},{lat:.8f},{z:.2f}"
        body = f"<Point><coordinates>{where}</coordinates></Point>" if mode != "absolute" else \
            f"<Point><altitudeMode>absolute</altitudeMode><coordinates>{where}</coordinates></Point>"
        ends.append(_placemark(name, body, "end"))
    styles = (
        '<Style id="field"><LineStyle><color>ff1e8c1e</color><width>2</width></LineStyle><PolyStyle><color>401e8c1e</color></PolyStyle></Style>'
        '<Style id="path"><LineStyle><color>ff0000d0</color><width>2</width></LineStyle></Style>'
        '<Style id="photo"><IconStyle><scale>0.5</scale></IconStyle></Style>'
        '<Style id="transit"><IconStyle><color>ff808080</color><scale>0.4</scale></IconStyle></Style>'
        '<Style id="end"><IconStyle><scale>1.0</scale></IconStyle></Style>'
    )
    doc = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<kml xmlns="http://www.opengis.net/kml/2.2"><Document>',
        f"<name>{escape(field.name)}</name>",
        styles,
        _placemark("field", geom, "field", f"{field.area_ha:.3f} ha, {len(field.holes)} no-fly hole(s)"),
        _placemark("flight path", line, "path", f"{len(mission.cells)} waypoints, {mission.photos} photos at {alt:.1f} m"
                   + (" above the ground" if mission.follows_terrain else "")),
        "<Folder><name>waypoints</name>" + "".join(wps) + "</Folder>",
        "<Folder><name>take-off and landing</name>" + "".join(ends) + "</Folder>",
        "</Document></kml>",
    ]
    return "\n".join(doc) + "\n"
