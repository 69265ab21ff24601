"""Tests of tsfuzzy.certificates: every check of a design independent of the solver.

* :func:`tsfuzzy.check_decrease` on every feasible global design of the paper's example
  (section 3.1.1), and an independent decrease check written here:
  ``A_cl' P(h) + P(h) A_cl + P(hdot) < 0`` and ``P(h) > 0`` with
  ``A_cl = A(h) + B(h) [K(h) + L(hdot)]`` (eq-der-lyap-fuzzy-new-cl); both detect a bad
  controller.
* Theorem 3's gain form is the congruence of its LMI form (chapter 5).
* The audit of chapter 6 passes the local designs, flags bad ones, and returns the points
  where each check fails; ``lyapunov_derivative`` matches a finite difference.
"""

import dataclasses
import itertools

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import certificates, checks, doa
from tsfuzzy import simulation as sim
from tsfuzzy.paper import examples

EX = examples.doa_example()
MODEL = EX.model
ALPHA, PHI = 0.04, 1.0
METHODS = tsf.methods.REGION_METHODS
GRID = list(itertools.product((0.0, 5.0, 10.0), (1.0, 1.25, 1.5, 1.75, 2.0)))


@pytest.fixture(scope="module")
def grid_designs():
    """Every method at every grid point of the paper's example."""
    return {(a, b, m): tsf.designs.design_method(m, examples.stabilization_example(a, b),
                                                 alpha=ALPHA, phi=PHI)
            for a, b in GRID for m in METHODS}


def feasible_designs(grid_designs, method):
    found = [d for (a, b, m), d in grid_designs.items() if m == method and d.feasible]
    assert found, f"no feasible {method} design on the grid"
    return found


# -- the sampled decrease of a global design ------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_feasible_designs_pass_check_decrease(grid_designs, method):
    for d in feasible_designs(grid_designs, method):
        check = tsf.check_decrease(d)
        assert check.ok, (d, check)
        assert check.max_decrease < 0 and check.min_P > 0
        assert check.n_hdot == (len(d.vertices) if d.vertices is not None else 1)


@pytest.mark.parametrize("method", METHODS)
def test_feasible_designs_pass_independent_decrease_check(grid_designs, method, own_decrease_check):
    for d in feasible_designs(grid_designs, method):
        worst, min_p = own_decrease_check(d)
        assert worst < 0, f"{d}: closed-loop decrease fails, max eig {worst:.3g}"
        assert min_p > 0, f"{d}: P(h) not positive definite, min eig {min_p:.3g}"


def test_check_decrease_options(grid_designs):
    d = grid_designs[(0.0, 1.0, "global")]
    check = tsf.check_decrease(d, n_samples=7, seed=3)
    assert isinstance(check, tsf.DecreaseCheck)
    assert check.n_h == 2 + 1 + 7  # simplex vertices, edge midpoints, random points
    assert check.n_hdot == len(d.vertices)
    custom = tsf.check_decrease(d, n_samples=0, hdot=np.zeros((1, 2)))
    assert custom.n_hdot == 1 and custom.n_h == 3 and custom.ok
    with pytest.raises(ValueError, match="n_samples"):
        tsf.check_decrease(d, n_samples=-1)
    with pytest.raises(ValueError, match="hdot"):
        tsf.check_decrease(d, hdot=np.zeros((1, 3)))


def test_decrease_checks_detect_a_bad_controller(grid_designs, own_decrease_check):
    # Drop the gains of a feasible design: A_1 is open-loop unstable, so both checks fail.
    d = grid_designs[(0.0, 1.0, "global")]
    broken = dataclasses.replace(d, K=np.zeros_like(d.K), L=np.zeros_like(d.L))
    assert not tsf.check_decrease(broken).ok
    worst, _ = own_decrease_check(broken)
    assert worst > 0


# -- Theorem 3's gain form --------------------------------------------------------------------

def test_gain_form_is_the_congruence_of_the_lmi_form(design_l):
    d = design_l
    g = certificates.gain_form_margins(EX.model, d.K, d.L, d.P, d.phi, d.mu, d.xbar, d.zeta)
    assert set(g) == {"omega1", "Q", "X"}
    # congruence preserves the sign: all <= 0 (up to the solver tolerance)
    assert all(val <= 1e-6 for val in g.values())
    # and a P too small to keep Omega*(1) in the box violates omega1
    g2 = certificates.gain_form_margins(EX.model, d.K, d.L, 0.01 * d.P, d.phi, d.mu, d.xbar,
                                 d.zeta)
    assert g2["omega1"] > 0


# -- the audit of a local design --------------------------------------------------------------

def test_audit_passes_the_design_without_L(design_nol):
    a = checks.audit(MODEL, design_nol, phi=12.0, xbar=EX.xbar, n_points=1500)
    assert a.ok
    assert a.max_vdot < 0 and a.max_vdot_rate < 0 and a.share_vdot == 0
    assert np.all(a.max_abs_hdot <= 12.0)
    np.testing.assert_allclose(a.min_loop_factor, 1.0)  # L = 0: no loop
    assert a.loop_failures == 0 and a.inside_box


def test_audit_passes_the_design_with_L(design_l):
    a = checks.audit(MODEL, design_l.K, design_l.L, design_l.P, phi=28.5, mu=0.83,
                  xbar=EX.xbar, n_points=1500)
    assert a.ok
    assert np.all(a.min_loop_factor >= 0.83)


def test_audit_flags_a_bad_design(design_nol):
    # the same P with the gains reversed: V increases somewhere
    bad = sim.Gains(K=-design_nol.K, L=design_nol.L, P=design_nol.P)
    a = checks.audit(MODEL, bad, phi=12.0, xbar=EX.xbar, n_points=1500)
    assert not a.ok
    assert a.share_vdot > 0 and a.max_vdot > 0


def test_audit_flags_a_too_small_phi(design_nol):
    a = checks.audit(MODEL, design_nol, phi=1.0, xbar=EX.xbar, n_points=500)
    assert not a.ok and a.share_hdot > 0
    assert a.share_vdot == 0


def test_audit_flags_mu(design_l):
    a = checks.audit(MODEL, design_l, phi=28.5, mu=0.99, xbar=EX.xbar, n_points=500)
    assert not a.ok and a.share_mu > 0


def test_lyapunov_derivative_matches_a_finite_difference(design_l):
    dt = 1e-4
    res = sim.simulate(MODEL, design_l, [0.6, -0.8], (0.0, 2 * dt), t_eval=[0, dt, 2 * dt])
    V = doa.lyapunov_values(MODEL, design_l, res.x)
    vdot = checks.lyapunov_derivative(MODEL, design_l, X=res.x[1:2])[0]
    assert (V[2] - V[0]) / (2 * dt) == pytest.approx(vdot, rel=1e-4)


def test_audit_bad_input(design_l):
    with pytest.raises(ValueError, match="phi"):
        checks.audit(MODEL, design_l, xbar=EX.xbar)
    with pytest.raises(ValueError, match="mu"):
        checks.audit(MODEL, design_l, phi=28.5, mu=1.5, xbar=EX.xbar)
    with pytest.raises(ValueError, match="xbar"):
        checks.audit(MODEL, design_l, phi=28.5, xbar=[-1.0, 1.0])
    with pytest.raises(ValueError, match="either a Design"):
        checks.audit(MODEL, design_l, design_l.L, phi=28.5, xbar=EX.xbar)
    with pytest.raises(ValueError, match="K must have shape"):
        checks.audit(MODEL, design_l.K[0], design_l.L, design_l.P, phi=28.5, xbar=EX.xbar)


def test_audit_returns_the_failing_points(design_nol, design_l):
    ok = checks.audit(MODEL, design_l, phi=28.5, mu=0.83, xbar=EX.xbar, n_points=500)
    assert ok.points.shape == (ok.n_points, 2)
    assert set(ok.failing) == {"vdot", "hdot", "mu", "loop", "P"}
    assert ok.failing_points().shape == (0, 2)
    bad = sim.Gains(K=-design_nol.K, L=design_nol.L, P=design_nol.P)
    a = checks.audit(MODEL, bad, phi=12.0, xbar=EX.xbar, n_points=500)
    pts = a.failing_points("vdot")
    assert len(pts) == round(a.share_vdot * (a.n_points - a.loop_failures))
    # the failing points really have Vdot >= 0, the others < 0
    vdot = checks.lyapunov_derivative(MODEL, bad, X=a.points)
    np.testing.assert_array_equal(vdot >= 0, a.failing["vdot"])
    assert np.all(np.isin(pts, a.points))
    small_phi = checks.audit(MODEL, design_nol, phi=1.0, xbar=EX.xbar, n_points=300)
    hd = small_phi.failing_points("hdot")
    assert len(hd) > 0 and len(small_phi.failing_points()) >= len(hd)
    with pytest.raises(ValueError, match="check"):
        a.failing_points("nope")


