"""Errors that the command line turns into exit codes.

:class:`InputError` (exit code 2) is bad input: a file that cannot be read, a
value out of range. :class:`NoPathError` (exit code 3) says that no coverage
path exists, or that a planner found none within its limits; ``proven`` tells
the two apart. :class:`OutputError` (exit code 4): the files could not be
written, and none was.
"""

from __future__ import annotations


class AerocoverError(Exception):
    """Base class of the errors aerocover reports to its users."""

    exit_code = 1


class InputError(AerocoverError, ValueError):
    """Bad input, reported in one line with exit code 2."""

    exit_code = 2


class OutputError(AerocoverError, OSError):
    """The output could not be written (a read-only folder, a full disk), reported in one line with exit code 4."""

    exit_code = 4


class NoPathError(AerocoverError):
    """No coverage path: none exists (``proven``) or none was found."""

    exit_code = 3

    def __init__(self, reason: str, *, proven: bool = True):
        super().__init__(reason)
        self.reason = reason
        self.proven = proven


class InvalidPathError(AerocoverError, AssertionError):
    """A path broke the coverage rules: a bug in whatever produced it."""

    exit_code = 1
