"""A picture of a planned fleet: one colour per vehicle, its area and its path."""

from __future__ import annotations

import os

import numpy as np

from ..io import png_metadata, write_with_atomic
from .plan import FleetResult

#: Colour per vehicle (colour-blind-safe Okabe-Ito order, then tab10).
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")


def vehicle_colour(k: int) -> str:
    """Colour of vehicle ``k`` (from 0)."""
    return COLOURS[k % len(COLOURS)]


def draw_fleet(ax, result: FleetResult, xy: np.ndarray | None = None) -> None:
    """Draw areas, paths, take-off and landing of every vehicle on ``ax``.

    ``xy`` gives the ``(n, 2)`` position of every cell of the fleet's grid
    (metres at field level); by default columns to the east and rows to the
    south, one unit per cell.
    """
    grid = result.fleet.grid
    size = 90.0
    if xy is None:
        xy = np.column_stack((grid.cell_rc[:, 1], -grid.cell_rc[:, 0])).astype(float)
        # squares about as wide as a cell on an 8-inch figure (marker size is in points squared)
        span = np.ptp(grid.cell_rc, axis=0) + 1
        size = (0.7 * 400.0 / max(span[1], span[0] * 4 / 3)) ** 2
    for p in result.vehicles:
        colour = vehicle_colour(p.index)
        pts = xy[p.cells]
        ax.scatter(pts[:, 0], pts[:, 1], s=size, marker="s", color=colour, alpha=0.25, linewidths=0)
        line = xy[p.path_cells]
        label = f"{p.name}: {len(p.cells)} cells, {p.result.cost.turns} turns, {p.time_s:.0f} s"
        ax.plot(line[:, 0], line[:, 1], "-", color=colour, lw=1.8, label=label)
        ax.plot(*line[0], marker="^", color=colour, ms=10, mec="black")
        ax.plot(*line[-1], marker="v", color=colour, ms=10, mec="black")
    ax.set_aspect("equal")


def save_fleet_plot(result: FleetResult, path: str | os.PathLike, xy: np.ndarray | None = None, title: str = "") -> None:
    """Write a PNG of :func:`draw_fleet` atomically; legend outside the plot.

    A bare :class:`matplotlib.figure.Figure` draws with the Agg canvas: no
    display and no global backend switch.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6))
    ax = fig.add_subplot()
    draw_fleet(ax, result, xy)
    ax.set_title(title or f"{result.fleet.name}: makespan {result.makespan_s:.1f} s")
    ax.plot([], [], "^", color="grey", mec="black", label="take-off")
    ax.plot([], [], "v", color="grey", mec="black", label="landing")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    if xy is None:
        ax.set_xticks([])
        ax.set_yticks([])
    write_with_atomic(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png", metadata=png_metadata(), bbox_inches="tight"))


def vehicle_label(plan, k: int, sched: dict | None) -> str:
    """The legend's line of vehicle ``k``: its cells, its turns as flown (as the summary counts them), its minutes.

    ``sched`` is the fleet summary's ``schedule`` (``None`` unscheduled).
    """
    from ..mission.waypoints import flown_turns

    p = plan.plans[k]
    when = f", starts {sched['vehicles'][k]['start_s']:.0f} s" if sched is not None else ""
    return (f"{plan.names[k]}: {p.grid.n} cells, {flown_turns(p.waypoints.xy)[0]} turns,"
            f" {p.mission_time_s() / 60:.1f} min{when}")


def save_fleet_map(plan, path: str | os.PathLike, dpi: int = 120) -> None:
    """``map.png`` of a field fleet: the field and holes, every vehicle's cells and flight in its colour.

    Metres of the field's UTM zone relative to its centroid, equal aspect, a
    scale bar, the legend (one line per vehicle with its cells and time)
    outside the plot. ``plan`` is a :class:`~aerocover.fleet.field.FleetFieldPlan`.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as MplPolygon

    from ..mission.export.map import metric_axes

    field = plan.field
    c0 = np.array(field.utm.centroid.coords[0])
    fig = Figure(figsize=(9.5, 6.5), dpi=dpi)
    ax = fig.add_axes([0.08, 0.08, 0.6, 0.84])
    for k, poly in enumerate(field.polygons):
        ax.add_patch(MplPolygon(np.asarray(poly.exterior.coords) - c0, closed=True, fc="#f4f4f4", ec="#2e7d32", lw=1.5,
                                label="field" if k == 0 else None))
    for k, hole in enumerate(field.holes):
        ax.add_patch(MplPolygon(np.asarray(hole.exterior.coords) - c0, closed=True, fc="white", ec="#b71c1c", lw=1.2,
                                hatch="///", label="no-fly hole" if k == 0 else None))
    sched = plan.summary()["fleet"]["schedule"] if plan.schedule is not None else None
    for k, p in enumerate(plan.plans):
        colour = vehicle_colour(k)
        for r in p.grid.rectangles():
            xy = np.asarray(r.exterior.coords) - c0
            ax.add_patch(MplPolygon(xy, closed=True, fc=colour, ec="none", alpha=0.18))
        pts = p.grid.centres_m[p.route.cells] - c0
        full = np.vstack([p.takeoff_m - c0, pts, p.landing_m - c0])
        ax.plot(full[1:-1, 0], full[1:-1, 1], color=colour, lw=1.5, label=vehicle_label(plan, k, sched))
        ax.plot(full[:2, 0], full[:2, 1], color=colour, lw=1.0, ls="--")
        ax.plot(full[-2:, 0], full[-2:, 1], color=colour, lw=1.0, ls="--")
        shot = p.route.photo
        if (~shot).any():
            ax.scatter(pts[~shot, 0], pts[~shot, 1], s=22, marker="x", color=colour, zorder=4)
        ax.scatter(*(p.takeoff_m - c0), s=90, marker="^", color=colour, ec="black", zorder=6)
        ax.scatter(*(p.landing_m - c0), s=90, marker="v", color=colour, ec="black", zorder=6)
    ax.scatter([], [], s=90, marker="^", color="grey", ec="black", label="take-off")
    ax.scatter([], [], s=90, marker="v", color="grey", ec="black", label="landing")
    ax.plot([], [], color="grey", lw=1.0, ls="--", label="take-off / landing leg")
    if any((~p.route.photo).any() for p in plan.plans):
        ax.scatter([], [], s=22, marker="x", color="grey", label="transit (no photo)")
    metric_axes(ax)
    ax.set_title(
        f"{field.name}: {plan.grid.n} cells, {len(plan.plans)} vehicles; makespan {plan.makespan_s / 60:.1f} min",
        fontsize=9,
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.grid(True, lw=0.3, alpha=0.5)
    if sched is not None:
        fig.text(0.70, 0.08, schedule_text(sched), fontsize=7, va="bottom", ha="left", family="monospace")
    fig.savefig(str(path), format="png", metadata=png_metadata())


def schedule_text(sched: dict) -> str:
    """The schedule of a fleet flown at once, for its map: who starts when, at which heights, and what to do."""
    lines = [f"flown at once, {sched['separation_m']:g} m apart (least {sched['least_m']:.1f} m)",
             f"{', '.join(sched['measures']) or 'nothing needed'}: +{sched['separation_cost_s']:.0f} s",
             "arm together, start at once;", "DJI/Litchi: start in this order", "",
             f"{'vehicle':<8}{'start s':>8}{'transit m':>10}{'hold s':>7}"]
    for name in sched["takeoff_order"]:
        v = next(x for x in sched["vehicles"] if x["vehicle"] == name)
        lines.append(f"{name[:8]:<8}{v['start_s']:>8.0f}{v['transit_alt_m']:>10g}{v['landing_hold_s']:>7.0f}")
    return "\n".join(lines)

