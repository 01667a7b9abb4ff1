"""The choices and defaults a user is offered, in a module that imports nothing.

The command line builds its parser from these names (the choice lists of
``--objective``, ``--holes``, ``--format``, ... and the defaults their help
quotes) without loading numpy, shapely or the planners, so that
``aerocover --help`` prints at once. The modules that use a name import it
from here: :mod:`aerocover.cost`, :mod:`aerocover.terrain`,
:mod:`aerocover.mission.pipeline` and its stages, :mod:`aerocover.mission.model` and
:mod:`aerocover.mission.waypoints`. The planners' names are in
:data:`aerocover.planners.BUILTIN`.
"""

from __future__ import annotations

#: What a path's cost counts.
OBJECTIVES = ("turns", "weighted", "time")

#: The names of the flight models of :data:`aerocover.cost.FLIGHT_MODELS`, in its order; the first is the default.
FLIGHT_MODEL_NAMES = ("arducopter", "point-mass")

#: Where mission altitudes are measured from: the take-off point's ground, or mean sea level.
FRAMES = ("relative", "amsl")

#: Default tolerance between the flight and the height asked above the ground, metres.
TOLERANCE_M = 5.0

#: The camera command of per-cell waypoints: ``IMAGE_START_CAPTURE`` or ``DO_DIGICAM_CONTROL``.
TRIGGERS = ("image", "digicam")

#: A waypoint where the heading changes, or one at every cell.
STYLES = ("compact", "per-cell")

#: Default limit on the number of cells of a grid.
MAX_CELLS = 5000

#: Photos that must see every point of the field, by default (``--min-views``): five, the usual floor of a
#: reliable photogrammetric reconstruction.
MIN_VIEWS = 5

#: Usable minutes of flight on one battery, by default: a Phantom 4 RTK flies about 30 minutes, and a
#: quarter of it is kept in reserve.
ENDURANCE_MIN = 20.0

#: Mission items an autopilot stores by default: ArduPilot Copter accepts 650 and refuses 651
#: (MAV_MISSION_NO_SPACE, measured in SITL), home included.
MAX_ITEMS = 650

#: How the route is chosen (:func:`aerocover.mission.choose.best_route`) and what is done with the field's holes.
PATTERNS = ("auto", "lawnmower", "planner")
HOLES = ("avoid", "overfly")
#: Which way the camera faces: held on the grid's bearing (``CONDITION_YAW`` items), or along the path (the autopilot's default).
HEADINGS = ("grid", "track")
CELL_RULES = ("photos", "overlap")

#: What ``formats`` may name, and the file each writes.
OUTPUTS = {
    "plan": "mission.plan",
    "waypoints": "mission.waypoints",
    "kml": "mission.kml",
    "geojson": "mission.geojson",
    "csv": "waypoints.csv",
    "png": "map.png",
    "summary": "summary.json",
    # DJI's ground stations: written for a camera preset whose drone flies them (camera.Drone)
    "dji": "mission.kmz",
    "litchi": "mission.litchi.csv",
}

#: The outputs only some drones fly: in ``all`` where the camera preset's drone does (:func:`parse_formats`).
DRONE_OUTPUTS = ("dji", "litchi")
