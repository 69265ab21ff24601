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
