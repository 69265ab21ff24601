"""Time a sweep over the derivative bound ``phi`` of Theorem 2 (issue 13, item 3).

On a model with r = 3 rules and n = 2 states (m = 1: the two rules of the paper's example
at (a, b) = (8, 1.4) and their midpoint as a third rule, so that Theorem 2's largest
``phi`` is finite; random models of ``scaling.py`` are feasible at every ``phi`` or at
none) ``design_global`` is run at 20 values of ``phi`` from 0.1 to 40 (symmetric bounds,
crossing the frontier), then at 20 asymmetric boxes ``lower = -phi (1, 1/2, 1/4)``,
``upper = phi (1/4, 1/2, 1)``:

* *reused*: the cache is cleared once; the first design compiles, the others re-solve the
  same compiled problem (the vertex values are parameters). The wall time and Clarabel's
  own time per design are the medians over the designs after the first;
* *fresh*: the cache is cleared before every design, so each one compiles (what every
  new ``phi`` cost before the vertex values became parameters).

Both runs must give the same answers: the script reports how many feasible flags differ
(0 expected) and the largest difference of the certified margins. It also counts the
compilations of ``tsfuzzy.search.largest_phi`` on the same model.

*Infeasible sweep* (issue 28): 20 designs of Theorem 2 at ``phi`` from 0.1 to 3 on a
random model of r = 3, n = 2 (``examples.random_model(INFEASIBLE_SEED, 3, 2, 1)``),
where every design is infeasible, so that each one pays for its Farkas check. The first
design compiles; over the others (one compiled problem, the coefficients of the
structure extracted once for the Farkas check of every design) the script reports the
total wall time against the total of Clarabel's own time (target: at most 1.5), the
verdict counts, and the time to extract the coefficients of the structure once
(``Compiled.coefficient_map``, the median of ``EXTRACT_REPEATS`` builds) against one
Clarabel solve (the median over the designs; target: at most one solve).

*Another entry cached* (issue 38, item 5): the same infeasible sweep timed (a) with the
cache holding only the sweep's own compiled problem, and (b) after one design of
Theorem 2 at r = ``OTHER_R`` (``examples.random_model(OTHER_SEED, OTHER_R, 2, 1)``)
is cached as well. The cache reads the sizes its entries report, so the other entry
should cost the sweep nothing (it used to pay walks of the object graph once another
entry was held): the script reports the medians of ``OTHER_REPEATS`` runs of each (the
runs alternate) and their ratio (target: at most 1.10), for the whole sweep (its first
design, which compiles, included) and for the designs after the first.

Run:  .venv/bin/python benchmarks/phi_sweep.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf
from tsfuzzy.paper import examples

R, N, M = 3, 2, 1
A_B = (8.0, 1.4)
ALPHA = 0.04
POINTS = 20
#: The seed of the random r = 3, n = 2 model of the infeasible sweep (every one of its
#: 20 designs is certified infeasible).
INFEASIBLE_SEED = 4
INFEASIBLE_PHI = (0.1, 3.0)
#: Builds of the structure's coefficient map timed (their median is recorded).
EXTRACT_REPEATS = 5
#: The other entry of the cache in the sweep timed with and without it: Theorem 2 on
#: ``random_model(OTHER_SEED, OTHER_R, 2, 1)``; each run timed this many times.
OTHER_SEED, OTHER_R = 1, 6
OTHER_REPEATS = 5


def three_rule_model() -> tsf.TSModel:
    """The paper's two rules at ``A_B`` and their midpoint."""
    base = examples.stabilization_example(*A_B)
    return tsf.TSModel(list(base.A) + [0.5 * (base.A[0] + base.A[1])],
                       list(base.B) + [0.5 * (base.B[0] + base.B[1])])


def _sweep(model: tsf.TSModel, bounds: list[dict], fresh: bool) -> dict:
    tsf.clear_problem_cache()
    designs, start = [], time.perf_counter()
    for kw in bounds:
        if fresh:
            tsf.clear_problem_cache()
        designs.append(tsf.design_global(model, alpha=ALPHA, **kw))
    elapsed = time.perf_counter() - start
    info = tsf.problem_cache_info()
    rest = designs[1:] if not fresh else designs
    wall = float(np.median([d.wall_time for d in rest]))
    clar = float(np.median([d.solve_time for d in rest]))
    return {"designs": designs, "first_design_ms": 1e3 * designs[0].wall_time,
            "wall_ms": 1e3 * wall, "clarabel_ms": 1e3 * clar, "ratio": wall / clar,
            "total_s": elapsed,
            "compilations": info.misses if not fresh else len(bounds),
            "cache_hits": info.hits}


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def infeasible_sweep(points: int = POINTS, seed: int = INFEASIBLE_SEED) -> dict:
    """Theorem 2 at ``points`` values of ``phi`` on a random model where every design is
    infeasible: totals after the first design, verdict counts, the extraction of the
    coefficients of the structure."""
    model = examples.random_model(seed, R, N, M)
    phis = np.geomspace(*INFEASIBLE_PHI, points)
    tsf.clear_problem_cache()
    designs, start = [], time.perf_counter()
    for phi in phis:
        designs.append(tsf.design_global(model, alpha=ALPHA, phi=float(phi)))
    elapsed = time.perf_counter() - start
    rest = designs[1:]
    wall = sum(d.wall_time for d in rest)
    clar = sum(d.solve_time for d in rest)
    verdicts: dict[str, int] = {}
    for d in designs:
        verdicts[d.verdict] = verdicts.get(d.verdict, 0) + 1
    # the extraction of the structure's coefficients, timed again on the compiled problem
    # (the median of EXTRACT_REPEATS builds, as Clarabel's time is a median over designs)
    prob = _compiled_of_sweep()
    builds = []
    for _ in range(EXTRACT_REPEATS):
        t0 = time.perf_counter()
        prob.coefficient_map()
        builds.append(time.perf_counter() - t0)
    extract = _median(builds)
    one_solve = _median([d.solve_time for d in rest])
    return {"seed": seed, "r": R, "n": N, "m": M, "alpha": ALPHA, "points": points,
            "phi_range": [float(phis[0]), float(phis[-1])], "verdicts": verdicts,
            "paths": sorted({d.path for d in designs}),
            "first_design_ms": 1e3 * designs[0].wall_time,
            "wall_s": wall, "clarabel_s": clar, "ratio": wall / clar,
            "per_design_wall_ms": 1e3 * _median([d.wall_time for d in rest]),
            "per_design_clarabel_ms": 1e3 * one_solve,
            "extract_ms": 1e3 * extract, "extract_over_solve": extract / one_solve,
            "extract_repeats": EXTRACT_REPEATS, "extract_max_ms": 1e3 * max(builds),
            "total_s": elapsed}


def _timed_sweep(model: tsf.TSModel, phis: np.ndarray) -> tuple[float, float, int]:
    """``(whole, rest, compilations)``: the wall time of the designs of Theorem 2 at
    ``phis`` (s; ``rest``: those after the first) and the cache's misses meanwhile."""
    misses = tsf.problem_cache_info().misses
    start = time.perf_counter()
    first = tsf.design_global(model, alpha=ALPHA, phi=float(phis[0]))
    after_first = time.perf_counter()
    for phi in phis[1:]:
        tsf.design_global(model, alpha=ALPHA, phi=float(phi))
    end = time.perf_counter()
    if first.verdict != "infeasible":  # pragma: no cover - the model is chosen so
        raise RuntimeError(f"expected an infeasible design, got {first.verdict}")
    return end - start, end - after_first, tsf.problem_cache_info().misses - misses


def other_entry(points: int = POINTS, seed: int = INFEASIBLE_SEED,
                repeats: int = OTHER_REPEATS) -> dict:
    """The infeasible sweep alone in the cache and after one design at r = ``OTHER_R``:
    medians of ``repeats`` runs each (alternating), and their ratios."""
    model = examples.random_model(seed, R, N, M)
    other = examples.random_model(OTHER_SEED, OTHER_R, N, M)
    phis = np.geomspace(*INFEASIBLE_PHI, points)
    runs: dict[str, list] = {"alone": [], "with_other": []}
    other_ms, entries = [], {}
    for _ in range(repeats):
        for name, values in runs.items():
            tsf.clear_problem_cache()
            if name == "with_other":
                t0 = time.perf_counter()
                tsf.design_global(other, alpha=ALPHA, phi=1.0)
                other_ms.append(1e3 * (time.perf_counter() - t0))
            values.append(_timed_sweep(model, phis))
            entries[name] = tsf.problem_cache_info().size
    out: dict = {"seed": seed, "r": R, "n": N, "m": M, "points": points,
                 "repeats": repeats,
                 "other": {"seed": OTHER_SEED, "r": OTHER_R, "n": N, "m": M,
                           "design_ms": _median(other_ms)},
                 "entries": entries}
    for name, values in runs.items():
        out[name] = {"sweep_s": _median([v[0] for v in values]),
                     "rest_s": _median([v[1] for v in values]),
                     "sweep_max_s": max(v[0] for v in values),
                     "compilations": max(v[2] for v in values)}
    out["ratio"] = out["with_other"]["sweep_s"] / out["alone"]["sweep_s"]
    out["rest_ratio"] = out["with_other"]["rest_s"] / out["alone"]["rest_s"]
    tsf.clear_problem_cache()
    return out


def _compiled_of_sweep():
    """The one compiled problem in the cache (that of the sweep just run)."""
    from tsfuzzy import _solve

    items = _solve.cached_problems()
    if len(items) != 1:
        raise RuntimeError(f"expected one compiled problem, found {len(items)}")
    return items[0]


def run(points: int = POINTS) -> dict:
    """Run both sweeps (symmetric and asymmetric bounds); return their figures."""
    model = three_rule_model()
    phis = np.geomspace(0.1, 40.0, points)
    shape_lo, shape_up = np.array([1.0, 0.5, 0.25]), np.array([0.25, 0.5, 1.0])
    sweeps = {"phi": [{"phi": float(p)} for p in phis],
              "lower/upper": [{"lower": -p * shape_lo, "upper": p * shape_up}
                              for p in phis]}
    out: dict = {"r": R, "n": N, "m": M, "a_b": list(A_B), "alpha": ALPHA, "points": points,
                 "phi_range": [float(phis[0]), float(phis[-1])], "sweeps": {}}
    for name, bounds in sweeps.items():
        reused = _sweep(model, bounds, fresh=False)
        fresh = _sweep(model, bounds, fresh=True)
        a, b = reused.pop("designs"), fresh.pop("designs")
        out["sweeps"][name] = {
            "reused": reused, "fresh": fresh,
            "feasible": int(sum(d.feasible for d in a)),
            "differing_verdicts": int(sum(x.feasible != y.feasible for x, y in zip(a, b))),
            "max_margin_difference": float(max(abs(x.margin - y.margin)
                                               for x, y in zip(a, b)))}
    tsf.clear_problem_cache()
    t0 = time.perf_counter()
    res = tsf.search.largest_phi(model, "global", alpha=ALPHA, bracket=(0.1, 40.0))
    out["largest_phi"] = {"phi_max": res.phi_max, "designs": res.n_designs,
                          "compilations": tsf.problem_cache_info().misses,
                          "elapsed_s": time.perf_counter() - t0}
    out["infeasible"] = infeasible_sweep(points)
    out["other_entry"] = other_entry(points)
    tsf.clear_problem_cache()
    return out


def report(res: dict) -> None:
    print(f"design_global (Theorem 2), r = {res['r']}, n = {res['n']}, m = {res['m']}, "
          f"alpha = {res['alpha']}, (a, b) = {tuple(res['a_b'])} and midpoint rule: "
          f"{res['points']} bounds, phi from "
          f"{res['phi_range'][0]:g} to {res['phi_range'][1]:g}")
    print(f"{'sweep':<12} {'run':<7} {'compiles':>8} {'first [ms]':>11} "
          f"{'wall [ms]':>10} {'Clarabel [ms]':>14} {'ratio':>6} {'total [s]':>10}")
    for name, s in res["sweeps"].items():
        for run_name in ("reused", "fresh"):
            f = s[run_name]
            print(f"{name:<12} {run_name:<7} {f['compilations']:>8} "
                  f"{f['first_design_ms']:>11.1f} {f['wall_ms']:>10.2f} "
                  f"{f['clarabel_ms']:>14.2f} {f['ratio']:>6.2f} {f['total_s']:>10.2f}")
        print(f"{'':<12} {s['feasible']} of {res['points']} feasible; verdicts differing "
              f"between the runs: {s['differing_verdicts']}; largest margin difference "
              f"{s['max_margin_difference']:.1e}")
    lp = res["largest_phi"]
    print(f"search.largest_phi: phi_max = {lp['phi_max']:.4g} after {lp['designs']} "
          f"designs, {lp['compilations']} compilation(s), {lp['elapsed_s']:.2f} s")
    print("target: wall / Clarabel <= 1.5 per design of the reused sweep")
    inf = res.get("infeasible")
    if inf is not None:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(inf["verdicts"].items()))
        print(f"infeasible sweep: random_model({inf['seed']}, r = {inf['r']}, n = "
              f"{inf['n']}, m = {inf['m']}), alpha = {inf['alpha']}, {inf['points']} "
              f"designs, phi from {inf['phi_range'][0]:g} to {inf['phi_range'][1]:g}: "
              f"{counts} (path {', '.join(inf['paths'])})")
        print(f"  first design {inf['first_design_ms']:.0f} ms (compiles); the other "
              f"{inf['points'] - 1}: wall {inf['wall_s']:.3f} s against Clarabel "
              f"{inf['clarabel_s']:.3f} s, ratio {inf['ratio']:.2f} (target <= 1.5); per "
              f"design {inf['per_design_wall_ms']:.1f} ms against "
              f"{inf['per_design_clarabel_ms']:.1f} ms")
        print(f"  coefficients of the structure extracted in {inf['extract_ms']:.1f} ms "
              f"(median of {inf.get('extract_repeats', 1)} builds), "
              f"{inf['extract_over_solve']:.2f} Clarabel solves (target <= 1)")
    oe = res.get("other_entry")
    if oe is not None:
        o, a, w = oe["other"], oe["alone"], oe["with_other"]
        print(f"the infeasible sweep with another entry cached (Theorem 2 on "
              f"random_model({o['seed']}, r = {o['r']}, n = {o['n']}, m = {o['m']}), "
              f"{o['design_ms']:.0f} ms), medians of {oe['repeats']} runs:")
        print(f"  alone {a['sweep_s']:.3f} s (after the first design {a['rest_s']:.3f} s), "
              f"with the other entry {w['sweep_s']:.3f} s ({w['rest_s']:.3f} s): ratio "
              f"{oe['ratio']:.3f} ({oe['rest_ratio']:.3f}) (target <= 1.10)")


def main() -> None:
    report(run())


if __name__ == "__main__":
    main()
