"""Sector-nonlinearity models (tsfuzzy.sector, issue 29 item 1).

On the Duffing-like double well (z1 = x1^2, z2 = x2^2 on |x| <= 1.5, four rules) and on
the textbook pendulum's exact sector model (|x1| <= 88 degrees, and close to pi/2):
the TS model reproduces the plant's field to rounding at random points of the region,
the memberships sum to one and lie in [0, 1] inside, the gradients match finite
differences, zeta holds the gradients, the bounds say how they were obtained; and every
bad input is refused with the argument's name.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples
from tsfuzzy.sector import sector_model

W = 1.5
A_WELL = [[[0.0, 1.0], [1.0, -1.0]], [[0.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]]
B_WELL = [[0.0], [1.0]]
PREMISES = [lambda x: x[0] ** 2, lambda x: x[1] ** 2]
GRADIENTS = [lambda x: np.array([2 * x[0], 0.0 * x[0]]),
             lambda x: np.array([0.0 * x[1], 2 * x[1]])]
REGION = [[-W, -W], [W, W]]


def _well_field(x, u):
    return np.array([x[1], x[0] - x[0] ** 3 - x[1] - x[1] ** 3 + u[0]])


@pytest.fixture(scope="module")
def well():
    return examples.double_well()


@pytest.fixture(scope="module")
def pendulum():
    return examples.inverted_pendulum()


def _random_points(region, k, seed=0):
    rng = np.random.default_rng(seed)
    region = np.asarray(region)
    return rng.uniform(region[0], region[1], (k, region.shape[1])), rng.normal(size=(k, 1))


@pytest.mark.parametrize("which", ["well", "pendulum", "pendulum near pi/2"])
def test_the_model_is_the_plant_on_its_region(which, well, pendulum):
    if which == "well":
        ex = well
    elif which == "pendulum":
        ex = pendulum
    else:
        ex = examples.inverted_pendulum(angle=np.pi / 2 - 1e-3, velocity=2.0)
    sm = ex.sector
    assert sm.model.r == 4 and sm.model.region is sm.model.region
    X, U = _random_points(sm.region, 400)
    U = 10 * U
    H = sm.memberships_many(X)
    assert np.all(H >= -1e-15) and np.all(H <= 1 + 1e-15)
    np.testing.assert_allclose(H.sum(axis=1), 1.0, atol=1e-14)
    for x, u, h in zip(X, U, H):
        xdot = sm.model.dynamics(x, u)
        ref = ex.plant.field(x, u)
        assert np.abs(xdot - ref).max() <= 1e-12 * (1 + np.abs(ref).max())
        np.testing.assert_allclose(sm.model.memberships(x), h, atol=1e-15)
    # the pointwise and vectorised gradients agree, and match finite differences
    G = sm.gradients_many(X[:50])
    for x, g in zip(X[:50], G):
        np.testing.assert_allclose(sm.model.gradients(x), g, atol=1e-13)
        step = 1e-6
        fd = np.column_stack([(sm.model.memberships(x + step * e)
                               - sm.model.memberships(x - step * e)) / (2 * step)
                              for e in np.eye(2)])
        np.testing.assert_allclose(g, fd, atol=1e-6 * (1 + np.abs(g).max()))
    assert sm.gradient_error < 1e-8


def test_the_well_with_given_bounds_checks_them(well):
    given = sector_model(A_WELL, B_WELL, PREMISES, GRADIENTS, REGION,
                         bounds=[(0.0, 2.25), (0.0, 2.25)])
    assert all(p.startswith("given, checked on a grid of 141 x 141")
               for p in given.provenance)
    # the book's double well, from its equations: the same bounds, proven
    sm = well.sector
    np.testing.assert_array_equal(sm.bounds, [[0.0, 2.25], [0.0, 2.25]])
    np.testing.assert_array_equal(sm.model.A, given.model.A)
    assert all(p.startswith("proven: interval arithmetic") for p in sm.provenance)
    np.testing.assert_array_equal(sm.corners, [[1, 1], [1, 0], [0, 1], [0, 0]])
    # rule (1, 1) is the corner z = (2.25, 2.25)
    np.testing.assert_allclose(sm.model.A[0], [[0, 1], [1 - 2.25, -1 - 2.25]])
    np.testing.assert_allclose(sm.model.A[3], [[0, 1], [1, -1]])
    # at x = 0 every premise is at its lower bound: rule (0, 0) alone
    np.testing.assert_allclose(sm.model.memberships([0.0, 0.0]), [0, 0, 0, 1])


def test_found_bounds_are_a_widened_estimate():
    sm = sector_model(A_WELL, B_WELL, PREMISES, GRADIENTS, REGION, resolution=31,
                      margin=0.1)
    np.testing.assert_allclose(sm.bounds, [[-0.225, 2.475], [-0.225, 2.475]])
    assert sm.provenance[0] == ("estimate: sampled on a grid of 31 x 31 points of the "
                                "region, widened by 10 % of the sampled range on each side")
    mixed = sector_model(A_WELL, B_WELL, PREMISES, GRADIENTS, REGION, resolution=31,
                         bounds=[(0.0, 2.25), None])
    assert mixed.provenance[0].startswith("given") and mixed.provenance[1].startswith(
        "estimate")


def test_callables_and_coefficients_give_the_same_model(well):
    def A(z):
        return np.array([[0.0, 1.0], [1.0 - z[0], -1.0 - z[1]]])

    def B(z):
        return np.array([[0.0], [1.0]])

    sm = sector_model(A, B, PREMISES, GRADIENTS, REGION, bounds=[(0, 2.25), (0, 2.25)])
    np.testing.assert_allclose(sm.model.A, well.sector.model.A)
    np.testing.assert_allclose(sm.model.B, well.sector.model.B)


def test_zeta_holds_the_gradients_on_the_box(well, pendulum):
    sampled = sector_model(A_WELL, B_WELL, PREMISES, GRADIENTS, REGION,
                           bounds=[(0.0, 2.25), (0.0, 2.25)])
    assert sampled.zeta_provenance.startswith("estimate")
    for sm in (well.sector, pendulum.sector, sampled):
        assert sm.zeta_provenance.startswith(("estimate", "proven: interval arithmetic"))
        assert tsf.gradients.check_zeta(sm.model, sm.zeta, sm.xbar, resolution=41) == 0.0
        inputs = sm.local_inputs
        assert set(inputs) == {"xbar", "zeta"} and len(inputs["zeta"]) == 4
    np.testing.assert_allclose(well.sector.xbar, [W, W])
    # the well's h_v depend on both states: each zeta[v] is the 4 corners of a box
    assert all(z.shape == (4, 2) for z in well.sector.zeta)


def test_a_region_off_the_origin_has_no_theorem3_box():
    sm = sector_model(A_WELL, B_WELL, PREMISES, GRADIENTS, [[0.5, 0.5], [1.5, 1.5]],
                      resolution=11)
    assert sm.xbar is None and sm.zeta is None and "origin" in sm.zeta_provenance
    with pytest.raises(ValueError, match="no box"):
        sm.local_inputs  # noqa: B018


def test_outside_the_region_the_memberships_say_so(well):
    with pytest.raises(ValueError, match="outside the model's region"):
        well.sector.model.memberships([1.6, 0.0])
    assert well.sector.model.in_region([1.0, 1.0]) is True


def test_design_local_runs_on_a_sector_model_without_hand_written_inputs(well):
    # Theorem 3's xbar and zeta come with the model (only the structure is tested here)
    inputs = well.sector.local_inputs
    _, phi, _, _, zeta = tsf.local.check_local_inputs(
        well.sector.model, 1.0, 0.8, inputs["xbar"], inputs["zeta"])
    assert len(zeta) == 4 and phi.shape == (4,)


# -- bad input --------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, exc, match", [
    ({"region": [[-1.0, 1.0], [1.0, 1.0]]}, ValueError, "lo < hi.*coordinate 1"),
    ({"region": [[-1.0, -1.0, 0.0], [1.0, 1.0, 1.0]]}, ValueError, "A_of_z"),
    ({"A_of_z": np.zeros((3, 3, 3))}, ValueError, "A_of_z must be"),
    ({"A_of_z": np.zeros((2, 2, 2))}, ValueError, r"A_of_z .*\(3, 2, 2\)"),
    ({"A_of_z": lambda z: np.zeros((3, 3))}, ValueError, "A_of_z"),
    ({"A_of_z": lambda z: np.array([[0, 1], [z[0] ** 2, 0]])}, ValueError,
     "A_of_z must be affine in z"),
    ({"B_of_z": np.zeros((3, 1))}, ValueError, "B_of_z"),
    ({"premises": [lambda x: np.nan * x[0], PREMISES[1]]}, ValueError,
     r"premises\[0\] returned NaN"),
    ({"premises": [PREMISES[0], 3.0]}, TypeError, r"premises\[1\] must be callable"),
    ({"premises": [PREMISES[0], lambda x: 1.0]}, ValueError, r"premises\[1\] is constant"),
    ({"gradients": GRADIENTS[:1]}, ValueError, "one callable per premise"),
    ({"gradients": [lambda x: np.array([-3 * 2 * x[0], 0 * x[0]]), GRADIENTS[1]]},
     ValueError, r"gradients\[0\] disagrees with finite differences"),
    ({"gradients": [lambda x: np.array([np.nan, 0.0]), GRADIENTS[1]]}, ValueError,
     r"gradients\[0\] returned NaN"),
    ({"bounds": [(0.0, 2.0), (0.0, 2.25)]}, ValueError,
     r"bounds\[0\] = \(0, 2\) does not hold premises\[0\].*outside by 0.25"),
    ({"bounds": [(1.0, 1.0), None]}, ValueError, r"bounds\[0\] must have a_j < b_j"),
    ({"bounds": [(0.0, 2.25)]}, ValueError, "one entry per premise"),
    ({"margin": -0.1}, ValueError, "margin"),
    ({"resolution": 1}, ValueError, "resolution"),
])
def test_bad_input_is_refused_by_name(kwargs, exc, match):
    args = {"A_of_z": A_WELL, "B_of_z": B_WELL, "premises": PREMISES,
            "gradients": GRADIENTS, "region": REGION, "resolution": 21}
    args.update(kwargs)
    region = args.pop("region")
    with pytest.raises(exc, match=match):
        sector_model(args.pop("A_of_z"), args.pop("B_of_z"), args.pop("premises"),
                     args.pop("gradients"), region, **args)


def test_a_premise_that_raises_propagates_with_the_point():
    def bad(x):
        if x[0] > 1.0:
            raise ZeroDivisionError("my premise")
        return x[0] ** 2

    with pytest.raises(ZeroDivisionError, match="my premise") as info:
        sector_model(A_WELL, B_WELL, [bad, PREMISES[1]], GRADIENTS, REGION, resolution=11)
    assert any("premises[0] at x =" in note for note in info.value.__notes__)
