"""One real dask.distributed cluster for the test session: worker processes
on the loopback interface, started on first use and closed when the session
ends (tests/test_dask.py, tests/test_cli_fleet.py)."""

from __future__ import annotations

import logging

# Worker processes of the shared cluster (the CI machine has two cores).
N_WORKERS = 2

_CLUSTER: list = []


def start_cluster(n_workers: int = N_WORKERS, **config):
    """A new LocalCluster of ``n_workers`` worker processes on 127.0.0.1 and its
    Client; ``config``: dask settings in force while the scheduler starts
    (e.g. allowed-failures). The caller closes both."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(config):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=":0",
                               silence_logs=logging.ERROR)
    client = Client(cluster)
    client.wait_for_workers(n_workers, timeout=120)
    return cluster, client


def shared_client(pytestconfig):
    """The session's cluster (started once), its Client."""
    if not _CLUSTER:
        cluster, client = start_cluster()
        _CLUSTER.extend((cluster, client))

        def close():
            client.close()
            cluster.close()
            _CLUSTER.clear()
        pytestconfig.add_cleanup(close)
    client = _CLUSTER[1]
    client.wait_for_workers(N_WORKERS, timeout=120)  # a worker killed by a test comes back
    return client
