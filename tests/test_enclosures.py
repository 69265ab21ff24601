"""Tests of tsfuzzy.enclosures: interval arithmetic and branch and bound.

* Soundness: the enclosure of random expressions (sums, products, quotients, powers,
  sin, cos, exp, log, sqrt, atan, tanh, sinc and its derivatives) on random boxes holds
  the value at many points of the box, evaluated exactly enough (mpmath at 50 digits).
* The outward rounding is exact where the float result is: x^2 at 1.5 is 2.25, cos 0 is 1.
* Known ranges: x^2, sinc, cos on boxes where the range is known in closed form are
  enclosed within the stated tightness of the true range's width beyond it.
* sinc's derivatives in floating point against mpmath.
* Refusals: a function with a pole in the box, a bound that does not hold (the sub-box,
  the point and the excess named), bad arguments.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from tsfuzzy import enclosures as enc
from tsfuzzy.enclosures import (
    Interval,
    IntervalFunction,
    NotDefinedError,
    SincDerivative,
    enclose_range,
    prove_bounds,
    sinc_derivative_numpy,
)

X1, X2, X3 = sp.symbols("x1 x2 x3")
SYMS = [X1, X2, X3]


def _random_expr(rng: np.random.Generator, depth: int) -> sp.Expr:
    if depth == 0:
        k = rng.integers(0, 4)
        if k == 3:
            return sp.Rational(int(rng.integers(-9, 10)), int(rng.integers(1, 7)))
        return SYMS[k]
    op = rng.integers(0, 12)
    a = _random_expr(rng, depth - 1)
    b = _random_expr(rng, depth - 1)
    return [a + b, a * b, a - b, a ** 2, a ** 3, sp.sin(a), sp.cos(a), sp.exp(a / 4),
            sp.atan(a), sp.tanh(a), sp.sinc(a), SincDerivative(int(rng.integers(1, 3)), a)
            ][op]


def _mp_value(expr: sp.Expr, point: np.ndarray) -> mpmath.mpf:
    """The exact-enough value of ``expr`` at a float point (50 digits)."""
    t = sp.Dummy("t")
    e = expr.replace(SincDerivative, lambda k, a: sp.diff(sp.sin(t) / t, t, int(k)).subs(
        t, a) if k else sp.sinc(a))
    subs = {s: sp.Float(float(v), 60) for s, v in zip(SYMS, point, strict=True)}
    return sp.N(e.subs(subs), 50)


def test_enclosures_hold_the_values_of_random_expressions():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        expr = _random_expr(rng, 3)
        if expr.has(SincDerivative) and any(
                a.args[1].free_symbols == set() for a in expr.atoms(SincDerivative)):
            continue
        fn = IntervalFunction(expr, SYMS)
        lo = rng.uniform(-2, 1, 3)
        hi = lo + rng.uniform(0.01, 1.5, 3)
        whole = fn.enclosure(lo, hi)
        if not whole.finite:
            continue
        for point in rng.uniform(lo, hi, (8, 3)):
            try:
                v = _mp_value(expr, point)
            except (ZeroDivisionError, ValueError):
                continue
            if not v.is_real:
                continue
            v = float(v)
            assert whole.lo - 1e-300 <= v <= whole.hi, (expr, lo, hi, point, v, whole)
            at = fn.at(point)
            assert at.lo <= v <= at.hi or abs(v - at.lo) <= 4e-16 * max(1.0, abs(v)), (
                expr, point, v, at)
            checked += 1
    assert checked > 200


def test_point_evaluations_hold_the_exact_value():
    """The float interval of a point evaluation holds the value exact to 50 digits."""
    rng = np.random.default_rng(4)
    for _ in range(300):
        expr = _random_expr(rng, 2)
        fn = IntervalFunction(expr, SYMS)
        point = rng.uniform(-3, 3, 3)
        at = fn.at(point)
        if not at.finite:
            continue
        v = _mp_value(expr, point)
        assert sp.Float(at.lo, 30) <= v <= sp.Float(at.hi, 30), (expr, point, v, at)


def test_rounding_moves_only_where_the_result_is_inexact():
    assert (Interval(1.5) * Interval(1.5)).lo == 2.25 == (Interval(1.5) ** 2).hi
    assert (Interval(0.1) + Interval(0.2)).lo < 0.30000000000000004
    third = Interval(1.0) / Interval(3.0)
    # one ulp wide, on the side of the exact 1/3 (fl(1/3) is below it)
    assert third.lo == 1 / 3 and third.hi == math.nextafter(1 / 3, math.inf)
    assert (Interval(3.0) / Interval(4.0)).lo == 0.75 == (Interval(3.0) / Interval(4.0)).hi
    rng = np.random.default_rng(0)
    from fractions import Fraction
    for a, b in rng.normal(size=(500, 2)) * 10.0 ** rng.integers(-5, 5, (500, 2)):
        q = Interval(a) / Interval(b)
        exact = Fraction(a) / Fraction(b)
        assert Fraction(q.lo) <= exact <= Fraction(q.hi)
        assert q.hi == q.lo or q.hi == math.nextafter(q.lo, math.inf)
    assert IntervalFunction(sp.cos(X1), SYMS).at([0.0, 0.0, 0.0]).hi == 1.0
    assert enclose_range(IntervalFunction(X1 ** 2, SYMS), [-1.5] * 3, [1.5] * 3).upper == 2.25


@pytest.mark.parametrize("expr,lo,hi,true", [
    (X1 ** 2, -1.5, 1.5, (0.0, 2.25)),
    (sp.sinc(X1), -0.5, 0.5, (math.sin(0.5) / 0.5, 1.0)),
    (sp.sinc(X1), -0.2, 0.8, (math.sin(0.8) / 0.8, 1.0)),
    (sp.cos(X1), -1.0, 2.0, (math.cos(2.0), 1.0)),
    (X1 ** 2 - X1, -1.0, 1.0, (-0.25, 2.0)),
    (sp.sin(X1) * sp.exp(-X1 / 3), 0.0, 6.0, None),
])
def test_known_ranges_are_enclosed_within_the_tightness(expr, lo, hi, true):
    r = enclose_range(IntervalFunction(expr, SYMS), [lo] * 3, [hi] * 3, tightness=0.005)
    if true is None:  # the range from a fine sample (inner), for the check of tightness
        s = np.linspace(lo, hi, 200001)
        vals = np.sin(s) * np.exp(-s / 3)
        true = (vals.min(), vals.max())
    a, b = true
    assert r.lower <= a + 1e-15 and r.upper >= b - 1e-15
    assert r.inner_lower >= a - 1e-12 and r.inner_upper <= b + 1e-12
    width = b - a
    assert (a - r.lower) <= 0.005 * width + 1e-15 and (r.upper - b) <= 0.005 * width + 1e-15
    assert r.tightness <= 0.005 and r.boxes > 0
    assert r.words().startswith("proven: interval arithmetic")


def test_only_the_coordinates_an_expression_uses_are_split():
    f = IntervalFunction(sp.sinc(X3) * X2 ** 2, SYMS)
    assert f.active == (1, 2)
    r = enclose_range(f, [-1, -1, -0.5], [1, 1, 0.5])
    assert r.lower == 0.0 and r.upper == 1.0


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_sinc_derivatives_in_floats_match_mpmath(k):
    x = np.concatenate([np.linspace(-6, 6, 97), [0.0, 1e-9, 0.4999, 0.5001, -0.5]])
    got = sinc_derivative_numpy(k, x)
    t = sp.Symbol("t")
    d = sp.diff(sp.sin(t) / t, t, k) if k else sp.sin(t) / t
    for xi, gi in zip(x, got, strict=True):
        want = (sp.Rational((-1) ** (k // 2), k + 1) if k % 2 == 0 else 0) if xi == 0 else \
            float(sp.N(d.subs(t, sp.Float(float(xi), 40)), 30))
        assert abs(gi - float(want)) <= 1e-12, (k, xi, gi, want)


def test_sinc_derivative_enclosures_hold_their_values():
    rng = np.random.default_rng(8)
    for k in range(4):
        f = IntervalFunction(SincDerivative(k, X1), SYMS)
        for _ in range(60):
            lo = rng.uniform(-5, 4)
            hi = lo + rng.uniform(1e-3, 2.5)
            box = f.enclosure([lo, 0, 0], [hi, 0, 0])
            vals = sinc_derivative_numpy(k, np.linspace(lo, hi, 501))
            assert box.lo <= vals.min() + 1e-12 and vals.max() - 1e-12 <= box.hi, (k, lo, hi)
            assert abs(box.lo) <= 1 / (k + 1) + 1e-15 and abs(box.hi) <= 1 / (k + 1) + 1e-15
    assert sp.diff(SincDerivative(0, X1), X1) == SincDerivative(1, X1)
    assert SincDerivative(2, sp.Integer(0)) == sp.Rational(-1, 3)


def test_a_pole_in_the_box_is_refused_with_the_sub_box():
    with pytest.raises(NotDefinedError, match=r"1/x1 has no finite enclosure on the sub-box "
                                              r"x1 in \["):
        enclose_range(IntervalFunction(1 / X1, SYMS), [-1, 0, 0], [1, 1, 1])
    with pytest.raises(NotDefinedError, match="sympy.sinc"):
        enclose_range(IntervalFunction(sp.sin(X1) / X1, SYMS), [-1, 0, 0], [1, 1, 1])
    with pytest.raises(NotDefinedError):
        enclose_range(IntervalFunction(sp.log(X2), SYMS), [0, -1, 0], [1, 1, 1])


def test_bounds_are_proven_or_refused_with_the_sub_box_and_the_excess():
    f = IntervalFunction(sp.sinc(X3), SYMS)
    assert prove_bounds(f, [-1, -1, -0.5], [1, 1, 0.5], 0.95, 1.0) > 0
    with pytest.raises(ValueError, match=r"exceeds its upper bound 0.999 at x = \[.*\] "
                                         r"\(value 1, by 0.001\), on the sub-box x3 in"):
        prove_bounds(f, [-1, -1, -0.5], [1, 1, 0.5], 0.9, 0.999)
    with pytest.raises(ValueError, match="lower bound 0.96"):
        prove_bounds(f, [-1, -1, -0.5], [1, 1, 0.5], 0.96, 1.0)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="not among the states"):
        IntervalFunction(X1 + sp.Symbol("y"), [X1])
    with pytest.raises(ValueError, match="does not know"):
        IntervalFunction(sp.gamma(X1), [X1])
    f = IntervalFunction(X1, [X1])
    with pytest.raises(ValueError, match="the box must be finite"):
        enclose_range(f, [1.0], [0.0])
    with pytest.raises(ValueError, match="tightness"):
        enclose_range(f, [0.0], [1.0], tightness=0)
    with pytest.raises(ValueError, match="max_boxes"):
        enclose_range(f, [0.0], [1.0], max_boxes=0)
    with pytest.raises(TypeError):
        Interval(1.0) ** 0.5


def test_a_budget_that_runs_out_still_gives_a_proven_but_looser_enclosure():
    f = IntervalFunction(sp.sin(5 * X1) * sp.cos(3 * X2), SYMS)
    loose = enclose_range(f, [-2, -2, 0], [2, 2, 0], max_boxes=5)
    tight = enclose_range(f, [-2, -2, 0], [2, 2, 0])
    assert loose.lower <= tight.lower and loose.upper >= tight.upper
    assert loose.tightness >= tight.tightness and tight.tightness <= enc.DEFAULT_TIGHTNESS


def test_a_product_bounds_every_corner_when_two_round_alike():
    """-1 * 1 and 5 * (-0.2) both round to -1.0, but 5 fl(0.2) = 1 + 2^-54 exactly: the
    lower end must be below -1 (it once took the first corner's exact -1)."""
    from fractions import Fraction

    got = Interval(-1.0, 5.0) * Interval(-0.2, 1.0)
    assert Fraction(got.lo) <= Fraction(5) * Fraction(-0.2) < -1
    rng = np.random.default_rng(11)
    ends = [-5.0, -1.0, -0.3, -0.2, 0.1, 0.2, 1.0, 3.0]
    for _ in range(2000):
        a, b = np.sort(rng.choice(ends, 2)), np.sort(rng.choice(ends, 2))
        got = Interval(*a) * Interval(*b)
        corners = [Fraction(float(x)) * Fraction(float(y)) for x in a for y in b]
        assert Fraction(got.lo) <= min(corners) and max(corners) <= Fraction(got.hi)
