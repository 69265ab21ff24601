"""Tests of :mod:`tsfuzzy.models` and :mod:`tsfuzzy.paper.examples`.

The TS model of the paper's section 2, eq. (TS-model): ``xdot = A(h) x + B(h) u`` with
``A(h) = sum_i h_i A_i``, ``h_i >= 0``, ``sum_i h_i = 1``; and the model of the numerical
example of section 3.1.1 (Lazarini et al. 2021). Bad inputs are tested in
``test_validation.py``.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import tsfuzzy as tsf
from tsfuzzy.paper import examples


def two_rule_membership(x):
    s = np.tanh(x[0])
    return np.array([(1 + s) / 2, (1 - s) / 2])


def two_rule_gradient(x):
    d = 0.5 * (1 - np.tanh(x[0]) ** 2)
    return np.array([[d, 0.0], [-d, 0.0]])


@pytest.fixture
def random_model_data():
    rng = np.random.default_rng(0)
    return rng.standard_normal((3, 4, 4)), rng.standard_normal((3, 4, 2))


def test_sizes_and_repr(random_model_data):
    A, B = random_model_data
    model = tsf.TSModel(A, B)
    assert (model.r, model.n, model.m) == (3, 4, 2)
    assert model.A.shape == (3, 4, 4) and model.B.shape == (3, 4, 2)
    assert not model.has_membership and not model.has_gradient
    assert "r=3" in repr(model) and "n=4" in repr(model) and "m=2" in repr(model)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_blending_is_the_convex_combination(random_model_data, seed):
    A, B = random_model_data
    model = tsf.TSModel(A, B)
    h = np.random.default_rng(seed).dirichlet(np.ones(3))
    assert_allclose(model.A_of(h), sum(h[i] * A[i] for i in range(3)), atol=1e-14)
    assert_allclose(model.B_of(h), sum(h[i] * B[i] for i in range(3)), atol=1e-14)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_blending_at_simplex_vertices_gives_local_models(random_model_data, i):
    A, B = random_model_data
    model = tsf.TSModel(A, B)
    e = np.eye(3)[i]
    assert_allclose(model.A_of(e), A[i])
    assert_allclose(model.B_of(e), B[i])


def test_blending_rejects_wrong_weight_shape(random_model_data):
    model = tsf.TSModel(*random_model_data)
    with pytest.raises(ValueError, match=r"\bh\b"):
        model.A_of([0.5, 0.5])


def test_data_is_copied_and_read_only(random_model_data):
    A, B = random_model_data
    A_in, B_in = A.copy(), B.copy()
    model = tsf.TSModel(A_in, B_in)
    A_in[0, 0, 0] += 100.0
    B_in[0, 0, 0] += 100.0
    assert_array_equal(model.A, A)
    assert_array_equal(model.B, B)
    with pytest.raises(ValueError):
        model.A[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        model.B[0, 0, 0] = 1.0


def test_integer_and_list_input_become_float():
    model = tsf.TSModel([[[0, 1], [-1, 0]]], [[[0], [1]]])
    assert model.A.dtype == float and model.B.dtype == float
    assert (model.r, model.n, model.m) == (1, 2, 1)


def test_memberships_gradients_and_dynamics():
    A = [[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [-2.0, -1.0]]]
    B = [[[0.0], [1.0]], [[0.0], [2.0]]]
    model = tsf.TSModel(A, B, membership=two_rule_membership, gradient=two_rule_gradient)
    assert model.has_membership and model.has_gradient
    x, u = np.array([0.7, -0.3]), np.array([0.4])
    h = model.memberships(x)
    assert_allclose(h, two_rule_membership(x))
    assert_allclose(h.sum(), 1.0)
    assert_allclose(model.gradients(x), two_rule_gradient(x))
    assert_allclose(model.dynamics(x, u), model.A_of(h) @ x + model.B_of(h) @ u)
    # Hand value: h = ((1+tanh .7)/2, (1-tanh .7)/2).
    t = np.tanh(0.7)
    A_h = (1 + t) / 2 * np.array(A[0]) + (1 - t) / 2 * np.array(A[1])
    B_h = (1 + t) / 2 * np.array(B[0]) + (1 - t) / 2 * np.array(B[1])
    assert_allclose(model.dynamics(x, u), A_h @ x + B_h @ u)


def test_memberships_without_functions_raise():
    model = tsf.TSModel(np.zeros((2, 2, 2)), np.zeros((2, 2, 1)))
    with pytest.raises(ValueError, match="membership"):
        model.memberships([0.0, 0.0])
    with pytest.raises(ValueError, match="gradient"):
        model.gradients([0.0, 0.0])


def test_state_shape_checked():
    model = tsf.TSModel(np.zeros((2, 2, 2)), np.zeros((2, 2, 1)),
                        membership=two_rule_membership)
    with pytest.raises(ValueError, match=r"\bx\b"):
        model.memberships([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"\bu\b"):
        model.dynamics([0.0, 0.0], [1.0, 2.0])


# -- the paper's example models -------------------------------------------------------------

@pytest.mark.parametrize("a,b", [(0.0, 1.0), (5.0, 1.5), (10.0, 2.0)])
def test_stabilization_example_matches_paper(a, b):
    model = examples.stabilization_example(a, b)
    assert (model.r, model.n, model.m) == (2, 2, 1)
    assert_array_equal(model.A[0], [[3.6, -1.6], [6.2, -4.3]])
    assert_array_equal(model.A[1], [[-a, -1.6], [6.2, -4.3]])
    assert_array_equal(model.B[0], [[-0.45], [-3.0]])
    assert_array_equal(model.B[1], [[-b], [-3.0]])
    assert not model.has_membership


def test_stabilization_example_first_rule_is_open_loop_unstable():
    # det(A_1) = 3.6 * (-4.3) + 1.6 * 6.2 < 0: a saddle, so a controller is needed.
    A1 = examples.stabilization_example(0.0, 1.0).A[0]
    assert np.linalg.eigvals(A1).real.max() > 0


def test_doa_example_gradients_match_finite_differences():
    ex = examples.doa_example()
    model = ex.model
    assert (model.r, model.n, model.m) == (2, 2, 1)
    rng = np.random.default_rng(0)
    eps = 1e-6
    for x in rng.uniform(-ex.xbar, ex.xbar, size=(5, 2)):
        h = model.memberships(x)
        assert np.all(h >= 0) and np.isclose(h.sum(), 1.0)
        fd = np.stack([(model.memberships(x + eps * e) - model.memberships(x - eps * e))
                       / (2 * eps) for e in np.eye(2)], axis=1)
        assert_allclose(model.gradients(x), fd, atol=1e-8)
        # Each gradient lies in the convex hull of its zeta (here a segment).
        for v in range(2):
            lo, hi = ex.zeta[v].min(axis=0), ex.zeta[v].max(axis=0)
            g = model.gradients(x)[v]
            assert np.all(g >= lo - 1e-12) and np.all(g <= hi + 1e-12)


def test_blend_is_the_convex_combination():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(3, 2, 2))
    w = rng.dirichlet(np.ones(3))
    np.testing.assert_allclose(tsf.models.blend(w, X), sum(w[i] * X[i] for i in range(3)))
    np.testing.assert_allclose(tsf.models.blend(np.stack([w, w]), X)[1],
                               tsf.models.blend(w, X))
    with pytest.raises(ValueError, match="weights"):
        tsf.models.blend([0.5, 0.5], X)


def test_gradients_many_matches_pointwise_with_and_without_broadcasting():
    ex = examples.double_well()
    model = ex.sector.model
    X = np.random.default_rng(1).uniform(-1.4, 1.4, size=(25, 2))
    G = model.gradients_many(X)
    assert G.shape == (25, model.r, 2)
    for k in range(25):
        np.testing.assert_allclose(G[k], model.gradients(X[k]), rtol=1e-12, atol=1e-14)
    # a gradient function that handles one state only is evaluated point by point
    pointwise = tsf.TSModel(model.A, model.B, membership=model.memberships,
                            gradient=lambda x: model.gradients(np.asarray(x).reshape(2)))
    np.testing.assert_allclose(pointwise.gradients_many(X), G, rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match="X must have shape"):
        model.gradients_many(X[:, :1])


def test_a_broadcasting_membership_is_compared_pointwise_once():
    """memberships_many compares the batch answer with the pointwise one the first time
    only; a function that does not broadcast is evaluated point by point every time."""
    import numpy as np

    import tsfuzzy as tsf

    calls = {"batch": 0, "point": 0}

    def h(x):
        x = np.asarray(x)
        calls["batch" if x.ndim == 2 else "point"] += 1
        s = 0.5 * (1 + np.sin(x[0]))
        return np.array([s, 1 - s])

    model = tsf.TSModel(np.zeros((2, 2, 2)), np.ones((2, 2, 1)), membership=h)
    X = np.random.default_rng(0).uniform(-1, 1, (10, 2))
    calls.update(batch=0, point=0)
    first = model.memberships_many(X)
    assert calls == {"batch": 1, "point": 3}
    for _ in range(3):
        np.testing.assert_array_equal(model.memberships_many(X), first)
    assert calls == {"batch": 4, "point": 3}
    np.testing.assert_allclose(first, [model.memberships(x) for x in X])

    def scalar_only(x):  # math on floats: no broadcasting
        import math
        s = 0.5 * (1 + math.sin(float(x[0])))
        return np.array([s, 1 - s])

    plain = tsf.TSModel(np.zeros((2, 2, 2)), np.ones((2, 2, 1)), membership=scalar_only)
    for _ in range(2):
        np.testing.assert_allclose(plain.memberships_many(X), first)


def test_a_batch_that_disagrees_is_never_taken():
    import numpy as np

    import tsfuzzy as tsf

    def h(x):  # right pointwise, wrong on a batch (sums over the states)
        x = np.asarray(x)
        s = 0.5 * (1 + np.sin(x[0] if x.ndim == 1 else x[0] * 0 + x[0].mean()))
        return np.array([s, 1 - s])

    model = tsf.TSModel(np.zeros((2, 2, 2)), np.ones((2, 2, 1)), membership=h)
    X = np.random.default_rng(1).uniform(-1, 1, (10, 2))
    for _ in range(2):
        np.testing.assert_allclose(model.memberships_many(X),
                                   [model.memberships(x) for x in X])
