"""aerocover: photo-survey coverage missions for drones over farm fields.

The pipeline follows Valente et al. (2013), "Aerial coverage optimization in
precision agriculture management: a musical harmony inspired approach",
Computers and Electronics in Agriculture 99, 153-159,
doi:10.1016/j.compag.2013.09.008: the field is sampled by a grid of photo
cells, each vehicle gets an area with fixed take-off and landing cells, and a
coverage path visits every cell once with as few and as gentle turns as
possible.
"""

from typing import TYPE_CHECKING

from .errors import AerocoverError as AerocoverError
from .errors import InputError as InputError
from .errors import InvalidPathError as InvalidPathError
from .errors import NoPathError as NoPathError

__version__ = "0.1.0"

#: The module of each public name, imported on first use: numpy, the planners (OR-Tools, SciPy, numba) and the
#: field pipeline (shapely, pyproj, matplotlib) take seconds to load, and ``aerocover --help`` needs none of them.
_LAZY = {
    **dict.fromkeys(("Camera", "Survey", "get_camera", "presets", "survey"), "camera"),
    **dict.fromkeys(("CostBreakdown", "CostModel", "FlightModel", "evaluate", "flight_time"), "cost"),
    **dict.fromkeys(("Field", "read_field"), "field"),
    "plan_fleet_field": "fleet.field",
    "Grid": "grid",
    **dict.fromkeys(("FieldPlan", "plan_field", "summary_text", "write_outputs"), "mission"),
    **dict.fromkeys(("PlanOptions", "TerrainOptions", "Vehicle"), "options"),
    **dict.fromkeys(("Result", "Stop", "available", "solve"), "planners"),
    **dict.fromkeys(("Instance", "Problem", "check_path", "diagnose", "make_problem", "read_instance", "write_instance"),
                    "problem"),
}

if TYPE_CHECKING:  # what the names are, for type checkers and editors; at run time they load on first use
    from .camera import Camera as Camera
    from .camera import Survey as Survey
    from .camera import get_camera as get_camera
    from .camera import presets as presets
    from .camera import survey as survey
    from .cost import CostBreakdown as CostBreakdown
    from .cost import CostModel as CostModel
    from .cost import FlightModel as FlightModel
    from .cost import evaluate as evaluate
    from .cost import flight_time as flight_time
    from .field import Field as Field
    from .field import read_field as read_field
    from .fleet.field import plan_fleet_field as plan_fleet_field
    from .grid import Grid as Grid
    from .mission import FieldPlan as FieldPlan
    from .mission import plan_field as plan_field
    from .mission import summary_text as summary_text
    from .mission import write_outputs as write_outputs
    from .options import PlanOptions as PlanOptions
    from .options import TerrainOptions as TerrainOptions
    from .options import Vehicle as Vehicle
    from .planners import Result as Result
    from .planners import Stop as Stop
    from .planners import available as available
    from .planners import solve as solve
    from .problem import Instance as Instance
    from .problem import Problem as Problem
    from .problem import check_path as check_path
    from .problem import diagnose as diagnose
    from .problem import make_problem as make_problem
    from .problem import read_instance as read_instance
    from .problem import write_instance as write_instance


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value  # looked up once
        return value
    raise AttributeError(f"module 'aerocover' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = sorted(["AerocoverError", "InputError", "InvalidPathError", "NoPathError", *_LAZY])
