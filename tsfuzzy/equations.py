"""The plant written once: equations in SymPy, and the proven sector model they give.

A user writes the plant once, as SymPy expressions (:func:`plant_equations`): the states,
the inputs, the premise variables ``z_j(x)``, the matrices ``A(z)`` and ``B(z)`` affine in
them (the split ``sin x3 = z1 x3`` is a modelling choice, so the user writes it), and,
where it is known separately, the field ``f(x, u)`` itself. From that one source the
package derives

* the plant's numeric functions, vectorised over states (:meth:`PlantEquations.plant`);
* the premises' exact gradients, by differentiation (``sympy.diff``), not finite
  differences;
* a symbolic proof that ``A(z(x)) x + B(z(x)) u`` is the field written
  (:attr:`PlantEquations.identity`): SymPy simplifies their difference to 0, row by row.
  A difference that is not zero at some point is refused with the point named; one that
  SymPy cannot simplify but that vanishes at sample points is recorded as not proven;
* proven bounds of the premises on the region and proven rows ``zeta`` of Theorem 3
  (:meth:`PlantEquations.sector_model`), by interval arithmetic with branch and bound
  (:mod:`tsfuzzy.enclosures`).

A removable singularity is written with ``sympy.sinc`` (``sin x / x``, 1 at 0): the
package replaces it by :class:`~tsfuzzy.enclosures.SincDerivative`, whose derivatives
are defined on the whole line, and evaluates it by a series near 0.

What the proofs rest on: SymPy's simplification (the identity; ``sinc x`` is rewritten
``sin x / x`` off ``x = 0``, and both sides are continuous, so they agree at 0 too), IEEE
754 arithmetic and Arb's balls (the enclosures), and the rule matrices, which are the
exact corners of the box of ``z`` rounded to double precision (the strict LMI margins of
a design are taken to cover that rounding, of relative size ``1e-16``; it is not bounded
separately).

Needs SymPy, the optional extra ``tsfuzzy[plants]``, and python-flint (a dependency).
The callables of
:func:`tsfuzzy.sector.sector_model` stay supported, and what it derives by sampling keeps
its "estimate" label.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as _field
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

try:
    import sympy as sp
except ImportError as exc:  # pragma: no cover - the extra is installed in the book's env
    raise ImportError("tsfuzzy.equations needs SymPy and python-flint: install the extra "
                      "with  pip install 'tsfuzzy[plants]'") from exc

from . import _boxes
from ._validation import real_array
from .enclosures import (
    DEFAULT_TIGHTNESS,
    MAX_BOXES,
    IntervalFunction,
    NotDefinedError,
    SincDerivative,
    enclose_range,
    prove_bounds,
    sinc_derivative_numpy,
    written,
)
from .plants import Plant
from .sector import SectorModel, assemble_sector_model, given_bounds

__all__ = ["PlantEquations", "plant_equations"]

_NUMPY_MODULES = [{"SincDerivative": sinc_derivative_numpy,
                   "sinc": lambda x: np.sinc(np.asarray(x) / np.pi)}, "numpy"]
_SAMPLE_SEED = 20261224


def _symbols(name: str, value: Any, allow_empty: bool = False) -> tuple:
    if isinstance(value, sp.Symbol):
        value = [value]
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence | sp.Matrix | tuple):
        raise TypeError(f"{name} must be a sequence of SymPy symbols, got "
                        f"{type(value).__name__}")
    out = tuple(value)
    bad = [v for v in out if not isinstance(v, sp.Symbol)]
    if bad:
        raise TypeError(f"{name} must hold SymPy symbols, got {bad[0]!r} "
                        f"({type(bad[0]).__name__})")
    if not out and not allow_empty:
        raise ValueError(f"{name} must hold at least one symbol")
    if len(set(out)) != len(out):
        raise ValueError(f"{name} holds a symbol twice: {[str(s) for s in out]}")
    return out


def _with_sinc(expr: sp.Expr) -> sp.Expr:
    """``sympy.sinc(a)`` written as ``SincDerivative(0, a)`` (derivatives defined at 0)."""
    return expr.replace(sp.sinc, lambda a: SincDerivative(0, a))


def _matrix(name: str, value: Any, rows: int, cols: int | None) -> sp.Matrix:
    try:
        M = sp.Matrix(value)
    except (TypeError, ValueError, sp.SympifyError) as exc:
        raise TypeError(f"{name} must be a SymPy Matrix (or nested lists of expressions), "
                        f"got {type(value).__name__}: {exc}") from None
    if cols is None and M.shape[0] == rows:
        cols = M.shape[1]
    if M.shape != (rows, cols):
        raise ValueError(f"{name} must have shape ({rows}, {cols if cols else 'm'}), got "
                         f"{M.shape}")
    return M.applyfunc(_with_sinc)


def _rational(value: Any) -> Fraction:
    q = sp.Rational(value)
    return Fraction(int(q.p), int(q.q))


def _exact_float(value: sp.Expr, name: str) -> tuple[float, bool]:
    """The float of a constant coefficient, and whether it is exact."""
    v = sp.nsimplify(value, rational=False) if not value.is_Number else value
    if not v.is_number or not v.is_real:
        raise ValueError(f"{name} = {value} is not a real constant")
    if v.is_Rational or v.is_Float:
        q = _rational(v)
        f = float(q)
        return f, Fraction(f) == q
    return float(v), False


@dataclass(frozen=True, eq=False)
class PlantEquations:
    """A plant written once as SymPy expressions (:func:`plant_equations`).

    Attributes
    ----------
    states : tuple of n sympy.Symbol
    inputs : tuple of m sympy.Symbol
    premise_symbols : tuple of p sympy.Symbol
        The symbols ``z_j`` that ``A`` and ``B`` are written in.
    premises : tuple of p sympy.Expr
        ``z_j(x)`` (``sinc`` written as ``SincDerivative(0, .)``).
    A : sympy.Matrix, (n, n)
        ``A(z)``, affine in the premise symbols.
    B : sympy.Matrix, (n, m)
        ``B(z)``, affine in them.
    field : sympy.Matrix, (n, 1)
        The plant ``f(x, u)``: as given, or ``A(z(x)) x + B(z(x)) u`` if none was given.
    identity : str
        ``"proven: ..."`` if SymPy simplifies ``f - A(z(x)) x - B(z(x)) u`` to 0 in every
        row, ``"by construction: ..."`` without a separate field, ``"not proven: ..."``
        otherwise (the rows SymPy could not simplify vanish at sample points).
    name : str
    coefficients_exact : bool
        Whether every coefficient of ``A`` and ``B`` is a double exactly (otherwise the
        rule matrices are rounded; see the module's notes).

    Examples
    --------
    >>> import numpy as np
    >>> import sympy as sp
    >>> import tsfuzzy.equations as teq
    >>> x1, x2, u, z1 = sp.symbols("x1 x2 u z1")
    >>> eqs = teq.plant_equations([x1, x2], [u], {z1: x1 ** 2},
    ...                           A=[[0, 1], [-1 - z1, -1]], B=[[0], [1]])
    >>> eqs.n, eqs.m, eqs.p, eqs.identity[:15]
    (2, 1, 1, 'by construction')
    >>> A, B = eqs.coefficients()
    >>> A.shape, B.shape
    ((2, 2, 2), (2, 2, 1))
    >>> plant = eqs.plant()
    >>> plant.field(np.array([1.0, 0.0]), np.array([0.5]))
    array([ 0. , -1.5])
    """

    states: tuple
    inputs: tuple
    premise_symbols: tuple
    premises: tuple
    A: Any = _field(repr=False)
    B: Any = _field(repr=False)
    field: Any = _field(repr=False)
    identity: str = _field(repr=False)
    name: str = "plant"
    coefficients_exact: bool = _field(default=True, repr=False)

    @property
    def n(self) -> int:
        """int: number of states."""
        return len(self.states)

    @property
    def m(self) -> int:
        """int: number of inputs."""
        return len(self.inputs)

    @property
    def p(self) -> int:
        """int: number of premises."""
        return len(self.premises)

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``A(z) = A_0 + sum_j z_j A_j`` and ``B(z)`` likewise, as floats.

        Returns
        -------
        A : (p + 1, n, n) ndarray
        B : (p + 1, n, m) ndarray
        """
        return (_affine_coefficients(self.A, self.premise_symbols),
                _affine_coefficients(self.B, self.premise_symbols))

    def premise_functions(self) -> tuple[tuple, tuple]:
        """The premises and their exact gradients as numpy functions of ``x``.

        Each function takes ``x`` of shape ``(n,)`` or ``(n, N)`` and returns a float or
        ``(N,)`` (premises), ``(n,)`` or ``(n, N)`` (gradients).

        Returns
        -------
        premises, gradients : tuples of p callables
        """
        zs, grads = [], []
        for z in self.premises:
            zs.append(_vector_function(self.states, [z], scalar=True))
            grads.append(_vector_function(self.states,
                                          [sp.diff(z, s) for s in self.states]))
        return tuple(zs), tuple(grads)

    def plant(self) -> Plant:
        """The plant's numeric functions: a vectorised :class:`~tsfuzzy.plants.Plant`.

        Input-affine fields (every row affine in the inputs, checked symbolically) give
        :meth:`tsfuzzy.plants.Plant.affine` with ``f(x)`` the field at ``u = 0`` and ``g(x) = df/du``;
        others a general :class:`Plant`.

        Returns
        -------
        Plant
            ``vectorized=True``.
        """
        f = self.field
        u0 = {u: 0 for u in self.inputs}
        drift = f.subs(u0)
        g = f.jacobian(sp.Matrix(self.inputs))
        if all(sp.simplify(e).free_symbols.isdisjoint(self.inputs) for e in g):
            fn = _vector_function(self.states, list(drift))
            gn = _vector_function(self.states, list(g))
            n, m = self.n, self.m

            def input_matrix(x: np.ndarray) -> np.ndarray:
                out = gn(x)
                return out.reshape((n, m) + out.shape[1:])
            return Plant.affine(fn, input_matrix, n, m, name=self.name, vectorized=True)
        full = _vector_function(self.states + self.inputs, list(f))
        n = self.n

        def field_fn(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            return full(np.concatenate([np.asarray(x, float), np.asarray(u, float)]))
        return Plant(field_fn, n, self.m, name=self.name, vectorized=True)

    def sector_model(self, region: ArrayLike, *,
                     bounds: Sequence[tuple[float, float] | None] | None = None,
                     tightness: float = DEFAULT_TIGHTNESS,
                     max_boxes: int = MAX_BOXES) -> SectorModel:
        """The sector model on a box, with proven premise bounds and proven ``zeta``.

        Parameters
        ----------
        region : (2, n) or (n,) array_like
            Rows ``[lo, hi]`` of the box of states, or half-widths ``xbar``; it must hold
            the origin in its interior (the equilibrium the designs stabilise).
        bounds : list of p pairs or None, optional
            Bounds ``(a_j, b_j)`` to prove (or refuse) for some premises; None entries
            (or None) are found.
        tightness : float, optional
            Branch and bound stops when each enclosure exceeds the range attained at
            sample points by at most this share of that range's width, on each side
            (default 0.5 %). The rows ``zeta`` are enclosed to the same tightness.
        max_boxes : int, optional
            Budget of boxes per extreme.

        Returns
        -------
        SectorModel
            ``provenance`` and ``zeta_provenance`` say ``"proven: ..."`` with the boxes
            used and the tightness reached; ``identity`` is :attr:`identity`.

        Raises
        ------
        ValueError
            If ``region`` is malformed or does not hold the origin in its interior; a
            premise is not defined on some sub-box (named), is constant on the region,
            or violates a given bound (the premise, the sub-box, the point and the
            excess named).

        Examples
        --------
        >>> import sympy as sp
        >>> import tsfuzzy.equations as teq
        >>> x1, x2, u, z1 = sp.symbols("x1 x2 u z1")
        >>> eqs = teq.plant_equations([x1, x2], [u], {z1: sp.sinc(x1)},
        ...                           A=[[0, 1], [-z1, -1]], B=[[0], [1]],
        ...                           field=[x2, -sp.sin(x1) - x2 + u], name="pendulum")
        >>> eqs.identity[:7]
        'proven:'
        >>> sm = eqs.sector_model([[-1, -1], [1, 1]])
        >>> sm.provenance[0][:50]
        'proven: interval arithmetic with branch and bound '
        >>> round(float(sm.bounds[0, 0]), 6), float(sm.bounds[0, 1])
        (0.841471, 1.0)
        """
        n, p = self.n, self.p
        reg = real_array("region", region)
        if reg.ndim not in (1, 2) or reg.shape[-1] != n:
            raise ValueError(f"region must be rows [lo, hi] of shape (2, {n}) or half-widths "
                             f"of shape ({n},), got shape {reg.shape}")
        lo, hi = _boxes.box(reg, n)
        if not (np.all(lo < 0) and np.all(hi > 0)):
            k = int(np.flatnonzero(~((lo < 0) & (hi > 0)))[0])
            raise ValueError(f"region must hold the origin in its interior (the equilibrium "
                             f"x = 0 of A(z) x): in {self.states[k]} it is "
                             f"[{lo[k]:g}, {hi[k]:g}]")
        given = given_bounds(bounds, p)
        bnds = np.empty((p, 2))
        provenance = []
        for j, z in enumerate(self.premises):
            label = f"premises[{j}] ({self.premise_symbols[j]})"
            fn = IntervalFunction(z, self.states)
            try:
                if given[j] is not None:
                    a, b = given[j]
                    used = prove_bounds(fn, lo, hi, a, b, max_boxes=max_boxes, name=label)
                    bnds[j] = a, b
                    provenance.append(f"given, proven: interval arithmetic with branch and "
                                      f"bound on {used} boxes")
                    continue
                rng = enclose_range(fn, lo, hi, tightness=tightness, max_boxes=max_boxes,
                                    name=label)
            except NotDefinedError as exc:
                raise ValueError(f"{exc} (region {lo.tolist()} <= x <= {hi.tolist()})") \
                    from None
            width = rng.inner_upper - rng.inner_lower
            if not width > 1e-12 * max(1.0, abs(rng.inner_lower), abs(rng.inner_upper)):
                raise ValueError(f"{label} = {written(z)} is constant on the region (it is "
                                 f"{rng.inner_lower:.6g}): it is not a premise; fold it into "
                                 f"the constant coefficients")
            bnds[j] = rng.lower, rng.upper
            provenance.append(f"{rng.words()}: [{rng.inner_lower:.6g}, "
                              f"{rng.inner_upper:.6g}]")
        A_arr, B_arr = self.coefficients()
        premises, gradients = self.premise_functions()
        xbar = np.minimum(-lo, hi)
        zeta, zeta_words = self._zeta(xbar, bnds, tightness, max_boxes)
        return assemble_sector_model(A_arr, B_arr, premises, gradients, np.stack([lo, hi]),
                                     bnds, tuple(provenance), xbar, zeta, zeta_words,
                                     identity=self.identity, equations=self)

    def membership_gradients(self, bounds: ArrayLike) -> list[list[sp.Expr]]:
        """``grad h_v(x)`` as expressions, for the premise bounds ``(p, 2)``.

        Rule ``v`` takes, for each premise, the upper bound (``M_j``) or the lower one
        (``1 - M_j``), in the order of :attr:`~tsfuzzy.sector.SectorModel.corners`; the
        bounds enter as the exact rationals of their floats.

        Returns
        -------
        list of r lists of n sympy.Expr
        """
        bnds = np.asarray(bounds, dtype=float)
        M = [(z - sp.Rational(_rational(a))) / sp.Rational(_rational(b - 0) - _rational(a))
             for z, (a, b) in zip(self.premises, bnds, strict=True)]
        out = []
        for corner in itertools.product((1, 0), repeat=self.p):
            h = sp.Integer(1)
            for Mj, c in zip(M, corner, strict=True):
                h = h * (Mj if c else 1 - Mj)
            out.append([sp.diff(h, s) for s in self.states])
        return out

    def _zeta(self, xbar: np.ndarray, bnds: np.ndarray, tightness: float,
              max_boxes: int) -> tuple[list, str]:
        grads = self.membership_gradients(bnds)
        r, n = len(grads), self.n
        gmin, gmax = np.zeros((r, n)), np.zeros((r, n))
        boxes, worst, entries = 0, 0.0, 0
        for v in range(r):
            for k in range(n):
                e = grads[v][k]
                if e == 0:
                    continue
                rng = enclose_range(IntervalFunction(e, self.states), -xbar, xbar,
                                    tightness=tightness, max_boxes=max_boxes,
                                    name=f"dh{v + 1}/d{self.states[k]}")
                gmin[v, k], gmax[v, k] = rng.lower, rng.upper
                boxes += rng.boxes
                worst = max(worst, rng.tightness)
                entries += 1
        zeta = [np.unique(_boxes.corners(gmin[v], gmax[v]), axis=0) for v in range(r)]
        words = (f"proven: interval arithmetic with branch and bound on {boxes} boxes in all "
                 f"for the {entries} entries of grad h_v that are not identically zero "
                 f"(the others are 0 by differentiation), on |x| <= xbar, each enclosure "
                 f"within {100 * worst:.2g} % of the width of the range attained at sample "
                 f"points on each side")
        return zeta, words


def _affine_coefficients(M: sp.Matrix, zs: tuple) -> np.ndarray:
    rows, cols = M.shape
    out = np.zeros((len(zs) + 1, rows, cols))
    zero = {z: 0 for z in zs}
    for i in range(rows):
        for k in range(cols):
            e = M[i, k]
            out[0, i, k] = float(e.subs(zero))
            for j, z in enumerate(zs):
                out[j + 1, i, k] = float(sp.diff(e, z))
    return out


def _vector_function(symbols: tuple, exprs: list, scalar: bool = False):
    """A numpy function of ``x`` ((n,) or (n, N)) returning the expressions stacked."""
    fns = [sp.lambdify(symbols, e, modules=_NUMPY_MODULES) for e in exprs]
    k = len(symbols)

    def evaluate(x: ArrayLike) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape[0] != k:
            raise ValueError(f"x must have {k} rows (the states), got shape {x.shape}")
        args = list(x)
        vals = [np.asarray(f(*args), dtype=float) for f in fns]
        shape = np.broadcast_shapes(*(v.shape for v in vals), x.shape[1:])
        out = np.stack([np.broadcast_to(v, shape) for v in vals])
        return out[0] if scalar else out
    return evaluate


def _check_affine(name: str, M: sp.Matrix, zs: tuple) -> None:
    for (i, k), e in np.ndenumerate(np.array(M.tolist(), dtype=object)):
        e = sp.sympify(e)
        extra = e.free_symbols - set(zs)
        if extra:
            raise ValueError(f"{name}[{i}, {k}] = {e} depends on "
                             f"{sorted(map(str, extra))}, which are not premise symbols: "
                             f"A(z) and B(z) are written in the premises z only (put a "
                             f"state dependence into a premise)")
        if not zs:
            continue
        poly = sp.Poly(sp.expand(e), *zs)
        if poly.total_degree() > 1:
            raise ValueError(f"{name}[{i}, {k}] = {e} is not affine in the premises "
                             f"{[str(z) for z in zs]} (degree {poly.total_degree()}): a "
                             f"sector model needs A(z) and B(z) affine in z")


def _identity(field: sp.Matrix, model_field: sp.Matrix, states: tuple, inputs: tuple,
              ) -> str:
    undecided = []
    rng = np.random.default_rng(_SAMPLE_SEED)
    for i in range(field.shape[0]):
        diff = sp.expand(field[i] - model_field[i])
        if diff == 0:
            continue
        written = diff.rewrite(sp.sin) if diff.has(SincDerivative) else diff
        written = written.replace(SincDerivative,
                                  lambda k, a: sp.diff(sp.sin(a) / a, a, int(k)) if k
                                  else sp.sin(a) / a)
        if sp.simplify(written) == 0:
            continue
        f = sp.lambdify(states + inputs, diff, modules=_NUMPY_MODULES)
        pts = rng.uniform(-1.0, 1.0, size=(64, len(states) + len(inputs)))
        vals = np.array([float(f(*row)) for row in pts])
        k = int(np.argmax(np.abs(vals)))
        if abs(vals[k]) > 1e-9:
            raise ValueError(f"field row {i} is not A(z(x)) x + B(z(x)) u: at "
                             f"{dict(zip(map(str, states + inputs), np.round(pts[k], 4)))} "
                             f"they differ by {vals[k]:.3g} (the difference is {diff})")
        undecided.append(i)
    if undecided:
        return (f"not proven: SymPy could not simplify f - A(z(x)) x - B(z(x)) u to 0 in "
                f"rows {undecided} (it vanishes at 64 sample points: evidence, not a proof)")
    return ("proven: f(x, u) - A(z(x)) x - B(z(x)) u simplifies to 0 in every row "
            "(SymPy, with the premises substituted; sinc written sin(x)/x off 0)")


def plant_equations(states: Sequence[Any], inputs: Sequence[Any],
                    premises: Mapping[Any, Any], A: Any, B: Any, field: Any = None, *,
                    name: str = "plant") -> PlantEquations:
    """A plant written once: ``xdot = A(z(x)) x + B(z(x)) u`` in SymPy.

    Parameters
    ----------
    states : sequence of n sympy.Symbol
    inputs : sequence of m sympy.Symbol
    premises : mapping of p sympy.Symbol to sympy.Expr
        ``{z_j: z_j(x)}``, in order; each expression in the states only. Write
        ``sin x / x`` as ``sympy.sinc(x)``.
    A : sympy.Matrix or nested lists, (n, n)
        ``A(z)`` in the premise symbols (and numbers), affine in them.
    B : sympy.Matrix or nested lists, (n, m)
        ``B(z)`` likewise.
    field : sympy.Matrix or list, (n,), optional
        The plant ``f(x, u)`` as derived (in the states and inputs): then
        ``f = A(z(x)) x + B(z(x)) u`` is proven symbolically (:attr:`PlantEquations.identity`).
        Without it the plant is ``A(z(x)) x + B(z(x)) u`` by definition.
    name : str, optional

    Returns
    -------
    PlantEquations

    Raises
    ------
    TypeError
        If ``states``, ``inputs`` or the keys of ``premises`` are not SymPy symbols, or a
        matrix is not made of expressions.
    ValueError
        Naming the argument: symbols used twice; a premise that depends on something
        other than the states; ``A`` or ``B`` of the wrong shape, with an entry that
        depends on a state or on an unknown symbol directly, or that is not affine in
        the premises; a field of the wrong shape or in unknown symbols, or one that
        differs from ``A(z(x)) x + B(z(x)) u`` at a sample point (named).

    Examples
    --------
    The double well ``x1dot = x2``, ``x2dot = x1 - x1^3 - x2 - x2^3 + u`` with
    ``z1 = x1^2`` and ``z2 = x2^2``:

    >>> import sympy as sp
    >>> import tsfuzzy.equations as teq
    >>> x1, x2, u, z1, z2 = sp.symbols("x1 x2 u z1 z2")
    >>> eqs = teq.plant_equations(
    ...     [x1, x2], [u], {z1: x1 ** 2, z2: x2 ** 2},
    ...     A=[[0, 1], [1 - z1, -1 - z2]], B=[[0], [1]],
    ...     field=[x2, x1 - x1 ** 3 - x2 - x2 ** 3 + u], name="double well")
    >>> eqs
    PlantEquations(states=(x1, x2), inputs=(u,), premise_symbols=(z1, z2), premises=(x1**2, x2**2), name='double well')
    >>> eqs.identity[:7]
    'proven:'

    A field that is not the model is refused:

    >>> teq.plant_equations([x1, x2], [u], {z1: x1 ** 2, z2: x2 ** 2},
    ...                     A=[[0, 1], [1 - z1, -1 - z2]], B=[[0], [1]],
    ...                     field=[x2, x1 + x1 ** 3 - x2 - x2 ** 3 + u])
    Traceback (most recent call last):
    ...
    ValueError: field row 1 is not A(z(x)) x + B(z(x)) u: ...
    """
    xs = _symbols("states", states)
    us = _symbols("inputs", inputs)
    if set(xs) & set(us):
        raise ValueError("states and inputs share a symbol")
    if not isinstance(premises, Mapping):
        raise TypeError(f"premises must be a mapping {{z_j: z_j(x)}} of SymPy symbols to "
                        f"expressions, got {type(premises).__name__}")
    zs = _symbols("premises (its keys)", list(premises.keys()), allow_empty=True)
    if set(zs) & (set(xs) | set(us)):
        raise ValueError("a premise symbol is also a state or an input")
    exprs = []
    for j, (zsym, e) in enumerate(premises.items()):
        try:
            e = sp.sympify(e)
        except sp.SympifyError:
            raise TypeError(f"premises[{zsym}] must be a SymPy expression, got "
                            f"{type(e).__name__}") from None
        extra = e.free_symbols - set(xs)
        if extra:
            raise ValueError(f"premises[{j}] ({zsym} = {e}) depends on "
                             f"{sorted(map(str, extra))}, which are not states")
        exprs.append(_with_sinc(e))
    n = len(xs)
    A_m = _matrix("A", A, n, n)
    B_m = _matrix("B", B, n, None)
    if B_m.shape[1] != len(us):
        raise ValueError(f"B must have one column per input ({len(us)}), got "
                         f"{B_m.shape[1]}")
    _check_affine("A", A_m, zs)
    _check_affine("B", B_m, zs)
    subs = dict(zip(zs, exprs, strict=True))
    model_field = A_m.subs(subs) * sp.Matrix(xs) + B_m.subs(subs) * sp.Matrix(us)
    if field is None:
        f = model_field
        identity = ("by construction: no separate field was given, so the plant is "
                    "A(z(x)) x + B(z(x)) u as written")
    else:
        f = _matrix("field", field, n, 1) if not isinstance(field, (list, tuple)) else \
            _matrix("field", [[e] for e in field], n, 1)
        extra = set().union(*(e.free_symbols for e in f)) - set(xs) - set(us)
        if extra:
            raise ValueError(f"field depends on {sorted(map(str, extra))}, which are not "
                             f"states or inputs")
        identity = _identity(f, model_field, xs, us)
    exact = True
    for Mname, M in (("A", A_m), ("B", B_m)):
        for e in M:
            terms = [sp.sympify(e).subs({z: 0 for z in zs})] + [sp.diff(e, z) for z in zs]
            for c in terms:
                exact &= _exact_float(c, Mname)[1]
    return PlantEquations(states=xs, inputs=us, premise_symbols=zs, premises=tuple(exprs),
                          A=A_m, B=B_m, field=f, identity=identity, name=str(name),
                          coefficients_exact=bool(exact))
