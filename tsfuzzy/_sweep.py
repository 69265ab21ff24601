"""Running many independent designs: one ``map`` over an optional executor (private).

The regions and searches split their work into picklable tasks (one per method and grid
row, or per grid point) and map them here, serially or over any
:class:`concurrent.futures.Executor`. Their bisections (a frontier ``b_max(a)``, the
largest ``phi``) share :func:`certified_bisection`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

from .results import FEASIBLE, RULED_OUT, UNDECIDED


def map_tasks(executor: Executor | None, fn: Callable, tasks: list) -> list:
    """``[fn(t) for t in tasks]``, on ``executor`` if one is given (order kept)."""
    if executor is None:
        return [fn(t) for t in tasks]
    return list(executor.map(fn, tasks))


@dataclass(frozen=True)
class Bisection:
    """Outcome of :func:`certified_bisection`.

    ``status`` is ``"bracketed"`` (certified feasible at ``lo``, ruled out by a proof at
    ``hi``: *infeasible*, or *no_margin*, no point with the margin *feasible* needs),
    ``"unbracketed"`` (feasible at ``lo``, no point above it ruled out), ``"above"`` (feasible at the upper end) or ``"below"`` (not certified
    feasible at the lower end, whose verdict is ``verdict_low``). ``design`` is the design
    at ``lo`` (None for ``"below"``); ``n`` counts the designs, ``undecided`` those that
    neither certificate decided; ``kind_hi`` the kind of the Farkas certificate at ``hi``
    (``"exact"``: infeasible, or ``"bounded"``: no_margin; ``""`` where ``hi`` is not
    ruled out).
    ``wide`` is True when a ``"bracketed"`` search ends with its certified bracket
    ``(lo, hi)`` wider than ``narrow`` asks: the undecided designs that the search
    narrowed to lie inside it and are never taken as its end; ``inside`` counts those
    (the undecided designs strictly between ``lo`` and ``hi``).
    """

    status: str
    lo: float
    hi: float
    design: Any
    n: int
    undecided: int
    verdict_low: str
    kind_hi: str = ""
    wide: bool = False
    inside: int = 0


def certified_bisection(design: Callable[[float], Any], lo: float, hi: float,
                        split: Callable[[float, float], float],
                        narrow: Callable[[float, float], bool]) -> Bisection:
    """Bisect a parameter between certified verdicts of ``design(value)``.

    The lower end moves to every certified feasible point; the search interval shrinks
    to every other point, but only one ruled out by a proof (*infeasible* or
    *no_margin*) becomes the bracket's upper end, so an undecided design is never taken
    for infeasible. ``split(lo, hi)`` is the
    next point, ``narrow(lo, hi)`` ends the search; ``narrow`` of the final certified
    bracket says whether it is as narrow as asked (``Bisection.wide``).
    """
    n = undecided = 0
    undecided_at: list[float] = []

    def run(value: float) -> Any:
        nonlocal n, undecided
        n += 1
        d = design(value)
        if d.verdict == UNDECIDED:
            undecided += 1
            undecided_at.append(value)
        return d

    def kind(d: Any) -> str:
        cert = getattr(d, "infeasibility", None)
        return getattr(cert, "kind", "") if d.verdict in RULED_OUT else ""

    d_lo = run(lo)
    if not d_lo.feasible:
        below = lo if d_lo.verdict in RULED_OUT else math.nan
        return Bisection("below", math.nan, below, None, n, undecided, d_lo.verdict,
                         kind(d_lo))
    d_hi = run(hi)
    if d_hi.feasible:
        return Bisection("above", hi, math.nan, d_hi, n, undecided, FEASIBLE)
    cert_hi = hi if d_hi.verdict in RULED_OUT else math.nan
    kind_hi = kind(d_hi)
    while not narrow(lo, hi):
        mid = split(lo, hi)
        d_mid = run(mid)
        if d_mid.feasible:
            lo, d_lo = mid, d_mid
        else:
            hi = mid
            if d_mid.verdict in RULED_OUT:
                cert_hi, kind_hi = mid, kind(d_mid)
    if not math.isfinite(cert_hi):
        return Bisection("unbracketed", lo, cert_hi, d_lo, n, undecided, FEASIBLE, kind_hi)
    inside = sum(lo < v < cert_hi for v in undecided_at)
    return Bisection("bracketed", lo, cert_hi, d_lo, n, undecided, FEASIBLE, kind_hi,
                     wide=not narrow(lo, cert_hi), inside=inside)
