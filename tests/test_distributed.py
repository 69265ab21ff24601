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

* :func:`tsfuzzy.paper.study.run_study` on its own two-worker LocalCluster hands each worker
  whole sizes: every model runs exactly once, with the serial run's verdicts, and a
  size is split between the two workers at most once (at the end, when one of them has
  run out), so that the workers together compile at most one size's structures more
  than the serial run; on the client of another cluster it gives the serial verdicts;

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
from tsfuzzy.paper import examples, study

distributed = pytest.importorskip(
    "distributed",
    reason="dask.distributed is not installed (the optional extra distributed of this checkout)")

FAMILY = examples.stabilization_example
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


def test_the_study_hands_each_worker_whole_sizes(tmp_path):
    cfg = study.StudyConfig(rules=(2,), states=(2, 3), inputs=(1, 2), models_per_size=3,
                            alphas=(0.1,), phis=(1.0,))
    tasks = cfg.tasks()
    tsf.clear_problem_cache()
    serial = study.run_study(cfg, tmp_path / "serial.csv", executor="serial",
                             progress=False)
    structures = tsf.problem_cache_info().misses  # each compiled once, serially
    # the study's own LocalCluster of two workers (no work stealing)
    run = study.run_study(cfg, tmp_path / "cluster.csv", executor="local-cluster",
                          n_workers=2, progress=False)
    # every model exactly once, whole, and written
    assert sorted(p["model"] for p in run.processes) == sorted(tasks)
    assert run.n_models == len(tasks) and len(run.rows) == len(tasks) * cfg.rows_per_model
    assert len(study.read_rows(tmp_path / "cluster.csv")) == len(run.rows)
    # with the serial run's verdicts
    assert {study.row_key(r): r["verdict"] for r in run.rows} == \
        {study.row_key(r): r["verdict"] for r in serial.rows}
    # both workers took part, each size on one of them, but for at most one split at
    # the end (a worker that ran out takes half of what the other has left)
    pairs = {(p["pid"], p["model"][1:]) for p in run.processes}
    assert len({pid for pid, _ in pairs}) == 2
    assert len(cfg.sizes) <= len(pairs) <= len(cfg.sizes) + 1
    # so each structure was compiled once, on one worker, but a split one on both
    compiled = {}
    for p in run.processes:
        compiled[p["pid"]] = max(compiled.get(p["pid"], 0), p["compiled"])
    total = sum(compiled.values())
    assert structures <= total <= structures + structures // len(cfg.sizes)


def test_the_study_runs_on_a_client_of_any_cluster(client, tmp_path):
    cfg = study.StudyConfig(rules=(2,), states=(2,), inputs=(1, 2), models_per_size=2,
                            alphas=(0.1,), phis=(1.0,))
    serial = study.run_study(cfg, tmp_path / "serial.csv", executor="serial",
                             progress=False)
    run = study.run_study(cfg, tmp_path / "cluster.csv", executor=client, progress=False)
    assert sorted(p["model"] for p in run.processes) == sorted(cfg.tasks())
    assert {study.row_key(r): r["verdict"] for r in run.rows} == \
        {study.row_key(r): r["verdict"] for r in serial.rows}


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
