"""Batches: every parcel of a layer planned with the pipeline of ``aerocover plan``, on Dask.

>>> from aerocover.batch import iter_parcels, make_client, run_batch, Job   # doctest: +SKIP
>>> client = make_client(workers=2)
>>> result = run_batch(iter_parcels("farm.gpkg"), Job(out="out/farm"), client)
"""

from .parcels import Parcel, choose_layer, iter_parcels
from .report import save_overview, write_index
from .run import BatchProgress, BatchResult, check_folder, dashboard_link, make_client, options_sha, run_batch, write_tables
from .task import Job, plan_parcel

__all__ = [
    "BatchProgress",
    "BatchResult",
    "Job",
    "Parcel",
    "check_folder",
    "choose_layer",
    "dashboard_link",
    "iter_parcels",
    "make_client",
    "options_sha",
    "plan_parcel",
    "run_batch",
    "save_overview",
    "write_index",
    "write_tables",
]
