"""Searches over the scalar parameters that the paper chose by hand.

Theorems 1-3 leave ``alpha`` (and, for the local design, the bounds ``phi`` and ``mu``) to
the user; the paper picks them "by a heuristic". This module searches them:

* :func:`best_alpha` -- the ``alpha`` that maximises the frontier ``b_max`` of a global
  method at a fixed ``a`` (:func:`tsfuzzy.regions.frontier`): a grid of ``alpha`` on a log
  scale, then :func:`scipy.optimize.minimize_scalar` (bounded) on ``log10 alpha`` between
  the neighbours of the best grid point;
* :func:`largest_phi` -- the largest derivative bound ``phi`` for which a global method
  is feasible on a model, by bisection on ``log phi``;
* :func:`largest_decay_rate`, :func:`smallest_input_bound`, :func:`smallest_gain_bound`
  -- the best of each design specification of :mod:`tsfuzzy.specs` (chapter 11), by
  certified bisection as for ``phi``;
* :func:`doa_area_search` -- the ``(alpha, phi, mu)`` (or ``(alpha, phi)`` without the
  derivative gain) that maximise the area of the estimate ``Omega*(1)`` of a local design
  (:func:`tsfuzzy.design_local`, :func:`tsfuzzy.doa.level_set`): a coarse grid, then
  :func:`scipy.optimize.minimize` (Nelder-Mead or Powell, with bounds) from the best grid
  point.

Every result is certified: the returned design is re-solved at the best parameters and
must be ``feasible`` by the package's numpy check; for :func:`best_alpha` it must also
pass :func:`tsfuzzy.check_decrease`, and for :func:`doa_area_search`
:func:`tsfuzzy.checks.audit`. The grids take an optional ``executor``
(:class:`concurrent.futures.Executor`); the refinements are sequential.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize

from . import _validation, checks, designs, doa, regions
from . import methods as _methods
from . import specs as _specs
from ._sweep import certified_bisection, map_tasks
from ._validation import comparable, positive_scalar, real_array
from .checks import check_decrease
from .local import design_local
from .models import TSModel, check_model
from .results import EXTREME_GAINS, Design, LocalDesign, warn_if_extreme_gains

__all__ = ["AlphaSearch", "DoaSearch", "PhiSearch", "SpecSearch", "best_alpha",
           "doa_area_search", "largest_decay_rate", "largest_phi", "smallest_gain_bound",
           "smallest_input_bound"]

#: The global methods that have Theorem 1's scalar ``alpha`` (from the registry).
_FLF_METHODS = tuple(m for m in _methods.REGION_METHODS if _methods.METHODS[m].uses_alpha)


# -- results ----------------------------------------------------------------------------

class _Certified:
    """The result vocabulary of a search: ``ok`` is ``certified``; ``message`` says why
    its best point is not certified (``""`` if it is)."""

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``certified``."""
        return self.certified

    @property
    def message(self) -> str:
        """Why the search's best point is not certified (``""`` if it is)."""
        if self.certified:
            return ""
        d = self.design
        if d is None:
            return "no design was certified feasible"
        return d.message if not d.feasible else self._why_not()

    def _why_not(self) -> str:
        return "the design fails the sampled decrease (check_decrease)"


def _wide_note(what: str, lo: float, hi: float, measure: str, inside: int) -> str:
    """What a search says when its certified bracket is wider than asked."""
    lo_s, hi_s = comparable(lo, hi)
    count = f"{inside} undecided design" + ("" if inside == 1 else "s")
    return (f"the certified bracket [{lo_s}, {hi_s}] of {what} is wider than asked "
            f"({measure}): {count} inside it, never taken as its end")


@dataclass(frozen=True, eq=False)
class AlphaSearch(_Certified):
    """Result of :func:`best_alpha`.

    Attributes
    ----------
    method : str
        The global method searched.
    a : float
        The value of the family's first parameter.
    alphas : (k,) ndarray
        The grid of ``alpha``.
    b_max : (k,) ndarray
        The frontier at each grid ``alpha`` (``nan`` if infeasible at the lower end of
        the bracket; the upper end if feasible there).
    grid_alpha, grid_b_max : float
        The best grid point and its frontier.
    alpha, best_b_max : float
        The best ``alpha`` found (grid or refinement) and its frontier.
    refined : bool
        True if the refinement found a strictly larger frontier than the grid.
    design : Design
        The design of ``method`` at ``(a, best_b_max)`` with ``alpha``.
    decrease_ok : bool
        :func:`tsfuzzy.check_decrease` of ``design``.
    certified : bool
        ``design.feasible and decrease_ok``.
    evaluations : (q, 2) ndarray
        Every ``(alpha, b_max)`` evaluated, grid first.
    n_designs : int
        LMI designs solved in all bisections.
    wall_time : float
        Seconds.
    wide : bool
        The bisection of ``b`` at ``alpha`` ended with its certified bracket wider than
        ``tol`` (undecided designs inside it, never taken as its end): ``best_b_max``
        is certified, but may lie further than ``tol`` below the frontier.
    note : str
        That, in words, with the bracket and the undecided designs (``""`` unless
        ``wide``).
    n_wide : int
        Bisections (grid and refinement) whose certified bracket was wider than
        ``tol``.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> res = tsf.search.best_alpha(examples.stabilization_example, 10.0,
    ...                             alphas=[0.01, 0.04, 0.1], refine=False, tol=0.05)
    >>> res.method, res.a, res.b_max.shape, res.evaluations.shape
    ('global', 10.0, (3,), (3, 2))
    >>> res.refined, res.design.method, bool(res.alpha == res.grid_alpha)
    (False, 'global', True)
    >>> res.wide, res.note, res.n_wide
    (False, '', 0)
    """

    method: str
    a: float
    alphas: np.ndarray
    b_max: np.ndarray
    grid_alpha: float
    grid_b_max: float
    alpha: float
    best_b_max: float
    refined: bool
    design: Design = field(repr=False)
    decrease_ok: bool
    certified: bool
    evaluations: np.ndarray = field(repr=False)
    n_designs: int
    wall_time: float
    wide: bool = False
    note: str = ""
    n_wide: int = 0


@dataclass(frozen=True, eq=False)
class DoaSearch(_Certified):
    """Result of :func:`doa_area_search`.

    Attributes
    ----------
    derivative_gain : bool
        Whether the designs have the derivative gain ``L(hdot)``.
    alphas, phis : (ka,), (kp,) ndarray
        The grid axes.
    mus : (km,) ndarray or None
        The grid axis of ``mu`` (None without the derivative gain).
    areas : (ka, kp, km) or (ka, kp) ndarray
        Area of ``Omega*(1)`` at each grid point, ``nan`` where the design is infeasible.
    grid_best : dict of str to float
        Parameters of the best grid point (keys ``alpha``, ``phi`` and ``mu``).
    grid_area : float
        Its area.
    best : dict of str to float
        Parameters of the certified best point.
    area : float
        Its area at ``resolution`` (the search's objective).
    final_area : float
        Its polygon area at ``final_resolution``.
    design : LocalDesign
        The design at ``best``.
    audit : tsfuzzy.results.AuditResult
        :func:`tsfuzzy.checks.audit` of ``design``.
    certified : bool
        ``design.feasible and audit.ok``.
    refine_message : str
        The message of :func:`scipy.optimize.minimize` (``""`` without refinement).
    evaluations : (q, d + 1) ndarray
        Every point evaluated (``log10 alpha, log10 phi[, mu]``) and its area (0 if
        infeasible), grid first.
    n_grid, n_refine : int
        Designs solved on the grid and in the refinement.
    wall_time : float
        Seconds.

    Examples
    --------
    A search evaluates many local designs (seconds); its result holds, among others:

    >>> import dataclasses
    >>> import tsfuzzy as tsf
    >>> [f.name for f in dataclasses.fields(tsf.search.DoaSearch)][:6]
    ['derivative_gain', 'alphas', 'phis', 'mus', 'areas', 'grid_best']
    """

    derivative_gain: bool
    alphas: np.ndarray
    phis: np.ndarray
    mus: np.ndarray | None
    areas: np.ndarray = field(repr=False)
    grid_best: dict
    grid_area: float
    best: dict
    area: float
    final_area: float
    design: LocalDesign = field(repr=False)
    audit: Any = field(repr=False)
    certified: bool
    refine_message: str
    evaluations: np.ndarray = field(repr=False)
    n_grid: int
    n_refine: int
    wall_time: float

    def _why_not(self) -> str:
        return self.audit.message if self.audit is not None else "not audited"

    @property
    def n_designs(self) -> int:
        """Designs solved: ``n_grid + n_refine``."""
        return self.n_grid + self.n_refine


# -- validation -------------------------------------------------------------------------

def _axis(name: str, values: Any, *, low: float = 0.0, high: float = np.inf,
          open_high: bool = False) -> np.ndarray:
    arr = real_array(name, values)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {arr.shape}")
    bad = (arr <= low) | ((arr >= high) if open_high else (arr > high))
    if np.any(bad):
        rng = f"({low:g}, {high:g})" if open_high else f"> {low:g}"
        raise ValueError(f"{name} must hold values in {rng}, got {arr}")
    if np.any(np.diff(arr) <= 0):
        raise ValueError(f"{name} must be strictly increasing, got {arr}")
    return arr


def _count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# -- best alpha for a frontier ------------------------------------------------------------

def _bmax_task(task: tuple) -> tuple[float, int, bool, float, int]:
    """``(b_max, designs, wide, b_hi, undecided designs inside the bracket)`` at one
    ``alpha``."""
    family, a, method, alpha, phi, bracket, tol = task
    f = regions.frontier(family, [a], [method], bracket=bracket, tol=tol, alpha=alpha,
                         phi=phi, certify=False)
    status = str(f.status[method][0])
    value = -np.inf if status == "below" else float(f.b_max[method][0])
    return (value, int(f.n_designs), bool(f.wide[method][0]), float(f.b_hi[method][0]),
            int(f.n_inside[method][0]))


def best_alpha(family: Callable[[float, float], TSModel], a: float, method: str = "global",
               *, alphas: ArrayLike | None = None, phi: ArrayLike = 1.0,
               bracket: tuple[float, float] = (1.0, 2.0), tol: float = 1e-3,
               refine: bool = True, xatol: float = 0.01, maxiter: int = 20,
               executor: Executor | None = None) -> AlphaSearch:
    """The ``alpha`` that maximises the frontier ``b_max(a)`` of a global method.

    Parameters
    ----------
    family : callable
        ``family(a, b) -> TSModel``, e.g. :func:`tsfuzzy.paper.examples.stabilization_example`
        (picklable for a process pool).
    a : float
        The first parameter of the family, fixed.
    method : {"nullsum", "global-noL", "global"}, optional
        A method that uses ``alpha``.
    alphas : (k,) array_like, optional
        Increasing grid of ``alpha > 0``; by default 21 values from 1e-3 to 10 on a log
        scale.
    phi : float or (r,) array_like, optional
        Derivative bounds ``|hdot_i| <= phi_i``.
    bracket : (float, float), optional
        Bisection bracket of ``b`` (:func:`tsfuzzy.regions.frontier`).
    tol : float, optional
        Bisection tolerance on ``b``.
    refine : bool, optional
        Refine with :func:`scipy.optimize.minimize_scalar` (bounded, on ``log10 alpha``)
        between the grid neighbours of the best grid point.
    xatol : float, optional
        Tolerance of the refinement on ``log10 alpha``.
    maxiter : int, optional
        Largest number of refinement evaluations.
    executor : concurrent.futures.Executor, optional
        Where to run the grid's bisections (one task per ``alpha``).

    Returns
    -------
    AlphaSearch

    Raises
    ------
    ValueError
        Unknown ``method``, ``alphas`` not positive and increasing, bad ``tol``,
        ``xatol`` or ``maxiter``, or no ``alpha`` of the grid feasible at the lower end
        of the bracket.
    TypeError
        If ``executor`` is not an ``Executor`` or ``refine`` is not a bool.

    Notes
    -----
    ``b_max`` is known to ``tol`` only, so it is a step function of ``alpha`` at that
    resolution; the refinement keeps a point only if its ``b_max`` is strictly larger.

    Examples
    --------
    A coarse grid of three values, without refinement:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> res = tsf.search.best_alpha(examples.stabilization_example, 10.0,
    ...                             alphas=[0.01, 0.04, 0.1], refine=False, tol=0.05)
    >>> bool(res.alpha in res.alphas), res.certified
    (True, True)
    >>> bool(res.best_b_max == np.nanmax(res.b_max))
    True
    """
    start = time.perf_counter()
    if method not in _FLF_METHODS:
        raise ValueError(f"method must be one of {_FLF_METHODS} (a method that uses "
                         f"alpha), got {method!r}")
    if alphas is None:
        alphas = np.logspace(-3, 1, 21)
    alphas = _axis("alphas", alphas)
    a = float(real_array("a", a, ndim=0))
    tol = positive_scalar("tol", tol)
    xatol = positive_scalar("xatol", xatol)
    maxiter = _count("maxiter", maxiter, 1)
    if not isinstance(refine, (bool, np.bool_)):
        raise TypeError(f"refine must be True or False, got {refine!r}")
    executor = _validation.executor(executor)
    br = (float(bracket[0]), float(bracket[1]))
    tasks = [(family, a, method, float(al), phi, br, tol) for al in alphas]
    out = map_tasks(executor, _bmax_task, tasks)
    values = np.array([o[0] for o in out])
    n_designs = sum(o[1] for o in out)
    if not np.any(np.isfinite(values)):
        raise ValueError(f"no alpha of the grid makes {method!r} feasible at "
                         f"(a, b) = ({a:g}, {br[0]:g})")
    k = int(np.argmax(values))
    evals = [(float(al), float(v)) for al, v in zip(alphas, values)]
    ends = [o[2:] for o in out]  # (wide, b_hi, inside) of each bisection, as evals
    best_a, best_v, k_best = float(alphas[k]), float(values[k]), k
    refined = False
    if refine and alphas.size >= 2:
        lo = np.log10(alphas[max(k - 1, 0)])
        hi = np.log10(alphas[min(k + 1, alphas.size - 1)])

        def negative(s: float) -> float:
            nonlocal n_designs
            v, nd, *end = _bmax_task((family, a, method, float(10 ** s), phi, br, tol))
            n_designs += nd
            evals.append((float(10 ** s), float(v)))
            ends.append(tuple(end))
            return -v if np.isfinite(v) else 1e3

        optimize.minimize_scalar(negative, bounds=(lo, hi), method="bounded",
                                 options={"xatol": xatol, "maxiter": maxiter})
        for j, (al, v) in enumerate(evals[alphas.size:], start=alphas.size):
            if v > best_v:
                best_a, best_v, refined, k_best = al, v, True, j
    wide, b_hi, inside = ends[k_best]
    note = ""
    if wide:
        width_s, tol_s = comparable(b_hi - best_v, tol)
        note = _wide_note(f"b_max at alpha = {best_a:.6g}", best_v, b_hi,
                          f"b_hi - b_lo = {width_s} > tol = {tol_s}", inside)
    design = designs.design_method(method, family(a, best_v), alpha=best_a, phi=phi)
    dec = bool(design.feasible and check_decrease(design).ok)
    return AlphaSearch(method=method, a=a, alphas=alphas, b_max=np.where(
        np.isfinite(values), values, np.nan), grid_alpha=float(alphas[k]),
        grid_b_max=float(values[k]), alpha=best_a, best_b_max=best_v, refined=refined,
        design=design, decrease_ok=dec, certified=bool(design.feasible and dec),
        evaluations=np.array(evals), n_designs=int(n_designs),
        wall_time=time.perf_counter() - start, wide=bool(wide), note=note,
        n_wide=int(sum(e[0] for e in ends)))


# -- the domain-of-attraction area ---------------------------------------------------------

def _area_task(task: tuple) -> tuple[bool, float]:
    """(feasible, area of Omega*(1)) of one local design."""
    model, xbar, zeta, dg, alpha, phi, mu, resolution = task
    d = design_local(model, alpha=alpha, phi=phi, mu=mu if dg else None, xbar=xbar, zeta=zeta,
                     derivative_gain=dg)
    if not d.feasible:
        return False, 0.0
    area = doa.level_set(model, d, xbar, resolution).area_polygon
    return True, float(area) if np.isfinite(area) else 0.0


def doa_area_search(model: TSModel, xbar: ArrayLike, zeta: Sequence[ArrayLike], *,
                    alphas: ArrayLike, phis: ArrayLike, mus: ArrayLike | None = None,
                    derivative_gain: bool = True, refine: bool = True,
                    method: str = "Nelder-Mead", max_evaluations: int = 30,
                    bounds: Sequence[tuple[float, float]] | None = None,
                    step: Sequence[float] | None = None, resolution: int = 201, final_resolution: int = 401,
                    executor: Executor | None = None) -> DoaSearch:
    """The parameters of Theorem 3 that maximise the area of ``Omega*(1)``.

    Each evaluation solves :func:`tsfuzzy.design_local` (which maximises ``log det H``)
    and measures the polygon area of :func:`tsfuzzy.doa.level_set` at ``resolution``; an
    infeasible design scores 0. The grid ``alphas x phis x mus`` is evaluated first; the
    refinement then runs :func:`scipy.optimize.minimize` on
    ``(log10 alpha, log10 phi[, mu])`` from the best grid point. The best point is
    certified: its design must be feasible and pass :func:`tsfuzzy.checks.audit`; if it does
    not, the next best evaluated point is tried (up to five).

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients, ``n = 2`` (for the area).
    xbar : (2,) array_like
        The state box.
    zeta : list of r (s_v, 2) array_like
        Gradient vertices (see :func:`tsfuzzy.design_local`).
    alphas, phis : (ka,), (kp,) array_like
        Increasing grids of ``alpha > 0`` and ``phi > 0``.
    mus : (km,) array_like, optional
        Increasing grid of ``mu`` in (0, 1); required with the derivative gain, ignored
        without it.
    derivative_gain : bool, optional
        Search designs with (default) or without ``L(hdot)``.
    refine : bool, optional
        Run the local refinement.
    method : {"Nelder-Mead", "Powell"}, optional
        The :func:`scipy.optimize.minimize` method (both honour ``bounds``).
    max_evaluations : int, optional
        Largest number of designs in the refinement (``maxfev``).
    bounds : sequence of (low, high), optional
        Bounds of ``(log10 alpha, log10 phi[, mu])`` in the refinement; by default half a
        decade beyond each grid axis for ``alpha`` and ``phi`` and ``[0.05, 0.95]`` for
        ``mu``.
    step : sequence of float, optional
        Initial steps of the refinement in ``(log10 alpha, log10 phi[, mu])``: the edges
        of Nelder-Mead's initial simplex, or Powell's initial directions; by default
        ``(0.15, 0.1[, 0.05])``.
    resolution : int, optional
        Grid of :func:`tsfuzzy.doa.level_set` during the search (odd, >= 11).
    final_resolution : int, optional
        Grid of the final area of the best point.
    executor : concurrent.futures.Executor, optional
        Where to run the grid's designs (one task per grid point).

    Returns
    -------
    DoaSearch

    Raises
    ------
    ValueError
        Grids that are empty, not increasing or out of range, ``mus`` missing with the
        derivative gain, an unknown ``method``, bad ``bounds`` or counts, or no feasible
        grid point.
    TypeError
        Bad ``model``, ``zeta`` or ``executor``; ``derivative_gain`` or ``refine`` not a
        bool.

    Examples
    --------
    A search evaluates at least two local designs and an audit (about 2 s even on a single
    grid point), so this example only shows the call and a check made before any design:

    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> tsf.search.doa_area_search(ex.model, ex.xbar, ex.zeta, alphas=[0.006],
    ...                            phis=[28.5])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    ValueError: mus is required with the derivative gain ...

    With ``mus=[0.83]``, ``refine=False`` and ``resolution=21`` the same call returns a
    certified :class:`DoaSearch` with ``best == {"alpha": 0.006, "phi": 28.5, "mu": 0.83}``.
    """
    start = time.perf_counter()
    dg = _validation.boolean("derivative_gain", derivative_gain)
    refine = _validation.boolean("refine", refine)
    model = check_model(model)
    alphas, phis = _axis("alphas", alphas), _axis("phis", phis)
    if dg:
        if mus is None:
            raise ValueError("mus is required with the derivative gain (values in (0, 1))")
        mus = _axis("mus", mus, high=1.0, open_high=True)
    else:
        mus = None
    _, _, _, xbar, zeta = _validation.local_inputs(model, phis[0], 0.5 if dg else None,
                                                   xbar, zeta, dg)
    if method not in ("Nelder-Mead", "Powell"):
        raise ValueError(f"method must be 'Nelder-Mead' or 'Powell', got {method!r}")
    max_evaluations = _count("max_evaluations", max_evaluations, 1)
    for name, res in (("resolution", resolution), ("final_resolution", final_resolution)):
        if isinstance(res, bool) or not isinstance(res, (int, np.integer)) or res < 11 \
                or res % 2 == 0:
            raise ValueError(f"{name} must be an odd integer >= 11, got {res!r}")
    executor = _validation.executor(executor)
    bounds, step = _refine_box(alphas, phis, dg, bounds, step)
    space = _DoaSpace(model, xbar, zeta, dg, int(resolution))
    grid_y = space.grid(alphas, phis, mus)
    out = map_tasks(executor, _area_task, [space.task(space.point(y)) for y in grid_y])
    shape = (alphas.size, phis.size) + ((mus.size,) if dg else ())
    areas = np.array([o[1] if o[0] else np.nan for o in out]).reshape(shape)
    if not any(o[0] for o in out):
        raise ValueError("no grid point gives a feasible local design")
    space.evals.update({y: o[1] for y, o in zip(grid_y, out)})
    k = int(np.nanargmax(areas.ravel()))
    y0, grid_area = grid_y[k], float(areas.ravel()[k])
    message = space.refine(y0, method, bounds, step, max_evaluations) if refine else ""
    best, design, audit, area, certified = _certify_best(space, y0, grid_area)
    final_area = float("nan")
    if design is not None:
        final_area = float(doa.level_set(model, design, xbar, final_resolution).area_polygon)
    ev = np.array([list(y) + [v] for y, v in space.evals.items()])
    return DoaSearch(derivative_gain=dg, alphas=alphas, phis=phis, mus=mus, areas=areas,
                     grid_best=space.point(y0), grid_area=grid_area, best=best, area=area,
                     final_area=final_area, design=design, audit=audit,
                     certified=bool(certified and design is not None and design.feasible),
                     refine_message=message, evaluations=ev, n_grid=len(grid_y),
                     n_refine=space.n_refine, wall_time=time.perf_counter() - start)


def _refine_box(alphas: np.ndarray, phis: np.ndarray, dg: bool, bounds: Any,
                step: Any) -> tuple[list, np.ndarray]:
    """The bounds and initial steps of the refinement in ``(log10 alpha, log10 phi[, mu])``."""
    dim = 3 if dg else 2
    if bounds is None:
        bounds = [(np.log10(alphas[0]) - 0.5, np.log10(alphas[-1]) + 0.5),
                  (np.log10(phis[0]) - 0.5, np.log10(phis[-1]) + 0.5)]
        if dg:
            bounds.append((0.05, 0.95))
    bounds = [tuple(map(float, b)) for b in bounds]
    if len(bounds) != dim or any(not lo < hi for lo, hi in bounds):
        raise ValueError(f"bounds must be {dim} pairs (low, high) with low < high, got "
                         f"{bounds}")
    if step is None:
        step = (0.15, 0.1, 0.05)[:dim]
    step = real_array("step", step)
    if step.shape != (dim,) or np.any(step <= 0):
        raise ValueError(f"step must hold {dim} positive numbers, got {step}")
    if dg and not (0 < bounds[2][0] and bounds[2][1] < 1):
        raise ValueError(f"the bounds of mu must lie inside (0, 1), got {bounds[2]}")
    return bounds, step


class _DoaSpace:
    """The search space of :func:`doa_area_search`: points, tasks, evaluations."""

    def __init__(self, model: TSModel, xbar: np.ndarray, zeta: list, dg: bool,
                 resolution: int) -> None:
        self.model, self.xbar, self.zeta, self.dg = model, xbar, zeta, dg
        self.resolution = resolution
        self.exact: dict[tuple, dict] = {}  # grid points keep their given values
        self.evals: dict[tuple, float] = {}
        self.n_refine = 0

    def point(self, y: Sequence[float]) -> dict:
        key = tuple(float(v) for v in y)
        if key in self.exact:
            return dict(self.exact[key])
        p = {"alpha": float(10 ** y[0]), "phi": float(10 ** y[1])}
        p["mu"] = float(y[2]) if self.dg else None
        return p

    def task(self, p: dict) -> tuple:
        return (self.model, self.xbar, self.zeta, self.dg, p["alpha"], p["phi"], p["mu"],
                self.resolution)

    def grid(self, alphas: np.ndarray, phis: np.ndarray, mus: np.ndarray | None) -> list:
        grid_y, grid_p = [], []
        for al in alphas:
            for ph in phis:
                for mu in (mus if self.dg else [None]):
                    y = (np.log10(al), np.log10(ph)) + ((mu,) if self.dg else ())
                    grid_y.append(tuple(float(v) for v in y))
                    grid_p.append({"alpha": float(al), "phi": float(ph),
                                   "mu": None if mu is None else float(mu)})
        self.exact.update(zip(grid_y, grid_p))
        return grid_y

    def refine(self, y0: tuple, method: str, bounds: list, step: np.ndarray,
               max_evaluations: int) -> str:
        """Run :func:`scipy.optimize.minimize` from ``y0``; return its message."""
        def negative(y: np.ndarray) -> float:
            key = tuple(float(v) for v in np.round(y, 12))
            if key not in self.evals:
                self.n_refine += 1
                self.evals[key] = _area_task(self.task(self.point(key)))[1]
            return -self.evals[key]

        dim = len(y0)
        options: dict[str, Any] = {"maxfev": max_evaluations}
        steps = np.array(step, dtype=float)
        if method == "Nelder-Mead":
            simplex = np.array([y0] * (dim + 1), dtype=float)
            for j in range(dim):
                s_j = steps[j] if y0[j] + steps[j] <= bounds[j][1] else -steps[j]
                simplex[j + 1, j] += s_j
            options.update(xatol=1e-3, fatol=1e-3, initial_simplex=simplex)
        else:
            options.update(xtol=1e-3, ftol=1e-4, direc=np.diag(steps))
        res = optimize.minimize(negative, np.array(y0), method=method, bounds=bounds,
                                options=options)
        return str(res.message)


def _certify_best(space: _DoaSpace, y0: tuple, grid_area: float) -> tuple:
    """The best evaluated point whose design is feasible and passes the audit (of five)."""
    ranked = sorted(space.evals.items(), key=lambda kv: -kv[1])
    design = audit = None
    best, area, certified = dict(space.point(y0)), grid_area, False
    for y, val in ranked[:5]:
        if val <= 0:
            break
        p = space.point(y)
        d = design_local(space.model, alpha=p["alpha"], phi=p["phi"], mu=p["mu"], xbar=space.xbar, zeta=space.zeta,
                         derivative_gain=space.dg)
        if not d.feasible:
            continue
        au = checks.audit(space.model, d, phi=p["phi"], mu=p["mu"], xbar=space.xbar)
        design, audit, best, area = d, au, p, float(val)
        if au.ok:
            certified = True
            break
    return best, design, audit, area, certified


# -- the largest derivative bound ------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PhiSearch(_Certified):
    """Result of :func:`largest_phi`.

    Attributes
    ----------
    method : str
    alpha : float
    phi_max : float
        The largest ``phi`` certified feasible (``nan`` if not certified feasible at the
        lower end, the upper end if feasible there).
    phi_hi : float
        The smallest ``phi`` above ``phi_max`` certified infeasible by a Farkas
        certificate (``nan`` if none): ``(phi_max, phi_hi)`` is a certified bracket.
    status : str
        ``"bracketed"``, ``"above"``, ``"below"`` or ``"unbracketed"``, as in
        :class:`tsfuzzy.regions.Frontier`. ``"bracketed"`` says that both ends are
        certified; ``wide`` says whether the bracket is also as narrow as ``rtol`` asks.
    design : Design or None
        The design at ``phi_max`` (None if ``status == "below"``).
    all_certified : bool
        Every feasible design met in the bisection passed :func:`tsfuzzy.check_decrease`.
    certified : bool
        ``design`` is feasible and passed :func:`tsfuzzy.check_decrease`.
    n_designs : int
    n_undecided : int
        Designs of the bisection that neither certificate decided (bisected as if
        infeasible, never taken as ``phi_hi``).
    kind_hi : str
        The kind of the Farkas certificate at ``phi_hi`` (``"exact"`` or ``"bounded"``,
        :class:`tsfuzzy.results.FarkasCertificate`); ``""`` when ``phi_hi`` is ``nan``.
    wide : bool
        ``"bracketed"``, but wider than asked: ``phi_hi / phi_max > 1 + rtol``, because
        undecided designs lie between the two ends (never taken as ``phi_hi``).
    note : str
        That, in words: the bracket, ``phi_hi / phi_max - 1`` against ``rtol`` and the
        number of undecided designs inside it (``""`` unless ``wide``).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(8.0, 1.4)
    >>> res = tsf.search.largest_phi(model, "global", alpha=0.04, bracket=(2.0, 8.0), rtol=0.5)
    >>> res.status, round(res.phi_max, 3), res.phi_hi, res.kind_hi
    ('bracketed', 2.828, 4.0, 'exact')
    >>> res.certified, res.all_certified, res.design.method
    (True, True, 'global')
    >>> res.wide, res.note
    (False, '')
    """

    method: str
    alpha: float
    phi_max: float
    phi_hi: float
    status: str
    design: Design | None = field(repr=False)
    all_certified: bool
    certified: bool
    n_designs: int
    n_undecided: int = 0
    kind_hi: str = ""
    wide: bool = False
    note: str = ""


def largest_phi(model: TSModel, method: str, *, alpha: float,
                bracket: tuple[float, float] = (1e-3, 1e3), rtol: float = 1e-3) -> PhiSearch:
    """The largest symmetric bound ``|hdot_i| <= phi`` for which a method is feasible.

    Bisection on ``log phi`` inside ``bracket`` until ``phi_hi / phi_max <= 1 + rtol``;
    an undecided design is bisected as if infeasible but never becomes ``phi_hi``, so the
    certified bracket can end wider than that (``PhiSearch.wide`` and ``note`` say so).
    Every feasible design met is checked with :func:`tsfuzzy.check_decrease`. This
    assumes that the feasible ``phi`` form an interval containing the lower end (true for
    these conditions: a solution for ``phi`` solves every smaller bound, since the
    derivative polytope shrinks).

    Parameters
    ----------
    model : TSModel
    method : {"nullsum", "global-noL", "global"}
    alpha : float
        The scalar of Theorem 1 (> 0).
    bracket : (float, float), optional
        ``(phi_low, phi_high)`` with ``0 < phi_low < phi_high``.
    rtol : float, optional
        Relative width of the final interval (> 0).

    Returns
    -------
    PhiSearch

    Raises
    ------
    ValueError
        Unknown ``method``, bad ``alpha``, ``bracket`` or ``rtol``.
    TypeError
        If ``model`` is not a :class:`~tsfuzzy.TSModel`.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(8.0, 1.4)
    >>> res = tsf.search.largest_phi(model, "global", alpha=0.04, bracket=(2.0, 8.0), rtol=0.5)
    >>> res.status, bool(res.phi_hi / res.phi_max <= 1.5), res.n_designs
    ('bracketed', True, 4)
    """
    if method not in _FLF_METHODS:
        raise ValueError(f"method must be one of {_FLF_METHODS}, got {method!r}")
    model = check_model(model)
    alpha = positive_scalar("alpha", alpha)
    rtol = positive_scalar("rtol", rtol)
    br = real_array("bracket", bracket)
    if br.shape != (2,) or not 0 < br[0] < br[1]:
        raise ValueError(f"bracket must be (phi_low, phi_high) with 0 < phi_low < phi_high, "
                         f"got {bracket!r}")
    lo, hi = float(br[0]), float(br[1])
    all_ok = True

    def design(phi: float) -> Design:
        nonlocal all_ok
        d = designs.design_method(method, model, alpha=alpha, phi=phi)
        if d.feasible and not check_decrease(d).ok:
            all_ok = False
        return d

    res = certified_bisection(design, lo, hi, split=lambda x, y: float(np.sqrt(x * y)),
                              narrow=lambda x, y: y / x <= 1 + rtol)
    if res.status == "below":
        certified = False
    elif res.status == "above":
        certified = all_ok
    else:
        certified = bool(check_decrease(res.design).ok)
    note = ""
    if res.wide:
        excess_s, rtol_s = comparable(res.hi / res.lo - 1, rtol)
        note = _wide_note("phi", res.lo, res.hi,
                          f"phi_hi / phi_max - 1 = {excess_s} > rtol = {rtol_s}", res.inside)
    return PhiSearch(method, alpha, res.lo, res.hi, res.status, res.design, all_ok,
                     certified, res.n, res.undecided, res.kind_hi, res.wide, note)


# -- the best of each specification (tsfuzzy.specs) ----------------------------------------

@dataclass(frozen=True, eq=False)
class SpecSearch(_Certified):
    """Result of :func:`largest_decay_rate`, :func:`smallest_input_bound` and
    :func:`smallest_gain_bound`.

    Attributes
    ----------
    method : str
    spec : {"decay_rate", "input_bound", "gain_bound"}
        The specification searched.
    best : float
        The largest decay rate, or the smallest bound, certified feasible (``nan`` if
        the bracket's easy end is not certified feasible; the hard end if feasible
        there).
    limit : float
        The nearest value beyond ``best`` certified infeasible by a Farkas certificate
        (``nan`` if none): ``best`` and ``limit`` bracket the true optimum.
    status : str
        ``"bracketed"``, ``"above"`` (feasible at the hard end of the bracket),
        ``"below"`` (not feasible at its easy end) or ``"unbracketed"``, as in
        :class:`PhiSearch` (``"bracketed"``: both ends certified; see ``wide``).
    design : Design or None
        The design at ``best`` (None if ``status == "below"``).
    certified : bool
        ``design`` is feasible and passes :func:`tsfuzzy.check_decrease`.
    n_designs, n_undecided : int
        Designs solved, and those neither certificate decided (never taken as
        ``limit``).
    solve_time : float
        Sum of the solver's own times over the designs, s.
    wall_time : float
        Seconds of the whole search.
    check_time : float
        Seconds of its :func:`tsfuzzy.check_decrease` of ``design`` (part of
        ``wall_time``; the rest is the bisection's designs).
    wide : bool
        ``"bracketed"``, but ``best`` and ``limit`` lie further apart than the
        tolerance asked, because undecided designs lie between them (never taken as
        ``limit``).
    note : str
        That, in words: the bracket, its width against the tolerance and the number of
        undecided designs inside it (``""`` unless ``wide``).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> res = tsf.search.largest_decay_rate(model, "quadratic", bracket=(0.0, 4.0),
    ...                                     rtol=0.05)
    >>> res.status, res.certified, bool(res.best < res.limit), res.wide
    ('bracketed', True, True, False)
    """

    method: str
    spec: str
    best: float
    limit: float
    status: str
    design: Design | None = field(repr=False)
    certified: bool
    n_designs: int
    n_undecided: int
    solve_time: float
    wall_time: float
    check_time: float = 0.0
    wide: bool = False
    note: str = ""


def _spec_search(model: Any, method: str, spec: str, alpha: Any, phi: Any,
                 make: Callable[[float], dict], lo: float, hi: float,
                 split: Callable[[float, float], float],
                 narrow: Callable[[float, float], bool],
                 value: Callable[[float], float], fixed: dict,
                 measure: Callable[[float, float], str]) -> SpecSearch:
    """A certified bisection of one specification (feasible at ``lo``, not at ``hi``);
    ``measure(best, limit)`` says how a wide bracket exceeds the tolerance."""
    local = _methods.get(method, _specs.SPEC_METHODS).local
    model = check_model(model)
    if method != "quadratic":
        alpha = positive_scalar("alpha", alpha)
        if phi is None:
            raise ValueError(f"phi is required for the method {method!r}")
    if local:
        for name in ("xbar", "zeta"):
            if name not in fixed:
                raise ValueError(f"{name} is required for the method {method!r} "
                                 f"(Theorem 3's box and gradient rows)")
    start = time.perf_counter()
    solve_time = 0.0

    def design(x: float) -> Design:
        nonlocal solve_time
        with warnings.catch_warnings():  # said once, of the best design (below)
            warnings.filterwarnings("ignore", EXTREME_GAINS, UserWarning)
            if local:
                d = design_local(model, alpha=alpha, phi=phi,
                                 derivative_gain=method == "local", **fixed, **make(x))
            else:
                d = designs.design_method(method, model, alpha=alpha, phi=phi, **fixed,
                                          **make(x))
        solve_time += d.solve_time if np.isfinite(d.solve_time) else 0.0
        return d

    res = certified_bisection(design, lo, hi, split=split, narrow=narrow)
    if res.design is not None:  # the gains the best specification bought, if extreme
        warn_if_extreme_gains(res.design, stacklevel=4)
    t_check = time.perf_counter()
    certified = res.design is not None and bool(check_decrease(res.design).ok)
    t_check = time.perf_counter() - t_check
    best = value(res.lo) if np.isfinite(res.lo) else float("nan")
    limit = value(res.hi) if np.isfinite(res.hi) else float("nan")
    note = ""
    if res.wide:
        note = _wide_note(spec, min(best, limit), max(best, limit), measure(best, limit),
                          res.inside)
    return SpecSearch(method, spec, best, limit, res.status, res.design, certified, res.n,
                      res.undecided, solve_time, time.perf_counter() - start, t_check,
                      res.wide, note)


def _bracket(name: str, bracket: Any, low: float) -> tuple[float, float]:
    br = real_array(name, bracket)
    if br.shape != (2,) or not low <= br[0] < br[1]:
        raise ValueError(f"{name} must be (low, high) with {low:g} <= low < high, got "
                         f"{bracket!r}")
    return float(br[0]), float(br[1])


def largest_decay_rate(model: TSModel, method: str, *, alpha: float | None = None,
                       phi: ArrayLike | None = None,
                       bracket: tuple[float, float] = (0.0, 100.0), rtol: float = 1e-3,
                       atol: float = 1e-6, **specs: Any) -> SpecSearch:
    """The largest decay rate ``beta`` (``Vdot <= -2 beta V``) certified for a method.

    Certified bisection on ``beta`` inside ``bracket`` (as :func:`largest_phi`), until
    ``limit - best <= max(atol, rtol * limit)`` (wider only with undecided designs
    between them: ``SpecSearch.wide``): the feasible rates form an interval
    from 0 (a solution for ``beta`` solves every smaller one, since ``2 beta T_i`` or
    ``2 beta X`` is positive definite). Every design re-solves one compiled problem
    (``2 beta`` is a parameter).

    For Theorem 3 (``"local"``, ``"local-noL"``, :func:`tsfuzzy.design_local`) the
    designs are never certified infeasible (its log det form has no Farkas check): the
    bisection narrows between the largest certified rate and the smallest undecided one
    above it, and ends ``"unbracketed"`` with ``limit`` NaN, unless feasible at the
    bracket's end.

    Parameters
    ----------
    model : TSModel
    method : {"quadratic", "nullsum", "global-noL", "global", "local", "local-noL"}
    alpha : float, optional
        Theorem 1's scalar (required except for ``"quadratic"``).
    phi : float or (r,) array_like, optional
        The bounds ``|hdot_k| <= phi_k`` (required except for ``"quadratic"``).
    bracket : (float, float), optional
        ``(beta_low, beta_high)``, ``0 <= beta_low < beta_high``.
    rtol, atol : float, optional
        Relative and absolute width of the final interval (> 0).
    **specs
        Other specifications held fixed (``input_bound``, ``output_bound``,
        ``gain_bound``), as in :func:`tsfuzzy.design_global`; for Theorem 3 also its
        data ``xbar`` and ``zeta`` (required), ``mu`` (with ``"local"``) and any other
        keyword of :func:`tsfuzzy.design_local`.

    Returns
    -------
    SpecSearch

    Raises
    ------
    ValueError
        Unknown ``method``, a bad bracket, tolerance or specification.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> res = tsf.search.largest_decay_rate(model, "global", alpha=0.04, phi=1.0,
    ...                                     bracket=(0.0, 4.0), rtol=0.05)
    >>> res.spec, res.status, res.design.specs.decay_rate == res.best
    ('decay_rate', 'bracketed', True)
    """
    lo, hi = _bracket("bracket", bracket, 0.0)
    rtol, atol = positive_scalar("rtol", rtol), positive_scalar("atol", atol)
    if "decay_rate" in specs:
        raise TypeError("largest_decay_rate searches decay_rate: do not pass it")

    def measure(best: float, limit: float) -> str:
        width_s, asked_s = comparable(limit - best, max(atol, rtol * limit))
        return f"limit - best = {width_s} > max(atol, rtol * limit) = {asked_s}"

    return _spec_search(model, method, "decay_rate", alpha, phi,
                        lambda b: {"decay_rate": b}, lo, hi,
                        lambda x, y: 0.5 * (x + y),
                        lambda x, y: y - x <= max(atol, rtol * y), float, specs, measure)


def _smallest(model: Any, method: str, spec: str, alpha: Any, phi: Any, bracket: Any,
              rtol: Any, make: Callable[[float], dict], fixed: dict) -> SpecSearch:
    """Bisection on ``-log`` of a bound, so that the feasible end is the lower one."""
    lo, hi = _bracket("bracket", bracket, 0.0)
    if lo <= 0:
        raise ValueError(f"bracket must be (low, high) with 0 < low < high, got {bracket!r}")
    rtol = positive_scalar("rtol", rtol)
    step = float(np.log1p(rtol))

    def measure(best: float, limit: float) -> str:
        excess_s, rtol_s = comparable(best / limit - 1, rtol)
        return f"best / limit - 1 = {excess_s} > rtol = {rtol_s}"

    return _spec_search(model, method, spec, alpha, phi,
                        lambda v: make(float(np.exp(-v))), -np.log(hi), -np.log(lo),
                        lambda x, y: 0.5 * (x + y), lambda x, y: y - x <= step,
                        lambda v: float(np.exp(-v)), fixed, measure)


def smallest_input_bound(model: TSModel, method: str, X0: Any, *,
                         alpha: float | None = None, phi: ArrayLike | None = None,
                         bracket: tuple[float, float] = (1e-3, 1e6), rtol: float = 1e-3,
                         **specs: Any) -> SpecSearch:
    """The smallest ``u_max`` certified for ``input_bound=(u_max, X0)``.

    Certified bisection on ``log u_max`` inside ``bracket`` until the bracket's ratio is
    at most ``1 + rtol`` (a solution for ``u_max`` solves every larger bound); undecided
    designs inside it can leave it wider (``SpecSearch.wide`` and ``note``).

    Parameters
    ----------
    model : TSModel
    method : {"quadratic", "nullsum", "global-noL", "global", "local", "local-noL"}
        As in :func:`largest_decay_rate` (Theorem 3's data in ``**specs``).
    X0 : (n, n) array_like or Hull
        The initial set, as in :func:`tsfuzzy.design_global`.
    alpha, phi : optional
        As in :func:`largest_decay_rate`.
    bracket : (float, float), optional
        ``(u_low, u_high)``, ``0 < u_low < u_high``.
    rtol : float, optional
    **specs
        Other specifications held fixed (``decay_rate``, ``output_bound``,
        ``gain_bound``).

    Returns
    -------
    SpecSearch
        ``best`` is the smallest certified bound, ``limit`` the largest certified
        infeasible one below it.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> res = tsf.search.smallest_input_bound(model, "quadratic", np.eye(2),
    ...                                       bracket=(0.1, 1e3), rtol=0.1)
    >>> res.status, bool(res.limit < res.best <= 1.1 * res.limit)
    ('bracketed', True)
    """
    if "input_bound" in specs:
        raise TypeError("smallest_input_bound searches input_bound: do not pass it")
    return _smallest(model, method, "input_bound", alpha, phi, bracket, rtol,
                     lambda u: {"input_bound": (u, X0)}, specs)


def smallest_gain_bound(model: TSModel, method: str, *, alpha: float | None = None,
                        phi: ArrayLike | None = None,
                        bracket: tuple[float, float] = (1e-3, 1e6), rtol: float = 1e-3,
                        **specs: Any) -> SpecSearch:
    """The smallest ``k`` certified for ``gain_bound=k`` (every ``||K_j||``, and every
    ``||L_k||`` for Theorem 2 with ``L``, at most ``k``).

    Parameters
    ----------
    model : TSModel
    method : {"quadratic", "nullsum", "global-noL", "global", "local", "local-noL"}
        As in :func:`largest_decay_rate` (Theorem 3's data in ``**specs``).
    alpha, phi : optional
        As in :func:`largest_decay_rate`.
    bracket : (float, float), optional
        ``(k_low, k_high)``, ``0 < k_low < k_high``.
    rtol : float, optional
    **specs
        Other specifications held fixed (``decay_rate``, ``input_bound``,
        ``output_bound``).

    Returns
    -------
    SpecSearch

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> res = tsf.search.smallest_gain_bound(model, "quadratic", bracket=(0.1, 1e3),
    ...                                      rtol=0.1)
    >>> res.status, bool(abs(res.design.K).max() <= res.best)
    ('bracketed', True)
    """
    if "gain_bound" in specs:
        raise TypeError("smallest_gain_bound searches gain_bound: do not pass it")
    return _smallest(model, method, "gain_bound", alpha, phi, bracket, rtol,
                     lambda k: {"gain_bound": k}, specs)
