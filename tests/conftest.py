"""Shared fixtures: the small benchmark instances copied into tests/data."""

from __future__ import annotations

import pytest

from aerocover import read_instance

from tests.helpers import instance_path


@pytest.fixture(scope="session")
def load():
    """``load(name)``: a benchmark instance from tests/data."""
    return lambda name: read_instance(instance_path(name))


@pytest.fixture(scope="session")
def batch_client():
    """A local Dask cluster of two worker processes, started once for the batch tests that neither start nor kill a
    cluster of their own (``batch_client.scheduler.address`` for ``batch --scheduler``): a cluster takes seconds to
    start, and its workers' fork servers to load the planning modules."""
    from aerocover.batch import make_client

    client = make_client(workers=2)
    yield client
    cluster = client.cluster
    client.close()
    cluster.close()
