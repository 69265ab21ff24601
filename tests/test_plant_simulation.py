"""``simulate_plant`` compares the plant with its model before integrating (issue 40).

* The exact sector models of the double well and the pendulum agree with their plants on
  the sample of their regions; the record says so, with the word "sample".
* A plant with a flipped sign (in its drift or in its input) is refused, the message
  naming the worst point, the input, both fields, the disagreement and the way out.
* ``approximate=True`` simulates the pendulum's two-rule approximation on the pendulum,
  and the record says the comparison was skipped; a model without a region is not
  compared, and the record says so.
* A plant declared vectorized whose functions do not broadcast is compared point by
  point (the closed loop evaluates it so), and the comparison stays cheap.
* ``approximate`` must be a bool.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples
from tsfuzzy.plant_simulation import MODEL_CHECK_TOL, check_plant_model, simulate_plant
from tsfuzzy.plants import Plant

NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?"


@pytest.fixture(scope="module")
def well():
    ex = examples.double_well()
    return ex, tsf.design_quadratic(ex.sector.model)


@pytest.fixture(scope="module")
def pendulum():
    return examples.inverted_pendulum()


def _agrees(record: str) -> float:
    """The largest relative disagreement a passed comparison recorded."""
    m = re.fullmatch(r"the model agrees with the plant on a sample of (\d+) points of its "
                     r"region, (\d+) inputs at each \(largest relative disagreement "
                     rf"({NUMBER}), tolerance 1e-06\): evidence, not a proof", record)
    assert m is not None, record
    assert "proven" not in record and "proof" in record
    return float(m.group(3))


def test_the_exact_sector_models_pass_the_comparison(well, pendulum):
    ex, d = well
    res = simulate_plant(ex.plant, d, [0.5, 0.0], (0.0, 1.0))
    assert res.success and _agrees(res.model_check) < 1e-12
    assert "sample of 89 points" in res.model_check  # 5^2 grid nodes + 64 random
    sector = pendulum.sector.model
    d2 = tsf.design_quadratic(sector)
    res = simulate_plant(pendulum.plant, d2, pendulum.initial_states[0], (0.0, 0.5))
    assert res.success and _agrees(res.model_check) < 1e-12


def test_a_plant_with_a_flipped_sign_is_refused_naming_the_point(well):
    ex, d = well
    lo, hi = ex.sector.region
    plants = {
        "input": Plant(lambda x, u: ex.plant.field(x, -u), 2, 1, name="flipped input"),
        "drift": Plant.affine(lambda x: np.array([x[1], -(x[0] - x[0] ** 3) - x[1]
                                                  - x[1] ** 3]),
                              lambda x: np.array([[0.0], [1.0]]), 2, 1,
                              name="flipped drift"),
    }
    for which, plant in plants.items():
        with pytest.raises(ValueError) as info:
            simulate_plant(plant, d, [0.5, 0.0], (0.0, 1.0))
        text = str(info.value)
        assert text.startswith(f"the plant {plant.name!r} disagrees with the model at x = [")
        assert "approximate=True" in text and "MODEL_CHECK_TOL" in text
        m = re.search(r"at x = \[(.*?)\], u = \[(.*?)\]", text)
        assert m is not None, text
        x, u = np.array([float(v) for v in m.group(1).split()]), float(m.group(2))
        assert x.shape == (2,)
        assert np.all((lo <= x) & (x <= hi))                    # a point of the region
        # both fields are printed, and they are the plant's and the model's there
        f = plant.field(x, [u])
        model = ex.sector.model.dynamics(x, [u])
        fields = re.search(r"f\(x, u\) = \[(.*?)\], the model's A\(h\(x\)\) x \+ "
                           r"B\(h\(x\)\) u = \[(.*?)\]", text)
        np.testing.assert_allclose([float(v) for v in fields.group(1).split()], f,
                                   rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose([float(v) for v in fields.group(2).split()], model,
                                   rtol=1e-5, atol=1e-5)
        rel = float(re.search(rf"relative disagreement ({NUMBER}) >", text).group(1))
        assert rel > MODEL_CHECK_TOL
        if which == "input":
            assert u != 0.0                                     # only u reveals it


def test_a_small_change_of_a_parameter_is_refused(well):
    _, d = well
    other = examples.double_well(damping=1.0 + 1e-3).plant
    with pytest.raises(ValueError, match="disagrees with the model"):
        simulate_plant(other, d, [0.5, 0.0], (0.0, 1.0))


def test_the_approximation_is_simulated_when_declared_so(pendulum):
    d = tsf.design_quadratic(pendulum.approximation)
    x0 = pendulum.initial_states[0]
    with pytest.raises(ValueError, match=r"'inverted pendulum' disagrees with the model "
                                         r"at x = .*approximate=True"):
        simulate_plant(pendulum.plant, d, x0, (0.0, 1.0))
    res = simulate_plant(pendulum.plant, d, x0, (0.0, 3.0), approximate=True)
    assert res.ok and np.abs(res.x[-1, 0]) < 1e-2
    assert res.model_check == ("skipped: the model is declared an approximation of the "
                               "plant (approximate=True)")
    # the numpy bool the package accepts for its flags
    again = simulate_plant(pendulum.plant, d, x0, (0.0, 0.1), approximate=np.bool_(True))
    assert again.model_check == res.model_check


def test_a_model_without_a_region_is_not_compared():
    ex = examples.doa_example()
    assert ex.model.region is None
    gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
                                 L=np.zeros((2, 1, 2)))
    wrong = Plant(lambda x, u: -ex.model.dynamics(x, u), 2, 1)  # not the model's plant
    res = simulate_plant(wrong, gains, [0.1, 0.1], (0.0, 0.1), model=ex.model)
    assert res.model_check.startswith("no region: not checked")


def test_a_vectorized_plant_that_does_not_broadcast_is_compared_point_by_point(well):
    ex, d = well

    def f(x, u):
        if np.ndim(x) != 1:
            raise TypeError("one state at a time")
        return ex.plant.field(x, u)

    declared = Plant(f, 2, 1, name="declared", vectorized=True)
    res = simulate_plant(declared, d, [0.5, 0.0], (0.0, 0.5))
    assert _agrees(res.model_check) < 1e-12


def test_the_comparison_is_cheap():
    bb = examples.ball_and_beam()  # n = 4: 4^4 grid nodes and 64 random points
    d = tsf.design_quadratic(bb.sector.model)
    x0 = 0.1 * bb.sector.region[1]
    simulate_plant(bb.plant, d, x0, (0.0, 1e-3))  # warm up (the broadcasts are tried)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        record = check_plant_model(bb.plant, bb.sector.model)
        best = min(best, time.perf_counter() - t0)
    assert "sample of 320 points" in record and _agrees(record) < 1e-12
    assert best < 0.05  # measured: about 1 ms


def test_approximate_must_be_a_bool(well):
    ex, d = well
    for bad in ("yes", 1, None):
        with pytest.raises(TypeError, match="approximate must be True or False"):
            simulate_plant(ex.plant, d, [0.5, 0.0], (0.0, 1.0), approximate=bad)


def test_the_ensemble_refuses_a_plant_that_is_not_its_model():
    """simulate_batch(plant=) runs the same comparison, with the same way out."""
    well = examples.double_well()
    d = tsf.design_quadratic(well.sector.model)
    x0 = 0.5 * well.initial_states
    ok = tsf.ensemble.simulate_batch(well.sector.model, d, x0, 0.2, 0.01, box=[1.5, 1.5],
                                     plant=well.plant)
    assert ok.status.shape == (4,)
    flipped = Plant.affine(lambda x: np.array([x[1], -x[0] - x[0] ** 3 - x[1] - x[1] ** 3]),
                           lambda x: np.array([[0.0 * x[0]], [1.0 + 0.0 * x[0]]]), 2, 1,
                           name="flipped", vectorized=True)
    with pytest.raises(ValueError, match="'flipped' disagrees with the model at x = "):
        tsf.ensemble.simulate_batch(well.sector.model, d, x0, 0.2, 0.01, box=[1.5, 1.5],
                                    plant=flipped)
    res = tsf.ensemble.simulate_batch(well.sector.model, d, x0, 0.2, 0.01, box=[1.5, 1.5],
                                      plant=flipped, approximate=True)
    assert res.status.shape == (4,)
    with pytest.raises(TypeError, match="approximate"):
        tsf.ensemble.simulate_batch(well.sector.model, d, x0, 0.2, 0.01, plant=well.plant,
                                    approximate="yes")
