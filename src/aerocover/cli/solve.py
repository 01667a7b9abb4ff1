"""``aerocover solve``: plan a coverage path on a grid instance file."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError
from ..options import FLIGHT_MODEL_NAMES, OBJECTIVES
from ..planners import available
from . import STARTED, add_verbosity, fleet_runner
from .options import result_json

if TYPE_CHECKING:
    from ..planners import Result


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("solve", help="plan a coverage path on a grid instance (JSON)", description=__doc__)
    p.add_argument("instance", help="instance file in the grid benchmark JSON format")
    p.add_argument("--planner", default="auto", help=f"planner name (one of: {', '.join(available())}; default auto)")
    p.add_argument("--objective", choices=OBJECTIVES, default=None,
                   help="what to minimise (default: time where a cell size is known, else turns)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="seconds the planner may run, at most (default: none; the search ends by its work, so that"
                        " a seed gives the same path on any machine)")
    p.add_argument("--work", type=float, default=None, metavar="W",
                   help="the search's work budget in work-seconds, about seconds of one idle core (CP-SAT's"
                        " deterministic time; default: the planner's for the instance's size)")
    p.add_argument("--max-iterations", type=int, default=None, metavar="N", help="iteration limit (Harmony Search: improvisations)")
    p.add_argument("--cell-size", type=float, default=None, metavar="M", help="cell size in metres for lengths and flight times")
    p.add_argument("--speed", type=float, default=5.0, metavar="M/S", help="cruise speed for flight times (default 5)")
    p.add_argument("--accel", type=float, default=None, metavar="M/S2", help="acceleration for flight times (default: the flight model's)")
    p.add_argument("--flight-model", choices=list(FLIGHT_MODEL_NAMES), default="arducopter",
                   help="flight times: arducopter (fitted to ArduPilot Copter, default) or point-mass (the earlier IRIS+ model)")
    p.add_argument("--waypoints", choices=("compact", "per-cell"), default="compact",
                   help="time a path flown with a waypoint where the heading changes (default) or at every cell")
    p.add_argument("--uav", type=int, default=None, metavar="K", help="plan only vehicle K (from 1) of a fleet instance over its whole grid (default: split the area among all vehicles)")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write a picture of the path")
    p.add_argument("--convergence-plot", default=None, metavar="FILE.png", help="write the convergence of the run")
    p.add_argument("--json", action="store_true", help="print a JSON object on stdout instead of a summary")
    add_verbosity(p)
    p.set_defaults(run=run)


def summary_text(instance_name: str, result: Result, wall: float | None = None) -> str:
    c = result.cost
    angles = ", ".join(f"{v} x {k}" for k, v in c.turns_by_angle.items())
    lines = [
        f"{instance_name}: {len(result.path)} cells, planner {result.planner} (seed {result.seed}), {result.status}",
        f"  turns          {c.turns} ({angles} degrees); lower bound {result.lower_bound}",
        f"  weighted J     {c.weighted:g}",
        f"  length         {c.length:.2f} cells ({c.length_m:.0f} m)",
        f"  flight time    {c.flight_time_s:.1f} s",
        f"  objective      {c.objective} = {c.value:.3f}" + (f" (proven bound {result.bound:.3f})" if result.bound is not None else ""),
        f"  runtime        {result.runtime:.2f} s planning" + (f", {wall:.2f} s in all (reading, compiling, checking)" if wall else ""),
    ]
    if result.message:
        lines.append(f"  note           {result.message}")
    return "\n".join(lines)


def check_pictures(args: argparse.Namespace) -> None:
    """Refuse, before solving, a ``--plot`` or ``--convergence-plot`` that would replace the instance, each other, or a file of the user's."""
    from ..io import check_own_png

    plots = [(flag, path) for flag, path in (("--plot", args.plot), ("--convergence-plot", args.convergence_plot)) if path]
    if len(plots) == 2 and Path(plots[0][1]).resolve() == Path(plots[1][1]).resolve():
        raise InputError(f"--plot and --convergence-plot name the same file {args.plot}; give two names")
    for flag, path in plots:
        check_own_png(path, inputs=[args.instance], flag=flag)


def run(args: argparse.Namespace) -> int:
    from ..cost import CostModel, make_flight
    from ..planners import Stop, solve
    from ..problem import read_instance

    check_pictures(args)
    inst = read_instance(args.instance)
    if args.uav is None and inst.start is None:
        return fleet_runner("solve")(args, inst)
    cell_size = (args.cell_size, args.cell_size) if args.cell_size else inst.cell_size
    if args.cell_size is not None and not args.cell_size > 0:
        raise InputError("--cell-size must be positive metres")
    objective = args.objective or ("time" if cell_size else "turns")
    flight = make_flight(args.flight_model, args.speed, args.accel)
    cost = CostModel(objective=objective, cell_size=cell_size, flight=flight, waypoints=args.waypoints)
    stop = Stop(time_limit=args.time_limit, max_iterations=args.max_iterations, work=args.work)
    uav = None if args.uav is None else args.uav - 1
    problem = inst.problem(cost, uav=uav)
    result = solve(problem, args.planner, rng=args.seed, stop=stop)
    if args.plot or args.convergence_plot:
        from .. import plot

        if args.plot:
            plot.save_path_plot(problem, result, args.plot)
        if args.convergence_plot:
            plot.save_convergence_plot(result, args.convergence_plot)
    if args.json:
        json.dump(dict(result_json(inst.name, result), wall_s=time.perf_counter() - STARTED), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(summary_text(inst.name, result, time.perf_counter() - STARTED))
    return 0
