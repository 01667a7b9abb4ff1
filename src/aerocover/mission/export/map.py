"""``map.png``: the field, its holes, the cells, the flight path and its turns, and the views.

Drawn with matplotlib's Agg backend (no display, no internet tiles), in
metres of the field's UTM zone relative to its centroid, equal aspect, with
a scale bar and the legend outside the plot. The field is shaded by how
many photos see each point (:mod:`aerocover.views`), the points seen fewer
times than asked outlined in red. A mission that follows a DEM is drawn
over the ground instead: a hillshade (light from the north-west) with
contour lines, the waypoints added for the terrain marked.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...io import png_metadata
from ..waypoints import DETOUR, TERRAIN, flown_turns

if TYPE_CHECKING:
    from ..plan import FieldPlan



def preload() -> None:
    """Import the parts of matplotlib the map is drawn with (half a second or more), for a thread to do
    while the route is planned: the planners' solvers leave the interpreter free most of that time."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.collections  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import matplotlib.patches  # noqa: F401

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


def contour_step(span: float) -> float:
    """A round contour interval that gives about ten lines over ``span`` metres, at least 0.5 m."""
    return max(_nice(span * 5 / 10), 0.5) if span > 0 else 0.0


def draw_ground(ax, plan: "FieldPlan", c0: np.ndarray) -> None:
    """Hillshade and contours of the DEM under the field and the take-off and landing points."""
    from matplotlib.colors import LightSource

    t = plan.terrain.terrain
    pts = np.vstack([np.asarray(plan.field.utm.bounds).reshape(2, 2), plan.takeoff_m, plan.landing_m])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * float(max(hi - lo)) + 10.0
    xs, ys = t.node_xy
    cols = np.flatnonzero((xs >= lo[0] - pad) & (xs <= hi[0] + pad))
    rows = np.flatnonzero((ys >= lo[1] - pad) & (ys <= hi[1] + pad))
    if len(cols) < 2 or len(rows) < 2:
        return
    z = t.z[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    from matplotlib import colormaps

    filled = np.where(np.isfinite(z), z, np.nanmean(z))
    # elevation in earth colours, shaded by the slopes as a light from the north-west sees them
    rgb = LightSource(azdeg=315, altdeg=45).shade(filled, cmap=colormaps["gist_earth"], blend_mode="soft",
                                                  vert_exag=2.0, dx=t.dx, dy=t.dy,
                                                  vmin=float(np.nanmin(z)) - 0.25 * (float(np.nanmax(z) - np.nanmin(z)) + 1),
                                                  vmax=float(np.nanmax(z)) + 0.25 * (float(np.nanmax(z) - np.nanmin(z)) + 1))
    rgb[~np.isfinite(z), 3] = 0.0  # no ground: nothing drawn
    x, y = xs[cols] - c0[0], ys[rows] - c0[1]
    extent = (x[0] - t.dx / 2, x[-1] + t.dx / 2, y[-1] - t.dy / 2, y[0] + t.dy / 2)
    ax.imshow(rgb, alpha=0.55, extent=extent, origin="upper", zorder=0, interpolation="bilinear")
    span = float(np.nanmax(z) - np.nanmin(z))
    step = contour_step(span)
    if step > 0:
        levels = np.arange(np.floor(np.nanmin(z) / step) * step, np.nanmax(z) + step, step)
        cs = ax.contour(x, y, np.ma.masked_invalid(z), levels=levels, colors="#8d6e63", linewidths=0.5, zorder=1)
        ax.clabel(cs, fontsize=6, fmt="%g m", inline=True)
        ax.plot([], [], color="#8d6e63", lw=0.5, label=f"ground contour ({step:g} m)")


def draw_views(fig, ax, plan: "FieldPlan", c0: np.ndarray) -> None:
    """The field shaded by the photos that see each point, with a colour bar; points seen too few times outlined."""
    from matplotlib import colormaps
    from matplotlib.colors import BoundaryNorm

    samples, counts = plan.view_samples, plan.view_counts
    if samples is None or counts is None or not len(counts):
        return
    grid = np.full(samples.shape, np.nan)
    grid[samples.mask] = counts
    s = samples.spacing_m
    ny, nx = samples.shape
    x0, y0 = samples.origin - c0
    extent = (x0 - s / 2, x0 + (nx - 0.5) * s, y0 - s / 2, y0 + (ny - 0.5) * s)
    top = int(max(counts.max(), 1))
    norm = BoundaryNorm(np.arange(-0.5, top + 1.5), colormaps["YlGnBu"].N)
    im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", extent=extent, cmap="YlGnBu", norm=norm, alpha=0.55,
                   zorder=0.5, interpolation="nearest")
    step = max(1, int(np.ceil((top + 1) / 12)))
    bar = fig.colorbar(im, ax=ax, location="bottom", fraction=0.04, pad=0.09, aspect=40, ticks=np.arange(0, top + 1, step))
    bar.set_label("photos that see each point", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    asked = plan.grid.min_views
    if asked and (counts < asked).any():
        xs = x0 + s * np.arange(nx)
        ys = y0 + s * np.arange(ny)
        ax.contour(xs, ys, np.where(np.isnan(grid), asked, grid), levels=[asked - 0.5], colors="#c62828",
                   linewidths=1.0, zorder=2)
        ax.plot([], [], color="#c62828", lw=1.0, label=f"seen by fewer than {asked} photos")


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
    ground = plan.terrain is not None
    if ground:
        draw_ground(ax, plan, c0)
    views = not ground and plan.view_counts is not None
    if views:
        draw_views(fig, ax, plan, c0)
    # the ground, or the views, show through the field
    fill = (0.851, 0.937, 0.824, 0.35) if ground or views else "#d9efd2"
    for k, poly in enumerate(field.polygons):
        ax.add_patch(MplPolygon(np.asarray(poly.exterior.coords) - c0, closed=True, fc=fill, ec="#2e7d32", lw=1.5,
                                label="field" if k == 0 else None))
    hole_label = "hole (overflown, no photos needed)" if plan.options.get("holes") == "overfly" else "no-fly hole"
    holes = field.holes
    if len(holes) <= 50:
        for k, hole in enumerate(holes):
            ax.add_patch(MplPolygon(np.asarray(hole.exterior.coords) - c0, closed=True, fc="white", ec="#b71c1c", lw=1.2,
                                    hatch="///", label=hole_label if k == 0 else None))
    else:  # hundreds of holes: one collection, unhatched, draws in a moment
        ax.add_collection(PolyCollection([np.asarray(h.exterior.coords) - c0 for h in holes], facecolors="#ffcdd2",
                                         edgecolors="#b71c1c", linewidths=0.6, label=hole_label))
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
    # the mission's own waypoints: a fleet's schedule may add some (a transit height above its first and last)
    x, y = plan.field.projection.forward(mission.lonlat[:, 0], mission.lonlat[:, 1])
    at = np.column_stack([x, y]) - c0
    around = mission.cells == DETOUR
    if around.any():
        ax.scatter(at[around, 0], at[around, 1], s=10, marker="s", color="#757575", zorder=4, label="detour around a hole")
    added = mission.cells == TERRAIN
    if added.any():
        ax.scatter(at[added, 0], at[added, 1], s=16, marker="d", color="#6d4c41", zorder=4,
                   label=f"added for the terrain ({int(added.sum())})")
    if len(pts) > 2:
        d = np.diff(pts, axis=0)
        h = np.arctan2(d[:, 1], d[:, 0])
        turn = np.degrees(np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)) > 1e-4  # as flown_turns counts them
        t = pts[1:-1][turn]
        ax.scatter(t[:, 0], t[:, 1], s=26, facecolors="none", edgecolors="#6a1b9a", lw=0.8, zorder=5,
                   label=f"turn ({flown_turns(plan.waypoints.xy)[0]})")
    ax.scatter(*(plan.takeoff_m - c0), s=90, marker="^", color="#2e7d32", ec="black", zorder=6, label="take-off")
    ax.scatter(*(plan.landing_m - c0), s=90, marker="v", color="#c62828", ec="black", zorder=6, label="landing")
    metric_axes(ax)
    s = plan.summary()
    title = (f"{field.name}: {fg.n} cells, {s['route']['photos']} photos, {s['route']['transit_cells']} transit; "
             f"{s['mission']['flight_time_s'] / 60:.1f} min at {plan.mission.speed_m_s:g} m/s")
    if ground:
        t = s["terrain"]
        title += (f"\nground {t['ground_elevation_m']['min']:.0f}-{t['ground_elevation_m']['max']:.0f} m,"
                  f" photos {t['photo_height_above_ground_m']['min']:.1f}-{t['photo_height_above_ground_m']['max']:.1f} m"
                  f" above it; {t['waypoints_added']} waypoint(s) added for the terrain")
    v = s.get("views")
    if v:
        title += f"\nviews: min {v['min']}, 5th percentile {v['p5']}, median {v['median']}; {100 * v['share_at_least']['5']:.1f} % seen 5 times or more"
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.savefig(str(path), format="png", metadata=png_metadata())
