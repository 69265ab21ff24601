"""The one solve-and-certify path behind every design (private).

A design names a :class:`~tsfuzzy.methods.Method`, the model data and the options of the
solve (:class:`~tsfuzzy._solve.options.SolveOptions`, checked once before any solve);
this package poses the method's blocks, solves, reads the decision variables back and
hands the numbers to the numpy certificates of :mod:`tsfuzzy._certify`, which import no
solver:

* ``"feasible"`` when the blocks re-evaluated at the returned numbers pass the
  acceptance rule (:func:`tsfuzzy._certify.accept`) and the slack matrix is invertible;
* ``"infeasible"`` when, for the bounded form, the solver's dual multipliers of the block
  constraints pass the exact Farkas check (:func:`tsfuzzy._certify.farkas`), and
  ``"no_margin"`` when they pass the bounded one (no point has the margin
  ``"feasible"`` needs);
* ``"undecided"`` otherwise. The solver's status decides nothing.

One idea per module, the data flowing one way:

==================  =================================================================
``options``         :class:`SolveOptions`: solver, settings, early stop, path; defaults
``formulation``     :class:`Formulation`: the problem as data (bounded or log det form)
``cvxpy_path``      the formulation as a ``cvxpy.Problem`` (DPP), ``problem.solve``
``fast_path``       Clarabel on cvxpy's re-parametrised data (cvxpy internals: only here)
``direct``          the bounded form's conic data assembled with numpy, for Clarabel
``logdet``          Theorem 3's log det form assembled with numpy, for Clarabel
``clarabel``        the one call into Clarabel of our own data, and its early stop
``problem``         :class:`Compiled`: the three paths of one formulation, the choice
``cache``           the LRU cache of compiled problems, bounded by entries and bytes
``expressions``     a user's LMIs (cvxpy expressions) as blocks of coefficients
``normalise``       every block scaled by powers of two, before the solve and checks
==================  =================================================================

``pose`` is the one entry of every design, Theorem 3 and ``certify_lmis``
included: it reads from the condition (a :class:`~tsfuzzy.methods.Method`) what to pose
(its inputs, parameters, structure, zero patterns, objective and scaled families), adds
the specifications (:func:`tsfuzzy.specs.with_specs`), parses the options for the
condition's form, and solves and certifies; a system of blocks given by its
coefficients goes the same way to ``certify_coefficients``. No design spells the solve
layer's parameter names or structure keys.

Any system of blocks given by its coefficients (the LMIs of
:func:`tsfuzzy.certify_lmis`) is solved and decided by ``certify_coefficients``: the
direct path's bounded form of the same coefficients, Clarabel with the direct path's
settings and early stop, the acceptance rule of :func:`tsfuzzy._certify.accept` on its
blocks re-evaluated with numpy, and :func:`tsfuzzy._certify.farkas`, as for a design.

The three paths. With Clarabel, a parametric bounded-form problem is re-solved on the
*fast* path: cvxpy's stored parameter-to-data map is applied to the new parameter vector
and Clarabel is called directly. Large bounded-form problems (at least
:data:`~tsfuzzy._solve.direct.DIRECT_MIN_ENTRIES` block entries) take the *direct* path:
the data are assembled with numpy, without cvxpy's compilation, and Clarabel is stopped
early by default once ``t < 0`` is won (:func:`~tsfuzzy._solve.clarabel.early_stop_rule`;
a stopped point that fails the certificate is solved again without the stop, so the stop
never decides a verdict). Theorem 3's log det form with Clarabel takes the direct path
too (``logdet``: assembled from the data at each solve, one compiled problem per
structure). Every other problem (any other solver, the common ellipse of chapter 8) is
solved by ``cvxpy.Problem.solve``. ``solver_options={"path": ...}`` picks one;
the path taken, and a fallback with its reason, are recorded on every result.

Every solver warning is handled here and nowhere else, and no solver exception reaches a
caller: it becomes an :class:`Outcome` with status ``"solver_error"``, verdict
``"undecided"`` and the reason in its message.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._certify import accept, exact_dependencies, farkas, infeasible_message, primal
from .._coefficients import Coefficients, shift_matrices
from .._outcomes import FEASIBLE, INFEASIBLE, NO_MARGIN, UNDECIDED, FarkasCertificate
from .._validation import comparable
from ..lmis import BlockLabel
from ..methods import Method
from ..specs import with_specs
from .cache import CacheInfo, LRUCache
from .clarabel import EARLY_STOP_RES, STOPPED_EARLY, early_stop_rule, run_clarabel
from .direct import DIRECT_MIN_ENTRIES, bounded_form, normalised, solve_bounded
from .formulation import NONSTRICT_MARGIN, Formulation
from .normalise import to_normalised
from .options import (
    CLARABEL,
    DEFAULTS,
    DIRECT_DEFAULTS,
    EARLY_STOP,
    PATHS,
    SolveOptions,
    solver_name,
)
from .problem import Compiled, RawSolution

__all__ = [
    "CLARABEL",
    "DEFAULTS",
    "DIRECT_DEFAULTS",
    "DIRECT_MIN_ENTRIES",
    "EARLY_STOP",
    "EARLY_STOP_RES",
    "LOOSE_FAMILY",
    "PATHS",
    "STOPPED_EARLY",
    "STRICT_FAMILY",
    "CacheInfo",
    "Compiled",
    "Formulation",
    "Outcome",
    "RawSolution",
    "SolveOptions",
    "accept_coefficients",
    "bounded_form",
    "cache_info",
    "cached_problems",
    "certify_coefficients",
    "clear_cache",
    "compiled",
    "early_stop_rule",
    "normalised",
    "pose",
    "run_clarabel",
    "set_cache_limits",
    "solve_and_certify",
    "solve_bounded",
    "solver_name",
    "to_normalised",
]

#: The cache of compiled problems holds at most this many entries ...
CACHE_SIZE = 64
#: ... and at most this many bytes (the sizes its entries report,
#: :meth:`Compiled.nbytes`), unless the environment variable ``TSFUZZY_PROBLEM_CACHE_MB`` gives another
#: budget in MiB when tsfuzzy is imported (a Dask worker inherits it from the process
#: that starts the cluster); :func:`tsfuzzy.set_problem_cache_limits` changes both.
#: 256 MiB holds every structure of several study sizes: the largest entries of the
#: random-model study are about 13 MiB (Theorem 2 with L at r = n = 3, m = 2, on the
#: fast path, whose cvxpy compilation it keeps); larger problems take the direct path,
#: whose entries hold about 1 MiB.
CACHE_BYTES = 256 * 2**20
CACHE_BYTES_ENV = "TSFUZZY_PROBLEM_CACHE_MB"


def _budget_from_environment() -> int:
    text = os.environ.get(CACHE_BYTES_ENV, "").strip()
    if not text:
        return CACHE_BYTES
    try:
        mib = float(text)
    except ValueError:
        mib = float("nan")
    if not mib > 0 or mib == float("inf"):
        raise ValueError(f"{CACHE_BYTES_ENV} must be a number of MiB > 0, got {text!r}")
    return int(mib * 2**20)


_cache = LRUCache(CACHE_SIZE, _budget_from_environment())


def compiled(form: Formulation) -> Compiled:
    """The compiled problem of ``form``, from the cache or built (and cached)."""
    return _cache.get(form.key() if form.cache else None, lambda: Compiled(form))


def cached_problems() -> list[Compiled]:
    """The compiled problems the cache holds, least recently used first."""
    return _cache.values()


def clear_cache() -> None:
    """Forget every compiled problem and reset the counters."""
    _cache.clear()


def cache_info() -> CacheInfo:
    """``(hits, misses, size, maxsize, nbytes, maxbytes, evictions)`` of the cache of
    compiled problems."""
    return _cache.info()


def set_cache_limits(maxsize: int | None = None, maxbytes: int | None | str = "keep"
                     ) -> None:
    """Bound the cache of compiled problems (None: keep ``maxsize``; ``"keep"``: keep
    ``maxbytes``, None for no bound in bytes); entries past the bounds are dropped."""
    _cache.resize(maxsize, maxbytes)


@dataclass
class Outcome:
    """A solved and certified condition: what every design result is made of."""

    status: str
    solve_time: float
    objective: float
    values: dict = field(default_factory=dict)
    message: str = ""
    margin: float = float("nan")
    block_margins: dict = field(default_factory=dict)
    #: the largest eigenvalue of the normalised strict blocks (what the rule compares)
    relative_margin: float = float("nan")
    #: every normalised block's largest eigenvalue, by label
    relative_block_margins: dict = field(default_factory=dict)
    family_margins: dict = field(default_factory=dict)
    K: np.ndarray | None = None
    L: np.ndarray | None = None
    P: np.ndarray | None = None
    verdict: str = UNDECIDED
    infeasibility: FarkasCertificate | None = None
    options: SolveOptions | None = None
    path: str = ""
    fallback: str = ""

    @property
    def feasible(self) -> bool:
        """Whether the numbers passed the acceptance rule (``verdict == "feasible"``)."""
        return self.verdict == FEASIBLE


def solve_and_certify(form: Formulation, options: SolveOptions, *, margin_tol: float,
                      tol: float = 0.0) -> Outcome:
    """Compile (or reuse), solve, read back, re-evaluate with numpy, recover, decide.

    A run stopped early whose point is not certified is solved again without the stop;
    its ``solve_time`` is then the sum of both runs.

    Parameters
    ----------
    form : Formulation
    options : SolveOptions
        From :meth:`SolveOptions.parse` with the form's objective.
    margin_tol, tol : float
        The acceptance rule's margins (:func:`tsfuzzy._certify.accept`).

    Returns
    -------
    Outcome
    """
    if not isinstance(options, SolveOptions):
        raise TypeError(f"options must be a SolveOptions, got {type(options).__name__}")
    if options.objective != form.objective:
        raise ValueError(f"options are for the {options.objective} form, the formulation "
                         f"is {form.objective}")
    prob = compiled(form)
    first = prob.solve(form.data, options)
    if first.status == STOPPED_EARLY:
        out = _outcome(form, first, options, margin_tol=margin_tol, tol=tol,
                       farkas_check=False)
        if out.feasible:
            return out
        again = prob.solve(form.data, options, early_stop=None)
        out = _outcome(form, again, options, margin_tol=margin_tol, tol=tol, prob=prob)
        out.solve_time += first.solve_time
    else:
        out = _outcome(form, first, options, margin_tol=margin_tol, tol=tol, prob=prob)
    def again(opts: SolveOptions) -> Outcome:
        return _outcome(form, prob.solve(form.data, opts, early_stop=None), opts,
                        margin_tol=margin_tol, tol=tol, prob=prob)

    return _shorter_steps(_refine(out, again, options), again, options)


def _shorter_steps(out: Outcome, again: Any, options: SolveOptions) -> Outcome:
    """``out``, or the first solve with a shorter step (:meth:`SolveOptions.shorter_steps`,
    the log det form) that does not end ``solver_error`` when ``out`` did, unless that
    one is not feasible where ``out`` was; ``solve_time`` is the sum of every run."""
    if out.status != "solver_error":
        return out
    spent = out.solve_time
    for opts in options.shorter_steps():
        second = again(opts)
        spent += second.solve_time
        if second.status == "solver_error" or (out.feasible and not second.feasible):
            continue
        step = dict(opts.settings)["max_step_fraction"]
        note = (f"solved again with Clarabel's max_step_fraction = {step:g} (the first "
                f"solve ended solver_error)")
        second.message = f"{second.message}; {note}" if second.message else note
        second.solve_time = spent
        return second
    out.solve_time = spent
    return out


def _refine(out: Outcome, again: Any, options: SolveOptions) -> Outcome:
    """``out``, or the answer of a second solve at Clarabel's tightened tolerances
    (:meth:`SolveOptions.refined`) when ``out`` is undecided and the second is decided;
    ``solve_time`` is then the sum of both runs and the message says so."""
    tight = options.refined() if out.verdict == UNDECIDED else None
    if tight is None or out.status == "solver_error":
        return out
    second = again(tight)
    if second.verdict == UNDECIDED:
        out.solve_time += second.solve_time
        return out
    second.solve_time += out.solve_time
    note = ("decided by a second solve at tightened tolerances (the first was "
            "undecided)")
    second.message = f"{second.message}; {note}" if second.message else note
    return second


def _outcome(form: Formulation, raw: RawSolution, options: SolveOptions, *,
             margin_tol: float, tol: float, farkas_check: bool = True,
             prob: Compiled | None = None) -> Outcome:
    """Re-evaluate with numpy, recover and decide one solver answer."""
    method, r, n, m = form.method, form.r, form.n, form.m
    nan_g = np.full((r, m, n), np.nan)
    out = Outcome(raw.status, raw.solve_time, raw.objective, raw.values or {}, raw.message,
                  K=nan_g, L=nan_g.copy() if method.derivative_gain else np.zeros((r, m, n)),
                  P=np.full((r, n, n), np.nan), options=options, path=raw.path,
                  fallback=raw.fallback)
    coef = raw.coefficients
    shifts = raw.shifts
    if coef is None and prob is not None and form.objective == "bounded" \
            and not form.scale_corners:  # a sweep's map serves both checks
        coef = prob.coefficients(form.data)
    if coef is not None and shifts is not None:  # the blocks as the solver had them
        coef = coef.scaled(np.asarray(shifts) - coef.shifts)
    if raw.values is not None:
        found = primal(method, raw.values, form.data, r, n, m, margin_tol=margin_tol,
                       tol=tol, status=raw.status, coefficients=coef, shifts=shifts)
        out.block_margins, out.family_margins = found.block_margins, found.family_margins
        out.margin, out.message = found.margin, found.message
        out.relative_margin = found.relative_margin
        out.relative_block_margins = found.relative_block_margins or {}
        if found.gains is not None:
            out.K, out.L, out.P = found.gains
        else:
            out.L = nan_g.copy()
        if found.feasible:
            out.verdict = FEASIBLE
    if not out.feasible and farkas_check and form.objective == "bounded":
        _infeasibility(out, form, raw.duals, coef, margin_tol, shifts)
    return out


def _infeasibility(out: Outcome, form: Formulation, duals: object,
                   coef: Coefficients | None, margin_tol: float,
                   shifts: np.ndarray | None = None) -> None:
    """Run the Farkas check on the multipliers and set the verdict and message.

    ``coef`` are the blocks' coefficients when the direct assembly or a sweep's
    coefficient map already gave them (normalised as the solver had them); otherwise
    they are evaluated here and normalised by the rows' ``shifts`` of the solve.
    """
    if form.scale_corners:  # pragma: no cover - the bounded forms have none
        out.infeasibility = FarkasCertificate(False, "the blocks are posed scaled")
    else:
        if coef is None and duals is not None:
            coef = Coefficients.of_method(form.method, form.data, form.r, form.n, form.m)
            if shifts is not None:
                coef = coef.scaled(np.asarray(shifts))
        out.infeasibility = _as_given(farkas(
            coef, duals, margin_tol=margin_tol,
            redundant=exact_dependencies(form.method, form.data, form.r, form.n, form.m)),
            coef)
    _decide_infeasibility(out)


def _as_given(cert: FarkasCertificate, coef: Coefficients) -> FarkasCertificate:
    """``cert`` with its multipliers for the blocks as given (entry ``(i, j)`` of the
    normalised block's divided by ``2**sh_ij``, then scaled to total trace 1), as
    :func:`tsfuzzy.evaluate_blocks` gives the blocks; the proof was made on the
    normalised ones (``tsfuzzy._solve.normalise``)."""
    if not cert.multipliers or not coef.shifts.any():
        return cert
    labels = [lab for lab, _ in cert.multipliers]
    mats = [np.ldexp(np.asarray(Z, dtype=float), -S) for (_, Z), S in
            zip(cert.multipliers, shift_matrices(coef.shifts, coef.sizes), strict=True)]
    total = sum(float(np.trace(Z)) for Z in mats)
    if total > 0:
        mats = [Z / total for Z in mats]
    return dataclasses.replace(cert, multipliers=tuple(zip(labels, mats, strict=True)))


def _decide_infeasibility(out: Outcome) -> None:
    """The verdict and message of ``out`` from its Farkas check (``out.infeasibility``):
    ``"infeasible"`` from an exact certificate, ``"no_margin"`` from a bounded one."""
    cert = out.infeasibility
    if cert.certified:
        out.verdict = NO_MARGIN if cert.kind == "bounded" else INFEASIBLE
        out.message = infeasible_message(cert)
    else:
        note = f"undecided: no Farkas certificate ({cert.message})"
        out.message = f"{out.message}; {note}" if out.message else note


# -- any system of blocks given by its coefficients (tsfuzzy.certify_lmis) --------------

#: The family name of the strict blocks of a system of coefficients, for the acceptance
#: rule (:func:`tsfuzzy._certify.accept`), and that of its non-strict blocks.
STRICT_FAMILY, LOOSE_FAMILY = "strict", "non-strict"


@dataclass(frozen=True)
class _Families:
    """What the acceptance rule reads of a method: the names of its strict families."""

    strict: tuple[str, ...] = (STRICT_FAMILY,)


def accept_coefficients(coef: Coefficients, top: np.ndarray, *, margin_tol: float,
                        tol: float, status: str | None = None, scale: float = 1.0,
                        ) -> tuple[bool, float, str, dict]:
    """The designs' acceptance rule on blocks given by their largest eigenvalues ``top``
    (:meth:`Coefficients.top_eigenvalues`): ``(feasible, margin, message,
    block_margins)``.

    The strict blocks form one strict family and the others one non-strict family of
    :func:`tsfuzzy._certify.accept`, which decides: every strict block's largest
    eigenvalue ``< -margin_tol``, every other ``<= tol``. ``margin`` is the largest over
    the strict blocks (over every block when none is strict: then the rule is
    ``margin <= tol``). ``block_margins`` are keyed by ``coef.labels``. ``scale``
    multiplies ``margin_tol`` (``max(1, ||x||_inf)`` for homogeneous blocks, as for the
    designs: :func:`tsfuzzy._certify.accept`).
    """
    block_margins = {lab: float(v) for lab, v in zip(coef.labels, top, strict=True)}
    strict = np.asarray(coef.strict, dtype=bool)
    if not strict.any():
        margin = float(np.max(top))
        if margin <= tol:
            return True, margin, "", block_margins
        worst = coef.labels[int(np.argmax(top))]
        quoted = f" with solver status {status}" if status is not None else ""
        margin_s, tol_s = comparable(margin, tol)
        return False, margin, (f"not certified feasible: the largest LMI eigenvalue is "
                               f"{margin_s} (block {worst}){quoted}; the non-strict "
                               f"blocks need <= tol = {tol_s}"), block_margins
    keyed = {BlockLabel("F", (k,), str(lab),
                        group=None if strict[k] else LOOSE_FAMILY): float(v)
             for k, (lab, v) in enumerate(zip(coef.labels, top, strict=True))}
    families = {STRICT_FAMILY: float(np.max(top[strict]))}
    if not strict.all():
        families[LOOSE_FAMILY] = float(np.max(top[~strict]))
    ok, margin, message = accept(_Families(), keyed, families, margin_tol=margin_tol,
                                 tol=tol, status=status, scale=scale)
    return ok, margin, message, block_margins


def certify_coefficients(coef: Coefficients, options: SolveOptions, *, margin_tol: float,
                         tol: float = 0.0) -> Outcome:
    """Solve the bounded form of the blocks ``coef`` with Clarabel and decide it.

    The problem is the designs' direct assembly (:func:`~tsfuzzy._solve.direct.
    bounded_form`), solved with the direct path's settings and early stop of
    ``options``; the verdict is decided as a design's: ``"feasible"`` when the blocks
    re-evaluated with numpy at the returned coordinates pass the acceptance rule
    (:func:`accept_coefficients`), ``"infeasible"`` when the multipliers pass
    :func:`tsfuzzy._certify.farkas`, ``"undecided"`` otherwise. A run stopped early whose
    point is not certified is solved again without the stop (``solve_time`` is the sum).
    Never raises on a solver failure: it is an undecided outcome with the reason.

    Returns
    -------
    Outcome
        ``values`` holds ``{"x": coordinates}`` when the solver returned a point.
    """
    if options.solver != CLARABEL or options.objective != "bounded":
        raise ValueError("the blocks are solved with Clarabel in the bounded form")
    coef = normalised(coef)  # each block normalised by powers of two, as a design's
    out, duals = _coefficient_run(coef, options, options.early_stop_on("direct"),
                                  margin_tol, tol)
    if out.status == STOPPED_EARLY and not out.feasible:  # never decided by the stop
        first = out.solve_time
        out, duals = _coefficient_run(coef, options, None, margin_tol, tol)
        out.solve_time += first
    if not out.feasible:
        out.infeasibility = _as_given(farkas(coef, duals, margin_tol=margin_tol), coef)
        _decide_infeasibility(out)

    def again(opts: SolveOptions) -> Outcome:
        second, duals2 = _coefficient_run(coef, opts, None, margin_tol, tol)
        if not second.feasible:
            second.infeasibility = _as_given(farkas(coef, duals2, margin_tol=margin_tol),
                                             coef)
            _decide_infeasibility(second)
        return second
    return _refine(out, again, options)


def _coefficient_run(coef: Coefficients, options: SolveOptions, rho: float | None,
                     margin_tol: float, tol: float) -> tuple[Outcome, object]:
    """One Clarabel run of :func:`certify_coefficients` and its feasible half:
    ``(outcome, duals)``."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            status, solve_time, x, duals = solve_bounded(
                coef, options.solver_settings("direct"), rho)
    except Exception as exc:  # noqa: BLE001 - no solver exception reaches a caller
        return Outcome("solver_error", float("nan"), float("nan"), {},
                       f"the solver failed ({options.solver}): {type(exc).__name__}: "
                       f"{exc}", options=options, path="direct"), None
    out = Outcome(status, solve_time, float("nan"), {}, options=options, path="direct")
    if x is None:
        out.message = f"the solver returned no point (status {status})"
        return out, duals
    out.objective = float(x[coef.nx])
    out.values = {"x": x[:coef.nx]}
    homogeneous = not coef.habs0.any()  # then margins are compared at |x| <= 1
    scale = max(1.0, float(np.abs(x[:coef.nx]).max(initial=0.0))) if homogeneous else 1.0
    ok, out.relative_margin, out.message, out.relative_block_margins = accept_coefficients(
        coef, coef.top_eigenvalues(x[:coef.nx]), margin_tol=margin_tol, tol=tol,
        status=status, scale=scale)
    # the margins reported are those of the blocks as given (the rule compared the
    # normalised ones)
    top = coef.given_top_eigenvalues(x[:coef.nx])
    out.block_margins = {lab: float(v) for lab, v in zip(coef.labels, top, strict=True)}
    strict = np.asarray(coef.strict, dtype=bool)
    out.margin = float(np.max(top[strict] if strict.any() else top))
    if ok:
        out.verdict = FEASIBLE
    return out, duals


# -- the one entry of every design ------------------------------------------------------

def pose(condition: Method | Coefficients, sizes: tuple[int, int, int] | None = None,
         data: dict | None = None, *, specs: Any = None, solver: Any = None,
         solver_options: Any = None, margin_tol: float, tol: float = 0.0,
         eps: float = 0.0, cache: bool = True) -> Outcome:
    """Pose a condition, solve it and certify the answer: every design's one path.

    Parameters
    ----------
    condition : Method or Coefficients
        A condition of the registry (:mod:`tsfuzzy.methods`, the book's or one
        registered), posed at ``sizes`` with ``data``; or a system of blocks given by
        its coefficients (:func:`tsfuzzy.certify_lmis`), solved with Clarabel in the
        bounded form on the direct path.
    sizes : (r, n, m), optional
        Rules, states and inputs (a method only).
    data : dict, optional
        The model data (:func:`tsfuzzy.methods.model_data`) and every entry of the
        method's ``inputs`` (a method only).
    specs : Specs, optional
        Design specifications (:func:`tsfuzzy.specs.parse`), added to the method's
        blocks and certified with them.
    solver, solver_options : optional
        As the designs take them (:meth:`SolveOptions.parse`), for the condition's form.
    margin_tol, tol : float
        The acceptance rule's margins (:func:`tsfuzzy._certify.accept`).
    eps : float, optional
        The margin of the strict families in the log det form.
    cache : bool, optional
        Keep the compiled problem for the next design of the same structure.

    Returns
    -------
    Outcome

    Raises
    ------
    ValueError
        If an input of the method is missing from ``data``, or the options do not fit
        the form.
    """
    if isinstance(condition, Coefficients):
        options = SolveOptions.parse(solver, solver_options)
        if options.path not in ("auto", "direct"):
            raise ValueError(f"solver_options 'path' must be 'auto' or 'direct' for "
                             f"certify_lmis (the blocks are assembled with numpy), got "
                             f"{options.path!r}")
        return certify_coefficients(condition, options, margin_tol=margin_tol, tol=tol)
    if sizes is None or data is None:
        raise ValueError("a method is posed at sizes (r, n, m) with its data")
    missing = [name for name in condition.inputs if data.get(name) is None]
    if missing:
        raise ValueError(f"the method {condition.name!r} needs {missing}")
    data = condition.derive(data)
    method = with_specs(condition, specs)
    if specs is not None:
        data = {**data, **specs.data()}
    options = SolveOptions.parse(solver, solver_options, objective=method.objective)
    structure = tuple(method.structure(data)) + (() if specs is None else specs.structure())
    r, n, m = sizes
    form = Formulation(method, r, n, m, data, method.parameters, structure,
                       objective=method.objective, eps=eps,
                       nonstrict_margin=(NONSTRICT_MARGIN if method.objective == "logdet"
                                         else 0.0),
                       svec=method.objective == "bounded" and options.solver == CLARABEL,
                       cache=cache, scale_corners=method.scale_corners,
                       pattern_only=method.pattern_only)
    return solve_and_certify(form, options, margin_tol=margin_tol, tol=tol)
