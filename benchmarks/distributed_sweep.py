"""The (a, b) stabilization sweep, serially and on a Dask LocalCluster of two workers.

Runs :func:`tsfuzzy.regions.feasibility_grid` over the paper's (a, b) plane (section
3.1.1: a in [0, 10], b in [1, 2], alpha = 0.04, |hdot_k| <= 1, the four methods, with the
decrease certificate of every feasible design, as in chapter 4 and ``parallel_sweep.py``)
twice: once serially and once with ``executor=client.get_executor()``, the client of a
``dask.distributed.LocalCluster`` with two worker processes of one thread each. Prints the
wall times, the speed-up, whether the two grids are identical, and how many problems each
worker compiled.

Timing: the cluster is started, and every worker imports tsfuzzy and empties its problem
cache (``client.run(tsf.clear_problem_cache)``), before the distributed sweep is timed,
as on a cluster that is already running; the start-up is reported separately, with the
speed-up that includes it. The serial run starts from an empty cache too, so both runs
compile every problem they need.

Compilations: :func:`tsfuzzy.problem_cache_info`, read on every worker with
``client.run``, counts the problems each worker compiled and the designs that re-solved a
compiled one. One structure per method (the grid has one ``phi``) means at most four
compilations per worker, however many of the tasks it ran.

CPU time: the process time of the serial run, and of each worker process during the
distributed sweep (``client.run(time.process_time)`` before and after). Unlike the wall
times, these hardly change when other work shares the machine.

Run:  .venv/bin/python benchmarks/distributed_sweep.py [--side N] [--workers W]
"""

from __future__ import annotations

import argparse
import time
from importlib import metadata

import numpy as np

import tsfuzzy as tsf
from tsfuzzy import regions
from tsfuzzy.paper import examples

ALPHA, PHI = 0.04, 1.0


def _same(x: dict, y: dict) -> bool:
    return all(np.array_equal(x[k], y[k], equal_nan=True) for k in x)


def _largest_difference(x: dict, y: dict) -> float:
    out = 0.0
    for k, xk in x.items():
        yk = y[k]
        if not np.array_equal(np.isfinite(xk), np.isfinite(yk)):
            return float("inf")
        both = np.isfinite(xk)
        if both.any():
            out = max(out, float(np.max(np.abs(xk[both] - yk[both]))))
    return out


def run(side: int = 21, workers: int = 2) -> dict:
    """Run the sweep both ways; return the figures as a JSON-able dict."""
    from dask.distributed import Client, LocalCluster

    a = np.linspace(0.0, 10.0, side)
    b = np.linspace(1.0, 2.0, side)
    family = examples.stabilization_example
    kw = {"alpha": ALPHA, "phi": PHI, "certify": True}

    tsf.clear_problem_cache()
    t0, c0 = time.perf_counter(), time.process_time()
    serial = regions.feasibility_grid(family, a, b, tsf.methods.REGION_METHODS, **kw)
    serial_s, serial_cpu = time.perf_counter() - t0, time.process_time() - c0
    serial_compiles = tsf.problem_cache_info().misses

    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, host="127.0.0.1") as cluster, \
            Client(cluster) as client:
        client.wait_for_workers(workers)
        client.run(tsf.clear_problem_cache)  # imports tsfuzzy on every worker
        start_s = time.perf_counter() - t0
        cpu0 = client.run(time.process_time)
        t0 = time.perf_counter()
        dist = regions.feasibility_grid(family, a, b, tsf.methods.REGION_METHODS,
                                        executor=client.get_executor(), **kw)
        dist_s = time.perf_counter() - t0
        cpu1 = client.run(time.process_time)
        info = client.run(tsf.problem_cache_info)
    counts = [info[w] for w in sorted(info)]
    worker_cpu = [cpu1[w] - cpu0[w] for w in sorted(info)]

    equal = _same(serial.feasible, dist.feasible) and _same(serial.certified, dist.certified)
    differing = sum(int(np.sum((serial.feasible[m] != dist.feasible[m])
                               | (serial.certified[m] != dist.certified[m])))
                    for m in tsf.methods.REGION_METHODS)
    n_structures = len(tsf.methods.REGION_METHODS)
    return {
        "grid": f"{side} x {side}",
        "points": side * side,
        "methods": list(tsf.methods.REGION_METHODS),
        "designs": serial.n_designs,
        "tasks": len(tsf.methods.REGION_METHODS) * side,
        "workers": workers,
        "threads_per_worker": 1,
        "dask": metadata.version("dask"),
        "distributed": metadata.version("distributed"),
        "serial_s": serial_s,
        "cluster_start_s": start_s,
        "distributed_s": dist_s,
        "speedup": serial_s / dist_s,
        "speedup_with_start": serial_s / (start_s + dist_s),
        "serial_cpu_s": serial_cpu,
        "worker_cpu_s": worker_cpu,
        "grids_equal": bool(equal),
        "differing_designs": differing,
        "max_margin_difference": _largest_difference(serial.margin, dist.margin),
        "max_decrease_difference": _largest_difference(serial.max_decrease,
                                                       dist.max_decrease),
        "feasible_counts": {m: serial.count(m) for m in tsf.methods.REGION_METHODS},
        "serial_compiles": serial_compiles,
        "worker_compiles": [c.misses for c in counts],
        "worker_designs": [c.misses + c.hits for c in counts],
        "all_designs_on_workers": sum(c.misses + c.hits for c in counts)
        == dist.n_designs,
        "compiled_once_per_worker": all(c.misses == c.size <= n_structures
                                        for c in counts),
        "structures": n_structures,
    }


def report(res: dict) -> None:
    print(f"sweep: {res['grid']} (a, b) points x {len(res['methods'])} methods = "
          f"{res['designs']} designs with certificates, in {res['tasks']} tasks "
          f"(one per method and a)")
    print(f"serial:                                  {res['serial_s']:7.2f} s")
    print(f"LocalCluster({res['workers']} processes x {res['threads_per_worker']} thread), "
          f"dask {res['distributed']}:")
    print(f"  start-up (cluster, client, imports):   {res['cluster_start_s']:7.2f} s")
    print(f"  sweep on the running cluster:          {res['distributed_s']:7.2f} s")
    print(f"speed-up on the running cluster:         {res['speedup']:7.2f}")
    print(f"speed-up with the start-up included:     {res['speedup_with_start']:7.2f}")
    print(f"CPU time: serial {res['serial_cpu_s']:.1f} s; workers during the sweep "
          f"{[round(c, 1) for c in res['worker_cpu_s']]} s")
    print(f"grids identical (feasible, certified): {res['grids_equal']} "
          f"({res['differing_designs']} of {res['designs']} designs differ); largest "
          f"difference: margin {res['max_margin_difference']:.1e}, max decrease "
          f"{res['max_decrease_difference']:.1e}")
    print(f"compilations: serial {res['serial_compiles']} (for {res['structures']} problem "
          f"structures); per worker {res['worker_compiles']}, designs per worker "
          f"{res['worker_designs']} (all on the workers: {res['all_designs_on_workers']})")
    print(f"each worker compiled each structure at most once: "
          f"{res['compiled_once_per_worker']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=21, help="grid points per axis")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    res = run(args.side, args.workers)
    report(res)


if __name__ == "__main__":
    main()
