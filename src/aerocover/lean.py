"""Imports a process of the command line's own can make lighter.

- pyogrio imports pandas when it is imported, only to learn whether its
  GeoDataFrame functions may be used: 0.35 s of a plan's 0.4 s of reading
  a field, where aerocover reads through ``pyogrio.raw``, which needs no
  pandas.
- numba, loading its first kernel, imports SciPy's linear algebra (0.2 s)
  to learn whether compiled code may call BLAS (``np.dot``, ``np.linalg``);
  aerocover's kernels call none.

In a process that is aerocover's alone (the ``aerocover`` command, which
calls :func:`own_process`), :func:`pyogrio` and :func:`numba` import them
with those modules hidden. Imported so, ``pyogrio.read_dataframe`` would
say that pandas is missing and numba would compile no ``np.dot``, which is
why a program that imports aerocover as a library keeps the plain imports.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager, nullcontext

_OWN = False


def own_process() -> None:
    """Say that this process runs aerocover's command line alone."""
    global _OWN
    _OWN = True


@contextmanager
def _hidden(name: str):
    """While in the block, ``import name`` raises ImportError (as if it were not installed), unless it is loaded."""
    hide = name not in sys.modules
    if hide:
        sys.modules[name] = None
    try:
        yield
    finally:
        if hide and name in sys.modules and sys.modules[name] is None:
            del sys.modules[name]


def pyogrio():
    """The :mod:`pyogrio` module; imported without pandas in a process of :func:`own_process`."""
    if "pyogrio" not in sys.modules and _OWN:
        with _hidden("pandas"):
            import pyogrio
    import pyogrio

    return pyogrio


_NUMBA_READY = False


def numba():
    """The :mod:`numba` module, its CPU target's implementations loaded (without SciPy's BLAS in a process of
    :func:`own_process`)."""
    global _NUMBA_READY
    import numba

    if not _NUMBA_READY:
        from numba.core.registry import cpu_target

        with _hidden("scipy.linalg") if _OWN else nullcontext():
            cpu_target.target_context.refresh()
        _NUMBA_READY = True
    return numba
