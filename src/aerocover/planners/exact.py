"""Proven-optimal coverage paths with OR-Tools CP-SAT.

The planner solves the circuit model of :mod:`aerocover.planners.cpsat` over
the whole area, hinted with the sweep constructor's path, on the portfolio
:func:`~aerocover.planners.cpsat.configure` chooses for the model's form.

For ``turns`` and ``weighted`` the weights are exact, so an ``OPTIMAL``
answer is the proven optimum. For ``time`` they are the long-leg surrogate
of the flight-time model; the path is then proven best for the surrogate,
and reported as ``feasible`` with the true flight time from
:func:`~aerocover.cost.evaluate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ortools.sat.python import cp_model

from ..errors import InputError, NoPathError
from ..problem import Problem
from . import register
from .base import Callback, Result, Stop, make_result
from ..stopping import by_work, solving
# the model, and the names of it that were imported from here before it had a module of its own
from .cpsat import (FREE, INFEASIBLE_REASON, NO_HEADING, SCALE, CoverageModel, TurnLiterals, add_hint,  # noqa: F401
                    add_passages, add_turn_credits, add_turns, build_model, circuit_with_turns, configure,
                    heading_change, hint_path, objective_bound, read_path)


@dataclass(frozen=True)
class ExactParams:
    """Settings of the CP-SAT planner.

    Parameters
    ----------
    num_workers : int
        CP-SAT search workers on the passage form
        (:mod:`aerocover.planners.cpsat` says why three).
    core_search : bool
        On the credit form (``turns``), run CP-SAT's core-guided search
        alone, with its local search beside it
        (:func:`~aerocover.planners.cpsat.configure`). It
        proves far sooner, but where nothing is proven its incumbents are
        worse than the default portfolio's (measured with 30 s:
        blocks-150 50 turns and big-blocks-997 204, where the passage form
        with three workers had 44 and 188; ``auto`` runs LNS beside it for
        that reason).
    work : float
        CP-SAT's deterministic time (about seconds on one core), used when
        the :class:`~aerocover.planners.Stop` gives none. Several workers
        run CP-SAT's interleaved search, so that a seed and ``num_workers``
        give the same answer on any machine.
    hint : bool
        Start the search from the sweep constructor's best first-round path
        (:mod:`aerocover.planners.construct`) where it finds one.
    log : bool
        Print CP-SAT's search log on stderr.
    """

    num_workers: int = 3
    core_search: bool = True
    work: float = 60.0
    hint: bool = True
    log: bool = False

    def __post_init__(self) -> None:
        if self.num_workers < 1:
            raise InputError("num_workers must be at least 1")
        if not self.work > 0:
            raise InputError("the work budget must be positive")


class _Progress(cp_model.CpSolverSolutionCallback):
    """Reports each improving solution and stops the search at the target."""

    def __init__(self, callback: Callback | None, scale: int, target: float | None, offset: float = 0.0):
        super().__init__()
        self._callback = callback
        self._scale = scale
        self._offset = offset
        self._target = target
        self._count = 0

    def on_solution_callback(self) -> None:
        self._count += 1
        value = self.ObjectiveValue() / self._scale + self._offset
        if self._callback is not None:
            self._callback(self._count, value)
        if self._target is not None and value <= self._target + 1e-9:
            self.StopSearch()


@register("exact")
def plan_exact(
    problem: Problem,
    *,
    rng: np.random.Generator,
    params: ExactParams | None = None,
    stop: Stop | None = None,
    callback: Callback | None = None,
) -> Result:
    """The optimal coverage path by CP-SAT, or the best found in the time limit.

    Status ``optimal`` means proven optimal for ``turns`` or ``weighted``;
    ``bound`` is then CP-SAT's proven lower bound on that objective. The
    random generator seeds CP-SAT, and the search ends by its deterministic
    time (``stop.work``, else ``params.work``), so a seed gives the same
    search on any machine; ``stop.time_limit`` caps its wall clock.

    Examples
    --------
    >>> from aerocover.problem import read_instance                 # doctest: +SKIP
    >>> r = plan_exact(read_instance("vineyard-area3.json").problem(), rng=np.random.default_rng(0))
    >>> r.status, r.cost.turns                                      # doctest: +SKIP
    ('optimal', 11)
    """
    params = params or ExactParams()
    stop = stop or Stop()
    if problem.n == 1:
        return make_result(problem, [problem.start], planner="exact", status="optimal", bound=0.0, params=params)
    cm = build_model(problem)
    if params.hint:
        from .construct import ConstructParams, construct_paths

        try:  # the sweep constructor's first round only, without its own CP-SAT fallback
            hints = construct_paths(problem, rng.spawn(1)[0], ConstructParams(attempts=0, cp_sat_cells=0))
            add_hint(problem, cm, hints[0])
        except NoPathError as e:
            if e.proven:
                raise
    solver = cp_model.CpSolver()
    core = configure(solver, cm, params.num_workers, params.core_search)
    by_work(solver, stop.work if stop.work is not None else params.work, stop.deadline(),
            solver.parameters.num_workers, interleave=not core)
    solver.parameters.random_seed = int(rng.integers(0, 2**31 - 1))
    solver.parameters.log_search_progress = params.log
    # the model leaves out the paper's constant K2, which the reported J includes
    offset = problem.cost.k2 if problem.cost.objective == "weighted" else 0.0
    progress = _Progress(callback, cm.objective_scale, stop.target, offset)
    with solving(solver):
        code = solver.Solve(cm.model, progress)
    if code == cp_model.INFEASIBLE:
        raise NoPathError(INFEASIBLE_REASON, proven=True)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        raise NoPathError(
            f"CP-SAT found no coverage path within {solver.parameters.max_deterministic_time:g} of its"
            " deterministic time" + (f" and {stop.time_limit:g} s" if stop.time_limit else ""), proven=False
        )
    path = read_path(problem, cm, solver)
    exact_objective = problem.cost.objective in ("turns", "weighted")
    status = "optimal" if code == cp_model.OPTIMAL and exact_objective else "feasible"
    bound = objective_bound(problem, cm, solver) if exact_objective else None
    message = ""
    if not exact_objective:
        message = (
            "proven optimal for the long-leg flight-time surrogate"
            if code == cp_model.OPTIMAL
            else "best found for the flight-time surrogate within the work budget"
        )
    return make_result(
        problem,
        path,
        planner="exact",
        status=status,
        bound=bound,
        params=params,
        message=message,
        extra={"cp_sat_status": solver.StatusName(code), "deterministic_time": solver.deterministic_time,
               "time_limit_bound": stop.time_limit is not None and solver.wall_time >= 0.99 * stop.time_limit},
    )
