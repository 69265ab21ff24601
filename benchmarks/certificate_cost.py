"""What the certificates cost on large designs: both halves against Clarabel (issue 39).

Theorem 2 (``design_global``) at r = 6, n = 6 and at r = 8, n = 3 (m = 1), on random
models of ``scaling.py``'s generator: two near a common pair (spread 0.1, mostly
feasible: the feasible half is timed) and two with independent rules (spread 3, mostly
infeasible: the Farkas certificate is timed). Each model is designed twice, at
alpha = 0.04 and 0.05 (phi = 1); the second design re-uses the compiled problem, so its
time beyond Clarabel's (``wall - Design.solve_time``: posing the new data, the numpy
checks of either half, the recovery of the gains) is an upper bound of what the
certificate costs. Target: the median of that time over Clarabel's at most 0.5 at each
size.

Run:  .venv/bin/python benchmarks/certificate_cost.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import tsfuzzy as tsf

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scaling

SIZES = ((6, 6), (8, 3))
SPREADS = (0.1, 0.1, 3.0, 3.0)
ALPHAS = (0.04, 0.05)
TARGET = 0.5


def one_size(r: int, n: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    rows = []
    for spread in SPREADS:
        model = scaling.random_model(r, n, 1, rng, spread=spread)
        for k, alpha in enumerate(ALPHAS):
            t0 = time.perf_counter()
            d = tsf.design_global(model, alpha=alpha, phi=1.0)
            wall = time.perf_counter() - t0
            rows.append({"spread": spread, "alpha": alpha, "first": k == 0,
                         "verdict": d.verdict, "wall_s": wall,
                         "clarabel_s": d.solve_time,
                         "beyond_ratio": (wall - d.solve_time) / d.solve_time})
    resolves = [x for x in rows if not x["first"]]
    by = {}
    for v in sorted({x["verdict"] for x in resolves}):
        ratios = [x["beyond_ratio"] for x in resolves if x["verdict"] == v]
        by[v] = {"designs": len(ratios), "median_ratio": float(np.median(ratios))}
    return {"r": r, "n": n, "designs": rows,
            "median_ratio": float(np.median([x["beyond_ratio"] for x in resolves])),
            "median_clarabel_s": float(np.median([x["clarabel_s"] for x in resolves])),
            "by_verdict": by, "target": TARGET}


def run() -> dict:
    return {"sizes": [one_size(r, n, 390 + r) for r, n in SIZES]}


def report(res: dict) -> None:
    for s in res["sizes"]:
        print(f"r = {s['r']}, n = {s['n']}: Clarabel median {s['median_clarabel_s']:.2f} s; "
              f"time beyond Clarabel over Clarabel, median {s['median_ratio']:.3f} "
              f"(target <= {s['target']})")
        for v, b in s["by_verdict"].items():
            print(f"  {v}: {b['designs']} re-solved designs, median ratio "
                  f"{b['median_ratio']:.3f}")


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    report(run())


if __name__ == "__main__":
    main()
