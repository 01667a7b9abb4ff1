"""Imports a process of the command line's own can make lighter.

pyogrio imports pandas when it is imported, only to learn whether its
GeoDataFrame functions may be used: 0.35 s of a plan's 0.4 s of reading a
field, where aerocover reads through ``pyogrio.raw``, which needs no pandas.
In a process that is aerocover's alone (the ``aerocover`` command, which
calls :func:`own_process`), :func:`pyogrio` imports it with pandas hidden;
imported so, ``pyogrio.read_dataframe`` would say that pandas is missing,
which is why a program that imports aerocover as a library keeps the plain
import.
"""

from __future__ import annotations

import sys

_OWN = False


def own_process() -> None:
    """Say that this process runs aerocover's command line alone."""
    global _OWN
    _OWN = True


def pyogrio():
    """The :mod:`pyogrio` module; imported without pandas in a process of :func:`own_process`."""
    if "pyogrio" not in sys.modules and _OWN and "pandas" not in sys.modules:
        sys.modules["pandas"] = None  # ``import pandas`` now raises ImportError, which pyogrio takes for "not installed"
        try:
            import pyogrio
        finally:
            if "pandas" in sys.modules and sys.modules["pandas"] is None:
                del sys.modules["pandas"]
    import pyogrio

    return pyogrio
