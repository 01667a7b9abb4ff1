"""CP-SAT's exact runs of ``auto`` on small fields: one worker against the interleaved several.

    python benchmarks/first_proof.py [--fields FILE ...] [--workers 1 2 3]

Each field is planned as ``aerocover plan`` plans it (the Phantom 4 RTK at
60 m, the default take-off and landing point; the bundled example's from
``make demo``), and every exact CP-SAT run of ``auto`` on the passage form
(the mission's flight-time objective) is solved again apart with each
worker count of ``--workers``, from the same hint, seed and deterministic
time: wall seconds, the deterministic time it took, whether it proved the
optimum, and the objective (the surrogate, in CP-SAT's integer units;
lower is better). The default fields are the 13 shared ones of up to
5.2 ha (11 to 145 cells). Prints a table; measure on an idle machine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from aerocover.mission.pipeline import plan_field  # noqa: E402
from aerocover.planners import auto  # noqa: E402
from aerocover.stopping import by_work  # noqa: E402

SHARED = ROOT.parent / "shared"
EXAMPLE = ROOT / "examples" / "fr_vineyard_rpg2022_846.geojson"
FIELDS = [EXAMPLE] + [SHARED / d / f"{name}.geojson" for d, name in [
    ("fields", "fr_vineyard_rpg2022_857"), ("fields", "nl_field_188_nonconvex"),
    ("fields-world", "bf_maize_jecam_8419"), ("fields-world", "pt_vineyard_isip2023_4924125"),
    ("fields", "ee_field_130_holes"), ("fields-world", "us_ca_vineyard_scm2023_5500077"),
    ("fields-world", "bf_cotton_jecam_8408"), ("fields-world", "fr_cocksfoot_rpg2022_364"),
    ("fields-world", "at_triticale_invekos2025_112054984"), ("fields-world", "rw_field_nasaharvest2021_8"),
    ("fields", "es_cat_orchard_dun2023_99"), ("fields", "fr_vineyard_rpg2022_346"),
]]
DEMO_POINTS = {"takeoff": "3.19680,43.38079", "landing": "3.19636,43.38180"}


def exact_runs(path: Path) -> list[dict]:
    """The exact runs of a field's plan on the passage form: each one's problem, hint, seed and the deterministic time
    ``auto`` gives it (its first search on one worker and the rest)."""
    runs = []
    init = auto._CpSat.__init__
    params = auto.AutoParams()

    def recording(cp, problem, hint, rng, work, *rest):
        init(cp, problem, hint, rng, work, *rest)
        if not cp.core:
            runs.append(dict(problem=problem, hint=hint, seed=cp.solver.parameters.random_seed,
                             work=min(params.exact_share * work, params.exact_time)))

    auto._CpSat.__init__ = recording
    try:
        plan_field(path, camera="phantom4rtk", altitude_m=60, **(DEMO_POINTS if path == EXAMPLE else {}))
    finally:
        auto._CpSat.__init__ = init
    return runs


def solve(r: dict, workers: int) -> tuple[float, float, str, float]:
    from ortools.sat.python import cp_model

    from aerocover.planners.cpsat import add_hint, build_model, configure

    cm = build_model(r["problem"])
    add_hint(r["problem"], cm, r["hint"])
    solver = cp_model.CpSolver()
    configure(solver, cm, workers)
    by_work(solver, r["work"], workers=workers)
    solver.parameters.random_seed = r["seed"]
    t = time.perf_counter()
    code = solver.Solve(cm.model)
    return time.perf_counter() - t, solver.deterministic_time, solver.StatusName(code), solver.ObjectiveValue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fields", nargs="+", type=Path, default=FIELDS)
    ap.add_argument("--workers", nargs="+", type=int, default=[1, 2, 3])
    args = ap.parse_args(argv)
    head = ["field", "cells", "work"] + [f"{w} worker{'s' * (w > 1)}" for w in args.workers]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for path in args.fields:
        for r in exact_runs(path):
            cols = [path.stem, str(r["problem"].n), f"{r['work']:.2f}"]
            for w in args.workers:
                wall, det, status, obj = solve(r, w)
                cols.append(f"{wall:.2f} s, {det:.2f} det, {status.lower()}, {obj:.0f}")
            print("| " + " | ".join(cols) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
