"""The exact rational Farkas certificate (issue 39): where floats cannot decide because
the coefficient map is singular, exact arithmetic on the given floats does.

* Planted infeasible systems with more decision coordinates than multiplier entries
  (no floating-point certificate can exist: the map is not injective) end *infeasible*
  with ``proof == "exact rationals"``, under exact power-of-two scalings too.
* The exact test of semidefiniteness and the exactness flag of the coefficients.
* Systems with no rational certificate (a rank-one irrational multiplier) and exactly
  singular strict LMIs are never called feasible.
"""

from __future__ import annotations

from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
from flint import fmpq
from test_scaling import certify, planted_infeasible
from test_solve import formulation, random_model

import tsfuzzy as tsf
from tsfuzzy._coefficients import Coefficients
from tsfuzzy._rational import positive_semidefinite
from tsfuzzy.results import FEASIBLE, INFEASIBLE, NO_MARGIN


def overdetermined(seed: int) -> list:
    """Planted infeasible blocks (exact multiplier Z_k = I) with N > sum s_k(s_k+1)/2."""
    rng = np.random.default_rng(seed)
    nblocks, s = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    entries = nblocks * s * (s + 1) // 2
    return planted_infeasible(rng, nblocks, s, entries + int(rng.integers(1, 8)))


@pytest.mark.parametrize("seed", range(4))
def test_overdetermined_planted_systems_are_proven_infeasible_exactly(seed):
    blocks = overdetermined(seed)
    nblocks = len(blocks)
    rng = np.random.default_rng(100 + seed)
    for scales in ([0] * nblocks, [-40] * nblocks, [40] * nblocks,
                   [int(e) for e in rng.integers(-40, 41, size=nblocks)]):
        v = certify(blocks, scales)
        cert = v.infeasibility
        assert v.verdict == INFEASIBLE, cert.message
        assert cert.kind == "exact" and cert.proof == "exact rationals"
        assert "in exact rationals" in v.message
        assert cert.dependencies >= 0 and len(cert.multipliers) == nblocks


def test_the_float_certificate_cannot_decide_them():
    """Without the exact path the same systems are only *no_margin*: the float map has
    more columns than rows, so its smallest singular value is not positive."""
    blocks = overdetermined(0)
    N = blocks[0].shape[0]
    x = cp.Variable(N, name="x")
    lmis = [sum(F[j] * x[j] for j in range(N)) for F in blocks]
    from tsfuzzy import _certify

    saved = _certify.rational_farkas
    try:
        _certify.rational_farkas = lambda coef, zh, cols: (False, {}, "switched off")
        assert tsf.certify_lmis(lmis).verdict == NO_MARGIN
    finally:
        _certify.rational_farkas = saved
    assert tsf.certify_lmis(lmis).verdict == INFEASIBLE


def _exact_psd(M: np.ndarray) -> bool:
    """Sylvester's criterion on every principal minor, in Fractions (independent)."""
    from itertools import combinations

    n = M.shape[0]
    F = [[Fraction(float(M[i, j])) for j in range(n)] for i in range(n)]

    def det(rows):
        A = [[F[i][j] for j in rows] for i in rows]
        d = Fraction(1)
        for p in range(len(A)):
            piv = next((r for r in range(p, len(A)) if A[r][p] != 0), None)
            if piv is None:
                return Fraction(0)
            if piv != p:
                A[p], A[piv] = A[piv], A[p]
                d = -d
            d *= A[p][p]
            for r in range(p + 1, len(A)):
                f = A[r][p] / A[p][p]
                for c in range(p, len(A)):
                    A[r][c] -= f * A[p][c]
        return d
    return all(det(rows) >= 0 for k in range(1, n + 1) for rows in combinations(range(n), k))


@pytest.mark.parametrize("seed", range(30))
def test_the_exact_semidefiniteness_test_agrees_with_sylvester(seed):
    rng = np.random.default_rng(seed)
    s = int(rng.integers(1, 5))
    G = rng.integers(-2, 3, size=(s, int(rng.integers(1, s + 1)))).astype(float)
    M = G @ G.T
    if seed % 3 == 1:
        M[0, 0] -= 1.0  # often indefinite
    if seed % 3 == 2 and s > 1:
        M[0, :] = M[:, 0] = 0.0
        M[0, 1] = M[1, 0] = 1.0  # zero pivot with a nonzero row: not semidefinite
    upper = [[fmpq(*float(M[i, j]).as_integer_ratio()) for j in range(s)]
             for i in range(s)]
    assert positive_semidefinite(upper) == _exact_psd(M)


def test_coefficients_know_whether_they_are_exact():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    P = cp.Variable((2, 2), symmetric=True, name="P")
    from tsfuzzy._solve.expressions import lmi_system

    coef = lmi_system([A.T @ P + P @ A, -P]).coefficients
    assert coef.exact
    assert coef.scaled(np.full(coef.nrows, 3)).exact
    # a non-symmetric tensor: its symmetric part is formed by a rounding
    tensors = [np.array([[[0.0, 0.0], [0.0, 0.0]], [[1.0, 1.0], [0.1, 1.0]]])]
    assert not Coefficients(tensors, [True]).exact
    form = formulation("global", random_model(np.random.default_rng(1), 2, 2, 1))
    assert not Coefficients.of_method(form.method, form.data, 2, 2, 1).exact


def test_a_rank_one_irrational_multiplier_stays_no_margin():
    """A X + X A' < 0, X > 0 with A unstable: every multiplier is rank one along A's
    unstable left eigenvector (irrational here), so no rational certificate exists."""
    A = np.array([[0.3, 1.0], [0.7, -2.0]])
    X = cp.Variable((2, 2), symmetric=True, name="X")
    v = tsf.certify_lmis([A @ X + X @ A.T, -X])
    assert v.verdict == NO_MARGIN
    assert "exact rationals" in v.infeasibility.message or v.infeasibility.certified


def test_exactly_singular_strict_lmis_are_never_feasible():
    rng = np.random.default_rng(3)
    seen = []
    for _ in range(12):
        B = rng.integers(-3, 4, size=(6, 5)).astype(float)
        x = cp.Variable(name="x")
        seen.append(tsf.certify_lmis([x * np.ldexp(B @ B.T, 30)]).verdict)
    assert FEASIBLE not in seen


def test_the_rounded_lyapunov_system_is_feasible_so_never_infeasible():
    """cvxpy writes the coefficient 0.3 + (-2) of A X + X A' as fl(-1.7), 5.6e-17 away;
    the system with that coefficient, which certify_lmis certifies, has an exact
    rational solution (near u u', u the stable right eigenvector), while the exact
    Lyapunov system has none. So *infeasible* would be false there."""
    A = np.array([[0.3, 1.0], [0.7, -2.0]])
    lam, V = np.linalg.eig(A)
    u = [Fraction(float(x)) for x in V[:, np.argmin(lam)]]
    e = Fraction(1, 2**56)
    X00, X01, X11 = u[0] ** 2 + e, u[0] * u[1] - e, u[1] ** 2 + e

    def negative_definite(c01):
        b00 = Fraction(0.6) * X00 + 2 * X01
        b01 = Fraction(0.7) * X00 + c01 * X01 + X11
        b11 = Fraction(1.4) * X01 - 4 * X11
        return b00 < 0 and b00 * b11 - b01 * b01 > 0

    assert X00 > 0 and X00 * X11 - X01 * X01 > 0
    assert negative_definite(Fraction(0.3 + -2.0))  # the rounded system: feasible
    assert not negative_definite(Fraction(0.3) + Fraction(-2.0))  # the exact one: not
    X = cp.Variable((2, 2), symmetric=True, name="X")
    assert tsf.certify_lmis([A @ X + X @ A.T, -X]).verdict != INFEASIBLE
