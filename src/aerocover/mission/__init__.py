"""Missions: from a field to the files a ground station flies.

:func:`plan_field` runs the whole pipeline (camera, field, grid, planner,
mission) and returns a :class:`FieldPlan`; :func:`write_outputs` writes its
files atomically:

- ``mission.plan``: QGroundControl plan (:mod:`.qgc`);
- ``mission.waypoints``: QGC WPL 110 text (:mod:`.wpl`);
- ``mission.kml``, ``mission.geojson``, ``waypoints.csv`` (:mod:`.kml`,
  :mod:`.geojson`, :mod:`.table`);
- ``mission.kmz``: DJI's wayline file (WPML) for DJI Pilot 2 and FlightHub 2
  (:mod:`.dji`), and ``mission.litchi.csv``: Litchi Mission Hub's CSV
  (:mod:`.litchi`), for a camera preset whose drone flies them;
- ``map.png`` (:mod:`.mapfig`) and ``summary.json``.

The mission items themselves are built once, in :mod:`.model`.
"""

from .model import Item, Mission
from .pipeline import OUTPUTS, FieldPlan, parse_formats, plan_field, summary_text, write_outputs
from .route import Route, plan_route

__all__ = [
    "OUTPUTS",
    "FieldPlan",
    "Item",
    "Mission",
    "Route",
    "parse_formats",
    "plan_field",
    "plan_route",
    "summary_text",
    "write_outputs",
]
