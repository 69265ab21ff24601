"""The result objects of the designs and certificates.

:class:`Design` (Theorem 2 of chapter 4 and the baselines), :class:`LocalDesign` (Theorem 3
of chapter 5), :class:`DecreaseCheck` (the sampled decrease of eq-der-lyap-fuzzy-new-cl)
:class:`AuditResult` (chapter 6's audit of a local design, with the points where a
check fails), :class:`AnswerCheck` (another solver's answer to a global condition,
certified both ways), and the tolerances of the book's acceptance rule. The verdict
words, ``MARGIN_TOL`` and :class:`FarkasCertificate` belong to the solve layer
(``tsfuzzy._outcomes``) and are re-exported here.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._outcomes import (
    DESIGN_VERDICTS,
    FEASIBLE,
    INFEASIBLE,
    MARGIN_TOL,
    NO_MARGIN,
    RULED_OUT,
    UNDECIDED,
    FarkasCertificate,
)
from .models import TSModel

__all__ = [
    "DESIGN_VERDICTS",
    "EPS",
    "EXTREME_GAINS",
    "FAMILY_TOL",
    "FEASIBLE",
    "GAIN_WARNING",
    "INFEASIBLE",
    "MARGIN_TOL",
    "NO_MARGIN",
    "RULED_OUT",
    "UNDECIDED",
    "AnswerCheck",
    "AuditResult",
    "DecreaseCheck",
    "Design",
    "FarkasCertificate",
    "GainSize",
    "LMIVerdict",
    "LocalDesign",
    "QuadraticRegionDesign",
    "warn_if_extreme_gains",
]

#: Margin by which the strict inequalities of eq-theo-suff are posed in Theorem 3
#: (``<= -EPS I``).
EPS = 1e-6
#: Tolerance on the non-strict families of Theorem 3 (eq-omega1, eq-qii / eq-qij,
#: eq-xiuq, eq-lyapqf) in the numpy certificate.
FAMILY_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class AnswerCheck:
    """Outcome of :func:`tsfuzzy.certificates.check_answer`: another solver's answer to
    one of the global conditions, certified by the book's two numpy certificates.

    Attributes
    ----------
    verdict : {"feasible", "infeasible", "no_margin", "undecided"}
        ``"feasible"``: the blocks re-evaluated with numpy at the given variables pass
        the acceptance rule (every largest eigenvalue ``< -margin_tol``) and the gains
        can be recovered; ``"infeasible"``: the given multipliers pass the exact Farkas
        check; ``"no_margin"``: they pass the bounded one (no point with the margin
        *feasible* needs); ``"undecided"``: neither. The other solver's own status plays no part.
    margin : float
        Largest eigenvalue over every block at the variables (``nan`` without them).
    block_margins : dict of str to float
        Every block's largest eigenvalue, by label (empty without variables).
    infeasibility : FarkasCertificate or None
        The Farkas check of the multipliers (None when the answer is feasible or no
        multipliers were given).
    message : str
        Why the answer is not feasible (``""`` if it is).
    n_blocks : int
        Number of blocks of the condition.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(10.0, 2.0)
    >>> d = tsf.design_quadratic(model)
    >>> Z = [Z for _, Z in d.infeasibility.multipliers]
    >>> tsf.certificates.check_answer("quadratic", model, multipliers=Z).verdict
    'infeasible'
    """

    verdict: str
    margin: float
    block_margins: dict = field(repr=False)
    infeasibility: FarkasCertificate | None
    message: str
    n_blocks: int

    @property
    def feasible(self) -> bool:
        """``verdict == "feasible"``."""
        return self.verdict == FEASIBLE

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``feasible``."""
        return self.feasible


@dataclass(frozen=True, eq=False)
class LMIVerdict:
    """Outcome of :func:`tsfuzzy.certify_lmis`: a system of LMIs, certified both ways.

    Attributes
    ----------
    verdict : {"feasible", "infeasible", "no_margin", "undecided"}
        ``"feasible"``: the blocks re-evaluated with numpy at ``values`` pass the
        acceptance rule of the designs (every strict block's largest eigenvalue
        ``< -margin_tol``, every other ``<= tol``): ``values`` is a solution, a proof;
        ``"infeasible"``: the solver's multipliers pass the Farkas check
        (``infeasibility.certified``, kind ``"exact"``): no values of the variables
        satisfy the LMIs; ``"no_margin"``: a bounded certificate proves that no values
        give the strict blocks the margin *feasible* needs (see :class:`FarkasCertificate` for what a certificate of each
        kind covers); ``"undecided"``: neither. The solver's status decides nothing.
    margin : float
        The largest eigenvalue over the strict blocks at ``values`` (over every block
        when none is strict); ``nan`` when the solver returned no point.
    relative_margin : float
        The same for the blocks normalised by powers of two (``tsfuzzy._solve.
        normalise``): what the acceptance rule compares with ``-margin_tol``.
    values : dict of str to ndarray
        The solver's numbers for every variable, by ``Variable.name()``, in the
        variable's shape (a symmetric variable as its full matrix). They solve the LMIs
        only when ``verdict == "feasible"``; otherwise they are the bounded form's raw
        optimum (empty when the solver returned no point). The cvxpy Variables
        themselves are left with the values they had.
    block_margins : dict of str to float
        Every block's largest eigenvalue at ``values``, by label (empty without a point).
    infeasibility : FarkasCertificate or None
        The Farkas check of the solver's multipliers (None for a feasible verdict).
    status : str
        The solver's status, quoted only (``"stopped_early"`` when Clarabel was stopped
        once ``t < 0`` was won, as on the designs' direct path; ``"solver_error"`` when
        it failed).
    solve_time : float
        Clarabel's own time, s (the sum of both runs when a run stopped early was solved
        again; ``nan`` on a solver error).
    wall_time : float
        Wall time of the call, s (checks, coefficients, solve and certificates).
    objective : float
        The ``t`` of the bounded form at the returned point (``nan`` without one).
    message : str
        Why the verdict is not feasible (``""`` if it is).
    strict : tuple of bool
        Whether each LMI was posed strictly (``F_k < 0``) or not (``F_k <= 0``).
    n_coordinates : int
        Number of scalar decision coordinates (a symmetric ``n x n`` variable has
        ``n (n + 1) / 2``), each bounded by 1 in the bounded form.

    Examples
    --------
    >>> import cvxpy as cp
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> P = cp.Variable((2, 2), symmetric=True, name="P")
    >>> A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    >>> v = tsf.certify_lmis([A.T @ P + P @ A, -P])
    >>> v.verdict, v.ok, v.n_blocks, v.n_coordinates, sorted(v.values)
    ('feasible', True, 2, 3, ['P'])
    """

    verdict: str
    margin: float
    values: dict = field(repr=False)
    block_margins: dict = field(repr=False)
    infeasibility: FarkasCertificate | None
    status: str
    solve_time: float
    wall_time: float
    objective: float
    message: str
    strict: tuple = field(repr=False)
    n_coordinates: int = 0
    relative_margin: float = float("nan")

    @property
    def feasible(self) -> bool:
        """``verdict == "feasible"``."""
        return self.verdict == FEASIBLE

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``feasible``."""
        return self.feasible

    @property
    def n_blocks(self) -> int:
        """Number of LMIs."""
        return len(self.strict)


@dataclass(frozen=True, eq=False)
class Design:
    """Result of an LMI design.

    Attributes
    ----------
    method : str
        ``"quadratic"``, ``"nullsum"``, ``"global"`` or ``"global-noL"``.
    feasible : bool
        True only if the numpy re-evaluation of every LMI block at the returned numbers
        gives a largest eigenvalue ``margin < -margin_tol`` (``verdict == "feasible"``).
        False does not mean infeasible: see ``verdict``.
    K : (r, m, n) ndarray
        PDC gains, ``u = sum_i h_i K_i x + ...``. A design that is not feasible has no
        gains: ``K``, ``L`` and ``P`` are then NaN (whatever numbers the solver returned
        stay in ``variables``), and every use of them (``K_of``, ``control``, the
        closed-loop helpers) raises ``ValueError`` naming the verdict.
    L : (r, m, n) ndarray
        Derivative gains, ``L(hdot) = sum_k hdot_k L_k`` (zeros without derivative gain;
        NaN unless feasible).
    P : (r, n, n) ndarray
        Lyapunov matrices, ``V = x' P(h) x`` (all equal for the quadratic design; NaN
        unless feasible).
    margin : float
        Largest eigenvalue over every LMI block (the condition asks for all < 0), or
        ``nan`` when there are no numbers to evaluate.
    relative_block_margins : dict
        Every block's largest eigenvalue once normalised (the numbers the acceptance
        rule compares), by label as ``block_margins``.
    relative_margin : float
        The same for the blocks normalised by powers of two (the solver's problem,
        ``tsfuzzy._solve.normalise``; nan where the blocks were not normalised, as in
        Theorem 3's log det form): *feasible* asks it to be proven
        ``< -MARGIN_TOL max(1, ||x||_inf)``, a scale-free rule.
    status : str
        The solver's status, ``"solver_error"``, or ``"stopped_early"`` (Clarabel was
        stopped once ``t < 0`` was won: by default on large problems; see
        :mod:`tsfuzzy.designs`). A stopped run whose point failed the certificate is
        solved again and reports that run's status.
    solve_time : float
        Clarabel's own solve time in seconds (``nan`` on a solver error); the sum of both
        runs when a stopped run was solved again.
    wall_time : float
        Wall time of the whole design call in seconds (set-up, solve and certificate).
    objective : float
        The ``t`` of the bounded form at the returned point: its optimum, unless the run
        was stopped early (``nan`` if none).
    variables : dict of str to ndarray
        The raw decision variables (``T``, ``R``, ``S``, ``U``, ``Y``, or ``X``, ``M``), each a
        single array or a stacked ``(r, ...)`` array: the solver's numbers, whatever the
        verdict (for a design that is not feasible they solve nothing; no gains are
        recovered from them).
    block_margins : dict of BlockLabel to float
        Largest eigenvalue of each LMI block, by label (a ``str`` that carries the block's
        family and indices, :class:`tsfuzzy.lmis.BlockLabel`).
    message : str
        Why a design is infeasible, or ``""``.
    alpha : float or None
        The scalar of Theorem 1 (None for the quadratic design).
    vertices : (p, r) ndarray or None
        The derivative vertices the condition was posed on.
    model : TSModel
        The model the design was made for.
    verdict : {"feasible", "infeasible", "no_margin", "undecided"}
        ``"feasible"``: the numbers pass the numpy re-evaluation (``feasible``): every
        strict block is proven below ``-MARGIN_TOL max(1, ||x||_inf)``;
        ``"infeasible"``: the solver's dual multipliers pass the exact Farkas check
        (``infeasibility.certified``, kind ``"exact"``): no decision variables satisfy
        the blocks; ``"no_margin"``: they pass the bounded one (kind ``"bounded"``):
        no decision variables give the strict blocks the margin *feasible*
        needs (``infeasibility.eps <= MARGIN_TOL``), the exact complement of
        *feasible*; ``"undecided"``: none of these (a point within a thin band of the
        frontier, an inaccurate solver, a solver error). The solver's status decides
        nothing.
    infeasibility : FarkasCertificate or None
        The Farkas check of a design that is not feasible (None for a feasible one, and
        for Theorem 3's log det form, which has no such check).
    options : SolveOptions
        The solver, settings, early stop and path asked for
        (``tsfuzzy._solve.options.SolveOptions``, checked before the solve).
    path : {"cvxpy", "fast", "direct"}
        The way to the solver that produced the numbers (see :mod:`tsfuzzy.designs`).
    fallback : str
        Why the path asked for was not taken (``""`` if it was).
    specs : Specs or None
        The design specifications posed and certified with the stability blocks
        (:class:`tsfuzzy.specs.Specs`: decay rate, input, output and gain bounds), or
        None.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    >>> d.method, d.feasible, d.K.shape, d.L.shape, d.P.shape
    ('quadratic', True, (2, 1, 2), (2, 1, 2), (2, 2, 2))
    >>> bool(np.allclose(d.P[0], d.P[1])), bool(d.margin < 0)
    (True, True)
    >>> d.K_of([0.5, 0.5]).shape, d.control([1.0, 0.0], hdot=[0.0, 0.0], h=[0.5, 0.5]).shape
    ((1, 2), (1,))
    """

    method: str
    feasible: bool
    K: np.ndarray
    L: np.ndarray
    P: np.ndarray
    margin: float
    status: str
    solve_time: float
    wall_time: float
    objective: float
    variables: dict[str, np.ndarray]
    block_margins: dict[str, float]
    message: str
    alpha: float | None
    vertices: np.ndarray | None
    model: TSModel = field(repr=False)
    verdict: str = UNDECIDED
    infeasibility: FarkasCertificate | None = None
    options: Any = field(default=None, repr=False)
    path: str = ""
    fallback: str = ""
    specs: Any = field(default=None, repr=False)
    relative_margin: float = float("nan")
    relative_block_margins: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.verdict != FEASIBLE:  # no gains from a design that is not feasible
            for name in ("K", "L", "P"):
                value = getattr(self, name)
                if value is not None:
                    object.__setattr__(self, name, np.full(np.shape(value), np.nan))

    def __repr__(self) -> str:
        return (f"Design(method={self.method!r}, verdict={self.verdict!r}, "
                f"margin={self.margin:.3g}, status={self.status!r}, "
                f"r={self.model.r}, n={self.model.n}, m={self.model.m})")

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``verdict == "feasible"`` (``feasible``)."""
        return self.verdict == FEASIBLE

    @property
    def has_gains(self) -> bool:
        """bool: whether the design is certified feasible (``verdict == "feasible"``)
        with finite gains; only then may ``K``, ``L``, ``P`` be used."""
        return (self.verdict == FEASIBLE
                and all(np.all(np.isfinite(g)) for g in (self.K, self.L, self.P)))

    @property
    def gain_size(self) -> GainSize:
        """GainSize: how large the gains are, and whether extreme (NaN without gains).

        The size of the gains a design bought (a decay rate, a tight bound): the largest
        spectral norms ``||K_j||``, ``||L_k||`` and how much the feedback outweighs the
        model, ``max ||B_i K_j|| / max(1, max ||A_i||)``.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.stabilization_example(0.0, 1.0)
        >>> calm, fast = tsf.design_quadratic(model), tsf.design_quadratic(model, decay_rate=0.3)
        >>> calm.gain_size.extreme, bool(fast.gain_size.K > calm.gain_size.K)
        (False, True)
        """
        return GainSize.of(self)

    def require_gains(self) -> None:
        """Raise a ``ValueError`` naming the verdict if the design has no gains.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
        >>> d.require_gains() is None, d.has_gains
        (True, True)
        >>> bad = tsf.design_quadratic(examples.stabilization_example(10.0, 2.0))
        >>> bad.has_gains
        False
        >>> bad.require_gains()
        Traceback (most recent call last):
        ...
        ValueError: this quadratic design is infeasible (certified): it has no gains ...
        """
        if self.has_gains:
            return
        if self.verdict == INFEASIBLE:
            why = "is infeasible (certified)"
        elif self.verdict == NO_MARGIN:
            why = ("has no margin (certified: no solution with the margin feasibility "
                   "needs)")
        elif self.verdict == UNDECIDED:
            why = "is undecided (neither certified feasible nor certified infeasible)"
        else:
            why = "has non-finite gains"
        raise ValueError(f"this {self.method} design {why}: it has no gains "
                         f"({self.message or self.status})")

    def K_of(self, h: ArrayLike) -> np.ndarray:
        """``K(h) = sum_i h_i K_i``, shape (m, n)."""
        self.require_gains()
        return np.tensordot(self.model.weights(h), self.K, axes=1)

    def L_of(self, hdot: ArrayLike) -> np.ndarray:
        """``L(hdot) = sum_k hdot_k L_k``, shape (m, n)."""
        self.require_gains()
        return np.tensordot(self.model.weights(hdot, "hdot"), self.L, axes=1)

    def P_of(self, h: ArrayLike) -> np.ndarray:
        """``P(h) = sum_i h_i P_i``, shape (n, n); also used for ``P(hdot)``."""
        self.require_gains()
        return np.tensordot(self.model.weights(h), self.P, axes=1)

    def control(self, x: ArrayLike, hdot: ArrayLike, h: ArrayLike | None = None) -> np.ndarray:
        """The control law ``u = [K(h) + L(hdot)] x`` (eq-new-pdc).

        Parameters
        ----------
        x : (n,) array_like
            State.
        hdot : (r,) array_like
            Time derivative of the membership grades (ignored when ``L = 0``, but its
            shape is still checked).
        h : (r,) array_like, optional
            Membership grades; by default ``model.memberships(x)``.

        Returns
        -------
        (m,) ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> d = tsf.design_global(examples.stabilization_example(8.0, 1.4), alpha=0.04,
        ...                       phi=1.0)
        >>> u = d.control([1.0, 0.0], hdot=[0.5, -0.5], h=[0.5, 0.5])
        >>> u.shape, bool(u[0] == (d.K_of([0.5, 0.5]) + d.L_of([0.5, -0.5]))[0, 0])
        ((1,), True)
        """
        x = self.model.state(x)
        if h is None:
            h = self.model.memberships(x)
        return (self.K_of(h) + self.L_of(hdot)) @ x


#: A design's gains are *extreme* when the feedback outweighs the model by more than this:
#: ``max ||B_i K_j|| > GAIN_WARNING * max(1, max ||A_i||)`` (or the same with ``L_k``).
#: The certificate holds for them, but an actuator, noise and unmodelled dynamics will
#: not: a specification that buys such gains warns (``UserWarning``).
GAIN_WARNING = 1e3
#: The start of that warning's message (to filter it: ``warnings.filterwarnings``).
EXTREME_GAINS = "the specifications of this"


@dataclass(frozen=True)
class GainSize:
    """The size of a design's gains (:attr:`Design.gain_size`).

    Attributes
    ----------
    K, L : float
        ``max_j ||K_j||_2`` and ``max_k ||L_k||_2`` (NaN without gains).
    ratio : float
        ``max(||B_i K_j||, ||B_i L_k||) / max(1, max_i ||A_i||)``: how much the feedback
        outweighs the model.
    extreme : bool
        ``ratio > GAIN_WARNING``.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> g = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0)).gain_size
    >>> g.extreme, bool(g.K > 0), g.L
    (False, True, 0.0)
    """

    K: float
    L: float
    ratio: float
    extreme: bool

    @classmethod
    def of(cls, design: Any) -> GainSize:
        """The gain size of a design (NaN without gains).

        Parameters
        ----------
        design : Design

        Returns
        -------
        GainSize

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> bad = tsf.design_quadratic(examples.stabilization_example(10.0, 2.0))
        >>> tsf.results.GainSize.of(bad).extreme
        False
        """
        if not design.has_gains:
            return cls(float("nan"), float("nan"), float("nan"), False)
        K, L = np.asarray(design.K), np.asarray(design.L)
        A, B = np.asarray(design.model.A), np.asarray(design.model.B)
        k = float(max(np.linalg.norm(Kj, 2) for Kj in K))
        ell = float(max(np.linalg.norm(Lk, 2) for Lk in L))
        feedback = max(np.linalg.norm(Bi @ G, 2) for Bi in B for G in (*K, *L))
        ratio = float(feedback / max(1.0, max(np.linalg.norm(Ai, 2) for Ai in A)))
        return cls(k, ell, ratio, ratio > GAIN_WARNING)

    def __str__(self) -> str:
        return (f"max ||K_j|| = {self.K:.3g}, max ||L_k|| = {self.L:.3g}; the feedback "
                f"is {self.ratio:.3g} x the model (max ||B K|| / max(1, ||A||))")


def warn_if_extreme_gains(design: Any, stacklevel: int = 3) -> None:
    """Warn (``UserWarning``) if a design with specifications bought extreme gains.

    Parameters
    ----------
    design : Design
        A design; nothing is said unless it has ``specs`` and its
        :attr:`Design.gain_size` is extreme.
    stacklevel : int, optional
        Passed to ``warnings.warn`` (the caller of the design by default).

    Examples
    --------
    >>> import warnings
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0), decay_rate=0.3)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error")
    ...     tsf.results.warn_if_extreme_gains(d)   # moderate gains: nothing said
    """
    if getattr(design, "specs", None) is None:
        return
    size = design.gain_size
    if size.extreme:
        warnings.warn(f"{EXTREME_GAINS} {design.method} design bought extreme "
                      f"gains: {size} (above {GAIN_WARNING:g} x). They are certified on "
                      f"the TS model; an actuator, noise and unmodelled dynamics will not "
                      f"bear them", UserWarning, stacklevel=stacklevel)


@dataclass(frozen=True)
class DecreaseCheck:
    """Outcome of :func:`tsfuzzy.checks.check_decrease`.

    Attributes
    ----------
    ok : bool
        Both ``max_decrease < 0`` and ``min_P > 0``.
    max_decrease : float
        Largest eigenvalue of ``A_cl' P(h) + P(h) A_cl + P(hdot)`` over the samples.
    min_P : float
        Smallest eigenvalue of ``P(h)`` over the samples.
    n_h : int
        Number of membership vectors ``h`` sampled.
    n_hdot : int
        Number of derivative vectors ``hdot`` (the polytope's vertices).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_global(examples.stabilization_example(8.0, 1.4), alpha=0.04, phi=1.0)
    >>> c = tsf.check_decrease(d, n_samples=20)
    >>> c.ok, c.n_h, c.n_hdot  # 2 vertices + 1 edge midpoint + 20 random h; 2 vertices of D_p
    (True, 23, 2)
    >>> bool(c.max_decrease < 0 < c.min_P)
    True
    """

    ok: bool
    max_decrease: float
    min_P: float
    n_h: int
    n_hdot: int

    @property
    def message(self) -> str:
        """Why the check fails (``""`` if it passes)."""
        if self.ok:
            return ""
        why = []
        if not self.min_P > 0:
            why.append(f"P(h) is not positive definite (smallest eigenvalue "
                       f"{self.min_P:.3g})")
        if not self.max_decrease < 0:
            why.append(f"the largest sampled eigenvalue of the decrease is "
                       f"{self.max_decrease:.3g} >= 0")
        return "; ".join(why) or "the sampled decrease fails"


@dataclass(frozen=True, eq=False)
class LocalDesign(Design):
    """Result of :func:`tsfuzzy.local.design_local`: a :class:`tsfuzzy.results.Design` with Theorem 3's extras.

    The fields of :class:`tsfuzzy.results.Design` keep their meaning, except that ``objective``
    is ``log det H`` and ``margin`` is the largest eigenvalue over the strict family
    eq-theo-suff (``block_margins`` holds every block of every family).

    Attributes
    ----------
    H : (n, n) ndarray
        The matrix whose ellipse ``{x'H^{-1}x <= 1}`` lies inside ``Omega*(1)``.
    log_det_H : float
        ``log det H`` at the returned numbers (``nan`` if none).
    family_margins : dict of str to float
        Largest eigenvalue of each family of :data:`tsfuzzy.local.FAMILIES` (``nan`` if none).
    phi : (r,) ndarray
        The bounds ``|hdot_v| <= phi_v``.
    mu : (r,) ndarray or None
        The bounds ``|1 - grad h_v B(h) L_v x| >= mu_v`` (None without derivative gain).
    xbar : (n,) ndarray
        The state box.
    zeta : list of (s_v, n) ndarray
        The gradient vertices.
    eps : float
        The margin with which eq-theo-suff was posed (``<= -eps I``, ``T_i >= eps I``).
    tol : float
        The tolerance on the non-strict families in the certificate.
    well_posed : bool or None
        Whether the certified conditions also prove that the law
        ``u = [K(h) + L(hdot)] x`` is well posed on the estimate, that is, that the loop
        matrix ``I_r - grad h B(h) [L_1 x, ..., L_r x]`` is invertible on the component of
        ``Omega*(1)`` around the origin (a hypothesis of Theorem 3 in chapter 5). True
        without the derivative gain (the matrix is ``I_r``) and, for two rules or one
        input, when ``sum_v mu_v > r - 1`` (its determinant is then
        ``1 - sum_v z_v >= sum_v mu_v - (r - 1)``; e.g. ``mu_v > 1/2`` for two rules).
        None when the conditions do not prove it (two rules or one input with
        ``sum_v mu_v <= r - 1``, three or more rules with several inputs, or a design that
        is not feasible): the law may then be ill-posed somewhere on the estimate;
        :func:`tsfuzzy.checks.audit` counts the points where it is. Never False:
        the LMIs alone cannot show an ill-posed loop.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> d = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar, zeta=ex.zeta)
    >>> d.well_posed  # two rules, mu_1 + mu_2 = 1.66 > 1
    True
    >>> isinstance(d, tsf.Design), d.method
    (True, 'local')
    >>> d.phi, d.mu, sorted(d.family_margins)
    (array([28.5, 28.5]), array([0.83, 0.83]), ['Q', 'X', 'lyapQF', 'omega1', 'theo_suff'])
    >>> bool(np.isclose(d.log_det_H, np.linalg.slogdet(d.H)[1]))
    True
    """

    H: np.ndarray = None
    log_det_H: float = float("nan")
    family_margins: dict = None
    phi: np.ndarray = None
    mu: np.ndarray | None = None
    xbar: np.ndarray = None
    zeta: list = None
    eps: float = EPS
    tol: float = FAMILY_TOL
    well_posed: bool | None = None

    def __repr__(self) -> str:
        return (f"LocalDesign(method={self.method!r}, verdict={self.verdict!r}, "
                f"log_det_H={self.log_det_H:.4g}, margin={self.margin:.3g}, "
                f"status={self.status!r})")


@dataclass(frozen=True, eq=False)
class QuadraticRegionDesign(Design):
    """Result of :func:`tsfuzzy.designs.design_quadratic_region`: a quadratic PDC design
    with its ellipse.

    The fields of :class:`tsfuzzy.results.Design` keep their meaning, except that
    ``objective`` is ``log det X`` and ``margin`` is the largest eigenvalue over every
    block (all its families are strict). ``variables`` holds ``"H"`` (the quadratic PDC's
    ``X = P^{-1}``, named as the log det form's variable) and ``"M"``; ``P`` is
    ``X^{-1}`` for every rule, ``K_j = M_j X^{-1}``, ``L = 0``.

    Attributes
    ----------
    xbar : (n,) ndarray
        The box ``|x_k| <= xbar_k`` the ellipse ``x'X^{-1}x <= 1`` is posed in.
    log_det_X : float
        ``log det X`` at the returned numbers (``nan`` if none).
    input_bound : float or None
        The bound ``||u|| <= input_bound`` posed on the ellipse, or None.
    eps : float
        The margin every block was posed with (``<= -eps I``).
    family_margins : dict of str to float
        Largest eigenvalue of each family (``"quadratic"``, ``"faces"``, and
        ``"input"`` with an input bound; ``nan`` if none).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.designs.design_quadratic_region(examples.double_well().sector.model)
    >>> d.verdict, d.method, d.xbar
    ('feasible', 'quadratic-region', array([1.5, 1.5]))
    >>> bool(np.all(np.diag(d.X) < d.xbar ** 2)), bool(np.isclose(d.log_det_X, d.objective))
    (True, True)
    """

    xbar: np.ndarray = None
    log_det_X: float = float("nan")
    input_bound: float | None = None
    eps: float = EPS
    family_margins: dict = None

    def __repr__(self) -> str:
        return (f"QuadraticRegionDesign(verdict={self.verdict!r}, "
                f"log_det_X={self.log_det_X:.4g}, margin={self.margin:.3g}, "
                f"status={self.status!r})")

    @property
    def X(self) -> np.ndarray:
        """(n, n) ndarray: the certified ``X = P^{-1}`` (``variables["H"]``; NaN if none).

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> d = tsf.designs.design_quadratic_region(examples.double_well().sector.model)
        >>> d.X.shape
        (2, 2)
        """
        n = self.model.n
        return np.asarray(self.variables.get("H", np.full((n, n), np.nan)), dtype=float)


@dataclass(frozen=True)
class AuditResult:
    """Outcome of :func:`tsfuzzy.checks.audit`.

    Attributes
    ----------
    ok : bool
        No violation of any kind, no ill-posed loop, and ``Omega*(1)`` inside the box.
    n_points : int
        Points audited (grid nodes of the component and boundary vertices).
    max_vdot : float
        Largest ``Vdot`` (must be < 0).
    max_vdot_rate : float
        Largest ``Vdot / V`` (scale-free; must be < 0).
    share_vdot : float
        Share of points with ``Vdot >= 0``.
    max_abs_hdot : (r,) ndarray
        Largest ``|hdot_v|`` per rule (must be ``<= phi_v``).
    share_hdot : float
        Share of points where some ``|hdot_v| > phi_v``.
    min_loop_factor : (r,) ndarray
        Smallest ``|1 - grad h_v B(h) L_v x|`` per rule (must be ``>= mu_v``).
    share_mu : float
        Share of points where some ``|1 - grad h_v B(h) L_v x| < mu_v`` (0 if ``mu`` is None).
    min_P : float
        Smallest eigenvalue of ``P(h(x))`` over the points.
    loop_failures : int
        Points where the algebraic loop is ill-posed.
    inside_box : bool
        Whether the component of ``Omega*(1)`` stays clear of the box's edge.
    area : float
        Polygon area of ``Omega*(1)`` at the audit's resolution.
    phi, mu : (r,) ndarray (``mu`` may be None)
    points : (N, n) ndarray
        The audited points, one per row.
    failing : dict of str to (N,) bool ndarray
        Where each check fails: ``"vdot"`` (``Vdot >= 0``), ``"hdot"`` (some
        ``|hdot_v| > phi_v``), ``"mu"`` (some ``|1 - grad h_v B(h) L_v x| < mu_v``),
        ``"loop"`` (the algebraic loop is ill-posed) and ``"P"`` (``P(h(x))`` not > 0).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(
    ...     K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...     L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]),
    ...     P=np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]]))
    >>> result = tsf.checks.audit(ex.model, gains, phi=28.5, mu=0.83, xbar=ex.xbar,
    ...                        resolution=21)
    >>> result.max_abs_hdot.shape, result.loop_failures, result.share_vdot
    ((2,), 0, 0.0)
    >>> bool(result.max_vdot < 0), bool(np.all(result.min_loop_factor >= 0.83))
    (True, True)
    >>> sorted(result.failing), result.points.shape[1], int(result.failing_points().shape[0])
    (['P', 'hdot', 'loop', 'mu', 'vdot'], 2, 0)
    """

    ok: bool
    n_points: int
    max_vdot: float
    max_vdot_rate: float
    share_vdot: float
    max_abs_hdot: np.ndarray
    share_hdot: float
    min_loop_factor: np.ndarray
    share_mu: float
    min_P: float
    loop_failures: int
    inside_box: bool
    area: float
    phi: np.ndarray
    mu: np.ndarray | None
    points: np.ndarray = field(default=None, repr=False)
    failing: dict = field(default=None, repr=False)

    @property
    def n_loop_failures(self) -> int:
        """The result vocabulary's name of ``loop_failures`` (a count)."""
        return self.loop_failures

    @property
    def message(self) -> str:
        """Why the audit fails: the share of points failing each check (``""`` if ok)."""
        if self.ok:
            return ""
        fails = {k: int(np.sum(v)) for k, v in (self.failing or {}).items() if np.any(v)}
        parts = [f"{k} fails at {v} of {self.n_points} points" for k, v in fails.items()]
        if not self.inside_box:
            parts.append("Omega*(1) leaves the box")
        return "; ".join(parts) or "the audit fails"

    def failing_points(self, check: str | None = None) -> np.ndarray:
        """The audited points where ``check`` fails (any check if None), shape (k, n).

        Parameters
        ----------
        check : {"vdot", "hdot", "mu", "loop", "P"}, optional
            One check of :attr:`failing`.

        Returns
        -------
        (k, n) ndarray

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> ex = examples.doa_example()
        >>> gains = tsf.simulation.Gains(K=np.zeros((2, 1, 2)), L=np.zeros((2, 1, 2)),
        ...                              P=np.stack([np.eye(2)] * 2))
        >>> result = tsf.checks.audit(ex.model, gains, phi=28.5, xbar=ex.xbar, resolution=21)
        >>> result.ok, result.failing_points("vdot").shape[1]
        (False, 2)
        """
        if check is None:
            mask = np.any(np.stack(list(self.failing.values())), axis=0)
        elif check in self.failing:
            mask = self.failing[check]
        else:
            raise ValueError(f"check must be one of {sorted(self.failing)} or None, got "
                             f"{check!r}")
        return self.points[mask]
