"""``aerocover solve`` on a fleet instance: split the area, one path per vehicle.

``aerocover solve`` hands over to :func:`run_fleet` when the instance has a
``uavs`` list and no ``--uav K`` picks a single vehicle, through
:func:`aerocover.cli.fleet_runner`. The objective defaults to ``time``:
the fleet is balanced on flight time, so its parts are planned for it too.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..cost import CostModel, make_flight
from ..fleet import fleet_from_instance, plan_fleet
from ..fleet.report import fleet_summary, fleet_text, split_strings
from ..planners import Stop
from ..problem import Instance
from .options import result_json


def run_fleet(args: argparse.Namespace, inst: Instance) -> int:
    """Plan every vehicle of ``inst``; print a table, or with ``--json`` one object."""
    cell_size = (args.cell_size, args.cell_size) if args.cell_size else inst.cell_size
    cost = CostModel(
        objective=args.objective or "time",
        cell_size=cell_size,
        flight=make_flight(args.flight_model, args.speed, args.accel),
    )
    fleet = fleet_from_instance(inst, cost)
    stop = Stop(time_limit=args.time_limit, max_iterations=args.max_iterations, work=args.work)
    result = plan_fleet(fleet, args.planner, rng=args.seed, stop=stop)
    if args.plot:
        from ..fleet.plot import save_fleet_plot

        save_fleet_plot(result, args.plot)
    if args.json:
        out = {"instance": inst.name, "objective": cost.objective, **fleet_summary(result)}
        out["vehicles"] = [
            {**result_json(inst.name, p.result), **summary}
            for p, summary in zip(result.vehicles, out["vehicles"])
        ]
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(fleet_text(result, inst.name))
        if fleet.grid.shape[1] <= 80:
            print("  split:")
            print("\n".join("    " + row for row in split_strings(fleet, result.owner)))
    return 0
