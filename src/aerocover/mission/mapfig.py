"""The old path of :mod:`aerocover.mission.export.map`: the same module, so that old imports keep working."""

import sys

from .export import map as _map

sys.modules[__name__] = _map
