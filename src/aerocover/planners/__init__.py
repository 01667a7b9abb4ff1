"""Coverage planners: one registry, one signature, one wrapper.

>>> from aerocover.problem import read_instance          # doctest: +SKIP
>>> result = solve(read_instance("vineyard-area3.json").problem(), "exact", rng=1)
>>> result.turns, result.status                           # doctest: +SKIP
(11, 'optimal')

Planners are registered by name with :func:`register`; :func:`solve` takes a
name or any callable of the planner signature (:mod:`.base`), normalises the
seed, rejects problems that evidently have no path, runs the planner, checks
the path it returns, measures it with the one cost function and adds the
line-cover lower bound and the run time.

The built-in planners' names are known without importing them (OR-Tools,
SciPy, numba: seconds); each module is imported when its planner is first
asked for, and this package itself loads numpy and the problem only then.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import time
from typing import TYPE_CHECKING, Callable

from ..errors import InputError, NoPathError

if TYPE_CHECKING:
    import numpy as np

    from ..problem import Problem
    from .base import Callback, Result, Stop

Planner = Callable[..., "Result"]

#: The built-in planners: each name and the module (of this package) that registers it.
BUILTIN = {
    "auto": "auto",
    "boustrophedon": "boustrophedon",
    "construct": "construct",
    "cover": "cover",
    "exact": "exact",
    "harmony": "harmony",
    "lns": "improve",
    "wavefront": "wavefront",
}

#: What this package re-exports from :mod:`.base`, loaded on first use.
_BASE = ("Callback", "History", "Result", "Stop", "make_result", "make_rng")

PLANNERS: dict[str, Planner] = {}


def register(name: str) -> Callable[[Planner], Planner]:
    """Decorator that registers a planner function under ``name``."""

    def deco(func: Planner) -> Planner:
        if name in PLANNERS:
            raise ValueError(f"planner {name!r} is registered twice")
        PLANNERS[name] = func
        return func

    return deco


def get_planner(planner: str | Planner) -> tuple[str, Planner]:
    """The ``(name, function)`` of a registered name or a callable."""
    if callable(planner):
        return getattr(planner, "__name__", "custom"), planner
    if planner not in PLANNERS and planner in BUILTIN:
        importlib.import_module(f"{__name__}.{BUILTIN[planner]}")
    try:
        return planner, PLANNERS[planner]
    except KeyError:
        raise InputError(
            f"unknown planner {planner!r}; choose from {', '.join(available())}"
        ) from None


def available() -> list[str]:
    """Names of the built-in and registered planners (none of them imported)."""
    return sorted(set(BUILTIN) | set(PLANNERS))


def solve(
    problem: Problem,
    planner: str | Planner = "auto",
    *,
    rng: int | np.random.Generator | None = None,
    params=None,
    stop: Stop | None = None,
    callback: Callback | None = None,
    bound: bool = True,
) -> Result:
    """Plan a coverage path for ``problem`` with ``planner``.

    With ``bound``, ``Result.lower_bound`` is a proven lower bound on the
    turns of any path: :func:`aerocover.bounds.turn_lower_bound`, or under
    the ``turns`` objective the planner's own bound where it is higher (a
    path proven optimal is its own bound, and nothing more is computed).

    Raises :class:`~aerocover.errors.NoPathError` where no path exists (with
    the reason) or the planner found none within its limits.
    """
    import numpy as np

    from ..problem import check_path, diagnose
    from .base import Stop, make_rng

    name, func = get_planner(planner)
    seed = None if isinstance(rng, np.random.Generator) else (0 if rng is None else rng)
    generator = make_rng(rng)
    reason = diagnose(problem)
    if reason is not None:
        raise NoPathError(reason, proven=True)
    t0 = time.perf_counter()
    result = func(problem, rng=generator, params=params, stop=stop or Stop(), callback=callback)
    runtime = time.perf_counter() - t0
    check_path(problem, result.path)
    lower = None
    if bound:
        from ..bounds import turn_lower_bound

        turns_objective = problem.cost.objective == "turns"
        if turns_objective and result.status == "optimal":
            lower = result.cost.turns  # proven: the path's turns are the bound
        else:
            lower = turn_lower_bound(problem.grid, ends=(problem.start, problem.end))
            if turns_objective and result.bound is not None:  # the planner's own proven bound
                lower = max(lower, int(math.ceil(result.bound - 1e-6)))
        if result.cost.turns < lower:  # a bound above a real path is a bug
            raise AssertionError(f"lower bound {lower} above a path with {result.cost.turns} turns")
    return dataclasses.replace(
        result,
        planner=result.planner or name,
        seed=seed,
        runtime=runtime,
        lower_bound=lower,
    )


def __getattr__(name: str):
    if name in _BASE:
        from . import base

        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "BUILTIN",
    "PLANNERS",
    "History",
    "Result",
    "Stop",
    "available",
    "get_planner",
    "make_result",
    "make_rng",
    "register",
    "solve",
]
