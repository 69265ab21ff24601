"""Tests of tsfuzzy.ensemble: the batch integrator, the transient figures, the basin."""

from __future__ import annotations

import ast
import dataclasses
import inspect

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import ensemble
from tsfuzzy.paper import examples

EX = examples.doa_example()
MODEL, XBAR = EX.model, EX.xbar
# gains of the kind design_local returns for the paper's example (rounded)
K = np.array([[[11.003, -8.742]], [[12.179, -12.03]]])
L = np.array([[[-0.13, 0.134]], [[0.13, -0.134]]])
WITH_L = tsf.simulation.Gains(K=K, L=L)
NO_L = tsf.simulation.Gains(K=K, L=np.zeros_like(L))


h_batch, grad_batch = examples.doa_memberships, examples.doa_gradients
BATCH = {"membership": h_batch, "gradient": grad_batch}


@pytest.mark.parametrize("gains", [WITH_L, NO_L], ids=["with L", "without L"])
def test_batch_matches_solve_ivp(gains):
    x0 = np.array([[0.5, 0.5], [-0.5, 1.2], [1.0, -0.5]])
    t_eval = np.linspace(0.0, 2.0, 5)
    res = ensemble.simulate_batch(MODEL, gains, x0, 2.0, 0.0025, store_every=200, **BATCH)
    np.testing.assert_allclose(res.t, t_eval)
    for k, x in enumerate(x0):
        ref = tsf.simulation.simulate(MODEL, gains, x, (0.0, 2.0), t_eval=t_eval)
        np.testing.assert_allclose(res.x[:, k], ref.x, atol=1e-6)
        np.testing.assert_allclose(res.u[:, k], ref.u, atol=1e-4)


def test_pointwise_fallback_agrees_with_batch_functions():
    x0 = np.array([[0.5, 0.5], [-0.8, 1.0]])
    fast = ensemble.simulate_batch(MODEL, WITH_L, x0, 1.0, 0.01, **BATCH)
    slow = ensemble.simulate_batch(MODEL, WITH_L, x0, 1.0, 0.01)
    np.testing.assert_allclose(fast.x_final, slow.x_final, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(fast.energy, slow.energy, rtol=1e-12)


def test_energy_is_the_integral_of_u_squared():
    res = ensemble.simulate_batch(MODEL, WITH_L, [[0.5, 0.5]], 3.0, 0.001, store_every=1,
                                  **BATCH)
    u2 = (res.u[:, 0] ** 2).sum(axis=1)
    trapezoid = float(np.sum(0.5 * (u2[1:] + u2[:-1]) * np.diff(res.t)))
    assert res.energy[0] == pytest.approx(trapezoid, rel=1e-3)


def test_settling_time_and_peak_ratio_from_the_stored_samples():
    res = ensemble.simulate_batch(MODEL, WITH_L, [[0.5, 0.5], [-1.0, -0.5]], 4.0, 0.005,
                                  store_every=1, band=0.05, **BATCH)
    for k in range(2):
        ratio = np.linalg.norm(res.x[:, k], axis=1) / np.linalg.norm(res.x0[k])
        assert res.peak_ratio[k] == pytest.approx(ratio.max())
        outside = np.flatnonzero(ratio > 0.05)
        assert res.settling_time[k] == pytest.approx(res.t[outside[-1] + 1])
        assert res.peak_u[k] == pytest.approx(np.abs(res.u[:, k, 0]).max())


def test_status_codes_converged_and_left_box():
    # a state far outside the estimate leaves the box, a small one converges
    res = ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1], [1.5, -3.0]], 6.0, 0.01,
                                  box=XBAR, **BATCH)
    assert res.status.tolist() == [1, 2]
    assert np.isfinite(res.decided_at).all()
    assert np.isnan(res.settling_time[1])
    assert np.all(np.abs(res.x_final[1]) <= XBAR)  # the last state inside the box is kept


def test_ill_posed_loop_is_reported_not_raised():
    # a huge derivative gain makes 1 - grad h B L x vanish close to the origin
    big = tsf.simulation.Gains(K=K, L=np.array([[[50.0, 0.0]], [[-50.0, 0.0]]]))
    x0 = np.array([[0.5, 0.5], [0.01, 0.0]])
    res = ensemble.simulate_batch(MODEL, big, x0, 1.0, 0.01, cond_max=10.0, **BATCH)
    assert 3 in res.status.tolist()
    assert ensemble.STATUS[3] == "ill-posed algebraic loop"


def test_basin_coarsened_and_horizon():
    b = ensemble.basin(MODEL, NO_L, XBAR, 21, 6.0, 0.01, **BATCH)
    assert b.mask[10, 10]  # the origin
    assert b.coarsened(1).area == pytest.approx(b.area)
    c = b.coarsened(2)
    assert c.resolution == 11 and np.array_equal(c.mask, b.mask[::2, ::2])
    assert b.area_at(0.5) <= b.area_at(3.0) <= b.area_at(6.0) == pytest.approx(b.area)
    # every node is decided and the region lies inside the box
    assert set(np.unique(b.status)) <= {1, 2}
    assert 0 < b.area < 4 * XBAR[0] * XBAR[1]


def test_basin_area_weights_measure_the_box_exactly():
    b = ensemble.basin(MODEL, NO_L, XBAR, 11, 1.0, 0.1, **BATCH)
    full = dataclasses.replace(b, mask=np.ones_like(b.mask)).coarsened(1)
    assert full.area == pytest.approx(4 * XBAR[0] * XBAR[1])
    one = np.zeros_like(b.mask)
    one[5, 5] = True  # an interior node weighs a whole cell
    cell = (2 * XBAR[0] / 10) * (2 * XBAR[1] / 10)
    assert dataclasses.replace(b, mask=one).coarsened(1).area == pytest.approx(cell)


def test_basin_contains_the_certified_estimate():
    d = tsf.design_local(MODEL, alpha=0.006, phi=28.5, mu=0.83, xbar=XBAR, zeta=EX.zeta)
    b = ensemble.basin(MODEL, d, XBAR, 21, 6.0, 0.01, **BATCH)
    est = tsf.doa.level_set(MODEL, d.P, XBAR, resolution=21).mask
    cov = ensemble.coverage(b, est)
    assert cov["outside"] == 0.0
    assert 0 < cov["covered"] < 1
    assert cov["estimate_area"] == pytest.approx(
        tsf.doa.level_set(MODEL, d.P, XBAR, resolution=21).area_cells)


def test_bad_input():
    with pytest.raises(TypeError, match="gains"):
        ensemble.simulate_batch(MODEL, "K", [[0.1, 0.1]], 1.0, 0.1)
    with pytest.raises(ValueError, match="x0 must have shape"):
        ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1, 0.1]], 1.0, 0.1)
    with pytest.raises(ValueError, match="dt must be at most"):
        ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1]], 1.0, 2.0)
    with pytest.raises(ValueError, match="t_final must be a finite number > 0"):
        ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1]], -1.0, 0.1)
    with pytest.raises(ValueError, match="lie in the box"):
        ensemble.simulate_batch(MODEL, WITH_L, [[3.0, 0.1]], 1.0, 0.1, box=XBAR)
    with pytest.raises(ValueError, match="disagrees with model.memberships"):
        ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1]], 1.0, 0.1,
                                membership=lambda X: h_batch(X)[:, ::-1],
                                gradient=grad_batch)
    with pytest.raises(ValueError, match="shape"):
        ensemble.simulate_batch(MODEL, WITH_L, [[0.1, 0.1]], 1.0, 0.1,
                                membership=lambda X: h_batch(X).T, gradient=grad_batch)
    with pytest.raises(ValueError, match="resolution must be an odd integer"):
        ensemble.basin(MODEL, WITH_L, XBAR, 20, 1.0, 0.1)
    with pytest.raises(ValueError, match="factor must be"):
        ensemble.basin(MODEL, NO_L, XBAR, 11, 1.0, 0.1, **BATCH).coarsened(3)
    b = ensemble.basin(MODEL, NO_L, XBAR, 11, 1.0, 0.1, **BATCH)
    with pytest.raises(ValueError, match="horizon must be at most"):
        b.area_at(2.0)
    with pytest.raises(ValueError, match="grid's shape"):
        ensemble.coverage(b, np.ones((5, 5), dtype=bool))
    with pytest.raises(TypeError, match="boolean mask"):
        ensemble.coverage(b, np.ones((11, 11)))


def _code_lines(func: ast.FunctionDef | ast.AsyncFunctionDef, lines: list[str]) -> int:
    """Non-blank, non-comment lines of ``func`` outside the docstrings it holds."""
    doc: set[int] = set()
    for node in ast.walk(func):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            doc.update(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(1 for i in range(func.lineno, func.end_lineno + 1)
               if i not in doc and lines[i - 1].strip()
               and not lines[i - 1].lstrip().startswith("#"))


def test_no_function_has_more_than_80_code_lines():
    source = inspect.getsource(ensemble)
    lines = source.splitlines()
    counts = {node.name: _code_lines(node, lines) for node in ast.walk(ast.parse(source))
              if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))}
    assert counts["simulate_batch"] > 0 and counts["_field"] > 20
    too_long = {name: k for name, k in counts.items() if k > 80}
    assert not too_long, f"functions of tsfuzzy/ensemble.py above 80 code lines: {too_long}"
