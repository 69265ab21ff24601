"""Stabilization regions over a two-parameter family of TS models (the paper's section 3.1.1).

A *family* is a callable ``family(a, b) -> TSModel``, such as
:func:`tsfuzzy.paper.examples.stabilization_example`. For several design methods this module
computes

* :func:`feasibility_grid` -- which points of a grid ``a x b`` each method can stabilize
  (the paper's stabilization-region figure, chapter 4), optionally with the sampled Lyapunov-decrease
  certificate :func:`tsfuzzy.check_decrease` of every feasible design;
* :func:`frontier` -- for each ``a``, the largest ``b`` in a bracket for which a method is
  feasible, by bisection to a given tolerance.

Both take an optional ``executor`` (any :class:`concurrent.futures.Executor`); the work is
split into one task per (method, ``a``) and mapped over it. With a
:class:`~concurrent.futures.ProcessPoolExecutor` the family must be picklable (a
module-level function, not a lambda). Past one machine, the executor of a Dask cluster,
``dask.distributed.Client(address).get_executor()``, works the same way (the optional
extra ``distributed``, ``pip install -e ".[distributed]"``; connect over TLS, see the
book's page "Sweeps on a cluster"); Dask pickles tasks with cloudpickle, so a lambda
works there, and each worker process compiles each problem structure once.

``solver=`` (and ``solver_options=``) run every design with another cvxpy solver (SCS
for chapter 7's second opinion); the same two numpy certificates decide every verdict.

Every point records the design's verdict (``"feasible"``, ``"infeasible"`` by a Farkas
certificate, or ``"undecided"``); a frontier is a certified bracket.

The method names are those of :data:`tsfuzzy.methods.REGION_METHODS`:

``"quadratic"``
    :func:`tsfuzzy.design_quadratic` (common quadratic Lyapunov function).
``"nullsum"``
    :func:`tsfuzzy.design_flf_nullsum` (fuzzy Lyapunov function, null-sum bound).
``"global-noL"``
    :func:`tsfuzzy.design_global` with ``derivative_gain=False`` (Theorem 2, ``L = 0``).
``"global"``
    :func:`tsfuzzy.design_global` (Theorem 2 with the derivative gain ``L(hdot)``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _solve, _validation
from . import designs as _designs
from . import methods as _methods
from ._sweep import certified_bisection, map_tasks
from ._validation import integer, positive_scalar, real_array
from .checks import check_decrease
from .models import TSModel
from .results import DESIGN_VERDICTS, UNDECIDED

__all__ = [
    "FeasibilityGrid",
    "Frontier",
    "feasibility_grid",
    "frontier",
]



# -- result objects -------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FeasibilityGrid:
    """Result of :func:`feasibility_grid`.

    Attributes
    ----------
    a : (na,) ndarray
        First parameter of the family.
    b : (nb,) ndarray
        Second parameter of the family.
    methods : tuple of str
        The methods, in the order given.
    feasible : dict of str to (na, nb) bool ndarray
        ``feasible[method][i, j]`` is the design's ``feasible`` at ``(a[i], b[j])``
        (certified feasible; False is not a proof of infeasibility, see ``verdict``).
    margin : dict of str to (na, nb) float ndarray
        The design's ``margin`` (largest LMI eigenvalue; ``nan`` if the solver returned
        nothing).
    certified : dict of str to (na, nb) bool ndarray or None
        ``feasible`` and :func:`tsfuzzy.check_decrease` ``.ok`` (None if ``certify`` was
        False).
    max_decrease : dict of str to (na, nb) float ndarray or None
        ``check_decrease(...).max_decrease`` at feasible points, ``nan`` elsewhere (None if
        ``certify`` was False).
    alpha : float
        The scalar of Theorem 1 used by the fuzzy-Lyapunov methods.
    phi : float or (r,) ndarray
        The derivative bounds ``|hdot_i| <= phi_i``.
    n_designs : int
        Number of LMI designs solved.
    wall_time : float
        Wall time of the whole computation in seconds.
    status : dict of str to (na, nb) ndarray of str
        The solver's status of each design.
    solver : str
        The cvxpy solver used (``"CLARABEL"`` by default).
    verdict : dict of str to (na, nb) ndarray of str
        The design's verdict at each point: ``"feasible"``, ``"infeasible"`` (an exact
        Farkas certificate), ``"no_margin"`` (a bounded one) or ``"undecided"``.
    kind : dict of str to (na, nb) ndarray of str
        The kind of the Farkas certificate of each point ruled out, ``"exact"``
        (infeasible) or ``"bounded"`` (no_margin;
        :class:`tsfuzzy.results.FarkasCertificate`), ``""`` elsewhere.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> g = tsf.regions.feasibility_grid(examples.stabilization_example, [0.0],
    ...                                  [1.0, 1.5], ["quadratic"])
    >>> g.verdict["quadratic"].tolist(), g.counts("quadratic")
    ([['feasible', 'infeasible']], {'feasible': 1, 'infeasible': 1, 'no_margin': 0, 'undecided': 0})
    >>> g.methods, g.feasible["quadratic"].shape, g.n_designs
    (('quadratic',), (1, 2), 2)
    >>> g.feasible["quadratic"], g.certified["quadratic"]
    (array([[ True, False]]), array([[ True, False]]))
    >>> g.solver, g.status["quadratic"].shape
    ('CLARABEL', (1, 2))
    """

    a: np.ndarray
    b: np.ndarray
    methods: tuple[str, ...]
    feasible: dict[str, np.ndarray]
    margin: dict[str, np.ndarray]
    certified: dict[str, np.ndarray] | None
    max_decrease: dict[str, np.ndarray] | None
    alpha: float
    phi: Any
    n_designs: int
    wall_time: float
    status: dict[str, np.ndarray] = None
    solver: str = "CLARABEL"
    verdict: dict[str, np.ndarray] = None
    kind: dict[str, np.ndarray] = None

    def __repr__(self) -> str:
        counts = ", ".join(f"{m}={self.count(m)}" for m in self.methods)
        return (f"FeasibilityGrid({self.a.size} x {self.b.size} points, feasible: {counts})")

    def count(self, method: str) -> int:
        """Number of grid points where ``method`` is feasible."""
        return int(self.feasible[_known(self, method)].sum())

    def counts(self, method: str) -> dict[str, int]:
        """Number of grid points of each verdict of ``method``, in the order of
        :data:`tsfuzzy.results.DESIGN_VERDICTS`."""
        v = self.verdict[_known(self, method)]
        return {word: int((v == word).sum()) for word in DESIGN_VERDICTS}

    def kinds(self, method: str) -> dict[str, int]:
        """Number of points of ``method`` ruled out, by the kind of their certificate:
        ``{"exact": ...`` (infeasible) ``, "bounded": ...}`` (no_margin)."""
        k = self.kind[_known(self, method)]
        return {word: int((k == word).sum()) for word in ("exact", "bounded")}

    def undecided(self, method: str) -> np.ndarray:
        """(na, nb) bool mask of the points where ``method`` is undecided."""
        return self.verdict[_known(self, method)] == UNDECIDED

    def nested(self, inner: str, outer: str) -> bool:
        """True if ``outer`` is feasible at every grid point where ``inner`` is."""
        fi, fo = self.feasible[_known(self, inner)], self.feasible[_known(self, outer)]
        return bool(np.all(fo | ~fi))

    def only(self, method: str, over: str) -> np.ndarray:
        """(na, nb) bool mask of the points where ``method`` is feasible and ``over`` is not."""
        return self.feasible[_known(self, method)] & ~self.feasible[_known(self, over)]


@dataclass(frozen=True, eq=False)
class Frontier:
    """Result of :func:`frontier`: ``b_max(a)`` for each method.

    For each method and each ``a[i]``, the bisection keeps ``b_lo[i]`` (the largest ``b``
    at which the method was certified feasible) and ``b_hi[i]`` (the smallest ``b`` above
    it at which it was certified infeasible by a Farkas certificate): a certified
    bracket. Points that neither certificate decides (``"undecided"``, within a thin band
    of the frontier) are bisected as if infeasible but never become ``b_hi``, so
    ``b_hi - b_lo`` is at most ``tol`` unless undecided points lie inside: ``wide`` marks
    those brackets, ``n_inside`` counts their undecided points. The reported ``b_max`` is
    ``b_lo``: a value the method is certified to reach.

    Attributes
    ----------
    a : (na,) ndarray
    methods : tuple of str
    b_max : dict of str to (na,) ndarray
        ``b_lo`` where ``status == "bracketed"``; the bracket's upper end where
        ``status == "above"`` (the frontier is at least that); ``nan`` where
        ``status == "below"``.
    b_lo, b_hi : dict of str to (na,) ndarray
        The certified bracket: last certified feasible and first certified infeasible
        ``b`` (``nan`` where there is none).
    status : dict of str to (na,) ndarray of str
        ``"bracketed"``: certified feasible at ``b_lo`` and certified infeasible at
        ``b_hi``; ``"above"``: feasible at the upper end of ``bracket`` (the frontier is
        not inside it); ``"below"``: not certified feasible at the lower end (its verdict
        is in ``verdict_low``); ``"unbracketed"``: feasible at ``b_lo`` but no point above
        it was certified infeasible.
    n_undecided : dict of str to (na,) int ndarray
        Undecided designs met by each bisection.
    verdict_low : dict of str to (na,) ndarray of str
        The verdict at the lower end of ``bracket``.
    kind_hi : dict of str to (na,) ndarray of str
        The kind of the Farkas certificate at ``b_hi`` (``"exact"`` or ``"bounded"``;
        ``""`` where there is no certified infeasible end).
    wide : dict of str to (na,) ndarray of bool
        ``status == "bracketed"`` but ``b_hi - b_lo > tol``: the bracket is certified at
        both ends, wider than asked because undecided points lie inside it.
    n_inside : dict of str to (na,) int ndarray
        Undecided designs strictly inside the certified bracket ``(b_lo, b_hi)`` (0
        where there is none).
    decrease_ok : dict of str to (na,) ndarray of bool or None
        :func:`tsfuzzy.check_decrease` ``.ok`` of the design at ``b_max`` (False where
        ``b_max`` is nan; None if ``certify`` was False).
    bracket : (float, float)
    tol : float
    alpha : float
    phi : float or (r,) ndarray
    n_designs : int
        Number of LMI designs solved.
    wall_time : float
        Seconds.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> f = tsf.regions.frontier(examples.stabilization_example, [0.0], ["quadratic"],
    ...                          tol=0.1)
    >>> str(f.status["quadratic"][0]), f.b_max["quadratic"].shape
    ('bracketed', (1,))
    >>> bool(f.b_hi["quadratic"][0] - f.b_lo["quadratic"][0] <= 0.1)
    True
    >>> bool(f.b_max["quadratic"][0] == f.b_lo["quadratic"][0])
    True
    >>> f.wide["quadratic"], f.n_inside["quadratic"]
    (array([False]), array([0]))
    """

    a: np.ndarray
    methods: tuple[str, ...]
    b_max: dict[str, np.ndarray]
    b_lo: dict[str, np.ndarray]
    b_hi: dict[str, np.ndarray]
    status: dict[str, np.ndarray]
    decrease_ok: dict[str, np.ndarray] | None
    bracket: tuple[float, float]
    tol: float
    alpha: float
    phi: Any
    n_designs: int
    wall_time: float
    n_undecided: dict[str, np.ndarray] = None
    verdict_low: dict[str, np.ndarray] = None
    kind_hi: dict[str, np.ndarray] = None
    wide: dict[str, np.ndarray] = None
    n_inside: dict[str, np.ndarray] = None

    def __repr__(self) -> str:
        return (f"Frontier({self.a.size} values of a, methods={self.methods}, "
                f"bracket={self.bracket}, tol={self.tol:g})")


def _known(result: Any, method: str) -> str:
    if method not in result.methods:
        raise ValueError(f"method {method!r} is not in this result; it has {result.methods}")
    return method


# -- validation -----------------------------------------------------------------------------

def _check_family(family: Any, a0: float, b0: float) -> None:
    if not callable(family):
        raise TypeError(f"family must be a callable family(a, b) -> TSModel, got "
                        f"{type(family).__name__}")
    model = family(a0, b0)
    if not isinstance(model, TSModel):
        raise TypeError(f"family(a, b) must return a tsfuzzy.TSModel, got "
                        f"{type(model).__name__}")


def _check_values(name: str, values: Any) -> np.ndarray:
    arr = real_array(name, values)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array of parameter values, got "
                         f"shape {arr.shape}")
    return arr


def _check_methods(methods: Any) -> tuple[str, ...]:
    if isinstance(methods, str):
        methods = (methods,)
    try:
        methods = tuple(methods)
    except TypeError:
        raise TypeError(f"methods must be a method name or a sequence of them, got "
                        f"{type(methods).__name__}") from None
    if not methods:
        raise ValueError("methods must name at least one method")
    for m in methods:
        if not isinstance(m, str):
            raise TypeError(f"methods must hold strings, got {type(m).__name__}")
        if m not in _methods.REGION_METHODS:
            raise ValueError(f"unknown method {m!r} in methods; choose from "
                             f"{_methods.REGION_METHODS}")
    if len(set(methods)) != len(methods):
        raise ValueError(f"methods has duplicates: {methods}")
    return methods


def _check_phi(phi: Any) -> Any:
    arr = real_array("phi", phi)
    if arr.ndim > 1:
        raise ValueError(f"phi must be a scalar or a 1-D array (one bound per rule), got "
                         f"shape {arr.shape}")
    if np.any(arr < 0):
        raise ValueError(f"phi must be >= 0, got {arr}")
    return float(arr) if arr.ndim == 0 else arr


def _solver_kw(solver: Any, solver_options: Any) -> dict:
    """The solver arguments of every design, checked once before any task runs."""
    opts = _solve.SolveOptions.parse(solver, solver_options)
    return {"solver": None, "solver_options": opts}


# -- the tasks ------------------------------------------------------------------------------

def _grid_task(task: tuple) -> tuple:
    """All ``b`` for one (method, a): feasibility, margin, and the decrease check."""
    family, method, a, bs, alpha, phi, certify, n_samples, solver = task
    feas, marg, dec, ok, status, verdict, kind = [], [], [], [], [], [], []
    for b in bs:
        d = _designs.design_method(method, family(a, b), alpha=alpha, phi=phi, **solver)
        feas.append(d.feasible)
        verdict.append(d.verdict)
        cert = d.infeasibility
        kind.append(cert.kind if cert is not None and cert.certified else "")
        marg.append(d.margin)
        status.append(d.status)
        if certify and d.feasible:
            c = check_decrease(d, n_samples=n_samples)
            dec.append(c.max_decrease)
            ok.append(c.ok)
        else:
            dec.append(np.nan)
            ok.append(False)
    return feas, marg, dec, ok, status, verdict, kind


def _bisect_task(task: tuple) -> tuple:
    """Bisection of ``b`` for one (method, a):
    (b_lo, b_hi, status, decrease_ok, n, n_undecided, verdict at the lower end, kind of
    the certificate at b_hi, wide, undecided points inside the bracket)."""
    family, method, a, lo, hi, tol, alpha, phi, certify, n_samples, solver = task
    res = certified_bisection(
        lambda b: _designs.design_method(method, family(a, b), alpha=alpha, phi=phi, **solver),
        lo, hi,
        split=lambda x, y: 0.5 * (x + y), narrow=lambda x, y: y - x <= tol)
    ok = bool(certify and res.design is not None
              and check_decrease(res.design, n_samples=n_samples).ok)
    return (res.lo, res.hi, res.status, ok, res.n, res.undecided, res.verdict_low,
            res.kind_hi, res.wide, res.inside)


# -- the public functions ---------------------------------------------------------------------

def feasibility_grid(family: Callable[[float, float], TSModel], a: ArrayLike, b: ArrayLike,
                     methods: Sequence[str] = _methods.REGION_METHODS, *, alpha: float = 0.04,
                     phi: ArrayLike = 1.0, certify: bool = True, n_samples: int = 200,
                     executor: Executor | None = None, solver: str | None = None,
                     solver_options: dict | None = None) -> FeasibilityGrid:
    """Which points of the grid ``a x b`` each method can stabilize.

    Parameters
    ----------
    family : callable
        ``family(a, b)`` returns the :class:`~tsfuzzy.TSModel` at the point ``(a, b)``,
        e.g. :func:`tsfuzzy.paper.examples.stabilization_example`. Must be picklable when
        ``executor`` is a process pool.
    a : (na,) array_like
        Values of the first parameter.
    b : (nb,) array_like
        Values of the second parameter.
    methods : sequence of str, optional
        Names from :data:`tsfuzzy.methods.REGION_METHODS` (default: all four).
    alpha : float, optional
        The scalar of Theorem 1 for the fuzzy-Lyapunov methods (> 0).
    phi : float or (r,) array_like, optional
        Derivative bounds ``|hdot_i| <= phi_i`` (>= 0).
    certify : bool, optional
        Also run :func:`tsfuzzy.check_decrease` on every feasible design.
    n_samples : int, optional
        Random membership vectors of each decrease check.
    executor : concurrent.futures.Executor, optional
        Where to run the ``len(methods) * na`` tasks (one per method and ``a``); serial by
        default.
    solver : str, optional
        A cvxpy solver name for every design (Clarabel by default).
    solver_options : dict, optional
        Keyword options of that solver.

    Returns
    -------
    FeasibilityGrid
        Arrays of shape ``(na, nb)``, indexed ``[i, j]`` for ``(a[i], b[j])``.

    Raises
    ------
    TypeError
        If ``family`` is not callable or does not return a ``TSModel``, if ``executor`` is
        not an ``Executor``, or if ``certify`` is not a bool.
    ValueError
        If ``a`` or ``b`` is not a non-empty finite 1-D array, a method is unknown or
        repeated, ``alpha <= 0`` or ``phi < 0``.

    References
    ----------
    The paper's stabilization-region figure (chapter 4) (section 3.1.1).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> g = tsf.regions.feasibility_grid(examples.stabilization_example,
    ...                                  [0.0, 10.0], [1.0, 1.6], ["quadratic", "global"])
    >>> g.feasible["global"]
    array([[ True, False],
           [ True,  True]])
    """
    start = time.perf_counter()
    a = _check_values("a", a)
    b = _check_values("b", b)
    methods = _check_methods(methods)
    alpha = positive_scalar("alpha", alpha)
    phi = _check_phi(phi)
    certify = _validation.boolean("certify", certify)
    n_samples = integer("n_samples", n_samples)
    _validation.executor(executor)
    solver = _solver_kw(solver, solver_options)
    _check_family(family, float(a[0]), float(b[0]))
    bs = [float(v) for v in b]
    tasks = [(family, m, float(ai), bs, alpha, phi, certify, int(n_samples), solver)
             for m in methods for ai in a]
    out = map_tasks(executor, _grid_task, tasks)
    feasible, margin, certified, max_dec, status, verdict, kind = {}, {}, {}, {}, {}, {}, {}
    for k, m in enumerate(methods):
        rows = out[k * a.size:(k + 1) * a.size]
        feasible[m] = np.array([r[0] for r in rows], dtype=bool).reshape(a.size, b.size)
        verdict[m] = np.array([r[5] for r in rows], dtype=str).reshape(a.size, b.size)
        kind[m] = np.array([r[6] for r in rows], dtype="<U7").reshape(a.size, b.size)
        margin[m] = np.array([r[1] for r in rows], dtype=float).reshape(a.size, b.size)
        max_dec[m] = np.array([r[2] for r in rows], dtype=float).reshape(a.size, b.size)
        certified[m] = np.array([r[3] for r in rows], dtype=bool).reshape(a.size, b.size)
        status[m] = np.array([r[4] for r in rows], dtype=str).reshape(a.size, b.size)
    return FeasibilityGrid(a=a, b=b, methods=methods, feasible=feasible, margin=margin,
                           certified=certified if certify else None,
                           max_decrease=max_dec if certify else None, alpha=alpha, phi=phi,
                           n_designs=len(methods) * a.size * b.size,
                           wall_time=time.perf_counter() - start, status=status,
                           solver=solver["solver_options"].solver, verdict=verdict,
                           kind=kind)


def frontier(family: Callable[[float, float], TSModel], a: ArrayLike,
             methods: Sequence[str] = _methods.REGION_METHODS, *, bracket: tuple[float, float] = (1.0, 2.0),
             tol: float = 1e-3, alpha: float = 0.04, phi: ArrayLike = 1.0,
             certify: bool = True, n_samples: int = 200,
             executor: Executor | None = None, solver: str | None = None,
             solver_options: dict | None = None) -> Frontier:
    """The frontier ``b_max(a)`` of each method, by bisection on ``b``.

    For each method and each ``a[i]``, the design is tried at both ends of ``bracket``;
    if it is feasible at the lower end and infeasible at the upper end, the interval is
    halved until it is at most ``tol`` wide (the certified bracket can end wider, with
    undecided points inside it: ``Frontier.wide``). This assumes that, at fixed ``a``, the
    feasible ``b`` form an interval that contains the lower end of the bracket (check it,
    e.g. against :func:`feasibility_grid`).

    Parameters
    ----------
    family : callable
        ``family(a, b) -> TSModel`` (picklable for a process pool).
    a : (na,) array_like
        Values of the first parameter.
    methods : sequence of str, optional
        Names from :data:`tsfuzzy.methods.REGION_METHODS`.
    bracket : (float, float), optional
        ``(b_low, b_high)`` with ``b_low < b_high``.
    tol : float, optional
        Width of the final bisection interval (> 0).
    alpha : float, optional
        The scalar of Theorem 1 (> 0).
    phi : float or (r,) array_like, optional
        Derivative bounds ``|hdot_i| <= phi_i``.
    certify : bool, optional
        Run :func:`tsfuzzy.check_decrease` on the design at ``b_max``.
    n_samples : int, optional
        Random membership vectors of each decrease check.
    executor : concurrent.futures.Executor, optional
        Where to run the ``len(methods) * na`` bisections; serial by default.
    solver : str, optional
        A cvxpy solver name for every design (Clarabel by default).
    solver_options : dict, optional
        Keyword options of that solver.

    Returns
    -------
    Frontier
        Arrays of shape ``(na,)`` per method.

    Raises
    ------
    TypeError
        As :func:`feasibility_grid`.
    ValueError
        As :func:`feasibility_grid`, and if ``bracket`` is not two finite increasing
        numbers or ``tol`` is not a finite number > 0.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> f = tsf.regions.frontier(examples.stabilization_example, [10.0], ["global"],
    ...                          tol=0.01)
    >>> str(f.status["global"][0]), bool(f.b_hi["global"][0] - f.b_lo["global"][0] <= 0.01)
    ('bracketed', True)
    """
    start = time.perf_counter()
    a = _check_values("a", a)
    methods = _check_methods(methods)
    br = real_array("bracket", bracket)
    if br.shape != (2,) or not br[0] < br[1]:
        raise ValueError(f"bracket must be two numbers (b_low, b_high) with b_low < b_high, "
                         f"got {bracket!r}")
    lo, hi = float(br[0]), float(br[1])
    tol = positive_scalar("tol", tol)
    alpha = positive_scalar("alpha", alpha)
    phi = _check_phi(phi)
    certify = _validation.boolean("certify", certify)
    n_samples = integer("n_samples", n_samples)
    _validation.executor(executor)
    solver = _solver_kw(solver, solver_options)
    _check_family(family, float(a[0]), lo)
    tasks = [(family, m, float(ai), lo, hi, tol, alpha, phi, certify, int(n_samples),
              solver) for m in methods for ai in a]
    out = map_tasks(executor, _bisect_task, tasks)
    b_max, b_lo, b_hi, status, dec, undecided, v_low = {}, {}, {}, {}, {}, {}, {}
    kind_hi, wide, inside = {}, {}, {}
    for k, m in enumerate(methods):
        rows = out[k * a.size:(k + 1) * a.size]
        undecided[m] = np.array([r[5] for r in rows], dtype=int)
        v_low[m] = np.array([r[6] for r in rows], dtype=object).astype(str)
        kind_hi[m] = np.array([r[7] for r in rows], dtype="<U7")
        wide[m] = np.array([r[8] for r in rows], dtype=bool)
        inside[m] = np.array([r[9] for r in rows], dtype=int)
        b_lo[m] = np.array([r[0] for r in rows], dtype=float)
        b_hi[m] = np.array([r[1] for r in rows], dtype=float)
        status[m] = np.array([r[2] for r in rows], dtype=object).astype(str)
        dec[m] = np.array([r[3] for r in rows], dtype=bool)
        b_max[m] = b_lo[m].copy()
    return Frontier(a=a, methods=methods, b_max=b_max, b_lo=b_lo, b_hi=b_hi, status=status,
                    decrease_ok=dec if certify else None, bracket=(lo, hi), tol=tol,
                    alpha=alpha, phi=phi, n_designs=int(sum(r[4] for r in out)),
                    wall_time=time.perf_counter() - start, n_undecided=undecided,
                    kind_hi=kind_hi,
                    verdict_low=v_low, wide=wide, n_inside=inside)
