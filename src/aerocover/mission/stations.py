"""How DJI's ground stations fly a plan: the summary's ``ground_stations``, for a camera whose drone flies them.

The files themselves are :mod:`.export.dji`'s (DJI Pilot 2, FlightHub 2) and :mod:`.export.litchi`'s (Litchi
Mission Hub); what the summary says of them is here, so that :mod:`.plan` needs no exporter.
"""

from __future__ import annotations

from .model import FRAME_GLOBAL


def describe_dji(plan) -> dict:
    """The summary's ``dji``: the drone, the height mode and its datum, the photos' triggers."""
    drone = plan.survey.camera.drone
    amsl = plan.mission.frame == FRAME_GLOBAL
    geoid = plan.options.get("geoid_height_m")
    if amsl and geoid is not None:
        heights = (f"template EGM96 (the DEM's heights taken as above the EGM96 geoid), wayline WGS84: above the"
                   f" ellipsoid, EGM96 + {geoid:g} m (--geoid-height)")
    elif amsl:
        heights = ("relative to the take-off point (the DEM's heights less the take-off point's): DJI's absolute mode"
                   " is above the WGS84 ellipsoid, and --geoid-height was not given")
    else:
        heights = "relative to the take-off point" + (", each waypoint's from the DEM" if plan.mission.follows_terrain else "")
    return {
        "drone": drone.label,
        "drone_enum": list(drone.wpml_drone),
        "payload_enum": drone.wpml_payload,
        "image_format": drone.lens,
        "heights": heights,
        "heading": ("followWayline" if plan.mission.heading_deg is None else
                    "smoothTransition to the grid's bearing at every waypoint (whole degrees)"
                    if plan.mission.headings_deg is None else
                    "smoothTransition at every waypoint to the bearing of the grid it photographs (whole degrees),"
                    " turned on the transits between parcels"),
        "photos": "reachPoint takePhoto at each photographed waypoint" if plan.mission.style == "per-cell" else
                  "multipleDistance takePhoto over each run (from where the MAVLink mission starts its distance trigger to"
                  " where it stops it), and reachPoint takePhoto at each run's last photo and each lone one",
        "files": "mission.kmz" if len(plan.sorties) == 1 else [f"sortie{k + 1}/mission.kmz" for k in range(len(plan.sorties))],
    }


def describe_litchi(plan) -> dict:
    """The summary's ``litchi``: what to set in Mission Hub, and how the photos are taken."""
    return {
        "altitudes": "above the take-off point (altitudemode 0)",
        "heading": "the grid's bearing in heading(deg): set Heading Mode Custom" if plan.mission.heading_deg is not None
                   else "along the path: Heading Mode Auto",
        "photos": "a take-photo action at each photographed waypoint" if plan.mission.style == "per-cell" else
                  "photo_distinterval on each leg of a run, a take-photo action at each run's last photo and each lone one",
        "mission_hub": "set Finish Action and the cruising speed after the import (the CSV holds waypoints only)",
        "files": "mission.litchi.csv" if len(plan.sorties) == 1 else
                 [f"sortie{k + 1}/mission.litchi.csv" for k in range(len(plan.sorties))],
    }
