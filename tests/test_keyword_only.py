"""alpha, phi (and Theorem 3's mu, xbar, zeta, derivative_gain) are keyword-only.

Every design takes them by keyword only: a call by position raises ``TypeError`` (the
0.1.0 that accepted them by position with a warning was never released, and its shims
are gone), so that ``design_global(model, 1.0, 0.05)``, alpha and phi swapped, cannot run.
"""

from __future__ import annotations

import inspect

import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples

MODEL = examples.stabilization_example(8.0, 1.4)
EX = examples.doa_example()

#: function -> the names that are keyword-only
KEYWORD_ONLY = {
    tsf.design_global: ("alpha", "phi"),
    tsf.design_flf_nullsum: ("alpha", "phi"),
    tsf.designs.design_method: ("alpha", "phi"),
    tsf.design_local: ("alpha", "phi", "mu", "xbar", "zeta", "derivative_gain"),
    tsf.search.largest_phi: ("alpha",),
}

#: a call of each with those names by position
POSITIONAL = {
    "design_global": lambda: tsf.design_global(MODEL, 0.04, 1.0),
    "design_global swapped": lambda: tsf.design_global(MODEL, 1.0, 0.05),
    "design_flf_nullsum": lambda: tsf.design_flf_nullsum(MODEL, 0.04, 1.0),
    "design_method": lambda: tsf.designs.design_method("global-noL", MODEL, 0.04, 1.0),
    "design_local": lambda: tsf.design_local(EX.model, 0.006, 28.5, 0.83, EX.xbar,
                                             EX.zeta),
    "largest_phi": lambda: tsf.search.largest_phi(MODEL, "global", 0.04,
                                                  bracket=(2.0, 8.0), rtol=0.5),
}


@pytest.mark.parametrize("fn", list(KEYWORD_ONLY), ids=lambda f: f.__name__)
def test_the_signature_says_keyword_only(fn):
    params = inspect.signature(fn).parameters
    for name in KEYWORD_ONLY[fn]:
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY, (fn.__name__, name)


@pytest.mark.parametrize("call", list(POSITIONAL))
def test_by_position_is_a_type_error(call):
    with pytest.raises(TypeError, match="positional argument"):
        POSITIONAL[call]()


def test_a_missing_argument_raises():
    with pytest.raises(TypeError, match="alpha"):
        tsf.design_global(MODEL, phi=1.0)  # alpha has no default
