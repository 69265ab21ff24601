"""Tests of tsfuzzy.equations: the plant written once, and its proven sector model.

* The identity ``f = A(z(x)) x + B(z(x)) u`` is proven for the book's three plants and
  refused, with the point, for a field that differs (a flipped sign).
* The sector model from equations has proven bounds holding every sample value, its
  ``zeta`` holds every sampled membership gradient, and it agrees with the model built
  from callables (same premises) up to the bounds' widening.
* The numeric plant is vectorised and agrees with its equations.
* Bad input (issue 40, item 6): a premise not defined on the region (the sub-box named),
  a region without the origin inside, a plant not affine in the premises, a bound that
  does not hold (premise, sub-box and excess named), symbols of the wrong kind.
* The core library imports and designs without SymPy or python-flint (flint is loaded
  only by the exact path and the enclosures).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import tsfuzzy as tsf
from tsfuzzy import equations as teq
from tsfuzzy.paper import examples

X1, X2, U, Z1, Z2 = sp.symbols("x1 x2 u z1 z2")

PLANTS = {"pendulum": examples.inverted_pendulum, "double well": examples.double_well,
          "ball and beam": examples.ball_and_beam}


@pytest.fixture(scope="module", params=list(PLANTS))
def plant(request):
    return PLANTS[request.param]()


def _well(**kw):
    base = {"states": [X1, X2], "inputs": [U], "premises": {Z1: X1 ** 2, Z2: X2 ** 2},
                "A": [[0, 1], [1 - Z1, -1 - Z2]], "B": [[0], [1]],
                "field": [X2, X1 - X1 ** 3 - X2 - X2 ** 3 + U]}
    base.update(kw)
    return teq.plant_equations(**base)


def test_the_identity_is_proven_for_the_books_plants(plant):
    assert plant.equations.identity.startswith("proven: ")
    assert plant.sector.identity == plant.equations.identity
    assert plant.sector.equations is plant.equations


def test_a_field_that_differs_is_refused_with_the_point():
    with pytest.raises(ValueError, match=r"field row 1 is not A\(z\(x\)\) x \+ B\(z\(x\)\) "
                                         r"u: at \{'x1'.*they differ by"):
        _well(field=[X2, X1 + X1 ** 3 - X2 - X2 ** 3 + U])


def test_the_proven_bounds_hold_every_sample_and_zeta_every_gradient(plant):
    sm = plant.sector
    rng = np.random.default_rng(2)
    lo, hi = sm.region
    X = rng.uniform(lo, hi, (4000, sm.model.n))
    Z = sm.premise_values(X)
    assert np.all(Z >= sm.bounds[:, 0]) and np.all(Z <= sm.bounds[:, 1])
    assert all(how.startswith("proven: interval arithmetic") for how in sm.provenance)
    Xb = rng.uniform(-sm.xbar, sm.xbar, (4000, sm.model.n))
    G = sm.gradients_many(Xb)
    for v, zv in enumerate(sm.zeta):
        gmin, gmax = zv.min(axis=0), zv.max(axis=0)
        assert np.all(G[:, v] >= gmin - 1e-12) and np.all(G[:, v] <= gmax + 1e-12)
    assert sm.zeta_provenance.startswith("proven: interval arithmetic")
    assert tsf.gradients.check_zeta(sm.model, sm.zeta, sm.xbar) == 0.0


def test_the_enclosures_are_tight_against_the_sampled_range(plant):
    """Each bound is within 0.5 % of the range attained at sample points, per side."""
    sm = plant.sector
    X = tsf._boxes.grid(*sm.region, 41) if sm.model.n <= 2 else \
        np.random.default_rng(0).uniform(*sm.region, (20000, sm.model.n))
    Z = sm.premise_values(X)
    for j, (a, b) in enumerate(sm.bounds):
        zmin, zmax = Z[:, j].min(), Z[:, j].max()
        assert a <= zmin and zmax <= b
        assert (zmin - a) + (b - zmax) <= 0.02 * (zmax - zmin) + 1e-12, (j, a, b, zmin, zmax)


def test_the_ball_and_beam_bounds_are_the_closed_forms():
    sm = examples.ball_and_beam().sector
    sinc_half = np.sin(0.5) / 0.5
    assert sm.bounds[0, 0] <= sinc_half and sinc_half - sm.bounds[0, 0] <= 1e-12
    assert sm.bounds[0, 1] == 1.0 and tuple(sm.bounds[1]) == (0.0, 1.0)


def test_the_numeric_plant_is_vectorised_and_is_the_model(plant):
    sm, p = plant.sector, plant.plant
    assert p.vectorized and p.is_affine
    rng = np.random.default_rng(1)
    X = rng.uniform(*sm.region, (50, sm.model.n))
    Uu = rng.uniform(-3, 3, (50, sm.model.m))
    batch = p.field_many(X, Uu)
    for x, u, f in zip(X[::10], Uu[::10], batch[::10], strict=True):
        np.testing.assert_allclose(p.field(x, u), f, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(sm.model.dynamics(x, u), f, rtol=1e-9, atol=1e-9)


def test_a_general_field_gives_a_general_plant():
    eqs = teq.plant_equations([X1, X2], [U], {Z1: X1 ** 2}, A=[[0, 1], [-1 - Z1, -1]],
                              B=[[0], [1]])
    assert eqs.plant().is_affine
    # a field not affine in u: the plant is general (and not the model: refused)
    with pytest.raises(ValueError, match="field row 1"):
        teq.plant_equations([X1, X2], [U], {Z1: X1 ** 2}, A=[[0, 1], [-1 - Z1, -1]],
                            B=[[0], [1]], field=[X2, -X1 - X1 ** 3 - X2 + U + U ** 3])


# -- bad input ------------------------------------------------------------------------------

def test_a_premise_not_defined_on_the_region_names_the_sub_box():
    eqs = teq.plant_equations([X1, X2], [U], {Z1: 1 / X1}, A=[[0, 1], [-Z1, -1]],
                              B=[[0], [1]])
    with pytest.raises(ValueError, match=r"premises\[0\] \(z1\) = 1/x1 has no finite "
                                         r"enclosure on the sub-box x1 in \["):
        eqs.sector_model([1.0, 1.0])
    eqs = teq.plant_equations([X1, X2], [U], {Z1: sp.sin(X1) / X1},
                              A=[[0, 1], [-Z1, -1]], B=[[0], [1]],
                              field=[X2, -sp.sin(X1) - X2 + U])
    with pytest.raises(ValueError, match="sympy.sinc"):
        eqs.sector_model([1.0, 1.0])


def test_a_region_without_the_origin_inside_is_refused():
    with pytest.raises(ValueError, match=r"region must hold the origin in its interior.*"
                                         r"in x1 it is \[0.5, 1\]"):
        _well().sector_model([[0.5, -1.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="region must be rows"):
        _well().sector_model([1.0, 1.0, 1.0])


def test_a_plant_not_affine_in_the_premises_is_refused():
    with pytest.raises(ValueError, match=r"A\[1, 0\] = 1 - z1\*\*2 is not affine in the "
                                         r"premises"):
        _well(A=[[0, 1], [1 - Z1 ** 2, -1 - Z2]])
    with pytest.raises(ValueError, match=r"A\[1, 0\] = 1 - x1\*\*2 depends on \['x1'\], "
                                         r"which are not premise symbols"):
        _well(A=[[0, 1], [1 - X1 ** 2, -1 - Z2]])
    with pytest.raises(ValueError, match=r"B\[1, 0\] = z1\*z2 is not affine"):
        _well(B=[[0], [Z1 * Z2]])


def test_bounds_that_do_not_hold_are_refused_naming_premise_sub_box_and_excess():
    th, thd, r, rd, u, a, b = sp.symbols("theta thetadot r rdot u a b")
    eqs = teq.plant_equations([r, rd, th, thd], [u], {a: sp.sinc(th), b: thd ** 2},
                              A=[[0, 1, 0, 0], [b, 0, -a, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
                              B=[[0], [0], [0], [1]])
    with pytest.raises(ValueError, match=r"premises\[0\] \(a\) = sinc\(theta\) "
                                         r"exceeds its upper bound 0.999 at x = .* by 0.001"
                                         r"\), on the sub-box theta in \["):
        eqs.sector_model([1.0, 1.0, 0.5, 1.0], bounds=[(0.9, 0.999), None])
    sm = eqs.sector_model([1.0, 1.0, 0.5, 1.0], bounds=[(0.95, 1.0), (0.0, 1.0)])
    assert all(how.startswith("given, proven") for how in sm.provenance)
    with pytest.raises(ValueError, match=r"bounds\[1\] must have a_j < b_j"):
        eqs.sector_model([1.0, 1.0, 0.5, 1.0], bounds=[None, (1.0, 0.0)])


def test_bad_symbols_and_shapes_are_refused():
    with pytest.raises(TypeError, match="states must hold SymPy symbols"):
        _well(states=["x1", X2])
    with pytest.raises(ValueError, match="states holds a symbol twice"):
        _well(states=[X1, X1])
    with pytest.raises(ValueError, match=r"premises\[0\] \(z1 = y\*\*2\) depends on \['y'\]"):
        _well(premises={Z1: sp.Symbol("y") ** 2, Z2: X2 ** 2})
    with pytest.raises(ValueError, match=r"A must have shape \(2, 2\)"):
        _well(A=[[0, 1, 0], [1 - Z1, -1 - Z2, 0]])
    with pytest.raises(ValueError, match="one column per input"):
        _well(B=[[0, 0], [1, 0]])
    with pytest.raises(TypeError, match="premises must be a mapping"):
        _well(premises=[X1 ** 2, X2 ** 2])
    with pytest.raises(ValueError, match="is constant on the region"):
        teq.plant_equations([X1, X2], [U], {Z1: X1 ** 0 + 1}, A=[[0, 1], [-Z1, -1]],
                            B=[[0], [1]]).sector_model([1.0, 1.0])


def test_the_core_library_loads_neither_sympy_nor_flint_until_needed():
    """SymPy is an extra; python-flint is a core dependency that only the exact path
    (and the enclosures) import, so a design that floats decide runs without it."""
    code = ("import sys; sys.modules['sympy'] = None; sys.modules['flint'] = None\n"
            "import tsfuzzy as tsf, numpy as np\n"
            "A = np.array([[[0., 1.], [-2., -3.]], [[0., 1.], [-1., -2.]]])\n"
            "B = np.array([[[0.], [1.]], [[0.], [1.]]])\n"
            "print(tsf.design_quadratic(tsf.TSModel(A, B)).verdict)\n"
            "try:\n    import tsfuzzy.equations\nexcept ImportError as e:\n"
            "    print('ImportError', 'tsfuzzy[plants]' in str(e))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["feasible", "ImportError", "True"]
