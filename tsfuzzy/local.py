"""Local stabilization: the paper's Theorem 3 (section 3.2, "Local Conditions").

The state is confined to the box ``Upsilon = {|x_k| <= xbar_k}`` (eq-hyper-rect); inside
the 1-sublevel set ``Omega*(1) = {x : x'P(h(x))x <= 1}`` of the fuzzy Lyapunov function the
membership derivatives obey ``|hdot_v| <= phi_v``, so that Theorem 2's conditions
(eq-theo-suff, posed on the vertices of ``D_p = {|v| <= phi, sum v = 0}``) certify the
decrease of ``V`` there. Theorem 3 adds, in the variables ``T_i = R'P_iR``, ``S_j = K_jR``,
``U_k = L_kR``:

* ``omega1`` (eq-omega1): ``[[-T_i, R'e_k], [e_k'R, -xbar_k^2]] <= 0`` for every rule
  ``i`` and state ``k``, which puts ``Omega*(1)`` inside the box;
* ``Q`` (eq-qii and eq-qij): ``Q_{ii v q l} <= 0`` and ``Q_{ij v q l} + Q_{ji v q l} <= 0``
  (``i < j``) with ``Q_{ij v q l} = [[-T_i, .], [zeta^v_q (A_i R + B_i S_j +
  B_i sum_{w != v} v^l_w U_w), -mu_v^2 phi_v^2]]``, which bound ``|hdot_v|`` by ``phi_v``
  on ``Omega*(1)``;
* ``X`` (eq-xiuq): ``[[-T_i, .], [zeta^v_q B_i U_v, -(1 - mu_v)^2]] <= 0``, which keeps
  ``|1 - grad h_v B(h) L_v x| >= mu_v``: the diagonal entries of the loop matrix
  ``I_r - grad h B(h) [L_1 x, ..., L_r x]`` stay away from zero. That makes the whole
  matrix invertible (the law well posed) for two rules or one input when
  ``sum_v mu_v > r - 1``, not in general: ``LocalDesign.well_posed`` says which;
* ``lyapQF`` (eq-lyapqf): ``-R - R' + T_i + H <= 0``, so that the ellipse
  ``{x'H^{-1}x <= 1}`` lies inside ``Omega*(1)``; ``log det H`` is maximised.

Without the derivative gain, ``U = 0``: the ``X`` conditions vanish and ``mu`` drops out
of ``Q`` (whose corner becomes ``-phi_v^2``).
:func:`tsfuzzy.certificates.evaluate_local_blocks` evaluates
every family with numpy from the decision variables;
:func:`tsfuzzy.certificates.gain_form_margins` evaluates the equivalent conditions written
with ``K``, ``L`` and ``P`` only, so that matrices printed in a paper (without their slack
``R``) can be checked as well.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _solve, _validation
from . import methods as _methods
from . import specs as _specs
from .gradients import check_gradient, check_zeta
from .lmis import Q_FORMS, X_CORNERS, check_reading
from .models import TSModel, check_model
from .polytope import derivative_vertices
from .results import EPS, FAMILY_TOL, FEASIBLE, UNDECIDED, LocalDesign, warn_if_extreme_gains

#: The LMI families of Theorem 3, in the order the paper lists them.
FAMILIES = _methods.THEOREM3_FAMILIES

#: The families posed with their corner scaled to -1 (:data:`tsfuzzy.methods.SCALED_FAMILIES`).
SCALED_FAMILIES = _methods.SCALED_FAMILIES

__all__ = [
    "FAMILIES",
    "check_local_inputs",
    "design_local",
]



# -- validation -------------------------------------------------------------------------

def check_local_inputs(model: Any, phi: Any, mu: Any, xbar: Any, zeta: Any,
                       derivative_gain: bool = True) -> tuple:
    """Validate the data of Theorem 3 and broadcast it.

    Parameters
    ----------
    model : TSModel
    phi : float or (r,) array_like
        Bounds ``|hdot_v| <= phi_v``, > 0.
    mu : float or (r,) array_like or None
        Lower bounds ``mu_v`` in the open interval (0, 1); ignored (may be None) when
        ``derivative_gain`` is False.
    xbar : (n,) array_like
        Half-widths of the state box, > 0; inside the model's ``region`` when it has one
        (``-xbar_k >= region[0, k]`` and ``xbar_k <= region[1, k]``).
    zeta : list of r (s_v, n) array_like
        Rows whose convex hull holds ``grad h_v`` on the box.
    derivative_gain : bool

    Returns
    -------
    tuple
        ``(model, phi (r,), mu (r,) or None, xbar (n,), zeta list)``.

    Raises
    ------
    ValueError, TypeError
        With the name of the offending argument; for an ``xbar`` that leaves the model's
        region, a ``ValueError`` naming the coordinate and the region's bound.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> model, phi, mu, xbar, zeta = tsf.local.check_local_inputs(ex.model, 28.5, 0.83,
    ...                                                           ex.xbar, ex.zeta)
    >>> phi, mu, len(zeta)
    (array([28.5, 28.5]), array([0.83, 0.83]), 2)
    >>> tsf.local.check_local_inputs(ex.model, 28.5, None, ex.xbar, ex.zeta,
    ...                              derivative_gain=False)[2] is None
    True

    A box larger than the region of a model (here a sector model on ``|x| <= 1.5``):

    >>> well = examples.double_well().sector
    >>> tsf.local.check_local_inputs(well.model, 1.0, 0.8, [1.5, 2.0],
    ...                              well.zeta)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    ValueError: xbar[1] = 2 exceeds the model's region in coordinate 1: ... take xbar[1] <= 1.5
    """
    model, phi, mu, xbar, zeta = _validation.local_inputs(check_model(model), phi, mu,
                                                          xbar, zeta, derivative_gain)
    if not (model.has_membership and model.has_gradient):
        missing = " and ".join(w for w, has in (("membership functions (membership=)",
                                                  model.has_membership),
                                                 ("gradients (gradient=)", model.has_gradient))
                               if not has)
        raise ValueError(f"model: Theorem 3 needs the memberships and their gradients "
                         f"(hdot = grad h(x) xdot relates the bound phi to the state); this "
                         f"TSModel has no {missing}: pass them to TSModel, or build the "
                         f"model with tsfuzzy.sector.sector_model")
    key = (xbar.tobytes(), tuple(z.tobytes() for z in zeta))
    checked = _CHECKED.setdefault(id(model), (model, set()))[1]
    if key not in checked:
        check_gradient(model, xbar)
        check_zeta(model, zeta, xbar)
        checked.add(key)
    return model, phi, mu, xbar, zeta


#: The (xbar, zeta) already checked per model (by id, with the model kept alive).
_CHECKED: dict[int, tuple[TSModel, set]] = {}


# -- the design -------------------------------------------------------------------------

@_specs.spec_keywords
def design_local(model: TSModel, *, alpha: float, phi: ArrayLike,
                 mu: ArrayLike | None = None, xbar: ArrayLike, zeta: Sequence[ArrayLike],
                 derivative_gain: bool = True, solver_options: dict | None = None, solver: str | None = None,
                 eps: float = EPS, tol: float = FAMILY_TOL, q_form: str = "statement",
                 x_corner: str = "(1-mu)^2", **specifications: Any) -> LocalDesign:
    """The paper's Theorem 3: a local design with the largest ellipse ``x'H^{-1}x <= 1``.

    Poses eq-theo-suff on the vertices of ``D_p = {|v| <= phi, sum v = 0}`` with margin
    ``eps`` (``M <= -eps I``, ``T_i >= eps I``), eq-omega1, eq-qii, eq-qij, eq-xiuq and
    eq-lyapqf, which the theorem states as ``<= 0``, with the margin
    ``NONSTRICT_MARGIN = 1e-7`` on their diagonals (so that the solver's point, which misses
    a constraint by its tolerance, still satisfies them as stated), ``H`` symmetric, and
    maximises ``log det H`` (Clarabel by default), through the package's one
    solve-and-certify path. Every solver exception is caught. The numbers returned are
    certified with numpy: every block of every family is re-evaluated as the theorem
    states it (:func:`tsfuzzy.certificates.evaluate_local_blocks`), and the design is
    ``feasible`` only if the largest eigenvalue over eq-theo-suff is ``< 0``, that over
    every other family is ``<= tol``, ``H > 0`` and ``R`` is invertible; a family whose
    largest eigenvalue is ``<= 0`` holds as stated (``family_margins``), one in
    ``(0, tol]`` only within the tolerance, which
    :func:`tsfuzzy.attraction.region_of_attraction` says.

    Parameters
    ----------
    model : TSModel
        With ``r`` rules, ``n`` states and ``m`` inputs.
    alpha : float
        The scalar ``alpha > 0`` of Theorems 1-3.
    phi : float or (r,) array_like
        Bounds ``|hdot_v| <= phi_v`` (> 0), used symmetrically.
    mu : float or (r,) array_like or None
        Bounds ``|1 - grad h_v B(h) L_v x| >= mu_v``, in the open interval (0, 1).
        Required with ``derivative_gain``; ignored (may be None) without it. With two
        rules, ``mu_1 + mu_2 > 1`` (e.g. ``mu_v > 1/2``) also makes the law well posed
        (see ``well_posed`` in Returns).
    xbar : (n,) array_like
        The box ``|x_k| <= xbar_k`` (eq-hyper-rect), every entry > 0.
    zeta : list of r (s_v, n) array_like
        ``zeta[v]`` holds the rows ``zeta^v_q`` whose convex hull contains
        ``grad h_v(x)`` for every ``x`` in the box; ``s_v >= 1``.
    derivative_gain : bool, optional
        ``False`` fixes ``U = 0`` (the traditional PDC with a fuzzy Lyapunov function):
        the X conditions vanish and the corner of Q is ``-phi_v^2``.
    solver_options : dict or SolveOptions, optional
        The solver's own settings, checked against the solver before the solve (an
        unknown or refused one raises ``ValueError``); with Clarabel they update the
        default ``max_step_fraction = 0.95`` (``tsfuzzy._solve.options.DEFAULTS``).
        With Clarabel the problem is assembled directly (path ``"direct"``, the default:
        :mod:`tsfuzzy._solve.logdet`); ``{"path": "cvxpy"}`` has cvxpy compile it, as
        any other solver does.
    solver : str, optional
        A cvxpy solver name that handles PSD and exponential cones; Clarabel by default.
    eps : float, optional
        Margin of the strict inequalities.
    tol : float, optional
        Certificate tolerance on the non-strict families.
    q_form : {"statement", "no-mu", "pdc"}, optional
        The form of the Q blocks (see :func:`tsfuzzy.lmis.local_blocks`); the variants are
        readings used to diagnose the paper's printed matrices, not Theorem 3, and the
        certificate then checks the variant. Default: the statement.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        The corner of the X blocks (see :func:`tsfuzzy.lmis.local_blocks`); ``"1-mu^2"``
        is the proof's scalar step, a variant for the same purpose.
    specification keywords

    Returns
    -------
    LocalDesign
        ``method`` is ``"local"`` or ``"local-noL"`` (followed by the variant in brackets
        when ``q_form`` or ``x_corner`` is not the default); ``K_j = S_j R^{-1}``,
        ``L_k = U_k R^{-1}``, ``P_k = R^{-T} T_k R^{-1}``. ``well_posed`` is True when
        the certified numbers also prove the loop matrix
        ``I_r - grad h B(h) [L_1 x, ..., L_r x]`` invertible on the estimate (no
        derivative gain; or two rules or one input with ``sum_v mu_v > r - 1``), and
        None when they do not (the law may then be ill-posed somewhere on the estimate;
        ``verdict`` and ``feasible`` do not depend on it).

    Raises
    ------
    ValueError
        If ``alpha``, ``phi`` or ``xbar`` are not > 0, ``mu`` is outside (0, 1),
        ``zeta`` does not hold ``r`` arrays of rows of length ``n``, or a specification
        is malformed (naming it: :func:`tsfuzzy.specs.parse`).
    TypeError
        If ``model`` is not a :class:`TSModel` or ``derivative_gain`` is not a bool.

    Notes
    -----
    The specifications hold on the estimate ``Omega*(1)``, where the design proves
    ``|hdot_v| <= phi_v``: the decay rate adds ``2 beta T_i`` to eq-theo-suff (chapter
    11), so that from any state of ``Omega*(1)`` the TS closed loop stays there with
    ``V(x(t)) <= exp(-2 beta t) V(x(0))``; an input or output bound adds the block
    ``s >= 1``, so that its level set ``{V <= 1/s}`` lies inside ``Omega*(1)`` and the
    box (:mod:`tsfuzzy.specs`), and is proved from ``X0``, not from the whole ellipse
    ``x' H^{-1} x <= 1``. Every specification joins eq-theo-suff (posed ``<= -eps I``,
    certified ``< 0``); one the design cannot meet gives an ``"undecided"`` verdict (the
    log det form has no Farkas check), never an exception.

    One compiled problem serves every design of the same structure (``r``, ``n``, ``m``,
    the number of rows of each ``zeta[v]``, ``derivative_gain``, ``q_form``,
    ``x_corner``, ``eps``): with Clarabel the blocks' coefficients are assembled from the
    data (``alpha``, ``phi``, ``mu``, ``xbar``, ``zeta``, ``A``, ``B``) with numpy at each
    solve and ``log det H`` is posed with Clarabel's exponential cones, without cvxpy
    (whose compilation took 47-88 s against 1-3 s of Clarabel at four rules,
    ``benchmarks/local_scaling.py``); the cache of compiled problems
    (:func:`tsfuzzy.problem_cache_info`) counts a design of a known structure as a hit. Through
    cvxpy (``{"path": "cvxpy"}``, or another solver) the data are constants and the
    problem is compiled at every call. The numbers of blocks are ``r + p r (r + 1) / 2``
    (theo_suff), ``r n`` (omega1), ``p r (r + 1) / 2 sum_v s_v`` (Q), ``r sum_v s_v`` (X,
    only with the derivative gain) and ``r`` (lyapQF), for ``p`` derivative vertices.
    The proof's scalar step prints ``1 - mu^2`` where the LMI eq-xiuq and the logic need
    ``(1 - mu)^2``; the latter is implemented (see chapter 5 of the book).

    *Clarabel's InsufficientProgress* (``status="solver_error"``) ends the designs of the
    inverted pendulum's sector model (``tsfuzzy.paper.examples.inverted_pendulum``, on
    ``|x1| <= 88`` degrees, xbar and zeta from the model) at ``alpha >= 0.1``: those
    problems are infeasible, and Clarabel does not detect it. Evidence
    (``tests/test_local_direct.py``): at ``alpha = 0.1``, ``phi = 0.5``, Theorem 2 at the
    same ``alpha`` and ``phi`` (whose blocks are Theorem 3's eq-theo-suff) is certified
    infeasible by an exact Farkas certificate, as at every ``alpha >= 0.1``,
    ``phi >= 0.5`` tried. The strict blocks are homogeneous and posed ``<= -eps I``; at
    ``eps = 0`` the zero point satisfies every block (``log det H`` unbounded below), so
    such a problem is infeasible only by the margin ``eps = 1e-6``, too thin for
    Clarabel's infeasibility tolerances (1e-8): with ``eps = 1e-4`` the same problem ends
    ``PrimalInfeasible`` (at ``alpha = 0.5``, ``phi = 2`` Clarabel stalls even at
    ``eps = 1e-2``). The log det form's scaling is not the cause, nor does the margin
    hide a solution: the rules at 88 degrees have ``B`` down to ``-0.0035`` (``cos x1 =
    0.035``: the input barely acts), and on the sector model of ``|x1| <= 60`` degrees
    (``B`` down to ``-0.077``) the same designs at ``alpha = 0.1`` and ``0.5`` are
    certified feasible. The verdict of an infeasible problem stays ``undecided`` (Theorem
    3's log det problem has no Farkas certificate), whatever Clarabel's status.

    References
    ----------
    The paper's Theorem 3 (chapter 5) and eq-theo-suff, eq-omega1, eq-qii, eq-qij, eq-xiuq
    and eq-lyapqf.

    Examples
    --------
    The paper's example (section 3.2.1) with its parameters:

    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> d = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar,
    ...                      zeta=ex.zeta)
    >>> d.feasible, d.K.shape, d.L.shape, d.H.shape
    (True, (2, 1, 2), (2, 1, 2), (2, 2))
    >>> bool(max(d.family_margins.values()) <= d.tol)
    True

    With ``mu = 0.3`` the two-rule design is still feasible, but ``mu_1 + mu_2 <= 1``
    no longer proves the law well posed:

    >>> low = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.3, xbar=ex.xbar,
    ...                        zeta=ex.zeta)
    >>> low.feasible, low.well_posed, d.well_posed
    (True, None, True)

    With a decay rate (the largest certified one is about 0.2 here), paid for with a
    smaller estimate:

    >>> fast = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar,
    ...                         zeta=ex.zeta, decay_rate=0.1)
    >>> fast.feasible, fast.specs.decay_rate, bool(fast.log_det_H < d.log_det_H)
    (True, 0.1, True)
    """
    start = time.perf_counter()
    derivative_gain = _validation.boolean("derivative_gain", derivative_gain)
    model, phi, mu, xbar, zeta = check_local_inputs(model, phi, mu, xbar, zeta,
                                                    derivative_gain)
    alpha = _validation.positive_scalar("alpha", alpha)
    eps = _validation.positive_scalar("eps", eps)
    tol = _validation.positive_scalar("tol", tol)
    q_form, x_corner = check_reading(q_form, x_corner)
    specs = _specs.parse(model, derivative_gain=derivative_gain, **specifications)
    if not derivative_gain:
        mu = None
    method = "local" if derivative_gain else "local-noL"
    vertices = derivative_vertices(-phi, phi)
    data = dict(_methods.model_data(model, alpha), phi=phi, mu=mu, xbar=xbar, zeta=zeta,
                vertices=vertices, q_form=q_form, x_corner=x_corner)
    # one compiled problem per structure (the method's: the gradient rows' counts and
    # the reading); the data enter at each solve; eq-theo-suff is posed with margin eps,
    # so it is certified strictly (< 0)
    out = _solve.pose(_methods.get(method), (model.r, model.n, model.m), data, specs=specs,
                      solver=solver, solver_options=solver_options, margin_tol=0.0,
                      tol=tol, eps=eps)
    H = out.values.get("H", np.full((model.n, model.n), np.nan))
    log_det_H, feasible, message = float("nan"), out.feasible, out.message
    if out.values:
        h_eigs = np.linalg.eigvalsh(H)
        if h_eigs.min() > 0:
            log_det_H = float(np.sum(np.log(h_eigs)))
        elif feasible:
            feasible = False
            message = f"H is not positive definite (smallest eigenvalue {h_eigs.min():.3g})"
    family_margins = {f: out.family_margins.get(f, float("nan")) for f in FAMILIES}
    well_posed = _loop_well_posed(model, mu, x_corner, out.values, family_margins["X"],
                                  feasible)
    if (q_form, x_corner) != (Q_FORMS[0], X_CORNERS[0]):  # a variant, not Theorem 3
        method += f" [q_form={q_form}, x_corner={x_corner}]"
    design = LocalDesign(method=method, feasible=feasible, K=out.K, L=out.L, P=out.P,
                       margin=family_margins["theo_suff"], status=out.status,
                       solve_time=out.solve_time, wall_time=time.perf_counter() - start,
                       objective=log_det_H, variables=out.values,
                       block_margins=out.block_margins, message=message, alpha=alpha,
                       vertices=vertices, model=model, H=H, log_det_H=log_det_H,
                       family_margins=family_margins, phi=phi, mu=mu, xbar=xbar, zeta=zeta,
                       eps=eps, tol=tol, verdict=FEASIBLE if feasible else UNDECIDED,
                       options=out.options, path=out.path, fallback=out.fallback,
                       well_posed=well_posed, specs=specs)
    warn_if_extreme_gains(design)
    return design


def _loop_well_posed(model: TSModel, mu: np.ndarray | None, x_corner: str,
                     values: dict, x_margin: float, feasible: bool) -> bool | None:
    """True if the certified numbers prove the loop matrix invertible on the estimate.

    The loop matrix is ``M(x) = I_r - G C`` with ``G = grad h(x)`` (r, n) and
    ``C = B(h) [L_1 x, ..., L_r x]`` (n, r); its diagonal holds ``1 - z_v``,
    ``z_v = grad h_v B(h) L_v x``. Without the derivative gain ``M = I_r``. With two
    rules (``grad h_2 = -grad h_1``, since the grades add up to one) or one input
    (``C`` is a column times a row), ``G C`` has rank at most one, so
    ``det M = 1 - trace(G C) = 1 - sum_v z_v``. The X blocks, certified with largest
    eigenvalue ``delta = max(x_margin, 0)``, give on ``{V <= 1}``
    ``z_v^2 <= (c_v + delta) (1 + delta / tau)``, with ``c_v`` the X corner
    (``(1 - mu_v)^2``) and ``tau`` the smallest eigenvalue of the ``T_i`` (by
    Cauchy-Schwarz with ``y = R^{-1} x``, ``y'T(h)y = V`` and ``|y|^2 <= V / tau``).
    So ``det M >= 1 - sum_v sqrt((c_v + delta) (1 + delta / tau)) > 0`` proves it:
    with ``delta = 0`` this is ``sum_v mu_v > r - 1``. Otherwise None: not proved.
    """
    if not feasible:
        return None
    if mu is None:
        return True
    if model.r != 2 and model.m != 1:
        return None
    corner = (1 - mu) ** 2 if x_corner == X_CORNERS[0] else 1 - mu**2
    delta = max(float(x_margin), 0.0)
    tau = min(float(np.linalg.eigvalsh(T).min()) for T in values["T"])
    if not tau > 0:
        return None
    bound = 1.0 - float(np.sum(np.sqrt((corner + delta) * (1.0 + delta / tau))))
    return True if bound > 0 else None
