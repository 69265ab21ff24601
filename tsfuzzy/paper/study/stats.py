"""The study's statistics: the shares, counts and distributions chapter 9 shows, the
rules that decide the paper's claim, and Wilson's interval of a share."""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence

import numpy as np

from ..._validation import integer, positive_scalar
from ...results import RULED_OUT
from .config import VERDICTS, StudyConfig
from .table import model_key, row_key

#: the verdicts that rule a design out, as a set
RULED = frozenset(RULED_OUT)

__all__ = [
    "Z95",
    "claim_rules",
    "phi_gains",
    "strict_gains",
    "summarize",
    "wilson_interval",
]


def _share(k: int, total: int) -> float | None:
    return k / total if total else None


def phi_gains(rows: Sequence[dict], with_l: str = "global",
              without_l: str = "global-noL") -> list[dict]:
    """The gain in the largest certified ``phi`` from ``L``, model by model.

    A search ends ``"bracketed"`` (``phi`` certified feasible, ``phi_hi`` certified
    infeasible), ``"above"`` (feasible at the bracket's upper end: the bound is at least
    that), ``"below"`` (not certified feasible at its lower end) or ``"unbracketed"``.

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table.
    with_l, without_l : str, optional
        The two methods compared.

    Returns
    -------
    list of dict
        One per model with both searches: ``seed``, ``r``, ``n``, ``m``, the two
        statuses ``status_l``, ``status_nol``, the bounds ``phi_l``, ``phi_nol`` (nan
        unless certified feasible), and ``gain = phi_l / phi_nol``, a number only when
        both searches are bracketed (else nan), and ``gain_at_least``, the lower bound
        ``phi_l / phi_nol`` when ``L``'s search ended above the bracket and the other's
        bracketed (else nan).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, phi_gains
    >>> def search(method, phi, status):
    ...     row = dict.fromkeys(COLUMNS, math.nan)
    ...     row.update(seed=0, r=2, n=2, m=1, method=method, kind="phi_max", phi=phi,
    ...                verdict="feasible", search_status=status)
    ...     return row
    >>> g = phi_gains([search("global", 3.0, "bracketed"),
    ...                search("global-noL", 1.5, "bracketed")])
    >>> g[0]["gain"], math.isnan(g[0]["gain_at_least"])
    (2.0, True)
    """
    search = {(model_key(row), row["method"]): row for row in rows if row["kind"] == "phi_max"}
    out = []
    for (key, method), row in search.items():
        if method != with_l or (key, without_l) not in search:
            continue
        other = search[key, without_l]
        phi_l = row["phi"] if row["verdict"] == "feasible" else math.nan
        phi_nol = other["phi"] if other["verdict"] == "feasible" else math.nan
        sl, snol = row["search_status"], other["search_status"]
        both = sl == snol == "bracketed" and row["verdict"] == other["verdict"] == "feasible"
        above = (sl == "above" and snol == "bracketed"
                 and row["verdict"] == other["verdict"] == "feasible")
        out.append({"seed": key[0], "r": key[1], "n": key[2], "m": key[3],
                    "status_l": sl, "status_nol": snol, "phi_l": phi_l,
                    "phi_nol": phi_nol, "gain": phi_l / phi_nol if both else math.nan,
                    "gain_at_least": phi_l / phi_nol if above else math.nan})
    return out


#: The standard normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, *, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial share ``k / n``.

    The interval of the share ``p`` of a population from ``k`` successes in ``n``
    independent draws: the ``p`` at which ``|k / n - p| <= z sqrt(p (1 - p) / n)``
    (Wilson, 1927). Unlike the normal ("Wald") interval it stays inside [0, 1] and does
    not collapse to a point at ``k = 0`` or ``k = n``, which matters for the rare events
    the study counts. ``z = 1.96`` gives a 95 % interval.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Draws, ``n >= 1``.
    z : float, optional
        The normal quantile (> 0).

    Returns
    -------
    (float, float)
        The lower and upper end.

    Raises
    ------
    ValueError
        If ``n < 1``, ``k`` is outside ``[0, n]`` or ``z <= 0``.

    Examples
    --------
    >>> from tsfuzzy.paper.study import wilson_interval
    >>> [round(x, 2) for x in wilson_interval(27, 46)]
    [0.44, 0.72]
    >>> lo, hi = wilson_interval(0, 100)
    >>> lo, round(hi, 3)
    (0.0, 0.037)
    """
    n = integer("n", n, minimum=1)
    k = integer("k", k, minimum=0)
    if k > n:
        raise ValueError(f"k must be at most n = {n}, got {k}")
    z = positive_scalar("z", z)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # at k = 0 (k = n) the lower (upper) end is exactly 0 (1); the formula's rounding is not
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def strict_gains(rows: Sequence[dict], with_l: str = "global",
                 without_l: str = "global-noL") -> list[dict]:
    """Model by model: where ``with_l`` certifies what ``without_l`` certifies infeasible.

    A model shows a *certified strict gain* when, at one ``alpha``, some ``phi`` has
    ``with_l`` certified feasible and ``without_l`` certified infeasible: at a grid point,
    or in the searches, when the bound ``phi`` certified for ``with_l`` is at least the
    ``phi_hi`` certified infeasible for ``without_l``. (A solution at ``phi`` solves the
    conditions at every smaller bound too: the blocks are affine in the derivative vertex
    and the smaller polytope lies inside the larger, so ``with_l`` is feasible at
    ``phi_hi``.) Both searches bisect the same grid of ``log phi``, so a gain, when there
    is one, is a whole number of the grid's steps, and one step is a certified gain.

    A model is *informative* when its searches could show a gain: not both ended above
    the bracket (every ``phi`` tried is feasible for both) and not both below it (the
    lower end is feasible for neither).

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table (whole models).
    with_l, without_l : str, optional
        The two methods compared.

    Returns
    -------
    list of dict
        One per model that has both searches, in the order of ``(seed, r, n, m)``:
        ``seed``, ``r``, ``n``, ``m``; ``grid_points``, the number of grid points with
        a certified strict gain; ``search_gain`` (bool), a certified strict gain in the
        searches; ``gain`` (bool), either; ``informative`` (bool).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, strict_gains
    >>> def search(method, phi, phi_hi, status):
    ...     row = dict.fromkeys(COLUMNS, math.nan)
    ...     row.update(seed=0, r=2, n=2, m=1, method=method, kind="phi_max", alpha=0.1,
    ...                phi=phi, phi_hi=phi_hi, verdict="feasible", search_status=status)
    ...     return row
    >>> g = strict_gains([search("global", 2.0, 2.2, "bracketed"),
    ...                   search("global-noL", 1.8, 2.0, "bracketed")])
    >>> g[0]["search_gain"], g[0]["grid_points"], g[0]["informative"]
    (True, 0, True)
    """
    rows = list(rows)
    search = {(model_key(row), row["method"]): row for row in rows if row["kind"] == "phi_max"}
    grid = {(model_key(row), row["method"], row["alpha"], row["phi"]): row
            for row in rows if row["kind"] == "grid"}
    points: Counter = Counter()
    for (key, method, alpha, phi), row in grid.items():
        other = grid.get((key, without_l, alpha, phi))
        if (method == with_l and other is not None and row["verdict"] == "feasible"
                and other["verdict"] in RULED_OUT):
            points[key] += 1
    out = []
    for key in sorted({k for k, method in search if method == with_l}):
        if (key, without_l) not in search:
            continue
        a, b = search[key, with_l], search[key, without_l]
        found = bool(a["verdict"] == "feasible" and np.isfinite(b["phi_hi"])
                     and a["alpha"] == b["alpha"] and a["phi"] >= b["phi_hi"])
        statuses = {a["search_status"], b["search_status"]}
        informative = statuses not in ({"above"}, {"below"})
        out.append({"seed": key[0], "r": key[1], "n": key[2], "m": key[3],
                    "grid_points": points[key], "search_gain": found,
                    "gain": found or points[key] > 0, "informative": informative})
    return out


def claim_rules(rows: Sequence[dict], *, threshold: float = 0.05) -> dict:
    """The three rules of chapter 9, stated before counting, applied to a study table.

    1. **Strictness**: the claim holds if at least one model shows a certified strict
       gain of Theorem 2 with ``L`` over Theorem 2 without it (:func:`~tsfuzzy.paper.study.stats.strict_gains`).
    2. **Frequency**: the share of such models with its 95 % Wilson interval
       (:func:`~tsfuzzy.paper.study.stats.wilson_interval`) against ``threshold``: ``"frequent"`` if the interval
       lies above it, ``"rare"`` if below, ``"unresolved"`` if it contains it.
    3. **Against the quadratic PDC**: the models that the quadratic PDC conditions
       certify while Theorem 2 with ``L`` is certified feasible at no grid point of the
       same model.

    Undecided rows never count for a rule.

    Parameters
    ----------
    rows : sequence of dict
        Rows of a study table (whole models), with the methods ``"quadratic"``,
        ``"global-noL"`` and ``"global"``.
    threshold : float, optional
        Rule 2's threshold, in (0, 1).

    Returns
    -------
    dict
        ``n_models``; ``strict`` (models with a certified strict gain), ``strict_grid``
        and ``strict_search`` (at a grid point, in the searches); ``share`` and
        ``interval`` of rule 2, ``rule2`` its word and ``threshold``; ``informative``
        (models whose searches could show a gain) and ``informative_gain`` (those with
        a certified gain); ``quadratic`` (models the quadratic PDC certifies),
        ``quadratic_only`` (the sorted ``(seed, r, n, m)`` of rule 3),
        ``quadratic_only_infeasible`` (those where Theorem 2 with ``L`` is certified
        infeasible at every grid point) and ``quadratic_only_interval`` (the share of
        ``quadratic_only`` among ``quadratic``, 95 %; None without such models);
        ``undecided`` and ``rows``.

    Raises
    ------
    ValueError
        If ``rows`` is empty or ``threshold`` is not in (0, 1).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, claim_rules
    >>> def row(method, kind, verdict, **values):
    ...     out = dict.fromkeys(COLUMNS, math.nan)
    ...     out.update(seed=0, r=2, n=2, m=1, method=method, kind=kind, verdict=verdict,
    ...                **values)
    ...     return out
    >>> rows = [row("quadratic", "grid", "feasible"),
    ...         row("global", "grid", "infeasible", alpha=0.1, phi=1.0),
    ...         row("global-noL", "grid", "infeasible", alpha=0.1, phi=1.0),
    ...         row("global", "phi_max", "infeasible", alpha=0.1, search_status="below"),
    ...         row("global-noL", "phi_max", "infeasible", alpha=0.1,
    ...             search_status="below")]
    >>> rules = claim_rules(rows)
    >>> rules["strict"], rules["rule2"], rules["quadratic_only"]
    (0, 'unresolved', [(0, 2, 2, 1)])
    """
    rows = list(rows)
    if not rows:
        raise ValueError("rows must hold at least one model, got none")
    threshold = positive_scalar("threshold", threshold)
    if not threshold < 1:
        raise ValueError(f"threshold must be in (0, 1), got {threshold}")
    strict = strict_gains(rows)
    n_models = len({model_key(row) for row in rows})
    n_strict = sum(g["gain"] for g in strict)
    lo, hi = wilson_interval(n_strict, n_models)
    rule2 = "frequent" if lo > threshold else "rare" if hi < threshold else "unresolved"
    informative = [g for g in strict if g["informative"]]
    quad_ok = {model_key(row) for row in rows
               if row["method"] == "quadratic" and row["verdict"] == "feasible"}
    l_grid: dict = defaultdict(set)
    for row in rows:
        if row["method"] == "global" and row["kind"] == "grid":
            l_grid[model_key(row)].add(row["verdict"])
    quad_only = sorted(k for k in quad_ok if "feasible" not in l_grid[k])
    return {"n_models": n_models, "strict": n_strict,
            "strict_grid": sum(g["grid_points"] > 0 for g in strict),
            "strict_search": sum(g["search_gain"] for g in strict),
            "share": n_strict / n_models, "interval": (lo, hi), "rule2": rule2,
            "threshold": threshold, "informative": len(informative),
            "informative_gain": sum(g["gain"] for g in informative),
            "quadratic": len(quad_ok), "quadratic_only": quad_only,
            "quadratic_only_infeasible": sum(bool(l_grid[k]) and l_grid[k] <= RULED
                                             for k in quad_only),
            "quadratic_only_interval": wilson_interval(len(quad_only), len(quad_ok))
            if quad_ok else None,
            "undecided": sum(row["verdict"] == "undecided" for row in rows),
            "rows": len(rows)}


def summarize(rows: Sequence[dict], config: StudyConfig) -> dict:
    """The study's figures: shares certified, the claim counted, the gain from ``L``.

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table (whole models).
    config : StudyConfig
        The configuration they were run with.

    Returns
    -------
    dict
        JSON values:

        * ``n_models``, ``n_rows``, ``n_undecided``, ``share_undecided``,
          ``closed_loop_failed`` (feasible grid designs whose sampled decrease check
          failed);
        * ``by_size``: per ``(r, n, m)``, method and grid point (``alpha``, ``phi``:
          None for the quadratic PDC), the counts ``feasible``, ``infeasible``,
          ``undecided`` and ``share_feasible``;
        * ``quadratic_share``: per ``"r,n,m"``, the share of models the quadratic PDC
          conditions certify;
        * ``only_l``: grid points ``(model, alpha, phi)`` at which Theorem 2 with ``L``
          is certified feasible and every other method certified infeasible (the claim,
          counted), in all and per point, with the models where it happens at least
          once;
        * ``l_over_nol``: grid points where ``L`` turns a certified infeasible Theorem 2
          into a certified feasible one;
        * ``against_l``: grid points where another method is certified feasible and
          Theorem 2 with ``L`` certified infeasible (evidence against "less
          conservative" in general), by method;
        * ``phi_gain``: the gain ``phi_max(L) / phi_max(no L)`` over the models where
          both searches are bracketed (:func:`~tsfuzzy.paper.study.stats.phi_gains`): quantiles, the share above
          ``1 + search_rtol``, the bisection's stopping ratio (not a resolution: both
          searches bisect one grid, so a gain of one step is already certified, see
          :func:`~tsfuzzy.paper.study.stats.strict_gains`), the same share by size, the models where ``L``'s bound is above
          the bracket and the other's inside it (a gain of at least the ratio), the
          models where only ``L`` is feasible at the bracket's lower end, and the models
          where both bounds are above the bracket (``phi`` does not limit either).

    Examples
    --------
    >>> from tsfuzzy.paper.study import StudyConfig, model_rows, summarize
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=1,
    ...                   alphas=(0.1,), phis=(1.0,))
    >>> rows, _ = model_rows(cfg, 0, 2, 2, 1)
    >>> s = summarize(rows, cfg)
    >>> s["n_models"], s["n_rows"], s["only_l"]["points"]
    (1, 7, 1)
    """
    if not isinstance(config, StudyConfig):
        raise TypeError(f"config must be a StudyConfig, got {type(config).__name__}")
    rows = list(rows)
    models = sorted({model_key(row) for row in rows})
    undecided = int(sum(row["verdict"] == "undecided" for row in rows))
    grid = {(k[:4], k[4], k[6], k[7]): row
            for row in rows if row["kind"] == "grid" for k in [row_key(row)]}
    counts: dict = defaultdict(lambda: dict.fromkeys(VERDICTS, 0))
    for (key, method, alpha, phi), row in grid.items():
        counts[key[1:], method, alpha, phi][row["verdict"]] += 1
    by_size = []
    for (size, method, alpha, phi), c in sorted(
            counts.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2] or 0,
                                            kv[0][3] or 0)):
        total = sum(c.values())
        by_size.append({"r": size[0], "n": size[1], "m": size[2], "method": method,
                        "alpha": alpha, "phi": phi, **c,
                        "share_feasible": _share(c["feasible"], total)})
    quadratic_share = {f"{d['r']},{d['n']},{d['m']}": d["share_feasible"]
                       for d in by_size if d["method"] == "quadratic"}

    points = [(a, p) for a in config.alphas for p in config.phis]
    others = [k for k in config.methods if k != "global"]
    only_l = {f"{a:g},{p:g}": 0 for a, p in points}
    l_over_nol = dict(only_l)
    against: dict = {k: 0 for k in others}
    models_only_l = set()
    n_points = 0
    for key in models:
        for a, p in points:
            g = grid.get((key, "global", a, p))
            if g is None:
                continue
            n_points += 1
            v = {k: (grid.get((key, k, a, p)) or grid.get((key, k, None, None)) or {}
                     ).get("verdict") for k in others}
            if g["verdict"] == "feasible" and all(x in RULED_OUT for x in v.values()):
                only_l[f"{a:g},{p:g}"] += 1
                models_only_l.add(key)
            if g["verdict"] == "feasible" and v.get("global-noL") in RULED_OUT:
                l_over_nol[f"{a:g},{p:g}"] += 1
            if g["verdict"] in RULED_OUT:
                for k, x in v.items():
                    against[k] += int(x == "feasible")

    gains = phi_gains(rows)
    both = np.array([g["gain"] for g in gains if np.isfinite(g["gain"])])
    resolution = 1.0 + config.search_rtol
    by_size_gain = defaultdict(lambda: [0, 0])
    for g in gains:
        if np.isfinite(g["gain"]):
            cell = by_size_gain[f"{g['r']},{g['n']},{g['m']}"]
            cell[0] += 1
            cell[1] += bool(g["gain"] > resolution)
    phi_gain = {
        "models_both_certified": int(both.size),
        "quantiles": ({q: float(np.quantile(both, float(q))) for q in
                       ("0", "0.1", "0.25", "0.5", "0.75", "0.9", "1")}
                      if both.size else {}),
        "share_above_resolution": _share(int((both > resolution).sum()), both.size),
        "resolution": resolution,
        "gain_at_least": [float(g["gain_at_least"]) for g in gains
                          if np.isfinite(g["gain_at_least"])],
        "both_above": int(sum(g["status_l"] == g["status_nol"] == "above"
                              for g in gains)),
        "only_l_at_lower_end": int(sum(bool(np.isfinite(g["phi_l"])
                                            and np.isnan(g["phi_nol"])) for g in gains)),
        "share_above_resolution_by_size": {k: _share(v[1], v[0])
                                           for k, v in sorted(by_size_gain.items())},
    }
    closed_loop_failed = sum(row["closed_loop"] == "failed" for row in rows)
    return {"n_models": len(models), "n_rows": len(rows), "n_undecided": undecided,
            "share_undecided": _share(undecided, len(rows)),
            "closed_loop_failed": closed_loop_failed, "by_size": by_size,
            "quadratic_share": quadratic_share,
            "only_l": {"points": n_points, "count": sum(only_l.values()),
                       "by_point": only_l, "models": len(models_only_l)},
            "l_over_nol": {"count": sum(l_over_nol.values()), "by_point": l_over_nol},
            "against_l": against, "phi_gain": phi_gain}
