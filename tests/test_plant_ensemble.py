"""A plant's ensemble (issue 38, item 7) and which coordinate left the region (item 6).

* A plant declared ``vectorized`` is evaluated by one call per batch; the ensemble's
  trajectories on it agree with ``simulate_plant``'s from the same initial states, and
  are those of the same plant not declared so (whose broadcast is tried and checked at
  every stage).
* A plant declared ``vectorized`` whose functions do not broadcast is refused with a
  ``ValueError`` naming ``vectorized``.
* ``PlantSimulation`` says which coordinate left the model's region and through which
  face; ``EnsembleResult`` which coordinate left the box and on which side.

The plant is a ball and beam, ``x = (r, rdot, theta, thetadot)``,
``rddot = (r thetadot^2 - g sin theta) / (1 + J / (m R^2))``, ``thetaddot = u``, with
its exact sector model (``z1 = sin(theta) / theta``, ``z2 = thetadot^2``).
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples
from tsfuzzy.plant_simulation import simulate_plant
from tsfuzzy.plants import Plant

G0, B0 = examples.BALL_G, examples.BALL_B  # the variants below are written apart
REGION = np.array([1.0, 1.0, 0.5, 1.0])


def _drift(x):
    return np.array([x[1], B0 * (x[0] * x[3] ** 2 - G0 * np.sin(x[2])), x[3], 0.0 * x[3]])


def _input(x):
    zero = 0.0 * x[0]
    return np.array([[zero], [zero], [zero], [zero + 1.0]])


@pytest.fixture(scope="module")
def ball_and_beam():
    sector = examples.ball_and_beam(REGION).sector
    design = tsf.design_global(sector.model, alpha=0.05, phi=1.0)
    assert design.feasible and np.any(design.L)
    return sector, design


def test_a_vectorized_plant_says_so():
    plant = Plant.affine(_drift, _input, 4, 1, name="ball and beam", vectorized=True)
    assert plant.vectorized and repr(plant) == (
        "Plant('ball and beam', n=4, m=1, input-affine: yes, vectorized: yes)")
    same = Plant.affine(_drift, _input, 4, 1, name="ball and beam")
    assert not same.vectorized and repr(same).endswith("input-affine: yes)")
    X = np.random.default_rng(0).uniform(-1.0, 1.0, (7, 4)) * REGION
    for (F, G), (F1, G1) in ((plant.affine_terms_many(X), same.affine_terms_many(X)),
                             (plant.affine_terms_many(X, check=False),
                              same.affine_terms_many(X))):
        np.testing.assert_array_equal(F, F1)
        np.testing.assert_array_equal(G, G1)
    U = np.linspace(-1.0, 1.0, 7)[:, None]
    np.testing.assert_allclose(plant.field_many(X, U),
                               [plant.field(x, u) for x, u in zip(X, U)], rtol=1e-14)
    general = Plant(lambda x, u: _drift(x) + _input(x)[:, 0] * u[0], 4, 1, vectorized=True)
    np.testing.assert_allclose(general.field_many(X, U), plant.field_many(X, U),
                               rtol=1e-14)
    with pytest.raises(TypeError, match="vectorized must be True or False"):
        Plant.affine(_drift, _input, 4, 1, vectorized="yes")
    with pytest.raises(ValueError, match=r"U must have shape \(7, 1\)"):
        plant.field_many(X, U[:3])


def test_the_batch_on_the_plant_agrees_with_simulate_plant(ball_and_beam):
    sector, design = ball_and_beam
    plant = Plant.affine(_drift, _input, 4, 1, name="ball and beam", vectorized=True)
    x0 = np.random.default_rng(1).uniform(-0.5, 0.5, (5, 4)) * REGION
    t_final, dt = 3.0, 0.01
    batch = tsf.ensemble.simulate_batch(
        sector.model, design, x0, t_final, dt, box=REGION, plant=plant,
        membership=sector.memberships_many, gradient=sector.gradients_many,
        store_every=50)
    assert np.all(batch.status == 0) and np.all(batch.exit_coordinate == -1)
    # RK4 with the step 0.01 on eigenvalues of modulus about 3 (|lambda| dt = 0.03): a
    # global error of about 1e-9 over 3 s; solve_ivp's tolerances (rtol 1e-8, atol
    # 1e-10) leave about 1e-8 on states of size 1 (measured: 1.1e-8 on x, 3e-8 on u)
    for k, x in enumerate(x0):
        one = simulate_plant(plant, design, x, (0.0, t_final), t_eval=batch.t)
        assert one.message == "" and not np.isfinite(one.region_exit)
        np.testing.assert_allclose(batch.x[:, k], one.x, atol=1e-7)
        np.testing.assert_allclose(batch.u[:, k], one.u, atol=1e-6)
    # the same plant, not declared vectorized, gives the same numbers (its broadcast
    # is tried and checked at every stage) with the model's own pointwise functions
    slow = tsf.ensemble.simulate_batch(
        sector.model, design, x0, t_final, dt, box=REGION, store_every=50,
        plant=Plant.affine(_drift, _input, 4, 1, name="not declared"))
    np.testing.assert_allclose(slow.x, batch.x, rtol=0.0, atol=1e-13)


def _refused(call, what):
    with pytest.raises(ValueError, match="vectorized=True") as info:
        call()
    assert what in str(info.value)


def test_a_plant_declared_vectorized_that_does_not_broadcast_is_refused(ball_and_beam):
    sector, design = ball_and_beam
    x0 = np.random.default_rng(2).uniform(-0.5, 0.5, (4, 4)) * REGION
    constant_g = Plant.affine(_drift, lambda x: np.array([[0.0], [0.0], [0.0], [1.0]]),
                              4, 1, name="constant g", vectorized=True)
    ragged_f = Plant.affine(lambda x: np.array([x[1], B0 * (x[0] * x[3] ** 2
                                                       - G0 * np.sin(x[2])), x[3], 0.0]),
                            _input, 4, 1, name="ragged f", vectorized=True)
    mixing_f = Plant.affine(lambda x: _drift(x) * np.sum(np.abs(x)) / np.sum(np.abs(x), 0),
                            _input, 4, 1, name="mixing f", vectorized=True)
    cases = ((constant_g, "returned shape (4, 1)"), (ragged_f, "raised ValueError"),
             (mixing_f, "differs from its pointwise value"))
    for plant, what in cases:
        # each is a correct plant state by state
        simulate_plant(plant, design, x0[0], (0.0, 0.1))
        _refused(lambda p=plant: tsf.ensemble.simulate_batch(
            sector.model, design, x0, 0.1, 0.01, box=REGION, plant=p), what)
        _refused(lambda p=plant: p.affine_terms_many(x0), what)
    general = Plant(lambda x, u: np.array([x[1], u[0], x[3], 0.0]), 4, 1,
                    name="ragged", vectorized=True)
    _refused(lambda: general.field_many(x0, np.zeros((4, 1))), "f(x, u)")


def test_which_coordinate_left_the_region():
    well = examples.double_well()
    d = tsf.design_global(well.sector.model, alpha=0.05, phi=1.0)
    lo, hi = well.sector.region
    left = 0
    for x0 in well.initial_states:
        res = simulate_plant(well.plant, d, x0, (0.0, 2.0))
        on = simulate_plant(well.plant, d, x0, (0.0, 2.0), stop_outside=False)
        faces = {(r.region_exit_coordinate, r.region_exit_face) for r in (res, on)}
        assert len(faces) == 1  # stopped there or not, the same exit
        if not np.isfinite(res.region_exit):
            assert faces == {(None, "")}
            continue
        left += 1
        k, xe = res.region_exit_coordinate, res.x[-1]  # the state at the exit event
        if xe[k] > 0:
            assert res.region_exit_face == f"x{k + 1} > {hi[k]:g}"
            assert xe[k] == pytest.approx(hi[k], abs=1e-6)
        else:
            assert res.region_exit_face == f"x{k + 1} < {lo[k]:g}"
            assert xe[k] == pytest.approx(lo[k], abs=1e-6)
        assert np.all((xe > lo + 1e-6) & (xe < hi - 1e-6) | (np.arange(2) == k))
    assert left >= 1


def test_which_coordinate_left_the_box(ball_and_beam):
    sector, design = ball_and_beam
    plant = Plant.affine(_drift, _input, 4, 1, vectorized=True)
    x0 = np.array([[0.9, 0.9, 0.4, 0.9], [-0.9, -0.9, -0.4, -0.9], [0.1, 0.0, 0.0, 0.0]])
    # the sector model's own vectorised functions: they extrapolate beyond the region,
    # where a Runge-Kutta stage of the step that leaves the box may fall
    fns = {"membership": sector.memberships_many, "gradient": sector.gradients_many}
    res = tsf.ensemble.simulate_batch(sector.model, design, x0, 2.0, 0.01, box=REGION,
                                      plant=plant, **fns)
    assert res.status.tolist() == [2, 2, 0]
    # the same trajectories without a box: the first step beyond it, farthest out
    free = tsf.ensemble.simulate_batch(sector.model, design, x0[:2], 0.5, 0.01,
                                       plant=plant, store_every=1, **fns)
    for i in range(2):
        beyond = np.abs(free.x[:, i]) / REGION
        step = np.flatnonzero(beyond.max(axis=1) > 1.0)[0]
        k = int(np.argmax(beyond[step]))
        assert res.exit_coordinate[i] == k
        assert res.exit_side[i] == np.sign(free.x[step, i, k])
        assert res.decided_at[i] == pytest.approx(free.t[step])
    assert (res.exit_coordinate[2], res.exit_side[2]) == (-1, 0)
    single = simulate_plant(plant, design, x0[0], (0.0, 2.0), model=sector.model)
    assert single.region_exit_face == "x1 > 1" and single.region_exit_coordinate == 0
    assert res.exit_coordinate[0] == 0 and res.exit_side[0] == 1
