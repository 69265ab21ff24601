"""Sweeps on a Dask cluster: ``dask.distributed.Client.get_executor()`` as ``executor=``.

A :class:`~distributed.LocalCluster` with two worker processes (one thread each, on
127.0.0.1, no dashboard) stands in for a real cluster. On it:

* :func:`tsfuzzy.regions.feasibility_grid` gives the serial grid (feasibility and
  certificates identical, margins equal to round-off), and every worker compiles each
  problem structure at most once (:func:`tsfuzzy.problem_cache_info`, read on every
  worker with ``client.run``), however many designs it solves;
* :func:`tsfuzzy.regions.frontier` (with a lambda family, which Dask's cloudpickle sends
  and the standard library's pickle would not) and :func:`tsfuzzy.search.best_alpha` give
  the serial answers.

* a cluster that speaks TLS only (``distributed.Security.temporary()``: certificates
  generated for this run) runs a sweep for a client holding them, the secure set-up
  that the book's page "Sweeps on a cluster" recommends.

The module is skipped only when ``distributed`` is not installed (it is an optional extra,
``pip install -e ".[distributed]"`` in this checkout). The cluster is shut down when the
module's tests end, also when one of them fails.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import regions, search

distributed = pytest.importorskip(
    "distributed",
    reason="dask.distributed is not installed (the optional extra distributed of this checkout)")

FAMILY = tsf.examples.stabilization_example
A, B = [0.0, 5.0, 10.0], [1.0, 1.3, 1.6]


@pytest.fixture(scope="module")
def client():
    # Context managers: the client and the cluster close even if a test fails.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster, \
            distributed.Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def test_the_client_executor_is_an_executor(client):
    from concurrent.futures import Executor

    assert isinstance(client.get_executor(), Executor)


def test_grid_on_the_cluster_is_the_serial_grid(client):
    serial = regions.feasibility_grid(FAMILY, A, B, n_samples=20)
    client.run(tsf.clear_problem_cache)
    grid = regions.feasibility_grid(FAMILY, A, B, n_samples=20,
                                    executor=client.get_executor())
    assert grid.n_designs == serial.n_designs == len(tsf.methods.REGION_METHODS) * len(A) * len(B)
    for m in tsf.methods.REGION_METHODS:
        np.testing.assert_array_equal(grid.feasible[m], serial.feasible[m])
        np.testing.assert_array_equal(grid.certified[m], serial.certified[m])
        np.testing.assert_allclose(grid.margin[m], serial.margin[m], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(grid.max_decrease[m], serial.max_decrease[m],
                                   rtol=1e-6, atol=1e-9)
    # the grid is not trivial: some points feasible, some not
    assert 0 < serial.count("global") < len(A) * len(B)

    info = client.run(tsf.problem_cache_info)  # {worker address: counts}
    assert len(info) == 2
    # one compiled problem per structure and worker: the four methods at one phi
    for counts in info.values():
        assert counts.misses == counts.size <= len(tsf.methods.REGION_METHODS)
    assert sum(c.misses for c in info.values()) >= len(tsf.methods.REGION_METHODS)
    # every design of the grid ran on a worker, and all but the first of each
    # structure re-solved a compiled problem
    assert sum(c.misses + c.hits for c in info.values()) == grid.n_designs


def test_frontier_on_the_cluster_is_the_serial_frontier(client):
    kw = {"tol": 1e-2, "n_samples": 20}
    serial = regions.frontier(FAMILY, [0.0, 10.0], ["nullsum", "global"], **kw)
    # Dask pickles tasks with cloudpickle: a lambda family, which a ProcessPoolExecutor
    # cannot send, reaches the workers
    dist = regions.frontier(lambda a, b: FAMILY(a, b), [0.0, 10.0], ["nullsum", "global"],
                            **kw, executor=client.get_executor())
    assert dist.n_designs == serial.n_designs
    for m in ("nullsum", "global"):
        np.testing.assert_array_equal(dist.status[m], serial.status[m])
        np.testing.assert_array_equal(dist.b_max[m], serial.b_max[m])
        np.testing.assert_array_equal(dist.decrease_ok[m], serial.decrease_ok[m])


def test_best_alpha_on_the_cluster_is_the_serial_search(client):
    kw = {"alphas": [0.01, 0.04, 0.1], "refine": False, "tol": 0.05}
    serial = search.best_alpha(FAMILY, 10.0, **kw)
    dist = search.best_alpha(FAMILY, 10.0, **kw, executor=client.get_executor())
    np.testing.assert_array_equal(dist.b_max, serial.b_max)
    assert (dist.alpha, dist.best_b_max) == (serial.alpha, serial.best_b_max)
    assert dist.certified and serial.certified


def test_a_tls_cluster_runs_a_sweep_for_a_client_with_its_certificates():
    # TLS with certificates generated for the cluster: only a client holding them is
    # let in (a plain TCP scheduler runs whatever pickled code any client sends)
    sec = distributed.Security.temporary()
    assert sec.require_encryption
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", host="127.0.0.1",
                                  protocol="tls", security=sec) as cluster, \
            distributed.Client(cluster, security=sec) as c:
        assert cluster.scheduler_address.startswith("tls://")
        c.wait_for_workers(1, timeout=60)
        kw = {"methods": ("quadratic", "global"), "certify": False}
        grid = regions.feasibility_grid(FAMILY, A, B, executor=c.get_executor(), **kw)
        serial = regions.feasibility_grid(FAMILY, A, B, **kw)
        for m in kw["methods"]:
            np.testing.assert_array_equal(grid.verdict[m], serial.verdict[m])
