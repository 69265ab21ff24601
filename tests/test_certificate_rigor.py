"""The infeasibility certificates are proofs (issue 28): feasible systems are never
certified exactly, bounded certificates never claim more than a brute-force search of the
box allows, genuinely infeasible systems stay certified, the coefficients' rounding bounds
hold, and the exact dependencies are the ones the algebra gives."""

from fractions import Fraction

import numpy as np
import pytest
from test_solve import formulation, random_model

from tsfuzzy import _certify, _coefficients, methods
from tsfuzzy.polytope import derivative_vertices

MARGIN_TOL = 1e-9


def coefficients(tensors, strict=None):
    tensors = [np.asarray(t, dtype=float) for t in tensors]
    return _coefficients.Coefficients(tensors, [True] * len(tensors) if strict is None
                                      else strict)


def box_minimum(tensors, points=201):
    """``min over |x| <= 1 of max_k lambda_max(F_k(x))`` on a grid (an upper bound of the
    true minimum), for two decision coordinates."""
    grid = np.linspace(-1.0, 1.0, points)
    X1, X2 = np.meshgrid(grid, grid)
    worst = np.full(X1.shape, -np.inf)
    for c in tensors:
        F = c[0] + X1[..., None, None] * c[1] + X2[..., None, None] * c[2]
        F = 0.5 * (F + np.swapaxes(F, -1, -2))
        worst = np.maximum(worst, np.linalg.eigvalsh(F)[..., -1])
    return float(worst.min())


# -- the two-block family of the issue ------------------------------------------------------

@pytest.mark.parametrize("eps", [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12])
def test_two_block_family_is_never_certified_exactly(eps):
    """F1 = x1, F2 = -x1 + eps x2: feasible (x = (-1, -3 / eps) makes both negative), so
    no exact certificate may exist; a bounded one may, but only with a bound ``eps'``
    that the box allows: the best margin in the box is eps / 2."""
    O, I = np.zeros((1, 1)), np.eye(1)
    coef = coefficients([[O, I, O], [O, -I, eps * I]])
    for duals in ([0.5 * I, 0.5 * I], [0.5 * I + 1e-9, 0.5 * I - 1e-9], [I, 2 * I]):
        cert = _certify.farkas(coef, duals, margin_tol=MARGIN_TOL)
        assert cert.kind != "exact"
        if cert.certified:
            assert cert.kind == "bounded" and cert.eps < MARGIN_TOL
        if np.isfinite(cert.eps):
            assert cert.eps >= eps / 2 * (1 - 1e-9)  # no point of the box beats eps / 2
    # the feasible half: a point with margin 1 needs |x2| = 3 / eps; the acceptance rule
    # compares the margin with margin_tol * max(1, |x|_inf), so it cannot contradict
    x = np.array([-1.0, -3.0 / eps])
    top = coef.top_eigenvalues(x)
    assert top.max() < 0
    assert (top.max() < -MARGIN_TOL * np.abs(x).max()) == (2 / (3 / eps) > MARGIN_TOL)


# -- planted feasible near-dependent systems ------------------------------------------------

def planted(rng, eps):
    """K blocks of sizes 1..3, N coordinates, Z0 > 0 orthogonal to every coefficient but
    the last, the last eps H with <Z0, H> < 0: x_N large makes every block negative
    definite (the issue's generator)."""
    K = int(rng.integers(2, 6))
    sizes = rng.integers(1, 4, size=K)
    N = int(rng.integers(2, 9))
    Z0 = []
    for s in sizes:
        G = rng.normal(size=(s, s))
        Z0.append(G @ G.T + 0.5 * np.eye(s))
    norm2 = sum(float(np.sum(Z * Z)) for Z in Z0)

    def orthogonal():
        F = [rng.normal(size=(s, s)) for s in sizes]
        F = [0.5 * (f + f.T) for f in F]
        ip = sum(float(np.sum(Z * f)) for Z, f in zip(Z0, F, strict=True))
        return [f - ip / norm2 * Z for f, Z in zip(F, Z0, strict=True)]
    cols = [orthogonal() for _ in range(N - 1)]
    # the last direction: minus Z0 itself (so <Z0, H> < 0), scaled by eps
    cols.append([-eps * Z for Z in Z0])
    tensors = [np.stack([np.zeros((s, s))] + [cols[j][k] for j in range(N)])
               for k, s in enumerate(sizes)]
    return tensors, Z0


@pytest.mark.parametrize("seed", range(40))
def test_planted_feasible_systems_are_never_certified_exactly(seed):
    rng = np.random.default_rng(seed)
    eps = 10.0 ** -rng.uniform(5, 12)
    tensors, Z0 = planted(rng, eps)
    coef = coefficients(tensors)
    # the system is feasible: x = (0, ..., 0, t) with t large gives F_k = -t eps Z0_k < 0
    x = np.zeros(coef.nx)
    x[-1] = 1.0
    assert coef.top_eigenvalues(x).max() < 0
    for duals in (Z0, [Z + 1e-8 * np.eye(len(Z)) for Z in Z0]):
        cert = _certify.farkas(coef, duals, margin_tol=MARGIN_TOL)
        assert cert.kind != "exact", (eps, cert)
        if cert.certified:  # a bounded certificate: every x in the box has a margin <= eps'
            assert cert.kind == "bounded"
            top = coef.top_eigenvalues(x)  # x is in the box
            assert top.max() >= -cert.eps


# -- genuinely infeasible systems -----------------------------------------------------------

@pytest.mark.parametrize("seed", range(20))
def test_exact_null_space_multipliers_are_certified_exactly(seed):
    """Integer coefficients with sum_k tr F_kj = 0 exactly: Z_k = I is an exact Farkas
    multiplier, so the system is infeasible; the exact certificate proves it, also from
    a perturbed (solver-like) multiplier."""
    rng = np.random.default_rng(100 + seed)
    K = int(rng.integers(2, 5))
    sizes = rng.integers(1, 4, size=K)
    N = int(rng.integers(1, 6))
    tensors = [np.zeros((N + 1, s, s)) for s in sizes]
    for j in range(1, N + 1):
        for c, s in zip(tensors, sizes, strict=True):
            F = rng.integers(-3, 4, size=(s, s)).astype(float)
            c[j] = F + F.T
        total = sum(np.trace(c[j]) for c in tensors)
        tensors[0][j][0, 0] -= total  # exact integer arithmetic
    assert all(sum(np.trace(c[j]) for c in tensors) == 0 for j in range(1, N + 1))
    coef = coefficients(tensors)
    eye = [np.eye(s) for s in sizes]
    noisy = [np.eye(s) + 1e-9 * rng.normal(size=(s, s)) for s in sizes]
    for duals in (eye, [0.5 * (Z + Z.T) for Z in noisy]):
        cert = _certify.farkas(coef, duals, margin_tol=MARGIN_TOL)
        if np.linalg.matrix_rank(coef.H) < coef.nx:
            continue  # a dependent column: no exact certificate is claimed (checked below)
        assert cert.certified and cert.kind == "exact", cert.message
        assert cert.min_eig > cert.delta >= 0 and cert.sigma_min > 0


# -- bounded certificates against a brute-force minimum of t -------------------------------

@pytest.mark.parametrize("seed", range(30))
def test_bounded_certificate_never_exceeds_the_box_minimum(seed):
    """For any multipliers (here random, PSD or not), the bounded certificate's bound
    holds: no grid point of the box has every block below -eps'. With constants too."""
    rng = np.random.default_rng(200 + seed)
    K = int(rng.integers(1, 4))
    sizes = rng.integers(1, 4, size=K)
    tensors = []
    for s in sizes:
        c = rng.normal(size=(3, s, s))
        c[0] *= rng.uniform(0, 1) if seed % 2 else 0.0  # homogeneous on even seeds
        tensors.append(0.5 * (c + np.swapaxes(c, 1, 2)))
    coef = coefficients(tensors)
    zh = rng.normal(size=coef.nrows)
    if seed % 3 == 0:
        zh = _certify._clip(coef, zh)
    eps, mults = _certify._bounded(coef, zh)
    if not np.isfinite(eps):
        return
    assert box_minimum(tensors) >= -eps * (1 + 1e-9) - 1e-15
    # the multipliers it used are proven positive semidefinite and have trace 1
    assert all(np.linalg.eigvalsh(Z).min() >= -1e-15 for _, Z in mults)
    assert sum(np.trace(Z) for _, Z in mults) == pytest.approx(1.0)


# -- the coefficients' rounding bound -------------------------------------------------------

@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_map_and_evaluation_agree_within_their_bounds(method):
    """The coefficient map (a different order of evaluation) and the direct evaluation
    both approximate the exact coefficients within err: so they differ by at most the sum
    of their bounds, and the bounds are tiny."""
    rng = np.random.default_rng(5)
    form = formulation(method, random_model(rng, 3, 2, 1), alpha=0.3, phi=1.7)
    cmap = _coefficients.CoefficientMap(form.method, form.data, form.parameters, 3, 2, 1)
    other = formulation(method, random_model(rng, 3, 2, 1), alpha=0.3, phi=1.7)
    data = dict(form.data, **{p: other.data[p] for p in form.parameters})
    direct = _coefficients.Coefficients.of_method(form.method, data, 3, 2, 1)
    mapped = cmap(data)
    assert np.all(np.abs(mapped.H - direct.H) <= mapped.err + direct.err)
    assert np.all(np.abs(mapped.h0 - direct.h0) <= mapped.err0 + direct.err0)
    scale = np.abs(direct.H).max()
    assert direct.err.max() < 1e-13 * scale and mapped.err.max() < 1e-11 * scale


def test_weights_are_exact_and_svec_follows_from_H():
    form = formulation("global", random_model(np.random.default_rng(1), 2, 2, 1))
    coef = _coefficients.Coefficients.of_method(form.method, form.data, 2, 2, 1)
    assert set(np.unique(coef.wt)) == {1.0, 2.0}
    assert np.array_equal(coef.A, coef.H * coef.w[:, None])


# -- exact dependencies ---------------------------------------------------------------------

def test_exact_dependencies_are_the_shift_of_U():
    """With symmetric bounds every vertex sums to exactly zero: the columns of U_r are
    minus the sum of the same entries' columns of U_1 .. U_{r-1} (to their rounding), and
    the method without L, or vertices that do not sum to zero, have none."""
    rng = np.random.default_rng(2)
    r, n, m = 3, 2, 1
    form = formulation("global", random_model(rng, r, n, m), alpha=0.2, phi=1.3)
    red = _certify.exact_dependencies(form.method, form.data, r, n, m)
    assert len(red) == m * n
    coef = _coefficients.Coefficients.of_method(form.method, form.data, r, n, m)
    specs = form.method.variables(r, n, m)
    offsets, _ = _coefficients.variable_layout(specs)
    u = [offsets[k] for k, s in enumerate(specs) if s.name == "U"]
    total = sum(coef.H[:, o:o + size] for o, size in u)
    bound = sum(coef.err[:, o:o + size] for o, size in u)
    assert np.all(np.abs(total) <= bound)
    assert list(red) == list(range(u[-1][0], u[-1][0] + u[-1][1]))
    noL = formulation("global-noL", random_model(rng, r, n, m), alpha=0.2)
    assert _certify.exact_dependencies(noL.method, noL.data, r, n, m).size == 0
    data = dict(form.data)
    v = derivative_vertices(np.array([-0.1, -0.2, -0.3]), np.array([0.3, 0.2, 0.1]))
    data["weights"] = {"v": [row + np.array([0.0, 0.0, 1e-17]) for row in v]}
    assert _certify.exact_dependencies(form.method, data, r, n, m).size == 0


# -- rounding upward for both signs (issue 39) ----------------------------------------------

@pytest.mark.parametrize("k", [1, 4, 100])
def test_up_rounds_towards_plus_infinity_for_both_signs(k):
    """``_up(x, k)`` is above every number within ``gamma(k)`` (relative) of ``x``."""
    rng = np.random.default_rng(k)
    g = Fraction(_coefficients.gamma(k))
    for x in np.concatenate([rng.normal(size=20) * 10.0 ** rng.uniform(-300, 300, 20),
                             [-1.0, 1.0, -5e-324, 0.0]]):
        worst = Fraction(float(x)) * (1 + g if x >= 0 else 1 - g)
        assert Fraction(_certify._up(x, k)) >= worst, x


@pytest.mark.parametrize("seed", range(40))
def test_bounded_eps_with_constants_is_not_beaten_by_a_point_of_the_box(seed):
    """``1 - x / 1000 < 0`` and its kind, ``F(x) = a - b x`` (1 x 1, strict): the best
    margin over the box is exactly ``|b| - a`` (at ``x = sign b``), with the floats ``a``
    and ``b`` as given, so the bounded certificate's eps (negative here) is at least
    that, in exact arithmetic. With several coordinates and blocks the margin of the
    corner ``x_j = sign(sum)`` is a lower bound of the best."""
    rng = np.random.default_rng(300 + seed)
    if seed < 10:
        a, b = 1.0, [1 / 1000, 1 / 3, 1 / 7, 0.1, 2 / 3, 1e-9, 1 / 1024, 0.999, 1e-3,
                     3e-5][seed]
        tensors = [np.array([[[a]], [[-b]]])]
        corner = np.array([1.0])
    else:
        nx = int(rng.integers(1, 4))
        col = rng.uniform(-1, 1, size=nx) / rng.integers(2, 2000)
        tensors = [np.concatenate([[[[rng.uniform(0.5, 2.0)]]],
                                   col[:, None, None] * rng.uniform(0.5, 2.0)])
                   for _ in range(int(rng.integers(1, 3)))]
        corner = None
    coef = coefficients(tensors)
    for z in (np.ones(coef.nrows), rng.uniform(0.1, 3.0, size=coef.nrows)):
        eps, _ = _certify._bounded(coef, z)
        assert np.isfinite(eps)
        if corner is not None:
            c = [Fraction(float(v)) for v in tensors[0][:, 0, 0]]
            best = -(c[0] + sum(Fraction(float(xj)) * cj for xj, cj in zip(corner, c[1:])))
            assert Fraction(eps) >= best, (a, b, eps, float(best))
        else:
            # every point's margin (min over blocks of -F_k(x)) is at most eps
            for x in rng.uniform(-1, 1, size=(50, coef.nx)):
                margin = min(-(Fraction(float(t[0, 0, 0])) + sum(
                    Fraction(float(xj)) * Fraction(float(t[1 + j, 0, 0]))
                    for j, xj in enumerate(x))) for t in tensors)
                assert Fraction(eps) >= margin


# -- underflow in the symmetrisation (issue 39) ---------------------------------------------

ETA = 2.0 ** -1074


def test_a_subnormal_entry_is_kept_with_its_error():
    """``(c_ij + c_ji) / 2`` of subnormals rounds (``eta / 2`` is a tie, rounded to 0):
    the entry is kept (not dropped) and ``err`` covers the exact value."""
    rng = np.random.default_rng(7)
    c = np.zeros((2, 3, 3))
    c[1][0, 1] = ETA
    c[1][1, 2] = 3 * ETA
    c[1][2, 0] = -5 * ETA
    c[0][0, 2] = 7 * ETA
    c[1][0, 0] = rng.normal()  # one normal coefficient beside them
    coef = coefficients([c])
    ii, jj, _ = _coefficients.svec_index(3)
    for col, (H, err) in enumerate([(coef.h0, coef.err0),
                                    (coef.H[:, 0], np.asarray(coef.err)[:, 0])]):
        for row, (i, j) in enumerate(zip(ii, jj, strict=True)):
            exact_value = (Fraction(float(c[col][i, j])) + Fraction(float(c[col][j, i]))) / 2
            assert abs(Fraction(float(H[row])) - exact_value) <= Fraction(float(err[row]))
            if exact_value != 0:  # kept, with a positive bound
                assert err[row] > 0


def test_contrived_subnormal_system_is_not_certified_infeasible():
    """``F(x) = [[-1, 2], [2, -1]] + x [[0, eta], [0, 0]] < 0``: the symmetric part of
    the coefficient of ``x`` is ``2^-1075`` (not a float), and ``x = -2^1076`` solves
    the exact system (``F = -I``). Before, the entry was dropped and the system
    certified infeasible, exactly; now no certificate holds."""
    import cvxpy as cp

    import tsfuzzy as tsf

    C = np.array([[-1.0, 2.0], [2.0, -1.0]])
    E = np.array([[0.0, ETA], [0.0, 0.0]])
    x = cp.Variable(name="x")
    v = tsf.certify_lmis([C + x * E])
    assert v.verdict != "infeasible", v.message
    coef = coefficients([np.stack([C, E])])
    for Z in ([np.array([[1.0, 0.9], [0.9, 1.0]])], [np.eye(2)], [np.ones((2, 2))]):
        cert = _certify.farkas(coef, Z, margin_tol=MARGIN_TOL)
        assert not cert.certified, cert
