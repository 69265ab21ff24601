"""The global designs: the paper's Theorem 2 (chapter 4, eq-theo-suff) and two baselines.

Each design validates its arguments, states its condition (a method of
:mod:`tsfuzzy.methods` with the model data) and hands it to the one solve-and-certify
path of the package (``tsfuzzy._solve``): the condition is posed in a bounded form
whose optimum measures how feasible it is,

* every LMI block ``G`` is posed as ``G <= t I``; every entry of every decision variable
  is bounded by 1 (the conditions are homogeneous, so this normalisation loses
  nothing), and ``t`` is minimised. The condition is feasible iff ``t* < 0``;
* at the returned numbers each block is re-evaluated with numpy, and the design is
  reported ``feasible`` only if the largest eigenvalue over all blocks (the ``margin``)
  is below ``-margin_tol``;
* a design that is not feasible is ``verdict == "infeasible"`` only if the solver's dual
  multipliers of the block constraints pass the Farkas check of ``tsfuzzy._certify``
  (projected onto the equations of a certificate of infeasibility, they are proven
  positive semidefinite), and ``"undecided"`` otherwise. A solver exception or failure
  becomes a ``Design`` with ``feasible=False``, ``verdict="undecided"`` and the reason in
  ``message``.

The path to the solver is chosen by ``solver_options["path"]`` (default ``"auto"``) and
recorded on the result (``Design.path``, with ``Design.fallback`` saying why another
path than the one asked for was taken):

* ``"fast"``: with Clarabel, a compiled problem is re-solved by applying cvxpy's stored
  parameter-to-data map to the new data and calling Clarabel directly (``"auto"`` for
  problems below ``tsfuzzy._solve.DIRECT_MIN_ENTRIES`` = 2000 block entries);
* ``"direct"``: the conic data are assembled with numpy, without cvxpy, for Clarabel
  (``"auto"`` for problems of at least 2000 block entries, e.g. Theorem 2 with r = 3
  rules and n = 4 states, or r = 5 and n = 2). On this path Clarabel is by default
  *stopped early*: at the first iterate with ``t < 0``, relative primal residual at most
  1e-6 and duality gap at most 0.1 ``|t|``. Such a design has ``status``
  ``"stopped_early"`` and is certified like any other; if its point fails the
  certificate, the problem is solved again to Clarabel's tolerances, so the stop never
  decides a verdict. Its ``objective`` and ``margin`` are those of that point, not of the
  optimum (``benchmarks/early_stop.py`` measures the margin kept against full solves),
  so they do not measure how feasible a large problem is and are not comparable across
  methods or bounds;
* ``"cvxpy"``: ``cvxpy.Problem.solve`` (any other solver always takes it).

``solver_options={"early_stop": None}`` solves to Clarabel's tolerances on every path
(any solver accepts it); a number in (0, 1] sets the gap, and asks for the stop on the
fast path too; on the cvxpy path a number is refused (cvxpy cannot stop early).

``solver=`` picks any conic solver installed for cvxpy (Clarabel by default, SCS for a
second opinion); both certificates are the same for all. SCS runs its bundled QDLDL
factorisation unless ``solver_options`` choose another ``linear_solver`` (its own default,
MKL where it is installed, takes another code path on each CPU family). Problems with the same
structure (method, r, n, m, number of polytope vertices and which of their coordinates
are zero, solver form) are compiled once and re-solved with new model data through
``cvxpy.Parameter`` (DPP); ``alpha``, the null-sum bounds ``phi`` and the vertex values
(through :func:`tsfuzzy.lmis.vertex_products`) are parameters too, so a sweep over
``phi`` or ``lower``/``upper`` compiles once.

:func:`tsfuzzy.checks.check_decrease` is a second,
sampling-based certificate that uses only the recovered ``K``, ``L`` and ``P``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _solve, _validation
from . import methods as _methods
from . import specs as _specs
from .models import TSModel, check_model
from .polytope import box_vertices, derivative_vertices
from .results import (
    EPS,
    FEASIBLE,
    MARGIN_TOL,
    UNDECIDED,
    Design,
    QuadraticRegionDesign,
    warn_if_extreme_gains,
)

__all__ = [
    "clear_problem_cache",
    "design_condition",
    "design_flf_nullsum",
    "design_global",
    "design_method",
    "design_quadratic",
    "design_quadratic_region",
    "problem_cache_info",
    "set_problem_cache_limits",
]


# The sets of derivatives at whose vertices :func:`design_global` poses Theorem 2.
_DERIVATIVE_SETS: tuple[str, ...] = ("polytope", "box")




def clear_problem_cache() -> None:
    """Forget every compiled problem (the next design compiles afresh).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> tsf.clear_problem_cache()
    >>> tsf.design_quadratic(examples.stabilization_example(0.0, 1.0)).feasible
    True
    """
    _solve.clear_cache()


def problem_cache_info() -> tuple:
    """Hits, misses, size and capacity of the cache of compiled problems.

    A miss is one problem built (a cvxpy compilation, or for a large problem the set-up of
    the direct assembly); a hit is a design that re-solved a problem already built, such
    as every design of a sweep over the model data, ``alpha`` or the bounds ``phi`` (or
    ``lower``/``upper``) after the first. The counts are those of this process since the
    last :func:`clear_problem_cache`.

    The cache is bounded by entries (``maxsize``, 64) and by bytes (``maxbytes``, 256 MiB,
    or ``TSFUZZY_PROBLEM_CACHE_MB`` MiB from the environment when tsfuzzy is imported);
    past either bound the least recently used problems are dropped
    (:func:`set_problem_cache_limits`).

    Returns
    -------
    CacheInfo
        A named tuple ``(hits, misses, size, maxsize, nbytes, maxbytes, evictions)``:
        ``nbytes`` the bytes the cached problems hold, as each reports them (the arrays
        and sparse matrices of every part, counted when the part is built; a cvxpy
        problem by an estimate from its expression nodes), ``maxbytes`` the budget
        (None: no bound) and
        ``evictions`` the problems dropped to keep within the bounds.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> tsf.clear_problem_cache()
    >>> for b in (1.0, 1.2, 1.4):
    ...     _ = tsf.design_quadratic(examples.stabilization_example(0.0, b))
    >>> info = tsf.designs.problem_cache_info()
    >>> info.hits, info.misses, info.size
    (2, 1, 1)
    """
    return _solve.cache_info()


def set_problem_cache_limits(*, maxsize: int | None = None,
                             maxbytes: int | None | str = "keep") -> None:
    """Bound the cache of compiled problems of this process.

    Parameters
    ----------
    maxsize : int, optional
        At most this many compiled problems (>= 1); None keeps the current bound.
    maxbytes : int, None or "keep", optional
        At most this many bytes (>= 1) of compiled problems
        (:func:`problem_cache_info`'s ``nbytes``); None removes the bound in bytes,
        ``"keep"`` (default) keeps the current one. The default budget is 256 MiB,
        or ``TSFUZZY_PROBLEM_CACHE_MB`` MiB when that environment variable is set as
        tsfuzzy is imported (how the workers of a cluster get another budget).

    The least recently used problems past the new bounds are dropped at once (never the
    most recently used one); a dropped problem is compiled again when next needed.

    Raises
    ------
    ValueError
        If a bound is not an integer >= 1 (or None, or ``"keep"`` for ``maxbytes``).
    TypeError
        If ``maxbytes`` is another string than ``"keep"``.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> before = tsf.problem_cache_info()
    >>> tsf.set_problem_cache_limits(maxbytes=64 * 2**20)
    >>> tsf.problem_cache_info().maxbytes
    67108864
    >>> tsf.set_problem_cache_limits(maxsize=before.maxsize, maxbytes=before.maxbytes)
    """
    if maxsize is not None:
        maxsize = _validation.integer("maxsize", maxsize, minimum=1)
    if maxbytes is not None and not (isinstance(maxbytes, str) and maxbytes == "keep"):
        if isinstance(maxbytes, str):
            raise TypeError(f"maxbytes must be an integer, None or 'keep', got {maxbytes!r}")
        maxbytes = _validation.integer("maxbytes", maxbytes, minimum=1)
    _solve.set_cache_limits(maxsize, maxbytes)


def _design(method: _methods.Method, model: TSModel, data: dict, *, specs: Any,
            solver: Any, solver_options: Any, margin_tol: float, start: float,
            alpha: float | None, vertices: np.ndarray | None) -> Design:
    """Pose ``method`` through the one path of every design and wrap it in a Design."""
    out = _solve.pose(method, (model.r, model.n, model.m), data, specs=specs,
                      solver=solver, solver_options=solver_options, margin_tol=margin_tol)
    design = Design(method=method.name, feasible=out.feasible, K=out.K, L=out.L, P=out.P,
                  margin=out.margin, status=out.status, solve_time=out.solve_time,
                  wall_time=time.perf_counter() - start, objective=out.objective,
                  variables=out.values, block_margins=out.block_margins,
                  message=out.message, alpha=alpha, vertices=vertices, model=model,
                  verdict=out.verdict, infeasibility=out.infeasibility,
                  options=out.options, path=out.path, fallback=out.fallback,
                  specs=specs, relative_margin=out.relative_margin,
                  relative_block_margins=out.relative_block_margins)
    warn_if_extreme_gains(design, stacklevel=4)
    return design


@_specs.spec_keywords
def design_condition(condition: str | _methods.Method, model: TSModel, *,
                     alpha: float | None = None, inputs: dict | None = None,
                     solver: str | None = None, solver_options: dict | None = None,
                     margin_tol: float = MARGIN_TOL, **specifications: Any) -> Design:
    """Design with any global condition of the registry, the book's or your own.

    The condition (a :class:`tsfuzzy.methods.Method`, or the name of one in
    :data:`tsfuzzy.methods.METHODS`, e.g. one added by :func:`tsfuzzy.methods.register`)
    is posed on the model in the bounded form, solved and certified both ways as every
    design of the book: ``"feasible"`` when its blocks re-evaluated with numpy at the
    solver's numbers pass the acceptance rule, ``"infeasible"`` when the solver's
    multipliers pass the Farkas check, ``"undecided"`` otherwise.

    Parameters
    ----------
    condition : str or Method
        A condition solved in the bounded form (Theorem 3's log det form is
        :func:`tsfuzzy.design_local`).
    model : TSModel
        Any ``r``, ``n``, ``m``.
    alpha : float, optional
        Theorem 1's scalar, required if the condition uses it (``Method.uses_alpha``).
    inputs : dict, optional
        Every other entry of ``Method.inputs`` (e.g. ``"vertices"`` (p, r), ``"phi"``
        (r,)), as the blocks read them.
    solver : str, optional
        As in :func:`design_global`.
    solver_options : dict or SolveOptions, optional
        As in :func:`design_global`.
    margin_tol : float, optional
        As in :func:`design_global`.
    specification keywords

    Returns
    -------
    Design
        ``method`` is the condition's name; ``vertices`` the input ``"vertices"`` if
        given.

    Raises
    ------
    ValueError
        An unknown name, a condition in the log det form, a missing input.
    TypeError
        If ``condition`` is neither a name nor a Method, or ``inputs`` not a dict.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(8.0, 1.4)
    >>> box = tsf.derivative_vertices([-1.0, -1.0], [1.0, 1.0])
    >>> d = tsf.designs.design_condition("global", model, alpha=0.04, inputs={"vertices": box})
    >>> d.method, d.verdict
    ('global', 'feasible')
    >>> tsf.designs.design_condition("global", model, alpha=0.04)
    Traceback (most recent call last):
        ...
    ValueError: the method 'global' needs ['vertices']
    """
    start = time.perf_counter()
    if isinstance(condition, str):
        method = _methods.get(condition)
    elif isinstance(condition, _methods.Method):
        method = condition
    else:
        raise TypeError(f"condition must be a method name or a tsfuzzy.methods.Method, got "
                        f"{type(condition).__name__}")
    if method.objective != "bounded":
        raise ValueError(f"{method.name!r} is solved in the {method.objective} form: use its "
                         f"own design (tsfuzzy.design_local for Theorem 3, "
                         f"tsfuzzy.designs.design_quadratic_region for the quadratic PDC's "
                         f"largest ellipse in a region)")
    model = check_model(model)
    _validation.positive_scalar("margin_tol", margin_tol)
    if method.uses_alpha:
        if alpha is None:
            raise ValueError(f"alpha is required for the method {method.name!r}")
        alpha = _validation.positive_scalar("alpha", alpha)
    else:
        alpha = None
    if inputs is None:
        inputs = {}
    if not isinstance(inputs, dict):
        raise TypeError(f"inputs must be a dict of the method's inputs, got "
                        f"{type(inputs).__name__}")
    specs = _specs.parse(model, derivative_gain=method.derivative_gain, **specifications)
    data = {**_methods.model_data(model, alpha), **inputs}
    vertices = inputs.get("vertices")
    return _design(method, model, data, specs=specs, solver=solver,
                   solver_options=solver_options, margin_tol=margin_tol, start=start,
                   alpha=alpha, vertices=None if vertices is None else np.asarray(vertices))


def _common(model: Any, alpha: Any, margin_tol: Any) -> tuple[TSModel, float]:
    model = check_model(model)
    alpha = _validation.positive_scalar("alpha", alpha)
    _validation.positive_scalar("margin_tol", margin_tol)
    return model, alpha


@_specs.spec_keywords
def design_quadratic(model: TSModel, *, solver: str | None = None,
                     solver_options: dict | None = None,
                     margin_tol: float = MARGIN_TOL, **specifications: Any) -> Design:
    """PDC design with a common quadratic Lyapunov function.

    Finds ``X = P^{-1} > 0`` and ``M_j = K_j X`` with ``N_ii < 0`` and
    ``N_ij + N_ji < 0`` (``i < j``), where
    ``N_ij = A_i X + X A_i' + B_i M_j + M_j' B_i'`` (Tanaka and Wang's relaxed PDC
    conditions; the "quadratic" method of the paper's stabilization-region figure, chapter 4).

    Parameters
    ----------
    model : TSModel
        The TS model, any ``r``, ``n``, ``m``.
    solver : str, optional
        A cvxpy solver name (``cvxpy.installed_solvers()``, e.g. ``"SCS"``); Clarabel by
        default. Every solver's answer is certified by the same numpy rule.
    solver_options : dict or SolveOptions, optional
        As in :func:`design_global`: the solver's settings, checked before the solve,
        and tsfuzzy's ``"early_stop"`` and ``"path"``.
    margin_tol : float, optional
        The design is feasible if every block's largest eigenvalue is ``< -margin_tol``.
    specification keywords

    Returns
    -------
    Design
        With ``L = 0`` and ``P`` the same ``X^{-1}`` for every rule.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    >>> d.feasible
    True
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> fast = tsf.design_quadratic(model, decay_rate=0.3)
    >>> fast.feasible, fast.specs.decay_rate
    (True, 0.3)
    >>> tsf.design_quadratic(model, decay_rate=1.0).verdict
    'infeasible'
    """
    start = time.perf_counter()
    model = check_model(model)
    _validation.positive_scalar("margin_tol", margin_tol)
    specs = _specs.parse(model, **specifications)
    return _design(_methods.get("quadratic"), model, _methods.model_data(model, None),
                   specs=specs, solver=solver, solver_options=solver_options,
                   margin_tol=margin_tol, start=start, alpha=None, vertices=None)


@_specs.spec_keywords
def design_flf_nullsum(model: TSModel, *, alpha: float, phi: ArrayLike,
                       solver: str | None = None, solver_options: dict | None = None,
                       margin_tol: float = MARGIN_TOL, **specifications: Any) -> Design:
    """Fuzzy-Lyapunov PDC with the null-sum bound of Mozelli et al. (2009).

    The slack variables and scalar ``alpha`` are those of the paper's Theorem 1 with
    ``L = 0``; the term ``T(hdot)`` is replaced by its bound ``sum_k phi_k (T_k + Y)``,
    valid when ``T_k + Y >= 0`` and ``|hdot_k| <= phi_k``, with a free symmetric ``Y``
    (this uses ``sum_k hdot_k = 0``). It stands in for the PDC baseline of Lazarini et al.
    (2021), whose conditions are not given in the paper.

    Parameters
    ----------
    model : TSModel
    alpha : float
        The scalar ``alpha > 0`` of ``M2 = alpha M1``.
    phi : float or (r,) array_like
        Symmetric bounds ``|hdot_k| <= phi_k`` (>= 0). ``phi_k = 0`` assumes
        ``hdot_k = 0``: the bound term of rule ``k`` vanishes and nothing is proved where
        ``h_k`` changes (see the Notes of :func:`design_global`).
    solver : str, optional
        A cvxpy solver name (``cvxpy.installed_solvers()``, e.g. ``"SCS"``); Clarabel by
        default. Every solver's answer is certified by the same numpy rule.
    solver_options : dict or SolveOptions, optional
        As in :func:`design_global`: the solver's settings, checked before the solve,
        and tsfuzzy's ``"early_stop"`` and ``"path"``.
    margin_tol : float, optional
    specification keywords

    Returns
    -------
    Design
        With ``L = 0``; ``variables["Y"]`` holds the slack ``Y`` (in the ``T`` coordinates).
        ``vertices`` are those of ``{|v| <= phi, sum v = 0}``, for :func:`tsfuzzy.check_decrease`.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> d = tsf.design_flf_nullsum(model, alpha=0.04, phi=1.0)
    >>> d.method, d.feasible, d.variables["Y"].shape
    ('nullsum', True, (2, 2))
    >>> bool((d.L == 0).all()), d.vertices.shape
    (True, (2, 2))
    """
    start = time.perf_counter()
    model, alpha = _common(model, alpha, margin_tol)
    phi = _validation.bound_vector("phi", phi, model.r, nonnegative=True)
    specs = _specs.parse(model, **specifications)
    data = dict(_methods.model_data(model, alpha), phi=phi)
    return _design(_methods.get("nullsum"), model, data, specs=specs, solver=solver,
                   solver_options=solver_options, margin_tol=margin_tol, start=start,
                   alpha=alpha, vertices=derivative_vertices(-phi, phi))


@_specs.spec_keywords
def design_global(model: TSModel, *, alpha: float, phi: ArrayLike | None = None,
                  lower: ArrayLike | None = None, upper: ArrayLike | None = None,
                  derivative_gain: bool = True, derivative_set: str = "polytope",
                  solver: str | None = None, solver_options: dict | None = None,
                  margin_tol: float = MARGIN_TOL, **specifications: Any) -> Design:
    """The paper's Theorem 2: the new PDC law ``u = [K(h) + L(hdot)] x``.

    Poses ``T_i > 0``, ``M_{i,i,l} < 0`` and ``M_{i,j,l} + M_{j,i,l} < 0`` (``i < j``) at
    every vertex ``v^l`` of the exact polytope ``D_p`` of the membership derivatives
    (:func:`tsfuzzy.polytope.derivative_vertices`), and recovers ``K_j = S_j R^{-1}``,
    ``L_k = U_k R^{-1}`` and ``P_k = R^{-T} T_k R^{-1}``.

    Parameters
    ----------
    model : TSModel
    alpha : float
        The scalar ``alpha > 0`` of Theorem 1.
    phi : float or (r,) array_like, optional
        Symmetric bounds ``|hdot_i| <= phi_i`` (>= 0; ``phi = 0`` assumes ``hdot = 0``,
        see the Notes). Give either ``phi`` or both ``lower`` and ``upper``.
    lower, upper : float or (r,) array_like, optional
        Asymmetric bounds ``lower_i <= hdot_i <= upper_i``.
    derivative_gain : bool, optional
        ``False`` fixes every ``U_k = 0``: the traditional PDC with a fuzzy Lyapunov
        function, the paper's special case.
    derivative_set : {"polytope", "box"}, optional
        Where the conditions are posed in ``hdot``: at the ``p`` vertices of the exact
        polytope ``D_p`` (the paper's Theorem 2, the default), or at the ``2^r`` corners
        of the box ``lower <= hdot <= upper`` without the plane ``sum(hdot) = 0``
        (:func:`tsfuzzy.polytope.box_vertices`; the bound of Jadbabaie, 1999). The box
        contains ``D_p``, so a design feasible on the box is feasible on the polytope.
    solver : str, optional
        A cvxpy solver name (``cvxpy.installed_solvers()``, e.g. ``"SCS"``); Clarabel by
        default. Every solver's answer is certified by the same numpy rule.
    solver_options : dict or SolveOptions, optional
        The solver's own settings, checked against the solver before the solve (an
        unknown or refused one raises ``ValueError``); for SCS they update the defaults
        ``eps_abs = eps_rel = 1e-6``, ``max_iters = 5000``, ``linear_solver = "qdldl"``.
        tsfuzzy's ``"early_stop"`` (``None`` or a number in (0, 1], Clarabel only) and
        ``"path"`` (``"auto"``, ``"cvxpy"``, ``"fast"``, ``"direct"``) are described in
        the module notes. Solves are always cold-started (``warm_start`` is refused).
    margin_tol : float, optional
        Feasible iff every block's largest eigenvalue is ``< -margin_tol``.
    specification keywords

    Returns
    -------
    Design
        ``method`` is ``"global"`` or ``"global-noL"``; ``vertices`` (``(p, r)``, or
        ``(2^r, r)`` on the box) are the points where the conditions were posed, and
        those :func:`tsfuzzy.check_decrease` checks by default.

    Raises
    ------
    ValueError
        Bad shapes or values, ``lower > upper``, an empty polytope (for either
        ``derivative_set``: the bounds must allow ``sum(hdot) = 0``), or a
        ``derivative_set`` other than ``"polytope"`` and ``"box"``.
    TypeError
        If ``model`` is not a :class:`~tsfuzzy.models.TSModel`.

    Notes
    -----
    The number of LMIs is ``r + p r (r + 1) / 2`` for ``p`` vertices (``p = 2^r`` on
    the box).

    ``alpha`` and ``phi`` are keyword-only (by position they still work, with a
    ``DeprecationWarning``).

    **What phi = 0 means.** ``phi_i = 0`` (or ``lower_i = upper_i = 0``) assumes
    ``hdot_i = 0``: with ``phi = 0`` the polytope ``D_p`` is the single point
    ``hdot = 0``, the conditions are posed there only, the terms in ``P(hdot)`` and
    ``L(hdot)`` vanish from every block and the derivative gains ``L_k`` are not
    constrained at all (they come out as whatever the solver returned for ``U_k``). A
    feasible design then proves the decrease of ``V`` only at states where the
    memberships do not change; along a trajectory on which some ``h_i`` moves, nothing
    is proved (:func:`tsfuzzy.plant_simulation.simulate_plant` reports where ``|hdot_i|`` exceeds
    the assumed bound). It is the limit of the conditions, not a stability test; for
    a guarantee that needs no bound on ``hdot`` use :func:`design_quadratic`, and for
    one that makes the bound hold use :func:`tsfuzzy.design_local` (Theorem 3, where
    ``phi`` must be > 0).

    References
    ----------
    eq-theo-suff and eq-vertex-h of chapter 4; Theorem 1's eq-theo-linear (chapter 3).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(a=8.0, b=1.4)
    >>> d = tsf.design_global(model, alpha=0.04, phi=1.0)
    >>> d.feasible, d.K.shape, d.L.shape
    (True, (2, 1, 2), (2, 1, 2))
    >>> box = tsf.design_global(model, alpha=0.04, phi=1.0, derivative_set="box")
    >>> box.vertices.shape, len(box.block_margins), len(d.block_margins)
    ((4, 2), 14, 8)
    """
    start = time.perf_counter()
    model, alpha = _common(model, alpha, margin_tol)
    derivative_gain = _validation.boolean("derivative_gain", derivative_gain)
    if not isinstance(derivative_set, str) or derivative_set not in _DERIVATIVE_SETS:
        raise ValueError(f"derivative_set must be one of {_DERIVATIVE_SETS}, got "
                         f"{derivative_set!r}")
    r = model.r
    if phi is not None:
        if lower is not None or upper is not None:
            raise ValueError("give either phi (symmetric bounds) or lower= and upper=, "
                             "not both")
        phi = _validation.bound_vector("phi", phi, r, nonnegative=True)
        lo, up = -phi, phi
    else:
        if lower is None or upper is None:
            raise ValueError("give phi (symmetric bounds |hdot_i| <= phi_i) or both "
                             "lower= and upper=")
        lo = _validation.bound_vector("lower", _validation.real_array("lower", lower), r)
        up = _validation.bound_vector("upper", _validation.real_array("upper", upper), r)
    vertices = derivative_vertices(lo, up)  # also checks that D_p is not empty
    if derivative_set == "box":
        vertices = box_vertices(lo, up)
    specs = _specs.parse(model, derivative_gain=derivative_gain, **specifications)
    data = dict(_methods.model_data(model, alpha), vertices=vertices)
    return _design(_methods.get("global" if derivative_gain else "global-noL"), model, data,
                   specs=specs, solver=solver, solver_options=solver_options,
                   margin_tol=margin_tol, start=start, alpha=alpha, vertices=vertices)


def design_method(method: str, model: TSModel, *, alpha: float | None = None,
                  phi: ArrayLike | None = None, solver: str | None = None,
                  solver_options: dict | None = None,
                  margin_tol: float = MARGIN_TOL, **specs: Any) -> Design:
    """Run the global design called ``method`` (a key of :data:`tsfuzzy.methods.REGION_METHODS`).

    The same call as the method's own function, with the same defaults: ``alpha`` and
    ``phi`` are required by every method but ``"quadratic"``, as by
    :func:`design_global` and :func:`design_flf_nullsum`.

    Parameters
    ----------
    method : {"quadratic", "nullsum", "global-noL", "global"}
    model : TSModel
    alpha : float
        The scalar of Theorem 1 (required, except by ``"quadratic"``, which ignores it).
    phi : float or (r,) array_like
        Bounds ``|hdot_i| <= phi_i`` (required, except by ``"quadratic"``).
    solver : str, optional
        A cvxpy solver name; Clarabel by default.
    solver_options : dict or SolveOptions, optional
        As in :func:`design_global`.
    margin_tol : float, optional
        Feasible iff every block's largest eigenvalue is ``< -margin_tol``.
    **specs
        ``decay_rate``, ``input_bound``, ``output_bound``, ``gain_bound``, as in
        :func:`design_global` (any other keyword raises ``TypeError``).

    Returns
    -------
    Design

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> m = examples.stabilization_example(8.0, 1.6)
    >>> [tsf.designs.design_method(k, m, alpha=0.04, phi=1.0).feasible
    ...  for k in tsf.methods.REGION_METHODS]
    [False, False, False, True]
    >>> tsf.designs.design_method("quadratic", examples.stabilization_example(0.0, 1.0),
    ...                           solver="SCS").feasible
    True
    """
    spec = _methods.get(method, _methods.REGION_METHODS)
    unknown = set(specs) - set(_specs.KEYWORDS)
    if unknown:
        raise TypeError(f"design_method got unexpected keyword(s) {sorted(unknown)}")
    kw = {"solver": solver, "solver_options": solver_options, "margin_tol": margin_tol,
          **specs}
    if spec.bound == "none":
        return design_quadratic(model, **kw)
    for name, value in (("alpha", alpha), ("phi", phi)):
        if value is None:
            raise ValueError(f"{name} is required for the method {method!r}")
    if spec.bound == "nullsum":
        return design_flf_nullsum(model, alpha=alpha, phi=phi, **kw)
    return design_global(model, alpha=alpha, phi=phi, derivative_gain=spec.derivative_gain, **kw)


# -- the quadratic PDC posed for its region of attraction (tsfuzzy.attraction) ---------

def _region_box(model: TSModel, xbar: Any) -> np.ndarray:
    """``xbar`` checked against the model's region, or the largest centred box in it."""
    if xbar is not None:
        return _validation.box(xbar, model.n, region=model.region)
    if model.region is None:
        raise ValueError("xbar is required: the model states no region (give the box "
                         "|x_k| <= xbar_k the ellipse must lie in)")
    lo, hi = model.region
    if not (np.all(lo < 0) and np.all(hi > 0)):
        raise ValueError(f"xbar is required: the model's region [{lo}, {hi}] does not "
                         f"contain the origin in its interior, so it holds no box "
                         f"|x| <= xbar around it")
    return np.minimum(-lo, hi)


def design_quadratic_region(model: TSModel, *, xbar: ArrayLike | None = None,
                            input_bound: float | None = None, solver: str | None = None,
                            solver_options: dict | None = None,
                            eps: float = EPS) -> QuadraticRegionDesign:
    """The quadratic PDC with the largest invariant ellipse inside the box ``|x| <= xbar``.

    The textbook's largest invariant ellipsoid inside the region (Tanaka and Wang,
    2001, chapter 3; Boyd et al., 1994): maximise ``log det X`` subject to the quadratic
    PDC's conditions (:func:`design_quadratic`: ``X > 0``, ``N_ii < 0``,
    ``N_ij + N_ji < 0`` with ``N_ij = He(A_i X + B_i M_j)``) and the region's faces
    ``e_k' X e_k <= xbar_k^2`` (the Schur complement of
    ``[[xbar_k^2, e_k' X], [X e_k, X]] >= 0``): the ellipse ``x'X^{-1}x <= 1`` lies in
    the box, and on an exact TS model of a plant (:func:`tsfuzzy.sector.sector_model`),
    where the model is the plant, it is invariant and attracted to the origin
    (:func:`tsfuzzy.attraction.region_of_attraction` states the hypotheses). The
    condition is the method ``"quadratic-region"`` of :mod:`tsfuzzy.methods`, posed
    through the one solve-and-certify path of every design; every block is posed
    ``<= -eps I`` and certified ``< 0``. A region's face ``lo_k <= x_k`` or
    ``x_k <= hi_k`` of a box that is not centred gives the same condition with
    ``xbar_k = min(-lo_k, hi_k)``: the ellipse is centred at the origin.

    Parameters
    ----------
    model : TSModel
        Any ``r``, ``n``, ``m``.
    xbar : (n,) array_like, optional
        Half-widths of the box, every entry > 0 and inside the model's ``region`` (if it
        states one). By default the largest box ``|x| <= xbar`` inside the region
        (its half-widths when it is symmetric).
    input_bound : float, optional
        With a bound ``u_max > 0``, also ``||K_j x|| <= u_max`` on the ellipse for every
        rule (``[[X, M_j'], [M_j, u_max^2 I]] >= 0``, posed as its congruence
        ``[[X, M_j'/u_max], [M_j/u_max, I]] >= 0``), so ``||u|| <= u_max`` there. Without
        it nothing bounds the gains, and the largest ellipse can be bought with very
        large ones (the supremum may not be attained: then the solution sits at the
        margin ``eps`` of some block).
    solver : str, optional
        A cvxpy solver that handles PSD and exponential cones; Clarabel by default.
    solver_options : dict or SolveOptions, optional
        The solver's own settings (as in :func:`tsfuzzy.design_local`). The problem is
        compiled by cvxpy at every call (its data are constants).
    eps : float, optional
        The margin every block is posed with.

    Returns
    -------
    QuadraticRegionDesign
        ``verdict`` is ``"feasible"`` when every block re-evaluated with numpy at the
        returned numbers is certified ``< 0``, ``"undecided"`` otherwise (the log det
        form has no Farkas check); ``log_det_X`` the objective.

    Raises
    ------
    ValueError
        If ``xbar`` is not > 0 or leaves the model's region, no ``xbar`` is given for a
        model without a region (or one that does not hold the origin in its interior),
        or ``input_bound`` or ``eps`` is not > 0.
    TypeError
        If ``model`` is not a :class:`~tsfuzzy.models.TSModel`.

    References
    ----------
    K. Tanaka and H. O. Wang, *Fuzzy Control Systems Design and Analysis*, Wiley, 2001,
    chapter 3; S. Boyd, L. El Ghaoui, E. Feron and V. Balakrishnan, *Linear Matrix
    Inequalities in System and Control Theory*, SIAM, 1994, section 5.2.

    Examples
    --------
    The double well's exact sector model on ``|x| <= 1.5``: the largest ellipse against
    the plain quadratic design's largest level set inside the box:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.double_well().sector.model
    >>> d = tsf.designs.design_quadratic_region(model)
    >>> d.verdict, round(d.log_det_X, 2)
    ('feasible', 1.62)
    >>> X = tsf.design_quadratic(model).variables["X"]
    >>> c = np.min(1.5 ** 2 / np.diag(X))  # the largest level set x'X^{-1}x <= c inside
    >>> bool(d.log_det_X > np.linalg.slogdet(c * X)[1])
    True

    With an input bound the ellipse is smaller:

    >>> small = tsf.designs.design_quadratic_region(model, input_bound=2.0)
    >>> small.verdict, bool(small.log_det_X < d.log_det_X)
    ('feasible', True)
    """
    start = time.perf_counter()
    model = check_model(model)
    xbar = _region_box(model, xbar)
    if input_bound is not None:
        input_bound = _validation.positive_scalar("input_bound", input_bound)
    eps = _validation.positive_scalar("eps", eps)
    method = _methods.get("quadratic-region")
    data = {**_methods.model_data(model, None), "xbar": xbar, "input_bound": input_bound}
    # the log det form's data are constants: compiled at every call, not cached; every
    # family is posed with margin eps and certified strictly (< 0)
    out = _solve.pose(method, (model.r, model.n, model.m), data, solver=solver,
                      solver_options=solver_options, margin_tol=0.0, tol=0.0, eps=eps,
                      cache=False)
    log_det = float("nan")
    if out.values:
        sign, value = np.linalg.slogdet(out.values["H"])
        log_det = float(value) if sign > 0 else float("nan")
    families = {f: out.family_margins.get(f, float("nan"))
                for f in _methods.QUADRATIC_REGION_FAMILIES
                if f != "input" or input_bound is not None}
    return QuadraticRegionDesign(
        method=method.name, feasible=out.feasible, K=out.K, L=out.L, P=out.P,
        margin=out.margin, status=out.status, solve_time=out.solve_time,
        wall_time=time.perf_counter() - start, objective=log_det, variables=out.values,
        block_margins=out.block_margins, message=out.message, alpha=None, vertices=None,
        model=model, verdict=FEASIBLE if out.feasible else UNDECIDED, infeasibility=None,
        options=out.options, path=out.path, fallback=out.fallback, xbar=xbar,
        log_det_X=log_det, input_bound=input_bound, eps=eps, family_margins=families)
