"""The old path of :mod:`aerocover.mission.export.table`: the same module, so that old imports keep working."""

import sys

from .export import table

sys.modules[__name__] = table
