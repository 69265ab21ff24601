"""Tests of tsfuzzy.doa: the level set Omega*(1), its area, and the audit."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import doa
from tsfuzzy.paper import examples

EX = examples.doa_example()
MODEL = EX.model
P_ELLIPSE = np.array([[2.0, 0.5], [0.5, 1.0]])
EXACT = np.pi / np.sqrt(np.linalg.det(P_ELLIPSE))


def _constant(P):
    return np.stack([P, P])


# -- level set and area ------------------------------------------------------------------

@pytest.mark.parametrize("res", [201, 401])
def test_constant_P_gives_the_ellipse_area(res):
    ls = doa.level_set(MODEL, _constant(P_ELLIPSE), [2.0, 3.0], resolution=res)
    assert ls.inside_box
    assert ls.n_components == 1
    assert ls.area_polygon == pytest.approx(EXACT, rel=2e-3 * (201 / res) ** 2)
    assert ls.area_cells == pytest.approx(EXACT, rel=1e-2)
    outer = ls.boundary
    np.testing.assert_allclose(outer[0], outer[-1])
    vals = np.einsum("ni,ij,nj->n", outer, P_ELLIPSE, outer)
    np.testing.assert_allclose(vals, 1.0, atol=5e-3)


def test_area_converges_on_the_ellipse():
    st = doa.area_convergence(MODEL, _constant(P_ELLIPSE), [2.0, 3.0],
                              resolutions=(101, 201, 401))
    err = np.abs(st.area_polygon - EXACT)
    assert err[2] < err[1] < err[0]
    assert st.diff_polygon.shape == (2,)


def test_set_filling_the_box_touches_it():
    ls = doa.level_set(MODEL, _constant(0.01 * np.eye(2)), [1.0, 1.0], resolution=101)
    assert not ls.inside_box
    assert ls.area_cells == pytest.approx(4.0, rel=0.05)
    assert ls.area_polygon == pytest.approx(4.0, rel=1e-6)


def test_only_the_component_of_the_origin_counts():
    # V = (10 cos^2 x1 + 0.01 sin^2 x1)|x|^2: {V <= 1} has a piece around the origin and
    # two bands near x1 = +-pi/2 that the Lyapunov argument does not cover.
    model = tsf.TSModel(MODEL.A, MODEL.B,
                        membership=lambda x: np.array([np.cos(x[0]) ** 2,
                                                       np.sin(x[0]) ** 2]))
    P = np.stack([10 * np.eye(2), 0.01 * np.eye(2)])
    ls = doa.level_set(model, P, [2.0, 1.0], resolution=401)
    assert ls.n_components == 3
    assert ls.inside_box  # the origin's piece does not touch the box
    assert ls.area_polygon < 0.5
    assert not ls.mask[:, -1].any()
    assert len(ls.polygons) == 1
    # the other pieces are lifted above the level 1; the component keeps its values
    Vc = ls.V_component
    assert np.all(Vc[~ls.mask] > 1) and np.array_equal(Vc[ls.mask], ls.V[ls.mask])
    assert np.any(ls.V[~ls.mask] <= 1)


def test_asymmetric_P_is_rejected():
    P = np.array([[1.0, 0.1], [0.0, 1.0]])
    with pytest.raises(ValueError, match="P must be symmetric"):
        doa.level_set(MODEL, _constant(P), EX.xbar)


def test_level_set_bad_input():
    with pytest.raises(ValueError, match="xbar"):
        doa.level_set(MODEL, _constant(P_ELLIPSE), [1.0, 0.0])
    with pytest.raises(ValueError, match="resolution"):
        doa.level_set(MODEL, _constant(P_ELLIPSE), EX.xbar, resolution=200)
    with pytest.raises(ValueError, match="P must have shape"):
        doa.level_set(MODEL, P_ELLIPSE, EX.xbar)
    m3 = tsf.TSModel(np.zeros((2, 3, 3)), np.zeros((2, 3, 1)),
                     membership=lambda x: np.array([0.5, 0.5]))
    with pytest.raises(ValueError, match="n = 2"):
        doa.level_set(m3, np.stack([np.eye(3)] * 2), [1.0, 1.0, 1.0])


def test_vectorised_and_pointwise_memberships_agree(design_l):
    # a membership function that only works point by point (float() of a scalar)
    def h_scalar(x):
        s = np.sin(float(x[0]))
        return np.array([(1 + s) / 2, (1 - s) / 2])

    scalar_model = tsf.TSModel(MODEL.A, MODEL.B, membership=h_scalar,
                               gradient=MODEL._gradient)
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(50, 2)) * EX.xbar
    v1 = doa.lyapunov_values(MODEL, design_l, X)
    v2 = doa.lyapunov_values(scalar_model, design_l, X)
    ref = [x @ design_l.P_of(MODEL.memberships(x)) @ x for x in X]
    np.testing.assert_allclose(v1, ref)
    np.testing.assert_allclose(v2, ref)


def test_level_set_of_the_paper_designs(design_l, design_nol):
    a_l = doa.level_set(MODEL, design_l, EX.xbar, 201)
    a_n = doa.level_set(MODEL, design_nol, EX.xbar, 201)
    assert a_l.inside_box and a_n.inside_box
    assert a_l.area_polygon > 2 * a_n.area_polygon
    # the ellipse {x'H^{-1}x <= 1} of the objective lies inside Omega*(1)
    H = design_l.H
    w, Q = np.linalg.eigh(H)
    t = np.linspace(0, 2 * np.pi, 200)
    pts = (Q @ np.diag(np.sqrt(w)) @ np.vstack([np.cos(t), np.sin(t)])).T * 0.999
    assert np.all(doa.lyapunov_values(MODEL, design_l, pts) <= 1.0)


# -- audit -------------------------------------------------------------------------------


# -- where a ray leaves a level set --------------------------------------------------------

def _unit_rays(k, offset=0.0):
    a = np.linspace(0.0, 2 * np.pi, k, endpoint=False) + offset
    return np.column_stack([np.cos(a), np.sin(a)])


def test_ray_exit_quadratic_closed_form():
    rng = np.random.default_rng(2)
    D = rng.normal(size=(50, 2))  # directions of any length
    for level in (1.0, 0.3):
        s = doa.ray_exit(None, P_ELLIPSE, D, level)
        np.testing.assert_allclose(s, np.sqrt(level / np.einsum("ki,ij,kj->k", D,
                                                                  P_ELLIPSE, D)),
                                   rtol=1e-15)
        pts = s[:, None] * D
        np.testing.assert_allclose(np.einsum("ki,ij,kj->k", pts, P_ELLIPSE, pts), level,
                                   rtol=1e-13)
    # the box cuts the rays; a single direction gives a float
    assert doa.ray_exit(None, np.diag([0.25, 1.0]), [1.0, 0.0]) == pytest.approx(2.0)
    assert doa.ray_exit(None, np.diag([0.25, 1.0]), [2.0, 0.0], xbar=[1.5, 3.0]) == 0.75
    # an indefinite form: the ray along the negative direction never leaves
    s = doa.ray_exit(MODEL, np.diag([1.0, -1.0]), [[1.0, 0.0], [0.0, 1.0]])
    assert s[0] == pytest.approx(1.0) and s[1] == np.inf
    assert doa.ray_exit(None, np.diag([1.0, -1.0]), [0.0, 1.0], xbar=[1.0, 2.0]) == 2.0


def test_ray_exit_fuzzy_with_constant_P_is_the_quadratic_one():
    D = _unit_rays(36, 0.05)
    exact = doa.ray_exit(None, P_ELLIPSE, D)
    for xbar in (None, [2.0, 3.0]):  # the ellipse lies inside this box
        s = doa.ray_exit(MODEL, _constant(P_ELLIPSE), D, xbar=xbar)
        np.testing.assert_allclose(s, exact, rtol=0, atol=1e-13)
    # refine=False: the first of the samples s_max j / samples with V > level
    s = doa.ray_exit(MODEL, _constant(P_ELLIPSE), D, xbar=[2.0, 3.0], samples=400,
                     refine=False)
    reach = 1.0 / np.max(np.abs(D) / [2.0, 3.0], axis=1)
    assert np.all(s >= exact) and np.all(s - exact <= reach / 400 * (1 + 1e-12))


def test_ray_exit_fuzzy_against_brentq(design_l):
    from scipy.optimize import brentq

    D = _unit_rays(12, 0.1)
    s = doa.ray_exit(MODEL, design_l, D, xbar=EX.xbar)
    for d, sj in zip(D, s):
        smax = 1.0 / np.max(np.abs(d) / EX.xbar)
        ref = brentq(lambda t, d=d: doa.lyapunov_values(MODEL, design_l, [t * d])[0] - 1.0,
                     1e-6, smax, xtol=1e-14)
        assert sj == pytest.approx(ref, abs=1e-12)
    np.testing.assert_allclose(doa.lyapunov_values(MODEL, design_l, s[:, None] * D), 1.0,
                               rtol=1e-12)
    # without the box, the bound from the smallest eigenvalue of the P_i gives the same
    np.testing.assert_allclose(doa.ray_exit(MODEL, design_l.P, D), s, atol=1e-12)


def test_ray_exit_refine_false_is_the_first_sample_outside(design_l):
    D = _unit_rays(72)
    reach = 1.0 / np.max(np.abs(D) / EX.xbar, axis=1)
    steps = np.linspace(0.0, 1.0, 1601)[1:]
    pts = (steps[None, :, None] * reach[:, None, None] * D[:, None, :]).reshape(-1, 2)
    V = doa.lyapunov_values(MODEL, design_l.P, pts).reshape(len(D), len(steps))
    first = np.where(V.max(axis=1) > 1.0, steps[np.argmax(V > 1.0, axis=1)] * reach, reach)
    s = doa.ray_exit(MODEL, design_l, D, xbar=EX.xbar, samples=1600, refine=False)
    np.testing.assert_array_equal(s, first)


def test_ray_exit_finds_the_first_of_several_crossings():
    # V(s e_1) = s^2 (0.01 + 0.99 h_1(s e_1)) crosses the level 1 near 1.03, 4.28, 5.05
    P = np.stack([np.eye(2), 0.01 * np.eye(2)])
    s = doa.ray_exit(MODEL, P, [[1.0, 0.0]], xbar=[8.0, 8.0])[0]
    grid = np.linspace(0.0, s, 2001)
    V = doa.lyapunov_values(MODEL, P, np.column_stack([grid, 0 * grid]))
    assert 1.0 < s < 1.1 and V[-1] == pytest.approx(1.0) and np.all(V[:-1] < 1.0)
    # a ray that stays in the set up to the box gives the distance to the box
    assert doa.ray_exit(MODEL, _constant(0.01 * np.eye(2)), [[0.0, 1.0]],
                        xbar=[1.0, 2.0])[0] == 2.0


def test_ray_exit_bad_input(design_l):
    with pytest.raises(TypeError, match="model must be a tsfuzzy.TSModel"):
        doa.ray_exit("model", P_ELLIPSE, [1.0, 0.0])
    with pytest.raises(ValueError, match="model is required"):
        doa.ray_exit(None, design_l, [1.0, 0.0])
    with pytest.raises(ValueError, match="model is required"):
        doa.ray_exit(None, _constant(P_ELLIPSE), [1.0, 0.0])
    with pytest.raises(ValueError, match="P must be symmetric"):
        doa.ray_exit(None, [[1.0, 0.5], [0.0, 1.0]], [1.0, 0.0])
    with pytest.raises(ValueError, match=r"P must have shape \(2, 2\)"):
        doa.ray_exit(MODEL, np.eye(3), [1.0, 0.0])
    with pytest.raises(TypeError, match="P must be"):
        doa.ray_exit(None, "P", [1.0, 0.0])
    with pytest.raises(ValueError, match="directions must have shape"):
        doa.ray_exit(MODEL, design_l, [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="directions must be nonzero"):
        doa.ray_exit(MODEL, design_l, [[1.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match="level must be"):
        doa.ray_exit(MODEL, design_l, [1.0, 0.0], level=0.0)
    with pytest.raises(ValueError, match="samples must be"):
        doa.ray_exit(MODEL, design_l, [1.0, 0.0], samples=0)
    with pytest.raises(TypeError, match="refine must be"):
        doa.ray_exit(MODEL, design_l, [1.0, 0.0], refine="yes")
    with pytest.raises(ValueError, match="xtol must be"):
        doa.ray_exit(MODEL, design_l, [1.0, 0.0], xtol=-1.0)
    with pytest.raises(ValueError, match="xbar must"):
        doa.ray_exit(MODEL, design_l, [1.0, 0.0], xbar=[1.0, 0.0])
    with pytest.raises(ValueError, match="positive definite"):
        doa.ray_exit(MODEL, _constant(np.diag([1.0, -1.0])), [1.0, 0.0])
