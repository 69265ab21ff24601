"""Tests of tsfuzzy.simulation: the exact algebraic loop and closed-loop simulation."""

import numpy as np
import pytest
from scipy.optimize import fsolve

from tsfuzzy import simulation as sim
from tsfuzzy.paper import examples

EX = examples.doa_example()
MODEL = EX.model


def _xdot(gains, x, hdot):
    h = MODEL.memberships(x)
    u = (np.tensordot(h, gains.K, axes=1) + np.tensordot(hdot, gains.L, axes=1)) @ x
    return MODEL.A_of(h) @ x + MODEL.B_of(h) @ u


def _random_gains(rng, scale):
    return sim.Gains(K=rng.normal(size=(2, 1, 2)) * 5, L=rng.normal(size=(2, 1, 2)) * scale)


@pytest.mark.parametrize("scale", [0.1, 1.0, 3.0])
def test_loop_solver_matches_direct_nonlinear_solve(scale):
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(30):
        gains = _random_gains(rng, scale)
        x = rng.uniform(-1, 1, size=2) * EX.xbar
        try:
            hdot = sim.solve_hdot(MODEL, gains, x)
        except sim.AlgebraicLoopError:
            continue
        G = MODEL.gradients(x)
        def fixed(hd, G=G, gains=gains, x=x):
            return hd - G @ _xdot(gains, x, hd)

        guess = G @ _xdot(gains, x, np.zeros(2))
        ref = fsolve(fixed, guess, xtol=1e-12, full_output=True)[0]
        # fsolve may report "not making good progress" once at machine precision:
        # judge it by its residual instead of its flag
        assert np.abs(fixed(ref)).max() <= 1e-9 * (1 + np.abs(ref).max())
        np.testing.assert_allclose(hdot, ref, rtol=1e-8, atol=1e-8 * (1 + abs(ref).max()))
        assert abs(hdot.sum()) <= 1e-9 * (1 + abs(hdot).max())  # sum of hdot is zero
        checked += 1
    assert checked >= 25


def test_loop_solver_on_the_design(design_l):
    x = np.array([0.7, -1.1])
    hdot = sim.solve_hdot(MODEL, design_l, x)
    G = MODEL.gradients(x)
    np.testing.assert_allclose(hdot, G @ _xdot(design_l, x, hdot), atol=1e-12)
    M = sim.loop_matrix(MODEL, design_l, x)
    h = MODEL.memberships(x)
    for v in range(2):
        z = G[v] @ MODEL.B_of(h) @ design_l.L[v] @ x
        assert M[v, v] == pytest.approx(1 - z)


def test_without_L_the_loop_is_explicit():
    rng = np.random.default_rng(2)
    gains = sim.Gains(K=rng.normal(size=(2, 1, 2)), L=np.zeros((2, 1, 2)))
    x = np.array([0.3, 0.4])
    np.testing.assert_allclose(sim.solve_hdot(MODEL, gains, x),
                               MODEL.gradients(x) @ _xdot(gains, x, np.zeros(2)))


def test_singular_loop_raises_naming_the_state():
    # r = 2 and grad h_2 = -grad h_1: det(I - G C) = 1 - grad h_1 B(h) (L_1 - L_2) x.
    x = np.array([0.5, 1.0])
    h, g = MODEL.memberships(x), MODEL.gradients(x)[0]
    d = np.array([[1.0, 1.0]])  # L_1 - L_2 direction
    c = float(g @ MODEL.B_of(h) @ d @ x)
    L = np.stack([d / c, np.zeros((1, 2))])  # makes 1 - g B (L_1 - L_2) x = 0
    gains = sim.Gains(K=np.zeros((2, 1, 2)), L=L)
    assert abs(np.linalg.det(sim.loop_matrix(MODEL, gains, x))) < 1e-12
    with pytest.raises(sim.AlgebraicLoopError, match=r"x = \[0.5 1. \]") as info:
        sim.solve_hdot(MODEL, gains, x)
    assert isinstance(info.value, ValueError)


def test_closed_loop_field_is_the_model_dynamics(design_l):
    f = sim.closed_loop(MODEL, design_l)
    x = np.array([-0.4, 0.9])
    hdot = sim.solve_hdot(MODEL, design_l, x)
    u = design_l.control(x, hdot)
    np.testing.assert_allclose(f(0.0, x), MODEL.dynamics(x, u))


def test_simulation_converges_and_reports_hdot(design_l):
    res = sim.simulate(MODEL, design_l, [0.5, 1.0], (0.0, 8.0), box=EX.xbar)
    assert not res.left_box and res.success
    assert np.linalg.norm(res.x[-1]) < 1e-6
    assert res.x.shape == (len(res.t), 2) and res.hdot.shape == (len(res.t), 2)
    assert res.u.shape == (len(res.t), 1)
    f = sim.closed_loop(MODEL, design_l)
    for k in range(0, len(res.t), 25):
        np.testing.assert_allclose(res.hdot[k], MODEL.gradients(res.x[k]) @ f(0, res.x[k]),
                                   atol=1e-10)


def test_simulation_stops_at_the_box():
    open_loop = sim.Gains(K=np.zeros((2, 1, 2)), L=np.zeros((2, 1, 2)))
    res = sim.simulate(MODEL, open_loop, [1.0, 1.0], (0.0, 20.0), box=EX.xbar)
    assert res.left_box
    assert np.max(np.abs(res.x[-1]) / EX.xbar) == pytest.approx(1.0, abs=1e-8)
    assert "box" in res.message


def test_t_eval_is_honoured(design_l):
    t = np.linspace(0, 1, 11)
    res = sim.simulate(MODEL, design_l, [0.2, 0.1], (0.0, 1.0), t_eval=t, box=EX.xbar)
    np.testing.assert_allclose(res.t, t)


@pytest.mark.parametrize("x0", [[2.5, 0.0], [0.0, -5.0], [2.0, 0.0]])
def test_x0_outside_the_box(design_l, x0):
    with pytest.raises(ValueError, match="x0"):
        sim.simulate(MODEL, design_l, x0, (0.0, 1.0), box=EX.xbar)


def test_bad_arguments(design_l):
    with pytest.raises(ValueError, match="x0 must have shape"):
        sim.simulate(MODEL, design_l, [0.1, 0.2, 0.3], (0.0, 1.0))
    with pytest.raises(ValueError, match="t_span"):
        sim.simulate(MODEL, design_l, [0.1, 0.2], (1.0, 0.0))
    with pytest.raises(ValueError, match="box"):
        sim.simulate(MODEL, design_l, [0.1, 0.2], (0.0, 1.0), box=[1.0, 0.0])
    with pytest.raises(TypeError, match="design"):
        sim.solve_hdot(MODEL, "gains", [0.1, 0.2])
    with pytest.raises(ValueError, match="design.K"):
        sim.solve_hdot(MODEL, sim.Gains(np.zeros((2, 2)), np.zeros((2, 1, 2))), [0.1, 0.2])
    with pytest.raises(ValueError, match="x must have shape"):
        sim.solve_hdot(MODEL, design_l, [0.1])


def test_leaving_the_box_before_the_first_output_time(design_l):
    # scipy returns y = [] when the terminal event comes before every t_eval point
    res = sim.simulate(MODEL, design_l, [-1.0, 2.0], (0.0, 3.0), t_eval=[1.0, 2.0, 3.0],
                       box=EX.xbar)
    assert res.left_box and res.x.shape == (1, 2) and res.t.shape == (1,)
    assert np.max(np.abs(res.x[0]) / EX.xbar) == pytest.approx(1.0, abs=1e-6)
