"""The old path of :mod:`aerocover.mission.export.qgc`: the same module, so that old imports keep working."""

import sys

from .export import qgc

sys.modules[__name__] = qgc
