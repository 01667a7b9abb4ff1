"""The old path of :mod:`aerocover.mission.export.geojson`: the same module, so that old imports keep working."""

import sys

from .export import geojson

sys.modules[__name__] = geojson
