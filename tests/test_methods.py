"""Tests of tsfuzzy.methods: the registry every module reads method names and labels from.

* Each method's variables are those its design returns, its blocks are those the
  certificate re-evaluates, its recovery gives the design's gains, and its
  ``derivative_gain`` flag matches whether the design has an ``L``.
* The labels of the regions' plots and of the chapters' tables come from here.
* Block labels are structured: family and indices, also for ``q >= 10``.
"""

import pickle

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import methods
from tsfuzzy.paper import examples

FAMILY = examples.stabilization_example


@pytest.mark.parametrize("name", methods.REGION_METHODS)
def test_registry_matches_the_designs(name):
    spec = methods.get(name)
    d = tsf.designs.design_method(name, FAMILY(0.0, 1.0), alpha=0.04, phi=1.0)
    assert d.method == name and d.feasible
    assert set(d.variables) == {s.name for s in spec.variables(2, 2, 1)}
    K, L, P = spec.recover(d.variables, 2, 2, 1)
    np.testing.assert_allclose(K, d.K)
    np.testing.assert_allclose(L, d.L)
    np.testing.assert_allclose(P, d.P)
    assert bool(np.any(d.L != 0)) == spec.derivative_gain
    assert (d.alpha is not None) == spec.uses_alpha
    blocks = tsf.evaluate_blocks(name, d.model, d.variables, alpha=d.alpha,
                                 vertices=d.vertices, phi=np.ones(2))
    assert [str(label) for label, _ in blocks] == [str(k) for k in d.block_margins]


@pytest.mark.parametrize("name", ["local", "local-noL"])
def test_registry_matches_the_local_design(name):
    ex = examples.doa_example()
    dg = name == "local"
    d = tsf.design_local(ex.model, alpha=0.006 if dg else 0.016, phi=28.5 if dg else 12.0,
                         mu=0.83 if dg else None, xbar=ex.xbar, zeta=ex.zeta, derivative_gain=dg)
    spec = methods.get(name)
    assert d.method == name and spec.local and spec.strict == ("theo_suff",)
    assert set(d.variables) == {s.name for s in spec.variables(2, 2, 1)}
    groups = {label.group for label in d.block_margins}
    assert groups == set(tsf.local.FAMILIES) - (set() if dg else {"X"})


def test_labels_of_plots_and_tables_come_from_the_registry():
    for name in methods.REGION_METHODS:
        assert tsf.plots.REGION_STYLES[name]["label"] == methods.METHODS[name].legend
    assert [methods.label(m) for m in methods.REGION_METHODS] == [
        "quadratic PDC", "FLF PDC, null-sum", "Theorem 2 without L", "Theorem 2"]


def test_get_rejects_unknown_names():
    with pytest.raises(ValueError, match="unknown method 'cubic'"):
        methods.get("cubic")
    with pytest.raises(ValueError, match="choose from"):
        methods.get("local", methods.REGION_METHODS)
    with pytest.raises(ValueError, match="unknown method"):
        methods.get(3)


def test_block_labels_are_structured_beyond_ten_rows():
    # chapter 7 used to parse "q<digit>" out of the text, which breaks at q >= 10
    ex = examples.doa_example()
    zeta = [np.tile(z, (6, 1)) for z in ex.zeta]  # 12 rows per rule
    fam = tsf.lmis.local_blocks(
        {"T": [np.eye(2)] * 2, "R": np.eye(2), "S": [np.zeros((1, 2))] * 2,
         "U": [np.zeros((1, 2))] * 2, "H": np.eye(2)},
        list(ex.model.A), list(ex.model.B), 0.006, np.full(2, 28.5), np.full(2, 0.83),
        ex.xbar, zeta, tsf.derivative_vertices(-28.5, 28.5, r=2), np.block)
    qs = {label.indices[3] for label, _ in fam["Q"]}
    assert qs == set(range(12))
    label = fam["Q"][-1][0]
    assert label.family == "Q" and "q11" in label
    again = pickle.loads(pickle.dumps(label.in_group("Q")))
    assert again == label.in_group("Q") and again.group == "Q"
    assert again.indices == label.indices and again.family == "Q"
