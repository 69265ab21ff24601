"""The exact polytope of membership-function derivatives (eq-exact-poly).

Because ``sum_i h_i = 1`` at every instant, ``sum_i hdot_i = 0``. With bounds
``lower_i <= hdot_i <= upper_i`` the derivatives lie in

    D_p = {v in R^r : lower <= v <= upper, sum(v) = 0},

the intersection of a box with a hyperplane (Geromel et al. 2006; Chesi et al. 2007).
A vertex of this (r-1)-dimensional polytope has r-1 linearly independent active
constraints besides the hyperplane, i.e. at least r-1 coordinates at one of their
bounds; the remaining coordinate is fixed by the zero sum and must lie inside its own
interval. :func:`derivative_vertices` enumerates exactly these points.

:func:`box_vertices` gives the corners of the box alone (the plane left out), the
``2^r`` points at which Jadbabaie (1999) posed the conditions: a superset of ``D_p``, so
conditions posed there are more conservative.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike

from ._validation import bound_vector, integer, real_array

__all__ = ["box_vertices", "derivative_vertices", "symmetric_vertex_count"]


def _rule_count(lower: np.ndarray, upper: np.ndarray) -> int:
    sizes = {a.size for a in (lower, upper) if a.ndim == 1}
    if any(a.ndim > 1 for a in (lower, upper)):
        raise ValueError("lower and upper must be scalars or 1-D arrays of length r")
    if len(sizes) > 1:
        raise ValueError(f"lower and upper have different lengths: {lower.shape} and "
                         f"{upper.shape}")
    if not sizes:
        raise ValueError("the number of rules r cannot be inferred when lower and upper are "
                         "both scalars; give r=")
    return sizes.pop()


def _checked_bounds(lower: ArrayLike, upper: ArrayLike,
                    r: int | None) -> tuple[np.ndarray, np.ndarray, int]:
    """``lower`` and ``upper`` as float vectors of length ``r``, with ``lower <= upper``."""
    lo = real_array("lower", lower)
    up = real_array("upper", upper)
    if r is None:
        r = _rule_count(lo, up)
    else:
        r = integer("r", r, minimum=1)
    lo = bound_vector("lower", lo, r)
    up = bound_vector("upper", up, r)
    if np.any(lo > up):
        bad = np.flatnonzero(lo > up)
        raise ValueError(f"lower > upper for rules {bad.tolist()}: lower={lo[bad]}, "
                         f"upper={up[bad]}")
    return lo, up, r


def derivative_vertices(lower: ArrayLike, upper: ArrayLike, r: int | None = None) -> np.ndarray:
    """Vertices of ``D_p = {v : lower <= v <= upper, sum(v) = 0}``.

    Parameters
    ----------
    lower, upper : float or (r,) array_like
        Bounds on each ``hdot_i``. Scalars broadcast to every rule.
    r : int, optional
        Number of rules; required only when ``lower`` and ``upper`` are both scalars.

    Returns
    -------
    (p, r) ndarray
        The ``p`` distinct vertices, one per row, sorted lexicographically (so the order
        is deterministic). A coordinate computed from the zero sum that lands within
        ``1e-12`` (relative) of a bound is snapped to that bound, so degenerate vertices
        are not duplicated.

    Raises
    ------
    ValueError
        If a bound is NaN or infinite, ``lower > upper`` somewhere, or the polytope is
        empty (``sum(lower) > 0`` or ``sum(upper) < 0``).

    Notes
    -----
    For each free coordinate ``k`` and each of the ``2^(r-1)`` lower/upper patterns of
    the others, ``v_k = -sum_{i != k} v_i`` is kept if ``lower_k <= v_k <= upper_k``.
    This is vectorised: ``r 2^(r-1)`` candidates, 24,576 for ``r = 12``, enumerated in
    about 25 ms on a 2-core machine (``benchmarks/vertices.py``); results are cached on
    the bounds, so repeated designs with the same bounds do not enumerate again. For symmetric bounds ``|v_i| <= phi`` there are
    ``C(r, r/2)`` vertices for even ``r`` and ``r C(r-1, (r-1)/2)`` for odd ``r``
    (:func:`symmetric_vertex_count`), against ``2^r`` corners of the box: fewer for
    even ``r``, but more for odd ``r >= 7`` (140 against 128 for ``r = 7``).

    References
    ----------
    eq-rectangle, eq-plane and eq-exact-poly of chapter 2, and eq-vertex-h for the
    matrix whose columns are these vertices.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.derivative_vertices(-1.0, 1.0, r=3)
    array([[-1.,  0.,  1.],
           [-1.,  1.,  0.],
           [ 0., -1.,  1.],
           [ 0.,  1., -1.],
           [ 1., -1.,  0.],
           [ 1.,  0., -1.]])
    """
    lo, up, r = _checked_bounds(lower, upper, r)
    if lo.sum() > 0 or up.sum() < 0:
        raise ValueError("the derivative polytope is empty: the bounds must allow "
                         f"sum(hdot) = 0, but sum(lower) = {lo.sum():.6g} and "
                         f"sum(upper) = {up.sum():.6g}")
    verts = _vertices(lo.tobytes(), up.tobytes(), r).copy()
    return verts


def box_vertices(lower: ArrayLike, upper: ArrayLike, r: int | None = None) -> np.ndarray:
    """Corners of the box ``B = {v : lower <= v <= upper}``, without the plane ``sum(v) = 0``.

    The box of eq-rectangle alone is what Jadbabaie (1999) used: conditions affine in
    ``hdot`` posed at its ``2^r`` corners hold on the whole box, hence on
    ``D_p = B cap {sum(v) = 0}`` too, but they must also hold at derivative vectors that
    do not add up to zero, which no membership functions produce. They are therefore
    sufficient for, and at least as conservative as, the same conditions at the vertices
    of :func:`derivative_vertices`.

    Parameters
    ----------
    lower, upper : float or (r,) array_like
        Bounds on each ``hdot_i``. Scalars broadcast to every rule.
    r : int, optional
        Number of rules; required only when ``lower`` and ``upper`` are both scalars.

    Returns
    -------
    (2^r, r) ndarray
        One corner per row, ``v_i`` in ``{lower_i, upper_i}``, sorted lexicographically.
        A rule with ``lower_i == upper_i`` has one value, so with ``k`` such rules the
        ``2^(r - k)`` distinct corners are returned.

    Raises
    ------
    ValueError
        If a bound is NaN or infinite or ``lower > upper`` somewhere. (An empty ``D_p``
        is not an error here: the box does not know the plane.)

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.polytope.box_vertices(-1.0, 1.0, r=2)
    array([[-1., -1.],
           [-1.,  1.],
           [ 1., -1.],
           [ 1.,  1.]])
    >>> tsf.polytope.box_vertices(-1.0, 1.0, r=5).shape
    (32, 5)
    """
    lo, up, r = _checked_bounds(lower, upper, r)
    bits = ((np.arange(2**r)[:, None] >> np.arange(r)[::-1]) & 1).astype(bool)
    corners = np.where(bits, up, lo)
    return np.unique(corners, axis=0) + 0.0  # sorted, no duplicates, no negative zeros


@functools.lru_cache(maxsize=256)
def _vertices(lo_bytes: bytes, up_bytes: bytes, r: int) -> np.ndarray:
    """The enumeration behind :func:`derivative_vertices`, cached on the bounds."""
    lo = np.frombuffer(lo_bytes)
    up = np.frombuffer(up_bytes)
    if r == 1:
        return np.zeros((1, 1))
    scale = max(1.0, float(np.max(np.abs(np.concatenate([lo, up])))))
    tol = 1e-12 * scale * r
    # All 2^(r-1) patterns of r-1 bits, as a (2^(r-1), r-1) boolean array.
    bits = (np.arange(2 ** (r - 1))[:, None] >> np.arange(r - 1)[::-1]) & 1
    bits = bits.astype(bool)
    rows = []
    for k in range(r):
        others = np.delete(np.arange(r), k)
        fixed = np.where(bits, up[others], lo[others])
        vk = -fixed.sum(axis=1)
        vk = np.where(np.abs(vk - lo[k]) <= tol, lo[k], vk)
        vk = np.where(np.abs(vk - up[k]) <= tol, up[k], vk)
        keep = (vk >= lo[k]) & (vk <= up[k])
        cand = np.empty((int(keep.sum()), r))
        cand[:, others] = fixed[keep]
        cand[:, k] = vk[keep]
        rows.append(cand)
    verts = np.unique(np.concatenate(rows, axis=0), axis=0) + 0.0  # no negative zeros
    verts.setflags(write=False)
    return verts


def symmetric_vertex_count(r: int) -> int:
    """Number of vertices of ``D_p`` for symmetric bounds ``|v_i| <= phi``, ``phi > 0``.

    With an even ``r``, each vertex has half its coordinates at ``+phi`` and half at
    ``-phi``; with an odd ``r``, one coordinate is 0 and the others split evenly.

    Parameters
    ----------
    r : int
        Number of rules, ``r >= 1``.

    Returns
    -------
    int

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> [tsf.symmetric_vertex_count(r) for r in (2, 3, 4, 7)]
    [2, 6, 6, 140]
    >>> tsf.symmetric_vertex_count(4) == len(tsf.derivative_vertices(-1.0, 1.0, r=4))
    True
    """
    from math import comb

    r = integer("r", r, minimum=1)
    if r == 1:
        return 1
    if r % 2 == 0:
        return comb(r, r // 2)
    return r * comb(r - 1, (r - 1) // 2)
