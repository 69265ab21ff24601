"""Time the plant theorem: equations, proven model, Theorem 3, proven region (issue 40).

The plant is the ball and beam of :func:`tsfuzzy.paper.examples.ball_and_beam`
(``n = 4`` states, ``p = 2`` premises ``z1 = sinc(theta)``, ``z2 = thetadot^2``, four
rules) on ``|r| <= 1``, ``|rdot| <= 1``, ``|theta| <= 0.5``, ``|thetadot| <= 1``. Timed,
each as the median of ``REPEATS`` runs in this process (after one warm-up run, which is
also timed, as ``first``):

* ``equations``: writing the plant (``plant_equations``: the affinity checks and the
  symbolic proof of the identity);
* ``proven model``: ``PlantEquations.sector_model``: the premise bounds and the rows
  ``zeta`` of Theorem 3 by interval arithmetic with branch and bound (target: at most
  10 s);
* ``Theorem 3``: one ``design_local`` at ``alpha = 0.05``, ``phi = 20``, ``mu = 0.8``;
* ``region``: ``region_of_attraction`` of that design (hypotheses and sampled sizes);
* ``chain``: the four in a row (target: at most 30 s).

Beside it, the pendulum's proven model (``n = 2``, premises with ``sinc``, ``cos`` and a
quotient: the largest expressions of the book's plants), timed once, with the excess of
each enclosure beyond the range sampled on a grid of 401 x 401 points (an inner range:
the true range holds it, so the excess beyond the true range is at most this).

The tightness of every enclosure: for the premises, against the true range in closed
form (``sinc`` on ``|theta| <= 0.5``: ``[sin(0.5)/0.5, 1]``; ``thetadot^2``: ``[0, 1]``);
for the entries of ``grad h_v`` on the box, against the range attained, with mpmath at
30 digits, on 41 points per active axis plus 0 (an inner range: the excess beyond the
true range is at most the excess beyond it). Recorded as that excess over the range's
width (target: at most 1 %), beside the range sampled on a grid of the box (11 points
per axis).

Run:  .venv/bin/python benchmarks/plant_theorem.py
"""

from __future__ import annotations

import statistics
import time

import mpmath
import numpy as np
import sympy as sp

import tsfuzzy as tsf
from tsfuzzy import equations as teq
from tsfuzzy.paper import examples

REGION = np.array([1.0, 1.0, 0.5, 1.0])
DESIGN = {"alpha": 0.05, "phi": 20.0, "mu": 0.8}
REPEATS = 3
TARGETS = {"proven model": 10.0, "chain": 30.0}


def _equations() -> teq.PlantEquations:
    return examples.ball_and_beam_equations()


def _chain() -> dict:
    times = {}
    t0 = time.perf_counter()
    eqs = _equations()
    times["equations"] = time.perf_counter() - t0
    t = time.perf_counter()
    sm = eqs.sector_model(REGION)
    times["proven model"] = time.perf_counter() - t
    t = time.perf_counter()
    d = tsf.design_local(sm.model, **DESIGN, **sm.local_inputs)
    times["Theorem 3"] = time.perf_counter() - t
    t = time.perf_counter()
    roa = tsf.attraction.region_of_attraction(d, sm)
    times["region"] = time.perf_counter() - t
    times["chain"] = time.perf_counter() - t0
    return {"times": times, "sector": sm, "design": d, "roa": roa}


def _true_premise_ranges() -> list[tuple[float, float]]:
    return [(float(mpmath.sin(0.5) / 0.5), 1.0), (0.0, 1.0)]


def _true_gradient_range(expr: sp.Expr, syms: tuple, xbar: np.ndarray) -> tuple:
    """The range one entry of grad h_v attains on 41 points per active coordinate plus
    0, with mpmath at 30 digits: an inner range of the true one (a sample, not a
    bound)."""
    active = [i for i, s in enumerate(syms) if s in expr.free_symbols]
    t = sp.Dummy("t")
    e = expr.replace(tsf.enclosures.SincDerivative,
                     lambda k, a: sp.diff(sp.sin(t) / t, t, int(k)).subs(t, a) if k
                     else sp.sin(a) / a)
    f = sp.lambdify([syms[i] for i in active], e, "mpmath")
    axes = [np.unique(np.concatenate([np.linspace(-xbar[i], xbar[i], 41), [0.0]]))
            for i in active]
    vals = []
    for pt in np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(active), -1).T:
        with mpmath.workdps(30):
            args = [mpmath.mpf(float(v)) if v != 0 else mpmath.mpf("1e-25") for v in pt]
            vals.append(float(f(*args)))
    return min(vals), max(vals)


def _tightness(sm, eqs) -> list[dict]:
    rows = []
    lo, hi = sm.region
    for j, ((a, b), (ta, tb)) in enumerate(zip(sm.bounds, _true_premise_ranges(),
                                               strict=True)):
        X = tsf._boxes.grid(lo, hi, 11)
        Z = sm.premise_values(X)[:, j]
        rows.append({"what": f"z{j + 1} = {tsf.enclosures.written(eqs.premises[j])}", "enclosure": [a, b],
                     "true": [ta, tb], "sampled": [float(Z.min()), float(Z.max())],
                     "excess": ((ta - a) + (b - tb)) / (tb - ta)})
    grads = eqs.membership_gradients(sm.bounds)
    for v, row in enumerate(grads):
        for k, e in enumerate(row):
            if e == 0:
                continue
            gmin, gmax = sm.zeta[v][:, k].min(), sm.zeta[v][:, k].max()
            ta, tb = _true_gradient_range(e, eqs.states, sm.xbar)
            G = sm.gradients_many(tsf._boxes.grid(-sm.xbar, sm.xbar, 11))[:, v, k]
            rows.append({"what": f"dh{v + 1}/d{eqs.states[k]}", "enclosure": [gmin, gmax],
                         "true": [ta, tb], "sampled": [float(G.min()), float(G.max())],
                         "excess": ((ta - gmin) + (gmax - tb)) / (tb - ta)})
    return rows


def run() -> dict:
    """Time the chain and measure the enclosures; return the figures."""
    first = _chain()
    runs = [_chain() for _ in range(REPEATS)]
    med = {k: statistics.median(r["times"][k] for r in runs) for k in first["times"]}
    last = runs[-1]
    sm, d, roa = last["sector"], last["design"], last["roa"]
    rows = _tightness(sm, sm.equations)
    t = time.perf_counter()
    pend = examples.pendulum_equations().sector_model(
        examples.inverted_pendulum().sector.region)
    pend_s = time.perf_counter() - t
    X = tsf._boxes.grid(*pend.region, 401)
    Z = pend.premise_values(X)
    pend_excess = max(((Z[:, j].min() - a) + (b - Z[:, j].max()))
                      / (Z[:, j].max() - Z[:, j].min())
                      for j, (a, b) in enumerate(pend.bounds))
    Xb = tsf._boxes.grid(-pend.xbar, pend.xbar, 401)
    G = pend.gradients_many(Xb)
    zeta_excess = 0.0
    for v, zv in enumerate(pend.zeta):
        for k in range(pend.model.n):
            lo_, hi_ = zv[:, k].min(), zv[:, k].max()
            g_lo, g_hi = G[:, v, k].min(), G[:, v, k].max()
            if hi_ > lo_:
                zeta_excess = max(zeta_excess, ((g_lo - lo_) + (hi_ - g_hi)) / (g_hi - g_lo))
    out = {
        "pendulum": {"proven_model_s": pend_s, "bounds": pend.bounds.tolist(),
                     "provenance": list(pend.provenance),
                     "zeta_provenance": pend.zeta_provenance,
                     "excess_beyond_sample": pend_excess,
                     "zeta_excess_beyond_sample": zeta_excess},
        "plant": "ball and beam", "n": sm.model.n, "p": sm.p, "r": sm.model.r,
        "region": REGION.tolist(), "design": DESIGN, "repeats": REPEATS,
        "first_s": first["times"], "median_s": med, "targets_s": TARGETS,
        "met": {k: med[k] <= v for k, v in TARGETS.items()},
        "provenance": list(sm.provenance), "zeta_provenance": sm.zeta_provenance,
        "identity": sm.identity, "verdict": d.verdict, "region_status": roa.status,
        "rests_on": list(roa.rests_on), "share": roa.share, "share_how": roa.share_how,
        "enclosures": rows, "largest_excess": max(r["excess"] for r in rows),
        "excess_target": 0.01,
    }
    return out


def report(res: dict) -> None:
    """Print the figures of :func:`run`."""
    med, first, targets = res["median_s"], res["first_s"], res["targets_s"]
    for k, v in med.items():
        aim = f", target {targets[k]:g} s" if k in targets else ""
        print(f"{k:>14}: {v:7.3f} s (first {first[k]:.3f} s){aim}")
    print(f"Theorem 3: {res['verdict']}; region {res['region_status']} (rests on "
          f"{res['rests_on']}); share {res['share']:.3f} "
          f"({res['share_how'].split(':')[0]})")
    pend = res["pendulum"]
    print(f"pendulum: proven model in {pend['proven_model_s']:.2f} s; excess beyond a "
          f"401 x 401 sample: bounds {100 * pend['excess_beyond_sample']:.3f} %, zeta "
          f"{100 * pend['zeta_excess_beyond_sample']:.3f} %")
    for r in res["enclosures"]:
        print(f"  {r['what']:<34} enclosure [{r['enclosure'][0]:.6g}, "
              f"{r['enclosure'][1]:.6g}], true [{r['true'][0]:.6g}, {r['true'][1]:.6g}], "
              f"sampled [{r['sampled'][0]:.6g}, {r['sampled'][1]:.6g}]: excess "
              f"{100 * r['excess']:.3f} % of the true width")


if __name__ == "__main__":
    report(run())
