"""aerocover: photo-survey coverage missions for drones over farm fields.

The pipeline follows Valente et al. (2013), "Aerial coverage optimization in
precision agriculture management: a musical harmony inspired approach",
Computers and Electronics in Agriculture 99, 153-159,
doi:10.1016/j.compag.2013.09.008: the field is sampled by a grid of photo
cells, each vehicle gets an area with fixed take-off and landing cells, and a
coverage path visits every cell once with as few and as gentle turns as
possible.
"""

from .errors import AerocoverError, InputError, InvalidPathError, NoPathError

__version__ = "0.1.0"

#: The module of each public name, imported on first use: numpy, the planners (OR-Tools, SciPy, numba) and the
#: field pipeline (shapely, pyproj, matplotlib) take seconds to load, and ``aerocover --help`` needs none of them.
_LAZY = {
    **dict.fromkeys(("CostBreakdown", "CostModel", "FlightModel", "evaluate", "flight_time"), "cost"),
    "Grid": "grid",
    **dict.fromkeys(("Result", "Stop", "available", "solve"), "planners"),
    **dict.fromkeys(("Instance", "Problem", "check_path", "diagnose", "make_problem", "read_instance", "write_instance"),
                    "problem"),
    **dict.fromkeys(("plan_field", "write_outputs"), "mission"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'aerocover' has no attribute {name!r}")

__all__ = [
    "AerocoverError",
    "CostBreakdown",
    "CostModel",
    "FlightModel",
    "Grid",
    "InputError",
    "Instance",
    "InvalidPathError",
    "NoPathError",
    "Problem",
    "Result",
    "Stop",
    "available",
    "check_path",
    "diagnose",
    "evaluate",
    "flight_time",
    "make_problem",
    "plan_field",
    "read_instance",
    "solve",
    "write_instance",
    "write_outputs",
]
