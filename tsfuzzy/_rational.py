"""The exact rational Farkas certificate (private; python-flint, no solver imported).

Where the floating-point exact certificates of ``tsfuzzy._certify`` fail (typically
because the coefficient map is singular, or nearly so: more decision coordinates than
multiplier entries, or dependent equations that no algebra of ours names), exact
arithmetic is tried:

1. The coefficients must be the system's exactly (``Coefficients.exact``: tensors given
   as the system, as ``certify_lmis`` has cvxpy's floats, whose symmetric part needs no
   rounding, and their exact power-of-two normalisation). Every float is a rational; each equation ``sum_k <Z_k, F_kj> = 0``
   (one per decision coordinate ``j``, with the exact weights 1 and 2) is scaled by a
   power of two to integers, exactly.
2. FLINT's exact null space of that integer matrix (``fmpz_mat.nullspace``) spans every
   exact solution: its rank is exact, so no singular value is ever declared zero.
3. The solver's multipliers are moved onto that null space by least squares in floating
   point (a suggestion only); the move's coefficients are floats, hence rationals, so the
   moved multipliers ``Z*_k`` are an exact rational solution of the equations.
4. Each ``Z*_k`` is proven positive semidefinite by an exact symmetric elimination in
   rationals (a zero pivot must have a zero row), at least one block that must hold
   strictly has ``Z*_k != 0``, and ``sum_k <Z*_k, F_k0> >= 0`` is evaluated exactly.

Then the Farkas argument of ``tsfuzzy._certify`` proves that no decision variables
satisfy the blocks, resting on nothing beyond exact arithmetic on the given floats (the
float least squares only chooses the point). Sizes are capped (:data:`EXACT_ENTRIES`):
the exact path is a fallback where floats cannot decide, not the first attempt. It can
fail (the moved multipliers need not be semidefinite); the verdict then rests on the
bounded certificate, or is undecided. The equations of ``redundant`` coordinates
(``tsfuzzy._certify.exact_dependencies``) are left out as in the float certificate; only
designs have such coordinates, and their coefficients are never exact here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import sparse

from ._coefficients import Coefficients, svec_index

#: The exact path runs only on systems with at most this many coefficients (equations
#: times multiplier entries); larger ones stay with the floating-point certificates.
EXACT_ENTRIES = 60_000


def _integer_rows(M: np.ndarray) -> list[int]:
    """The rows of a float matrix, each scaled by a power of two to integers (exactly),
    as one flat list of Python integers."""
    mant, expo = np.frexp(M)  # M = mant 2^expo, 0.5 <= |mant| < 1 (or 0)
    ints = (mant * 2.0 ** 53).astype(np.int64)  # exact: 53 significant bits
    expo = expo.astype(np.int64) - 53
    out: list[int] = []
    for j in range(M.shape[0]):
        nz = ints[j] != 0
        low = int(expo[j][nz].min()) if nz.any() else 0
        out.extend(int(i) << int(e - low) if i else 0
                   for i, e in zip(ints[j].tolist(), expo[j].tolist(), strict=True))
    return out


def positive_semidefinite(Z: list[list[Any]]) -> bool:
    """Whether a symmetric matrix of exact rationals (its upper triangle, rows of
    ``fmpq``) is positive semidefinite: symmetric elimination with diagonal pivots, where
    a negative pivot refutes it and a zero pivot needs a zero row. The entries are
    overwritten."""
    s = len(Z)
    for p in range(s):
        piv = Z[p][p]
        if piv < 0:
            return False
        if piv == 0:
            if any(Z[p][q] != 0 for q in range(p + 1, s)):
                return False
            continue
        for i in range(p + 1, s):
            f = Z[p][i] / piv
            if f != 0:
                for j in range(i, s):
                    Z[i][j] -= f * Z[p][j]
    return True


def rational_farkas(coef: Coefficients, zh: np.ndarray, cols: np.ndarray
                    ) -> tuple[bool, dict, str]:
    """The exact rational certificate (see the module notes) from the multiplier entries
    ``zh`` (``(N,)``, the upper-triangle entries of every block's multiplier, in the rows
    of ``coef``), on the equations of the decision coordinates ``cols``.

    Returns
    -------
    (bool, dict, str)
        Whether it is proven; the certificate's numbers (``multipliers`` as floats
        normalised to total trace 1, a rounding of the exact ones for display;
        ``dependencies``: the directions of the coordinates ``cols`` that change no
        block, ``cols.size`` less the exact rank; ``constant``, a float lower bound of
        the exact constant term); and why not, if not.
    """
    if not coef.exact:
        return False, {}, ("the exact path needs the blocks' coefficients exactly, and "
                           "these were formed with rounding")
    if cols.size * coef.nrows > EXACT_ENTRIES:
        return False, {}, (f"the exact path is capped at {EXACT_ENTRIES} coefficients "
                           f"({cols.size} equations x {coef.nrows} multiplier entries)")
    try:
        import flint
    except ImportError:  # pragma: no cover - python-flint is a dependency
        return False, {}, "the exact path needs python-flint, which is not installed"
    H = coef.H[:, cols]
    H = H.toarray() if sparse.issparse(H) else np.asarray(H)
    M = (H * coef.wt[:, None]).T  # (equations, entries): exact, the weights are 1 and 2
    if cols.size:
        basis, dim = flint.fmpz_mat(M.shape[0], M.shape[1], _integer_rows(M)).nullspace()
    else:
        basis, dim = flint.fmpz_mat(coef.nrows, coef.nrows,
                                    [int(i == j) for i in range(coef.nrows)
                                     for j in range(coef.nrows)]), coef.nrows
    if dim == 0:
        return False, {}, ("the exact equations of a Farkas certificate have only the "
                           "zero solution")
    X = [[int(basis[i, j]) for j in range(dim)] for i in range(coef.nrows)]
    # float columns for the least squares, each scaled by a power of two (no overflow)
    bits = [max(max(abs(X[i][j]) for i in range(coef.nrows)).bit_length(), 1)
            for j in range(dim)]
    Bf = np.array([[np.ldexp(float(X[i][j] >> max(bits[j] - 60, 0)),
                             max(bits[j] - 60, 0) - bits[j]) for j in range(dim)]
                   for i in range(coef.nrows)])
    c = np.linalg.lstsq(Bf, zh, rcond=None)[0]
    # z* = sum_j c_j 2^-bits_j X_j in exact rationals (the floats c_j are rationals)
    coeffs = [flint.fmpq(*float(cj).as_integer_ratio()) / flint.fmpq(2) ** bits[j]
              for j, cj in enumerate(c)]
    z = [sum((coeffs[j] * X[i][j] for j in range(dim) if X[i][j]), flint.fmpq(0))
         for i in range(coef.nrows)]
    # the exact rank of the equations is entries - dim: the coordinate directions that
    # change no block are the rest of cols
    numbers: dict[str, Any] = {"dependencies": int(cols.size - (coef.nrows - dim))}
    nonzero_strict = False
    mults: list[Any] = [None] * len(coef.sizes)
    for s, (idx, rows) in coef.groups.items():
        ii, jj, _ = svec_index(s)
        for k, rk in zip(idx, rows, strict=True):
            Z = [[flint.fmpq(0)] * s for _ in range(s)]
            for t, (a, b) in enumerate(zip(ii, jj, strict=True)):
                Z[min(a, b)][max(a, b)] = z[rk[t]]
            diag = [Z[a][a] for a in range(s)]
            F = np.zeros((s, s))
            for t, (a, b) in enumerate(zip(ii, jj, strict=True)):
                F[a, b] = F[b, a] = float(z[rk[t]])  # for display only
            mults[k] = F
            if not positive_semidefinite(Z):
                return False, numbers, (f"the exact multiplier of block "
                                        f"{coef.labels[k]} is not positive semidefinite")
            nonzero_strict = nonzero_strict or (bool(coef.strict[k])
                                                and any(d > 0 for d in diag))
    if not nonzero_strict:
        return False, numbers, "every exact multiplier of a strict block is zero"
    if bool(coef.habs0.any()):
        c0 = sum((z[i] * int(coef.wt[i]) * flint.fmpq(*float(coef.h0[i]).as_integer_ratio())
                  for i in range(coef.nrows) if coef.h0[i] != 0), flint.fmpq(0))
        # a float below the exact value (round to nearest, then one step down; c0 >= 0)
        numbers["constant"] = max(math.nextafter(float(c0), -math.inf), 0.0)
        if c0 < 0:
            return False, numbers, "the exact constant term is negative"
    total = sum(float(np.trace(Z)) for Z in mults)
    numbers["multipliers"] = tuple(zip(coef.labels, [Z / total for Z in mults],
                                       strict=True))
    return True, numbers, ""
