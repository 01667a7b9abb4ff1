"""``map.png``: the field, its holes, the cells, the flight path and its turns.

Drawn with matplotlib's Agg backend (no display, no internet tiles), in
metres of the field's UTM zone relative to its centroid, equal aspect, with
a scale bar and the legend outside the plot.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .pipeline import FieldPlan


def _nice(length: float) -> float:
    """A round length near a fifth of ``length`` for the scale bar."""
    target = length / 5
    exp = 10 ** np.floor(np.log10(target))
    for m in (1, 2, 5, 10):
        if m * exp >= target:
            return float(m * exp)
    return float(10 * exp)


def metric_axes(ax) -> None:
    """Equal-aspect axes in metres about the field centroid, with a scale bar."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("east of the field centroid, m")
    ax.set_ylabel("north of the field centroid, m")
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    bar = _nice(x1 - x0)
    bx, by = x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0)
    ax.plot([bx, bx + bar], [by, by], color="black", lw=3, solid_capstyle="butt")
    ax.text(bx + bar / 2, by + 0.015 * (y1 - y0), f"{bar:g} m", ha="center", va="bottom", fontsize=8)


def save_map(plan: "FieldPlan", path: str | Path, dpi: int = 120) -> None:
    """Draw the plan to ``path`` (PNG)."""
    # a bare Figure renders with the Agg canvas and leaves pyplot's backend of the caller alone
    import shapely
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as MplPolygon

    fg, field = plan.grid, plan.field
    c0 = np.array(field.utm.centroid.coords[0])
    fig = Figure(figsize=(9, 6.5), dpi=dpi)
    ax = fig.add_axes([0.08, 0.08, 0.62, 0.84])
    for k, poly in enumerate(field.polygons):
        ax.add_patch(MplPolygon(np.asarray(poly.exterior.coords) - c0, closed=True, fc="#d9efd2", ec="#2e7d32", lw=1.5,
                                label="field" if k == 0 else None))
    hole_label = "hole (overflown, no photos needed)" if plan.options.get("holes") == "overfly" else "no-fly hole"
    for k, hole in enumerate(field.holes):
        ax.add_patch(MplPolygon(np.asarray(hole.exterior.coords) - c0, closed=True, fc="white", ec="#b71c1c", lw=1.2,
                                hatch="///", label=hole_label if k == 0 else None))
    # one collection for all cells: thousands of separate lines would be slow to draw
    corners = shapely.get_coordinates(fg.rectangles()).reshape(fg.n, 5, 2) - c0
    ax.add_collection(PolyCollection(corners, facecolors="none", edgecolors="#9e9e9e", linewidths=0.4, label="photo cell"))
    mission = plan.mission
    pts = plan.waypoints_m - c0
    full = np.vstack([plan.takeoff_m - c0, pts, plan.landing_m - c0])
    ax.plot(full[:2, 0], full[:2, 1], color="#1565c0", lw=1.0, ls="--", label="take-off / landing leg")
    ax.plot(full[-2:, 0], full[-2:, 1], color="#1565c0", lw=1.0, ls="--")
    # one line per connected run of the walk: jumps between parts drawn dotted
    jump = np.flatnonzero(plan.waypoints.jump)
    runs = np.split(np.arange(len(pts)), jump + 1)
    for k, run in enumerate(runs):
        ax.plot(pts[run, 0], pts[run, 1], color="#1565c0", lw=1.4, label="flight path" if k == 0 else None)
    for a, b in zip(jump, jump + 1):
        ax.plot(pts[[a, b], 0], pts[[a, b], 1], color="#1565c0", lw=1.0, ls=":")
    shots = plan.waypoints.shots_xy - c0
    ax.scatter(shots[:, 0], shots[:, 1], s=8, color="#0d47a1", zorder=3, label="photo")
    if plan.waypoints.style == "compact":
        ax.scatter(pts[:, 0], pts[:, 1], s=18, facecolors="none", edgecolors="#1565c0", lw=0.6, zorder=3,
                   label=f"waypoint ({len(pts)})")
    if plan.route.transit:
        over = fg.centres_m[plan.route.cells[~plan.route.photo]] - c0
        ax.scatter(over[:, 0], over[:, 1], s=22, marker="x", color="#ef6c00", zorder=4, label="transit (no photo)")
    around = mission.cells < 0
    if around.any():
        ax.scatter(pts[around, 0], pts[around, 1], s=10, marker="s", color="#757575", zorder=4, label="detour around a hole")
    if len(pts) > 2:
        d = np.diff(pts, axis=0)
        h = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi) > 1e-6
        t = pts[1:-1][turn]
        ax.scatter(t[:, 0], t[:, 1], s=26, facecolors="none", edgecolors="#6a1b9a", lw=0.8, zorder=5,
                   label=f"turn ({int(turn.sum())})")
    ax.scatter(*(plan.takeoff_m - c0), s=90, marker="^", color="#2e7d32", ec="black", zorder=6, label="take-off")
    ax.scatter(*(plan.landing_m - c0), s=90, marker="v", color="#c62828", ec="black", zorder=6, label="landing")
    metric_axes(ax)
    s = plan.summary()
    ax.set_title(
        f"{field.name}: {fg.n} cells, {s['route']['photos']} photos, {s['route']['transit_cells']} transit; "
        f"{s['mission']['flight_time_s'] / 60:.1f} min at {plan.mission.speed_m_s:g} m/s",
        fontsize=9,
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.savefig(str(path), format="png")
