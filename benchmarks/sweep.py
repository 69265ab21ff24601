"""Time ``design_global`` over a sweep of the paper's (a, b) plane.

Prints the wall time per design, Clarabel's own time per design and their ratio, and the
time of both certificates (with the gains' recovery), so that what a design adds beyond
Clarabel and its certificates is measured against issue 39's target, 0.5 ms plus 0.2
times Clarabel's time (which replaced the earlier ratio target of 1.5). The
first design of the sweep compiles the cvxpy problem; it is timed separately, so the
per-design figures are those of the re-solves through the compiled problem.

Run:  .venv/bin/python benchmarks/sweep.py [--points N]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy.paper import examples

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import time_spent


def run(points: int = 400) -> dict:
    """Run the sweep; return its figures as a dict.

    The sweep is run twice: as a user runs it, and with the Farkas check of the designs
    that are not feasible left out (``tsfuzzy._solve._infeasibility`` replaced by a
    no-op), so that its share of the wall time is measured in the same run.
    """
    res = _sweep(points)
    real = _solve._infeasibility
    _solve._infeasibility = lambda *args, **kwargs: None
    try:
        bare = _sweep(points)
    finally:
        _solve._infeasibility = real
    res.update(wall_ms_without_farkas=bare["wall_ms"],
               clarabel_ms_without_farkas=bare["clarabel_ms"],
               ratio_without_farkas=bare["ratio"])
    return res


def _sweep(points: int) -> dict:
    side = int(np.ceil(np.sqrt(points)))
    grid = [(a, b) for a in np.linspace(0, 10, side) for b in np.linspace(1, 2, side)]

    tsf.clear_problem_cache()
    # the time of both certificates and the gains' recovery (tsfuzzy._solve._outcome),
    # so that what the design adds beyond Clarabel and its certificates is measured
    with time_spent(_solve, "_outcome") as spent:
        return _grid(grid, spent)


def _grid(grid: list, spent: list) -> dict:
    t0 = time.perf_counter()
    first = tsf.design_global(examples.stabilization_example(*grid[0]), alpha=0.04, phi=1.0)
    compile_s = time.perf_counter() - t0

    wall, clarabel, feasible = [], [], 0
    spent[0] = 0.0
    t_all = time.perf_counter()
    for a, b in grid[1:]:
        d = tsf.design_global(examples.stabilization_example(a, b), alpha=0.04, phi=1.0)
        wall.append(d.wall_time)
        clarabel.append(d.solve_time)
        feasible += d.feasible
    loop_s = time.perf_counter() - t_all
    wall_ms = 1e3 * float(np.mean(wall))
    clar_ms = 1e3 * float(np.mean(clarabel))
    cert_ms = 1e3 * spent[0] / len(wall)
    return {"designs": len(grid), "feasible": int(feasible + first.feasible),
            "first_design_ms": 1e3 * compile_s, "wall_ms": wall_ms,
            "clarabel_ms": clar_ms, "ratio": wall_ms / clar_ms,
            "certificate_ms": cert_ms, "rest_ms": wall_ms - clar_ms - cert_ms,
            "rest_target_ms": 0.5 + 0.2 * clar_ms,
            "loop_ms": 1e3 * loop_s / (len(grid) - 1)}


def report(res: dict) -> None:
    print(f"machine: {platform.machine()}, {platform.python_implementation()} "
          f"{platform.python_version()}")
    print(f"designs: {res['designs']} (a, b) points, Theorem 2 with derivative gain; "
          f"{res['feasible']} feasible")
    print(f"first design (compiles the problem): {res['first_design_ms']:.1f} ms")
    print(f"wall time per design:      {res['wall_ms']:.3f} ms")
    print(f"Clarabel time per design:  {res['clarabel_ms']:.3f} ms")
    print(f"ratio wall / Clarabel:     {res['ratio']:.2f}")
    if "rest_ms" in res:
        print(f"certificates (both halves) and the gains' recovery: "
              f"{res['certificate_ms']:.3f} ms; the rest beyond Clarabel: "
              f"{res['rest_ms']:.3f} ms (target <= 0.5 ms + 0.2 x Clarabel = "
              f"{res['rest_target_ms']:.3f} ms)")
    if "ratio_without_farkas" in res:
        print(f"without the Farkas check of the infeasible designs: wall "
              f"{res['wall_ms_without_farkas']:.3f} ms, Clarabel "
              f"{res['clarabel_ms_without_farkas']:.3f} ms, ratio "
              f"{res['ratio_without_farkas']:.2f}")
    print(f"loop time per design (incl. model construction): {res['loop_ms']:.3f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400, help="(a, b) points (>= 200)")
    args = parser.parse_args()
    report(run(args.points))


if __name__ == "__main__":
    main()
