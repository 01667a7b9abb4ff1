"""The cut-cell test, kept importable here: it lives in :mod:`aerocover.feasibility`.

The problem's own :func:`~aerocover.feasibility.diagnose` ends with it, so it
sits below both :mod:`aerocover.problem` and the fleet.
"""

from ..feasibility import articulation_cells as articulation_cells, cut_obstruction as cut_obstruction
