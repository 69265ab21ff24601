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
designs (target: at most 1.5), the same with the check, and per design (means), from the
median of ``REPEATS`` timed searches (with the smallest and largest ratio); and,
on both models, where a design's time goes (timers around the numpy re-evaluation, the
Farkas check, the coefficient map and the solve path, over five more searches), with
the Farkas check's time per call split by its outcome (certified infeasible, or
undecided), and the *certificate's floor*: ``1 + (re-evaluation + Farkas check) /
Clarabel``, the ratio a search would have if nothing but Clarabel and the certificate
took any time (above 1.5, the target cannot be met with the certificate as it is), and
the same with Clarabel's Python interface added (the time of its run beyond its own
``solve_time``: the data handed over and the answer read back).

Run:  .venv/bin/python benchmarks/decay_rate.py
"""

from __future__ import annotations

import time
from collections import defaultdict
from contextlib import contextmanager

import numpy as np

import tsfuzzy as tsf
import tsfuzzy._solve as solve_layer
from tsfuzzy._solve import fast_path
from tsfuzzy._solve import problem as compiled_problem
from tsfuzzy.paper import examples

METHODS = ("quadratic", "global-noL", "global")
ALPHA = 0.04
RTOL = 1e-3
#: Timed searches per model and method: the one of median ratio is recorded, with the
#: smallest and largest ratio (this machine's speed drifts between runs)
REPEATS = 5
#: (name, model factory, phi, bracket of beta)
CASES = (("stabilization (0, 1)", lambda: examples.stabilization_example(0.0, 1.0),
          1.0, (0.0, 10.0)),
         ("pendulum", lambda: examples.inverted_pendulum().approximation, 5.0,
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


#: The parts of a design timed by :func:`breakdown` (where they live in ``tsfuzzy``).
PARTS = (("the numpy re-evaluation (feasible half)", solve_layer, "primal"),
         ("the Farkas check (not feasible)", solve_layer, "_infeasibility"),
         ("the coefficient map (blocks at the data)", compiled_problem.Compiled,
          "coefficients"),
         ("the solve path (data map, Clarabel, read-back)", compiled_problem.Compiled,
          "solve"))
#: Clarabel's run inside the solve path: its Python interface (the data handed to the
#: solver and its answer read back) is what that run takes beyond Clarabel's solve_time.
INTERFACE = ("Clarabel's Python interface (outside its solve_time)", fast_path,
             "run_clarabel")


@contextmanager
def _timed(parts: tuple, acc: dict):
    """Wrap each part's function with a timer adding to ``acc`` (restored after)."""
    saved = []
    for label, owner, name in parts:
        f = getattr(owner, name)
        saved.append((owner, name, f))

        def timed(*args, _f=f, _label=label, **kwargs):
            t = time.perf_counter()
            try:
                return _f(*args, **kwargs)
            finally:
                acc[_label] += time.perf_counter() - t
        setattr(owner, name, timed)
    try:
        yield
    finally:
        for owner, name, f in saved:
            setattr(owner, name, f)


def breakdown(model: tsf.TSModel, method: str, phi: float, bracket: tuple,
              repeats: int = 5) -> dict:
    """Where a design's time goes, per design (ms), over ``repeats`` warm searches (after
    the two warm-up searches of :func:`run`):
    Clarabel's own time, the parts of :data:`PARTS` (the solve path without Clarabel),
    and the rest (validation, posing, the result objects, the bisection)."""
    tsf.clear_problem_cache()
    for _ in range(2):  # warm, as in run(): the compilation and the coefficient map
        tsf.search.largest_decay_rate(model, method, alpha=ALPHA, phi=phi,
                                      bracket=bracket, rtol=0.5)
    acc: dict = defaultdict(float)
    farkas: dict = {"infeasible": [0, 0.0], "undecided": [0, 0.0]}
    check = solve_layer._infeasibility

    def split(out, *args, **kwargs):  # inside the timer of PARTS: the same calls
        t = time.perf_counter()
        try:
            return check(out, *args, **kwargs)
        finally:
            kind = farkas["infeasible" if out.verdict == "infeasible" else "undecided"]
            kind[0] += 1
            kind[1] += time.perf_counter() - t

    n = 0
    wall = clarabel = 0.0
    solve_layer._infeasibility = split
    try:
        with _timed(PARTS + (INTERFACE,), acc):
            for _ in range(repeats):
                res = tsf.search.largest_decay_rate(model, method, alpha=ALPHA, phi=phi,
                                                    bracket=bracket, rtol=RTOL)
                n += res.n_designs
                wall += res.wall_time - res.check_time
                clarabel += res.solve_time
    finally:
        solve_layer._infeasibility = check
    path, iface = PARTS[-1][0], INTERFACE[0]
    out = {"Clarabel's own time": clarabel}
    out.update({label: acc[label] for label, _, _ in PARTS[:-1]})
    out[iface] = acc[iface] - clarabel
    out[path + " without Clarabel's run"] = acc[path] - acc[iface]
    out["the rest (validation, posing, results, bisection)"] = \
        wall - sum(acc[label] for label, _, _ in PARTS)
    certificate = acc[PARTS[0][0]] + acc[PARTS[1][0]]
    return {"method": method, "designs": n, "wall_ms": 1e3 * wall / n,
            "parts_ms": {k: 1e3 * v / n for k, v in out.items()},
            "farkas_calls": {k: {"calls": c, "ms_per_call": 1e3 * t / c if c else None}
                             for k, (c, t) in farkas.items()},
            "certificate_floor": 1.0 + certificate / clarabel,
            "floor_with_interface": 1.0 + (certificate + out[iface]) / clarabel}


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
            runs = sorted((_search(model, method, phi, bracket) for _ in range(REPEATS)),
                          key=lambda row: row["ratio"])
            row = runs[len(runs) // 2]
            row["repeats"] = REPEATS
            row["ratio_range"] = [runs[0]["ratio"], runs[-1]["ratio"]]
            row["compiling_search_s"] = first
            row["compilations"] = tsf.problem_cache_info().misses
            rows.append(row)
        out["cases"].append({"model": name, "phi": phi, "bracket": list(bracket),
                             "searches": rows})
    out["breakdowns"] = []
    for name, factory, phi, bracket in CASES:
        model = factory()
        out["breakdowns"].append({"model": name, "searches": [
            breakdown(model, method, phi, bracket) for method in METHODS]})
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
                  f"{s['per_design_wall_ms']:>7.1f} / {s['per_design_clarabel_ms']:.1f}"
                  f"   (ratio {s['ratio_range'][0]:.2f}-{s['ratio_range'][1]:.2f} over "
                  f"{s['repeats']} searches)")
    print("target: bisection wall / Clarabel <= 1.5 over a search (the compiled problem "
          "reused; the search of median ratio); per design: wall / Clarabel")
    for bd in res["breakdowns"]:
        print(f"where a design's time goes ({bd['model']}, per design, ms; timers around "
              f"each part):")
        for s in bd["searches"]:
            parts = ", ".join(f"{k} {v:.2f}" for k, v in s["parts_ms"].items())
            print(f"  {s['method']:<11} {s['wall_ms']:.2f} = {parts}")
            calls = ", ".join(f"{k} {v['calls']} x {v['ms_per_call']:.2f} ms"
                              for k, v in s["farkas_calls"].items() if v["calls"])
            print(f"  {'':<11} Farkas checks: {calls or 'none'}; the certificate's floor "
                  f"(1 + certificate / Clarabel): {s['certificate_floor']:.2f}, with "
                  f"Clarabel's interface: {s['floor_with_interface']:.2f}")


def main() -> None:
    report(run())


if __name__ == "__main__":
    main()
