"""Time the certified bisection of the largest decay rate (issue 30, targets).

``tsfuzzy.search.largest_decay_rate`` bisects ``beta`` of ``Vdot <= -2 beta V`` between
certified verdicts; ``2 beta`` is a parameter of the compiled problem, so the first
design of a search compiles and every other re-solves the same problem (fast path) and
is certified (numpy re-evaluation of every block, or the Farkas check). For the quadratic
PDC and Theorem 2 without and with ``L``, on the paper's stabilization example at
``(a, b) = (0, 1)`` (``alpha = 0.04``, ``phi = 1``) and on Tanaka and Wang's pendulum
(two-rule model, ``alpha = 0.04``, ``phi = 5``), the script runs one search per method
and model after two searches that compile the problem and build the certificate's
coefficient map (the cache is then warm, as in any later search), and reports the designs, the certified bracket, and the total wall time of the
bisection (every design solved and certified; the search's final sampled decrease check
of its best design, ``check_s``, apart) against the total of Clarabel's own time over its
designs (target: at most 1.5), the same with the check, and per design (means).

Run:  .venv/bin/python benchmarks/decay_rate.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf

METHODS = ("quadratic", "global-noL", "global")
ALPHA = 0.04
RTOL = 1e-3
#: (name, model factory, phi, bracket of beta)
CASES = (("stabilization (0, 1)", lambda: tsf.examples.stabilization_example(0.0, 1.0),
          1.0, (0.0, 10.0)),
         ("pendulum", lambda: tsf.examples.inverted_pendulum().approximation, 5.0,
          (0.0, 20.0)))


def _search(model: tsf.TSModel, method: str, phi: float, bracket: tuple) -> dict:
    res = tsf.search.largest_decay_rate(model, method, alpha=ALPHA, phi=phi,
                                        bracket=bracket, rtol=RTOL)
    return {"method": method, "status": res.status, "best": res.best,
            "limit": None if not np.isfinite(res.limit) else res.limit,
            "certified": res.certified, "designs": res.n_designs,
            "undecided": res.n_undecided, "wall_s": res.wall_time,
            "check_s": res.check_time, "bisection_s": res.wall_time - res.check_time,
            "clarabel_s": res.solve_time,
            "ratio": (res.wall_time - res.check_time) / res.solve_time,
            "ratio_with_check": res.wall_time / res.solve_time,
            "per_design_wall_ms": 1e3 * (res.wall_time - res.check_time) / res.n_designs,
            "per_design_clarabel_ms": 1e3 * res.solve_time / res.n_designs}


def run() -> dict:
    """One warm search per model and method; return their figures."""
    out: dict = {"alpha": ALPHA, "rtol": RTOL, "cases": []}
    for name, factory, phi, bracket in CASES:
        model = factory()
        rows = []
        for method in METHODS:
            tsf.clear_problem_cache()
            t0 = time.perf_counter()
            # compiles; the second also builds the certificate's coefficient map (a
            # small problem builds it at its third design), a once-per-structure cost
            # that a short search (two designs, "above") would otherwise pay
            for _ in range(2):
                tsf.search.largest_decay_rate(model, method, alpha=ALPHA, phi=phi,
                                              bracket=bracket, rtol=0.5)
            first = time.perf_counter() - t0
            row = _search(model, method, phi, bracket)
            row["compiling_search_s"] = first
            row["compilations"] = tsf.problem_cache_info().misses
            rows.append(row)
        out["cases"].append({"model": name, "phi": phi, "bracket": list(bracket),
                             "searches": rows})
    return out


def report(res: dict) -> None:
    """Print the figures of :func:`run`."""
    print(f"largest certified decay rate, alpha = {res['alpha']}, rtol = {res['rtol']}")
    print(f"{'model':<22} {'method':<11} {'status':<11} {'beta':>8} {'limit':>8} "
          f"{'designs':>7} {'undec.':>6} {'bisect [s]':>10} {'Clarabel [s]':>13} "
          f"{'ratio':>6} {'check [s]':>9} {'per design [ms]':>16}")
    for case in res["cases"]:
        for s in case["searches"]:
            limit = "-" if s["limit"] is None else f"{s['limit']:.4g}"
            print(f"{case['model']:<22} {s['method']:<11} {s['status']:<11} "
                  f"{s['best']:>8.4g} {limit:>8} {s['designs']:>7} {s['undecided']:>6} "
                  f"{s['bisection_s']:>10.3f} {s['clarabel_s']:>13.3f} {s['ratio']:>6.2f} "
                  f"{s['check_s']:>9.3f} "
                  f"{s['per_design_wall_ms']:>7.1f} / {s['per_design_clarabel_ms']:.1f}")
    print("target: bisection wall / Clarabel <= 1.5 over a search (the compiled problem "
          "reused); per design: wall / Clarabel")


def main() -> None:
    report(run())


if __name__ == "__main__":
    main()
