"""The numpy certificates of a solver's answer, both ways (private; no solver imported).

A design's verdict is decided here, from numbers only, never from a solver's status:

* **feasible**: the LMI blocks re-evaluated with numpy at the returned decision
  variables pass the acceptance rule (:func:`accept`: every strict block's largest
  eigenvalue below ``-margin_tol``, every other block's at most ``tol``), *proven* for
  the exact blocks at those numbers (see "The feasible half" below);
* **infeasible**: a *Farkas certificate* built from the solver's dual multipliers
  (:func:`farkas`) proves that no decision variables make the blocks negative definite;
* **undecided**: neither.

The feasible half
-----------------
The blocks are evaluated in floating point at the returned numbers, ``Y`` (the
symmetric part), together with a proven entrywise bound of ``|Y - F|``, ``F`` the block
in exact arithmetic on the given floats and on the returned numbers:

* from coefficients (``Coefficients.eigenvalue_bounds``): ``Y = H x + h0``, within
  ``gamma(nx + 1) (|H| |x| + |h0|) + err |x| + err0`` plus ``eta`` terms for underflow
  (``err`` the coefficients' own bound, below);
* from the block functions (``evaluate_rounded``): run on
  ``Rounded`` matrices, which carry, beside each float
  matrix, its absolute-value evaluation ``a``, its rounding depth ``d`` and an absolute
  underflow term ``b`` (the rules of ``Affine``, below), so that
  ``|Y - F| <= gamma(d + 1) (a + a') / 2 + 2 (b + eta)`` (the ``+ 1`` and ``eta`` for
  the symmetrisation).

The spectral norm of the error is at most the sum of that bound over the block's
entries, ``e``. Then ``eigenvalue_upper_bounds`` proves an upper bound
of ``lambda_max(F)``: with ``lambda`` the float eigenvalue of ``eigvalsh`` (only a
suggestion) and ``d = fl(lambda + t)`` (``t`` a slack above its error), a
floating-point Cholesky factorisation of ``M = fl(d I - Y)`` that runs to the end gives
``lambda_min(M) > -rho`` (Rump's bound on ``M``'s diagonal, the same as his test
below); ``d I - Y`` differs from ``M`` only by the rounding of its diagonal; so
``lambda_max(F) < d + rho + u max M_ii + eta + e``, rounded upward. :func:`accept`
compares these bounds (not the float eigenvalues, which are only reported) with
``-margin_tol * scale`` and ``tol``: *feasible* is a proof that the exact blocks at the
returned numbers are negative definite (strict) with the margin asked, and ``<= tol``
(the others), resting on IEEE double arithmetic (round to nearest, no overflow) and the
given floats, with the assumptions listed at the end. The bound exceeds the float
eigenvalue by about ``1e-15`` of the block's size.

The Farkas certificate
----------------------
Write every block of a condition as an affine function of the decision coordinates
``x`` (the free entries of ``T_i``, ``R``, ``S_j``, ``U_k``, ... in one vector),
``F_k(x) = F_k0 + sum_j x_j F_kj``. The conditions of the global designs (Theorem 2 with
and without ``L``, the null-sum baseline, the quadratic PDC) are homogeneous:
``F_k0 = 0``. Suppose symmetric matrices ``Z_k >= 0`` satisfy

1. ``sum_k <Z_k, F_kj> = 0`` for every coordinate ``j``;
2. ``sum_k <Z_k, F_k0> >= 0``;
3. ``Z_k != 0`` for at least one block that must hold strictly (``F_k(x) < 0``).

If some ``x`` satisfied every block, then ``sum_k <Z_k, F_k(x)> = sum_k <Z_k, F_k0> +
sum_j x_j * 0 >= 0``, yet every term is ``<= 0`` (``Z_k >= 0`` and ``F_k(x) <= 0``) and the
term of the block of item 3 is ``< 0`` (a nonzero ``Z_k >= 0`` against ``F_k(x) < 0``): a
contradiction, so no such ``x`` exists. (This is the easy half of the theorem of the
alternative for LMIs; see Boyd et al., *Linear Matrix Inequalities in System and Control
Theory*, section 2.6.1.) The bounded form the solve layer poses (minimise ``t`` with every
block ``F_k(x) <= t I`` and the entries of ``x`` in ``[-1, 1]``) hands such ``Z_k`` back as
the dual multipliers of its block constraints when ``t* = 0``: its dual asks
``sum_k tr Z_k = 1`` and, once the box multipliers vanish, exactly item 1.

A solver's multipliers satisfy item 1 only to its tolerance and item 3 only as
"positive eigenvalues about 1e-7". Two kinds of certificate are built from them; every
inequality below is evaluated so that it holds in IEEE double arithmetic, with
``u = 2^-53`` and Higham's ``gamma(k) = k u / (1 - k u)``.

Notation. ``H`` holds, per block, the upper-triangle entries of the symmetric part of
every ``F_kj`` (one row per entry, one column per coordinate), ``wt`` the exact weights 1
(diagonal) and 2 (off-diagonal), so that ``sum_k <Z_k, F_kj> = (H' (wt * z))_j`` with
``z`` the multipliers' entries: no float of sqrt 2 enters a proof (the solver's svec is
read once, as a suggestion). ``H`` is the floating-point evaluation of the blocks; the
*system certified* is the one with exact coefficients on the given floats (the model's
matrices, ``alpha``, the derivative vertices as floats; data products such as
``alpha A_i``, ``v_k B_i``, ``v_k alpha B_i`` are the exact products of those floats).
``Coefficients.err`` bounds ``|H - H_exact|`` entrywise: the block functions run on
``Affine`` (``tsfuzzy._coefficients``) matrices that carry the same expression on
absolute values, ``a``, and a bound ``d`` on the roundings along any path (a product
with a constant of inner dimension ``k`` counts ``k``, each data entry
``DATA_ROUNDINGS``), so ``|H - H_exact| <= gamma(d) a``
(Higham 2002, section 3.1); a coefficient map adds its own sum (see ``CoefficientMap``).

**Exact certificate** (``kind="exact"``: no decision variables at all satisfy the
blocks).

* *Exact dependencies only from algebra*: ``exact_dependencies`` names the
  coordinates whose equations follow from the others (the ``U_r`` entries when every
  vertex sums to exactly zero, checked with ``math.fsum``); they are left out.
  No singular value is ever declared zero numerically.
* ``z`` is moved by least squares towards item 1 (a suggestion, nothing proven) and
  scaled to trace 1.
* ``rho >= ||L_exact(z)||_2``: the float residual ``r = H'(wt z)`` plus
  ``gamma(N) |H|'(wt |z|) + err'(wt |z|)`` (rounding of the products and of the
  coefficients), norms rounded upward.
* ``s <= sigma_min`` of the exact map: Rump's Cholesky test of ``G - (s^2 + g) I``,
  ``G = fl(H' D H)`` (``D = diag(wt)``, exact), ``g`` the largest row sum of
  ``gamma(N + 1) |H|' D |H|`` (a bound of ``G``'s rounding in the spectral norm), then
  ``s`` less ``||D^(1/2) err||_F`` for the coefficients' rounding. If this fails
  (a near-dependency: a singular value near zero that algebra does not explain), there
  is no exact certificate.
* ``delta = rho / s`` bounds the Frobenius distance from ``z`` to the exact null-space
  point ``z*`` nearest it, so ``lambda_min(Z*_k) >= lambda_min(Z_k) - delta``; Rump's
  test of ``Z_k - (delta + tau_k) I`` (S. M. Rump, "Verification of positive
  definiteness", BIT 46, 2006) proves every ``Z*_k`` positive definite; item 2 is bounded
  the same way when a constant term exists.
* When the multipliers are singular (a low-rank dual optimum), the same test runs on the
  blocks restricted to the range ``V_k`` of each multiplier, ``V_k' F_k(x) V_k``
  (``V_k`` exact floats, the products' rounding carried by ``Affine``): any solution of
  the blocks also solves these (a congruence by a matrix of full column rank).

**Exact rational certificate** (``kind="exact"``, ``proof="exact rationals"``:
``tsfuzzy._rational``). Where neither exact attempt above proves it (typically because
the map is singular or nearly so: more decision coordinates than multiplier entries, or
dependent equations that no algebra of ours names), and the coefficients are the
system's exactly (``Coefficients.exact``: tensors given as the system, as
``certify_lmis`` has cvxpy's floats, whose symmetric part needs no rounding, and their
power-of-two normalisation), exact arithmetic is tried: FLINT's exact null space of the equations (each scaled to integers
by a power of two), the solver's multipliers moved onto it with rational coefficients,
and an exact symmetric elimination proving every moved multiplier positive
semidefinite, a strict one nonzero, and the constant term nonnegative. When it passes,
that proof rests on nothing beyond exact arithmetic on the given floats; it can fail (the
moved multipliers need not be semidefinite). The designs' coefficients are formed in
floating point (``err > 0``), so they keep the certificates above. Where the only
multipliers are rank one along an irrational vector (``A X + X A' < 0, X > 0`` with
exact ``A`` unstable), no rational certificate exists; the solution set of the
equations then meets the semidefinite cone only tangentially, so interval Newton on a
factorisation ``Z_k = v_k v_k'`` would meet a singular root (a prototype proved none),
and the package does not try it. And the system certified is the one with the
coefficients as given: cvxpy's ``A X + X A'`` holds the float sum of ``a_11`` and
``a_22``, and with that rounding chapter 1's example is feasible (a solution checked in
exact rationals, margin about ``1e-17``), so it has no Farkas certificate at all; it
ends *no_margin* below.

**Bounded certificate** (``kind="bounded"``, with ``eps``). By weak duality for the
bounded form (the idea of VSDP's rigorous lower bound, Jansson 2007), for any proven
positive semidefinite ``Z_k`` and every ``x`` with ``|x_j| <= 1`` whose strict blocks are
``<= -m I`` and other blocks ``<= 0``:
``-m T >= sum_k <Z_k, F_k(x)> >= c0 - sum_j |r_j|`` (``T`` the strict blocks' trace,
``c0 = sum_k <Z_k, F_k0>``), so ``m <= eps = (sum_j |r_j| - c0) / T``. Each ``Z_k`` used
is a float matrix (the solver's, its least-squares move, or a few alternating projections
between the equations and the cone, shifted by a multiple of ``I``) proven positive
definite by Rump's test, so it is the certificate exactly; ``r`` and ``c0`` carry the
bounds above. For homogeneous blocks (the global designs) ``x / ||x||_inf`` is in the box,
so: *no* ``x`` makes every strict block ``<= -eps ||x||_inf I``. A reduced bounded
certificate holds for the original blocks with ``eps / lambda_min(V' V)``, bounded.

**The verdict rule.** ``"infeasible"`` needs an exact certificate (either proof). A
bounded one with homogeneous blocks and ``eps <= margin_tol`` gives its own verdict,
``"no_margin"``: no point has the margin the feasible half asks. The feasible half
(:func:`accept`) asks every strict block's largest eigenvalue to be proven
``< -margin_tol max(1, ||x||_inf)``: with the bounded certificate's statement, the two can never both hold, and between them they
leave nothing but what neither can prove. Both read the blocks as the solver had them:
normalised by powers of two (``tsfuzzy._solve.normalise``, an exact scaling that keeps
the solution set), so ``margin_tol`` is relative to the normalised blocks and a verdict
does not change when a block or all the data are multiplied by a power of two; the
solve layer passes the normalised coefficients, or the rows' ``shifts`` for blocks
evaluated here. A bounded certificate
of blocks with constant terms speaks only of the box and decides nothing
(``"undecided"``, its ``eps`` reported). Every bound is rounded towards the side it
bounds, for either sign (``_up`` for sums, norms, products and quotients;
differences rounded one operation at a time, ``_sub_up``, ``_sub_down``).

**Underflow.** A sum of floats is exact below the normal range, a product or a halving
rounds there by up to ``eta / 2`` (``eta = 2^-1074``) instead of ``u`` times its value.
The symmetrisation of the coefficients (``(c_ij + c_ji) / 2``) keeps every entry whose
inputs are nonzero and, where the halving may underflow, raises its absolute-value
evaluation so that ``err`` covers ``eta / 2`` (``UNDERFLOW_FLOOR`` in
``tsfuzzy._coefficients``); ``err`` itself, and every norm and residual here, carry
``eta`` terms; the evaluation of a block at numbers carries ``b``, above.

**What is assumed** beyond IEEE double arithmetic (round to nearest, no overflow) and the
given floats: that each data entry the package forms from them is one or two roundings
away from the exact product (``DATA_ROUNDINGS``), without underflow in forming it, and
that no product formed in evaluating a design's coefficients on ``Affine`` matrices (or
in a ``CoefficientMap``) underflows (up to three data entries multiply there, so the data
would need entries below about ``1e-100``); and that numpy's matrix products,
eigenvalues (a suggestion only) and Cholesky factorisation satisfy the standard error
model (any order of summation, fused multiply-adds allowed), which Rump's and Higham's bounds presuppose. The exact rational
certificate assumes none of this: only the given floats, and FLINT's exact integer and
rational arithmetic. Where neither kind holds the verdict is "undecided", never
"infeasible" or "no_margin".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from scipy import sparse

from . import methods as _methods
from ._coefficients import (
    Affine,
    Coefficients,
    Rounded,
    all_positive_definite,
    decision_vector,
    eigenvalue_upper_bounds,
    float_eigenvalues,
    gamma,
    np_bmat,
    rounded_bmat,
    rounded_bounds,
    rump_shift,
    shift_matrices,
    svec_index,
    variable_layout,
)
from ._outcomes import RATIONAL, ROUNDING, FarkasCertificate
from ._rational import rational_farkas
from ._validation import comparable
from .lmis import BlockLabel, VariableSpec

#: The least-squares move of the multipliers towards the equations (a suggestion, not
#: part of any proof) ignores singular values below this fraction of the largest.
RANK_CUT = 1e-6
#: Rounds of alternating projections tried for a bounded certificate.
ALTERNATE_ROUNDS = 10
#: Eigenvalues of the multipliers below this fraction of the largest (over all blocks)
#: are taken as zero in the second attempt, on the blocks restricted to the range of their
#: multipliers (``_reduced``).
RANK_CUT_DUAL = 1e-6
_U = np.finfo(float).eps / 2  # unit round-off
_ETA = 2.0 ** -1074           # smallest positive subnormal


# -- blocks at numbers ------------------------------------------------------------------

def as_lists(values: dict[str, np.ndarray], specs: list[VariableSpec]) -> dict:
    """Stacked families of variables (``T``, ``S``, ...) as lists, the others as they are."""
    families = {s.name for s in specs if s.index is not None}
    return {k: (list(v) if k in families else v) for k, v in values.items()}


def margins(blocks: list[tuple[BlockLabel, np.ndarray]]) -> dict[BlockLabel, float]:
    """Largest eigenvalue of the symmetric part of each block (one batched call per size)."""
    by_size: dict[int, list[int]] = {}
    mats = [np.asarray(G, dtype=float) for _, G in blocks]
    for k, G in enumerate(mats):
        by_size.setdefault(G.shape[0], []).append(k)
    top = np.empty(len(mats))
    for idx in by_size.values():
        stack = np.stack([mats[k] for k in idx])
        stack = 0.5 * (stack + np.transpose(stack, (0, 2, 1)))
        top[idx] = np.linalg.eigvalsh(stack)[:, -1]
    return {label: float(v) for (label, _), v in zip(blocks, top)}


def evaluate(method: _methods.Method, values: dict, data: dict, r: int, n: int,
             m: int) -> dict[str, list]:
    """Every block of ``method`` at numpy values, by family."""
    V = as_lists(values, method.variables(r, n, m))
    return method.blocks(V, data, np_bmat)


def evaluate_rounded(method: _methods.Method, values: dict, data: dict, r: int, n: int,
                     m: int) -> dict[str, list]:
    """Every block of ``method`` at numpy values, by family, as
    ``Rounded`` matrices: the floats :func:`evaluate`
    computes, with a bound of their rounding."""
    memo: dict = {}  # this evaluation's constants (Rounded), dropped with it
    V = {k: ([Rounded(np.asarray(x, dtype=float), memo=memo) for x in v]
             if isinstance(v, list) else Rounded(np.asarray(v, dtype=float), memo=memo))
         for k, v in as_lists(values, method.variables(r, n, m)).items()}
    return method.blocks(V, data, rounded_bmat)


def _size_groups(blocks: list[tuple[BlockLabel, Any]]) -> list[tuple[list[int], Any]]:
    """The blocks of each size: ``(indices, (Y, e))`` with the symmetric parts and the
    bounds of their rounding (:func:`~tsfuzzy._coefficients.rounded_bounds`)."""
    by_size: dict[int, list[int]] = {}
    for k, (_, G) in enumerate(blocks):
        by_size.setdefault(G.shape[0], []).append(k)
    return [(idx, rounded_bounds([blocks[k][1] for k in idx])) for idx in by_size.values()]


def proven_margins(blocks: list[tuple[BlockLabel, Any]]
                   ) -> tuple[dict[BlockLabel, float], dict[BlockLabel, float]]:
    """``(margins, bounds)``: the float largest eigenvalue of the symmetric part of every
    block, and a proven upper bound of the exact block's
    (:func:`~tsfuzzy._coefficients.rounded_bounds` bounds the rounding of the float
    blocks, ``eigenvalue_upper_bounds`` proves the
    eigenvalue bound), one batch per block size."""
    groups = _size_groups(blocks)
    top, mu = np.empty(len(blocks)), np.empty(len(blocks))
    for (idx, _), (lam, bound) in zip(groups, eigenvalue_upper_bounds(
            [Y for _, (Y, _) in groups], [e for _, (_, e) in groups]), strict=True):
        top[idx], mu[idx] = lam, bound
    labels = [label for label, _ in blocks]
    return (dict(zip(labels, top.tolist(), strict=True)),
            dict(zip(labels, mu.tolist(), strict=True)))


# -- blocks as affine functions of the decision coordinates -----------------------------

class Margins:
    """Every block's largest eigenvalue at a point, and (when first asked) a proven upper
    bound of each exact block's.

    Attributes
    ----------
    blocks : dict
        The float largest eigenvalue of every block, labelled (with its family when the
        method has several); of the normalised blocks when the solve normalised them.
    families : dict
        The largest per family.
    as_given : (dict, dict)
        The same of the blocks as given (equal to the above without normalisation).
    """

    def __init__(self, blocks: dict, families: dict,
                 prove: Callable[[], tuple[dict, dict]],
                 as_given: tuple[dict, dict] | None = None) -> None:
        self.blocks = blocks
        self.families = families
        self._prove = prove
        self._bounds: tuple[dict, dict] | None = None
        #: ``(blocks, families)`` of the blocks as given, before the normalisation
        #: (``tsfuzzy._solve.normalise``): what a design reports as its margins
        self.as_given = as_given if as_given is not None else (blocks, families)

    def bounds(self) -> tuple[dict, dict]:
        """``(block_bounds, family_bounds)``: proven upper bounds of the exact blocks'
        largest eigenvalues, by label, and the largest per family (computed once)."""
        if self._bounds is None:
            self._bounds = self._prove()
        return self._bounds

    @property
    def block_bounds(self) -> dict:
        """Proven upper bounds of the exact blocks' largest eigenvalues, by label."""
        return self.bounds()[0]

    @property
    def family_bounds(self) -> dict:
        """The largest of :attr:`block_bounds` per family."""
        return self.bounds()[1]


def _by_label(labels: list, top: np.ndarray) -> dict:
    return dict(zip(labels, top.tolist(), strict=True))


def _normalised_families(families: dict, shifts: np.ndarray) -> dict:
    """The blocks of ``families`` (``Rounded``) normalised by the rows' ``shifts``."""
    sizes = [G.shape[0] for blocks in families.values() for _, G in blocks]
    if shifts.shape != (sum(s * (s + 1) // 2 for s in sizes),):
        raise ValueError(f"shifts must hold one integer per svec row of the blocks, got "
                         f"shape {shifts.shape}")
    mats = iter(shift_matrices(shifts, sizes))
    return {fam: [(lab, G.scaled(next(mats))) for lab, G in blocks]
            for fam, blocks in families.items()}


def family_margins(method: _methods.Method, values: dict, data: dict, r: int, n: int,
                   m: int, coefficients: Coefficients | None = None,
                   x: np.ndarray | None = None,
                   shifts: np.ndarray | None = None) -> Margins:
    """Every block's largest eigenvalue at ``values`` and, when first asked, a proven
    upper bound of the exact block's (:class:`Margins`).

    The bounds hold in exact arithmetic on the given floats and on ``values``: the float
    eigenvalue plus the proven rounding of forming the block and of the eigenvalue,
    about ``1e-15`` of the block's size above it (the eigenvalues are computed once;
    the rounding bounds and the proof only when asked, as :func:`accept` does once the
    float margins pass). With ``coefficients`` (the blocks of a one-family method at
    ``data``, as ``Coefficients.of_method`` or a :class:`CoefficientMap` gives them)
    the blocks are evaluated from them (``Coefficients.blocks_at``,
    ``Coefficients.rounding_at``), faster in a sweep; otherwise the block functions are
    evaluated on ``Rounded`` matrices
    (``evaluate_rounded``). ``x`` is ``values`` as a decision vector, when the
    caller has it. ``shifts`` (one per ``svec`` row of the blocks, in the order of the
    method's families and blocks) normalise the blocks as for the solve
    (``tsfuzzy._solve.normalise``): the margins and bounds are then those of the
    normalised blocks (``coefficients``, when given, are normalised already).
    """
    if (coefficients is not None and len(method.strict) == 1
            and bool(np.all(coefficients.strict))):  # one family, every block strict
        coef = coefficients
        if x is None:
            x = decision_vector(values, method.variables(r, n, m))
        stacks = coef.blocks_at(x)
        lams = [float_eigenvalues(S) for S in stacks]
        top = np.empty(len(coef.sizes))
        for (idx, _), lam in zip(coef.groups.values(), lams, strict=True):
            top[idx] = lam[:, -1]
        fam = method.strict[0]

        def prove_coefficients() -> tuple[dict, dict]:
            e = coef.rounding_at(x)
            mu = np.empty(len(coef.sizes))
            for (idx, _), (_, bound) in zip(coef.groups.values(), eigenvalue_upper_bounds(
                    stacks, [e[idx] for idx, _ in coef.groups.values()], lams),
                    strict=True):
                mu[idx] = bound
            return _by_label(coef.labels, mu), {fam: float(mu.max())}
        given = None
        if coef.shifts.any():  # the blocks as given, for the report
            raw = coef.given_top_eigenvalues(x)
            given = (_by_label(coef.labels, raw), {fam: float(raw.max())})
        return Margins(_by_label(coef.labels, top), {fam: float(top.max())},
                       prove_coefficients, given)
    families = evaluate_rounded(method, values, data, r, n, m)
    given_families = None
    if shifts is not None and np.any(shifts):
        given_families = families
        families = _normalised_families(families, np.asarray(shifts, dtype=int))
    grouped = len(families) > 1
    blocks_out: dict = {}
    fam_out: dict = {}
    pending = []
    for fam, blocks in families.items():
        labels = [lab.in_group(fam) if grouped else lab for lab, _ in blocks]
        groups = _size_groups(blocks)
        lams = [float_eigenvalues(Y) for _, (Y, _) in groups]
        top = np.empty(len(blocks))
        for (idx, _), lam in zip(groups, lams, strict=True):
            top[idx] = lam[:, -1]
        blocks_out.update(_by_label(labels, top))
        fam_out[fam] = float(top.max()) if blocks else float("-inf")
        pending.append((fam, labels, groups, lams))

    def prove_blocks() -> tuple[dict, dict]:
        block_bounds, family_bounds = {}, {}
        for fam, labels, groups, lams in pending:
            mu = np.empty(len(labels))
            for (idx, _), (_, bound) in zip(groups, eigenvalue_upper_bounds(
                    [Y for _, (Y, _) in groups], [e for _, (_, e) in groups], lams),
                    strict=True):
                mu[idx] = bound
            block_bounds.update(_by_label(labels, mu))
            family_bounds[fam] = float(mu.max()) if labels else float("-inf")
        return block_bounds, family_bounds
    given = None
    if given_families is not None:  # the blocks as given, for the report
        raw_blocks: dict = {}
        raw_fams: dict = {}
        for fam, blocks in given_families.items():
            labels = [lab.in_group(fam) if grouped else lab for lab, _ in blocks]
            top = np.empty(len(blocks))
            by_size: dict[int, list[int]] = {}
            for k, (_, G) in enumerate(blocks):
                by_size.setdefault(G.shape[0], []).append(k)
            for idx in by_size.values():
                C = np.stack([blocks[k][1].c for k in idx])
                top[idx] = float_eigenvalues(0.5 * (C + np.swapaxes(C, 1, 2)))[:, -1]
            raw_blocks.update(_by_label(labels, top))
            raw_fams[fam] = float(top.max()) if blocks else float("-inf")
        given = (raw_blocks, raw_fams)
    return Margins(blocks_out, fam_out, prove_blocks, given)


def accept(method: _methods.Method, block_margins: dict, family_margins: dict, *,
           margin_tol: float, tol: float, status: str | None = None,
           scale: float = 1.0,
           bounds: tuple[dict, dict] | Callable[[], tuple[dict, dict]] | None = None,
           ) -> tuple[bool, float, str]:
    """The acceptance rule of the book: ``(feasible, margin, message)``.

    A block of a *strict* family (chapter 4's eq-theo-suff, the baselines, the strict
    part of Theorem 3) must have its largest eigenvalue ``< -margin_tol * scale``
    (``scale = max(1, ||x||_inf)`` for the homogeneous global conditions, so that the
    rule is the bounded certificate's exact opposite: see :func:`farkas`); a block of
    any other family (Theorem 3's eq-omega1, eq-qii / eq-qij, eq-xiuq, eq-lyapqf) must
    have it ``<= tol``. ``margin`` is the largest eigenvalue over the strict families;
    ``message`` says which block fails ("" if none). The solver's ``status``, when
    given, is only quoted.

    The rule is a proof when it is applied to proven upper bounds of the exact blocks'
    largest eigenvalues: ``bounds``, ``(block_bounds, family_bounds)`` as
    ``Margins.bounds`` gives them (or that method, called only once the float
    margins pass), beside the float margins (which are then quoted only); or the
    margins themselves when ``bounds`` is None (as ``Coefficients.top_eigenvalues``
    gives them). A strict block then passes only if its largest eigenvalue is proven
    ``< -margin_tol * scale``, any other only if proven ``<= tol``.
    """
    quoted = f" with solver status {status}" if status is not None else ""
    strict = [f for f in family_margins if f in method.strict]
    margin = max(family_margins[f] for f in strict)

    def family(label: BlockLabel) -> str:
        return label.group if label.group is not None else method.strict[0]

    worst = max((lab for lab in block_margins if family(lab) in strict),
                key=block_margins.get)
    loose = [f for f in family_margins
             if f not in method.strict and family_margins[f] > tol]
    if not margin < -margin_tol * scale:
        # the numbers compared, printed so that different ones never print alike
        margin_s, need = comparable(margin, -margin_tol * scale)
        if scale != 1.0 and margin_tol != 0:
            need += f" (-{margin_tol:.3g} x {scale:.3g}, the largest |x_j|)"
        return False, margin, (f"not certified feasible: the largest LMI eigenvalue is "
                               f"{margin_s} (block {worst}){quoted}; "
                               f"feasibility needs < {need}")
    if loose:
        *shown, tol_s = comparable(*(family_margins[f] for f in loose), tol)
        return False, margin, ("not certified feasible: " + ", ".join(
            f"{f} margin {v}" for f, v in zip(loose, shown, strict=True))
            + f" > tol = {tol_s}" + (f" (solver status {status})" if quoted else ""))
    if bounds is not None:
        ok, message = _proven(method, strict, bounds() if callable(bounds) else bounds,
                              margin_tol * scale, tol, quoted)
        if not ok:
            return False, margin, message
    return True, margin, ""


def _proven(method: _methods.Method, strict: list, bounds: tuple[dict, dict],
            need: float, tol: float, quoted: str) -> tuple[bool, str]:
    """Whether the proven bounds pass the acceptance rule (:func:`accept`, whose float
    margins passed it), and a message naming the first block that does not."""
    block_bounds, family_bounds = bounds

    def family(label: BlockLabel) -> str:
        return label.group if label.group is not None else method.strict[0]

    for f, v in family_bounds.items():
        ok = v < -need if f in strict else v <= tol
        if not ok:
            worst = max((lab for lab in block_bounds if family(lab) == f),
                        key=block_bounds.get)
            v_s, need_s = comparable(v, -need if f in strict else tol)
            rule = f"< {need_s}" if f in strict else f"<= tol = {need_s}"
            return False, (f"not certified feasible: the largest LMI eigenvalue of block "
                           f"{worst} passes in floating point, but it is proven only "
                           f"below {v_s} (the rounding of the block and of its "
                           f"eigenvalue added){quoted}; feasibility needs {rule}")
    return True, ""


class Primal(NamedTuple):
    """What :func:`primal` finds of a point: the margins, the verdict rule's answer, the
    gains."""

    block_margins: dict
    family_margins: dict
    feasible: bool
    margin: float
    message: str
    #: ``(K, L, P)`` recovered from the point, or None if the slack matrix is singular
    gains: tuple | None
    #: the largest eigenvalue over the strict families of the normalised blocks (what
    #: the acceptance rule compares; ``margin`` is that of the blocks as given)
    relative_margin: float = float("nan")
    #: every normalised block's largest eigenvalue, by label (the rule's numbers)
    relative_block_margins: dict | None = None


def primal(method: _methods.Method, values: dict, data: dict, r: int, n: int, m: int, *,
           margin_tol: float, tol: float, status: str | None = None,
           coefficients: Coefficients | None = None,
           shifts: np.ndarray | None = None) -> Primal:
    """The feasible half of a verdict: the blocks at ``values`` (:func:`family_margins`,
    normalised by ``shifts`` as for the solve) under the acceptance rule
    (:func:`accept`), and the gains recovered from them; a singular slack matrix (no
    gains) is not feasible, however negative the blocks."""
    x = None
    scale = 1.0
    if not method.local:  # homogeneous blocks: the margin is compared at |x| <= 1
        x = decision_vector(values, method.variables(r, n, m))
        scale = max(1.0, float(np.abs(x).max())) if x.size else 1.0
    found = family_margins(method, values, data, r, n, m, coefficients, x, shifts)
    ok, relative, message = accept(method, found.blocks, found.families,
                                   margin_tol=margin_tol, tol=tol, status=status,
                                   scale=scale, bounds=found.bounds)
    blocks, families = found.as_given  # reported as given; the rule compared the above
    margin = max(families[f] for f in families if f in method.strict)
    try:
        gains = method.recover(values, r, n, m)
    except np.linalg.LinAlgError:
        gains = None
        ok, message = False, ("the returned slack matrix is singular: no gains can be "
                              "recovered")
    return Primal(blocks, families, ok, margin, message, gains, relative, found.blocks)


# -- the Farkas certificate -------------------------------------------------------------

def _undecided(message: str, **numbers: Any) -> FarkasCertificate:
    return FarkasCertificate(certified=False, message=message, **numbers)


def _up(x: float, k: int = 4) -> float:
    """An upper bound of the exact number ``y`` whose floating-point evaluation is ``x``,
    when that evaluation has a relative error of at most ``gamma(k)`` (a sum or norm of
    ``k`` or fewer nonnegative terms, a product or quotient of such numbers, of either
    sign): ``x (1 + gamma(k + 2))`` for ``x >= 0``, ``x (1 - gamma(k + 2))`` for
    ``x < 0`` (towards ``+inf`` for both signs), then to the next float above. A
    difference has no such relative bound (cancellation): ``_sub_up`` rounds those.
    """
    g = gamma(k + 2)
    x = float(x)
    return math.nextafter(x * (1.0 + g) if x >= 0 else x * (1.0 - g), math.inf)


def _add_up(a: float, b: float) -> float:
    """``a + b`` rounded upward (round to nearest is within half a unit of the last
    place, so the next float above is above the exact sum)."""
    return math.nextafter(float(a) + float(b), math.inf)


def _sub_up(a: float, b: float) -> float:
    """``a - b`` rounded upward."""
    return math.nextafter(float(a) - float(b), math.inf)


def _sub_down(a: float, b: float) -> float:
    """``a - b`` rounded downward."""
    return math.nextafter(float(a) - float(b), -math.inf)


#: Below this largest entry no square in :func:`_norm_up` can overflow.
_NO_OVERFLOW = 1e150


def _norm_up(v: np.ndarray, w: np.ndarray | None = None) -> float:
    """An upper bound of ``sqrt(sum_i w_i v_i^2)`` for ``v >= 0`` and weights
    ``0 <= w <= 2`` (1 if omitted): each square that may underflow is covered by
    ``eta``, and ``v`` is scaled by its largest entry if a square could overflow
    (``sqrt`` and the sum's rounding by ``_up``)."""
    v = np.asarray(v, dtype=float).ravel()
    scale = float(v.max(initial=0.0))
    if not scale > 0:
        return 0.0
    if scale > _NO_OVERFLOW:
        v = v / scale  # <= 1; each within u of its value, or eta / 2 below normal
    else:
        scale = 1.0
    sq = float(v @ v if w is None else (np.asarray(w, dtype=float).ravel() * v) @ v)
    sq = _up(sq, v.size + 2) + 8 * v.size * _ETA
    return _up(scale * _up(math.sqrt(sq), 4), 2)


def _smat_stack(rows: np.ndarray, s: int, weighted: bool = True) -> np.ndarray:
    """The symmetric ``s x s`` matrices whose ``svec`` (or, ``weighted=False``, whose
    upper-triangle entries) are the rows of ``rows``."""
    ii, jj, w = svec_index(s)
    stack = np.empty((rows.shape[0], s, s))
    vals = rows / w if weighted else rows
    stack[:, ii, jj] = vals
    stack[:, jj, ii] = vals
    return stack


def _stacked(coef: Coefficients, duals: Any) -> tuple[np.ndarray | None, str]:
    """The multipliers as one ``svec`` vector in the rows of ``coef``, or a reason."""
    if isinstance(duals, np.ndarray) and duals.ndim == 1:  # already stacked svec
        if duals.shape != (coef.nrows,):
            return None, (f"the stacked multipliers have {duals.size} entries, expected "
                          f"{coef.nrows}")
        z = np.asarray(duals, dtype=float)
    else:
        nb = len(coef.sizes)
        if len(duals) != nb:
            return None, f"{len(duals)} dual multipliers for {nb} blocks"
        z = np.empty(coef.nrows)
        for s, (idx, rows) in coef.groups.items():
            ii, jj, w = svec_index(s)
            mats = []
            for k in idx:
                Z = duals[k]
                if Z is None:
                    return None, f"no dual multiplier for block {coef.labels[k]}"
                Z = np.asarray(Z, dtype=float)
                if Z.shape != (s, s):
                    return None, (f"the multiplier of block {coef.labels[k]} has shape "
                                  f"{Z.shape}, expected {(s, s)}")
                mats.append(Z)
            stack = np.stack(mats)
            z[rows] = 0.5 * (stack[:, ii, jj] + stack[:, jj, ii]) * w
    if not np.all(np.isfinite(z)):
        return None, "the dual multipliers hold NaN or infinite values"
    return z, ""


def _columns(M: Any, cols: np.ndarray) -> Any:
    return M[:, cols] if isinstance(M, np.ndarray) else M[:, cols].tocsc()


def _dense(M: Any) -> np.ndarray:
    return M if isinstance(M, np.ndarray) else M.toarray()


def _pairing(coef: Coefficients, zh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sum_k <Z_k, F_kj>`` for every coordinate ``j`` in floating point, and a proven
    bound of its distance to the exact value on the exact coefficients: the rounding of
    the products (``gamma(N) |H|' wt |z|``) plus the coefficients' own (``err' wt |z|``)."""
    wz = coef.wt * zh  # exact: the weights are 1 and 2
    r = np.asarray(coef.H.T @ wz).ravel()
    awz = np.abs(wz)
    rows = coef.nrows
    bound = (gamma(rows) * np.asarray(abs(coef.H).T @ awz).ravel()
             + np.asarray(coef.err.T @ awz).ravel())
    return r, bound * (1.0 + gamma(rows + 2)) + 4 * rows * _ETA  # _ETA: underflow


def _constant(coef: Coefficients, zh: np.ndarray) -> tuple[float, float]:
    """``sum_k <Z_k, F_k0>`` and a proven bound of its rounding, as :func:`_pairing`."""
    wz = coef.wt * zh
    c = float(coef.h0 @ wz)
    bound = gamma(coef.nrows) * float(np.abs(coef.h0) @ np.abs(wz)) \
        + float(coef.err0 @ np.abs(wz))
    return c, _add_up(_up(bound, coef.nrows), _up(abs(c) * gamma(coef.nrows), 1))


def _smallest_singular(H: Any, wt: np.ndarray, err: Any,
                       gram: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """A proven lower bound of the smallest singular value of the exact map
    ``Z -> (<Z, F_j>)_j`` over the columns of ``H`` (0 if none is proven).

    In svec coordinates the map is ``D^(1/2) H`` (``D`` the weights 1 and 2), so its
    Gram matrix ``H' D H`` is formed with exact weights. Rump's test on
    ``G - (s^2 + g) I``, ``g`` bounding the rounding of ``G`` in the spectral norm (the
    largest row sum of ``gamma(N + 1) |H|' D |H|``, a symmetric nonnegative matrix),
    proves ``sigma_min(D^(1/2) H) >= s``; the coefficients' rounding moves it by at most
    ``||D^(1/2) err||_F``. ``gram`` is ``(G, eigenvalues of G)`` when the caller has
    them (:func:`_gram_eig`; the eigenvalues only suggest ``s``, the Cholesky test
    proves it).
    """
    if H.shape[1] == 0:
        return float("inf")
    G, lam = gram if gram is not None else (None, None)
    if G is None:
        G = _gram(H, wt)
        lam = np.linalg.eigvalsh(G)
    aH = abs(H)
    rows = np.asarray(aH.T @ (wt * np.asarray(aH @ np.ones(H.shape[1])).ravel())).ravel()
    g = _up(gamma(H.shape[0] + 1) * float(rows.max()), H.shape[0] + H.shape[1])
    if sparse.issparse(err):
        err = sparse.csr_matrix(err)
        e = _norm_up(err.data, wt[np.repeat(np.arange(err.shape[0]), np.diff(err.indptr))])
    else:
        e = _norm_up(err, np.repeat(wt, err.shape[1]))
    s2 = 0.5 * float(lam[0]) - g
    if not s2 > 0:
        return 0.0
    if not all_positive_definite(G[None], _add_up(s2, g)):
        return 0.0
    return max(_sub_down(float(np.sqrt(s2)) * (1 - 4 * _U), e), 0.0)


def _gram(H: Any, wt: np.ndarray) -> np.ndarray:
    """``H' diag(wt) H`` as a dense array (from a sparse product when ``H`` is sparse)."""
    if sparse.issparse(H):
        return np.asarray((H.T @ sparse.csr_matrix(H.multiply(wt[:, None]))).toarray())
    return H.T @ (wt[:, None] * H)


def _gram_eig(B: Any, wt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(G, lam, vec)``: the Gram matrix ``B' diag(wt) B`` and its eigen-decomposition
    (shared by :func:`_projector` and :func:`_smallest_singular` on the same columns)."""
    G = _gram(B, wt)
    lam, vec = np.linalg.eigh(G)
    return G, lam, vec


def _projector(coef: Coefficients, cols: np.ndarray,
               parts: tuple | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """A least-squares move of multiplier entries towards ``sum_k <Z_k, F_kj> = 0`` on
    the columns ``cols`` (no rank decision is proven here: a suggestion only, which the
    proofs then check). ``parts`` is ``(B, (G, lam, vec))`` for those columns when the
    caller has them."""
    if not cols.size:
        return lambda zh: zh
    B, (_, lam, vec) = parts if parts is not None else (
        _columns(coef.H, cols), _gram_eig(_columns(coef.H, cols), coef.wt))
    sw = np.sqrt(coef.wt)  # the map in svec coordinates is sw H (up to the float of sqrt 2)
    keep = lam > RANK_CUT ** 2 * max(lam[-1], 0.0)
    vk, lk = vec[:, keep], lam[keep]

    def project(zh: np.ndarray) -> np.ndarray:
        y = sw * zh
        corr = vk @ ((vk.T @ np.asarray(B.T @ (sw * y)).ravel()) / lk)
        return (y - sw * np.asarray(B @ corr).ravel()) / sw
    return project


def _used(coef: Coefficients) -> np.ndarray:
    """The decision coordinates some block depends on."""
    return np.flatnonzero(np.asarray(abs(coef.Habs).sum(axis=0)).ravel() > 0)


def _equations(coef: Coefficients, redundant: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(used, cols)``: the coordinates some block depends on, and those of them whose
    equations an exact certificate must satisfy (the ``redundant`` ones left out)."""
    used = _used(coef)
    return used, (np.setdiff1d(used, redundant, assume_unique=True) if redundant.size
                  else used)


def _clip(coef: Coefficients, zh: np.ndarray) -> np.ndarray:
    """Every block's multiplier with its negative eigenvalues set to zero."""
    out = zh.copy()
    for s, (_, rows) in coef.groups.items():
        lam, V = np.linalg.eigh(_smat_stack(zh[rows], s, weighted=False))
        Z = (V * np.maximum(lam, 0.0)[:, None, :]) @ np.swapaxes(V, 1, 2)
        ii, jj, _ = svec_index(s)
        out[rows] = Z[:, ii, jj]
    return out


def _alternate(coef: Coefficients, zh: np.ndarray, project: Callable,
               rounds: int = ALTERNATE_ROUNDS) -> np.ndarray:
    """Alternating projections between the equations and the semidefinite cone (a
    suggestion for the bounded certificate; it proves nothing by itself)."""
    w = zh
    for _ in range(rounds):
        w = _clip(coef, project(w))
    return w


def _exact(coef: Coefficients, zh: np.ndarray, redundant: np.ndarray,
           ) -> tuple[bool, dict, str]:
    """The exact certificate (see the module notes) from the multiplier entries ``zh``."""
    used, cols = _equations(coef, redundant)
    B = _columns(coef.H, cols)
    gram = _gram_eig(B, coef.wt) if cols.size else None
    zp = _projector(coef, cols, (B, gram) if cols.size else None)(zh)
    total = float((coef.wt * zp)[coef.diag].sum())
    if not total > 0:
        return False, {}, "the projected multipliers have no positive trace"
    zp = zp / total
    numbers: dict[str, Any] = {"dependencies": int(len(used) - len(cols))}
    r, rb = _pairing(coef, zp)
    rho = _add_up(_norm_up(np.abs(r[cols])), _norm_up(rb[cols]))
    numbers["residual"] = float(np.linalg.norm(r[cols]))
    s_min = _smallest_singular(B, coef.wt, _columns(coef.err, cols),
                               gram[:2] if gram is not None else None)
    numbers["sigma_min"] = s_min
    if not s_min > 0:
        return False, numbers, ("the smallest singular value of the coefficient map is "
                                "not proven positive (a near-dependency)")
    delta = rho / s_min * (1 + 8 * _U)
    numbers["delta"] = delta
    min_eig, proven = np.inf, True
    mults: list[Any] = [None] * len(coef.sizes)
    for s, (idx, rows) in coef.groups.items():
        stack = _smat_stack(zp[rows], s, weighted=False)
        min_eig = min(min_eig, float(np.linalg.eigvalsh(stack)[:, 0].min()))
        proven = proven and all_positive_definite(stack, delta)
        for k, Z in zip(idx, stack, strict=True):
            mults[k] = Z
    numbers["min_eig"] = min_eig
    if not proven:
        eig_s, delta_s = comparable(min_eig, delta)
        return False, numbers, (f"a multiplier is not proven positive definite (smallest "
                                f"eigenvalue {eig_s}, needed above {delta_s} "
                                f"plus rounding)")
    if bool(coef.habs0.any()):
        c, cb = _constant(coef, zp)
        # ||h0_exact||_F <= || |h0| + err0 ||_F (weights 1 and 2)
        h0n = _norm_up(_up(1.0, 1) * (np.abs(coef.h0) + coef.err0), coef.wt)
        lower = _sub_down(_sub_down(c, cb), _up(delta * h0n, 1))
        numbers["constant"] = lower
        if lower < 0:
            return False, numbers, "the constant terms are not proven nonnegative"
    numbers["multipliers"] = tuple(zip(coef.labels, mults, strict=True))
    return True, numbers, ""


def _bounded(coef: Coefficients, zh: np.ndarray) -> tuple[float, tuple]:
    """The bounded certificate's ``eps`` from the multiplier entries ``zh`` (inf if none).

    Every ``Z_k`` is shifted by a multiple of ``I`` until Rump's test proves it positive
    definite (so the float matrices used are the certificate, exactly); then, for every
    ``x`` with ``|x_j| <= 1`` and strict blocks ``<= -m I``, non-strict ``<= 0``:
    ``-m T >= sum_k <Z_k, F_k(x)> >= c0 - sum_j |r_j|``, hence
    ``m <= (sum_j |r_j| - c0) / T`` (``T`` the strict blocks' total trace), each term
    bounded with its rounding.
    """
    size = float(np.abs(zh[coef.diag]).sum())
    if not (np.isfinite(size) and size > 1e-150):
        return float("inf"), ()
    zh = zh / size  # normal scale: no product below underflows
    stacks, shifted = {}, np.empty_like(zh)
    for s, (idx, rows) in coef.groups.items():
        Z = _smat_stack(zh[rows], s, weighted=False)
        lam = np.linalg.eigvalsh(Z)[:, 0]
        top = np.abs(np.diagonal(Z, axis1=1, axis2=2)).max(axis=1)
        shift = np.maximum(-lam, 0.0) * (1 + 1e-6) + rump_shift(Z) * 2 + 1e-15 * top
        for _ in range(3):
            Zs = Z + shift[:, None, None] * np.eye(s)
            if all_positive_definite(Zs, 0.0):
                break
            shift = 2 * shift + 1e-15 * top + _ETA
        else:
            return float("inf"), ()
        ii, jj, _ = svec_index(s)
        shifted[rows] = Zs[:, ii, jj]
        stacks[s] = Zs
    # T, the strict blocks' exact trace (a sum of positive floats), from below and above
    trace = float((coef.wt * shifted)[coef.diag & np.repeat(coef.strict,
                                                            np.diff(coef.offsets))].sum())
    T_low = math.nextafter(trace * (1 - gamma(coef.nrows + 1)), -math.inf)
    T_high = _up(trace, coef.nrows)
    if not T_low > 0:
        return float("inf"), ()
    r, rb = _pairing(coef, shifted)
    total = _up(float(np.abs(r).sum() + rb.sum()), 2 * len(r))
    if bool(coef.habs0.any()):
        c, cb = _constant(coef, shifted)
        total = _sub_up(total, _sub_down(c, cb))  # sum |r_j| - c0, from above
    mults: list[Any] = [None] * len(coef.sizes)
    for s, (idx, _) in coef.groups.items():
        for k, Z in zip(idx, stacks[s], strict=True):
            mults[k] = Z / trace
    # eps = total / T from above: a smaller T for a positive total, a larger one for a
    # negative total (the blocks with constant terms)
    return _up(total / (T_low if total >= 0 else T_high), 1), \
        tuple(zip(coef.labels, mults, strict=True))


def farkas(coef: Coefficients, duals: Any, *, redundant: Any = (),
           margin_tol: float = 1e-9) -> FarkasCertificate:
    """Try to prove the blocks infeasible from dual multipliers (see the module notes).

    Parameters
    ----------
    coef : Coefficients
        The blocks as affine functions of the decision coordinates.
    duals : list of (s_k, s_k) array_like, (N,) ndarray, or None
        One multiplier per block, in the order of ``coef`` (a solver's dual values of
        the block constraints ``F_k(x) <= t I``), or their ``svec`` stacked in the rows
        of ``coef`` (as in Clarabel's dual vector); ``None`` when the solver gave none.
    redundant : sequence of int, optional
        Decision coordinates whose equations follow from the others by exact algebra
        (``exact_dependencies``); the exact certificate leaves them out.
    margin_tol : float, optional
        The feasible half's acceptance margin: a bounded certificate is certified
        (the verdict *no_margin*) only with ``eps <= margin_tol`` and homogeneous
        blocks.

    Returns
    -------
    FarkasCertificate
        ``certified`` True only if the check proves infeasibility (``kind``
        ``"exact"``) or that no point has the acceptance margin (``"bounded"``); otherwise the message says why not, and ``eps``
        still holds the bounded certificate's bound when one was formed. Never raises
        on bad multipliers (missing, NaN, wrong shapes).
    """
    if duals is None:
        return _undecided("no dual multipliers were returned")
    z, why = _stacked(coef, duals)
    if z is None:
        return _undecided(why)
    nb = len(coef.sizes)
    zh = z / coef.w  # the multipliers' entries (the solver's svec has float sqrt 2)
    traces = np.add.reduceat(np.where(coef.diag, zh, 0.0), coef.offsets[:-1])
    if not np.any(traces > 0) or traces.sum() <= 0:
        return _undecided("the dual multipliers are zero or not positive semidefinite")
    redundant = np.asarray(redundant, dtype=int).reshape(-1)
    if not coef.strict.any():
        return _undecided("every block is non-strict: a Farkas certificate needs a "
                          "strict one")
    ok, numbers, why = _exact(coef, zh, redundant)
    if ok:
        return FarkasCertificate(certified=True, blocks=nb, kind="exact",
                                 proof=ROUNDING, **numbers)
    reduced = _reduced(coef, zh)
    if reduced is not None:
        rcoef, rzh, bases = reduced
        ok2, numbers2, _ = _exact(rcoef, rzh, redundant)
        if ok2 and rcoef.strict.any():
            # the certificate in the blocks' own coordinates: Z_k = V_k W_k V_k'
            by_label = dict(numbers2.pop("multipliers"))
            mults = []
            for label, s in zip(coef.labels, coef.sizes, strict=True):
                entry = bases.get(label)
                mults.append((label, np.zeros((s, s)) if entry is None else
                              entry @ by_label[label] @ entry.T))
            numbers2["multipliers"] = tuple(mults)
            return FarkasCertificate(certified=True, blocks=len(bases), reduced=True,
                                     kind="exact", proof=ROUNDING, **numbers2)
    # where floats cannot decide: exact rational arithmetic, for exact coefficients
    used, cols = _equations(coef, redundant)
    ok3, numbers3, why3 = rational_farkas(coef, zh, cols)
    if ok3:
        numbers3["dependencies"] += int(used.size - cols.size)
        blocks = sum(bool(np.any(Z)) for _, Z in numbers3["multipliers"])
        return FarkasCertificate(certified=True, blocks=blocks, kind="exact",
                                 proof=RATIONAL, **numbers3)
    if coef.exact:
        why = f"{why}; exact rationals: {why3}"
    homogeneous = not bool(coef.habs0.any())
    # the bounded certificate from the best of a few suggestions; a reduced one holds for
    # the original blocks with eps / lambda_min(V_k' V_k) (F <= -m I gives
    # V' F V <= -m V' V), the bases' Gram matrices bounded with their rounding
    project = _projector(coef, used)
    eps, mults, from_reduced = float("inf"), (), False
    for cand in (zh, project(zh), _alternate(coef, zh, project)):
        e, mu = _bounded(coef, cand)
        if e < eps:
            eps, mults = e, mu
    if reduced is not None:
        rproject = _projector(rcoef, _used(rcoef))
        e, mu = _bounded(rcoef, rproject(rzh))
        # F <= -m I gives V' F V <= -m V' V: below lambda_min(V' V) m for m >= 0, below
        # lambda_max(V' V) m for m < 0 (then e < 0)
        shrink = (min(_gram_bounds(V)[0] for V in bases.values()) if e >= 0 else
                  max(_gram_bounds(V)[1] for V in bases.values()))
        if shrink > 0 and e / shrink < eps:
            eps, from_reduced = _up(e / shrink, 1), True
            mults = tuple((label, np.zeros((s, s)) if label not in bases else
                           bases[label] @ dict(mu)[label] @ bases[label].T)
                          for label, s in zip(coef.labels, coef.sizes, strict=True))
    numbers["eps"] = eps
    if homogeneous and eps <= margin_tol:
        return FarkasCertificate(certified=True, blocks=len(bases) if from_reduced else nb,
                                 kind="bounded", proof=ROUNDING, eps=eps,
                                 reduced=from_reduced,
                                 dependencies=numbers.get("dependencies", 0),
                                 multipliers=mults)
    if np.isfinite(eps):
        eps_s, tol_s = comparable(eps, margin_tol)
        why = (f"{why}; the bounded certificate proves only eps = {eps_s}"
               + ("" if homogeneous else " (in the box: the blocks have constant terms)")
               + f", not at most {tol_s}")
    return FarkasCertificate(certified=False, message=why, blocks=nb, **numbers)


def _reduced(coef: Coefficients, zh: np.ndarray) -> tuple | None:
    """The blocks restricted to the range of their multipliers (facial reduction).

    At an optimum where the multipliers are singular (a unique, low-rank dual solution)
    no ``Z_k`` can be proven positive definite. Its significant eigenvectors ``V_k``
    (eigenvalues above :data:`RANK_CUT_DUAL` times the largest of all blocks; the float
    matrices ``V_k`` are exact data of the reduced system) give the reduced blocks
    ``V_k' F_k(x) V_k``, which every solution of the original blocks satisfies too (a
    congruence by a matrix of full column rank keeps a negative definite matrix negative
    definite): an exact certificate of the reduced blocks, with multipliers ``W_k > 0``,
    proves the original ones infeasible. The reduced coefficients are computed on
    ``Affine`` (``tsfuzzy._coefficients``) matrices, so they carry their rounding bound.
    Blocks without a significant eigenvalue are left out (multiplier zero).
    """
    eig = {s: np.linalg.eigh(_smat_stack(zh[rows], s, weighted=False))
           for s, (_, rows) in coef.groups.items()}
    top = max(float(lam.max()) for lam, _ in eig.values())
    if not top > 0:
        return None
    tensors, strict, labels, duals, bases, bounds = [], [], [], [], {}, []
    for s, (idx, rows) in coef.groups.items():
        lam, vec = eig[s]
        ii, jj, _ = svec_index(s)
        for pos, k in enumerate(idx):
            keep = lam[pos] > RANK_CUT_DUAL * top
            if not keep.any():
                continue
            V = vec[pos][:, keep]
            c = np.zeros((coef.nx + 1, s, s))
            a = np.zeros((coef.nx + 1, s, s))
            c[0][ii, jj] = coef.h0[rows[pos]]
            a[0][ii, jj] = coef.habs0[rows[pos]]
            c[1:, ii, jj] = _dense(coef.H[rows[pos]]).T
            a[1:, ii, jj] = _dense(coef.Habs[rows[pos]]).T
            c[:, jj, ii] = c[:, ii, jj]
            a[:, jj, ii] = a[:, ii, jj]
            G = V.T @ Affine(c, a, coef.depth) @ V
            tensors.append(G.c)
            bounds.append((G.a, G.d))
            strict.append(coef.strict[k])
            labels.append(coef.labels[k])
            duals.append(np.diag(lam[pos][keep]))
            bases[coef.labels[k]] = V
    if not tensors or len(tensors) == len(coef.sizes) and all(
            t.shape[1] == s for t, s in zip(tensors, coef.sizes, strict=True)):
        return None  # nothing to reduce
    rcoef = Coefficients(tensors, strict, labels, bounds)
    rz, _ = _stacked(rcoef, duals)
    if rz is None:  # pragma: no cover - the reduced multipliers are diagonal and finite
        return None
    return rcoef, rz / rcoef.w, bases


def _gram_bounds(V: np.ndarray) -> tuple[float, float]:
    """Proven bounds ``(low, high)`` of the eigenvalues of ``V' V`` for a float matrix
    ``V`` with nearly orthonormal columns: ``1 -+ (||fl(V' V) - I||_F`` plus the rounding
    of the product), rounded outward."""
    G = V.T @ V
    off = _up(float(np.linalg.norm(G - np.eye(G.shape[0]))), G.size)
    rounding = _up(gamma(V.shape[0]) * float((np.abs(V).T @ np.abs(V)).sum()), G.size)
    spread = _add_up(off, rounding)
    return _sub_down(1.0, spread), _add_up(1.0, spread)


def exact_dependencies(method: _methods.Method, data: dict, r: int, n: int,
                       m: int) -> np.ndarray:
    """The decision coordinates whose equations the others imply, by exact algebra.

    Theorem 2 with ``L`` reads its ``U_k`` only through ``sum_k v_k U_k`` at every
    derivative vertex ``v``. When every vertex sums to exactly zero (checked in exact
    arithmetic: ``math.fsum`` rounds correctly, so it is 0 only for an exact 0), a
    matrix added to every ``U_k`` changes no block: the column of each entry of
    ``U_r`` is minus the sum of the same entry's columns of ``U_1 .. U_{r-1}``, and a
    multiplier orthogonal to those is orthogonal to it. Those ``m n`` coordinates are
    returned; none for the other methods, when a vertex does not sum to zero, or when
    a gain bound on ``L`` (``tsfuzzy.specs``) poses a block on each ``U_k``.
    """
    specs = method.variables(r, n, m)
    if "U" not in {s.name for s in specs} or "kL_inv" in data:
        # a bound on every ||L_k|| (tsfuzzy.specs) reads each U_k itself
        return np.zeros(0, dtype=int)
    weights = data.get("weights")
    rows = weights["v"] if weights is not None else data.get("vertices")
    if rows is None or any(math.fsum(map(float, np.ravel(v))) != 0.0 for v in rows):
        return np.zeros(0, dtype=int)
    offsets, _ = variable_layout(specs)
    last = [k for k, spec in enumerate(specs) if spec.name == "U"][-1]
    o, size = offsets[last]
    return np.arange(o, o + size)


def infeasible_message(cert: FarkasCertificate) -> str:
    """What a certified infeasibility proves, in the words of its kind."""
    if cert.kind == "bounded":
        return (f"certified no margin (bounded certificate): no decision variables x "
                f"make every strict block <= -eps ||x||_inf I, eps = {cert.eps:.1e} "
                f"(at most the acceptance margin feasibility needs; see "
                f"infeasibility)")
    if cert.proof == RATIONAL:
        return ("certified infeasible (exact certificate, in exact rationals): the "
                "solver's multipliers, moved onto the exact null space of the equations "
                "of a Farkas certificate, are proven positive semidefinite by exact "
                "elimination, so no decision variables satisfy the blocks (see "
                "infeasibility)")
    return ("certified infeasible (exact certificate): the solver's multipliers, moved "
            "onto the equations of a Farkas certificate, are proven positive definite, so "
            "no decision variables satisfy the blocks (see infeasibility)")
