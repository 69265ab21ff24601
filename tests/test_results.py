"""Tests of tsfuzzy.results: the result objects of designs and certificates."""

import pytest

import tsfuzzy as tsf
from tsfuzzy import results


def test_a_design_without_numbers_refuses_to_evaluate_gains(broken_solver):
    model = tsf.examples.stabilization_example(0.0, 1.0)
    d = tsf.design_quadratic(model)
    assert not d.has_gains and not d.feasible
    with pytest.raises(ValueError, match="no gains"):
        d.require_gains()
    with pytest.raises(ValueError, match="no gains"):
        d.K_of([0.5, 0.5])
    with pytest.raises(ValueError, match="no gains"):
        tsf.check_decrease(d)
    with pytest.raises(ValueError, match="no gains"):
        tsf.simulation.solve_hdot(model, d, [0.0, 0.0])


def test_local_design_is_a_design_with_its_extras():
    ex = tsf.examples.doa_example()
    d = tsf.design_local(ex.model, 0.006, 28.5, 0.83, ex.xbar, ex.zeta)
    assert isinstance(d, results.Design) and isinstance(d, results.LocalDesign)
    assert d.eps == results.EPS and d.tol == results.FAMILY_TOL
    assert d.objective == d.log_det_H
    assert "LocalDesign" in repr(d)


def test_tolerances_and_classes_have_one_home():
    assert results.MARGIN_TOL == 1e-9 and results.EPS == 1e-6 and results.FAMILY_TOL == 1e-7
    assert tsf.Design is results.Design and tsf.LocalDesign is results.LocalDesign
