"""Tests of :mod:`tsfuzzy.lmis`: the matrices of Theorems 1 and 2 and of the baselines.

* Theorem 1 (eq. theo:linear) and its proof: with ``M1' = R^{-1}``, ``M2 = alpha M1``
  and ``Theta = diag(R', R')``, ``Theta Xi Theta' = M(h, hdot)`` once
  ``T = R' P R``, ``S = K R`` and ``U = L R``; and ``xi' Xi xi = Vdot`` along
  ``xdot = A_cl x`` (eq. der_lyap_fuzzy_new_cl), with ``xi = [x; xdot]``.
* Theorem 2 (eq. theo_suff): ``sum_i h_i^2 M_ii + sum_{i<j} h_i h_j (M_ij + M_ji)`` at a
  derivative vector ``v`` equals Theorem 1's ``M(h, v)`` with the blended quantities
  (eqs. partial1 and partial2 of the proof).
* Every block of every condition (quadratic PDC, null-sum, Theorem 2) is symmetric when
  evaluated with ``numpy.block``, directly and through :func:`tsfuzzy.evaluate_blocks`.
"""

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

import tsfuzzy as tsf
from tsfuzzy import lmis

R_RULES, N_STATES, M_INPUTS = 3, 3, 2


# -- random data ------------------------------------------------------------------------------

def sym(rng: np.random.Generator, n: int) -> np.ndarray:
    X = rng.standard_normal((n, n))
    return X + X.T


def well_conditioned(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.eye(n) + 0.3 * rng.standard_normal((n, n))


def random_model(rng: np.random.Generator, r: int, n: int, m: int) -> tsf.TSModel:
    return tsf.TSModel(rng.standard_normal((r, n, n)), rng.standard_normal((r, n, m)))


def random_variables(rng, r, n, m, *, U=True, Y=False) -> dict:
    """Stacked decision variables of the fuzzy-Lyapunov conditions (as in Design.variables)."""
    V = {
        "T": np.stack([sym(rng, n) for _ in range(r)]),
        "R": rng.standard_normal((n, n)),
        "S": rng.standard_normal((r, m, n)),
    }
    if U:
        V["U"] = rng.standard_normal((r, m, n))
    if Y:
        V["Y"] = sym(rng, n)
    return V


def as_lists(V: dict) -> dict:
    """The form lmis.*_blocks take: lists for the indexed families."""
    return {k: (list(v) if k in ("T", "S", "U", "M") else v) for k, v in V.items()}


def alpha_scaled(model: tsf.TSModel, alpha: float):
    A, B = list(model.A), list(model.B)
    return A, B, [alpha * a for a in A], [alpha * b for b in B]


def simplex_point(rng, r):
    return rng.dirichlet(np.ones(r))


# -- Theorem 1: congruence and the identity of its proof ---------------------------------------

@pytest.mark.parametrize("n,m", [(2, 1), (3, 2), (4, 3)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_theorem1_congruence(seed, n, m):
    rng = np.random.default_rng(seed)
    R = well_conditioned(rng, n)
    Ph, Phd = sym(rng, n), sym(rng, n)
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    K, L = rng.standard_normal((m, n)), rng.standard_normal((m, n))
    alpha = rng.uniform(0.01, 2.0)

    M1 = np.linalg.inv(R).T  # so that M1' = R^{-1}
    M2 = alpha * M1
    A_cl = A + B @ (K + L)
    Theta = lmis.congruence(R)
    lhs = Theta @ lmis.xi_matrix(Ph, Phd, A_cl, M1, M2) @ Theta.T
    rhs = lmis.theorem1_matrix(R.T @ Ph @ R, R.T @ Phd @ R, A, B, R, K @ R, L @ R, alpha)
    assert lhs.shape == (2 * n, 2 * n)
    assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)


def test_congruence_is_diag_of_R_transpose():
    # Theta = diag(M1^{-1}, M1^{-1}) with M1' = R^{-1}, i.e. M1^{-1} = R'.
    rng = np.random.default_rng(3)
    R = well_conditioned(rng, 3)
    M1_inv = np.linalg.inv(np.linalg.inv(R).T)
    Z = np.zeros((3, 3))
    assert_allclose(lmis.congruence(R), np.block([[M1_inv, Z], [Z, M1_inv]]), atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_xi_quadratic_form_equals_vdot(seed):
    rng = np.random.default_rng(seed)
    n, m = 3, 2
    Ph, Phd = sym(rng, n), sym(rng, n)
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    K, L = rng.standard_normal((m, n)), rng.standard_normal((m, n))
    A_cl = A + B @ (K + L)
    # Any M1, M2 work: the added term 2 (x' M1 + xdot' M2)(A_cl x - xdot) vanishes.
    M1, M2 = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    x = rng.standard_normal(n)
    xdot = A_cl @ x
    xi = np.r_[x, xdot]
    vdot = 2 * x @ Ph @ xdot + x @ Phd @ x
    assert_allclose(xi @ lmis.xi_matrix(Ph, Phd, A_cl, M1, M2) @ xi, vdot, rtol=1e-10)


def test_xi_quadratic_form_includes_the_residual_off_trajectory():
    # Off the closed-loop trajectory, xi' Xi xi = Vdot + 2 (x'M1 + xdot'M2)(A_cl x - xdot).
    rng = np.random.default_rng(7)
    n = 3
    Ph, Phd = sym(rng, n), sym(rng, n)
    A_cl, M1, M2 = (rng.standard_normal((n, n)) for _ in range(3))
    x, xdot = rng.standard_normal(n), rng.standard_normal(n)
    xi = np.r_[x, xdot]
    expected = (2 * x @ Ph @ xdot + x @ Phd @ x
                + 2 * (x @ M1 + xdot @ M2) @ (A_cl @ x - xdot))
    assert_allclose(xi @ lmis.xi_matrix(Ph, Phd, A_cl, M1, M2) @ xi, expected, rtol=1e-10)


def test_theorem1_matrix_entries():
    # The blocks of eq. (theo:linear), written out.
    rng = np.random.default_rng(11)
    n, m, alpha = 2, 1, 0.3
    Th, Thd, A, R = sym(rng, n), sym(rng, n), rng.standard_normal((n, n)), \
        rng.standard_normal((n, n))
    B, S, U = rng.standard_normal((n, m)), rng.standard_normal((m, n)), \
        rng.standard_normal((m, n))
    M = lmis.theorem1_matrix(Th, Thd, A, B, R, S, U, alpha)
    W = A @ R + B @ S + B @ U
    assert_allclose(M[:n, :n], Thd + W + W.T)
    assert_allclose(M[n:, :n], Th - R.T + alpha * A @ R + alpha * B @ S + alpha * B @ U)
    assert_allclose(M[:n, n:], M[n:, :n].T)
    assert_allclose(M[n:, n:], -alpha * (R + R.T))


# -- symmetry of every block --------------------------------------------------------------

def _assert_blocks_symmetric(blocks):
    assert blocks, "no blocks returned"
    for label, G in blocks:
        G = np.asarray(G)
        assert G.ndim == 2 and G.shape[0] == G.shape[1], label
        assert np.max(np.abs(G - G.T)) <= 1e-12, f"block {label} is not symmetric"


@pytest.mark.parametrize("seed", [0, 1])
def test_quadratic_blocks_symmetric(seed):
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    V = {"X": sym(rng, n), "M": list(rng.standard_normal((r, m, n)))}
    blocks = lmis.quadratic_blocks(V, list(model.A), list(model.B), np.block)
    assert len(blocks) == 1 + r * (r + 1) // 2
    _assert_blocks_symmetric(blocks)


@pytest.mark.parametrize("seed", [0, 1])
def test_nullsum_blocks_symmetric(seed):
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = 0.25
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = as_lists(random_variables(rng, r, n, m, U=False, Y=True))
    phi = rng.uniform(0.1, 1.0, r)
    blocks = lmis.nullsum_blocks(V, A, B, aA, aB, alpha, phi, np.block)
    assert len(blocks) == 2 * r + r * (r + 1) // 2
    _assert_blocks_symmetric(blocks)


@pytest.mark.parametrize("with_U", [True, False], ids=["with-L", "without-L"])
@pytest.mark.parametrize("seed", [0, 1])
def test_global_blocks_symmetric(seed, with_U):
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = 0.04
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = as_lists(random_variables(rng, r, n, m, U=with_U))
    vertices = tsf.derivative_vertices([-1.0, -0.5, -0.8], [0.7, 1.0, 0.4])
    blocks = lmis.global_blocks(V, A, B, aA, aB, alpha, vertices, np.block)
    # Notes of design_global: r + p r (r + 1) / 2 LMIs for p vertices.
    assert len(blocks) == r + len(vertices) * r * (r + 1) // 2
    _assert_blocks_symmetric(blocks)


@pytest.mark.parametrize("method", ["quadratic", "nullsum", "global", "global-noL"])
def test_evaluate_blocks_symmetric(method):
    rng = np.random.default_rng(5)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    phi = np.array([0.5, 1.0, 0.8])
    vertices = tsf.derivative_vertices(-phi, phi)
    if method == "quadratic":
        V = {"X": sym(rng, n), "M": rng.standard_normal((r, m, n))}
    else:
        V = random_variables(rng, r, n, m, U=(method == "global"), Y=(method == "nullsum"))
    blocks = tsf.evaluate_blocks(method, model, V, alpha=0.1, vertices=vertices, phi=phi)
    _assert_blocks_symmetric(blocks)
    labels = [label for label, _ in blocks]
    assert len(set(labels)) == len(labels), "block labels must be unique"


def test_evaluate_blocks_matches_lmis_functions():
    rng = np.random.default_rng(6)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = 0.2
    V = random_variables(rng, r, n, m, U=True)
    vertices = tsf.derivative_vertices(-1.0, 1.0, r=r)
    got = tsf.evaluate_blocks("global", model, V, alpha=alpha, vertices=vertices)
    A, B, aA, aB = alpha_scaled(model, alpha)
    expected = lmis.global_blocks(as_lists(V), A, B, aA, aB, alpha, vertices, np.block)
    assert [g[0] for g in got] == [e[0] for e in expected]
    for (_, G), (_, E) in zip(got, expected):
        assert_allclose(G, E, atol=1e-14)


def test_evaluate_blocks_unknown_method():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="method"):
        tsf.evaluate_blocks("cubic", random_model(rng, 2, 2, 1), {}, alpha=0.1)


# -- Theorem 2 against Theorem 1 -------------------------------------------------------------

_PAIR = re.compile(r"^M\[(\d+),(\d+)(?:,v(\d+))?\](?:\+M\[(\d+),(\d+)(?:,v\d+)?\])?$")


def blend_pairs(blocks, h):
    """sum_i h_i^2 M_ii + sum_{i<j} h_i h_j (M_ij + M_ji) from the labelled blocks."""
    total = 0.0
    seen = []
    for label, G in blocks:
        match = _PAIR.match(label)
        if match is None:
            continue
        i, j = int(match.group(1)), int(match.group(2))
        seen.append((i, j))
        total = total + (h[i] ** 2 if i == j else h[i] * h[j]) * np.asarray(G)
    r = len(h)
    assert sorted(seen) == [(i, j) for i in range(r) for j in range(i, r)]
    return total


@pytest.mark.parametrize("use_vertex", [True, False], ids=["vertex", "interior-hdot"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_theorem2_blends_to_theorem1(seed, use_vertex):
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = rng.uniform(0.01, 1.0)
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = random_variables(rng, r, n, m, U=True)
    lower, upper = np.array([-1.0, -0.5, -0.8]), np.array([0.7, 1.0, 0.4])
    verts = tsf.derivative_vertices(lower, upper)
    if use_vertex:
        v = verts[rng.integers(len(verts))]
    else:  # a point of D_p that is not a vertex: M_ij is affine in hdot
        v = simplex_point(rng, len(verts)) @ verts
    h = simplex_point(rng, r)
    blocks = lmis.global_blocks(as_lists(V), A, B, aA, aB, alpha, v[None, :], np.block)
    lhs = blend_pairs(blocks, h)

    T_h = np.tensordot(h, V["T"], axes=1)
    T_v = np.tensordot(v, V["T"], axes=1)
    S_h = np.tensordot(h, V["S"], axes=1)
    U_v = np.tensordot(v, V["U"], axes=1)
    rhs = lmis.theorem1_matrix(T_h, T_v, model.A_of(h), model.B_of(h), V["R"], S_h, U_v,
                               alpha)
    assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)
    # And T(h) > 0 is the blend of the T_i > 0 blocks.
    T_blocks = [G for label, G in blocks if label.startswith("T[")]
    assert_allclose(np.tensordot(h, np.stack(T_blocks), axes=1), -T_h, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_theorem2_without_derivative_gain_blends_to_theorem1_with_U_zero(seed):
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = 0.04
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = random_variables(rng, r, n, m, U=False)
    v = tsf.derivative_vertices(-1.0, 1.0, r=r)[2]
    h = simplex_point(rng, r)
    blocks = lmis.global_blocks(as_lists(V), A, B, aA, aB, alpha, v[None, :], np.block)
    rhs = lmis.theorem1_matrix(np.tensordot(h, V["T"], axes=1),
                               np.tensordot(v, V["T"], axes=1), model.A_of(h),
                               model.B_of(h), V["R"], np.tensordot(h, V["S"], axes=1),
                               np.zeros((m, n)), alpha)
    assert_allclose(blend_pairs(blocks, h), rhs, rtol=1e-10, atol=1e-10)


def test_global_blocks_at_zero_vertex():
    # hdot = 0 (phi = 0): T(hdot) = 0 and the U terms vanish.
    rng = np.random.default_rng(4)
    r, n, m = 2, 2, 1
    model = random_model(rng, r, n, m)
    alpha = 0.5
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = random_variables(rng, r, n, m, U=True)
    h = simplex_point(rng, r)
    blocks = lmis.global_blocks(as_lists(V), A, B, aA, aB, alpha, np.zeros((1, r)), np.block)
    rhs = lmis.theorem1_matrix(np.tensordot(h, V["T"], axes=1), np.zeros((n, n)),
                               model.A_of(h), model.B_of(h), V["R"],
                               np.tensordot(h, V["S"], axes=1), np.zeros((m, n)), alpha)
    assert_allclose(blend_pairs(blocks, h), rhs, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1])
def test_nullsum_blends_to_theorem1_with_bounded_T_dot(seed):
    # Null-sum baseline: T(hdot) is replaced by sum_k phi_k (T_k + Y), and U = 0.
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    alpha = 0.1
    A, B, aA, aB = alpha_scaled(model, alpha)
    V = random_variables(rng, r, n, m, U=False, Y=True)
    phi = rng.uniform(0.1, 1.0, r)
    h = simplex_point(rng, r)
    blocks = lmis.nullsum_blocks(as_lists(V), A, B, aA, aB, alpha, phi, np.block)
    bound = sum(phi[k] * (V["T"][k] + V["Y"]) for k in range(r))
    rhs = lmis.theorem1_matrix(np.tensordot(h, V["T"], axes=1), bound, model.A_of(h),
                               model.B_of(h), V["R"], np.tensordot(h, V["S"], axes=1),
                               np.zeros((m, n)), alpha)
    assert_allclose(blend_pairs(blocks, h), rhs, rtol=1e-10, atol=1e-10)
    # The extra blocks T_k + Y >= 0.
    extra = [G for label, G in blocks if label.endswith("+Y>=0")]
    assert len(extra) == r
    for k in range(r):
        assert_allclose(extra[k], -(V["T"][k] + V["Y"]))


@pytest.mark.parametrize("seed", [0, 1])
def test_quadratic_blocks_blend_to_closed_loop_lyapunov(seed):
    # sum_ij h_i h_j N_ij = He(A(h) X + B(h) M(h)), the quadratic PDC condition.
    rng = np.random.default_rng(seed)
    r, n, m = R_RULES, N_STATES, M_INPUTS
    model = random_model(rng, r, n, m)
    X = sym(rng, n)
    M = rng.standard_normal((r, m, n))
    blocks = lmis.quadratic_blocks({"X": X, "M": list(M)}, list(model.A), list(model.B),
                                   np.block)
    h = simplex_point(rng, r)
    total = 0.0
    for label, G in blocks:
        if label == "X>0":
            assert_allclose(G, -X)
            continue
        i, j = map(int, re.match(r"N\[(\d+),(\d+)\]", label).groups())
        total = total + (h[i] ** 2 if i == j else h[i] * h[j]) * G
    W = model.A_of(h) @ X + model.B_of(h) @ np.tensordot(h, M, axes=1)
    assert_allclose(total, W + W.T, rtol=1e-10, atol=1e-10)


def test_variable_specs():
    specs = lmis.flf_variables(3, 2, 1, derivative_gain=True, nullsum=False)
    names = [(s.name, s.index, s.shape, s.symmetric) for s in specs]
    assert ("R", None, (2, 2), False) in names
    assert sum(1 for s in specs if s.name == "T" and s.symmetric and s.shape == (2, 2)) == 3
    assert sum(1 for s in specs if s.name == "S" and s.shape == (1, 2)) == 3
    assert sum(1 for s in specs if s.name == "U" and s.shape == (1, 2)) == 3
    no_l = lmis.flf_variables(3, 2, 1, derivative_gain=False, nullsum=True)
    assert not any(s.name == "U" for s in no_l)
    assert [s for s in no_l if s.name == "Y"] == [("Y", None, (2, 2), True)]
    quad = lmis.quadratic_variables(3, 2, 1)
    assert [(s.name, s.shape) for s in quad] == [("X", (2, 2))] + [("M", (1, 2))] * 3


def test_inertia_is_preserved_by_congruence():
    rng = np.random.default_rng(5)
    S = np.diag([-3.0, -1.0, 0.0, 2.0])
    assert lmis.inertia(S) == (2, 1, 1)
    R = well_conditioned(rng, 4)
    assert lmis.inertia(R.T @ S @ R, tol=1e-9) == (2, 1, 1)
    with pytest.raises(ValueError, match="square"):
        lmis.inertia(np.zeros((2, 3)))
