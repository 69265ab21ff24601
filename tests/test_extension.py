"""A condition of one's own, declared once, posed by the one path of every design.

The condition is defined here, outside the package, with its public pieces only: the
quadratic PDC with a decay rate ``beta`` written as a new method (``2 beta X`` added to
every ``N_ii``, ``4 beta X`` to every ``N_ij + N_ji``), its ``beta`` an input and a
parameter of the compiled problem. Registered with :func:`tsfuzzy.methods.register`, it
is designed by :func:`tsfuzzy.designs.design_condition` and certified both ways: feasible
by its own blocks, re-evaluated here with numpy from the definition; infeasible by a
Farkas certificate that :func:`tsfuzzy.certificates.check_answer` re-checks from the
multipliers alone. The package's own decay-rate specification of the quadratic PDC is
the same condition, so the two verdicts must agree.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import lmis, methods
from tsfuzzy.paper import examples

NAME = "quadratic-decay (test)"
MODEL = examples.stabilization_example(0.0, 1.0)


def _decay_blocks(V: dict, data: dict, bmat) -> dict:
    X, beta = V["X"], data["beta"]
    out = []
    for label, G in lmis.quadratic_blocks(V, data["A"], data["B"], bmat):
        if label.family == "N":
            i, j = label.indices
            G = G + (2.0 if i == j else 4.0) * beta * X
        out.append((label, G))
    return {"decay": out}


CONDITION = methods.Method(
    NAME, "quadratic PDC with a decay rate", "quadratic PDC, decay rate",
    lmis.quadratic_variables, _decay_blocks, ("decay",), methods.recover_quadratic,
    uses_alpha=False, bound="none", derivative_gain=False,
    inputs=("beta",), parameters=("A", "B", "beta"))


@pytest.fixture
def registered():
    methods.register(CONDITION)
    try:
        yield CONDITION
    finally:
        methods.unregister(NAME)


def _own_margin(d, beta: float) -> float:
    """The largest eigenvalue of the condition's blocks at the design, from the theorem."""
    X, M = d.variables["X"], d.variables["M"]
    A, B = MODEL.A, MODEL.B
    r = MODEL.r

    def N(i, j):
        G = A[i] @ X + B[i] @ M[j]
        return G + G.T

    blocks = [-X] + [N(i, i) + 2 * beta * X for i in range(r)]
    blocks += [N(i, j) + N(j, i) + 4 * beta * X for i in range(r) for j in range(i + 1, r)]
    return max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for G in blocks)


@pytest.mark.parametrize("beta", [0.1, 0.3])
def test_a_registered_condition_is_designed_and_certified_feasible(registered, beta):
    d = tsf.designs.design_condition(NAME, MODEL, inputs={"beta": beta})
    assert d.method == NAME and d.verdict == "feasible"
    # its own blocks, re-evaluated here from the definition above
    assert _own_margin(d, beta) < -1e-9
    assert _own_margin(d, beta) == pytest.approx(d.margin, rel=1e-9, abs=1e-12)
    # the same condition as the package's decay-rate specification
    assert tsf.design_quadratic(MODEL, decay_rate=beta).verdict == "feasible"
    # and the gains it recovers are those of the PDC: K_j = M_j X^{-1}
    np.testing.assert_allclose(d.K, d.variables["M"] @ np.linalg.inv(d.variables["X"]))
    check = tsf.certificates.check_answer(NAME, MODEL, d.variables, inputs={"beta": beta})
    assert check.verdict == "feasible"


def test_a_registered_condition_is_certified_infeasible(registered):
    beta = 1.0
    d = tsf.designs.design_condition(NAME, MODEL, inputs={"beta": beta})
    assert d.verdict == "infeasible" and d.infeasibility.certified
    assert tsf.design_quadratic(MODEL, decay_rate=beta).verdict == "infeasible"
    Z = [np.asarray(z) for _, z in d.infeasibility.multipliers]
    check = tsf.certificates.check_answer(NAME, MODEL, multipliers=Z, inputs={"beta": beta})
    assert check.verdict == "infeasible"
    # multipliers that are no certificate are not taken for one
    wrong = [np.eye(z.shape[0]) for z in Z]
    assert tsf.certificates.check_answer(NAME, MODEL, multipliers=wrong,
                                         inputs={"beta": beta}).verdict == "undecided"


def test_one_compiled_problem_serves_every_beta(registered):
    tsf.clear_problem_cache()
    for beta in (0.1, 0.2, 0.3):
        tsf.designs.design_condition(NAME, MODEL, inputs={"beta": beta})
    info = tsf.problem_cache_info()
    assert (info.misses, info.hits) == (1, 2)


def test_the_registry_refuses_what_it_should(registered):
    with pytest.raises(ValueError, match="registered already"):
        methods.register(CONDITION)
    with pytest.raises(ValueError, match="book's methods"):
        methods.register(dataclasses.replace(CONDITION, name="global"))
    with pytest.raises(ValueError, match="needs"):
        tsf.designs.design_condition(NAME, MODEL)  # beta missing
    with pytest.raises(TypeError, match="Method"):
        methods.register("quadratic")
    with pytest.raises(ValueError, match="specifications apply"):
        tsf.designs.design_condition(NAME, MODEL, inputs={"beta": 0.1}, decay_rate=0.1)
    with pytest.raises(TypeError, match="unexpected keyword"):
        tsf.designs.design_condition(NAME, MODEL, inputs={"beta": 0.1}, decay=0.1)


def test_a_method_is_checked_when_declared():
    with pytest.raises(ValueError, match="objective"):
        dataclasses.replace(CONDITION, objective="cubic")
    with pytest.raises(TypeError, match="inputs"):
        dataclasses.replace(CONDITION, inputs="beta")
    with pytest.raises(TypeError, match="blocks"):
        dataclasses.replace(CONDITION, blocks=None)
