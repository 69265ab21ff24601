"""Tests of tsfuzzy.paper.examples: the paper's models and the chapters' random matrices."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples


def test_random_spd_is_symmetric_positive_definite_and_reproducible():
    S = examples.random_spd(np.random.default_rng(3), 4, shift=0.5)
    assert S.shape == (4, 4)
    np.testing.assert_array_equal(S, S.T)
    assert np.linalg.eigvalsh(S).min() >= 0.5 - 1e-12
    # the same draw as G G' + shift I with G from one rng.normal call (chapters 2 and 3)
    rng = np.random.default_rng(3)
    G = rng.normal(size=(4, 4))
    np.testing.assert_array_equal(S, G @ G.T + 0.5 * np.eye(4))
    default = examples.random_spd(np.random.default_rng(3), 4)
    np.testing.assert_allclose(default - S, 3.5 * np.eye(4))


def test_random_spd_rejects_bad_input():
    with pytest.raises(TypeError, match="rng"):
        examples.random_spd(0, 2)
    with pytest.raises(ValueError, match="n"):
        examples.random_spd(np.random.default_rng(), 0)
    with pytest.raises(ValueError, match="shift"):
        examples.random_spd(np.random.default_rng(), 2, shift=-1.0)


def test_the_paper_models():
    m = examples.stabilization_example(2.0, 1.5)
    assert (m.r, m.n, m.m) == (2, 2, 1) and m.A[1][0, 0] == -2.0 and m.B[1][0, 0] == -1.5
    ex = examples.doa_example()
    assert ex.model.has_membership and ex.model.has_gradient
    assert len(ex.zeta) == ex.model.r and ex.xbar.shape == (ex.model.n,)
    assert isinstance(ex.model, tsf.TSModel)


def test_doa_batch_memberships_and_gradients_match_the_model_pointwise():
    model = examples.doa_example().model
    rng = np.random.default_rng(5)
    X = rng.uniform(-3 * np.pi, 3 * np.pi, size=(200, 2))
    H = examples.doa_memberships(X)
    G = examples.doa_gradients(X)
    assert H.shape == (200, model.r) and G.shape == (200, model.r, model.n)
    for k, x in enumerate(X):
        np.testing.assert_allclose(H[k], model.memberships(x), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(G[k], model.gradients(x), rtol=1e-14, atol=1e-15)
    # lists are accepted; one state is an (1, 2) array
    assert examples.doa_memberships([[0.0, 1.0]]).tolist() == [[0.5, 0.5]]
    assert examples.doa_gradients(np.zeros((0, 2))).shape == (0, 2, 2)


def test_doa_batch_functions_reject_bad_states():
    for fn in (examples.doa_memberships, examples.doa_gradients):
        with pytest.raises(ValueError, match=r"X must have shape \(N, 2\)"):
            fn([0.0, 1.0])
        with pytest.raises(ValueError, match=r"X must have shape \(N, 2\)"):
            fn(np.zeros((3, 3)))
        with pytest.raises(ValueError, match="X has NaN"):
            fn([[np.nan, 0.0]])
        with pytest.raises(TypeError, match="X must be"):
            fn("x")


@pytest.mark.parametrize("p, n, m", [(1, 2, 1), (2, 3, 1), (3, 2, 2)])
def test_random_plant_is_its_sector_model_on_the_region(p, n, m):
    ex = examples.random_plant(11, p, n, m)
    model = ex.sector.model
    assert (model.r, model.n, model.m) == (2**p, n, m)
    again = examples.random_plant(11, p, n, m).sector.model
    assert np.array_equal(model.A, again.A) and np.array_equal(model.B, again.B)
    rng = np.random.default_rng(0)
    lo, hi = ex.sector.region
    for _ in range(20):
        x = rng.uniform(lo, hi)
        u = rng.normal(size=m)
        f = ex.plant.field(x, u)
        np.testing.assert_allclose(model.dynamics(x, u), f, rtol=1e-10,
                                   atol=1e-10 * (1 + np.abs(f).max()))
    # the rules share every entry but those the p terms touch
    touched = np.sum(np.ptp(model.A, axis=0) > 0) + np.sum(np.ptp(model.B, axis=0) > 0)
    assert 1 <= touched <= p
    # every premise bound was given exactly and checked
    assert all(word.startswith("given, checked") for word in ex.sector.provenance)
    w = np.array(ex.parameters["half_width"])
    assert np.allclose(hi, w) and np.allclose(lo, -w)
    assert len(ex.parameters["terms"]) == p


def test_random_plant_draws_its_scales_in_range_and_differs_by_seed():
    lo_w, hi_w = examples.PLANT_SCALES["half_width"]
    lo_f, hi_f = examples.PLANT_SCALES["frequency"]
    plants = [examples.random_plant(s, 2, 3, 1) for s in range(5)]
    for ex in plants:
        assert all(lo_w <= w <= hi_w for w in ex.parameters["half_width"])
        assert lo_f <= ex.parameters["frequency"] <= hi_f
    assert not np.array_equal(plants[0].sector.model.A, plants[1].sector.model.A)


@pytest.mark.parametrize("args, match", [((-1, 1, 2, 1), "seed"), ((0, 0, 2, 1), "p must"),
                                         ((0, 1, 0, 2), "n must"), ((0, 1, 2, 1.5), "m must")])
def test_random_plant_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        examples.random_plant(*args)


def test_plant_terms_bounds_hold_on_their_range():
    for kind, (f, df, c, (a, b)) in examples.PLANT_TERMS.items():
        s = np.linspace(-c, c, 2001)
        z = f(s)
        assert a - 1e-12 <= z.min() and z.max() <= b + 1e-12, kind
        assert z.min() - a < 1e-3 and b - z.max() < 1e-3, kind  # the bounds are tight
        h = 1e-6
        fd = (f(s[1:-1] + h) - f(s[1:-1] - h)) / (2 * h)
        np.testing.assert_allclose(df(s[1:-1]), fd, atol=1e-6, err_msg=kind)


def test_pendulum_plant_from_its_equations_is_the_textbook_formula():
    """The pendulum's plant, derived from its SymPy equations, is Tanaka and Wang's
    formula at states and inputs (small angles, where sinc needs its series, included),
    one state at a time and broadcast over many."""
    ex = examples.inverted_pendulum()
    c = examples.PENDULUM
    aml = c["a"] * c["m"] * c["l"]
    rng = np.random.default_rng(5)
    X = np.column_stack([np.concatenate([rng.uniform(-1.5, 1.5, 40), [0.0, 1e-9, -1e-5]]),
                         rng.uniform(-4, 4, 43)])
    U = rng.uniform(-50, 50, (43, 1))
    s, co = np.sin(X[:, 0]), np.cos(X[:, 0])
    want = np.column_stack([X[:, 1], (c["g"] * s - aml * X[:, 1] ** 2 * s * co
                                      - c["a"] * co * U[:, 0])
                            / (4 * c["l"] / 3 - aml * co ** 2)])
    np.testing.assert_allclose(ex.plant.field_many(X, U), want, rtol=1e-13, atol=1e-13)
    for x, u, w in zip(X[::7], U[::7], want[::7], strict=True):
        np.testing.assert_allclose(ex.plant.field(x, u), w, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(ex.sector.model.dynamics(x, u), w, rtol=1e-10,
                                   atol=1e-10)