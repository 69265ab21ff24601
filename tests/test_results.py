"""Tests of tsfuzzy.results: the result objects of designs and certificates."""

import dataclasses

import matplotlib
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import results
from tsfuzzy.paper import examples

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def test_a_design_without_numbers_refuses_to_evaluate_gains(broken_solver):
    model = examples.stabilization_example(0.0, 1.0)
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
    ex = examples.doa_example()
    d = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar, zeta=ex.zeta)
    assert isinstance(d, results.Design) and isinstance(d, results.LocalDesign)
    assert d.eps == results.EPS and d.tol == results.FAMILY_TOL
    assert d.objective == d.log_det_H
    assert "LocalDesign" in repr(d)


def test_tolerances_and_classes_have_one_home():
    assert results.MARGIN_TOL == 1e-9 and results.EPS == 1e-6 and results.FAMILY_TOL == 1e-7
    assert tsf.Design is results.Design and tsf.LocalDesign is results.LocalDesign


# -- no gains from a design that is not feasible (issue 28, item 5) ---------------------

@pytest.fixture(scope="module")
def infeasible_design():
    d = tsf.design_quadratic(examples.stabilization_example(10.0, 2.0))
    assert d.verdict == "infeasible" and d.infeasibility.certified
    return d


@pytest.fixture(scope="module")
def local_designs():
    ex = examples.doa_example()
    d = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar, zeta=ex.zeta)
    assert d.verdict == "feasible"
    return ex, d, dataclasses.replace(d, verdict="undecided", feasible=False)


def _uses(design, model, xbar=None):
    """Every way the package offers to use a design's gains."""
    x, h = np.array([0.1, 0.0]), np.array([0.5, 0.5])
    uses = {
        "require_gains": lambda: design.require_gains(),
        "K_of": lambda: design.K_of(h),
        "L_of": lambda: design.L_of(h - h),
        "P_of": lambda: design.P_of(h),
        "control": lambda: design.control(x, hdot=[0.0, 0.0], h=h),
        "check_decrease": lambda: tsf.check_decrease(design),
    }
    if model.has_membership:
        uses.update({
            "simulate": lambda: tsf.simulation.simulate(model, design, x, (0.0, 0.1)),
            "closed_loop": lambda: tsf.simulation.closed_loop(model, design),
            "solve_hdot": lambda: tsf.simulation.solve_hdot(model, design, x),
            "loop_matrix": lambda: tsf.simulation.loop_matrix(model, design, x),
            "level_set": lambda: tsf.doa.level_set(model, design, xbar, 21),
            "lyapunov_values": lambda: tsf.doa.lyapunov_values(model, design, x[None]),
            "ray_exit": lambda: tsf.doa.ray_exit(model, design, [[1.0, 0.0]], xbar=xbar),
            "lyapunov_derivative": lambda: tsf.checks.lyapunov_derivative(
                model, design, X=x[None]),
            "audit": lambda: tsf.checks.audit(model, design, phi=28.5, xbar=xbar,
                                                    resolution=21),
            "simulate_batch": lambda: tsf.ensemble.simulate_batch(model, design, x[None],
                                                                  0.1, 0.01),
            "plot_phase_portrait": lambda: tsf.plots.plot_phase_portrait(
                plt.figure().add_subplot(), model, design, xbar, density=5),
        })
    return uses


def test_an_infeasible_design_has_no_gains(infeasible_design):
    d = infeasible_design
    assert not d.has_gains and not d.ok
    assert np.isnan(d.K).all() and np.isnan(d.L).all() and np.isnan(d.P).all()
    # the solver's numbers stay in variables, and no gains are made of them
    assert set(d.variables) == {"X", "M"} and np.all(np.isfinite(d.variables["X"]))
    for name, use in _uses(d, d.model).items():
        with pytest.raises(ValueError, match="this quadratic design is infeasible "
                                             r"\(certified\): it has no gains"):
            use()
        assert name  # every use raised


def test_an_undecided_design_has_no_gains(local_designs):
    ex, feasible, undecided = local_designs
    assert not undecided.has_gains and undecided.verdict == "undecided"
    assert np.isnan(undecided.K).all() and np.isnan(undecided.P).all()
    assert np.array_equal(undecided.variables["R"], feasible.variables["R"])
    for name, use in _uses(undecided, ex.model, ex.xbar).items():
        with pytest.raises(ValueError, match="this local design is undecided"):
            use()
        assert name
    plt.close("all")


def test_an_undecided_global_design_made_by_replace():
    g = tsf.design_global(examples.stabilization_example(8.0, 1.4), alpha=0.04, phi=1.0)
    assert g.has_gains
    u = dataclasses.replace(g, verdict="undecided", feasible=False)
    assert not u.has_gains and np.isnan(u.K).all() and np.isnan(u.L).all()
    with pytest.raises(ValueError, match="this global design is undecided"):
        u.control([1.0, 0.0], hdot=[0.0, 0.0], h=[0.5, 0.5])
    with pytest.raises(ValueError, match="undecided"):
        tsf.check_decrease(u)


def test_a_feasible_design_has_its_gains(local_designs):
    ex, d, _ = local_designs
    assert d.has_gains and np.all(np.isfinite(d.K)) and np.all(np.isfinite(d.P))
    for name, use in _uses(d, ex.model, ex.xbar).items():
        use()  # none raises
        assert name
    plt.close("all")
    q = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    assert q.has_gains and q.control([1.0, 0.0], hdot=[0.0, 0.0], h=[0.5, 0.5]).shape == (1,)
