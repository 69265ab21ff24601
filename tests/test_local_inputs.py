"""Theorem 3's inputs protect its guarantee (issue 29, item 3).

``design_local`` (through ``check_local_inputs``) refuses a model without gradients, a
gradient that disagrees with finite differences of the memberships on the box, and a
``zeta`` whose hull misses the sampled gradients, each with the worst point and the size
of the violation; the public checks say the same on their own.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples

EX = examples.doa_example()
WITH_L = {"alpha": 0.006, "phi": 28.5, "mu": 0.83}


def _model(gradient):
    return tsf.TSModel(EX.model.A, EX.model.B, membership=EX.model.memberships,
                       gradient=gradient)


def test_a_model_without_gradients_is_a_clear_error():
    for model in (tsf.TSModel(EX.model.A, EX.model.B),
                  tsf.TSModel(EX.model.A, EX.model.B, membership=EX.model.memberships)):
        with pytest.raises(ValueError, match="Theorem 3 needs the memberships and their "
                                             "gradients.*gradient="):
            tsf.design_local(model, xbar=EX.xbar, zeta=EX.zeta, **WITH_L)


def test_a_gradient_wrong_by_a_factor_is_refused_with_the_point():
    wrong = _model(lambda x: -3 * EX.model.gradients(x))
    with pytest.raises(ValueError, match=r"gradient of h_1 disagrees with finite "
                                         r"differences .* at x = \[") as info:
        tsf.design_local(wrong, xbar=EX.xbar, zeta=EX.zeta, **WITH_L)
    assert "error" in str(info.value) and "tolerance" in str(info.value)


def test_a_gradient_off_by_a_small_shift_is_refused_too():
    shifted = _model(lambda x: EX.model.gradients(x) + np.array([[1e-3, 0], [-1e-3, 0]]))
    with pytest.raises(ValueError, match="disagrees"):
        tsf.gradients.check_gradient(shifted, EX.xbar)
    assert tsf.gradients.check_gradient(EX.model, EX.xbar) < 1e-8


def test_a_zeta_too_small_is_refused_with_the_worst_point():
    small = [0.2 * z for z in EX.zeta]
    with pytest.raises(ValueError, match=r"zeta\[0\] does not hold the gradient of h_1 .* "
                                         r"at x = \[.*distance 0.4") as info:
        tsf.design_local(EX.model, xbar=EX.xbar, zeta=small, **WITH_L)
    assert "tolerance" in str(info.value)


def test_the_exact_hull_passes_and_a_general_hull_is_checked():
    # the tight rows of chapter 7 are the exact range of 0.5 cos x1 on |x1| <= 2
    tight = [np.array([[0.5, 0.0], [0.5 * np.cos(2.0), 0.0]]),
             np.array([[-0.5, 0.0], [-0.5 * np.cos(2.0), 0.0]])]
    assert tsf.gradients.check_zeta(EX.model, tight, EX.xbar) <= 1e-12
    # a triangle (not box corners) that holds the segment of gradients, and one that does not
    tri = np.array([[0.6, -0.1], [0.6, 0.1], [-0.3, 0.0]])
    assert tsf.gradients.check_zeta(EX.model, [tri, -tri], EX.xbar) <= 1e-8
    with pytest.raises(ValueError, match=r"zeta\[0\]"):
        tsf.gradients.check_zeta(EX.model, [tri[:2], -tri], EX.xbar)


def test_the_checks_refuse_bad_boxes():
    with pytest.raises(ValueError, match="lo < hi"):
        tsf.gradients.check_gradient(EX.model, [[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="region must be"):
        tsf.gradients.check_zeta(EX.model, EX.zeta, [1.0, 2.0, 3.0])


def test_the_checks_run_once_per_model_and_inputs(monkeypatch):
    calls = []
    real = tsf.gradients.check_gradient
    monkeypatch.setattr(tsf.local, "check_gradient",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    model = _model(EX.model.gradients)
    for _ in range(2):
        tsf.local.check_local_inputs(model, 28.5, 0.83, EX.xbar, EX.zeta)
    assert len(calls) == 1


# -- an xbar larger than the model's region (issue 38, item 6) -------------------------------

WELL = examples.double_well().sector  # a sector model on |x_k| <= 1.5
PENDULUM = examples.inverted_pendulum().sector


def test_an_xbar_beyond_the_region_names_xbar_the_coordinate_and_the_bound():
    with pytest.raises(ValueError, match=r"^xbar\[1\] = 2 exceeds the model's region in "
                                         r"coordinate 1: .*region\[1, 1\] = 1\.5 .*"
                                         r"take xbar\[1\] <= 1\.5$"):
        tsf.design_local(WELL.model, **WITH_L, xbar=[1.5, 2.0], zeta=WELL.zeta)
    # the pendulum of chapter 10, both coordinates outside: the farthest is named first
    with pytest.raises(ValueError, match=r"^xbar\[1\] = 6 exceeds .*region\[1, 1\] = 4 .*"
                                         r"also outside the region: xbar\[0\]"):
        tsf.design_local(PENDULUM.model, **WITH_L, xbar=1.5 * PENDULUM.xbar,
                         zeta=PENDULUM.zeta)
    with pytest.raises(ValueError, match=r"xbar\[0\]"):
        tsf.local.check_local_inputs(WELL.model, 28.5, None, [1.6, 1.0], WELL.zeta,
                                     derivative_gain=False)


def test_an_xbar_on_the_region_is_accepted():
    for sec in (WELL, PENDULUM):
        _, _, _, xbar, _ = tsf.local.check_local_inputs(sec.model, 28.5, 0.83,
                                                        sec.xbar, sec.zeta)
        assert np.array_equal(xbar, sec.xbar)
    # a rounding above the bound is not a box outside the region
    tsf.local.check_local_inputs(WELL.model, 28.5, 0.83, WELL.xbar * (1 + 1e-15), WELL.zeta)


def test_an_asymmetric_region_names_the_bound_the_box_crosses():
    model = tsf.TSModel(EX.model.A, EX.model.B, membership=EX.model.memberships,
                        gradient=EX.model.gradients, region=[[-1.0, -3.0], [2.0, 3.0]])
    with pytest.raises(ValueError, match=r"xbar\[0\] = 1\.5 exceeds .*region\[0, 0\] = -1 "
                                         r"\(the model is valid on -1 <= x\[0\] <= 2 only\); "
                                         r"take xbar\[0\] <= 1$"):
        tsf.local.check_local_inputs(model, 28.5, 0.83, [1.5, 1.0], EX.zeta)
    off = tsf.TSModel(EX.model.A, EX.model.B, region=[[0.5, -1.0], [2.0, 1.0]])
    with pytest.raises(ValueError, match=r"xbar\[0\] .*no box \|x\| <= xbar lies inside it"):
        tsf.local.check_local_inputs(off, 28.5, 0.83, [0.1, 0.1], EX.zeta)


def test_the_searches_refuse_the_same_xbar():
    with pytest.raises(ValueError, match=r"xbar\[1\] = 2 exceeds the model's region"):
        tsf.search.doa_area_search(WELL.model, [1.5, 2.0], WELL.zeta, alphas=[0.006],
                                   phis=[28.5], mus=[0.83])
    with pytest.raises(ValueError, match=r"xbar\[1\] = 2 exceeds the model's region"):
        tsf.search.largest_decay_rate(WELL.model, "local", alpha=0.006, phi=28.5, mu=0.83,
                                      xbar=[1.5, 2.0], zeta=WELL.zeta, bracket=(0.0, 1.0))
