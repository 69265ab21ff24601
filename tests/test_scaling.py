"""Verdicts under exact scalings (issue 39): every block divided by powers of two before
the solve and in the checks (``tsfuzzy._solve.normalise``) makes them invariant by
construction; the planted systems carry an exact witness point or an exact integer
Farkas multiplier, so that no verdict can be false.

The full sweeps (more draws, every k from -40 to 40) are ``benchmarks/scaling_proofs.py``;
here a sample of each family and scaling.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _coefficients, _solve
from tsfuzzy.paper import examples
from tsfuzzy.results import FEASIBLE, RULED_OUT

POWERS = (-40, -23, 0, 17, 40)


def sym_int(rng: np.random.Generator, s: int, lo: int = -3, hi: int = 4) -> np.ndarray:
    M = rng.integers(lo, hi, size=(s, s)).astype(float)
    return M + M.T


def planted_feasible(rng: np.random.Generator, nblocks: int, s: int, N: int) -> list:
    """Homogeneous blocks ``F_k(x) = sum_j x_j F_kj`` with ``F_k(x*) = -S_k`` exactly at an
    integer point ``x*`` (its last entry 1), ``S_k = I + R R'`` (integers)."""
    xs = np.append(rng.integers(-2, 3, size=N - 1), 1).astype(float)
    out = []
    for _ in range(nblocks):
        F = [sym_int(rng, s) for _ in range(N - 1)]
        R = rng.integers(-1, 2, size=(s, s)).astype(float)
        S = np.eye(s) + R @ R.T
        F.append(-(sum(x * Fj for x, Fj in zip(xs[:-1], F, strict=True)) + S))
        out.append(np.stack(F))
    return out


def planted_infeasible(rng: np.random.Generator, nblocks: int, s: int, N: int) -> list:
    """Homogeneous blocks with the exact multiplier ``Z_k = I`` (``sum_k tr F_kj = 0`` for
    every ``j``): no point makes them all negative definite."""
    out = [np.stack([sym_int(rng, s) for _ in range(N)]) for _ in range(nblocks)]
    for j in range(N):
        out[0][j, 0, 0] -= sum(float(np.trace(F[j])) for F in out)
    return out


def certify(blocks: list, scales: list[int]) -> tsf.results.LMIVerdict:
    N = blocks[0].shape[0]
    x = cp.Variable(N, name="x")
    lmis = [sum(np.ldexp(F[j], e) * x[j] for j in range(N))
            for F, e in zip(blocks, scales, strict=True)]
    return tsf.certify_lmis(lmis)


def lyapunov(A: np.ndarray) -> list:
    P = cp.Variable((2, 2), symmetric=True, name="P")
    return [A.T @ P + P @ A, -P]


@pytest.mark.parametrize("k", POWERS)
def test_the_docstring_lyapunov_example_is_feasible_at_every_scale(k):
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    ref = tsf.certify_lmis(lyapunov(A))
    v = tsf.certify_lmis(lyapunov(np.ldexp(A, k)))
    assert ref.verdict == v.verdict == FEASIBLE
    assert v.relative_margin == ref.relative_margin  # the same normalised problem
    np.testing.assert_array_equal(v.values["P"], ref.values["P"])


@pytest.mark.parametrize("k", POWERS)
def test_the_quadratic_pdc_is_invariant_under_a_scaling_of_the_model(k):
    """The same plant in another time unit: A and B times 2^k (only the stability
    blocks scale, the block X > 0 does not); the normalised problem is bit for bit the
    same, so are the verdict and the gains."""
    model = examples.stabilization_example(0.0, 1.0)
    ref = tsf.design_quadratic(model)
    d = tsf.design_quadratic(tsf.TSModel(np.ldexp(model.A, k), np.ldexp(model.B, k)))
    assert ref.verdict == d.verdict == FEASIBLE
    assert d.relative_margin == ref.relative_margin
    np.testing.assert_array_equal(d.K, ref.K)
    bad = examples.stabilization_example(10.0, 2.0)
    off = tsf.design_quadratic(tsf.TSModel(np.ldexp(bad.A, k), np.ldexp(bad.B, k)))
    assert off.verdict == tsf.design_quadratic(bad).verdict
    assert off.verdict in RULED_OUT


def test_one_block_scaled_alone_changes_nothing():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    P = cp.Variable((2, 2), symmetric=True, name="P")
    ref = tsf.certify_lmis([A.T @ P + P @ A, -P])
    for k in POWERS:
        v = tsf.certify_lmis([np.ldexp(1.0, k) * (A.T @ P + P @ A), -P])
        w = tsf.certify_lmis([A.T @ P + P @ A, -np.ldexp(1.0, k) * P])
        assert v.verdict == w.verdict == ref.verdict == FEASIBLE
        assert v.relative_margin == w.relative_margin == ref.relative_margin


@pytest.mark.parametrize("seed", range(6))
def test_planted_systems_are_never_decided_falsely_and_invariantly(seed):
    rng = np.random.default_rng(seed)
    nblocks, s, N = int(rng.integers(2, 4)), int(rng.integers(2, 5)), int(rng.integers(3, 9))
    good = planted_feasible(rng, nblocks, s, N)
    bad = planted_infeasible(rng, nblocks, s, N)
    per_block = [int(e) for e in rng.integers(-40, 41, size=nblocks)]
    for scales in ([0] * nblocks, [int(rng.integers(-40, 41))] * nblocks, per_block):
        g, b = certify(good, scales), certify(bad, scales)
        assert g.verdict not in RULED_OUT, (scales, g.message)  # a witness exists
        assert b.verdict != FEASIBLE, (scales, b.message)  # an exact multiplier exists
        if scales == [0] * nblocks:
            ref_g, ref_b = g.verdict, b.verdict
        else:
            assert (g.verdict, b.verdict) == (ref_g, ref_b), scales


@pytest.mark.parametrize("k", (-40, 0, 40))
def test_an_exactly_singular_strict_lmi_is_never_feasible_at_any_scale(k):
    rng = np.random.default_rng(7)
    Bm = rng.integers(-3, 4, size=(6, 5)).astype(float)
    M = np.ldexp(Bm @ Bm.T, k)  # exactly singular: v' M v = 0 for an integer v
    x = cp.Variable(name="x")
    assert tsf.certify_lmis([x * M]).verdict != FEASIBLE


def test_normalised_coefficients_are_an_exact_scaling():
    """Coefficients.scaled divides each row by a power of two exactly and keeps a
    rounding bound that covers the scaled system; a scaling by -shifts restores them."""
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    P = cp.Variable((2, 2), symmetric=True, name="P")
    coef = _solve.expressions.lmi_system([np.ldexp(1.0, 30) * (A.T @ P + P @ A), -P],
                                         True, None).coefficients
    norm = _solve.normalised(coef)
    assert norm.shifts.any()
    back = norm.scaled(-norm.shifts)
    np.testing.assert_array_equal(np.asarray(back.H), np.asarray(coef.H))
    np.testing.assert_array_equal(back.h0, coef.h0)
    assert float(np.abs(np.asarray(norm.A)).max()) < 1.0
    with pytest.raises(ValueError, match="shifts must hold one integer per row"):
        coef.scaled(np.zeros(3, dtype=int))
    assert isinstance(norm, _coefficients.Coefficients)
