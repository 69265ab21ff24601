"""Membership gradients on a region: checks of ``grad h`` and of its hull ``zeta``.

The model's ``gradients`` (``grad h_v(x)``, written by hand or derived) are checked
against central differences of its memberships (:func:`check_gradient`), and the rows
``zeta`` that Theorem 3 takes as the vertices of a polytope containing every ``grad h_v``
on the region are checked on a grid of it (:func:`check_zeta`). Both are samples: they
find a wrong gradient or a too-small ``zeta``, and prove neither right.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import nnls

from . import _boxes, _validation
from .models import TSModel, check_model

__all__ = ["GRADIENT_RTOL", "ZETA_RTOL", "check_gradient", "check_zeta"]

#: Relative tolerance of :func:`check_gradient`: the largest entry of
#: ``|grad h - FD|`` may be at most this times ``1 + max |grad h|`` on the sample.
GRADIENT_RTOL = 1e-5

#: Relative tolerance of :func:`check_zeta` on the distance of ``grad h_v`` to the
#: convex hull of ``zeta[v]`` (times ``1 + |grad h_v|``).
ZETA_RTOL = 1e-8


def check_gradient(model: TSModel, region: ArrayLike, *, resolution: int | None = None,
                   rtol: float = GRADIENT_RTOL) -> float:
    """Check the model's membership gradients against finite differences on a box.

    At every node of a grid over the box, ``model.gradients(x)`` is compared with central
    differences of the membership functions (step ``1e-6`` times the box's width in
    each coordinate; the grid is pulled inside the box by two steps, so that no
    difference reaches outside it).

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    region : (n,) or (2, n) array_like
        Half-widths ``xbar`` of the box ``|x_k| <= xbar_k``, or its rows ``[lo, hi]``.
    resolution : int, optional
        Grid nodes per axis (default: an odd number, about 500 nodes in all, at least 3 per
        axis).
    rtol : float, optional
        The largest entry of ``|grad h - FD|`` may be at most ``rtol (1 + max |grad h|)``.

    Returns
    -------
    float
        The largest error found.

    Raises
    ------
    ValueError
        If the model has no memberships or gradients, the box is empty, or some error
        exceeds the tolerance: the message names the worst point, the rule, the error
        and both values.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> bool(tsf.gradients.check_gradient(ex.model, ex.xbar) < 1e-8)
    True
    >>> wrong = tsf.TSModel(ex.model.A, ex.model.B, membership=ex.model.memberships,
    ...                     gradient=lambda x: -3 * ex.model.gradients(x))
    >>> tsf.gradients.check_gradient(wrong, ex.xbar)
    Traceback (most recent call last):
    ...
    ValueError: model: the gradient of h_1 disagrees with finite differences of the memberships ...
    """
    model = check_model(model)
    if not (model.has_membership and model.has_gradient):
        raise ValueError("model: check_gradient needs membership functions and gradients")
    rtol = _validation.positive_scalar("rtol", rtol)
    lo, hi = _boxes.box(region, model.n)
    step = 1e-6 * (hi - lo)
    X = _boxes.grid(lo + 2 * step, hi - 2 * step, resolution)
    G = model.gradients_many(X)                                       # (N, r, n)
    FD = np.empty_like(G)
    for k in range(model.n):
        e = np.zeros(model.n)
        e[k] = step[k]
        FD[:, :, k] = (model.memberships_many(X + e)
                       - model.memberships_many(X - e)) / (2 * step[k])
    err = np.abs(G - FD)
    excesses = err.max(axis=(1, 2)) / (1.0 + np.abs(G).max(axis=(1, 2)))
    i = int(np.argmax(np.where(np.isnan(excesses), np.inf, excesses)))
    v = int(np.unravel_index(err[i].argmax(), err[i].shape)[0])
    excess, x, g, fd = float(excesses[i]), X[i], G[i, v], FD[i, v]
    if not np.isfinite(excess) or excess > rtol:
        raise ValueError(
            f"model: the gradient of h_{v + 1} disagrees with finite differences of the "
            f"memberships at x = {np.array2string(x, precision=6)}: gradient(x) gives "
            f"{np.array2string(g, precision=6)}, the differences "
            f"{np.array2string(fd, precision=6)} (error {excess:.3g} relative to "
            f"1 + |grad h|, tolerance {rtol:g})")
    return float(excess)


def _hull_distance(Z: np.ndarray, g: np.ndarray) -> float:
    """Distance (to rounding) from ``g`` to the convex hull of the rows of ``Z``."""
    if Z.shape[0] == 1:
        return float(np.linalg.norm(g - Z[0]))
    w = 1e3 * (1.0 + np.abs(Z).max() + np.abs(g).max())
    M = np.vstack([Z.T, w * np.ones(Z.shape[0])])
    lam, _ = nnls(M, np.concatenate([g, [w]]))
    if lam.sum() <= 0:
        return float(np.min(np.linalg.norm(Z - g, axis=1)))
    return float(np.linalg.norm(Z.T @ (lam / lam.sum()) - g))


def check_zeta(model: TSModel, zeta: Sequence[ArrayLike], region: ArrayLike, *,
               resolution: int | None = None, rtol: float = ZETA_RTOL) -> float:
    """Check that ``conv(zeta[v])`` holds ``grad h_v(x)`` on a sample of the box.

    Theorem 3 needs every gradient of ``h_v`` on the box inside the convex hull of the
    rows ``zeta[v]`` (its Q and X blocks are posed at those rows). At every node of a
    grid over the box the distance of ``grad h_v(x)`` to that hull is computed (a
    non-negative least-squares problem); a sample cannot prove the inclusion, but it
    catches a ``zeta`` that is too small.

    Parameters
    ----------
    model : TSModel
        With gradients.
    zeta : list of r (s_v, n) array_like
        The rows of Theorem 3.
    region : (n,) or (2, n) array_like
        Half-widths ``xbar`` of the box, or its rows ``[lo, hi]``.
    resolution : int, optional
        Grid nodes per axis (default: an odd number, about 500 nodes in all, at least 3 per
        axis).
    rtol : float, optional
        Accepted distance, relative to ``1 + |grad h_v(x)|``.

    Returns
    -------
    float
        The largest relative distance found (0 when every sampled gradient is inside).

    Raises
    ------
    ValueError
        If some sampled gradient lies outside its hull: the message names the rule, the
        worst point, the gradient there and its distance to the hull.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> tsf.gradients.check_zeta(ex.model, ex.zeta, ex.xbar)
    0.0
    >>> tsf.gradients.check_zeta(ex.model, [0.2 * z for z in ex.zeta], ex.xbar)
    Traceback (most recent call last):
    ...
    ValueError: zeta[0] does not hold the gradient of h_1 on the box: at x = ...
    """
    model = check_model(model)
    if not model.has_gradient:
        raise ValueError("model: check_zeta needs the membership gradients (gradient=)")
    zeta = _validation.gradient_vertices(zeta, model.r, model.n)
    rtol = _validation.positive_scalar("rtol", rtol)
    lo, hi = _boxes.box(region, model.n)
    X = _boxes.grid(lo, hi, resolution)
    # rows that are the corners of their bounding box: the hull is that box
    boxes = []
    for Z in zeta:
        lo_z, hi_z = Z.min(axis=0), Z.max(axis=0)
        corners = np.unique(_boxes.corners(lo_z, hi_z), axis=0)
        boxes.append((lo_z, hi_z) if np.array_equal(corners, np.unique(Z, axis=0))
                     else None)
    worst = (0.0, None, None, None, 0.0)
    for x in X:
        G = model.gradients(x)
        for v, Z in enumerate(zeta):
            if boxes[v] is not None:
                d = float(np.linalg.norm(np.maximum(boxes[v][0] - G[v], 0.0)
                                         + np.maximum(G[v] - boxes[v][1], 0.0)))
            else:
                d = _hull_distance(Z, G[v])
            rel = d / (1.0 + np.linalg.norm(G[v]))
            if rel > worst[0]:
                worst = (rel, x, v, G[v], d)
    excess, x, v, g, d = worst
    if excess > rtol:
        raise ValueError(
            f"zeta[{v}] does not hold the gradient of h_{v + 1} on the box: at x = "
            f"{np.array2string(x, precision=6)} the gradient "
            f"{np.array2string(g, precision=6)} lies at distance {d:.3g} from the convex "
            f"hull of the rows of zeta[{v}] (relative {excess:.3g}, tolerance {rtol:g}); "
            f"Theorem 3 would bound |hdot| with rows that miss this gradient")
    return float(excess)
