"""Certificates: everything that checks a design independently of the solver's status.

* :func:`evaluate_blocks` and :func:`evaluate_local_blocks` re-evaluate, with numpy, the
  very LMI blocks a design posed (chapter 4's eq-theo-suff and the baselines; Theorem 3's
  eq-theo-suff, eq-omega1, eq-qii / eq-qij, eq-xiuq and eq-lyapqf of chapter 5);
* :func:`check_answer` certifies another solver's answer to a global condition both
  ways, with the same two checks as a design (the blocks at its variables; the Farkas
  check of its multipliers), so that a verdict of YALMIP + SeDuMi, say, is a certified
  fact too;
* :func:`certify_lmis` certifies any system of LMIs written as cvxpy expressions (a
  user's own, or those added to a design of ours: an input bound, a decay rate) with
  the same bounded form, solve and two checks as the designs;
* :func:`gain_form_margins` evaluates Theorem 3's conditions written with ``K``, ``L``
  and ``P`` only, so that matrices printed in a paper can be checked as well;

The sampled checks of what a design promises along its closed loop (the decrease, the
audit of a local design) are :mod:`tsfuzzy.checks`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _certify, _coefficients, _solve, _validation, lmis
from . import methods as _methods
from ._solve.expressions import lmi_system
from .models import TSModel, check_model
from .polytope import derivative_vertices
from .results import (
    FEASIBLE,
    INFEASIBLE,
    MARGIN_TOL,
    NO_MARGIN,
    UNDECIDED,
    AnswerCheck,
    LMIVerdict,
)

__all__ = [
    "certify_lmis",
    "check_answer",
    "evaluate_blocks",
    "evaluate_local_blocks",
    "gain_form_margins",
]

#: The LMI families of Theorem 3, in the order the paper lists them.
FAMILIES = _methods.THEOREM3_FAMILIES


# -- the LMI blocks at numbers ----------------------------------------------------------

def evaluate_blocks(method: str, model: TSModel, variables: dict[str, np.ndarray],
                    alpha: float | None = None, vertices: np.ndarray | None = None,
                    phi: np.ndarray | None = None) -> list[tuple[str, np.ndarray]]:
    """Evaluate the LMI blocks of a condition with numpy.

    Parameters
    ----------
    method : {"quadratic", "nullsum", "global", "global-noL"}
    model : TSModel
    variables : dict
        Decision variables as in ``Design.variables`` (stacked arrays for families).
    alpha : float, optional
        Required for the fuzzy-Lyapunov methods.
    vertices : (p, r) ndarray, optional
        Required for ``"global"`` and ``"global-noL"``.
    phi : (r,) ndarray, optional
        Required for ``"nullsum"``.

    Returns
    -------
    list of (label, ndarray)
        Every block ``G`` of the condition (each must be ``< 0``).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> d = tsf.design_quadratic(model)
    >>> blocks = tsf.evaluate_blocks("quadratic", model, d.variables)
    >>> [label for label, _ in blocks]
    ['X>0', 'N[0,0]', 'N[0,1]+N[1,0]', 'N[1,1]']
    >>> worst = max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)
    >>> bool(np.isclose(worst, d.margin))
    True
    """
    spec = _methods.get(method, _methods.REGION_METHODS)
    model = check_model(model)
    data = _methods.model_data(model, alpha)
    data.update(vertices=vertices, phi=phi)
    blocks = _certify.evaluate(spec, variables, data, model.r, model.n, model.m)
    return blocks[method]


def _answer_variables(spec: _methods.Method, variables: Any, r: int, n: int,
                      m: int) -> dict[str, np.ndarray]:
    """``variables`` checked against the condition's decision variables (stacked)."""
    if not isinstance(variables, dict):
        raise TypeError(f"variables must be a dict of arrays, got "
                        f"{type(variables).__name__}")
    specs = spec.variables(r, n, m)
    shapes: dict[str, tuple] = {}
    for v in specs:
        shapes[v.name] = (v.shape if v.index is None
                          else (shapes.get(v.name, (0,))[0] + 1, *v.shape))
    missing = sorted(set(shapes) - set(variables))
    extra = sorted(set(variables) - set(shapes))
    if missing or extra:
        raise ValueError(f"variables of {spec.name!r} must have the keys "
                         f"{sorted(shapes)}; missing {missing}, unexpected {extra}")
    out = {}
    for name, shape in shapes.items():
        try:
            value = np.asarray(variables[name], dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"variables[{name!r}] must be a real array") from None
        if value.shape != shape:
            raise ValueError(f"variables[{name!r}] must have shape {shape}, got "
                             f"{value.shape}")
        out[name] = value
    return out


def check_answer(method: str, model: TSModel, variables: dict | None = None,
                 multipliers: Sequence[ArrayLike] | None = None, *,
                 alpha: float | None = None, vertices: ArrayLike | None = None,
                 phi: ArrayLike | None = None, inputs: dict | None = None,
                 margin_tol: float = MARGIN_TOL) -> AnswerCheck:
    """Certify another solver's answer to a global condition, both ways.

    The answer of any solver (YALMIP + SeDuMi on the Benchmarks page) is decided by the
    same numpy certificates as a design's: **feasible** when the blocks of
    :func:`evaluate_blocks`, re-evaluated at ``variables``, all have their largest
    eigenvalue ``< -margin_tol`` and the gains can be recovered (the slack ``R`` is
    invertible); **infeasible** when ``multipliers``, one per block, pass the exact
    Farkas check of ``tsfuzzy._certify`` (projected onto the certificate's equations and
    proven positive definite); **no_margin** when they pass the bounded one (no point
    has the margin *feasible* needs); **undecided** otherwise. The solver's status is not an input.

    The multipliers are those of the bounded form every design solves (minimise ``t``
    with every block ``G_k <= t I`` and every decision entry in ``[-1, 1]``): at
    ``t* = 0`` the dual values of the block constraints form a Farkas certificate.

    Parameters
    ----------
    method : str
        A condition of the bounded form: "quadratic", "nullsum", "global", "global-noL", or
        one added by :func:`tsfuzzy.methods.register`.
    model : TSModel
        ``r`` rules, ``n`` states, ``m`` inputs.
    variables : dict, optional
        The decision variables as in ``Design.variables``: stacked families (``"T"``
        (r, n, n), ``"S"`` (r, m, n), ``"U"`` (r, m, n), ``"M"`` (r, m, n)) and single
        matrices (``"R"`` (n, n), ``"Y"`` (n, n), ``"X"`` (n, n)), the keys of the
        method's variables exactly.
    multipliers : sequence of (s_k, s_k) array_like, optional
        The dual multiplier of every block, in the order of :func:`evaluate_blocks`.
    alpha : float, optional
        Required for the fuzzy-Lyapunov methods.
    vertices : (p, r) array_like, optional
        Required for ``"global"`` and ``"global-noL"``.
    phi : (r,) array_like, optional
        Required for ``"nullsum"``.
    inputs : dict, optional
        The other inputs of a registered method (``Method.inputs``), as its blocks read
        them.
    margin_tol : float, optional
        The acceptance margin (> 0), as in the designs.

    Returns
    -------
    AnswerCheck

    Raises
    ------
    TypeError
        If ``variables`` is not a dict of real arrays or ``multipliers`` not a sequence.
    ValueError
        If ``method`` is unknown, an input its method needs is missing, ``variables``
        has other keys or shapes than the method's, or ``multipliers`` has not one
        square block per block of the condition.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> d = tsf.design_global(model, alpha=0.04, phi=1.0)
    >>> c = tsf.certificates.check_answer("global", model, d.variables, alpha=0.04,
    ...                                   vertices=d.vertices)
    >>> c.verdict, bool(abs(c.margin - d.margin) < 1e-12)
    ('feasible', True)
    """
    spec = _methods.get(method)
    if spec.objective != "bounded":
        raise ValueError(f"check_answer certifies conditions of the bounded form; "
                         f"{spec.name!r} is solved in the {spec.objective} form")
    model = check_model(model)
    r, n, m = model.r, model.n, model.m
    margin_tol = _validation.positive_scalar("margin_tol", margin_tol)
    if inputs is not None and not isinstance(inputs, dict):
        raise TypeError(f"inputs must be a dict of the method's inputs, got "
                        f"{type(inputs).__name__}")
    given = {"alpha": alpha, "vertices": vertices, "phi": phi, **(inputs or {})}
    for name in spec.inputs:  # what the method's blocks read (Method.inputs)
        if given.get(name) is None:
            raise ValueError(f"{name} is required for {spec.name!r}")
    if spec.uses_alpha:
        alpha = _validation.positive_scalar("alpha", alpha)
    if vertices is not None:
        vertices = _validation.real_array("vertices", vertices, ndim=2)
        if vertices.shape[1] != r:
            raise ValueError(f"vertices must have shape (p, {r}), got {vertices.shape}")
    if phi is not None:
        phi = _validation.bound_vector("phi", phi, r, nonnegative=True)
    data = _methods.model_data(model, alpha if spec.uses_alpha else None)
    data.update({k: v for k, v in (("vertices", vertices), ("phi", phi)) if v is not None},
                **(inputs or {}))
    data = spec.derive(data)
    # the blocks normalised by powers of two, as a design checks them
    coef = _solve.normalised(_coefficients.Coefficients.of_method(spec, data, r, n, m))
    nb = len(coef.sizes)
    if multipliers is not None:
        if isinstance(multipliers, (str, bytes, dict)) or not hasattr(multipliers,
                                                                      "__len__"):
            raise TypeError(f"multipliers must be a sequence of {nb} square arrays, "
                            f"got {type(multipliers).__name__}")
        if len(multipliers) != nb:
            raise ValueError(f"multipliers must hold one matrix per block ({nb}), got "
                             f"{len(multipliers)}")
        multipliers = [_validation.real_array(f"multipliers[{k}]", Z, ndim=2)
                       for k, Z in enumerate(multipliers)]
        for k, (Z, s) in enumerate(zip(multipliers, coef.sizes, strict=True)):
            if Z.shape != (s, s):
                raise ValueError(f"multipliers[{k}] (block {coef.labels[k]}) must have "
                                 f"shape {(s, s)}, got {Z.shape}")
    margin, block_margins = float("nan"), {}
    message = "no variables were given"
    if variables is not None:
        values = _answer_variables(spec, variables, r, n, m)
        found = _certify.primal(spec, values, data, r, n, m, margin_tol=margin_tol,
                                tol=margin_tol, coefficients=coef, shifts=coef.shifts)
        margin, block_margins, message = found.margin, found.block_margins, found.message
        if found.feasible:
            return AnswerCheck(FEASIBLE, margin, block_margins, None, "", nb)
    if multipliers is None:
        return AnswerCheck(UNDECIDED, margin, block_margins, None,
                           f"undecided: {message}; no multipliers were given", nb)
    # a multiplier of the block as given, as the normalised block's (exact)
    multipliers = _solve.to_normalised(multipliers, coef.shifts, coef.sizes)
    cert = _certify.farkas(coef, multipliers, margin_tol=margin_tol,
                           redundant=_certify.exact_dependencies(spec, data, r, n, m))
    if cert.certified:
        return AnswerCheck(NO_MARGIN if cert.kind == "bounded" else INFEASIBLE, margin,
                           block_margins, cert,
                           _certify.infeasible_message(cert),
                           nb)
    return AnswerCheck(UNDECIDED, margin, block_margins, cert,
                       f"undecided: {message}; no Farkas certificate ({cert.message})", nb)


def certify_lmis(lmis: Sequence[Any], *, strict: bool | Sequence[bool] = True,
                 labels: Sequence[str] | None = None, margin_tol: float = MARGIN_TOL,
                 tol: float = 0.0, solver_options: dict | None = None) -> LMIVerdict:
    """Certify a system of LMIs given as cvxpy expressions: feasible, infeasible or undecided.

    Each ``F_k`` of ``lmis`` is an affine symmetric cvxpy expression in cvxpy Variables
    and means ``F_k(x) < 0`` (``strict``) or ``F_k(x) <= 0``. The system is decided as
    the designs of the package are, by the same code:

    1. every ``F_k`` is written ``F_k(x) = F_k0 + sum_j x_j F_kj`` over the scalar
       coordinates ``x`` of the variables (a symmetric ``n x n`` variable by its upper
       triangle, any other by its entries), from cvxpy's own linear map of the
       expression (its gradient) and its value at zero;
    2. the bounded form the designs solve is posed from these coefficients: minimise
       ``t`` with every ``F_k(x) <= t I`` and every coordinate ``|x_j| <= 1``, and solved
       with Clarabel (the designs' direct assembly and settings, including the early
       stop once ``t < 0`` is won; a stopped point that fails the check is solved again
       to Clarabel's tolerances);
    3. **feasible** when the blocks re-evaluated with numpy at the returned numbers pass
       the designs' acceptance rule (every strict block's largest eigenvalue
       ``< -margin_tol``, scaled by ``max(1, ||x||_inf)`` for a homogeneous system as
       for the designs; every other ``<= tol``): the returned values are a solution;
       **infeasible** when the solver's dual multipliers pass the exact Farkas check of
       ``tsfuzzy._certify`` (:func:`tsfuzzy._certify.farkas`), **no_margin** when they
       pass the bounded one; **undecided** otherwise, including a solver failure (never
       an exception).

    The box matters only for systems with constant terms: a homogeneous system
    (``F_k0 = 0`` for every ``k``, as the designs' conditions) is feasible iff it is
    feasible in the box (scale a solution down), while a solution of a system with
    constants may need coordinates larger than 1 in magnitude: scale the variables so
    that the solutions you look for lie in the box. A feasible verdict is a proof
    either way; what a verdict that rules the system out covers is stated by its
    certificate (:class:`tsfuzzy.results.FarkasCertificate`, its ``kind``): an exact
    certificate (*infeasible*) covers every value of the variables, a bounded one
    (*no_margin*, homogeneous systems only) that no point makes the strict blocks as
    negative as the acceptance margin asks, the exact complement of *feasible*. The
    certificate's ``proof`` says what it rests on: ``"rounding bounds"`` (IEEE double
    arithmetic with proven bounds of every rounding) or ``"exact rationals"`` (FLINT's
    exact arithmetic on the coefficients, tried where the float certificate fails, as
    with more decision coordinates than multiplier entries or a near-dependency, and
    only when the coefficients' symmetric part needs no rounding). What is assumed: the
    coefficients ``F_kj`` are cvxpy's floating-point evaluation of the expressions, and a
    certificate is a proof for the system with exactly those coefficients. Where a
    coefficient is a sum of products of your constants (``A' P + P A``), it may differ
    from the exact one by a few units in its last place, which is not bounded here (the
    designs' own coefficients carry a proven bound, ``tsfuzzy._coefficients``); that
    rounding can decide a verdict: chapter 1's ``A X + X A' < 0, X > 0`` is feasible
    with cvxpy's coefficient, the float sum of 0.3 and -2 (a solution checked there in
    exact rationals), and infeasible with the exact sum (``A`` is unstable).

    Parameters
    ----------
    lmis : list of cvxpy.Expression
        The matrices ``F_k``, square and symmetric (a scalar counts as ``1 x 1``). Give
        ``F``, not the constraint ``F << 0``. Their variables must be plain
        ``cvxpy.Variable`` objects (``symmetric=True`` allowed; attributes that
        constrain, such as ``nonneg`` or ``PSD``, are refused: state them as LMIs) with
        distinct names; parameters need values.
    strict : bool or list of bool, optional
        Whether every LMI (or each one) is strict, ``F_k < 0``, or not, ``F_k <= 0``.
        At least one strict LMI is needed for an infeasible verdict.
    labels : list of str, optional
        A distinct name per LMI, for ``block_margins`` and the messages (default
        ``"lmis[k]"``).
    margin_tol : float, optional
        A strict LMI holds at the returned numbers if its largest eigenvalue is
        ``< -margin_tol`` (the designs' rule; > 0), times ``max(1, ||x||_inf)`` when
        every ``F_k0`` is zero (a homogeneous system: its blocks scale with ``x``).
    tol : float, optional
        A non-strict LMI holds if its largest eigenvalue is ``<= tol`` (>= 0; the
        default 0 makes a feasible verdict a proof of ``F_k <= 0``).
    solver_options : dict, optional
        Clarabel's settings (checked before the solve, as for the designs) and
        tsfuzzy's ``"early_stop"`` (``None`` or a number in (0, 1]); ``"path"`` may only
        be ``"auto"`` or ``"direct"`` (the blocks are assembled with numpy).

    Returns
    -------
    LMIVerdict
        The verdict, the margins, the variables' values by name (the cvxpy Variables
        themselves are left as they were), the Farkas certificate, the solver's status
        (quoted only) and the timings.

    Raises
    ------
    TypeError
        If ``lmis`` is not a list of cvxpy expressions (a constraint is refused), or
        ``strict``, ``labels``, ``solver_options`` have the wrong type.
    ValueError
        If ``lmis`` is empty, an expression is not affine, not square, not symmetric,
        complex or has a parameter without a value, the system has no variable, a
        variable carries a constraining attribute or shares its name, ``strict`` or
        ``labels`` have the wrong length, ``margin_tol <= 0``, ``tol < 0``, or a
        solver option is unknown or refused.

    Examples
    --------
    A Lyapunov inequality of your own, ``A'P + PA < 0`` and ``P > 0``: feasible for a
    stable ``A``, with the solution ``P``, and ruled out for an unstable one: every
    multiplier is rank one along an irrational eigenvector, so no exact certificate
    exists in floats, and the bounded one proves that no point has the margin
    (*no_margin*).

    >>> import cvxpy as cp
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> P = cp.Variable((2, 2), symmetric=True, name="P")
    >>> stable = np.array([[0.0, 1.0], [-2.0, -3.0]])
    >>> v = tsf.certify_lmis([stable.T @ P + P @ stable, -P], labels=["decrease", "P>0"])
    >>> v.verdict, sorted(v.block_margins)
    ('feasible', ['P>0', 'decrease'])
    >>> Pv = v.values["P"]
    >>> bool(np.linalg.eigvalsh(stable.T @ Pv + Pv @ stable).max() < 0 < np.linalg.eigvalsh(Pv).min())
    True
    >>> unstable = np.array([[1.0, 1.0], [0.0, -1.0]])
    >>> w = tsf.certify_lmis([unstable.T @ P + P @ unstable, -P])
    >>> w.verdict, w.infeasibility.certified, w.infeasibility.kind
    ('no_margin', True, 'bounded')

    A decay rate ``A'P + PA + 2 lam P < 0``: the stable ``A`` (eigenvalues -1 and -2)
    has rate 0.5 and not rate 1.5.

    >>> decay = lambda lam: [stable.T @ P + P @ stable + 2 * lam * P, -P]
    >>> tsf.certify_lmis(decay(0.5)).verdict, tsf.certify_lmis(decay(1.5)).verdict
    ('feasible', 'no_margin')

    Constant terms: ``I < P < 0.9 I`` has no solution; with ``2 I`` for ``0.9 I`` the
    solutions (``P = 1.5 I``, ...) lie outside the box ``|P_ij| <= 1``, so write
    ``P = 2 Q`` and certify ``Q``.

    >>> I = np.eye(2)
    >>> tsf.certify_lmis([I - P, P - 0.9 * I]).verdict
    'infeasible'
    >>> Q = cp.Variable((2, 2), symmetric=True, name="Q")
    >>> v = tsf.certify_lmis([I - 2 * Q, 2 * Q - 2 * I])
    >>> v.verdict, bool(np.all(np.linalg.eigvalsh(2 * v.values["Q"]) > 1))
    ('feasible', True)
    """
    start = time.perf_counter()
    margin_tol = _validation.positive_scalar("margin_tol", margin_tol)
    tol = _validation.real_array("tol", tol, ndim=0)
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be a finite number >= 0, got {float(tol)!r}")
    tol = float(tol)
    system = lmi_system(lmis, strict, labels)
    out = _solve.pose(system.coefficients, solver_options=solver_options,
                      margin_tol=margin_tol, tol=tol)
    x = out.values.get("x")
    return LMIVerdict(
        verdict=out.verdict, margin=out.margin,
        values=system.values(x) if x is not None else {},
        block_margins=out.block_margins, infeasibility=out.infeasibility,
        status=out.status, solve_time=out.solve_time,
        wall_time=time.perf_counter() - start, objective=out.objective,
        message=out.message, strict=tuple(bool(s) for s in system.coefficients.strict),
        n_coordinates=system.nx, relative_margin=out.relative_margin)


def evaluate_local_blocks(model: TSModel, variables: dict[str, np.ndarray], alpha: float,
                          phi: ArrayLike, mu: ArrayLike | None, xbar: ArrayLike,
                          zeta: Sequence[ArrayLike], *, q_form: str = "statement",
                          x_corner: str = "(1-mu)^2"
                          ) -> dict[str, list[tuple[str, np.ndarray]]]:
    """Every LMI block of Theorem 3 evaluated with numpy, by family.

    Parameters
    ----------
    model : TSModel
    variables : dict
        ``"T"`` (r, n, n), ``"R"`` (n, n), ``"S"`` (r, m, n), ``"H"`` (n, n) and, with the
        derivative gain, ``"U"`` (r, m, n), as in ``LocalDesign.variables``.
    alpha : float
    phi : float or (r,) array_like
    mu : float or (r,) array_like or None
    xbar : (n,) array_like
    zeta : list of r (s_v, n) array_like
    q_form : {"statement", "no-mu", "pdc"}, optional
        As in :func:`tsfuzzy.lmis.local_blocks` (a reading of the paper, not Theorem 3,
        unless it is the default).
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        As in :func:`tsfuzzy.lmis.local_blocks`.

    Returns
    -------
    dict of str to list of (label, ndarray)
        Keys :data:`tsfuzzy.local.FAMILIES`. ``theo_suff`` blocks must be ``< 0``, the others ``<= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> V = {"T": np.stack([np.eye(2)] * 2), "R": np.eye(2), "S": np.zeros((2, 1, 2)),
    ...      "U": np.zeros((2, 1, 2)), "H": np.eye(2)}
    >>> fam = tsf.certificates.evaluate_local_blocks(ex.model, V, 0.006, 28.5, 0.83, ex.xbar,
    ...                                       ex.zeta)
    >>> {family: len(blocks) for family, blocks in fam.items()}
    {'theo_suff': 8, 'omega1': 4, 'Q': 24, 'X': 8, 'lyapQF': 2}
    """
    has_u = "U" in variables
    model, phi, mu, xbar, zeta = _validation.local_inputs(check_model(model), phi, mu, xbar,
                                                          zeta, has_u)
    alpha = _validation.positive_scalar("alpha", alpha)
    spec = _methods.get("local" if has_u else "local-noL")
    q_form, x_corner = lmis.check_reading(q_form, x_corner)
    data = dict(_methods.model_data(model, alpha), phi=phi, mu=mu, xbar=xbar, zeta=zeta,
                vertices=derivative_vertices(-phi, phi), q_form=q_form, x_corner=x_corner)
    out = _certify.evaluate(spec, variables, data, model.r, model.n, model.m)
    return {f: out[f] for f in FAMILIES}


def gain_form_margins(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike,
                      phi: ArrayLike, mu: ArrayLike | None, xbar: ArrayLike,
                      zeta: Sequence[ArrayLike], by_block: bool = False, *,
                      q_form: str = "statement", x_corner: str = "(1-mu)^2") -> dict:
    """Largest eigenvalue of the ``R``-free form of each local family.

    The congruence ``diag(R', 1)`` maps the blocks written with ``P_i``, ``K_j``, ``L_k``
    onto those of eq-omega1, eq-qii / eq-qij and eq-xiuq, so these conditions can be checked on
    gains printed without their slack matrix ``R``:

    * ``omega1``: ``[[-P_i, e_k], [e_k', -xbar_k^2]] <= 0`` (i.e. ``P_i >= e_k e_k'/xbar_k^2``);
    * ``Q``: the blocks of eq-qii / eq-qij with ``-P_i`` and ``zeta^v_q (A_i + B_i K_j +
      B_i sum_{w != v} v^l_w L_w)``;
    * ``X``: ``[[-P_i, .], [zeta^v_q B_i L_v, -(1 - mu_v)^2]] <= 0`` (only if ``L != 0``).

    ``theo_suff`` and ``lyapQF`` need ``R`` and ``H`` and are not included (use
    :func:`tsfuzzy.checks.check_decrease` or :func:`tsfuzzy.checks.audit` for the decrease).

    Parameters
    ----------
    model : TSModel
    K, L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric.
    phi : float or (r,) array_like
        As in :func:`tsfuzzy.design_local`.
    mu : float or (r,) array_like or None
        As in :func:`tsfuzzy.design_local`; may be None when ``L = 0``.
    xbar : (n,) array_like
        The state box.
    zeta : list of r (s_v, n) array_like
        The gradient vertices.
    by_block : bool, optional
        Return the largest eigenvalue of every block instead of every family.
    q_form : {"statement", "no-mu", "pdc"}, optional
        As in :func:`tsfuzzy.lmis.local_blocks` (a reading of the paper, not Theorem 3,
        unless it is the default).
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        As in :func:`tsfuzzy.lmis.local_blocks`.

    Returns
    -------
    dict of str to float
        Keys ``"omega1"``, ``"Q"`` and, when ``L != 0``, ``"X"``; with ``by_block``, a
        dict of family to a dict of block label to largest eigenvalue.

    Examples
    --------
    Gains that design_local finds for the paper's example with the paper's parameters
    (rounded to three decimals; not the matrices printed in the paper):

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> K = np.array([[[11.003, -8.742]], [[12.179, -12.03]]])
    >>> L = np.array([[[-0.13, 0.134]], [[0.13, -0.134]]])
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> margins = tsf.certificates.gain_form_margins(ex.model, K, L, P, 28.5, 0.83, ex.xbar, ex.zeta)
    >>> sorted(margins), bool(margins["omega1"] < 0)
    (['Q', 'X', 'omega1'], True)
    >>> by_block = tsf.certificates.gain_form_margins(ex.model, K, L, P, 28.5, 0.83, ex.xbar,
    ...                                        ex.zeta, by_block=True)
    >>> len(by_block["omega1"])
    4
    """
    model = check_model(model)
    r, n, m = model.r, model.n, model.m
    K = _validation.real_array("K", K)
    L = _validation.real_array("L", L)
    P = _validation.real_array("P", P)
    for name, arr, shape in (("K", K, (r, m, n)), ("L", L, (r, m, n)), ("P", P, (r, n, n))):
        if arr.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    has_l = bool(np.any(L != 0))
    model, phi, mu, xbar, zeta = _validation.local_inputs(check_model(model), phi, mu, xbar,
                                                          zeta, has_l)
    V = {"T": list(P), "R": np.eye(n), "S": list(K), "H": np.zeros((n, n))}
    if has_l:
        V["U"] = list(L)
    vertices = derivative_vertices(-phi, phi)
    fams = lmis.local_blocks(V, list(model.A), list(model.B), 1.0, phi, mu, xbar, zeta,
                             vertices, np.block, q_form=q_form, x_corner=x_corner)
    keys = ["omega1", "Q"] + (["X"] if has_l else [])
    if by_block:
        return {f: _certify.margins(fams[f]) for f in keys}
    return {f: max(_certify.margins(fams[f]).values()) for f in keys}
