"""Messages whose numbers can be compared (issue 38, item 6).

A message that compares two numbers ("lyapQF margin ... > tol = ...", "feasibility needs
< ...") prints them with enough significant digits to show two different numbers as
different, and a zero tolerance as ``0``, never ``-0``: the rule of
:func:`tsfuzzy._validation.comparable`, used by the acceptance rule of
:mod:`tsfuzzy._certify` and by the solve layer's rule on blocks given by coefficients.
"""

from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

from tsfuzzy import _certify, _solve, lmis, methods
from tsfuzzy._validation import comparable

NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?"


def _numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(NUMBER, text)]


# -- the rule ------------------------------------------------------------------------------

@pytest.mark.parametrize("a, b", [(1.00000012e-7, 1e-7), (-9.9999999e-10, -1e-9),
                                  (1.0, 1.0 + 2 ** -52), (0.1 + 0.2, 0.3),
                                  (123456.0, 123457.0)])
def test_two_different_numbers_never_print_alike(a, b):
    sa, sb = comparable(a, b)
    assert sa != sb
    assert float(sa) != float(sb)
    assert (float(sa) < float(sb)) == (a < b)  # and in the same order


def test_the_fewest_digits_and_the_same_for_every_value():
    assert comparable(1e-10, -1e-9) == ("1e-10", "-1e-09")
    assert comparable(0.123456, 0.5) == ("0.123", "0.5")
    assert comparable(1.23456, 1.23457) == ("1.23456", "1.23457")
    assert comparable(2.0, 2.0) == ("2", "2")  # equal values print alike
    assert comparable(1 / 3, digits=5) == ("0.33333",)


def test_zero_is_never_minus_zero_and_non_finite_values_print_as_such():
    assert comparable(-0.0) == ("0",)
    assert comparable(-0.0 * 1e-9, 1e-9) == ("0", "1e-09")
    assert comparable(math.nan, 1.0) == ("nan", "1")
    assert comparable(math.inf, 1e308) == ("inf", "1e+308")


# -- the acceptance rule ---------------------------------------------------------------------

SPEC = methods.get("local")
BLOCKS = {lmis.BlockLabel("T", (0,), "T[0]>0", "theo_suff"): -1e-6}
FAMILIES = {"theo_suff": -1e-6, "omega1": -1.0, "Q": -1.0, "X": -1.0, "lyapQF": -1.0}


def test_a_loose_family_just_above_tol_shows_the_difference():
    """The message of the trial: 'lyapQF margin 1e-07 > tol = 1e-07'."""
    ok, _, message = _certify.accept(SPEC, BLOCKS, dict(FAMILIES, lyapQF=1.00000012e-7),
                                     margin_tol=0.0, tol=1e-7, status="optimal")
    assert not ok
    found = re.search(rf"lyapQF margin ({NUMBER}) > tol = ({NUMBER})", message)
    assert found, message
    margin, tol = (float(v) for v in found.groups())
    assert margin > tol and tol == 1e-7
    assert found.group(1) != found.group(2)


def test_several_loose_families_each_differ_from_tol():
    fams = dict(FAMILIES, Q=1.0000000001e-7, lyapQF=3e-7)
    ok, _, message = _certify.accept(SPEC, BLOCKS, fams, margin_tol=0.0, tol=1e-7)
    assert not ok and "Q margin 1.0000000001e-07" in message
    assert "lyapQF margin 3e-07" in message  # 'g' drops the trailing zeros
    assert message.endswith("> tol = 1e-07")


def test_a_zero_margin_tolerance_prints_zero():
    """The message of the trial: 'feasibility needs < -0' (Theorem 3: margin_tol = 0)."""
    ok, _, message = _certify.accept(SPEC, BLOCKS, dict(FAMILIES, theo_suff=0.0),
                                     margin_tol=0.0, tol=1e-7)
    assert not ok and message.endswith("feasibility needs < 0")
    assert "-0" not in message


def test_a_strict_margin_just_above_the_tolerance_shows_the_difference():
    ok, _, message = _certify.accept(SPEC, BLOCKS, dict(FAMILIES, theo_suff=-9.9999999e-10),
                                     margin_tol=1e-9, tol=1e-7)
    assert not ok
    found = re.search(rf"eigenvalue is ({NUMBER}) .*needs < ({NUMBER})", message)
    assert found, message
    assert found.group(1) != found.group(2) and float(found.group(2)) == -1e-9
    assert float(found.group(1)) > float(found.group(2))


def test_a_scaled_tolerance_prints_the_threshold_itself():
    ok, _, message = _certify.accept(SPEC, BLOCKS, dict(FAMILIES, theo_suff=-2e-9),
                                     margin_tol=1e-9, tol=1e-7, scale=2.5)
    assert not ok and "needs < -2.5e-09 (-1e-09 x 2.5, the largest |x_j|)" in message


def test_the_rule_on_coefficients_shows_the_difference():
    """The non-strict blocks of a system given by its coefficients (certify_lmis)."""
    coef = SimpleNamespace(labels=["F0", "F1"], strict=[False, False])
    ok, margin, message, _ = _solve.accept_coefficients(
        coef, np.array([-1.0, 1.00000012e-7]), margin_tol=1e-9, tol=1e-7)
    assert not ok and margin == 1.00000012e-7
    found = re.search(rf"eigenvalue is ({NUMBER}) .*<= tol = ({NUMBER})", message)
    assert found, message
    assert found.group(1) != found.group(2)
    assert _numbers(found.group(0))[0] > _numbers(found.group(0))[-1]
