"""What every verdict rests on: the four outcomes over random problems, and no false
verdict under exact scalings (issue 39).

Three measurements:

* **Outcomes.** 240 random TS problems per fuzzy method: 20 models (r, n in {2, 3},
  m = 1, five draws per size, alternately independent rules and rules near a common
  pair), each at alpha in {0.01, 0.04, 0.1, 0.5} and phi in {0.3, 1, 3}; Theorem 2 with
  and without L and the null-sum condition, and the quadratic PDC once per model. The
  count of each verdict (feasible, infeasible, no_margin, undecided); target: undecided
  at most 3 %. Also how many designs the second solve at tightened tolerances decided.
* **Planted systems under scalings.** Homogeneous systems with an exact integer witness
  point (so never infeasible nor no_margin) and with an exact integer Farkas multiplier
  (so never feasible), N from 3 to 30 coordinates, 2 to 4 blocks of sizes 2 to 6, each
  certified as given, with all its data times 2^k for k from -40 to 40 (step 4), and with
  each block times its own random 2^k: the false verdicts (target 0), the verdicts that
  change with the scaling (target 0), what stays undecided, and what each infeasible
  verdict rests on (rounding bounds, or exact rationals where the coefficient map is
  singular: more coordinates than multiplier entries).
* **A model in another time unit.** The quadratic PDC on random models with A and B
  times 2^k (k from -40 to 40, step 5): the verdicts that change (target 0).

Beside the outcomes, the time of each design beyond Clarabel's own (its wall time less
``Design.solve_time``: posing the data, the numpy checks and the recovery of the gains,
so an upper bound of the certificate's cost), over the designs whose Clarabel time is
below 5 ms, by verdict, and the time of the certificates themselves (both halves, with
the gains' recovery: the time in ``tsfuzzy._solve._outcome``, summed over a second solve
where there is one); targets (issue 39): at most 2 ms of certificate for a design that
ends feasible or infeasible, at most 15 ms for one that ends otherwise (medians, 90th
percentiles and the largest, which include the first design of each problem structure:
it compiles the problem).

Run:  .venv/bin/python benchmarks/verdicts.py
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy.results import DESIGN_VERDICTS, FEASIBLE, RULED_OUT

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
import scaling
from test_scaling import certify, planted_feasible, planted_infeasible
from timing import time_spent

ALPHAS = (0.01, 0.04, 0.1, 0.5)
PHIS = (0.3, 1.0, 3.0)
FUZZY = ("nullsum", "global-noL", "global")
REFINED = "decided by a second solve"


def models(rng: np.random.Generator) -> list:
    out = []
    for r in (2, 3):
        for n in (2, 3):
            for k in range(5):
                if k % 2:
                    out.append(scaling.random_model(r, n, 1, rng))
                else:
                    out.append(tsf.TSModel(rng.normal(size=(r, n, n)),
                                           rng.normal(size=(r, n, 1))))
    return out


def outcomes() -> dict:
    rng = np.random.default_rng(20261224)
    counts = {m: Counter() for m in ("quadratic", *FUZZY)}
    refined = Counter()
    beyond: dict[str, list[float]] = {v: [] for v in DESIGN_VERDICTS}
    certs: dict[str, list[float]] = {v: [] for v in DESIGN_VERDICTS}
    t0 = time.perf_counter()

    def timed(fn, *args, **kw):
        spent[0] = 0.0
        t = time.perf_counter()
        d = fn(*args, **kw)
        wall = time.perf_counter() - t
        if d.solve_time < 5e-3:
            beyond[d.verdict].append(1e3 * (wall - d.solve_time))
            certs[d.verdict].append(1e3 * spent[0])
        return d

    # time in tsfuzzy._solve._outcome: both certificates and the gains' recovery
    with time_spent(_solve, "_outcome") as spent:
        return _outcomes(rng, counts, refined, beyond, certs, timed, t0)


def _stats(times: dict) -> dict:
    return {v: {"designs": len(t), "median": float(np.median(t)) if t else None,
                "p90": float(np.percentile(t, 90)) if t else None,
                "max": float(np.max(t)) if t else None} for v, t in times.items()}


def _outcomes(rng, counts, refined, beyond, certs, timed, t0) -> dict:
    for model in models(rng):
        d = timed(tsf.design_quadratic, model)
        counts["quadratic"][d.verdict] += 1
        refined["quadratic"] += REFINED in d.message
        for alpha in ALPHAS:
            for phi in PHIS:
                for m in FUZZY:
                    d = timed(tsf.designs.design_method, m, model, alpha=alpha, phi=phi)
                    counts[m][d.verdict] += 1
                    refined[m] += REFINED in d.message
    total = sum((c for c in counts.values()), Counter())
    n = sum(total.values())
    return {"problems": {m: sum(c.values()) for m, c in counts.items()},
            "counts": {m: {v: c[v] for v in DESIGN_VERDICTS} for m, c in counts.items()},
            "total": {v: total[v] for v in DESIGN_VERDICTS},
            "undecided_share": total["undecided"] / n,
            "decided_by_second_solve": dict(refined),
            "beyond_clarabel_ms": _stats(beyond),
            "certificate_ms": _stats(certs),
            "beyond_targets_ms": {"decided": 2.0, "otherwise": 15.0},
            "wall_s": time.perf_counter() - t0}


def planted(systems: int = 24) -> dict:
    rng = np.random.default_rng(39)
    false, changed = 0, 0
    tally = {"feasible_planted": Counter(), "infeasible_planted": Counter()}
    proofs = Counter()  # what each infeasible verdict of a planted system rests on
    runs = 0
    t0 = time.perf_counter()
    for _ in range(systems):
        nblocks, s = int(rng.integers(2, 5)), int(rng.integers(2, 7))
        N = int(rng.integers(3, 31))
        good = planted_feasible(rng, nblocks, s, N)
        bad = planted_infeasible(rng, nblocks, s, N)
        scalings = [[k] * nblocks for k in range(-40, 41, 4)]
        scalings += [[int(e) for e in rng.integers(-40, 41, size=nblocks)] for _ in range(3)]
        for name, blocks, wrong in (("feasible_planted", good, set(RULED_OUT)),
                                    ("infeasible_planted", bad, {FEASIBLE})):
            seen = set()
            for sc in scalings:
                res = certify(blocks, sc)
                v = res.verdict
                if v == "infeasible":
                    proofs[res.infeasibility.proof] += 1
                runs += 1
                tally[name][v] += 1
                false += v in wrong
                seen.add(v)
            changed += len(seen) > 1
    return {"systems": systems, "certified": runs, "false_verdicts": false,
            "systems_whose_verdict_changed": changed,
            "tally": {k: {v: c[v] for v in DESIGN_VERDICTS} for k, c in tally.items()},
            "infeasible_proofs": dict(proofs),
            "wall_s": time.perf_counter() - t0}


def time_unit(n_models: int = 12) -> dict:
    rng = np.random.default_rng(7)
    changed = 0
    verdicts = Counter()
    for model in models(rng)[:n_models]:
        seen = set()
        for k in range(-40, 41, 5):
            scaled = tsf.TSModel(np.ldexp(model.A, k), np.ldexp(model.B, k))
            v = tsf.design_quadratic(scaled).verdict
            seen.add(v)
            verdicts[v] += 1
        changed += len(seen) > 1
    return {"models": n_models, "scalings": len(range(-40, 41, 5)),
            "models_whose_verdict_changed": changed,
            "verdicts": {v: verdicts[v] for v in DESIGN_VERDICTS}}


def run() -> dict:
    return {"outcomes": outcomes(), "planted": planted(), "time_unit": time_unit()}


def report(res: dict) -> None:
    o = res["outcomes"]
    print(f"outcomes over random problems ({o['wall_s']:.0f} s):")
    for m, c in o["counts"].items():
        print(f"  {m:>10} ({o['problems'][m]} problems): {c}")
    print(f"  all: {o['total']}; undecided {100 * o['undecided_share']:.1f} % (target <= 3 %)")
    print(f"  decided by the second solve at tightened tolerances: "
          f"{o['decided_by_second_solve']}")
    print("  time beyond Clarabel's, designs with Clarabel below 5 ms (target: 2 ms "
          "feasible or infeasible, 15 ms otherwise):")
    for v, b in o["beyond_clarabel_ms"].items():
        if b["designs"]:
            print(f"    {v:>10}: {b['designs']} designs, median {b['median']:.2f} ms, "
                  f"90th percentile {b['p90']:.2f} ms, largest {b['max']:.2f} ms (the "
                  f"largest include the first design of a problem structure, which "
                  f"compiles it)")
    print("  of which both certificates and the gains' recovery (time in "
          "tsfuzzy._solve._outcome, same targets):")
    for v, b in o["certificate_ms"].items():
        if b["designs"]:
            print(f"    {v:>10}: median {b['median']:.2f} ms, 90th percentile "
                  f"{b['p90']:.2f} ms, largest {b['max']:.2f} ms")
    p = res["planted"]
    print(f"planted systems: {p['systems']} of each kind, {p['certified']} certifications "
          f"({p['wall_s']:.0f} s): false verdicts {p['false_verdicts']} (target 0), systems "
          f"whose verdict changed with the scaling {p['systems_whose_verdict_changed']} "
          f"(target 0)")
    for k, c in p["tally"].items():
        print(f"  {k}: {c}")
    print(f"  what the infeasible verdicts rest on: {p['infeasible_proofs']}")
    t = res["time_unit"]
    print(f"quadratic PDC with A, B times 2^k ({t['models']} models x {t['scalings']} "
          f"scalings): models whose verdict changed {t['models_whose_verdict_changed']} "
          f"(target 0); verdicts {t['verdicts']}")


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    report(run())


if __name__ == "__main__":
    main()
