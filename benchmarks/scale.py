"""The scaling benchmark of the ``auto`` planner: its targets, several seeds, a plot.

    python benchmarks/scale.py [--instances DIR] [--seeds 3] [--big-seeds 2]
                               [--out docs/benchmarks.md] [--plot docs/scale.png]

Every shared single-vehicle instance runs under the ``turns`` objective
with the time of its target (5 s where the instance file has a proven
optimum, 10 s for the other instances up to 200 cells and for
big-blocks-997, 30 s for big-star-2498, 60 s for big-holes-5001 and
nl-arable-5m, 300 s for nl-arable-3m), less a margin for the lower bound
that :func:`aerocover.planners.solve` computes after the planner
(``T - min(2.5, T / 4)`` seconds of time limit). The lower bound is
:func:`aerocover.bounds.turn_lower_bound` with the take-off and landing cells
given, computed once per instance before the runs and timed apart; the gap
is ``(turns - bound) / turns``. On instances up to
``--compare-cells`` cells the other planners (``harmony``, ``wavefront``,
``boustrophedon``, ``exact``) run once with the same budget, to check that
``auto`` is never worse where they find a path.

Writes (or replaces) the section between ``<!-- scale:begin -->`` and
``<!-- scale:end -->`` of the output file and a plot of runtime and gap
against the number of cells.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from aerocover import CostModel, NoPathError, Stop, read_instance, solve  # noqa: E402
from aerocover import bounds  # noqa: E402
from aerocover.bounds import cycle_cover_bound, line_cover_bound, turn_lower_bound  # noqa: E402
from aerocover.planners.auto import AutoParams  # noqa: E402
from aerocover.io import write_with_atomic  # noqa: E402
from docs_section import replace_section  # noqa: E402

BUDGET = {"big-blocks-997": 10.0, "big-star-2498": 30.0, "big-holes-5001": 60.0, "nl-arable-5m": 60.0,
          "nl-arable-3m": 300.0}
OTHERS = ("harmony", "wavefront", "boustrophedon", "exact")


def limit_for(target_s: float) -> float:
    """The time limit given to a planner so that the whole run, lower bound included, meets its target."""
    return target_s - min(2.5, 0.25 * target_s)


def budget(inst) -> float:
    """The target's time budget for an instance."""
    if inst.name in BUDGET:
        return BUDGET[inst.name]
    ref = inst.reference or {}
    return 5.0 if ref.get("proven") else 10.0


def run(problem, planner: str, seed: int, limit: float):
    """``(result or None, seconds, reason)`` of one run."""
    if problem.n <= AutoParams().exact_cells:
        # on small areas solve() pays for its bound in the seconds, as a caller of solve() does
        bounds._bound.cache_clear()
        bounds._cycle_bound.cache_clear()
    t0 = time.perf_counter()
    try:
        r = solve(problem, planner, rng=seed, stop=Stop(time_limit=limit))
    except NoPathError as e:
        return None, time.perf_counter() - t0, e.reason
    return r, time.perf_counter() - t0, ""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--instances", type=Path, default=ROOT.parent / "shared" / "benchmarks")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per instance up to 1,000 cells")
    ap.add_argument("--big-seeds", type=int, default=2, help="seeds per larger instance")
    ap.add_argument("--compare-cells", type=int, default=1000)
    ap.add_argument("--only", default="", help="comma-separated instance names (default: all)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md")
    ap.add_argument("--plot", type=Path, default=ROOT / "docs" / "scale.png")
    args = ap.parse_args()
    only = set(filter(None, args.only.split(",")))
    instances = [read_instance(p) for p in sorted(args.instances.glob("*.json"))]
    instances = [i for i in instances if i.start is not None and (not only or i.name in only)]
    if not instances:
        raise SystemExit(f"no single-vehicle instances in {args.instances}")
    instances.sort(key=lambda i: (i.grid.n, i.name))
    t_start = time.perf_counter()
    rows = [
        "| instance | cells | planner | limit s | turns best / mean | reference | flight s | seconds mean / max "
        "| bound, seconds | gap best | target | how |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    points = []  # (cells, seconds mean, gap best)
    verdicts = []
    for inst in instances:
        problem = inst.problem(CostModel(objective="turns"))
        target_s = budget(inst)
        limit = limit_for(target_s)
        ends = (problem.start, problem.end)
        t0 = time.perf_counter()
        # computed once per instance (solve() then finds it cached); its time is reported apart
        bound = turn_lower_bound(problem.grid, ends=ends)
        bound_s = time.perf_counter() - t0
        line, proven = line_cover_bound(problem.grid, ends=ends)
        which = "line" if line >= cycle_cover_bound(problem.grid, ends=ends) else "cycle"
        bound_note = f"{bound} {which}{'' if proven or which == 'cycle' else '*'}, {bound_s:.1f} s"
        ref = inst.reference or {}
        seeds = args.seeds if inst.grid.n <= 1000 else args.big_seeds
        runs = [run(problem, "auto", s, limit) for s in range(seeds)]
        ok = [r for r, _, _ in runs if r is not None]
        secs = [t for _, t, _ in runs]
        if not ok:
            rows.append(f"| {inst.name} | {inst.grid.n} | auto | {limit:g} | no path | | | | {bound_note} | | | {runs[0][2][:80]} |")
            continue
        best = min(ok, key=lambda r: r.cost.turns)
        mean = statistics.mean(r.cost.turns for r in ok)
        proven_in_run = max(r.lower_bound for r in ok)  # CP-SAT's own bound, where auto ran it
        if proven_in_run > bound:
            bound = proven_in_run
            bound_note += f"; {bound} by CP-SAT in the run"
        gap = (best.cost.turns - bound) / best.cost.turns if best.cost.turns else 0.0
        points.append((inst.grid.n, statistics.mean(secs), gap))
        how = ", ".join(sorted({"+".join(r.extra.get("ran", [])) for r in ok}))
        target, met = "", None
        if ref.get("proven"):
            target = f"optimum {ref['turns']} in < 5 s"
            met = all(r.cost.turns == ref["turns"] for r in ok) and max(secs) < target_s
        elif "turns" in ref:
            goal = 22 if inst.name.startswith("rect-12x12") else ref["turns"]
            target = f"<= {goal} in < 10 s"
            met = all(r.cost.turns <= goal for r in ok) and max(secs) < target_s
        else:
            target = f"< {target_s:g} s" + (", gap < 10 %" if inst.name.startswith("nl-arable") else "")
            met = max(secs) < target_s and (gap < 0.10 if inst.name.startswith("nl-arable") else True)
        verdicts.append((inst.name, met))
        rows.append(
            f"| {inst.name} | {inst.grid.n} | auto | {limit:g} | {best.cost.turns} / {mean:.1f} | {ref.get('turns', '–')} | "
            f"{best.cost.flight_time_s:.0f} | {statistics.mean(secs):.1f} / {max(secs):.1f} | "
            f"{bound_note} | {100 * gap:.0f} % | {target}: {'met' if met else 'missed'} | {how} |"
        )
        if inst.grid.n <= args.compare_cells:
            for planner in OTHERS:
                r, t, reason = run(problem, planner, 0, limit)
                if r is None:
                    rows.append(f"| | | {planner} | {limit:g} | no path | | | {t:.1f} | | | | {reason[:60]} |")
                    continue
                worse = best.cost.turns > r.cost.turns
                g = (r.cost.turns - bound) / r.cost.turns if r.cost.turns else 0.0
                rows.append(
                    f"| | | {planner} | {limit:g} | {r.cost.turns} | | {r.cost.flight_time_s:.0f} | {t:.1f} | | "
                    f"{100 * g:.0f} % | auto {'WORSE' if worse else 'no worse'} | {r.status} |"
                )
                verdicts.append((f"{inst.name} vs {planner}", not worse))
        print(f"{inst.name}: {best.cost.turns} turns, bound {bound} ({bound_s:.1f} s)", file=sys.stderr, flush=True)
    command = f"python benchmarks/scale.py --seeds {args.seeds} --big-seeds {args.big_seeds}"
    if only:
        command += f" --only {args.only}"
    missed = [name for name, met in verdicts if not met]
    lines = [
        "## The scaling planner `auto`",
        "",
        f"Made by `{command}` on {platform.machine()}, Python {platform.python_version()}, "
        f"2 cores (load average {os.getloadavg()[1]:.1f} over the last 5 minutes at the end), objective `turns`. `auto` runs seeds 0 to {args.seeds - 1} "
        f"(0 to {args.big_seeds - 1} above 1,000 cells) with a time limit of the target's seconds T "
        "less min(2.5, T / 4) for the lower bound computed after it; the other "
        "planners run once with the same limit. Seconds are the wall-clock time of `solve()`: on instances of up to 200 cells it includes the lower bound computed after the planner (the bound's cache is cleared before each run there), above that the bound is already cached. The bound "
        "(`aerocover.bounds.turn_lower_bound`, with the take-off and landing cells) is computed once per "
        "instance, before the runs, and its seconds are given beside it; it is the larger of the line-cover "
        "bound (`line`; `*`: its integer programme was not solved, so its dual bound or, above 3,000 cells, "
        "its linear relaxation is used) and the cycle-cover bound (`cycle`: HiGHS up to 400 cells, with the "
        "integer programme by CP-SAT for one unit of deterministic time up to 160 cells; PDLP above). Where the "
        "bound that CP-SAT proved inside a run of `auto` (`Result.lower_bound`) is higher, the table gives that "
        "one too and the gap uses it. The gap is "
        "(turns - bound) / turns. `how`: which parts of `auto` ran.",
        "",
        *rows,
        "",
        f"Targets missed: {', '.join(missed) if missed else 'none'}.",
        "",
        f"![runtime and gap against cells]({args.plot.name})",
        "",
        f"Total benchmark time: {time.perf_counter() - t_start:.0f} s.",
    ]
    replace_section(args.out, "scale", "\n".join(lines))
    plot(points, args.plot)


def plot(points, path: Path) -> None:
    """Runtime and gap against the number of cells (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not points:
        return
    cells, secs, gaps = zip(*points)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.loglog(cells, secs, "o")
    a.set_xlabel("cells")
    a.set_ylabel("seconds (mean over seeds)")
    a.set_title("runtime of auto")
    a.grid(True, which="both", alpha=0.3)
    b.semilogx(cells, [100 * g for g in gaps], "o")
    b.set_xlabel("cells")
    b.set_ylabel("gap to the lower bound, %")
    b.set_title("gap of the best seed")
    b.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    write_with_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    plt.close(fig)


if __name__ == "__main__":
    main()
