"""Missions: from a field to the files a ground station flies.

:func:`plan_field` runs the whole pipeline (camera, field, grid, planner,
mission) and returns a :class:`FieldPlan`; :func:`write_outputs` writes its
files atomically:

- ``mission.plan``: QGroundControl plan (:mod:`.export.qgc`);
- ``mission.waypoints``: QGC WPL 110 text (:mod:`.export.wpl`);
- ``mission.kml``, ``mission.geojson``, ``waypoints.csv`` (:mod:`.export.kml`,
  :mod:`.export.geojson`, :mod:`.export.table`);
- ``mission.kmz``: DJI's wayline file (WPML) for DJI Pilot 2 and FlightHub 2
  (:mod:`.export.dji`), and ``mission.litchi.csv``: Litchi Mission Hub's CSV
  (:mod:`.export.litchi`), for a camera preset whose drone flies them;
- ``map.png`` (:mod:`.export.map`) and ``summary.json``.

The stages, in the order the data flows: :mod:`.points` (the inputs
checked), :mod:`.ground` (a DEM followed), :mod:`.choose` (the grid and the
fastest route), :mod:`.assemble` and :mod:`.sorties` (the mission),
:mod:`.plan` (:class:`FieldPlan` and its statistics), :mod:`.export` (the
files), :mod:`.report` (the printed summary); :mod:`.pipeline` runs them.
The mission items themselves are built once, in :mod:`.model`. The
exporters' old paths (``aerocover.mission.qgc``, ...) are the same modules.
"""

from .model import Item, Mission
from ..options import OUTPUTS
from .export.write import parse_formats, write_outputs
from .pipeline import plan_field
from .plan import FieldPlan
from .report import summary_text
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
