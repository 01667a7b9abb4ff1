"""Splitting an area among several vehicles and planning each part.

>>> from aerocover.problem import read_instance                    # doctest: +SKIP
>>> fleet = fleet_from_instance(read_instance("vineyard-field.json"))   # doctest: +SKIP
>>> result = plan_fleet(fleet, "exact", rng=0)                      # doctest: +SKIP
>>> [len(v.cells) for v in result.vehicles], round(result.makespan_s, 1)   # doctest: +SKIP

The pipeline: :mod:`.model` (the fleet problem and its checks),
:mod:`.split` (the balanced split and the baselines), :mod:`.plan`
(repair, planning, refinement on real paths, :class:`FleetResult`),
:mod:`.report` and :mod:`.plot` (summaries and the picture).
"""

#: The module of each public name, imported on first use: the split (SciPy's graphs) is wanted only by a fleet.
_LAZY = {
    **dict.fromkeys(("FleetProblem", "Vehicle", "fleet_from_instance", "make_fleet"), "model"),
    **dict.fromkeys(("FleetParams", "FleetResult", "VehiclePlan", "plan_fleet", "sorties_needed"), "plan"),
    **dict.fromkeys(("SplitParams", "balanced_split", "check_split", "sweep_time", "voronoi_split"), "split"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "FleetParams",
    "FleetProblem",
    "FleetResult",
    "SplitParams",
    "Vehicle",
    "VehiclePlan",
    "balanced_split",
    "check_split",
    "fleet_from_instance",
    "make_fleet",
    "plan_fleet",
    "sorties_needed",
    "sweep_time",
    "voronoi_split",
]
