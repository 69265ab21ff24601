"""Tests of the input checks: every public function rejects bad input with a clear error.

Each case asserts the exception type (``ValueError`` for bad values and shapes,
``TypeError`` for wrong kinds of object) and that the message names the offending
argument, as promised by :mod:`tsfuzzy._validation`. Covered: :class:`tsfuzzy.TSModel`
(eq. TS-model and the simplex property of section 2), :func:`tsfuzzy.design_global`
and :func:`tsfuzzy.design_flf_nullsum` (Theorem 2's ``alpha > 0`` and the bounds of
eq. prop_der_mf) and :func:`tsfuzzy.derivative_vertices` (eq. exact_poly).
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples

A2 = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [-2.0, -1.0]]])  # r=2, n=2
B2 = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])  # m=1


def _with(arr, index, value):
    out = np.array(arr, dtype=float)
    out[index] = value
    return out


def _uniform(x):
    return np.array([0.5, 0.5])


# -- TSModel ---------------------------------------------------------------------------------

@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        pytest.param({"A": np.zeros((2, 2, 3)), "B": B2}, ValueError, r"\bA\b",
                     id="A-not-square"),
        pytest.param({"A": np.zeros((2, 2)), "B": B2}, ValueError, r"\bA\b", id="A-2d"),
        pytest.param({"A": A2, "B": np.zeros((2, 3, 1))}, ValueError, r"\bB\b",
                     id="B-rows-mismatch"),
        pytest.param({"A": A2, "B": np.zeros((3, 2, 1))}, ValueError, r"\bB\b",
                     id="B-different-r"),
        pytest.param({"A": np.zeros((0, 2, 2)), "B": np.zeros((0, 2, 1))}, ValueError,
                     r"\bA\b.*r >= 1|r = 0", id="r-zero"),
        pytest.param({"A": _with(A2, (0, 1, 1), np.nan), "B": B2}, ValueError,
                     r"\bA\b.*NaN", id="A-nan"),
        pytest.param({"A": A2, "B": _with(B2, (1, 0, 0), np.inf)}, ValueError,
                     r"\bB\b.*inf", id="B-inf"),
        pytest.param({"A": "A2", "B": B2}, TypeError, r"\bA\b", id="A-string"),
        pytest.param({"A": A2, "B": B2, "membership": [0.5, 0.5]}, TypeError, "membership",
                     id="membership-not-callable"),
        pytest.param({"A": A2, "B": B2, "gradient": np.zeros((2, 2))}, TypeError, "gradient",
                     id="gradient-not-callable"),
        pytest.param({"A": A2, "B": B2, "membership": lambda x: np.array([0.2, 0.3, 0.5])},
                     ValueError, "membership", id="membership-3-values-for-r2"),
        pytest.param({"A": A2, "B": B2, "membership": lambda x: np.array([0.5, 0.6])},
                     ValueError, "membership", id="membership-sum-not-one"),
        pytest.param({"A": A2, "B": B2, "membership": lambda x: np.array([1.5, -0.5])},
                     ValueError, "membership", id="membership-negative"),
        pytest.param({"A": A2, "B": B2, "membership": _uniform, "gradient": lambda x: np.zeros(2)},
                     ValueError, "gradient", id="gradient-wrong-shape"),
        pytest.param({"A": A2, "B": B2, "gradient": lambda x: np.zeros((2, 3))},
                     ValueError, "gradient", id="gradient-wrong-columns"),
    ],
)
def test_tsmodel_rejects_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        tsf.TSModel(**kwargs)


def test_tsmodel_accepts_the_valid_counterparts():
    # Sanity: the same data without the defect is accepted.
    model = tsf.TSModel(A2, B2, membership=_uniform, gradient=lambda x: np.zeros((2, 2)))
    assert (model.r, model.n, model.m) == (2, 2, 1)


# -- design_global / design_flf_nullsum ---------------------------------------------------------

@pytest.fixture(scope="module")
def model():
    return examples.stabilization_example(0.0, 1.0)


@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        pytest.param({"alpha": 0.0, "phi": 1.0}, ValueError, "alpha", id="alpha-zero"),
        pytest.param({"alpha": -0.04, "phi": 1.0}, ValueError, "alpha", id="alpha-negative"),
        pytest.param({"alpha": np.nan, "phi": 1.0}, ValueError, "alpha", id="alpha-nan"),
        pytest.param({"alpha": "0.04", "phi": 1.0}, TypeError, "alpha", id="alpha-string"),
        pytest.param({"alpha": 0.04, "lower": [-1.0, 0.5], "upper": [1.0, 0.2]}, ValueError,
                     "lower", id="lower-above-upper"),
        pytest.param({"alpha": 0.04, "lower": [0.1, 0.2], "upper": [1.0, 1.0]}, ValueError,
                     "lower", id="empty-polytope-all-lower-positive"),
        pytest.param({"alpha": 0.04, "phi": [1.0, 1.0, 1.0]}, ValueError, "phi",
                     id="phi-wrong-length"),
        pytest.param({"alpha": 0.04, "phi": -1.0}, ValueError, "phi", id="phi-negative"),
        pytest.param({"alpha": 0.04, "phi": 1.0, "lower": [-1.0, -1.0]}, ValueError, "phi",
                     id="phi-and-lower"),
        pytest.param({"alpha": 0.04, "lower": [-1.0, -1.0]}, ValueError, "upper",
                     id="lower-only"),
        pytest.param({"alpha": 0.04}, ValueError, "phi", id="no-bounds"),
        pytest.param({"alpha": 0.04, "phi": 1.0, "derivative_gain": "yes"}, TypeError,
                     "derivative_gain", id="derivative-gain-not-bool"),
    ],
)
def test_design_global_rejects_bad_input(model, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        tsf.design_global(model, **kwargs)


@pytest.mark.parametrize("design", [
    lambda m: tsf.design_global(m, alpha=0.04, phi=1.0),
    lambda m: tsf.design_flf_nullsum(m, alpha=0.04, phi=1.0),
    lambda m: tsf.design_quadratic(m),
], ids=["global", "nullsum", "quadratic"])
@pytest.mark.parametrize("not_a_model", [None, {"A": A2, "B": B2}, (A2, B2)],
                         ids=["None", "dict", "tuple"])
def test_designs_reject_non_models(design, not_a_model):
    with pytest.raises(TypeError, match="model"):
        design(not_a_model)


@pytest.mark.parametrize(
    "alpha,phi,exc,match",
    [
        pytest.param(0.04, -1.0, ValueError, "phi", id="phi-negative"),
        pytest.param(0.04, [1.0, -0.5], ValueError, "phi", id="phi-one-negative"),
        pytest.param(0.04, [1.0, 1.0, 1.0], ValueError, "phi", id="phi-wrong-length"),
        pytest.param(0.04, [1.0, np.nan], ValueError, "phi", id="phi-nan"),
        pytest.param(0.0, 1.0, ValueError, "alpha", id="alpha-zero"),
    ],
)
def test_design_flf_nullsum_rejects_bad_input(model, alpha, phi, exc, match):
    with pytest.raises(exc, match=match):
        tsf.design_flf_nullsum(model, alpha=alpha, phi=phi)


def test_margin_tol_must_be_positive(model):
    with pytest.raises(ValueError, match="margin_tol"):
        tsf.design_quadratic(model, margin_tol=-1.0)


def test_check_decrease_rejects_non_designs():
    with pytest.raises(TypeError, match="design"):
        tsf.check_decrease("not a design")


# -- derivative_vertices -----------------------------------------------------------------------

@pytest.mark.parametrize(
    "args,kwargs,match",
    [
        pytest.param(([-1.0, 0.5], [1.0, 0.2]), {}, "lower", id="lower-above-upper"),
        pytest.param(([0.1, 0.2], [1.0, 1.0]), {}, "lower", id="empty-lower-positive"),
        pytest.param(([-2.0, -2.0], [-1.0, -1.0]), {}, "upper", id="empty-upper-negative"),
        pytest.param(([-1.0, np.nan], [1.0, 1.0]), {}, "lower", id="lower-nan"),
        pytest.param(([-1.0, -1.0], [1.0, np.inf]), {}, "upper", id="upper-inf"),
        pytest.param(([-1.0, -1.0], [1.0, 1.0, 1.0]), {}, "lower and upper",
                     id="length-mismatch"),
        pytest.param((-1.0, 1.0), {}, r"\br\b", id="scalars-without-r"),
        pytest.param((-1.0, 1.0), {"r": 0}, r"\br\b", id="r-zero"),
        pytest.param(([-1.0, -1.0], [1.0, 1.0]), {"r": 3}, "lower", id="r-disagrees"),
    ],
)
def test_derivative_vertices_rejects_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        tsf.derivative_vertices(*args, **kwargs)


def test_derivative_vertices_rejects_strings():
    with pytest.raises(TypeError, match="lower"):
        tsf.derivative_vertices("-1", [1.0, 1.0])


@pytest.mark.parametrize("r", [0, -2, 2.5, True])
def test_symmetric_vertex_count_rejects_bad_r(r):
    with pytest.raises(ValueError, match=r"\br\b"):
        tsf.symmetric_vertex_count(r)


# -- the box of the analyses inside the model's region (issue 38, item 6) ---------------------

def test_the_analyses_refuse_an_xbar_beyond_the_region():
    well = examples.double_well().sector  # a sector model on |x_k| <= 1.5, r = 4
    r, n, m = well.model.r, well.model.n, well.model.m
    P = np.stack([np.eye(n)] * r)
    K, L = np.zeros((r, m, n)), np.zeros((r, m, n))
    match = r"xbar\[0\] = 3 exceeds the model's region in coordinate 0: .*xbar\[0\] <= 1\.5"
    with pytest.raises(ValueError, match=match):
        tsf.doa.level_set(well.model, P, [3.0, 1.0], resolution=11)
    with pytest.raises(ValueError, match=match):
        tsf.checks.audit(well.model, K, L, P, phi=1.0, xbar=[3.0, 1.0], resolution=11)
    with pytest.raises(ValueError, match=match):
        tsf.doa.ray_exit(well.model, P, [1.0, 0.0], xbar=[3.0, 1.0])
    # on the region, and without a model, the same boxes are fine
    assert tsf.doa.level_set(well.model, P, well.xbar, resolution=11).inside_box  # x.x <= 1
    assert tsf.doa.ray_exit(None, np.eye(n), [1.0, 0.0], xbar=[3.0, 1.0]) == 1.0
