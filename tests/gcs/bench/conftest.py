"""A LocalCluster of two worker processes shared by the benchmarks' Dask tests (started once per session)."""

import pytest


@pytest.fixture(scope="session")
def cluster():
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.worker.daemon": False, "logging.distributed": "error"}):
        # The scheduler's HTTP server starts even with the dashboard off, on port 8787 unless told otherwise:
        # with another cluster on this machine (a helper's, a second xdist worker's) that port is taken and
        # distributed warns "Port 8787 is already in use". A free port of the system's choice, no dashboard.
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                      scheduler_kwargs={"dashboard": False}, silence_logs=50) as lc:
            yield lc
