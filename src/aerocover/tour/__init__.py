"""Many small parcels flown from one base in the fewest batteries: ``aerocover tour``.

A vehicle routing problem with the parcels as customers, their coverage
flights as service times that depend on where each is entered and left,
and the battery as the limit on a route's duration, solved by PyVRP
(:mod:`.route`). The stages: :mod:`.parcels` (the layer, the base, the
range), :mod:`.services` (each parcel's ways in and out), :mod:`.route`
(the routing problem), :mod:`.assemble` (the sorties' missions, checked),
:mod:`.report` (the files); :func:`plan_tour` runs them in turn.

>>> from aerocover.tour import plan_tour, write_tour, summary_text        # doctest: +SKIP
>>> tour = plan_tour("vines.gpkg", base="3.1968,43.3808", altitude_m=60)  # doctest: +SKIP
>>> write_tour(tour, "out/vines"); print(summary_text(tour))            # doctest: +SKIP
"""

from .parcels import MAX_RANGE_M, TourParcel, read_parcels
from .plan import Tour, plan_tour
from .report import summary_text, write_tour

__all__ = ["MAX_RANGE_M", "Tour", "TourParcel", "plan_tour", "read_parcels", "summary_text", "write_tour"]
