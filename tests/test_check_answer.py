"""Tests of tsfuzzy.certificates.check_answer: another solver's answer, certified both ways.

* A design's own numbers, handed back as a foreign answer, get the design's verdict and
  margin, for every global method, feasible and infeasible.
* Multipliers a little off the certificate's equations (as a solver returns them) are
  still certified; multipliers that are not a certificate, and variables that do not
  satisfy the blocks, give "undecided", never a verdict.
* A singular slack matrix is not feasible, however negative the blocks.
* Bad input names the argument.
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates import check_answer
from tsfuzzy.paper import examples

ALPHA, PHI = 0.04, 1.0
FAMILY = examples.stabilization_example
METHODS = tsf.methods.REGION_METHODS


def _kw(d):
    return {"alpha": ALPHA, "vertices": d.vertices, "phi": np.full(2, PHI)}


def _design(method, a, b):
    return tsf.designs.design_method(method, FAMILY(a, b), alpha=ALPHA, phi=PHI)


@pytest.mark.parametrize("method", METHODS)
def test_a_feasible_design_handed_back_is_feasible_with_its_margin(method):
    d = _design(method, 0.0, 1.0)
    assert d.verdict == "feasible"
    c = check_answer(method, d.model, d.variables, **_kw(d))
    assert (c.verdict, c.ok, c.message, c.infeasibility) == ("feasible", True, "", None)
    assert c.margin == pytest.approx(d.margin, abs=1e-12)
    assert c.block_margins.keys() == d.block_margins.keys()
    assert c.n_blocks == len(d.block_margins)


@pytest.mark.parametrize("method", METHODS)
def test_an_infeasible_design_handed_back_is_infeasible(method):
    d = _design(method, 10.0, 2.0)
    assert d.verdict == "infeasible"
    Z = [Z for _, Z in d.infeasibility.multipliers]
    c = check_answer(method, d.model, d.variables, Z, **_kw(d))
    assert (c.verdict, c.ok) == ("infeasible", False)
    assert c.infeasibility.certified
    # as a solver returns them: a little off the equations, each still symmetric
    rng = np.random.default_rng(0)
    noisy = [Zk + 1e-10 * (E + E.T) for Zk in Z
             for E in [rng.normal(size=Zk.shape)]]
    assert check_answer(method, d.model, None, noisy, **_kw(d)).verdict == "infeasible"


def test_what_is_not_a_certificate_is_undecided():
    d = _design("global", 10.0, 2.0)
    blocks = tsf.evaluate_blocks("global", d.model, d.variables, alpha=ALPHA,
                                 vertices=d.vertices)
    eye = [np.eye(G.shape[0]) for _, G in blocks]
    c = check_answer("global", d.model, d.variables, eye, **_kw(d))
    assert c.verdict == "undecided" and not c.infeasibility.certified
    assert "not certified feasible" in c.message and "no Farkas certificate" in c.message
    # multipliers of a feasible point are no certificate either
    good = _design("global", 0.0, 1.0)
    c = check_answer("global", good.model, None, [Z for _, Z in d.infeasibility.multipliers],
                     **_kw(good))
    assert c.verdict == "undecided"
    # nothing given: nothing decided
    c = check_answer("global", d.model, **_kw(d))
    assert c.verdict == "undecided" and np.isnan(c.margin)
    assert "no variables were given" in c.message


def test_a_singular_slack_matrix_is_not_feasible():
    d = _design("global", 0.0, 1.0)
    bad = {**d.variables, "R": np.zeros((2, 2))}
    c = check_answer("global", d.model, bad, **_kw(d))
    assert c.verdict == "undecided"


def test_scaling_an_answer_keeps_its_verdict_and_a_sign_change_loses_it():
    d = _design("quadratic", 0.0, 1.0)
    half = {k: 0.5 * v for k, v in d.variables.items()}
    assert check_answer("quadratic", d.model, half).margin == pytest.approx(0.5 * d.margin)
    neg = {k: -v for k, v in d.variables.items()}
    assert check_answer("quadratic", d.model, neg).verdict == "undecided"


def test_bad_input_names_the_argument():
    d = _design("global", 0.0, 1.0)
    model, kw = d.model, _kw(d)
    with pytest.raises(ValueError, match="method"):
        check_answer("cubic", model, d.variables, **kw)
    with pytest.raises(ValueError, match="alpha is required"):
        check_answer("global", model, d.variables, vertices=d.vertices)
    with pytest.raises(ValueError, match="vertices is required"):
        check_answer("global", model, d.variables, alpha=ALPHA)
    with pytest.raises(ValueError, match=r"vertices must have shape \(p, 2\)"):
        check_answer("global", model, d.variables, alpha=ALPHA, vertices=np.ones((2, 3)))
    with pytest.raises(ValueError, match="phi is required"):
        check_answer("nullsum", model, None, alpha=ALPHA)
    with pytest.raises(TypeError, match="variables must be a dict"):
        check_answer("global", model, [1, 2], **kw)
    with pytest.raises(ValueError, match=r"missing \['U'\]"):
        check_answer("global", model, {k: v for k, v in d.variables.items() if k != "U"},
                     **kw)
    with pytest.raises(ValueError, match=r"variables\['R'\] must have shape \(2, 2\)"):
        check_answer("global", model, {**d.variables, "R": np.eye(3)}, **kw)
    with pytest.raises(TypeError, match="multipliers must be a sequence"):
        check_answer("global", model, None, 3.0, **kw)
    n_blocks = len(d.block_margins)
    with pytest.raises(ValueError, match=rf"one matrix per block \({n_blocks}\)"):
        check_answer("global", model, None, [np.eye(2)] * 2, **kw)
    with pytest.raises(ValueError, match=r"multipliers\[2\] .* must have shape \(4, 4\)"):
        check_answer("global", model, None, [np.eye(2)] * n_blocks, **kw)
    with pytest.raises(ValueError, match="margin_tol"):
        check_answer("global", model, d.variables, margin_tol=-1.0, **kw)
