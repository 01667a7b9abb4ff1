"""``map.png``: the field, the grid, the flight and the photos' views, drawn by :mod:`aerocover.mission.mapfig`.

This name among the exporters is that module itself, so that either name reaches the same functions.
"""

import sys

from .. import mapfig

sys.modules[__name__] = mapfig
