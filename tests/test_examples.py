"""Tests of tsfuzzy.examples: the paper's models and the chapters' random matrices."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import examples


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
