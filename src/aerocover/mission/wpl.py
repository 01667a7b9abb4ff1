"""The old path of :mod:`aerocover.mission.export.wpl`: the same module, so that old imports keep working."""

import sys

from .export import wpl

sys.modules[__name__] = wpl
