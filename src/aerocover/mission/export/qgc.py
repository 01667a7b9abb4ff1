"""QGroundControl ``.plan`` files (JSON; plan version 1, mission version 2).

The layout follows QGroundControl's ``PlanMasterController`` and
``MissionController`` (``fileType: "Plan"``, ``mission.items`` of
``SimpleItem``, ``plannedHomePosition`` as ``[lat, lon, alt]``), with
``geoFence`` and ``rallyPoints`` always present: MAVSDK's
``MissionRaw.import_qgroundcontrol_mission`` rejects a plan without them,
although QGroundControl treats them as optional. Parameters that are "not
set" (NaN, a waypoint's yaw) are written as ``null``, as QGroundControl does.
Positions relative to the take-off point have ``AltitudeMode`` 1, those
above mean sea level (a mission that follows a DEM, ``--altitude-frame
amsl``) 2, QGroundControl's "absolute"; ``plannedHomePosition`` carries the
take-off point's elevation when a DEM gives it.
"""

from __future__ import annotations

import json
import math

from ..model import FRAME_GLOBAL_RELATIVE_ALT, Mission

#: QGroundControl's altitude modes (``QGroundControlQmlGlobal::AltMode``): relative to the take-off point,
#: and absolute (above mean sea level).
ALT_MODE_RELATIVE = 1
ALT_MODE_ABSOLUTE = 2

#: ``MAV_AUTOPILOT_PX4`` and ``MAV_TYPE_QUADROTOR``: what QGroundControl writes for a PX4 multirotor.
FIRMWARE_PX4 = 12
VEHICLE_QUADROTOR = 2


def _num(v: float):
    if isinstance(v, float) and math.isnan(v):
        return None
    return float(v)


def plan_dict(mission: Mission, *, fence: list[list[tuple[float, float]]] | None = None,
              exclusions: list[list[tuple[float, float]]] | None = None) -> dict:
    """The ``.plan`` JSON object; ``fence`` rings (lon, lat) become inclusion polygons, ``exclusions`` exclusion ones."""
    items = []
    for k, it in enumerate(mission.items()):
        d = {
            "type": "SimpleItem",
            "autoContinue": True,
            "command": it.command,
            "doJumpId": k + 1,
            "frame": it.frame,
            "params": [_num(p) for p in it.params],
        }
        if it.is_position:
            d["Altitude"] = float(it.params[6])
            d["AltitudeMode"] = ALT_MODE_RELATIVE if it.frame == FRAME_GLOBAL_RELATIVE_ALT else ALT_MODE_ABSOLUTE
            d["AMSLAltAboveTerrain"] = None
        items.append(d)
    polygons = []
    for ring, inclusion in [(r, True) for r in fence or []] + [(r, False) for r in exclusions or []]:
        pts = list(ring)
        if len(pts) > 1 and pts[0] == pts[-1]:
            pts = pts[:-1]  # QGroundControl's fence polygons are open rings
        polygons.append({"inclusion": inclusion, "polygon": [[lat, lon] for lon, lat in pts], "version": 1})
    lon0, lat0 = mission.takeoff
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "aerocover",
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE_PX4,
            "vehicleType": VEHICLE_QUADROTOR,
            "cruiseSpeed": float(mission.speed_m_s),
            "hoverSpeed": float(mission.speed_m_s),
            "globalPlanAltitudeMode": ALT_MODE_RELATIVE if mission.frame == FRAME_GLOBAL_RELATIVE_ALT else ALT_MODE_ABSOLUTE,
            "plannedHomePosition": [lat0, lon0, float(mission.home_alt_m)],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": polygons},
        "rallyPoints": {"version": 2, "points": []},
    }


def plan_text(mission: Mission, **kw) -> str:
    """The ``.plan`` file's text (coordinates in full double precision)."""
    return json.dumps(plan_dict(mission, **kw), indent=2, allow_nan=False) + "\n"
