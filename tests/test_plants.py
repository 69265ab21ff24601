"""The plant itself, and a design's closed loop on it (issue 29, item 2).

* ``Plant`` and ``Plant.affine`` evaluate and check the field; a user's exception
  propagates with a note naming the point.
* ``simulate_plant`` solves the law's algebraic loop on the plant: on a plant equal to
  the TS model it gives ``tsfuzzy.simulation.simulate``'s trajectory; a general
  ``f(x, u)`` (Newton) gives the input-affine one; it reports the region's exit, the
  first time ``hdot`` leaves the design's bounds, and the smallest loop determinant.
* ``ensemble.simulate_batch(..., plant=)`` agrees with ``simulate_plant``.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples
from tsfuzzy.plant_simulation import simulate_plant
from tsfuzzy.plants import Plant

EX = examples.doa_example()
GAINS = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
                             L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))


def _ts_plant(model):
    """The TS model written as a plant: the loop on it is the book's TS loop."""
    def f(x):
        h = model.memberships(x)
        return model.A_of(h) @ x

    def g(x):
        return model.B_of(model.memberships(x))

    return Plant.affine(f, g, model.n, model.m, name="ts model")


@pytest.fixture(scope="module")
def pendulum():
    return examples.inverted_pendulum()


@pytest.fixture(scope="module")
def theorem2(pendulum):
    d = tsf.design_global(pendulum.approximation, alpha=0.05, phi=1.0)
    assert d.feasible
    return d


def test_on_the_ts_model_itself_it_is_the_books_simulation():
    plant = _ts_plant(EX.model)
    ts = [0.0, 0.5, 1.0, 2.0]
    ref = tsf.simulation.simulate(EX.model, GAINS, [0.5, 0.5], (0.0, 2.0), t_eval=ts)
    res = simulate_plant(plant, GAINS, [0.5, 0.5], (0.0, 2.0), model=EX.model, t_eval=ts,
                         phi=28.5)
    np.testing.assert_allclose(res.x, ref.x, atol=1e-7)
    np.testing.assert_allclose(res.hdot, ref.hdot, atol=1e-6)
    np.testing.assert_allclose(res.u, ref.u, atol=1e-6)
    assert res.ok and res.message == "" and res.bounds_from == "phi given to simulate_plant"
    M = tsf.simulation.loop_matrix(EX.model, GAINS, res.x[1])
    np.testing.assert_allclose(res.loop_det[1], np.linalg.det(M), rtol=1e-10)
    assert res.min_loop_det == pytest.approx(np.abs(res.loop_det).min())


def test_a_general_plant_is_solved_by_newton_as_the_affine_one(pendulum, theorem2):
    p = pendulum.plant
    general = Plant(lambda x, u: p.field(x, u), 2, 1, name="same, general")
    x0 = pendulum.initial_states[1]
    a = simulate_plant(p, theorem2, x0, (0.0, 1.0), t_eval=[0.5, 1.0], approximate=True)
    b = simulate_plant(general, theorem2, x0, (0.0, 1.0), t_eval=[0.5, 1.0],
                       approximate=True)
    np.testing.assert_allclose(b.x, a.x, atol=1e-7)
    np.testing.assert_allclose(b.hdot, a.hdot, atol=1e-5)


def test_hdot_beyond_the_phi_the_design_assumed_is_reported(pendulum, theorem2):
    res = simulate_plant(pendulum.plant, theorem2, pendulum.initial_states[2], (0.0, 3.0),
                         approximate=True)
    assert res.bounds_from == "the design's derivative vertices"
    np.testing.assert_array_equal(res.upper, [1.0, 1.0])
    assert res.max_abs_hdot.max() > 1.0          # |hdot| reaches about 4 at phi = 1
    assert 0.0 <= res.hdot_exit < 3.0 and not res.ok
    k = np.flatnonzero(np.abs(res.hdot).max(axis=1) > 1.0)[0]
    assert res.hdot_exit <= res.t[k]
    # the law converges all the same on this plant
    assert np.abs(res.x[-1]).max() < 1e-2 and res.min_loop_det > 0.5


def test_leaving_the_region_stops_the_integration_and_is_reported():
    well = examples.double_well()
    d = tsf.design_global(well.sector.model, alpha=0.05, phi=1.0)
    x0 = well.initial_states[0]
    res = simulate_plant(well.plant, d, x0, (0.0, 2.0))
    assert 0 < res.region_exit < 2.0 and "left the model's region" in res.message
    assert np.abs(res.x[-1]).max() == pytest.approx(1.5, abs=1e-6)   # on the boundary
    on = simulate_plant(well.plant, d, x0, (0.0, 2.0), stop_outside=False)
    assert on.region_exit == pytest.approx(res.region_exit) and on.t[-1] == 2.0


def test_a_quadratic_design_assumes_no_bound(pendulum):
    d = tsf.design_quadratic(pendulum.approximation)
    res = simulate_plant(pendulum.plant, d, pendulum.initial_states[0], (0.0, 1.0),
                         approximate=True)
    assert res.lower is None and res.hdot_exit == np.inf and res.ok
    assert np.all(res.loop_det == 1.0)


def test_the_batch_on_the_plant_agrees_with_simulate_plant(pendulum, theorem2):
    x0 = pendulum.initial_states
    batch = tsf.ensemble.simulate_batch(pendulum.approximation, theorem2, x0, t_final=0.5,
                                        dt=0.001, plant=pendulum.plant, store_every=500,
                                        approximate=True)
    for k, x in enumerate(x0):
        one = simulate_plant(pendulum.plant, theorem2, x, (0.0, 0.5), t_eval=[0.5],
                             approximate=True)
        np.testing.assert_allclose(batch.x[-1, k], one.x[-1], atol=1e-7)
    with pytest.raises(ValueError, match="input-affine"):
        tsf.ensemble.simulate_batch(
            pendulum.approximation, theorem2, x0, t_final=0.1, dt=0.01,
            plant=Plant(lambda x, u: pendulum.plant.field(x, u), 2, 1))


# -- bad input --------------------------------------------------------------------------

def test_the_plant_checks_its_field():
    with pytest.raises(TypeError, match="f must be a callable"):
        Plant(3.0, 2, 1)
    with pytest.raises(ValueError, match="n must be a positive integer"):
        Plant(lambda x, u: x, 0, 1)
    p = Plant(lambda x, u: np.array([np.nan, 0.0]), 2, 1, name="broken")
    with pytest.raises(ValueError, match="'broken'.*NaN"):
        p.field([0.0, 0.0], [0.0])
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        Plant(lambda x, u: np.zeros(3), 2, 1).field([0.0, 0.0], [0.0])
    with pytest.raises(ValueError, match="u must have shape"):
        Plant(lambda x, u: x, 2, 1).field([0.0, 0.0], [0.0, 1.0])


def test_a_plant_that_raises_propagates_with_the_point(pendulum, theorem2):
    def f(x, u):
        if x[0] < 1.0:
            raise RuntimeError("my plant")
        return pendulum.plant.field(x, u)

    with pytest.raises(RuntimeError, match="my plant") as info:
        simulate_plant(Plant(f, 2, 1, name="mine"), theorem2, pendulum.initial_states[1],
                       (0.0, 2.0), approximate=True)
    assert any("'mine' at x =" in note for note in info.value.__notes__)


def test_simulate_plant_refuses_bad_arguments(pendulum, theorem2):
    with pytest.raises(TypeError, match="plant must be a tsfuzzy.plants.Plant"):
        simulate_plant("plant", theorem2, [0.1, 0.0], (0.0, 1.0))
    with pytest.raises(ValueError, match="outside the model's region"):
        simulate_plant(pendulum.plant, theorem2, [1.6, 0.0], (0.0, 1.0))
    with pytest.raises(ValueError, match="plant has n = 3"):
        simulate_plant(Plant(lambda x, u: x, 3, 1), theorem2, [0.1, 0.0], (0.0, 1.0))
    with pytest.raises(TypeError, match="model: give the TS model"):
        simulate_plant(pendulum.plant, GAINS, [0.1, 0.0], (0.0, 1.0))
    with pytest.raises(ValueError, match="t_span"):
        simulate_plant(pendulum.plant, theorem2, [0.1, 0.0], (1.0, 0.0))
