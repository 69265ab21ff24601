"""The blocks of a condition as affine functions of the decision coordinates (private).

Every block of a condition of the paper (Theorems 2 and 3, and the baselines of chapter
1) is affine in the decision variables: ``F_k(x) = F_k0 + sum_j x_j F_kj``. This module
computes those coefficients exactly as the block functions of :mod:`tsfuzzy.lmis` define
them, by running the block functions on :class:`Affine` matrices of the decision vector
(:meth:`Coefficients.of_method`), and serves them to the numpy certificates of
:mod:`tsfuzzy._certify` and to the direct assembly of the solve layer. A sweep of one
structure reads them from a :class:`CoefficientMap` (the coefficients as an affine
function of the model data). No solver is imported here.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from scipy import sparse

from . import methods as _methods
from .lmis import VariableSpec

#: Coefficient matrices with at most this many entries are held dense.
DENSE_ENTRIES = 2_000_000

def np_bmat(rows: list[list[np.ndarray]]) -> np.ndarray:
    """``numpy.block`` for a list of rows of 2-D arrays, without its generality (faster)."""
    return np.concatenate([np.concatenate(row, axis=1) for row in rows], axis=0)


#: Roundings allowed in forming a data entry from the given floats (``alpha A_i`` and
#: ``v_k B_i``: one; ``v_k (alpha B_i)``: two; the model's own matrices and the vertex
#: values: none). Every constant that enters a block is counted with this many.
DATA_ROUNDINGS = 2
_U = np.finfo(float).eps / 2  # unit round-off
_ETA = 2.0 ** -1074           # smallest positive subnormal
#: Below this magnitude a product or a halving may round with an absolute error (up
#: to ``_ETA / 2``) instead of a relative one: the bottom of the normal range, twice.
_TINY = 2.0 ** -1021
#: Relative inflation of every rounding bound: covers the rounding of the bound's own
#: evaluation (the absolute values and the product with gamma) while ``depth u < 1e-7``.
ERR_SAFETY = 1.0 + 1e-6
#: Added to the absolute-value evaluation of a coefficient whose symmetrisation
#: ``(c_ij + c_ji) / 2`` may underflow: ``gamma(1)`` times it is ``4 eta``, above the
#: halving's absolute error (at most ``eta / 2``, ``eta = 2^-1074``).
UNDERFLOW_FLOOR = 4 * 2.0 ** -1074 / (_U / (1 - _U))


def gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``, ``u = 2^-53`` (valid for ``k u < 1``)."""
    return k * _U / (1 - k * _U)


# -- proofs of definiteness in floating point -------------------------------------------

@functools.lru_cache(maxsize=64)
def rump_coefficients(s: int) -> tuple[float, float, float]:
    """``(p, q, r)`` of Rump's bound (BIT 46, 2006) for a floating-point Cholesky
    factorisation of an ``s x s`` float matrix ``M``: if it runs to the end,
    ``lambda_min(M) > -(p sum_i |M_ii| + q max_i |M_ii| + r)`` (the rounding of the
    factorisation, underflow included; ``p`` with 1 % added)."""
    g = (s + 1) * _U / (1 - (s + 1) * _U)
    return g / (1 - g) * 1.01, 4 * s * _ETA, 8 * s * (s + 2) * _ETA


def rump_constant(trace: Any, top: Any, s: int) -> Any:
    """Rump's bound (:func:`rump_coefficients`) for a diagonal with
    ``sum |M_ii| <= trace`` and ``max |M_ii| <= top``."""
    p, q, r = rump_coefficients(s)
    return p * trace + q * top + r


def rump_shift(Z: np.ndarray) -> np.ndarray:
    """Shifts ``c`` (one per matrix of the stack ``Z``) such that a floating-point
    Cholesky factorisation of ``Z - c I`` that runs to the end proves ``Z`` positive
    definite (:func:`rump_constant`, plus ``2 u max |Z_ii|`` for the rounding of forming
    ``c`` and ``Z - c I``)."""
    s = Z.shape[-1]
    diag = np.abs(np.diagonal(Z, axis1=-2, axis2=-1))
    top = diag.max(axis=-1)
    return rump_constant(diag.sum(axis=-1), top, s) + 2 * _U * top


def all_positive_definite(Z: np.ndarray, shift: float | np.ndarray) -> bool:
    """True if every ``Z[k] - shift I`` of the stack (``shift >= 0``, a float or one per
    matrix) is proven positive definite: Rump's test (S. M. Rump, "Verification of
    positive definiteness", BIT 46, 2006), a Cholesky factorisation of
    ``Z - (shift + rump_shift(Z)) I`` that runs to the end."""
    c = shift + rump_shift(Z)
    s = Z.shape[-1]
    # Z - c I, formed on the diagonal only (off it, Z - c 0 is Z: the same floats)
    Zs = np.array(Z, dtype=float).reshape(-1, s * s)
    Zs[:, ::s + 1] -= np.reshape(c, (-1, 1))
    return _factors(Zs.reshape(-1, s, s))


def _factors(M: np.ndarray) -> bool:
    """Whether a floating-point Cholesky factorisation of every matrix of ``M`` runs to
    the end."""
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


#: Tries of ``eigenvalue_upper_bounds``, each with a 16 times larger slack.
BOUND_TRIES = 3


def float_eigenvalues(Y: np.ndarray) -> np.ndarray:
    """The eigenvalues of a stack of symmetric matrices in ascending order
    (``numpy.linalg.eigvalsh``; ``nan`` if it fails, as on non-finite entries)."""
    try:
        return np.linalg.eigvalsh(Y)
    except np.linalg.LinAlgError:
        return np.full(Y.shape[:2], np.nan)


def eigenvalue_upper_bounds(stacks: list[np.ndarray], errors: list[np.ndarray],
                            eigenvalues: list[np.ndarray] | None = None,
                            ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Proven upper bounds of the largest eigenvalues of exact matrices near floats.

    Parameters
    ----------
    stacks : list of (k, s, s) ndarray
        Exactly symmetric floating-point matrices, one stack per size ``s``.
    errors : list of (k,) ndarray
        ``e[j] >= ||Y[j] - F_j||_2`` for the exact symmetric matrices ``F_j`` meant
        (the rounding of forming ``Y``), one array per stack.
    eigenvalues : list of (k, s) ndarray, optional
        The stacks' :func:`float_eigenvalues`, when the caller has them.

    Returns
    -------
    list of ((k,) ndarray, (k,) ndarray)
        Per stack, the float largest eigenvalues ``lambda`` (``numpy.linalg.eigvalsh``)
        and ``mu`` with ``lambda_max(F_j) < mu[j]``, proven. With ``lambda`` the float
        eigenvalue (a suggestion) and ``d = fl(lambda + t)`` (``t`` a slack above its
        error and the rounding below), ``M = fl(d I - Y[j])`` is factored by Cholesky;
        if that runs to the end, ``lambda_min(M) > -rho`` (:func:`rump_constant` on
        ``M``'s diagonal) and ``d I - Y[j]`` differs from ``M`` on the diagonal only, by
        at most ``u max |M_ii| + eta``; so ``lambda_max(Y[j]) < d + c`` with ``c = rho +
        u max |M_ii| + eta``, and ``mu = d + c + e[j]``, rounded upward. ``inf`` where
        :data:`BOUND_TRIES` slacks fail or ``e[j]`` is infinite, ``nan`` where ``Y[j]``
        is not finite or ``e[j]`` is nan.
    """
    if eigenvalues is None:
        eigenvalues = [float_eigenvalues(Y) for Y in stacks]
    return [(lam[:, -1], _upper_bounds(Y.reshape(len(Y), -1), lam, e, Y.shape[-1]))
            for Y, e, lam in zip(stacks, errors, eigenvalues, strict=True)]


def _upper_bounds(flat: np.ndarray, lam: np.ndarray, e: np.ndarray, s: int
                  ) -> np.ndarray:
    """``eigenvalue_upper_bounds`` of one stack (rows ``flat``), given its float
    eigenvalues ``lam`` (ascending, one row per matrix)."""
    k = len(flat)
    top = lam[:, -1]
    # the slack: twice Rump's constant of M (its trace is s d - tr Y <= (s + 1) sum
    # |lambda_i|) and the float eigenvalue's error (taken as s u ||Y||, below s u sum
    # |lambda_i|); a suggestion only, the factorisation decides (a failure is retried
    # with 16 times the slack and an absolute term)
    t = ((2.02 * (s + 1) ** 2 + 2 * s) * _U) * np.abs(lam).sum(axis=1)
    d = top + t
    M = -flat
    M[:, ::s + 1] += d[:, None]  # fl(d - Y_ii)
    if _factors(M.reshape(k, s, s)):  # every matrix at once (the common case)
        return _bound_from_factored(M, d, e, s)
    mu = np.full(k, np.inf)
    todo = np.arange(k)
    for _ in range(BOUND_TRIES):
        passed = np.array([_factors(Mj.reshape(1, s, s)) for Mj in M], dtype=bool)
        done = todo[passed]
        mu[done] = _bound_from_factored(M[passed], d[passed], e[done], s)
        todo = todo[~passed]
        if not todo.size:
            break
        t[todo] = 16 * t[todo] + 64 * s * (s + 2) * _ETA
        d = top[todo] + t[todo]
        M = -flat[todo]
        M[:, ::s + 1] += d[:, None]
    mu[~np.isfinite(flat).all(axis=1)] = np.nan
    return mu


def _bound_from_factored(M: np.ndarray, d: np.ndarray, e: np.ndarray, s: int
                         ) -> np.ndarray:
    """``d + c + e`` rounded upward, for matrices ``M = fl(d I - Y)`` whose Cholesky
    factorisation ran to the end (``eigenvalue_upper_bounds``): ``c`` is Rump's
    bound (:func:`rump_coefficients`) with ``max M_ii <= trace M`` (the pivots were
    positive, so is the diagonal), plus ``u max M_ii + eta`` for the rounding of
    ``M``'s diagonal; ``c + e`` (nonnegative, a few roundings) is enlarged by
    ``32 u``, then ``d +`` it is rounded to the next float above."""
    p, q, r = rump_coefficients(s)
    grow = 1 + 32 * _U
    c = ((p + q + _U) * grow) * M[:, ::s + 1].sum(axis=1) + (e * grow + (r + _ETA) * grow)
    return np.nextafter(d + c, np.inf)


class Affine:
    """A batch of matrices ``c[0] + sum_k x_k c[1 + k]``: an affine matrix of ``x``.

    The block functions of :mod:`tsfuzzy.lmis` use only sums, products with constant
    matrices and scalars, transposes and ``bmat``; on this class they yield every block's
    coefficients (``c`` has shape ``(1 + len(x), rows, cols)``).

    Beside ``c`` it carries what bounds the rounding of ``c``: ``a``, the same expression
    evaluated on the absolute values of every constant and coefficient with every sign
    dropped (subtraction as addition), and ``d``, a bound on the number of roundings along
    any path from a leaf to an entry. A leaf variable has ``a = |c|`` and ``d = 0``; a
    constant enters with ``|value|`` and ``DATA_ROUNDINGS``; ``x + y`` adds one
    rounding, a scalar product one, a product with a constant matrix of inner dimension
    ``k`` at most ``k`` (one product, ``k - 1`` additions, in any order of summation; a
    fused multiply-add only removes roundings). Every computed coefficient is then a sum
    of exact products of the given floats, each perturbed by at most ``d`` factors
    ``(1 + delta)``, ``|delta| <= u``, so ``|c - c_exact| <= gamma(d) a_exact`` entrywise
    (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., lemma 3.1 and
    section 3.1); :class:`Coefficients` turns this into its ``err``. The relative model
    assumes that no product underflows (sums are exact there): a product of two data
    entries below about ``1e-154``, say, would break it (see :class:`Rounded`, which
    carries an absolute term for it at numbers).
    """

    __array_ufunc__ = None  # numpy defers to the reflected operators below
    __slots__ = ("a", "c", "d")

    def __init__(self, c: np.ndarray, a: np.ndarray | None = None, d: int = 0) -> None:
        self.c = c
        self.a = np.abs(c) if a is None else a
        self.d = d

    @property
    def shape(self) -> tuple[int, int]:
        return self.c.shape[1:]

    @property
    def T(self) -> Affine:
        return Affine(np.swapaxes(self.c, 1, 2), np.swapaxes(self.a, 1, 2), self.d)

    def _lift(self, other: Any) -> tuple[np.ndarray, np.ndarray, int]:
        if isinstance(other, Affine):
            return other.c, other.a, other.d
        if np.isscalar(other) and other == 0:
            z = np.zeros_like(self.c[:1])
            return z, z, 0
        c = np.zeros((1,) + np.shape(other))
        c[0] = other
        return c, np.abs(c), DATA_ROUNDINGS

    def __add__(self, other: Any) -> Affine:
        o, oa, od = self._lift(other)
        d = max(self.d, od) + 1
        if o.shape[0] == self.c.shape[0]:
            return Affine(self.c + o, self.a + oa, d)
        out, outa = self.c.copy(), self.a.copy()
        out[0] += o[0]
        outa[0] += oa[0]
        return Affine(out, outa, d)

    __radd__ = __add__

    def __neg__(self) -> Affine:
        return Affine(-self.c, self.a, self.d)

    def __sub__(self, other: Any) -> Affine:
        return self + (-other)

    def __rsub__(self, other: Any) -> Affine:
        return (-self) + other

    def __mul__(self, s: Any) -> Affine:
        s = float(s)
        return Affine(self.c * s, self.a * abs(s), self.d + DATA_ROUNDINGS + 1)

    __rmul__ = __mul__

    def __matmul__(self, M: Any) -> Affine:
        M = np.asarray(M, dtype=float)
        return Affine(self.c @ M, self.a @ np.abs(M),
                      self.d + DATA_ROUNDINGS + M.shape[0])

    def __rmatmul__(self, M: Any) -> Affine:
        M = np.asarray(M, dtype=float)
        return Affine(M @ self.c, np.abs(M) @ self.a,
                      self.d + DATA_ROUNDINGS + M.shape[-1])


def affine_bmat(rows: list[list[Any]]) -> Affine:
    """``bmat`` of :class:`Affine` blocks and constant arrays (no rounding)."""
    nb = next(x.c.shape[0] for row in rows for x in row if isinstance(x, Affine))
    depth = max([DATA_ROUNDINGS] + [x.d for row in rows for x in row
                                    if isinstance(x, Affine)])

    def lift(x: Any, part: str) -> np.ndarray:
        if isinstance(x, Affine):
            return getattr(x, part)
        c = np.zeros((nb,) + np.shape(x))
        c[0] = x if part == "c" else np.abs(x)
        return c

    def cat(part: str) -> np.ndarray:
        return np.concatenate([np.concatenate([lift(x, part) for x in row], axis=2)
                               for row in rows], axis=1)
    return Affine(cat("c"), cat("a"), depth)


class Rounded:
    """A matrix computed in floating point, with a bound on its distance to the exact one.

    The numeric counterpart of :class:`Affine` (the same rules, with the matrix itself in
    place of its coefficients): the block functions of :mod:`tsfuzzy.lmis`, run on
    :class:`Rounded` variables at numbers (:func:`rounded_bmat` for ``bmat``), compute
    each block ``c`` in floating point and beside it ``a``, the same expression on
    absolute values with every sign dropped, ``d``, the roundings along any path (leaf
    values 0, data entries ``DATA_ROUNDINGS``, a sum one, a scalar product
    ``DATA_ROUNDINGS + 1``, a product with a constant of inner dimension ``k``
    ``DATA_ROUNDINGS + k``), and ``b``, a bound on the absolute error that underflow adds
    to every entry: a product of floats rounds to within ``u |xy| + eta / 2``
    (``eta = 2^-1074``; sums are exact in that range), so a scalar product adds
    ``eta / 2`` to ``|s| b``, a product with ``M`` of inner dimension ``k`` adds
    ``k eta / 2`` to ``||M|| b`` (the largest row or column sum of ``|M|``). Then
    ``|c - c_exact| <= gamma(d) a_exact + b`` entrywise, ``c_exact`` the block in exact
    arithmetic on the given floats (the leaf values and the data, each data entry
    within ``DATA_ROUNDINGS`` roundings of its exact value and not underflowed in
    forming it). ``c`` and ``a`` are held stacked, ``ca = [c, a]``, so that a product
    with a constant ``M`` is one batched product ``[M, |M|] @ [c, a]``; ``c`` is a
    floating-point evaluation of the blocks as numpy's (any order of summation).
    """

    __array_ufunc__ = None  # numpy defers to the reflected operators below
    __slots__ = ("b", "ca", "d", "memo")

    def __init__(self, c: np.ndarray, a: np.ndarray | None = None, d: int = 0,
                 b: float = 0.0, memo: dict | None = None) -> None:
        c = np.asarray(c, dtype=float)
        self.ca = np.stack([c, np.abs(c) if a is None else a])
        self.d = d
        self.b = b
        #: one evaluation's constants by identity, ``id -> [M, [M, |M|], row sums, column
        #: sums]`` (shared by the matrices of that evaluation; the data do not change
        #: during it, and the memo goes with it)
        self.memo = {} if memo is None else memo

    @property
    def c(self) -> np.ndarray:
        """The floating-point matrix."""
        return self.ca[0]

    @property
    def a(self) -> np.ndarray:
        """Its absolute-value evaluation."""
        return self.ca[1]

    def _new(self, ca: np.ndarray, d: int, b: float) -> Rounded:
        out = object.__new__(Rounded)
        out.ca, out.d, out.b, out.memo = ca, d, b, self.memo
        return out

    def _constant(self, M: Any) -> list:
        """``[M, [M, |M|], None, None]`` for a constant (memoised by identity)."""
        entry = self.memo.get(id(M))
        if entry is not None and entry[0] is M:
            return entry
        arr = np.asarray(M, dtype=float)
        if arr.ndim < 2:  # a scalar added to a matrix: broadcast over its entries only
            arr = arr.reshape((1, 1))
        entry = [M, np.stack([arr, np.abs(arr)]), None, None]
        self.memo[id(M)] = entry
        return entry

    @property
    def shape(self) -> tuple[int, ...]:
        return self.ca.shape[1:]

    def scaled(self, shifts: np.ndarray) -> Rounded:
        """The matrix with entry ``(i, j)`` divided by ``2**shifts[i, j]`` (the
        normalisation's congruence, ``tsfuzzy._solve.normalise``): exact where no entry
        becomes subnormal; ``b`` scaled by the largest factor, rounded up, plus ``eta``
        where an entry rounded."""
        sh = np.asarray(shifts, dtype=int)
        if not sh.any():
            return self
        ca = np.ldexp(self.ca, -sh)
        inexact = bool(np.any(np.ldexp(ca, sh) != self.ca))
        b = float(np.ldexp(self.b, -int(sh.min())))
        b = float(np.nextafter(b, np.inf)) if b else 0.0
        return self._new(ca, self.d, b + (_ETA if inexact else 0.0))

    @property
    def T(self) -> Rounded:
        return self._new(self.ca.transpose(0, 2, 1), self.d, self.b)

    def __add__(self, other: Any) -> Rounded:
        if type(other) is Rounded:
            return self._new(self.ca + other.ca, max(self.d, other.d) + 1,
                             self.b + other.b)
        if np.isscalar(other) and other == 0:
            return self
        return self._new(self.ca + self._constant(other)[1],
                         max(self.d, DATA_ROUNDINGS) + 1, self.b)

    __radd__ = __add__

    def __neg__(self) -> Rounded:
        return self._new(self.ca * _FLIP, self.d, self.b)  # [-c, a]: exact

    def __sub__(self, other: Any) -> Rounded:
        return self + (-other)

    def __rsub__(self, other: Any) -> Rounded:
        return (-self) + other

    def __mul__(self, s: Any) -> Rounded:
        s = float(s)
        ca = self.ca * (s if s >= 0 else _FLIP * -s)  # [s c, |s| a]
        return self._new(ca, self.d + DATA_ROUNDINGS + 1, abs(s) * self.b + _ETA)

    __rmul__ = __mul__

    def __matmul__(self, M: Any) -> Rounded:
        entry = self._constant(M)
        k = entry[1].shape[1]
        b = k * _ETA
        if self.b:  # an absolute error carried through: ||M||_1 times it
            if entry[3] is None:
                entry[3] = float(entry[1][1].sum(axis=0).max())
            b += entry[3] * self.b
        return self._new(self.ca @ entry[1], self.d + DATA_ROUNDINGS + k, b)

    def __rmatmul__(self, M: Any) -> Rounded:
        entry = self._constant(M)
        k = entry[1].shape[-1]
        b = k * _ETA
        if self.b:  # an absolute error carried through: ||M||_inf times it
            if entry[2] is None:
                entry[2] = float(entry[1][1].sum(axis=-1).max())
            b += entry[2] * self.b
        return self._new(entry[1] @ self.ca, self.d + DATA_ROUNDINGS + k, b)


#: Multiplies ``[c, a]`` into ``[-c, a]``.
_FLIP = np.array([-1.0, 1.0]).reshape(2, 1, 1)


def rounded_bmat(rows: list[list[Any]]) -> Rounded:
    """``bmat`` of :class:`Rounded` blocks and constant arrays (no rounding)."""
    parts = [x for row in rows for x in row if type(x) is Rounded]
    first = parts[0] if parts else Rounded(np.zeros((0, 0)))

    def stacked(x: Any) -> np.ndarray:
        return x.ca if type(x) is Rounded else first._constant(x)[1]

    ca = np.concatenate([np.concatenate([stacked(x) for x in row], axis=2)
                         for row in rows], axis=1)
    return first._new(ca, max([DATA_ROUNDINGS] + [x.d for x in parts]),
                      max([0.0] + [x.b for x in parts]))


def rounded_bounds(blocks: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    """The symmetric parts of equally sized square blocks (:class:`Rounded`, or plain
    arrays taken as data entries) and a proven bound of each one's distance to the exact
    block's symmetric part in the spectral norm: ``(Y, e)``, shapes ``(k, s, s)`` and
    ``(k,)``.

    ``Y = fl((c + c') / 2)`` (one more rounding, and an absolute ``eta / 2`` where the
    halving underflows); ``e`` bounds ``||E||_2 <= sum_ij E_ij`` for the entrywise bound
    ``E = gamma(d + 1) (a + a') / 2 + 2 (b + eta)`` (:class:`Rounded`), enlarged for its
    own rounding.
    """
    parts = [x if type(x) is Rounded else
             Rounded(np.asarray(x, dtype=float), None, DATA_ROUNDINGS) for x in blocks]
    CA = np.stack([x.ca for x in parts], axis=1)
    C, A = CA[0], CA[1]
    s = C.shape[-1]
    Y = 0.5 * (C + np.swapaxes(C, 1, 2))
    depth = np.array([x.d for x in parts]) + 1
    g = depth * _U / (1 - depth * _U) * ERR_SAFETY
    total = A.reshape(len(parts), -1).sum(axis=1)  # sum_ij (a + a')_ij / 2
    absolute = 2 * (np.array([x.b for x in parts]) + _ETA)  # twice: its own rounding
    e = (g * total + s * s * absolute) * (1 + gamma(s * s + 4)) + _ETA
    return Y, e


@functools.lru_cache(maxsize=64)
def svec_index(s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows, columns and weights of ``svec`` (upper triangle by columns, off-diagonal
    entries times sqrt 2: ``svec(X) . svec(Y) = <X, Y>``; Clarabel's convention)."""
    ii, jj = [], []
    for j in range(s):
        for i in range(j + 1):
            ii.append(i)
            jj.append(j)
    ii, jj = np.array(ii), np.array(jj)
    w = np.where(ii == jj, 1.0, np.sqrt(2.0))
    for a in (ii, jj, w):
        a.setflags(write=False)
    return ii, jj, w


def shift_matrices(shifts: np.ndarray, sizes: list[int]) -> list[np.ndarray]:
    """Per block, the ``(s, s)`` matrix of the shifts ``sh_ij`` (symmetric)."""
    out, at = [], 0
    for s in sizes:
        d = s * (s + 1) // 2
        ii, jj, _ = svec_index(s)
        S = np.zeros((s, s), dtype=int)
        S[ii, jj] = shifts[at:at + d]
        S[jj, ii] = shifts[at:at + d]
        out.append(S)
        at += d
    return out


def variable_layout(specs: list[VariableSpec]) -> tuple[list[tuple[int, int]], int]:
    """Offset and size of each variable in the decision vector, and its length.

    A symmetric ``s x s`` variable has ``s (s + 1) / 2`` coordinates (the unit matrices
    ``E_ii`` and ``E_ij + E_ji``, upper triangle by columns), any other its entries in
    column-major order.
    """
    offsets, k = [], 0
    for spec in specs:
        rows, cols = spec.shape
        size = rows * (rows + 1) // 2 if spec.symmetric else rows * cols
        offsets.append((k, size))
        k += size
    return offsets, k


def group_variables(specs: list[VariableSpec], make: Any) -> dict:
    """``make(spec)`` for every variable, the indexed ones (``T_i``, ``S_j``, ...) as lists."""
    V: dict[str, Any] = {}
    for spec in specs:
        if spec.index is None:
            V[spec.name] = make(spec)
        else:
            V.setdefault(spec.name, []).append(make(spec))
    return V


def decision_vector(values: dict, specs: list[VariableSpec]) -> np.ndarray:
    """The decision coordinates of ``values`` in the layout of :func:`variable_layout`
    (the inverse of ``affine_variables``): a symmetric variable by its upper
    triangle, any other by its entries in column-major order."""
    offsets, nx = variable_layout(specs)
    x = np.empty(nx)
    for spec, (o, size) in zip(specs, offsets, strict=True):
        v = values[spec.name]
        v = np.asarray(v if spec.index is None else v[spec.index], dtype=float)
        if spec.symmetric:
            ii, jj, _ = svec_index(spec.shape[0])
            x[o:o + size] = v[ii, jj]
        else:
            x[o:o + size] = v.ravel(order="F")
    return x


def affine_variables(specs: list[VariableSpec]) -> dict:
    """The decision variables as :class:`Affine` matrices of the decision vector."""
    offsets, nx = variable_layout(specs)
    where = iter(offsets)

    def make(spec: VariableSpec) -> Affine:  # called in the order of the specs
        o, size = next(where)
        rows, cols = spec.shape
        c = np.zeros((nx + 1, rows, cols))
        if spec.symmetric:
            ii, jj, _ = svec_index(rows)
            idx = 1 + o + np.arange(size)
            c[idx, ii, jj] = 1.0
            c[idx, jj, ii] = 1.0
        else:
            jj, ii = np.divmod(np.arange(size), rows)  # column-major
            c[1 + o + np.arange(size), ii, jj] = 1.0
        return Affine(c)
    return group_variables(specs, make)


class Coefficients:
    """Every block of a condition as ``svec`` rows of one sparse matrix.

    Parameters
    ----------
    tensors : list of (1 + nx, s_k, s_k) ndarray
        Block ``k`` is ``F_k(x) = c[0] + sum_j x_j c[1 + j]`` for ``c = tensors[k]`` (its
        symmetric part is what counts).
    strict : sequence of bool
        Whether block ``k`` must hold strictly (``F_k(x) < 0``) or not (``<= 0``).
    labels : list, optional
        A name per block, for messages.

    bounds : list of ((1 + nx, s_k, s_k) ndarray, int), optional
        Per block, the absolute-value evaluation ``a`` and the rounding depth ``d`` of
        its tensor (:class:`Affine`): ``|c - c_exact| <= gamma(d) a``. Without them the
        tensors are taken as the system itself (only the symmetrisation rounds).

    Attributes
    ----------
    H : (N, nx) ndarray or scipy.sparse.csr_matrix
        Row block ``k`` holds the entries ``(i, j)``, ``i <= j`` (upper triangle by
        columns), of the symmetric part of ``F_kj`` in column ``j`` (a dense array up to
        ``DENSE_ENTRIES`` entries, sparse above). The certificates work with ``H``
        and the exact weights 1 and 2 of ``<X, Y> = sum_rows wt X_ij Y_ij``.
    h0 : (N,) ndarray
        The same entries of the constant terms ``F_k0``.
    A, b0 : the solver's ``svec`` of the same: ``w H`` and ``w h0``, ``w`` 1 on a
        diagonal entry and (the float of) sqrt 2 off it (Clarabel's convention).
    err, err0 : same shapes as ``H``, ``h0``
        Entrywise bounds of ``|H - H_exact|``, ``|h0 - h0_exact|``, where ``H_exact``
        are the coefficients of the blocks in exact arithmetic on the given floats
        (``DATA_ROUNDINGS`` allowed in forming each data entry): ``gamma(depth)``
        times the absolute-value evaluation ``Habs``, ``habs0``, plus ``eta =
        2^-1074`` on every kept entry (that product may underflow). An entry is kept
        wherever an input of its symmetrisation ``(c_ij + c_ji) / 2`` is nonzero; where
        that halving may underflow (an absolute error up to ``eta / 2``), ``Habs`` is
        raised by ``UNDERFLOW_FLOOR`` so that ``err`` covers it. Computed when first
        read, as ``A`` and ``b0``.
    depth : int
        Roundings along any path to a coefficient.
    sizes : list of int
        Block dimensions ``s_k`` (block ``k`` has ``s_k (s_k + 1) / 2`` rows).
    strict : (nblocks,) bool ndarray
    labels : list
    nx : int
        Number of decision coordinates.
    shifts : (N,) ndarray of int
        The power of two each row's entries were divided by (:meth:`scaled`, the
        normalisation of ``tsfuzzy._solve.normalise``); zero for blocks as given.
    exact : bool
        Whether ``H`` and ``h0`` are the system's coefficients exactly (``err`` is then
        a bound that is not needed): tensors given as the system whose symmetric part
        needs no rounding (``c_ij == c_ji``, nothing below the normal range, no overflow; with
        ``bounds``, only where every depth is 0), or their exact power-of-two scaling
        (:meth:`scaled`). The exact rational certificate (``tsfuzzy._rational``) needs
        it.
    """

    def __init__(self, tensors: list[np.ndarray], strict: Any,
                 labels: list | None = None,
                 bounds: list[tuple[np.ndarray, int]] | None = None) -> None:
        if not tensors:
            raise ValueError("tensors must hold at least one block")
        self.nx = tensors[0].shape[0] - 1
        if bounds is not None and len(bounds) != len(tensors):
            raise ValueError(f"bounds must have one entry per block ({len(tensors)}), "
                             f"got {len(bounds)}")
        rows, cols, vals, avals, h0, a0, self.sizes, weights = [], [], [], [], [], [], [], []
        depth = 0
        at = 0
        exact = True
        for k, c in enumerate(tensors):
            s = c.shape[1]
            if c.shape != (self.nx + 1, s, s):
                raise ValueError(f"every tensor must have shape (1 + nx, s, s) with "
                                 f"nx = {self.nx}, got {c.shape}")
            ii, jj, w = svec_index(s)
            sym = 0.5 * (c[:, ii, jj] + c[:, jj, ii])  # (1 + nx, s(s+1)/2)
            if bounds is None:  # the tensors are the system: only the symmetrisation
                a, d = np.abs(c), 0
            else:
                a, d = bounds[k]
            # no rounding formed the tensor (d = 0) and none forms its symmetric part
            exact = exact and d == 0 and bool(np.array_equal(c[:, ii, jj], c[:, jj, ii])
                                              and np.isfinite(sym).all())
            apair = a[:, ii, jj] + a[:, jj, ii]
            asym = 0.5 * apair
            # an entry is kept where an input is nonzero (a = 0 only where every term is
            # 0); where the halving may underflow (it rounds by up to eta / 2 there, and
            # may give 0), the absolute-value entry is raised by UNDERFLOW_FLOOR so that
            # err (>= gamma(1) times it) covers that absolute error
            nonzero = (a[:, ii, jj] != 0) | (a[:, jj, ii] != 0)
            tiny = nonzero & (apair < _TINY)
            if tiny.any():
                asym = np.where(tiny, asym + UNDERFLOW_FLOOR, asym)
                exact = False
            depth = max(depth, d)
            var, row = np.nonzero(nonzero[1:])
            rows.append(at + row)
            cols.append(var)
            vals.append(sym[1:][var, row])
            avals.append(asym[1:][var, row])
            h0.append(sym[0])
            a0.append(asym[0])
            weights.append(w)
            self.sizes.append(s)
            at += len(ii)
        self.nrows = at
        # the svec weight of every row (1 on a diagonal entry, sqrt 2 off it)
        self.w = np.concatenate(weights)
        rows, cols, vals, avals = (np.concatenate(x) for x in (rows, cols, vals, avals))
        if at * self.nx <= DENSE_ENTRIES:  # small: numpy is faster than scipy.sparse
            self.H = np.zeros((at, self.nx))
            self.H[rows, cols] = vals
            self.Habs = np.zeros((at, self.nx))
            self.Habs[rows, cols] = avals
        else:
            self.H = sparse.csr_matrix((vals, (rows, cols)), shape=(at, self.nx))
            self.Habs = sparse.csr_matrix((avals, (rows, cols)), shape=(at, self.nx))
        self.h0 = np.concatenate(h0)
        self.habs0 = np.concatenate(a0)
        # roundings along any path to a coefficient, the symmetrisation included
        self.depth = depth + 1
        self.exact = exact
        self._finish(strict, labels)

    @classmethod
    def layout(cls, nx: int, sizes: list[int], strict: Any,
               labels: list | None = None) -> Coefficients:
        """All-zero coefficients of ``nx`` decision coordinates and blocks of ``sizes``:
        the layout a coefficient map fills in (the same attributes as
        ``Coefficients([numpy.zeros((1 + nx, s, s)) for s in sizes], strict, labels)``,
        without evaluating those tensors)."""
        if not sizes:
            raise ValueError("sizes must hold at least one block")
        out = cls.__new__(cls)
        out.nx = int(nx)
        out.sizes = [int(s) for s in sizes]
        at = sum(s * (s + 1) // 2 for s in out.sizes)
        out.nrows = at
        out.w = np.concatenate([svec_index(s)[2] for s in out.sizes])
        if at * out.nx <= DENSE_ENTRIES:
            out.H, out.Habs = np.zeros((at, out.nx)), np.zeros((at, out.nx))
        else:
            out.H = sparse.csr_matrix((at, out.nx))
            out.Habs = sparse.csr_matrix((at, out.nx))
        out.h0, out.habs0 = np.zeros(at), np.zeros(at)
        out.depth = 1
        out.exact = True  # zeros; a map's values (with_values) are not
        out._finish(strict, labels)
        return out

    def _finish(self, strict: Any, labels: list | None) -> None:
        """The attributes that follow from the block sizes, then :meth:`_derive`."""
        nblocks, at = len(self.sizes), self.nrows
        self.strict = np.array(strict, dtype=bool).reshape(-1)
        if self.strict.size != nblocks:
            raise ValueError(f"strict must have one entry per block ({nblocks}), "
                             f"got {self.strict.size}")
        self.labels = list(labels) if labels is not None else list(range(nblocks))
        self.offsets = np.concatenate([[0], np.cumsum([s * (s + 1) // 2
                                                       for s in self.sizes])])
        #: block indices by block size, and the rows of each such block
        self.groups: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for s in sorted(set(self.sizes)):
            idx = np.flatnonzero(np.array(self.sizes) == s)
            d = s * (s + 1) // 2
            self.groups[s] = (idx, self.offsets[idx][:, None] + np.arange(d))
        #: the rows that hold a diagonal entry of their block
        self.diag = np.zeros(at, dtype=bool)
        for s, (_, rows_s) in self.groups.items():
            ii, jj, _ = svec_index(s)
            self.diag[rows_s[:, ii == jj]] = True
        # the exact weights of ``<X, Y> = sum_rows wt X_ij Y_ij`` (1 on the diagonal, 2 off)
        self.wt = np.where(self.diag, 1.0, 2.0)
        self._err_scale = 0.0  # extra relative rounding of a map's output (CoefficientMap)
        #: the power of two each row's entries were divided by (:meth:`scaled`; zero as
        #: given)
        self.shifts = np.zeros(at, dtype=int)
        self._derive()

    def with_values(self, flat: np.ndarray, aflat: np.ndarray, depth: int) -> Coefficients:
        """The same layout with new dense coefficients: ``flat`` (and ``aflat``, the
        absolute-value evaluation) hold ``H`` row by row, then ``h0`` (what a coefficient
        map computes), with ``depth`` roundings."""
        out = Coefficients.__new__(Coefficients)
        out.__dict__.update(self.__dict__)
        cut = self.nrows * self.nx
        out.H = flat[:cut].reshape(self.nrows, self.nx)
        out.h0 = flat[cut:]
        out.Habs = aflat[:cut].reshape(self.nrows, self.nx)
        out.habs0 = aflat[cut:]
        out.depth = depth
        out.exact = False
        out._derive()
        return out

    def scaled(self, shifts: Any) -> Coefficients:
        """The same blocks with the entry of row ``i`` divided by ``2**shifts[i]`` (the
        normalisation of ``tsfuzzy._solve.normalise``: a power of two per block and a
        diagonal congruence by powers of two), so the same solution set and labels.

        The coefficients scale exactly (no entry leaves the normal range: the shifts are
        capped so), and so do their exact values, hence ``err`` recomputed from the
        scaled ``Habs`` bounds the scaled system's rounding; an absolute-value entry
        that would round is rounded up.

        Parameters
        ----------
        shifts : (N,) array_like of int
            One per ``svec`` row (``nrows``).

        Returns
        -------
        Coefficients
            ``self`` when every shift is zero.

        Raises
        ------
        ValueError
            If ``shifts`` has not one integer per row, or a coefficient would leave the
            normal range.
        """
        shifts = np.asarray(shifts)
        if shifts.shape != (self.nrows,) or (shifts.size and shifts.dtype.kind not in "iu"):
            raise ValueError(f"shifts must hold one integer per row ({self.nrows}), "
                             f"got shape {shifts.shape} of {shifts.dtype}")
        if not shifts.any():
            return self
        shift = -shifts.astype(int)

        def exact(v: np.ndarray, sh: np.ndarray) -> np.ndarray:
            out = np.ldexp(v, sh)
            if not np.array_equal(np.ldexp(out, -sh), v):
                raise ValueError("the normalisation would move a coefficient out of the "
                                 "normal range")
            return out

        def upward(v: np.ndarray, sh: np.ndarray) -> np.ndarray:
            out = np.ldexp(v, sh)
            off = np.ldexp(out, -sh) != v
            return np.where(off, np.nextafter(out, np.inf), out)

        out = Coefficients.__new__(Coefficients)
        out.__dict__.update(self.__dict__)
        if isinstance(self.H, np.ndarray):
            out.H = exact(self.H, shift[:, None])
            out.Habs = upward(self.Habs, shift[:, None])
        else:
            H, Ha = self.H.tocoo(), self.Habs.tocoo()
            out.H = sparse.csr_matrix((exact(H.data, shift[H.row]), (H.row, H.col)),
                                      shape=H.shape)
            out.Habs = sparse.csr_matrix((upward(Ha.data, shift[Ha.row]), (Ha.row, Ha.col)),
                                         shape=Ha.shape)
        out.h0 = exact(self.h0, shift)
        out.habs0 = upward(self.habs0, shift)
        out.shifts = self.shifts + shifts.astype(int)
        out._derive()
        return out

    def _derive(self) -> None:
        """Forget ``A``, ``b0`` (the solver's svec) and ``err``, ``err0``: they follow
        from ``H``, ``Habs`` when first read (a feasible point reads none of them)."""
        self._svec = None
        self._err = None

    @property
    def A(self) -> Any:
        """The solver's svec of ``H``: ``w H``."""
        return self._svec_parts()[0]

    @property
    def b0(self) -> np.ndarray:
        """The solver's svec of ``h0``: ``w h0``."""
        return self._svec_parts()[1]

    @property
    def err(self) -> Any:
        """Entrywise bounds of ``|H - H_exact|`` (see the class notes)."""
        return self._err_parts()[0]

    @property
    def err0(self) -> np.ndarray:
        """Entrywise bounds of ``|h0 - h0_exact|``."""
        return self._err_parts()[1]

    def _svec_parts(self) -> tuple[Any, np.ndarray]:
        if self._svec is None:
            if isinstance(self.H, np.ndarray):
                A = self.H * self.w[:, None]
            else:
                A = sparse.csr_matrix(self.H.multiply(self.w[:, None]))
            self._svec = (A, self.h0 * self.w)
        return self._svec

    def _err_parts(self) -> tuple[Any, np.ndarray]:
        if self._err is None:
            g = gamma(self.depth) * ERR_SAFETY
            # + eta on every kept entry: the product Habs g may itself underflow
            if isinstance(self.Habs, np.ndarray):
                err = self.Habs * g + np.where(self.Habs != 0, _ETA, 0.0)
            else:
                err = self.Habs * g
                err.data += _ETA
            self._err = (err, self.habs0 * g + np.where(self.habs0 != 0, _ETA, 0.0))
        return self._err

    def top_eigenvalues(self, x: np.ndarray) -> np.ndarray:
        """Proven upper bounds of the largest eigenvalue of every exact block's symmetric
        part at the decision vector ``x``, shape ``(nblocks,)``
        (:meth:`eigenvalue_bounds`): above the float eigenvalues by the proven rounding
        only (about ``1e-15`` of each block's size), so they read as the largest
        eigenvalues, and the acceptance rule compared with them is a proof."""
        return self.eigenvalue_bounds(x)[1]

    def eigenvalue_bounds(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(top, bound)``: the float largest eigenvalue of every block's symmetric part
        at the decision vector ``x`` (:meth:`blocks_at`), and a proven upper bound of
        the exact block's (:meth:`rounding_at`, ``eigenvalue_upper_bounds``), both
        of shape ``(nblocks,)``."""
        stacks = self.blocks_at(x)
        e = self.rounding_at(x)
        top, mu = np.empty(len(self.sizes)), np.empty(len(self.sizes))
        for (idx, _), (lam, bound) in zip(
                self.groups.values(),
                eigenvalue_upper_bounds(stacks, [e[idx] for idx, _ in self.groups.values()]),
                strict=True):
            top[idx], mu[idx] = lam, bound
        return top, mu

    def given_top_eigenvalues(self, x: np.ndarray) -> np.ndarray:
        """The float largest eigenvalue of every block *as given* at the decision vector
        ``x``, before the normalisation (:meth:`scaled` undone exactly), shape
        ``(nblocks,)``: what a design reports, not what the acceptance rule compares."""
        given = self.scaled(-self.shifts) if self.shifts.any() else self
        top = np.empty(len(self.sizes))
        for (idx, _), S in zip(given.groups.values(), given.blocks_at(x), strict=True):
            top[idx] = float_eigenvalues(S)[:, -1]
        return top

    def blocks_at(self, x: np.ndarray) -> list[np.ndarray]:
        """The symmetric part of every block at the decision vector ``x``, re-evaluated
        with numpy from the coefficients (``H x + h0``: the entries, no float of sqrt 2),
        one ``(k, s, s)`` stack per block size (in the order of ``groups``)."""
        y = np.asarray(self.H @ np.asarray(x, dtype=float)).ravel() + self.h0
        stacks = []
        for s, (idx, rows) in self.groups.items():
            ii, jj, _ = svec_index(s)
            vals = y[rows]
            S = np.empty((len(idx), s, s))
            S[:, ii, jj] = vals
            S[:, jj, ii] = vals
            stacks.append(S)
        return stacks

    def rounding_at(self, x: np.ndarray) -> np.ndarray:
        """A proven bound, per block, of the spectral norm of ``Y - F``: ``Y`` the block at
        ``x`` of :meth:`blocks_at`, ``F`` the exact block on the given floats at ``x``.

        Entrywise ``|Y - F| <= gamma(nx + 1) (|H| |x| + |h0|)`` (the products and sums)
        ``+ err |x| + err0`` (the coefficients' rounding) plus ``eta`` terms
        (underflow); the sum of these bounds over a block's entries bounds the spectral
        norm.
        """
        ax = np.abs(np.asarray(x, dtype=float))
        # |H| <= (ERR_SAFETY + g) Habs + eta (Habs bounds the exact absolute values to
        # ERR_SAFETY, err = g Habs + eta their distance to H), likewise |h0|, so the
        # products' rounding and err |x| + err0 are at most kappa (Habs |x| + habs0)
        # plus eta (2 ||x||_1 + 2); then underflow in H x. Per block, the sum over the
        # whole matrix (weights 1 on the diagonal, 2 off it); the sums' own rounding (at
        # most s^2 terms, then the products) is covered by the last factor
        g = gamma(self.depth) * ERR_SAFETY
        s2 = max(self.sizes) ** 2
        kappa = (gamma(self.nx + 1) * (ERR_SAFETY + g) + g) * (1 + gamma(self.nx + 4)) \
            * (1 + gamma(s2 + 4))
        return kappa * np.add.reduceat(
            self.wt * (np.asarray(self.Habs @ ax).ravel() + self.habs0),
            self.offsets[:-1]) + (2 * float(ax.sum()) + 2 * self.nx + 6) * (2 * s2 * _ETA)

    @classmethod
    def of_method(cls, method: _methods.Method, data: dict, r: int, n: int,
                  m: int) -> Coefficients:
        """The blocks of ``method`` at ``data``, in the order the backend poses them."""
        families = method.blocks(affine_variables(method.variables(r, n, m)), data,
                                 affine_bmat)
        tensors, strict, labels, bounds = [], [], [], []
        for fam, blocks in families.items():
            for label, G in blocks:
                tensors.append(G.c)
                bounds.append((G.a, G.d))
                strict.append(fam in method.strict)
                labels.append(label)
        return cls(tensors, strict, labels, bounds)


def data_entries(value: Any, path: tuple = ()) -> list[tuple[tuple, tuple]]:
    """``(path, shape)`` of every array inside ``value`` (an array, a list or a dict)."""
    if isinstance(value, dict):
        return [e for k in value for e in data_entries(value[k], path + (k,))]
    if isinstance(value, (list, tuple)):
        return [e for i, v in enumerate(value) for e in data_entries(v, path + (i,))]
    return [(path, np.shape(value))]


def data_at(data: Any, path: tuple) -> Any:
    """The array of ``data`` at ``path`` (a path of :func:`data_entries`)."""
    for step in path:
        data = data[step]
    return data


def _replace(data: Any, path: tuple, new: Any) -> Any:
    """A copy of ``data`` (dicts and lists copied along ``path`` only) with ``new`` there."""
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(data, dict):
        out = dict(data)
    else:
        out = list(data)
    out[head] = _replace(data[head], rest, new)
    return out


def fingerprint(value: Any) -> tuple:
    """A hashable key of ``value`` (arrays by shape and float bytes; lists and dicts by
    their entries), for the cache of compiled problems."""
    if isinstance(value, dict):
        return tuple((k, fingerprint(value[k])) for k in sorted(value, key=str))
    if isinstance(value, (list, tuple)):
        return tuple(fingerprint(v) for v in value)
    if value is None:
        return (None,)
    arr = np.asarray(value, dtype=float) + 0.0  # -0.0 and 0.0 are the same constant
    return (arr.shape, arr.tobytes())


class CoefficientMap:
    """The coefficients of a condition as an affine function of its parameter data.

    The blocks of the global conditions are affine in the entries of the data the
    backend keeps as parameters (``A``, ``B``, ``alpha A``, ``alpha B``, ``alpha``,
    ``phi``, the vertex products): the problems are DPP. Their coefficients at new data
    are then one matrix-vector product away: ``c(theta) = c0 + M theta``, ``M`` built by
    evaluating :class:`Coefficients` once per parameter entry. This serves sweeps of
    small problems, where building :class:`Coefficients` by evaluation would cost as much
    as the solve. The map is checked against a direct evaluation when it is built, and it
    serves only data whose other entries (constants, such as the derivative vertices)
    are those it was built with (:meth:`matches`).

    Parameters
    ----------
    method : Method
    data : dict
    parameters : tuple of str
        The names of the data entries that are parameters.
    r, n, m : int
    """

    def __init__(self, method: _methods.Method, data: dict, parameters: tuple[str, ...],
                 r: int, n: int, m: int) -> None:
        self.parameters = tuple(parameters)
        self.fixed = fingerprint({k: v for k, v in data.items() if k not in parameters})
        self.paths = [(name,) + path for name in self.parameters
                      for path, _ in data_entries(data[name])]
        zero = dict(data)
        for path in self.paths:
            zero = _replace(zero, path, np.zeros(np.shape(data_at(data, path))))
        base = Coefficients.of_method(method, zero, r, n, m)
        if base.nrows * base.nx > DENSE_ENTRIES:
            raise ValueError("the coefficient map is built for small problems only")
        self.template = base
        c0, a0 = self._flat(base), self._flat_abs(base)
        cols, acols = [], []
        depth = base.depth
        for path in self.paths:
            value = np.asarray(data_at(data, path), dtype=float)
            for idx in np.ndindex(value.shape):
                unit = np.zeros(value.shape)
                unit[idx] = 1.0
                at_unit = Coefficients.of_method(method, _replace(zero, path, unit), r, n, m)
                depth = max(depth, at_unit.depth)
                cols.append(self._flat(at_unit) - c0)
                acols.append(self._flat_abs(at_unit) - a0)
        self.c0, self.a0 = c0, a0
        self.M = np.stack(cols, axis=1) if cols else np.zeros((c0.size, 0))
        self.Ma = np.stack(acols, axis=1) if acols else np.zeros((a0.size, 0))
        #: roundings of a mapped coefficient: the evaluations', one in forming a column of
        #: ``M``, and at most ``P + 1`` in ``c0 + M theta`` (``P`` parameter entries)
        self.depth = depth + len(cols) + 2
        direct = Coefficients.of_method(method, data, r, n, m)
        if not np.allclose(self._flat(direct), self._flat(self(data, check=False)),
                           rtol=1e-12, atol=1e-12):
            raise ValueError("the blocks are not affine in the parameter data")

    @staticmethod
    def _flat(coef: Coefficients) -> np.ndarray:
        return np.concatenate([np.asarray(coef.H).ravel(), coef.h0])

    @staticmethod
    def _flat_abs(coef: Coefficients) -> np.ndarray:
        return np.concatenate([np.asarray(coef.Habs).ravel(), coef.habs0])

    def matches(self, data: dict) -> bool:
        """Whether ``data`` has the constants the map was built with."""
        return fingerprint({k: v for k, v in data.items()
                             if k not in self.parameters}) == self.fixed

    def __call__(self, data: dict, check: bool = True) -> Coefficients:
        """The coefficients at ``data`` (which must :meth:`matches`)."""
        if check and not self.matches(data):
            raise ValueError("the data's constants differ from the map's")
        theta = np.concatenate([np.ravel(np.asarray(data_at(data, p), dtype=float))
                                for p in self.paths]) if self.paths else np.zeros(0)
        flat = self.c0 + self.M @ theta
        # The rounding of the map: with a(theta) = a0 + Ma |theta| (the absolute-value
        # evaluation is affine in |theta| as the blocks are in theta), every mapped
        # coefficient is within gamma(depth) (a(theta) + a0 ||theta||_1) of its exact value
        # (c0 and each column of M carry their evaluations' rounding, bounded by a0 and
        # a0 + a(e_p); the sum its own), and twice that covers the columns' differences.
        aflat = 2.0 * (self.a0 + self.Ma @ np.abs(theta)
                       + self.a0 * float(np.abs(theta).sum()))
        return self.template.with_values(flat, aflat, self.depth)
