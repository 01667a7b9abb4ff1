"""The old path of :mod:`aerocover.mission.export.kml`: the same module, so that old imports keep working."""

import sys

from .export import kml

sys.modules[__name__] = kml
