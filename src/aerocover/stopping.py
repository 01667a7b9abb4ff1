"""Stopping every CP-SAT search at once: on Ctrl-C, SIGTERM, or a caller that gives up.

The planners run CP-SAT in the main thread and in threads of their own (the
exact search beside LNS in ``auto``, two LNS windows at a time). An
interrupted program must not leave a search running while the interpreter
shuts down: its callbacks into Python then abort the process (``terminate
called after throwing an instance of 'std::bad_function_call'``). Every
search registers its solver here while it runs (:func:`solving`);
:func:`stop_all` asks each to stop, and :func:`wait_all` waits until none
is left.
"""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager

_LOCK = threading.Lock()
_SOLVERS: dict[int, object] = {}
_STOPPED = threading.Event()
_THREADS: int | None = None


def set_threads(n: int | None) -> None:
    """Let the searches run at most ``n`` of their own jobs at once (``None``: as many as each asks for).

    A batch that plans one parcel per core sets 1, so that parcels running
    side by side do not fight over the cores. It changes how long a search
    takes, never what it finds: CP-SAT keeps its worker count (its
    interleaved search gives the same answer for a given count only).
    """
    global _THREADS
    if n is not None and n < 1:
        raise ValueError("threads must be at least 1")
    _THREADS = n


def threads(wanted: int) -> int:
    """How many threads a search that wants ``wanted`` may use."""
    return wanted if _THREADS is None else max(1, min(wanted, _THREADS))


def by_work(solver, work: float, deadline: float = math.inf, workers: int = 1, interleave: bool = True) -> None:
    """Make a ``cp_model.CpSolver`` end by its work: ``work`` of CP-SAT's deterministic time.

    ``workers`` > 1 run CP-SAT's interleaved search, which gives the same
    answer on any machine for a given worker count; ``interleave=False``
    keeps its parallel portfolio (CP-SAT's core search on the turn-credit
    models proves in a tenth of the time that way, but which of several
    optimal paths it returns may change from run to run). A finite
    ``deadline`` (``time.perf_counter``; a caller's time limit) caps the
    wall clock too.
    """
    p = solver.parameters
    p.max_deterministic_time = max(float(work), 1e-3)
    p.num_workers = int(workers)
    p.interleave_search = interleave and workers > 1
    if math.isfinite(deadline):
        p.max_time_in_seconds = max(deadline - time.perf_counter(), 0.01)


@contextmanager
def solving(solver):
    """Register ``solver`` (a ``cp_model.CpSolver``) while its search runs.

    A search that would start after :func:`stop_all` gets no time at all:
    CP-SAT forgets a ``StopSearch`` that comes before ``Solve``. CP-SAT's
    own SIGINT handler is turned off: while a search runs it would take
    Ctrl-C for itself, stop that one search and let the program go on.
    """
    solver.parameters.catch_sigint_signal = False
    with _LOCK:
        if _STOPPED.is_set():
            solver.parameters.max_time_in_seconds = 0.0
        _SOLVERS[id(solver)] = solver
    try:
        yield solver
    finally:
        with _LOCK:
            _SOLVERS.pop(id(solver), None)


def stop_all() -> None:
    """Ask every running search to stop, and every later one to stop at once."""
    with _LOCK:
        _STOPPED.set()
        solvers = list(_SOLVERS.values())
    for s in solvers:
        s.StopSearch()


def wait_all(timeout: float = 10.0) -> bool:
    """Stop the searches again and again until none runs (at most ``timeout`` seconds); whether none is left.

    A solver registered a moment before its ``Solve`` began missed the
    first ``StopSearch``; the next one reaches it.
    """
    end = time.monotonic() + timeout
    while True:
        with _LOCK:
            solvers = list(_SOLVERS.values())
        if not solvers:
            return True
        if time.monotonic() >= end:
            return False
        for s in solvers:
            s.StopSearch()
        time.sleep(0.02)


def running() -> int:
    """How many searches run now."""
    with _LOCK:
        return len(_SOLVERS)


def reset() -> None:
    """Let searches run again after :func:`stop_all` (a long-lived process that goes on)."""
    _STOPPED.clear()
