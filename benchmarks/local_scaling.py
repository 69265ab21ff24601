"""Time Theorem 3 (``design_local``) as the number of rules and states grows (issue 29,
item 4).

Models: exact sector-nonlinearity models (``tsfuzzy.sector.sector_model``) of chains
``x_k' = x_{k+1}`` (k < n), ``x_n' = x_1 - x_2 - ... - x_n - sum_j z_j x_{c_j} + u`` on
the box ``|x| <= 1.5``, with ``p = log2 r`` premises ``z_j`` among ``x_1^2``,
``x_n^2``, ``x_2^2`` (``x_1 x_2`` as the third when n = 2), and at r = 4, n = 2 the
double well of ``tsfuzzy.paper.examples.double_well`` itself; ``xbar`` and ``zeta`` are the
sector model's. For each size:

* *first design*: the cache of compiled problems cleared and the model new, so the
  design checks its inputs (gradients, ``zeta``), assembles (and checks) the structure,
  solves and certifies; its wall time against Clarabel's own time;
* *re-solves*: designs of the same structure at other ``(alpha, phi, mu)``
  (``RESOLVES``), each a cache hit; the median wall time against the median of
  Clarabel's own time (none at the sizes of ``FIRST_ONLY``, where one design takes
  minutes).

Targets at r = 4, n = 2: the first design at most ``3 x Clarabel + 1 s``, a re-solve at
most ``1.5 x Clarabel + 0.3 s``. For comparison, the cvxpy path (the problem compiled
by cvxpy at every call, as before) is timed once at r = 2 (every n) and at r = 4,
n = 2, and its answer compared with the direct path's (``log det H``). Sizes left out
(``SKIPPED``) are said so with the reason.

Run:  .venv/bin/python benchmarks/local_scaling.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf
from tsfuzzy.paper import examples

RULES = (2, 4, 8)
STATES = (2, 3, 4)
#: (r, n) left out, with the reason (printed and recorded).
SKIPPED = {
    (8, 3): "absurdly large: 161,280 Q blocks of 4 x 4 (2520 vertex pairs x 64 zeta "
            "rows), against 1,100 blocks in all at r = 4, n = 2",
    (8, 4): "absurdly large: 161,280 Q blocks of 5 x 5 (2520 vertex pairs x 64 zeta "
            "rows)",
}
#: (r, n) timed with one design only (no re-solves), with the reason.
FIRST_ONLY = {
    (8, 2): "83,448 blocks (2520 vertex pairs x 32 zeta rows): one design takes minutes",
}
#: Sizes where the cvxpy path is timed too (one design each).
CVXPY_AT = ((2, 2), (2, 3), (2, 4), (4, 2))
HALF_WIDTH = 1.5
FIRST = {"alpha": 0.1, "phi": 1.0, "mu": 0.6}
RESOLVES = ({"alpha": 0.2, "phi": 1.5, "mu": 0.7}, {"alpha": 0.05, "phi": 0.8, "mu": 0.65},
            {"alpha": 0.15, "phi": 1.2, "mu": 0.55})
TARGET_SIZE = (4, 2)


def chain_model(r: int, n: int) -> tsf.sector.SectorModel:
    """The sector model of the chain with ``log2 r`` premises (the double well at
    r = 4, n = 2)."""
    if (r, n) == (4, 2):
        return examples.double_well(HALF_WIDTH).sector
    p = r.bit_length() - 1
    if 2 ** p != r:
        raise ValueError(f"r must be a power of two, got {r}")
    squares = [0, n - 1] + list(range(1, n - 1))  # x_1^2, x_n^2, x_2^2, ...
    premises, gradients, cols, bounds = [], [], [], []
    w2 = HALF_WIDTH ** 2
    for j in range(p):
        if j < len(squares) and (j < 2 or n > 2):
            k = squares[j]
            premises.append(lambda x, k=k: x[k] ** 2)
            gradients.append(lambda x, k=k: np.array(
                [2.0 * x[k] if i == k else 0.0 * x[k] for i in range(n)]))
            cols.append(k)
            bounds.append((0.0, w2))
        else:  # n = 2, third premise: x_1 x_2
            premises.append(lambda x: x[0] * x[1])
            gradients.append(lambda x: np.array([x[1], x[0]]))
            cols.append(0)
            bounds.append((-w2, w2))
    A = np.zeros((p + 1, n, n))
    for k in range(n - 1):
        A[0, k, k + 1] = 1.0
    A[0, n - 1, 0] = 1.0
    A[0, n - 1, 1:] = -1.0
    for j, c in enumerate(cols):
        A[1 + j, n - 1, c] = -1.0
    B = np.zeros((n, 1))
    B[n - 1, 0] = 1.0
    region = np.array([[-HALF_WIDTH] * n, [HALF_WIDTH] * n])
    return tsf.sector.sector_model(A, B, premises, gradients, region, bounds=bounds)


def _blocks(model: tsf.TSModel, zeta: list) -> dict:
    r, n = model.r, model.n
    p = len(tsf.derivative_vertices(-np.ones(r), np.ones(r)))
    rows = sum(len(z) for z in zeta)
    pairs = p * r * (r + 1) // 2
    return {"vertices": p, "zeta_rows": rows,
            "blocks": r + pairs + r * n + pairs * rows + r * rows + r}


def _design(sector: tsf.sector.SectorModel, params: dict, **kw) -> tsf.LocalDesign:
    return tsf.design_local(sector.model, **params, **sector.local_inputs, **kw)


def one_size(r: int, n: int) -> dict:
    """First design and re-solves at ``(r, n)`` (and the cvxpy path where asked)."""
    t0 = time.perf_counter()
    sector = chain_model(r, n)
    build_s = time.perf_counter() - t0
    out = {"r": r, "n": n, "m": 1, "model": "double well" if (r, n) == (4, 2) else "chain",
           "model_build_s": build_s, **_blocks(sector.model, sector.zeta)}
    tsf.clear_problem_cache()
    first = _design(sector, FIRST)
    out["first"] = {"wall_s": first.wall_time, "clarabel_s": first.solve_time,
                    "verdict": first.verdict, "status": first.status, "path": first.path,
                    "log_det_H": first.log_det_H}
    resolves = () if (r, n) in FIRST_ONLY else RESOLVES
    again = [_design(sector, kw) for kw in resolves]
    info = tsf.problem_cache_info()
    out["resolves"] = [{"wall_s": d.wall_time, "clarabel_s": d.solve_time,
                        "verdict": d.verdict, "status": d.status, **kw}
                       for d, kw in zip(again, resolves, strict=True)]
    out["resolve_wall_s"] = float(np.median([d.wall_time for d in again])) if again \
        else None
    out["resolve_clarabel_s"] = float(np.median([d.solve_time for d in again])) if again \
        else None
    if (r, n) in FIRST_ONLY:
        out["first_only"] = FIRST_ONLY[(r, n)]
    out["cache"] = {"hits": info.hits, "misses": info.misses}
    if (r, n) in CVXPY_AT:
        cvx = _design(sector, FIRST, solver_options={"path": "cvxpy"})
        out["cvxpy"] = {"wall_s": cvx.wall_time, "clarabel_s": cvx.solve_time,
                        "verdict": cvx.verdict, "status": cvx.status,
                        "log_det_H": cvx.log_det_H,
                        "log_det_H_difference": abs(cvx.log_det_H - first.log_det_H)}
    tsf.clear_problem_cache()
    return out


def _targets(res: dict) -> dict:
    first, clar = res["first"]["wall_s"], res["first"]["clarabel_s"]
    wall, rclar = res["resolve_wall_s"], res["resolve_clarabel_s"]
    return {"first_bound_s": 3.0 * clar + 1.0, "first_met": bool(first <= 3.0 * clar + 1.0),
            "resolve_bound_s": 1.5 * rclar + 0.3,
            "resolve_met": bool(wall <= 1.5 * rclar + 0.3),
            "resolves_met": int(sum(d["wall_s"] <= 1.5 * d["clarabel_s"] + 0.3
                                    for d in res["resolves"]))}


def run() -> dict:
    """Every size of ``RULES`` x ``STATES`` but ``SKIPPED``; the targets at r = 4, n = 2."""
    sizes = []
    for r in RULES:
        for n in STATES:
            if (r, n) in SKIPPED:
                continue
            sizes.append(one_size(r, n))
    target = next(s for s in sizes if (s["r"], s["n"]) == TARGET_SIZE)
    return {"first": FIRST, "resolves": list(RESOLVES), "half_width": HALF_WIDTH,
            "sizes": sizes,
            "skipped": [{"r": r, "n": n, "reason": why} for (r, n), why in SKIPPED.items()],
            "first_only": [{"r": r, "n": n, "reason": why}
                           for (r, n), why in FIRST_ONLY.items()],
            "target_size": list(TARGET_SIZE), "targets": _targets(target)}


def report(res: dict) -> None:
    print(f"design_local (Theorem 3), sector models on |x| <= {res['half_width']}; first "
          f"design at {res['first']}, then {len(res['resolves'])} re-solves")
    print(f"{'r':>2} {'n':>2} {'blocks':>7} {'first [s]':>10} {'Clarabel':>9} "
          f"{'re-solve [s]':>13} {'Clarabel':>9} {'verdicts':<28} {'cvxpy path [s]':>15}")
    for s in res["sizes"]:
        verdicts = ", ".join([s["first"]["verdict"]] + [d["verdict"] for d in s["resolves"]])
        cvx = s.get("cvxpy")
        cvx_text = (f"{cvx['wall_s']:.1f} ({cvx['verdict']})" if cvx else "")
        again = (f"{s['resolve_wall_s']:>13.2f} {s['resolve_clarabel_s']:>9.2f}"
                 if s["resolves"] else f"{'-':>13} {'-':>9}")
        print(f"{s['r']:>2} {s['n']:>2} {s['blocks']:>7} {s['first']['wall_s']:>10.2f} "
              f"{s['first']['clarabel_s']:>9.2f} {again} {verdicts:<28} {cvx_text:>15}")
    for sk in res["skipped"]:
        print(f"skipped r = {sk['r']}, n = {sk['n']}: {sk['reason']}")
    for sk in res.get("first_only", []):
        print(f"one design only at r = {sk['r']}, n = {sk['n']}: {sk['reason']}")
    t = res["targets"]
    r, n = res["target_size"]
    print(f"targets at r = {r}, n = {n}: first design <= 3 x Clarabel + 1 s = "
          f"{t['first_bound_s']:.2f} s: {'met' if t['first_met'] else 'NOT met'}; "
          f"re-solve (median) <= 1.5 x Clarabel + 0.3 s = {t['resolve_bound_s']:.2f} s: "
          f"{'met' if t['resolve_met'] else 'NOT met'} ({t['resolves_met']} of "
          f"{len(res['resolves'])} re-solves within their own bound)")


def main() -> None:
    report(run())


if __name__ == "__main__":
    main()
