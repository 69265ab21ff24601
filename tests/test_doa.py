"""Tests of tsfuzzy.doa: the level set Omega*(1), its area, and the audit."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import doa

EX = tsf.examples.doa_example()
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
