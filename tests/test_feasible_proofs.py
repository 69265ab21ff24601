"""A feasible verdict is a proof (issue 39, "an infeasible system is called feasible"):
the acceptance rule compares proven upper bounds of the exact blocks' largest
eigenvalues with its thresholds, never the float eigenvalues alone.

The bounds are checked here in exact rational arithmetic: ``mu I - F`` is positive
definite (an exact LDL' with positive pivots) for the exact block ``F`` on the given
floats. Exactly singular strict LMIs (``x M < 0`` with ``M = 2^30 B B'``, ``B`` an
integer 6 x 5 matrix, so ``v' M v = 0`` for an integer ``v``) are never feasible, and the
Lyapunov example and the paper's small designs stay feasible."""

from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _certify, _coefficients, lmis
from tsfuzzy import methods as _methods
from tsfuzzy.paper import examples

MARGIN_TOL = 1e-9


def exact(M):
    """A float or object array as an array of Fractions."""
    return np.vectorize(lambda v: v if isinstance(v, Fraction) else Fraction(float(v)),
                        otypes=[object])(np.asarray(M, dtype=object))


def positive_definite(M):
    """Exact test: every pivot of the LDL' (no pivoting) of a rational matrix is > 0."""
    A = [[Fraction(v) for v in row] for row in M]
    n = len(A)
    for k in range(n):
        if A[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = A[i][k] / A[k][k]
            for j in range(k, n):
                A[i][j] -= f * A[k][j]
    return True


def singular_matrix(rng):
    """``2^30 B B'`` for an integer 6 x 5 ``B``: exactly singular, positive semidefinite."""
    B = rng.integers(-9, 10, size=(6, 5)).astype(float)
    return 2.0 ** 30 * (B @ B.T)


# -- the case: x M < 0 with M exactly singular -------------------------------------

def test_exactly_singular_strict_lmi_is_never_feasible():
    """``certify_lmis([x M])``: for every x, ``x M`` has the eigenvalue 0 exactly, so no
    draw may end feasible (before the fix, 5 of these 30 did)."""
    verdicts = []
    for seed in range(30):
        M = singular_matrix(np.random.default_rng(seed))
        x = cp.Variable(name="x")
        verdicts.append(tsf.certify_lmis([x * M]).verdict)
    assert "feasible" not in verdicts, verdicts
    assert set(verdicts) <= {"undecided", "infeasible", "no_margin"}


@pytest.mark.parametrize("seed", range(30))
def test_singular_block_bound_is_above_its_zero_eigenvalue(seed):
    """As a 1-coordinate system of coefficients: at any ``x < 0`` the exact largest
    eigenvalue of ``x M`` is 0, so the proven bound is positive, while the float
    eigenvalue (what the rule compared before) is often negative."""
    rng = np.random.default_rng(seed)
    M = singular_matrix(rng)
    coef = _coefficients.Coefficients([np.stack([np.zeros((6, 6)), M])], [True])
    for x in -(10.0 ** rng.uniform(-6, 3, size=5)):
        top, bound = coef.eigenvalue_bounds(np.array([x]))
        assert bound[0] > 0, (x, top, bound)
        assert coef.top_eigenvalues(np.array([x]))[0] == bound[0]
        assert bound[0] - top[0] < 1e-13 * abs(x) * np.abs(M).max()


def test_singular_block_of_a_design_is_not_feasible():
    """The same through a design's block functions (:func:`tsfuzzy._certify.primal`
    without coefficients): the quadratic PDC with ``A_1 = A_2 = -M / 2`` (``M = 2^30 B
    B'`` exactly singular), at ``X = I``, ``M_j = 0``: every ``N`` block is ``-M`` or
    ``-2 M``, whose largest eigenvalue is exactly 0 (before, 18 of these 30 points were
    feasible)."""
    method = _methods.get("quadratic")
    n, m = 6, 1
    feasible = []
    for seed in range(30):
        A = -0.5 * singular_matrix(np.random.default_rng(seed))
        data = {"A": [A, A], "B": [np.ones((n, m))] * 2}
        values = {"X": np.eye(n), "M": np.zeros((2, m, n))}
        found = _certify.primal(method, values, data, 2, n, m, margin_tol=MARGIN_TOL,
                                tol=0.0)
        feasible.append(found.feasible)
        bounds = _certify.family_margins(method, values, data, 2, n, m).block_bounds
        assert bounds["X>0"] < 0 and all(v > 0 for k, v in bounds.items() if k != "X>0")
    assert not any(feasible), feasible


# -- the bounds hold in exact arithmetic ---------------------------------------------------

@pytest.mark.parametrize("seed", range(25))
def test_coefficient_bounds_hold_exactly(seed):
    """Random float tensors (the system itself) and a random point: ``mu I - F(x)`` is
    exactly positive definite for the exact symmetric part ``F(x)``, and ``mu`` exceeds
    the float eigenvalue by the rounding only."""
    rng = np.random.default_rng(1000 + seed)
    nx = int(rng.integers(1, 6))
    sizes = rng.integers(1, 7, size=int(rng.integers(1, 4)))
    scale = 10.0 ** rng.uniform(-8, 8)
    tensors = []
    for s in sizes:
        c = rng.normal(size=(nx + 1, s, s)) * scale
        c[0] *= rng.integers(0, 2)  # homogeneous or not
        tensors.append(c)  # not symmetric: the symmetrisation rounds too
    coef = _coefficients.Coefficients(tensors, [True] * len(tensors))
    x = rng.normal(size=nx) * 10.0 ** rng.uniform(-3, 3)
    top, mu = coef.eigenvalue_bounds(x)
    xq = exact(x)
    for k, c in enumerate(tensors):
        cq = exact(c)
        F = cq[0] + sum(xq[j] * cq[1 + j] for j in range(nx))
        F = (F + F.T) / 2
        s = c.shape[1]
        assert positive_definite(exact(mu[k]) * np.eye(s, dtype=int) - F), (k, top, mu)
        size = float(np.abs(np.asarray(F, dtype=float)).sum())
        assert top[k] <= mu[k] <= top[k] + 1e-12 * size


@pytest.mark.parametrize("seed", range(15))
def test_block_function_bounds_hold_exactly(seed):
    """The quadratic PDC's blocks at random floats, evaluated on ``Rounded`` matrices:
    the entrywise bound holds against the blocks in exact arithmetic, and so does the
    proven eigenvalue bound."""
    rng = np.random.default_rng(2000 + seed)
    r, n, m = 2, int(rng.integers(2, 4)), 1
    A = [rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3) for _ in range(r)]
    B = [rng.normal(size=(n, m)) for _ in range(r)]
    G = rng.normal(size=(n, n))
    V = {"X": G @ G.T, "M": [rng.normal(size=(m, n)) for _ in range(r)]}
    rounded = lmis.quadratic_blocks(
        {"X": _coefficients.Rounded(V["X"]),
         "M": [_coefficients.Rounded(Mj) for Mj in V["M"]]}, A, B,
        _coefficients.rounded_bmat)
    exact_blocks = lmis.quadratic_blocks(
        {"X": exact(V["X"]), "M": [exact(Mj) for Mj in V["M"]]},
        [exact(a) for a in A], [exact(b) for b in B], np.block)
    floats, bounds = _certify.proven_margins(rounded)
    for (label, R), (_, F) in zip(rounded, exact_blocks, strict=True):
        # the bound with the computed absolute values (ERR_SAFETY covers their rounding)
        g = Fraction(_coefficients.gamma(R.d) * _coefficients.ERR_SAFETY)
        err = np.abs(exact(R.c) - F)
        assert np.all(err <= g * exact(R.a) + Fraction(R.b)), label
        Fs = (F + F.T) / 2
        mu = bounds[label]
        assert positive_definite(exact(mu) * np.eye(n, dtype=int) - Fs), label
        assert floats[label] <= mu


def test_eigenvalue_bounds_edge_cases():
    """Zero, non-finite and badly scaled matrices in one stack: each bound is its own
    (per matrix, so a tiny block beside a huge one stays tight)."""
    Y = np.zeros((4, 3, 3))
    Y[1] = np.diag([-1e8, -2e8, -3e8])
    Y[2] = np.diag([-1e-8, -2e-8, -3e-8])
    Y[3, 0, 0] = np.nan
    e = np.zeros(4)
    [(_, mu)] = _coefficients.eigenvalue_upper_bounds([Y], [e])
    assert 0 < mu[0] < 1e-300  # the zero matrix: 0 < mu, and tight
    assert -1e8 < mu[1] < -1e8 + 1e-4
    assert -1e-8 < mu[2] < -1e-8 + 1e-20
    assert np.isnan(mu[3])
    [(_, mu)] = _coefficients.eigenvalue_upper_bounds([Y[1:3]], [np.array([np.inf, 1.0])])
    assert mu[0] == np.inf and -1e-8 + 1.0 <= mu[1] < 1.0 + 1e-15


# -- the acceptance rule compares the bounds -----------------------------------------------

def test_accept_needs_the_proven_bound():
    """A block whose float eigenvalue passes but whose proven bound does not is not
    feasible, and the message says so."""
    method = _methods.get("quadratic")
    label = lmis.BlockLabel("X", (), "X>0")
    blocks, families = {label: -1.5e-9}, {"quadratic": -1.5e-9}
    ok, margin, message = _certify.accept(method, blocks, families, margin_tol=MARGIN_TOL,
                                          tol=0.0)
    assert ok and margin == -1.5e-9
    ok, margin, message = _certify.accept(
        method, blocks, families, margin_tol=MARGIN_TOL, tol=0.0,
        bounds=({label: -0.5e-9}, {"quadratic": -0.5e-9}))
    assert not ok and margin == -1.5e-9
    assert "proven only below -5e-10" in message and "X>0" in message
    ok, _, _ = _certify.accept(method, blocks, families, margin_tol=MARGIN_TOL, tol=0.0,
                               bounds=({label: -1.4e-9}, {"quadratic": -1.4e-9}))
    assert ok


# -- what is feasible stays feasible -------------------------------------------------------

def test_lyapunov_example_and_small_designs_stay_feasible():
    P = cp.Variable((2, 2), symmetric=True, name="P")
    stable = np.array([[0.0, 1.0], [-2.0, -3.0]])
    v = tsf.certify_lmis([stable.T @ P + P @ stable, -P])
    assert v.verdict == "feasible", v.message
    model = examples.stabilization_example(0.0, 1.0)
    for _ in range(3):  # the first designs evaluate the block functions, later ones a map
        d = tsf.design_quadratic(model)
        assert d.verdict == "feasible", d.message
        g = tsf.design_global(model, alpha=0.04, phi=1.0)
        assert g.verdict == "feasible", g.message
    # the reported margins are the float eigenvalues, the bound only decides
    fams = _certify.evaluate(_methods.get("quadratic"), d.variables,
                             _methods.model_data(model, None), 2, 2, 1)
    floats = _certify.margins(fams["quadratic"])
    assert max(abs(floats[k] - d.block_margins[k]) for k in floats) < 1e-12
