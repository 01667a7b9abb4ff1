"""The old path of :mod:`aerocover.mission.export.dji`: the same module, so that old imports keep working."""

import sys

from .export import dji

sys.modules[__name__] = dji
