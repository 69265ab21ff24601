"""What the Farkas certificate of infeasibility decides, and what it costs.

Three measurements:

* **The paper's grid.** The 21 x 21 grid of chapter 4 (a in [0, 10], b in [1, 2],
  alpha = 0.04, |hdot| <= 1) with the four methods: the verdicts (feasible, infeasible,
  no_margin, undecided), the undecided points farther than 0.01 in b from the certified
  frontier (bisection to 1e-3 at the grid's a), and the cost of certifying: the time
  spent in the Farkas check (coefficients, projection, Cholesky proofs) against the
  grid's wall time and against Clarabel's own time. The grid is run once without the
  decrease check (``certify=False``), so that the designs and their two certificates are
  what is timed.
* **Random problems.** Theorem 2 (with and without L), the null-sum condition and the
  quadratic PDC on random models of r = 2..4 rules, n = 2..4 states (m = 1), drawn
  independently (most are infeasible) and near a common pair (most are feasible): how
  many each certificate decides.
* **An infeasible r = 6, n = 6 design.** A random model of ``scaling.py``'s generator
  with independent rules (spread 3), on which Theorem 2 is infeasible: the wall time of
  the design with its certificate, Clarabel's time and the certificate's.

Run:  .venv/bin/python benchmarks/farkas.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Self

import numpy as np

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy.paper import examples

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scaling

FAMILY = examples.stabilization_example
METHODS = tsf.methods.REGION_METHODS


class _Timer:
    """Wraps ``tsfuzzy._solve._infeasibility`` (the Farkas check of a design that is
    not feasible) and adds up its time."""

    def __init__(self) -> None:
        self.total = 0.0
        self.calls = 0
        self._real = _solve._infeasibility

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return self._real(*args, **kwargs)
        finally:
            self.total += time.perf_counter() - t0
            self.calls += 1

    def __enter__(self) -> Self:
        _solve._infeasibility = self
        return self

    def __exit__(self, *exc) -> None:
        _solve._infeasibility = self._real


def paper_grid() -> dict:
    a = np.linspace(0.0, 10.0, 21)
    b = np.linspace(1.0, 2.0, 21)
    tsf.clear_problem_cache()
    clarabel_s = []
    real_solve = _solve.solve_and_certify

    def recorded(*args, **kwargs):
        out = real_solve(*args, **kwargs)
        clarabel_s.append(out.solve_time)
        return out

    _solve.solve_and_certify = recorded
    try:
        with _Timer() as timer:
            t0 = time.perf_counter()
            grid = tsf.regions.feasibility_grid(FAMILY, a, b, METHODS, certify=False)
            wall = time.perf_counter() - t0
    finally:
        _solve.solve_and_certify = real_solve
    front = tsf.regions.frontier(FAMILY, a, METHODS, tol=1e-3, certify=False)
    counts, far_undecided, kinds = {}, {}, {}
    for m in METHODS:
        counts[m] = grid.counts(m)
        kinds[m] = grid.kinds(m)
        dist = np.abs(b[None, :] - front.b_max[m][:, None])
        far_undecided[m] = int((grid.undecided(m) & (dist > 0.01)).sum())
    clarabel = float(np.nansum(clarabel_s))
    return {"designs": grid.n_designs, "counts": counts, "kinds": kinds,
            "undecided_far_from_frontier": far_undecided,
            "frontier_status": {m: sorted(set(front.status[m].tolist())) for m in METHODS},
            "frontier_undecided": {m: int(front.n_undecided[m].sum()) for m in METHODS},
            "grid_wall_s": wall, "clarabel_s": clarabel, "farkas_s": timer.total,
            "farkas_checks": timer.calls, "farkas_share_of_wall": timer.total / wall,
            "farkas_share_of_clarabel": timer.total / clarabel}


def random_problems(per_size: int = 6) -> dict:
    rng = np.random.default_rng(20261217)
    out = {m: dict.fromkeys(tsf.results.DESIGN_VERDICTS, 0) for m in METHODS}
    kinds = {m: {"exact": 0, "bounded": 0} for m in METHODS}
    for r in (2, 3, 4):
        for n in (2, 3, 4):
            for k in range(per_size):
                if k % 2:  # near a common pair: mostly feasible
                    model = scaling.random_model(r, n, 1, rng)
                else:      # independent rules: mostly infeasible
                    model = tsf.TSModel(rng.normal(size=(r, n, n)),
                                        rng.normal(size=(r, n, 1)))
                for m in METHODS:
                    d = tsf.designs.design_method(m, model, alpha=0.1, phi=1.0)
                    out[m][d.verdict] += 1
                    if d.verdict in tsf.results.RULED_OUT:
                        kinds[m][d.infeasibility.kind] += 1
    return {"models": 9 * per_size, "sizes": "r, n in {2, 3, 4}, m = 1", "verdicts": out,
            "kinds": kinds}


def large_infeasible(seed: int = 0, tries: int = 5) -> dict:
    rng = np.random.default_rng(seed)
    tsf.clear_problem_cache()
    first = None
    for k in range(tries):
        model = scaling.random_model(6, 6, 1, rng, spread=3.0)
        with _Timer() as timer:
            d = tsf.design_global(model, alpha=scaling.ALPHA, phi=scaling.PHI)
        record = {"try": k + 1, "verdict": d.verdict, "status": d.status,
                  "wall_s": d.wall_time, "clarabel_s": d.solve_time,
                  "certificate_s": timer.total,
                  "min_eig": d.infeasibility.min_eig if d.infeasibility else None,
                  "kind": d.infeasibility.kind if d.infeasibility else None,
                  "reduced": bool(d.infeasibility.reduced) if d.infeasibility else None}
        if first is None:
            first = record  # the first design builds the problem
        if d.verdict in tsf.results.RULED_OUT:
            record["first_design_wall_s"] = first["wall_s"]
            return record
    return {**record, "note": f"no infeasible model in {tries} draws"}


def run() -> dict:
    return {"paper_grid": paper_grid(), "random": random_problems(),
            "r6_n6_infeasible": large_infeasible()}


def report(res: dict) -> None:
    g = res["paper_grid"]
    print(f"paper's grid: {g['designs']} designs in {g['grid_wall_s']:.1f} s "
          f"(Clarabel {g['clarabel_s']:.1f} s)")
    for m, c in g["counts"].items():
        print(f"  {m:>10}: {c}, infeasible by kind {g['kinds'][m]}; undecided farther than "
              f"0.01 from the frontier: {g['undecided_far_from_frontier'][m]} (target 0)")
    print(f"  Farkas checks: {g['farkas_checks']} in {g['farkas_s']:.2f} s = "
          f"{100 * g['farkas_share_of_wall']:.1f} % of the grid's wall time (target <= 30 %), "
          f"{100 * g['farkas_share_of_clarabel']:.1f} % of Clarabel's time")
    print(f"  frontier: {g['frontier_status']}, undecided met {g['frontier_undecided']}")
    r = res["random"]
    print(f"random problems ({r['models']} models, {r['sizes']}):")
    for m, c in r["verdicts"].items():
        print(f"  {m:>10}: {c}, infeasible by kind {r['kinds'][m]}")
    x = res["r6_n6_infeasible"]
    print(f"r = 6, n = 6 Theorem 2 ({x['verdict']}, draw {x['try']}): {x['wall_s']:.2f} s "
          f"with its certificate (target <= 6 s): Clarabel {x['clarabel_s']:.2f} s, "
          f"certificate {x['certificate_s']:.2f} s")


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    report(run())


if __name__ == "__main__":
    main()
