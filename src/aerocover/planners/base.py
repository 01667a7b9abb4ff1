"""What every planner shares: its result, its stop rule, its random stream.

A planner is a plain function with one signature::

    def plan_name(problem, *, rng, params=None, stop=None, callback=None) -> Result

``rng`` is a :class:`numpy.random.Generator` (the caller's seed, normalised
once by :func:`make_rng`); ``params`` the planner's own frozen dataclass or
``None`` for its defaults; ``stop`` a :class:`Stop`; ``callback``, if given,
is called as ``callback(iteration, best_value)`` whenever the planner has a
new best or finishes an iteration. A planner that cannot produce a path
raises :class:`~aerocover.errors.NoPathError`. It builds its result with
:func:`make_result`, which validates the path and evaluates it with the one
cost function.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..cost import CostBreakdown
from ..errors import InputError
from ..problem import Problem, check_path

STATUSES = ("optimal", "feasible", "infeasible", "unknown")

Callback = Callable[[int, float], None]


@dataclass(frozen=True)
class Stop:
    """When a planner stops: whichever comes first.

    A search ends by the work it has done, so that the same problem, seed
    and settings give the same path on an idle or a busy machine, with one
    thread or many. Only ``time_limit`` reads the clock: a cap the caller
    sets on purpose, and where it ends a search first the result says so
    (``extra["time_limit_bound"]``), since only then may it depend on the
    machine.

    Parameters
    ----------
    time_limit : float or None
        Seconds of wall-clock time, at most.
    max_iterations : int or None
        Iterations, in the planner's own sense (Harmony Search: improvisations;
        LNS: windows).
    target : float or None
        Stop as soon as the objective is at most this value.
    work : float or None
        The search's work budget in work-seconds: CP-SAT's deterministic
        time, and for the other searches counts of steps sized to about a
        second of one core each. ``None``: the planner's default for the
        problem's size.
    max_work : float or None
        Where ``work`` is ``None``, the most work-seconds the planner's default
        may be (``auto``'s grows with the area).
    """

    time_limit: float | None = None
    max_iterations: int | None = None
    target: float | None = None
    work: float | None = None
    max_work: float | None = None

    def __post_init__(self) -> None:
        if self.time_limit is not None and not self.time_limit > 0:
            raise InputError(f"time limit must be positive seconds, not {self.time_limit!r}")
        if self.max_iterations is not None and self.max_iterations < 0:
            raise InputError(f"max iterations must be >= 0, not {self.max_iterations!r}")
        if self.work is not None and not self.work > 0:
            raise InputError(f"work must be positive work-seconds, not {self.work!r}")
        if self.max_work is not None and not self.max_work > 0:
            raise InputError(f"max_work must be positive work-seconds, not {self.max_work!r}")

    def deadline(self, started: float | None = None) -> float:
        """``time.perf_counter()`` value at which to stop (``inf`` without a limit)."""
        if self.time_limit is None:
            return float("inf")
        return (time.perf_counter() if started is None else started) + self.time_limit

    def reached(self, value: float) -> bool:
        return self.target is not None and value <= self.target + 1e-9


@dataclass(frozen=True)
class History:
    """Per-iteration best and mean objective (Harmony Search: of the memory)."""

    best: np.ndarray
    mean: np.ndarray


@dataclass(frozen=True, eq=False)
class Result:
    """A planner's answer; every cost in it comes from :func:`aerocover.cost.evaluate`.

    Attributes
    ----------
    path : (n,) int array
        Cell indices in flight order.
    path_rc : (n, 2) int array
        The same as ``[row, col]``.
    cost : CostBreakdown
    status : {"optimal", "feasible", "unknown"}
        ``optimal`` only where a solver proved it for the objective.
    bound : float or None
        A proven lower bound on the objective, where the planner has one.
    lower_bound : int or None
        A lower bound on turns (:func:`aerocover.bounds.turn_lower_bound`).
    """

    path: np.ndarray
    path_rc: np.ndarray
    cost: CostBreakdown
    status: str
    planner: str
    seed: int | None = None
    runtime: float = 0.0
    bound: float | None = None
    lower_bound: int | None = None
    history: History | None = None
    params: Any = None
    message: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def turns(self) -> int:
        return self.cost.turns

    @property
    def gap(self) -> float | None:
        """Relative gap of the turn count to ``lower_bound`` (0 means proven optimal turns)."""
        if self.lower_bound is None:
            return None
        if self.cost.turns == 0:
            return 0.0
        return (self.cost.turns - self.lower_bound) / self.cost.turns


def make_rng(rng: int | np.random.Generator | None) -> np.random.Generator:
    """Normalise a seed or generator (``None`` means seed 0: plans are reproducible)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        rng = 0
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)) or rng < 0:
        raise InputError(f"seed must be a non-negative integer, not {rng!r}")
    return np.random.default_rng(int(rng))


def make_result(
    problem: Problem,
    path: Any,
    *,
    planner: str,
    status: str = "feasible",
    bound: float | None = None,
    history: History | None = None,
    params: Any = None,
    message: str = "",
    extra: dict | None = None,
) -> Result:
    """Validate ``path`` and wrap it, with costs from the one cost function."""
    p = check_path(problem, path)
    if status not in STATUSES:
        raise ValueError(f"unknown status {status!r}")
    return Result(
        path=p,
        path_rc=problem.rc(p),
        cost=problem.evaluate(p),
        status=status,
        planner=planner,
        bound=bound,
        history=history,
        params=params,
        message=message,
        extra=extra or {},
    )
