"""Proven enclosures of a function's range on a box: interval arithmetic and branch and bound.

A premise ``z_j(x)`` of a sector model, or an entry of a membership gradient, is a SymPy
expression of the states. :class:`IntervalFunction` compiles it, and its exact gradient
(``sympy.diff``), for **interval arithmetic**: every operation returns an interval
that contains every value the operation can take on its input intervals, so the result
contains the function's range on the box. The arithmetic is rigorous under IEEE 754
double arithmetic (round to nearest) and Arb's ball arithmetic:

* ``+``, ``-``, ``*``, ``/`` and integer powers are computed on the endpoints in double
  precision, and a result is moved one ulp outward (``math.nextafter``) on the side
  where Knuth's TwoSum or Dekker's product shows that the rounding went inward (IEEE
  rounds the exact result to a neighbouring float, so the moved one is on the safe
  side; an exact result is kept);
* ``sin``, ``cos``, ``exp``, ``log``, ``sqrt``, ``atan``, ``tanh`` and ``sinc`` evaluate
  at the endpoints (and at the extrema a ``sin`` or ``cos`` interval holds) with Arb's
  ball arithmetic (python-flint), whose results contain the exact values, then move one
  ulp outward;
* numbers of the expression (SymPy ``Integer``, ``Rational``, ``Float``, ``pi``) enter as
  the smallest float interval that holds their exact value.

``sinc`` (``sin x / x``, 1 at 0, ``sympy.sinc``) and its derivatives are primitives
defined on the whole line, so a removable singularity needs no special care: write
``sympy.sinc(x)`` for ``sin(x)/x``. Its ``k``-th derivative is
``int_0^1 t^k cos^(k)(t x) dt``, so ``|sinc^(k)| <= 1 / (k + 1)`` everywhere, which
bounds it on an interval from its value at the centre.

Interval evaluation overestimates on wide boxes (the dependency problem). The
**mean-value form** ``f(c) + grad f(X) (X - c)`` overestimates by the square of the
width, and **branch and bound** (:func:`enclose_range`) bisects the box, keeping the
boxes whose enclosure could still hold the extreme, until the enclosure is within a
stated share of the sampled range: the values at the boxes' centres are values of the
function, so the range contains them, and the enclosure's excess over the true range is
at most its excess over theirs. A box on which a partial derivative keeps one sign is
reduced to its face (the monotonicity test), so an extreme on the boundary, such as
``x^2 = 2.25`` at ``x = 1.5``, is enclosed exactly.

A function that is not defined on some sub-box (a division by an interval holding zero,
the logarithm of a non-positive number) is refused with that sub-box named
(:class:`NotDefinedError`, a ``ValueError``).

Needs SymPy, the optional extra ``tsfuzzy[plants]``, and python-flint (a dependency).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

try:
    import sympy as sp
    from flint import arb, fmpq
except ImportError as exc:  # pragma: no cover - the extra is installed in the book's env
    raise ImportError("tsfuzzy.enclosures needs SymPy and python-flint: install the extra "
                      "with  pip install 'tsfuzzy[plants]'") from exc

__all__ = [
    "DEFAULT_TIGHTNESS",
    "MAX_BOXES",
    "Interval",
    "IntervalFunction",
    "NotDefinedError",
    "Range",
    "SincDerivative",
    "enclose_range",
    "prove_bounds",
    "sinc_derivative_numpy",
    "written",
]

#: Default tightness: branch and bound stops when the enclosure exceeds the sampled range
#: by at most this share of the sampled range's width on each side.
DEFAULT_TIGHTNESS = 0.005
#: Default budget of boxes per extreme.
MAX_BOXES = 20000
_INF = math.inf
#: A box narrower than this share of the region in every coordinate that still has no
#: finite enclosure is where the function is not defined.
_TINY_SHARE = 2.0 ** -40


def _down(v: float) -> float:
    return math.nextafter(v, -_INF)


def _up(v: float) -> float:
    return math.nextafter(v, _INF)


_SPLIT = 134217729.0  # 2^27 + 1, Veltkamp's splitting constant
_SAFE_HI, _SAFE_LO = 2.0 ** 995, 2.0 ** -960  # no overflow or underflow in the checks


def _sum(a: float, b: float) -> tuple[float, float]:
    """``a + b`` rounded down and up: ``fl(a + b)`` moved one ulp only where Knuth's
    error-free TwoSum says the rounding went that way."""
    s = a + b
    if not math.isfinite(s):
        return s, s
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # a + b = s + err exactly (round to nearest)
    if err > 0:
        return s, _up(s)
    if err < 0:
        return _down(s), s
    return s, s


def _product_error(a: float, b: float, p: float) -> float:
    """``a b - p`` exactly, for ``p = fl(a b)`` (Dekker's product with Veltkamp's
    splitting; exact in round to nearest without overflow or underflow)."""
    t = _SPLIT * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLIT * b
    bh = t - (t - b)
    bl = b - bh
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _prod(a: float, b: float) -> tuple[float, float]:
    """``a * b`` rounded down and up (Dekker's error-free product where it is safe, one
    ulp outward on both sides otherwise)."""
    p = a * b
    if not math.isfinite(p):
        return p, p
    if a == 0.0 or b == 0.0:
        return 0.0, 0.0
    if not (_SAFE_LO < abs(p) < _SAFE_HI and abs(a) < _SAFE_HI and abs(b) < _SAFE_HI):
        return _down(p), _up(p)
    err = _product_error(a, b, p)  # a b = p + err exactly
    if err > 0:
        return p, _up(p)
    if err < 0:
        return _down(p), p
    return p, p


class NotDefinedError(ValueError):
    """A function has no finite enclosure on a sub-box (it is not defined there).

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import IntervalFunction, NotDefinedError, enclose_range
    >>> x = sp.Symbol("x")
    >>> try:
    ...     enclose_range(IntervalFunction(sp.sin(x) / x, [x]), [-1.0], [1.0])
    ... except NotDefinedError as exc:
    ...     print(str(exc)[:62])
    f = sin(x)/x has no finite enclosure on the sub-box x in [-9.0
    """


# -- intervals ---------------------------------------------------------------------------

class Interval:
    """A closed interval ``[lo, hi]`` of floats, with outward-rounded arithmetic.

    A non-finite endpoint marks a function that is not bounded on the input intervals.

    Parameters
    ----------
    lo : float
    hi : float, optional
        ``lo`` by default (a point).

    Examples
    --------
    >>> from tsfuzzy.enclosures import Interval
    >>> x = Interval(-1.0, 2.0)
    >>> y = x * x + 1
    >>> y.lo <= 1.0 - 2.0 and y.hi >= 5.0   # the dependency problem: [-1, 5] holds [1, 5]
    True
    >>> (x ** 2).lo, (x ** 2).hi >= 4.0
    (0.0, True)
    """

    __slots__ = ("hi", "lo")

    def __init__(self, lo: float, hi: float | None = None) -> None:
        self.lo = float(lo)
        self.hi = float(lo if hi is None else hi)

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    @property
    def finite(self) -> bool:
        """bool: both endpoints are finite numbers."""
        return math.isfinite(self.lo) and math.isfinite(self.hi)

    @property
    def width(self) -> float:
        """float: ``hi - lo``."""
        return self.hi - self.lo

    def contains_zero(self) -> bool:
        """bool: ``lo <= 0 <= hi``."""
        return self.lo <= 0.0 <= self.hi

    def intersect(self, other: Interval) -> Interval:
        """The intersection with ``other`` (both enclose the same value)."""
        if not other.finite:
            return self
        if not self.finite:
            return other
        lo, hi = max(self.lo, other.lo), min(self.hi, other.hi)
        if lo > hi:  # cannot happen for two enclosures of one value; keep the safe one
            return Interval(min(self.lo, other.lo), max(self.hi, other.hi))
        return Interval(lo, hi)

    def __add__(self, other: Any) -> Interval:
        o = _iv(other)
        return Interval(_sum(self.lo, o.lo)[0], _sum(self.hi, o.hi)[1])

    __radd__ = __add__

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: Any) -> Interval:
        return self + (-_iv(other))

    def __rsub__(self, other: Any) -> Interval:
        return _iv(other) + (-self)

    def __mul__(self, other: Any) -> Interval:
        o = _iv(other)
        if not (self.finite and o.finite):
            return _UNBOUNDED
        if self.lo == self.hi and o.lo == o.hi:
            return Interval(*_prod(self.lo, o.lo))
        # every corner's bounds: two corners can round to the same float while their
        # exact products differ, so the smallest rounded one need not bound the others
        bounds = [_prod(a, b) for a, b in ((self.lo, o.lo), (self.lo, o.hi),
                                           (self.hi, o.lo), (self.hi, o.hi))]
        return Interval(min(b[0] for b in bounds), max(b[1] for b in bounds))

    __rmul__ = __mul__

    def reciprocal(self) -> Interval:
        """``1 / x``; unbounded if the interval holds 0."""
        if not self.finite or self.contains_zero():
            return _UNBOUNDED
        return Interval(_quotient(1.0, self.hi)[0], _quotient(1.0, self.lo)[1])

    def __truediv__(self, other: Any) -> Interval:
        o = _iv(other)
        if not (self.finite and o.finite) or o.contains_zero():
            return _UNBOUNDED
        qs = [_quotient(a, b) for a in (self.lo, self.hi) for b in (o.lo, o.hi)]
        return Interval(min(q[0] for q in qs), max(q[1] for q in qs))

    def __rtruediv__(self, other: Any) -> Interval:
        return _iv(other) / self

    def __pow__(self, k: int) -> Interval:
        if not isinstance(k, int):
            raise TypeError("Interval ** k takes an integer k")
        if k == 0:
            return Interval(1.0)
        if k < 0:
            return (self ** (-k)).reciprocal()
        if not self.finite:
            return _UNBOUNDED
        if k % 2 == 0:
            a, b = abs(self.lo), abs(self.hi)
            small = 0.0 if self.contains_zero() else min(a, b)
            return Interval(_power_down(small, k), _power_up(max(a, b), k))
        lo = -_power_up(-self.lo, k) if self.lo < 0 else _power_down(self.lo, k)
        hi = -_power_down(-self.hi, k) if self.hi < 0 else _power_up(self.hi, k)
        return Interval(lo, hi)


def _quotient(a: float, b: float) -> tuple[float, float]:
    """``a / b`` (b != 0) rounded down and up: ``q = fl(a / b)`` and its neighbour on the
    side of the exact quotient, which the sign of the exact residual ``q b - a`` tells
    (Dekker's product; ``p - a`` is exact by Sterbenz's lemma, and rounding a sum never
    flips its sign)."""
    q = a / b
    if not math.isfinite(q) or q == 0.0 or not (_SAFE_LO < abs(a) < _SAFE_HI) \
            or not (_SAFE_LO < abs(b) < _SAFE_HI):
        return _down(q), _up(q)
    p = q * b
    err = _product_error(q, b, p)  # q b = p + err exactly
    residual = (p - a) + err  # the sign of q b - a
    if residual == 0:
        return q, q
    if (residual > 0) == (b > 0):  # q b > a with b > 0: q above a / b
        return _down(q), q
    return q, _up(q)


def _power_up(a: float, k: int) -> float:
    """An upper bound of ``a^k`` for ``a >= 0``."""
    out = 1.0
    for _ in range(k):
        out = _prod(out, a)[1]
    return out


def _power_down(a: float, k: int) -> float:
    out = 1.0
    for _ in range(k):
        out = max(_prod(out, a)[0], 0.0)
    return out


_UNBOUNDED = Interval(-_INF, _INF)


def _iv(value: Any) -> Interval:
    if isinstance(value, Interval):
        return value
    return Interval(float(value))


def _exact(q: Fraction) -> Interval:
    """The smallest float interval holding the rational ``q``."""
    f = float(q)
    if Fraction(f) == q:
        return Interval(f)
    return Interval(_down(f), f) if Fraction(f) > q else Interval(f, _up(f))


def _ball(v: float) -> arb:
    return arb(v)


def _lo(b: arb) -> float:
    """A float at most every value of the ball ``b`` (its lower end, rounded down)."""
    end = b.lower()
    f = float(end)
    return f if arb(f) <= end else _down(f)


def _hi(b: arb) -> float:
    """A float at least every value of the ball ``b``."""
    end = b.upper()
    f = float(end)
    return f if arb(f) >= end else _up(f)


def _monotone(fn: Callable[[arb], arb], increasing: bool) -> Callable[[Interval], Interval]:
    def apply(x: Interval) -> Interval:
        if not x.finite:
            return _UNBOUNDED
        a, b = fn(_ball(x.lo)), fn(_ball(x.hi))
        if not (a.is_finite() and b.is_finite()):
            return _UNBOUNDED
        if increasing:
            return Interval(_lo(a), _hi(b))
        return Interval(_lo(b), _hi(a))
    return apply


def _holds_point(x: Interval, offset: arb, period: arb) -> bool:
    """Whether ``[x.lo, x.hi]`` may hold a point ``offset + k period`` (k integer);
    True when it cannot be excluded."""
    t_lo = (_ball(x.lo) - offset) / period
    t_hi = (_ball(x.hi) - offset) / period
    return math.floor(float(t_hi.upper()) + 1e-12) >= math.ceil(float(t_lo.lower()) - 1e-12)


def _sin_shifted(x: Interval, shift: arb) -> Interval:
    """``sin(x + shift)`` on an interval (``shift`` 0 for sin, pi/2 for cos)."""
    if not x.finite:
        return _UNBOUNDED
    if x.width >= 7.0:
        return Interval(-1.0, 1.0)
    pi = arb.pi()
    a, b = (_ball(x.lo) + shift).sin(), (_ball(x.hi) + shift).sin()
    lo, hi = min(_lo(a), _lo(b)), max(_hi(a), _hi(b))
    if _holds_point(x, pi / 2 - shift, 2 * pi):
        hi = 1.0
    if _holds_point(x, -pi / 2 - shift, 2 * pi):
        lo = -1.0
    return Interval(max(lo, -1.0), min(hi, 1.0))


def _sqrt(x: Interval) -> Interval:
    if not x.finite or x.lo < 0:
        return _UNBOUNDED
    return Interval(_lo(_ball(x.lo).sqrt()), _hi(_ball(x.hi).sqrt()))


def _log(x: Interval) -> Interval:
    if not x.finite or x.lo <= 0:
        return _UNBOUNDED
    return _monotone(lambda b: b.log(), True)(x)


# -- sinc and its derivatives --------------------------------------------------------------

class SincDerivative(sp.Function):
    """``SincDerivative(k, x)``: the ``k``-th derivative of ``sinc x = sin x / x`` (1 at 0).

    ``sympy.sinc`` differentiates to ``cos(x)/x - sin(x)/x**2``, which is not defined
    at 0; :func:`tsfuzzy.equations.plant_equations` writes ``sinc`` as
    ``SincDerivative(0, x)``, whose derivatives are defined on the whole line.

    Parameters
    ----------
    k : int
        The order of the derivative (>= 0).
    x : sympy.Expr
        The argument.

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import SincDerivative
    >>> x = sp.Symbol("x")
    >>> sp.diff(SincDerivative(0, x), x, 2)
    SincDerivative(2, x)
    """

    nargs = 2

    def fdiff(self, argindex: int = 2) -> sp.Expr:
        if argindex != 2:
            raise sp.ArgumentIndexError(self, argindex)
        k, x = self.args
        return SincDerivative(k + 1, x)

    @classmethod
    def eval(cls, k: Any, x: Any) -> sp.Expr | None:
        if not (isinstance(k, sp.Integer) and k >= 0):
            raise ValueError(f"SincDerivative(k, x) needs an integer k >= 0, got {k!r}")
        if x.is_zero:
            return sp.Integer(0) if k % 2 else sp.Rational((-1) ** (k // 2), k + 1)
        return None

    def _eval_rewrite_as_sin(self, k: Any, x: Any, **kwargs: Any) -> sp.Expr:
        return sp.diff(sp.sin(x) / x, x, int(k)) if k else sp.sin(x) / x


def written(expr: Any) -> sp.Expr:
    """``expr`` as a user writes it: ``SincDerivative(0, a)`` as ``sinc(a)``, a higher
    one as the derivative of ``sinc(a)`` (for messages and tables).

    Parameters
    ----------
    expr : sympy.Expr

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import SincDerivative, written
    >>> x = sp.Symbol("x")
    >>> written(2 * SincDerivative(0, x) + SincDerivative(1, x))
    2*sinc(x) + Derivative(sinc(x), x)
    """
    expr = sp.sympify(expr)
    return expr.replace(
        SincDerivative,
        lambda k, a: sp.sinc(a) if k == 0 else sp.Derivative(sp.sinc(a), (a, int(k))))


def _series_coefficients(k: int, degree: int = 24) -> list[tuple[int, Fraction]]:
    """``sinc^(k)(x) = sum_j c_j x^{e_j}``: pairs ``(e_j, c_j)`` with ``e_j <= degree``."""
    out = []
    for j in range(degree + k + 2):
        e = 2 * j - k
        if e < 0:
            continue
        if e > degree:
            break
        c = Fraction((-1) ** j * math.factorial(2 * j),
                     math.factorial(e) * math.factorial(2 * j + 1))
        out.append((e, c))
    return out


_SERIES: dict[int, list] = {}


def _sinc_point(k: int, c: float) -> arb:
    """``sinc^(k)(c)`` as an Arb ball holding the exact value."""
    x = _ball(c)
    if k == 0:
        return x.sinc()
    if abs(c) <= 0.5:
        terms = _SERIES.setdefault(k, _series_coefficients(k))
        degree = terms[-1][0]
        total = arb(0)
        for e, q in terms:
            total += arb(fmpq(q.numerator, q.denominator)) * x ** e if e else \
                arb(fmpq(q.numerator, q.denominator))
        # Taylor remainder of degree `degree` (and the odd/even gap): |sinc^(k+N+1)| <=
        # 1 / (k + N + 2)
        n1 = degree + 1
        rem = arb(abs(c)) ** n1 / (arb(math.factorial(n1)) * (k + n1 + 1))
        return total + arb(0, float(rem.upper()) * 2)
    # Leibniz: (sin x * x^-1)^(k) = sum_i C(k, i) sin^(k-i)(x) (-1)^i i! x^(-i-1)
    pi = arb.pi()
    total = arb(0)
    for i in range(k + 1):
        s = (x + (k - i) * pi / 2).sin()
        total += math.comb(k, i) * s * ((-1) ** i * math.factorial(i)) / x ** (i + 1)
    return total


def _sinc_interval(k: int) -> Callable[[Interval], Interval]:
    bound = 1.0 / (k + 1)

    def apply(x: Interval) -> Interval:
        if not x.finite:
            return Interval(-bound, bound) if k else Interval(-0.2173, 1.0)
        if k == 0 and x.lo >= -math.pi and x.hi <= math.pi:
            # sinc is even and decreasing in |x| on [0, pi]
            a = 0.0 if x.contains_zero() else min(abs(x.lo), abs(x.hi))
            b = max(abs(x.lo), abs(x.hi))
            return Interval(_lo(_ball(b).sinc()), _hi(_ball(a).sinc()))
        c = 0.5 * (x.lo + x.hi)
        r = max(c - x.lo, x.hi - c)
        v = _sinc_point(k, c)
        slope = 1.0 / (k + 2)   # |sinc^(k+1)| <= 1 / (k + 2)
        spread = _up(_up(r * slope) * (1 + 2 ** -50))
        out = Interval(_down(_lo(v) - spread), _up(_hi(v) + spread))
        return out.intersect(Interval(-bound, bound))
    return apply


def sinc_derivative_numpy(k: int, x: ArrayLike) -> np.ndarray:
    """``sinc^(k)(x)`` in floating point, for arrays (a series near 0, Leibniz elsewhere).

    Parameters
    ----------
    k : int
        The order of the derivative (>= 0).
    x : array_like

    Returns
    -------
    ndarray
        Of the shape of ``x``.

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy.enclosures import sinc_derivative_numpy
    >>> x = np.array([0.0, 1e-3, 2.0])
    >>> [round(float(v), 6) for v in sinc_derivative_numpy(1, x)]
    [0.0, -0.000333, -0.435398]
    """
    k = int(k)
    x = np.asarray(x, dtype=float)
    if k == 0:
        return np.sinc(x / np.pi)
    small = np.abs(x) <= 0.5
    xs = np.where(small, x, 0.0)
    series = np.zeros_like(x)
    for e, q in reversed(_SERIES.setdefault(k, _series_coefficients(k))):
        series = series + float(q) * xs ** e
    xl = np.where(small, 1.0, x)
    leib = np.zeros_like(x)
    for i in range(k + 1):
        leib = leib + math.comb(k, i) * np.sin(xl + (k - i) * np.pi / 2) * (
            (-1) ** i * math.factorial(i)) / xl ** (i + 1)
    return np.where(small, series, leib)


# -- compiling an expression ---------------------------------------------------------------

_UNARY: dict[Any, Callable[[Interval], Interval]] = {}


def _unary_table() -> dict:
    if not _UNARY:
        zero, half_pi = arb(0), arb.pi() / 2
        _UNARY.update({
            sp.sin: lambda x: _sin_shifted(x, zero),
            sp.cos: lambda x: _sin_shifted(x, half_pi),
            sp.exp: _monotone(lambda b: b.exp(), True),
            sp.log: _log,
            sp.atan: _monotone(lambda b: b.atan(), True),
            sp.tanh: _monotone(lambda b: b.tanh(), True),
            sp.sinc: _sinc_interval(0),
        })
    return _UNARY


SUPPORTED = ("+", "-", "*", "/", "integer powers", "sqrt", "sin", "cos", "exp", "log",
             "atan", "tanh", "sinc", "SincDerivative", "numbers", "pi", "E")


class _Tape:
    """Expressions compiled to one list of operations on intervals, each distinct
    subexpression once (SymPy's derivatives repeat subtrees many times)."""

    def __init__(self, exprs: Sequence[sp.Expr], index: dict) -> None:
        self.index = index
        self.slots: dict = {}
        self.ops: list[Callable[[list, Sequence[Interval]], Interval]] = []
        self.outputs = [self._visit(e) for e in exprs]

    def __call__(self, X: Sequence[Interval]) -> list[Interval]:
        v: list = []
        append = v.append
        for op in self.ops:
            append(op(v, X))
        return [v[k] for k in self.outputs]

    def _add(self, op: Callable) -> int:
        self.ops.append(op)
        return len(self.ops) - 1

    def _visit(self, expr: sp.Expr) -> int:
        slot = self.slots.get(expr)
        if slot is None:
            slot = self._add(self._op(expr))
            self.slots[expr] = slot
        return slot

    def _op(self, expr: sp.Expr) -> Callable:
        if isinstance(expr, sp.Symbol):
            if expr not in self.index:
                raise ValueError(f"the expression depends on {expr}, which is not a state")
            i = self.index[expr]
            return lambda v, X: X[i]
        if expr.is_Number:
            if not expr.is_finite:
                raise ValueError(f"the expression holds the number {expr}")
            q = sp.Rational(expr)
            const = _exact(Fraction(int(q.p), int(q.q)))
            return lambda v, X: const
        if expr is sp.pi or expr is sp.E:
            b = arb.pi() if expr is sp.pi else arb.const_e()
            const = Interval(_lo(b), _hi(b))
            return lambda v, X: const
        if isinstance(expr, (sp.Add, sp.Mul)):
            args = [self._visit(a) for a in expr.args]
            first, rest = args[0], args[1:]
            if isinstance(expr, sp.Add):
                def add(v: list, X: Sequence[Interval]) -> Interval:
                    out = v[first]
                    for k in rest:
                        out = out + v[k]
                    return out
                return add

            def mul(v: list, X: Sequence[Interval]) -> Interval:
                out = v[first]
                for k in rest:
                    out = out * v[k]
                return out
            return mul
        if isinstance(expr, sp.Pow):
            base, e = expr.args
            kb = self._visit(base)
            if e.is_Integer:
                k = int(e)
                return lambda v, X: v[kb] ** k
            if e == sp.Rational(1, 2):
                return lambda v, X: _sqrt(v[kb])
            if e == sp.Rational(-1, 2):
                return lambda v, X: _sqrt(v[kb]).reciprocal()
            ke = self._visit(e)
            exp = _unary_table()[sp.exp]
            return lambda v, X: exp(v[ke] * _log(v[kb]))
        if isinstance(expr, SincDerivative):
            f = _sinc_interval(int(expr.args[0]))
            ka = self._visit(expr.args[1])
            return lambda v, X: f(v[ka])
        table = _unary_table()
        if expr.func in table and len(expr.args) == 1:
            f = table[expr.func]
            ka = self._visit(expr.args[0])
            return lambda v, X: f(v[ka])
        raise ValueError(f"interval arithmetic does not know {expr.func.__name__} (in "
                         f"{expr}); supported: {', '.join(SUPPORTED)}")


class IntervalFunction:
    """A SymPy expression of some symbols, compiled for interval arithmetic with its
    exact gradient.

    Parameters
    ----------
    expr : sympy.Expr
        The function (free symbols among ``symbols``).
    symbols : sequence of sympy.Symbol
        The coordinates of the boxes it is evaluated on, in order (length n).

    Attributes
    ----------
    active : tuple of int
        The coordinates ``expr`` depends on; branch and bound splits only these.
    constant : float or None
        The value when ``expr`` has no free symbol and is a float exactly.

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import IntervalFunction
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> f = IntervalFunction(x2 ** 2 - x2, [x1, x2])
    >>> f.active
    (1,)
    >>> y = f.enclosure([-1.0, 0.0], [1.0, 1.0])
    >>> y.lo <= -0.25 and y.hi >= 0.0
    True
    """

    def __init__(self, expr: Any, symbols: Sequence[Any]) -> None:
        self.expr = sp.sympify(expr)
        self.symbols = tuple(symbols)
        index = {s: i for i, s in enumerate(self.symbols)}
        free = self.expr.free_symbols
        unknown = free - set(self.symbols)
        if unknown:
            raise ValueError(f"the expression {self.expr} depends on "
                             f"{sorted(map(str, unknown))}, which are not among the states "
                             f"{[str(s) for s in self.symbols]}")
        self.active = tuple(i for i, s in enumerate(self.symbols) if s in free)
        self._f = _Tape([self.expr], index)
        self._all = _Tape([self.expr] + [sp.diff(self.expr, self.symbols[i])
                                         for i in self.active], index)
        self.constant = None
        if not free:
            v = _exact(Fraction(int(sp.Rational(self.expr).p), int(sp.Rational(self.expr).q))) \
                if self.expr.is_Rational or self.expr.is_Float else None
            if v is not None and v.lo == v.hi:
                self.constant = v.lo

    def __repr__(self) -> str:
        return f"IntervalFunction({self.expr})"

    def value(self, X: Sequence[Interval]) -> Interval:
        """The natural interval extension on the box ``X`` (n intervals)."""
        return self._f(X)[0]

    def gradient(self, X: Sequence[Interval]) -> dict[int, Interval]:
        """Enclosures of the partial derivatives on ``X``, keyed by active coordinate."""
        return dict(zip(self.active, self._all(X)[1:], strict=True))

    def enclosure(self, lo: ArrayLike, hi: ArrayLike) -> Interval:
        """An enclosure of the range on the box ``[lo, hi]`` (the natural extension
        intersected with the mean-value form), without subdivision."""
        X = [Interval(a, b) for a, b in zip(np.asarray(lo, float), np.asarray(hi, float),
                                            strict=True)]
        return _box_enclosure(self, X, self.gradient(X))

    def at(self, x: ArrayLike) -> Interval:
        """An enclosure of the value at the point ``x`` (n floats)."""
        return self._f([Interval(float(v)) for v in np.asarray(x, float)])[0]


def _box_enclosure(fn: IntervalFunction, X: list[Interval],
                   G: dict[int, Interval]) -> Interval:
    natural = fn.value(X)
    C = list(X)
    for i in fn.active:
        C[i] = Interval(0.5 * (X[i].lo + X[i].hi))
    mv = fn.value(C)
    for i in fn.active:
        mv = mv + G[i] * (X[i] - C[i])
    return natural.intersect(mv) if mv.finite else natural


# -- branch and bound ----------------------------------------------------------------------

@dataclass(frozen=True)
class Range:
    """A proven enclosure of a function's range on a box, from branch and bound.

    Attributes
    ----------
    lower, upper : float
        Proven bounds: ``lower <= f(x) <= upper`` for every ``x`` of the box.
    inner_lower, inner_upper : float
        The smallest and largest values found (values of ``f`` at points of the box,
        enclosed and taken on the inner side), so the true range holds
        ``[inner_lower, inner_upper]``.
    boxes : int
        Boxes evaluated (both extremes).
    tightness : float
        ``max(inner_lower - lower, upper - inner_upper) / (inner_upper - inner_lower)``:
        the enclosure's excess over the true range, on each side, is at most this share
        of the true range's width (0 for a constant).
    argmin, argmax : (n,) ndarray
        The points where ``inner_lower`` and ``inner_upper`` were found.

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import IntervalFunction, enclose_range
    >>> x = sp.Symbol("x")
    >>> r = enclose_range(IntervalFunction(sp.cos(x), [x]), [-1.0], [2.0])
    >>> r.lower <= float(sp.cos(2.0)) <= r.inner_lower, r.upper
    (True, 1.0)
    >>> r.words()[:50]
    'proven: interval arithmetic with branch and bound '
    """

    lower: float
    upper: float
    inner_lower: float
    inner_upper: float
    boxes: int
    tightness: float
    argmin: np.ndarray
    argmax: np.ndarray

    def words(self) -> str:
        """str: how the range was proven, for a provenance record."""
        return (f"proven: interval arithmetic with branch and bound on {self.boxes} boxes, "
                f"the enclosure within {100 * self.tightness:.2g} % of the width of the "
                f"range attained at sample points on each side")


def _box_words(fn: IntervalFunction, X: Sequence[Interval]) -> str:
    parts = [f"{fn.symbols[i]} in [{X[i].lo:.6g}, {X[i].hi:.6g}]" for i in fn.active]
    return ", ".join(parts) if parts else "the whole box"


def _reduced(X: list[Interval], G: dict[int, Interval], sign: float) -> list[Interval]:
    """The face of ``X`` that holds the maximum of ``sign * f`` where a partial
    derivative keeps one sign (the monotonicity test)."""
    R = list(X)
    for i, g in G.items():
        if not g.finite:
            continue
        s = sign * (1.0 if g.lo >= 0 else -1.0 if g.hi <= 0 else 0.0)
        if s > 0:
            R[i] = Interval(X[i].hi)
        elif s < 0:
            R[i] = Interval(X[i].lo)
    return R


class _Search:
    """Branch and bound for the largest value of ``sign * f`` on a box."""

    def __init__(self, fn: IntervalFunction, lo: np.ndarray, hi: np.ndarray, sign: float,
                 name: str) -> None:
        self.fn, self.sign, self.name = fn, sign, name
        self.width0 = np.maximum(hi - lo, 1e-300)
        self.heap: list = []
        self.count = 0
        self.best = -_INF
        self.best_at = 0.5 * (lo + hi)
        self.best_box: list[Interval] = []
        self.push([Interval(a, b) for a, b in zip(lo, hi, strict=True)])

    def bound(self, X: list[Interval]) -> float:
        fn = self.fn
        outs = fn._all(X)
        natural, G = outs[0], dict(zip(fn.active, outs[1:], strict=True))
        R = _reduced(X, G, self.sign)
        reduced = [i for i in fn.active if R[i].width != X[i].width]
        if reduced:
            natural = fn.value(R)
        # the centre of the reduced box: a value attained, and the mean-value form's centre
        C = [Interval(0.5 * (r.lo + r.hi)) if i in fn.active else r
             for i, r in enumerate(R)]
        fc = fn.value(C)
        if fc.finite:
            val = fc.lo if self.sign > 0 else -fc.hi
            if val > self.best:
                self.best = val
                self.best_at = np.array([c.lo for c in C])
                self.best_box = X
            mv = fc
            for i in fn.active:
                if i not in reduced:
                    mv = mv + G[i] * (R[i] - C[i])
            enc = natural.intersect(mv) if mv.finite else natural
        else:
            enc = natural
        if not enc.finite:
            return _INF
        return enc.hi if self.sign > 0 else -enc.lo

    def push(self, X: list[Interval]) -> None:
        u = self.bound(X)
        self.count += 1
        heapq.heappush(self.heap, (-u, self.count, X))

    @property
    def top(self) -> float:
        return -self.heap[0][0]

    def split(self) -> None:
        _, _, X = heapq.heappop(self.heap)
        fn = self.fn
        rel = [(X[i].width / self.width0[i], i) for i in fn.active]
        share, i = max(rel)
        if share < _TINY_SHARE:
            raise NotDefinedError(f"{self.name} = {written(fn.expr)} has no finite enclosure on the "
                                  f"sub-box {_box_words(fn, X)}: it is not defined (or not "
                                  f"bounded) there; write sin(x)/x as sympy.sinc(x)")
        mid = 0.5 * (X[i].lo + X[i].hi)
        left, right = list(X), list(X)
        left[i], right[i] = Interval(X[i].lo, mid), Interval(mid, X[i].hi)
        self.push(left)
        self.push(right)


def _region(name: str, lo: ArrayLike, hi: ArrayLike, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if lo.shape != (n,) or hi.shape != (n,) or not np.all(lo <= hi) \
            or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise ValueError(f"{name}: the box must be finite lo <= hi of shape ({n},)")
    return lo, hi


def enclose_range(fn: IntervalFunction, lo: ArrayLike, hi: ArrayLike, *,
                  tightness: float = DEFAULT_TIGHTNESS, max_boxes: int = MAX_BOXES,
                  name: str = "f") -> Range:
    """A proven enclosure of the range of ``fn`` on the box ``[lo, hi]``.

    Branch and bound on each extreme: the box whose enclosure reaches farthest is bisected
    along its widest active coordinate (relative to the box), until the farthest
    enclosure is within ``tightness`` times the width of the range found at sample points
    (the boxes' centres) beyond the extreme found, or ``max_boxes`` boxes were used (the
    enclosure is then proven but looser: ``Range.tightness`` says how loose).

    Parameters
    ----------
    fn : IntervalFunction
        The function (n coordinates).
    lo, hi : (n,) array_like
        The box.
    tightness : float, optional
        The stopping share (default 0.5 %).
    max_boxes : int, optional
        Budget of boxes per extreme.
    name : str, optional
        How messages name the function.

    Returns
    -------
    Range

    Raises
    ------
    NotDefinedError
        If ``fn`` has no finite enclosure on a tiny sub-box (named).

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import IntervalFunction, enclose_range
    >>> x = sp.Symbol("x")
    >>> rng = enclose_range(IntervalFunction(sp.sinc(x), [x]), [-0.5], [0.5])
    >>> rng.lower <= float(sp.sinc(0.5)) and rng.upper >= 1.0, rng.tightness <= 0.005
    (True, True)
    >>> enclose_range(IntervalFunction(x ** 2, [x]), [-1.5], [1.5]).upper
    2.25
    """
    n = len(fn.symbols)
    lo, hi = _region("box", lo, hi, n)
    if not (isinstance(tightness, (int, float)) and tightness > 0):
        raise ValueError(f"tightness must be a number > 0, got {tightness!r}")
    if isinstance(max_boxes, bool) or not isinstance(max_boxes, int) or max_boxes < 1:
        raise ValueError(f"max_boxes must be an integer >= 1, got {max_boxes!r}")
    if fn.constant is not None:
        c = np.zeros(n)
        return Range(fn.constant, fn.constant, fn.constant, fn.constant, 0, 0.0, c, c)
    top = _Search(fn, lo, hi, 1.0, name)
    bottom = _Search(fn, lo, hi, -1.0, name)
    used = 2
    while True:
        inner_hi, inner_lo = top.best, -bottom.best
        gap_hi, gap_lo = top.top - inner_hi, bottom.top + inner_lo
        if math.isfinite(inner_hi) and math.isfinite(inner_lo):
            width = inner_hi - inner_lo
            scale = width if width > 0 else 1e-12 * max(1.0, abs(inner_hi))
            if max(gap_hi, gap_lo) <= tightness * scale:
                break
        if used >= 2 * max_boxes:
            break
        # no value found yet on one side counts as the widest gap
        gap_hi = _INF if not math.isfinite(inner_hi) else gap_hi
        gap_lo = _INF if not math.isfinite(inner_lo) else gap_lo
        (top if gap_hi >= gap_lo else bottom).split()
        used += 2
    upper, lower = top.top, -bottom.top
    inner_hi, inner_lo = top.best, -bottom.best
    width = inner_hi - inner_lo
    if not (math.isfinite(upper) and math.isfinite(lower) and math.isfinite(width)):
        raise NotDefinedError(f"{name} = {written(fn.expr)} has no finite enclosure on the box "
                              f"within "
                              f"{max_boxes} boxes")
    tight = max(upper - inner_hi, inner_lo - lower) / width if width > 0 else 0.0
    return Range(lower, upper, inner_lo, inner_hi, top.count + bottom.count, tight,
                 bottom.best_at, top.best_at)


def prove_bounds(fn: IntervalFunction, lo: ArrayLike, hi: ArrayLike, a: float, b: float, *,
                 max_boxes: int = MAX_BOXES, name: str = "f") -> int:
    """Prove ``a <= f(x) <= b`` on the box ``[lo, hi]``, or refuse.

    Parameters
    ----------
    fn : IntervalFunction
    lo, hi : (n,) array_like
        The box.
    a, b : float
        The bounds to prove.
    max_boxes : int, optional
        Budget of boxes per bound.
    name : str, optional
        How messages name the function.

    Returns
    -------
    int
        The boxes used.

    Raises
    ------
    ValueError
        If a point of the box has ``f`` outside ``[a, b]`` (the sub-box, the point and
        the excess named), or the bound cannot be proven within ``max_boxes`` boxes.
    NotDefinedError
        If ``fn`` is not defined on some sub-box.

    Examples
    --------
    >>> import sympy as sp
    >>> from tsfuzzy.enclosures import IntervalFunction, prove_bounds
    >>> x = sp.Symbol("x")
    >>> prove_bounds(IntervalFunction(x ** 2, [x]), [-1.5], [1.5], 0.0, 2.25) > 0
    True
    >>> prove_bounds(IntervalFunction(x ** 2, [x]), [-1.5], [1.5], 0.0, 2.2)
    Traceback (most recent call last):
    ...
    ValueError: f = x**2 exceeds its upper bound 2.2 at x = [-1.5] (value 2.25, by 0.05), on the sub-box x in [-1.5, 0]
    """
    n = len(fn.symbols)
    lo, hi = _region("box", lo, hi, n)
    used = 0
    for sign, bound, word in ((1.0, b, "upper"), (-1.0, -a, "lower")):
        s = _Search(fn, lo, hi, sign, name)
        while s.top > bound:
            if s.best > bound:
                at = s.best_at
                value = sign * s.best
                raise ValueError(f"{name} = {written(fn.expr)} exceeds its {word} bound "
                                 f"{sign * bound:g} at x = {np.round(at, 6).tolist()} "
                                 f"(value {value:.6g}, by {s.best - bound:.3g}), on the "
                                 f"sub-box {_box_words(fn, s.best_box)}")
            if s.count >= max_boxes:
                X = s.heap[0][2]
                raise ValueError(f"{name} = {written(fn.expr)}: its {word} bound {sign * bound:g} "
                                 f"could not be proven within {max_boxes} boxes (the "
                                 f"enclosure reaches {sign * s.top:.6g} on the sub-box "
                                 f"{_box_words(fn, X)}); give a looser bound or leave it "
                                 f"to be found")
            s.split()
        used += s.count
    return used
