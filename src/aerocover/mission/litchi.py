"""The old path of :mod:`aerocover.mission.export.litchi`: the same module, so that old imports keep working."""

import sys

from .export import litchi

sys.modules[__name__] = litchi
