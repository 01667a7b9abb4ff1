"""numba's ``njit``, its machine code cached on disk where a cache can be written, and compiled afresh where not.

numba caches compiled kernels beside their source (``__pycache__``) or in the
user's cache folder. Installed read-only for a user whose home cannot be
written (a shared machine, a container), it finds no place for the cache and
``cache=True`` fails when the module is imported: every command would fail.
There, the kernels are compiled on first use instead, a second or two.
"""

from __future__ import annotations


def njit(func):
    """``numba.njit(cache=True)(func)``, or ``numba.njit(func)`` where no cache can be written."""
    from .lean import numba as loaded

    numba = loaded()
    try:
        return numba.njit(cache=True)(func)
    except RuntimeError as e:  # "cannot cache function ...: no locator available for file ..."
        if "cannot cache" not in str(e):
            raise
        return numba.njit(func)
