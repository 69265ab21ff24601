"""The (a, b) stabilization sweep, serially and on a two-process pool.

Runs :func:`tsfuzzy.regions.feasibility_grid` over the paper's (a, b) plane (section
3.1.1: a in [0, 10], b in [1, 2], alpha = 0.04, |hdot_k| <= 1, the four methods, with the
decrease certificate of every feasible design, as in chapter 4) twice: once serially and
once with ``executor=concurrent.futures.ProcessPoolExecutor(2)``. Prints both wall times,
the speed-up, and whether the two grids are identical.

It also checks the claim that the compiled cvxpy problem is built once per worker
process, from the package's own counters (:func:`tsfuzzy.designs.problem_cache_info`:
every design asks the cache once; a miss is one compilation). Each process starts with an
empty cache, so a process that compiles each of the four structures once reports four
compilations. After the sweep, a few short tasks ask the workers for their counters.

Run:  .venv/bin/python benchmarks/parallel_sweep.py [--side N] [--workers W]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import tsfuzzy as tsf
from tsfuzzy import regions
from tsfuzzy.paper import examples

ALPHA, PHI = 0.04, 1.0


def _worker_counts(_: int) -> tuple[int, int, int]:
    """(pid, compilations, designs) of the process that runs this task."""
    time.sleep(0.2)  # keep this worker busy so that the others take the next tasks
    info = tsf.designs.problem_cache_info()
    return os.getpid(), info.misses, info.hits + info.misses


def _same(x: dict, y: dict) -> bool:
    return all(np.array_equal(x[k], y[k], equal_nan=True) for k in x)


def run(side: int = 21, workers: int = 2) -> dict:
    """Run the sweep both ways; return the figures as a dict."""
    a = np.linspace(0.0, 10.0, side)
    b = np.linspace(1.0, 2.0, side)
    family = examples.stabilization_example
    kw = {"alpha": ALPHA, "phi": PHI, "certify": True}

    tsf.clear_problem_cache()
    t0 = time.perf_counter()
    serial = regions.feasibility_grid(family, a, b, tsf.methods.REGION_METHODS, **kw)
    serial_s = time.perf_counter() - t0
    serial_info = tsf.designs.problem_cache_info()

    # A forked worker would inherit the parent's compiled problems: start empty.
    tsf.clear_problem_cache()
    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers, initializer=tsf.clear_problem_cache) as pool:
        parallel = regions.feasibility_grid(family, a, b, tsf.methods.REGION_METHODS, executor=pool,
                                            **kw)
        parallel_s = time.perf_counter() - t0
        worker_counts = {pid: (c, d) for pid, c, d in pool.map(_worker_counts,
                                                               range(4 * workers))}

    equal = (_same(serial.feasible, parallel.feasible)
             and _same(serial.certified, parallel.certified))
    margin_diff = max(float(np.nanmax(np.abs(serial.margin[m] - parallel.margin[m])))
                      for m in tsf.methods.REGION_METHODS)
    n_structures = len(tsf.methods.REGION_METHODS)
    return {
        "grid": f"{side} x {side}",
        "points": side * side,
        "methods": list(tsf.methods.REGION_METHODS),
        "designs": serial.n_designs,
        "tasks": len(tsf.methods.REGION_METHODS) * side,
        "workers": workers,
        "start_method": multiprocessing.get_start_method(),
        "serial_s": serial_s,
        "parallel_s": parallel_s,
        "speedup": serial_s / parallel_s,
        "grids_equal": bool(equal),
        "max_margin_difference": margin_diff,
        "feasible_counts": {m: serial.count(m) for m in tsf.methods.REGION_METHODS},
        "serial_compiles": serial_info.misses,
        "worker_compiles": [c for c, _ in worker_counts.values()],
        "worker_designs": [d for _, d in worker_counts.values()],
        "compiled_once_per_worker": all(c <= n_structures for c, _ in worker_counts.values()),
        "structures": n_structures,
    }


def report(res: dict) -> None:
    print(f"sweep: {res['grid']} (a, b) points x {len(res['methods'])} methods = "
          f"{res['designs']} designs with certificates, in {res['tasks']} tasks "
          f"(one per method and a)")
    print(f"serial:                       {res['serial_s']:7.2f} s")
    print(f"ProcessPoolExecutor({res['workers']}), {res['start_method']}:   "
          f"{res['parallel_s']:7.2f} s  (pool start-up included)")
    print(f"speed-up:                     {res['speedup']:7.2f}")
    print(f"grids identical (feasible, certified): {res['grids_equal']}; "
          f"largest margin difference {res['max_margin_difference']:.1e}")
    print(f"compilations: serial {res['serial_compiles']} (for {res['structures']} problem "
          f"structures); per worker {res['worker_compiles']}, designs per worker "
          f"{res['worker_designs']}")
    print(f"compiled problem built once per worker process: "
          f"{res['compiled_once_per_worker']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=21, help="grid points per axis")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    report(run(args.side, args.workers))


if __name__ == "__main__":
    main()
