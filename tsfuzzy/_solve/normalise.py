"""Every block scaled by powers of two before the solve and in the checks (private).

A block ``F(x) < 0`` (or ``<= 0``) has the same solutions as ``c D F(x) D`` for any
``c > 0`` and any nonsingular diagonal ``D``. With ``c`` and the entries of ``D`` powers
of two the scaling is exact in floating point (as long as no entry leaves the normal
range), so the problem that reaches Clarabel is normalised block by block:

1. the block is divided by ``2**e1``, ``e1`` the binary exponent of its largest
   coefficient (``frexp``: the largest then lies in ``[1/2, 1)``);
2. a diagonal congruence ``D = diag(2**-a_i)`` equilibrates its rows: ``a_i`` is half
   the binary exponent of row ``i``'s largest coefficient, rounded down (one step of
   Ruiz's symmetric equilibration, in powers of two), so that a block such as
   ``[X, M'; M, mu^2 s I]`` with ``mu^2 = 4e6`` does not hide the margin of ``X`` behind
   the size of its corner;
3. the result is divided by ``2**e2``, the binary exponent of its largest coefficient.

Entry ``(i, j)`` of the block is thus divided by ``2**sh_ij``, ``sh_ij = e1 + a_i + a_j +
e2``. Steps 2 and 3 read the block after step 1, whose numbers do not change when the
block is multiplied by ``2**j``: the normalised block, hence the solver's answer and every
verdict, is bit for bit the same for any such scaling of one block, of all the data, or
(the quadratic PDC) of a model's ``A`` and ``B``. It also gives the acceptance margin one
meaning on every model: ``MARGIN_TOL`` is relative to the normalised blocks. A block
whose congruence would make a nonzero coefficient subnormal is only divided by ``2**e1``
(capped so that its smallest nonzero coefficient stays normal).

The shifts are computed from the rows Clarabel is given (per ``svec`` row, every column
but that of ``t``, and the constant), and applied to them: the bounded form
``F_k(x) <= t I`` becomes ``G_k(x) <= t I`` with ``G_k`` normalised, ``t``'s column
untouched. The multipliers Clarabel returns are those of the normalised blocks, which the
checks read with the normalised coefficients (``Coefficients.scaled``). ``problem.solve``
(the cvxpy path, any solver) poses the same problem as ``F_k(x) <= t W_k`` with the
diagonal ``W_k = diag(2**(e1 + e2 + 2 a_i))`` as a parameter. Theorem 3's log det form
is solved as given (no shifts).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from scipy import sparse

from .._coefficients import shift_matrices, svec_index

__all__ = [
    "RowLayout",
    "block_diagonal_scales",
    "coefficient_shifts",
    "normalise_rows",
    "svec_shifts",
    "to_normalised",
]

#: The binary exponent of the smallest normal double (``2**-1022 = 0.5 * 2**-1021``),
#: less two bits to spare (the entries without the svec weight sqrt 2 stay normal too).
_MIN_EXP = -1021 + 2


def _svec_rc(s: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of ``svec`` (upper triangle by columns), as Clarabel orders it."""
    ii, jj, _ = svec_index(s)
    return ii, jj


def _frexp_exp(v: np.ndarray) -> np.ndarray:
    return np.frexp(v)[1].astype(int)


def svec_shifts(row_max: np.ndarray, row_min: np.ndarray, sizes: list[int]) -> np.ndarray:
    """The shift ``sh`` of every ``svec`` row of blocks of ``sizes`` (module notes).

    Parameters
    ----------
    row_max, row_min : (N,) ndarray
        Per row, the largest absolute coefficient and the smallest nonzero one (``inf``
        on an all-zero row).
    sizes : list of int
        The blocks' dimensions; block ``k`` holds ``s_k (s_k + 1) / 2`` rows.

    Returns
    -------
    (N,) ndarray of int
        Entry ``(i, j)`` of each block is divided by ``2**sh``.
    """
    out = np.zeros(row_max.size, dtype=int)
    for s, rows in _size_groups(tuple(sizes)):  # every block of one size at once
        out[rows] = _block_shifts(row_max[rows], row_min[rows], s)
    return out


@functools.lru_cache(maxsize=256)
def _size_groups(sizes: tuple[int, ...]) -> tuple[tuple[int, np.ndarray], ...]:
    """Per block size ``s``, the ``(k, s (s + 1) / 2)`` row indices of its ``k`` blocks."""
    d = np.array([s * (s + 1) // 2 for s in sizes], dtype=int)
    offsets = np.concatenate([[0], np.cumsum(d)])
    out = []
    for s in sorted(set(sizes)):
        idx = np.flatnonzero(np.array(sizes) == s)
        rows = offsets[idx][:, None] + np.arange(s * (s + 1) // 2)
        rows.setflags(write=False)
        out.append((s, rows))
    return tuple(out)


def _block_shifts(big: np.ndarray, small: np.ndarray, s: int) -> np.ndarray:
    """The shifts of ``k`` blocks of size ``s`` at once: ``big``, ``small`` of shape
    ``(k, s (s + 1) / 2)`` (module notes; the steps of the single block, row-wise)."""
    top = big.max(axis=1)
    nz = np.isfinite(small) & (small > 0)
    e_small_all = np.where(nz, _frexp_exp(np.where(nz, small, 1.0)), np.iinfo(np.int32).max)
    e_small = np.where(nz.any(axis=1), e_small_all.min(axis=1), 0)
    e1 = _frexp_exp(np.where(top > 0, top, 1.0))
    e1 = np.where(nz.any(axis=1), np.minimum(e1, e_small - _MIN_EXP), e1)
    ii, jj = _svec_rc(s)
    rel = np.ldexp(big, -e1[:, None])  # step 1 (exact: no entry leaves the normal range)
    rowmax = np.zeros((big.shape[0], s))
    for i in range(s):  # the largest entry of each matrix row (row i: entries i, j)
        rowmax[:, i] = rel[:, (ii == i) | (jj == i)].max(axis=1)
    a = np.where(rowmax > 0,
                 np.floor_divide(_frexp_exp(np.where(rowmax > 0, rowmax, 1.0)), 2), 0)
    sh = e1[:, None] + a[:, ii] + a[:, jj]
    after = np.ldexp(big, -sh)
    e2 = _frexp_exp(np.where(top > 0, after.max(axis=1), 1.0))
    sh = sh + e2[:, None]
    # keep every nonzero coefficient normal, or fall back to step 1 alone
    low = np.where(nz, e_small_all - sh, np.iinfo(np.int32).max).min(axis=1) < _MIN_EXP
    sh = np.where(low[:, None], e1[:, None], sh)
    return np.where((top > 0)[:, None], sh, 0).astype(int)


def _abs_extremes(M: Any, b: np.ndarray, skip_col: int | None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``M`` (but column ``skip_col``) and ``b``: the largest absolute entry
    and the smallest nonzero one (``inf`` if none)."""
    M = sparse.csc_matrix(M, copy=True)
    if skip_col is not None:
        M.data[M.indptr[skip_col]:M.indptr[skip_col + 1]] = 0.0
    M = M.tocsr()
    M.eliminate_zeros()
    absd = np.abs(M.data)
    n = M.shape[0]
    row_of = np.repeat(np.arange(n), np.diff(M.indptr))
    big = np.zeros(n)
    np.maximum.at(big, row_of, absd)
    small = np.full(n, np.inf)
    np.minimum.at(small, row_of, absd)
    bb = np.abs(np.asarray(b, dtype=float))
    return np.maximum(big, bb), np.minimum(small, np.where(bb > 0, bb, np.inf))


class RowLayout:
    """The rows of a fixed sparsity pattern of Clarabel's ``A`` (CSC), for
    :meth:`RowLayout.shifts` at every solve of one compiled problem: the entries of the
    blocks' rows (but column ``skip_col``) sorted by row once, so that each solve's
    extremes are two ``reduceat`` calls."""

    def __init__(self, A: Any, start: int, sizes: list[int], skip_col: int | None) -> None:
        A = sparse.csc_matrix(A)
        self.start, self.sizes = start, list(sizes)
        self.total = sum(s * (s + 1) // 2 for s in sizes)
        rows = A.indices.astype(int)
        keep = (rows >= start) & (rows < start + self.total)
        if skip_col is not None:
            keep[A.indptr[skip_col]:A.indptr[skip_col + 1]] = False
        pos = np.flatnonzero(keep)
        order = np.argsort(rows[pos], kind="stable")
        self.perm = pos[order]
        r = rows[self.perm] - start
        self.present, self.starts = np.unique(r, return_index=True)
        self.nnz = A.nnz

    def shifts(self, data: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The shifts at the nonzero values ``data`` (in the pattern's order) and ``b``."""
        if data.size != self.nnz:
            raise ValueError("the data do not have the layout's pattern")
        big = np.zeros(self.total)
        small = np.full(self.total, np.inf)
        if self.perm.size:
            vals = np.abs(data[self.perm])
            big[self.present] = np.maximum.reduceat(vals, self.starts)
            small[self.present] = np.minimum.reduceat(np.where(vals > 0, vals, np.inf),
                                                      self.starts)
        bb = np.abs(np.asarray(b[self.start:self.start + self.total], dtype=float))
        big = np.maximum(big, bb)
        small = np.minimum(small, np.where(bb > 0, bb, np.inf))
        return svec_shifts(big, small, self.sizes)


def coefficient_shifts(coef: Any) -> np.ndarray:
    """The shifts of every row of ``coef`` (a ``Coefficients``), read from the rows
    Clarabel is given (``coef.A``, ``coef.b0``: the svec, as :class:`RowLayout` reads the
    fast path's data), so that every path normalises a block alike."""
    M = coef.A if sparse.issparse(coef.A) else sparse.csr_matrix(coef.A)
    big, small = _abs_extremes(M, coef.b0, None)
    return svec_shifts(big, small, coef.sizes)


def normalise_rows(A: Any, b: np.ndarray, start: int, shifts: np.ndarray,
                   skip_col: int | None) -> tuple[Any, np.ndarray]:
    """``(A', b')``: the ``svec`` rows from ``start`` on divided by ``2**shifts``, except
    in column ``skip_col`` (``t``); exact (:func:`svec_shifts` keeps every entry
    normal)."""
    shifts = np.asarray(shifts, dtype=int)
    if not shifts.any():
        return A, b
    sh = np.zeros(A.shape[0], dtype=int)
    sh[start:start + shifts.size] = shifts
    A2 = sparse.csc_matrix(A, copy=True)
    keep = A2.data.copy()
    A2.data = np.ldexp(A2.data, -sh[A2.indices])
    if skip_col is not None:
        lo, hi = A2.indptr[skip_col], A2.indptr[skip_col + 1]
        A2.data[lo:hi] = keep[lo:hi]
    return A2, np.ldexp(np.asarray(b, dtype=float), -sh)


def block_diagonal_scales(shifts: np.ndarray, sizes: list[int]) -> list[np.ndarray]:
    """Per block, the diagonal ``2**(e1 + e2 + 2 a_i)`` of ``W_k`` (the cvxpy path's
    ``F_k(x) <= t W_k``): the inverse of the diagonal entries' scaling."""
    out, at = [], 0
    for s in sizes:
        d = s * (s + 1) // 2
        ii, jj = _svec_rc(s)
        diag = shifts[at:at + d][ii == jj]
        out.append(np.ldexp(1.0, diag))
        at += d
    return out


def to_normalised(multipliers: list[np.ndarray], shifts: np.ndarray,
                  sizes: list[int]) -> list[np.ndarray]:
    """The multipliers of the normalised blocks from those ``Z_k`` of the blocks as
    given (or of the cvxpy path's ``F_k <= t W_k``): entry ``(i, j)`` times
    ``2**sh_ij`` (``<Z, F> = <Z', G>`` for ``G_ij = F_ij / 2**sh_ij``), exact."""
    return [np.ldexp(np.asarray(Z, dtype=float), S)
            for Z, S in zip(multipliers, shift_matrices(shifts, sizes), strict=True)]
