"""What the commands share: their options, and how the parsed options become the library's arguments.

``plan``, ``batch`` and ``tour`` survey a field with the same options;
``plan`` with vehicles hands over to :mod:`aerocover.cli.plan_fleet`, and
``solve`` on a fleet instance to :mod:`aerocover.cli.solve_fleet`. Each
takes what it shares from here, so that no command imports another.
"""

from __future__ import annotations

import argparse


def survey_options(args: argparse.Namespace, progress: "Progress | None") -> dict:
    """The keyword arguments a single mission and a fleet share, from the options."""
    return dict(
        camera=args.camera,
        altitude_m=args.altitude,
        gsd_cm=args.gsd,
        front_overlap=args.front_overlap,
        side_overlap=args.side_overlap,
        grid_angle=args.grid_angle,
        speed=args.speed,
        accel=args.accel,
        flight_model=args.flight_model,
        planner=args.planner,
        seed=args.seed,
        time_limit=args.time_limit,
        work=args.work,
        max_cells=args.max_cells,
        allow_high=args.allow_high,
        connectivity=args.connectivity,
        trigger=args.trigger,
        waypoints=args.waypoints,
        max_items=args.max_items,
        pattern=args.pattern,
        holes=args.holes,
        cells=args.cells,
        min_views=args.min_views,
        heading=args.heading,
        endurance_min=args.endurance,
        split_missions=args.split,
        exclude=args.exclude,
        repair=args.repair,
        callback=progress.callback if progress else None,
    )
