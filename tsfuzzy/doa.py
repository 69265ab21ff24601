"""The domain-of-attraction estimate of section 3.2 (chapter 6): geometry only.

The paper's estimate is the 1-sublevel set of the fuzzy Lyapunov function inside the box
of eq-hyper-rect, ``Omega*(1) = {x in Upsilon : x'P(h(x))x <= 1}``.
For ``n = 2``, :func:`level_set` computes it on a grid: the connected component that holds
the origin (the set may have other pieces near the box's corners, which the Lyapunov
argument does not cover), its area by two estimates (cell counting, and the shoelace area
of the boundary polygon of the level-1 contour), the polygons, and whether the component
stays clear of the box's edge. :func:`area_convergence` repeats it on finer grids.

The audit of a local design on ``Omega*(1)`` (:func:`tsfuzzy.certificates.audit`, its
:class:`~tsfuzzy.results.AuditResult` and :func:`tsfuzzy.certificates.lyapunov_derivative`)
lives in :mod:`tsfuzzy.certificates` and is importable from here as well.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import ndimage

from . import _validation
from ._validation import real_array
from .models import TSModel

__all__ = [
    "AreaStudy",
    "LevelSet",
    "area_convergence",
    "level_set",
    "lyapunov_values",
]

_PAD = 1e9  # value of V just outside the box: the level-1 contour closes on the edge


# -- helpers ------------------------------------------------------------------------------

def lyapunov_values(model: TSModel, P: Any, X: ArrayLike) -> np.ndarray:
    """``V(x) = x'P(h(x))x`` at many points.

    Parameters
    ----------
    model : TSModel
        With membership functions.
    P : (r, n, n) array_like, or a Design / Gains carrying ``P``
        Symmetric Lyapunov matrices.
    X : (N, n) array_like
        Points, one per row.

    Returns
    -------
    (N,) ndarray

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> np.round(tsf.doa.lyapunov_values(ex.model, P, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), 3)
    array([0.   , 0.528, 0.174])
    """
    model = _validation.check_model(model)
    P = _validation.lyapunov_matrices(model, P)
    X = real_array("X", X)
    if X.ndim != 2 or X.shape[1] != model.n:
        raise ValueError(f"X must have shape (N, {model.n}), got shape {X.shape}")
    H = model.memberships_many(X)
    Ph = np.tensordot(H, P, axes=1)  # (N, n, n)
    return np.einsum("ni,nij,nj->n", X, Ph, X)


# -- the level set ------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class LevelSet:
    """The estimate ``Omega*(1)`` on a grid, from :func:`level_set`.

    Attributes
    ----------
    x1, x2 : (N1,), (N2,) ndarray
        Grid coordinates spanning the box.
    V : (N2, N1) ndarray
        ``V = x'P(h(x))x`` at the grid nodes, ``V[j, i]`` at ``(x1[i], x2[j])``.
    mask : (N2, N1) bool ndarray
        Nodes of the connected component of ``{V <= 1}`` that holds the origin
        (4-connectivity).
    area_cells : float
        Number of nodes in ``mask`` times the cell area ``dx1 dx2``.
    area_polygon : float
        Shoelace area of the outer boundary polygon minus that of its holes.
    polygons : list of (k, 2) ndarray
        Closed boundary polygons of the component: the outer one first, then holes.
    inside_box : bool
        True if the component does not touch the edge of the grid (the box).
    n_components : int
        Number of connected components of ``{V <= 1}`` in the box.
    resolution : int
        Nodes per axis.
    xbar : (2,) ndarray
        The box.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> level = tsf.doa.level_set(ex.model, P, ex.xbar, resolution=21)
    >>> level.x1.shape, level.V.shape, level.mask.shape
    ((21,), (21, 21), (21, 21))
    >>> len(level.polygons), level.boundary.shape[1]
    (1, 2)
    """

    x1: np.ndarray
    x2: np.ndarray
    V: np.ndarray = field(repr=False)
    mask: np.ndarray = field(repr=False)
    area_cells: float
    area_polygon: float
    polygons: list = field(repr=False)
    inside_box: bool
    n_components: int
    resolution: int
    xbar: np.ndarray

    @property
    def boundary(self) -> np.ndarray:
        """(k, 2) ndarray: the outer boundary polygon."""
        return self.polygons[0]

    @property
    def V_component(self) -> np.ndarray:
        """(N2, N1) ndarray: ``V`` with the nodes outside the component lifted above 1.

        Its level curves up to 1 are those of the component that holds the origin only
        (the other pieces of ``{V <= 1}`` are set just above the level 1).

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> ex = tsf.examples.doa_example()
        >>> P = np.stack([np.eye(2), np.eye(2)])
        >>> level = tsf.doa.level_set(ex.model, P, ex.xbar, resolution=21)
        >>> bool(np.all(level.V_component[~level.mask] > 1))
        True
        """
        return _component_values(self.V, self.mask)


def _component_values(V: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``V`` on the component, lifted just above the level 1 elsewhere."""
    return np.where(mask, V, np.maximum(V, 1.0 + 1e-9))


def _shoelace(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _resolution(resolution: Any) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) \
            or resolution < 11 or resolution % 2 == 0:
        raise ValueError(f"resolution must be an odd integer >= 11 (so the origin is a "
                         f"grid node), got {resolution!r}")
    return int(resolution)


def level_set(model: TSModel, P: Any, xbar: ArrayLike, resolution: int = 401) -> LevelSet:
    """``Omega*(1) = {x in box : x'P(h(x))x <= 1}`` on a grid, for ``n = 2``.

    Parameters
    ----------
    model : TSModel
        With membership functions and ``n = 2`` states.
    P : (r, 2, 2) array_like, or a Design / Gains carrying ``P``
        Symmetric Lyapunov matrices.
    xbar : (2,) array_like
        The box ``|x_k| <= xbar_k``.
    resolution : int, optional
        Odd number of nodes per axis (the origin is a node). The cell-counting area has
        an error of the order of the perimeter times the cell size; the polygon area
        converges faster (linear interpolation of ``V``). See :func:`area_convergence`:
        on the paper's example the two agree to about 1e-5 relative at 401.

    Returns
    -------
    LevelSet

    Raises
    ------
    ValueError
        If ``n != 2``, ``xbar`` is not > 0, ``P`` has the wrong shape or is not
        symmetric, or ``resolution`` is not an odd integer >= 11.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> level = tsf.doa.level_set(ex.model, P, ex.xbar, resolution=21)
    >>> level.inside_box, level.n_components, round(level.area_polygon, 2)
    (True, 1, 14.77)
    """
    import contourpy
    from matplotlib.path import Path

    model = _validation.check_model(model)
    if model.n != 2:
        raise ValueError(f"level_set works for n = 2 states only, this model has n = "
                         f"{model.n}")
    P = _validation.lyapunov_matrices(model, P)
    xbar = _validation.box(xbar, 2)
    res = _resolution(resolution)
    x1 = np.linspace(-xbar[0], xbar[0], res)
    x2 = np.linspace(-xbar[1], xbar[1], res)
    X1, X2 = np.meshgrid(x1, x2)
    pts = np.column_stack([X1.ravel(), X2.ravel()])
    V = lyapunov_values(model, P, pts).reshape(X1.shape)
    labels, ncomp = ndimage.label(V <= 1.0)
    c = res // 2
    lab0 = labels[c, c]
    mask = labels == lab0 if lab0 > 0 else np.zeros_like(V, dtype=bool)
    dx1, dx2 = x1[1] - x1[0], x2[1] - x2[0]
    area_cells = float(mask.sum() * dx1 * dx2)
    inside = not (mask[0, :].any() or mask[-1, :].any() or mask[:, 0].any()
                  or mask[:, -1].any())
    # contour of the component: other components set above the level, box padded
    Vc = np.pad(_component_values(V, mask), 1, constant_values=_PAD)
    xp1 = np.concatenate([[x1[0] - 1e-12 * dx1], x1, [x1[-1] + 1e-12 * dx1]])
    xp2 = np.concatenate([[x2[0] - 1e-12 * dx2], x2, [x2[-1] + 1e-12 * dx2]])
    gen = contourpy.contour_generator(xp1, xp2, Vc, line_type="Separate")
    lines = [ln for ln in gen.lines(1.0) if len(ln) >= 4]
    closed = [ln for ln in lines if np.allclose(ln[0], ln[-1])]
    around = [ln for ln in closed if Path(ln).contains_point((0.0, 0.0))]
    polygons: list[np.ndarray] = []
    area_poly = float("nan")
    if around:
        outer = min(around, key=_shoelace)
        opath = Path(outer)
        holes = [ln for ln in closed if ln is not outer
                 and not Path(ln).contains_point((0.0, 0.0))
                 and opath.contains_point(ln[0])]
        polygons = [outer] + holes
        area_poly = _shoelace(outer) - sum(_shoelace(h) for h in holes)
    return LevelSet(x1=x1, x2=x2, V=V, mask=mask, area_cells=area_cells,
                    area_polygon=area_poly, polygons=polygons, inside_box=bool(inside),
                    n_components=int(ncomp), resolution=res, xbar=xbar)


@dataclass(frozen=True)
class AreaStudy:
    """Areas of ``Omega*(1)`` at several grid resolutions, from :func:`area_convergence`.

    Attributes
    ----------
    resolutions : (k,) ndarray of int
    area_cells, area_polygon : (k,) ndarray
    diff_cells, diff_polygon : (k - 1,) ndarray
        Differences between consecutive resolutions.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> study = tsf.doa.area_convergence(ex.model, P, ex.xbar, resolutions=(21, 41))
    >>> study.resolutions, study.area_cells.shape, study.diff_polygon.shape
    (array([21, 41]), (2,), (1,))
    """

    resolutions: np.ndarray
    area_cells: np.ndarray
    area_polygon: np.ndarray
    diff_cells: np.ndarray
    diff_polygon: np.ndarray


def area_convergence(model: TSModel, P: Any, xbar: ArrayLike,
                     resolutions: Sequence[int] = (101, 201, 401, 801)) -> AreaStudy:
    """The two area estimates of :func:`level_set` on a sequence of grids.

    Parameters
    ----------
    model : TSModel
    P : (r, 2, 2) array_like, or a Design / Gains carrying ``P``
    xbar : (2,) array_like
    resolutions : sequence of odd int, optional

    Returns
    -------
    AreaStudy

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> study = tsf.doa.area_convergence(ex.model, P, ex.xbar, resolutions=(21, 41, 81))
    >>> np.round(study.area_polygon, 2)
    array([14.77, 14.85, 14.87])
    >>> bool(study.diff_polygon[-1] < study.diff_polygon[0])
    True
    """
    res = [_resolution(r) for r in resolutions]
    sets = [level_set(model, P, xbar, r) for r in res]
    ac = np.array([s.area_cells for s in sets])
    ap = np.array([s.area_polygon for s in sets])
    return AreaStudy(resolutions=np.array(res), area_cells=ac, area_polygon=ap,
                     diff_cells=np.diff(ac), diff_polygon=np.diff(ap))


# -- re-exported from tsfuzzy.certificates (which imports this module) ------------------

_FROM_CERTIFICATES = ("AuditResult", "audit", "lyapunov_derivative")


def __getattr__(name: str) -> Any:
    if name in _FROM_CERTIFICATES:
        from . import certificates

        return getattr(certificates, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
