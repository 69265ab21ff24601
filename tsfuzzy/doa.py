"""The domain-of-attraction estimate of section 3.2 (chapter 6): geometry only.

The paper's estimate is the 1-sublevel set of the fuzzy Lyapunov function inside the box
of eq-hyper-rect, ``Omega*(1) = {x in Upsilon : x'P(h(x))x <= 1}``.
For ``n = 2``, :func:`level_set` computes it on a grid: the connected component that holds
the origin (the set may have other pieces near the box's corners, which the Lyapunov
argument does not cover), its area by two estimates (cell counting, and the shoelace area
of the boundary polygon of the level-1 contour), the polygons, and whether the component
stays clear of the box's edge. :func:`area_convergence` repeats it on finer grids.

The audit of a local design on ``Omega*(1)`` (:func:`tsfuzzy.checks.audit`, its
:class:`~tsfuzzy.results.AuditResult` and :func:`tsfuzzy.checks.lyapunov_derivative`)
lives in :mod:`tsfuzzy.certificates` and is importable from here as well.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import ndimage
from scipy.optimize import brentq

from . import _validation
from ._validation import real_array
from .models import TSModel, check_model

__all__ = [
    "AreaStudy",
    "LevelSet",
    "area_convergence",
    "level_set",
    "lyapunov_values",
    "ray_exit",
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
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> np.round(tsf.doa.lyapunov_values(ex.model, P, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), 3)
    array([0.   , 0.528, 0.174])
    """
    model = check_model(model)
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
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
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
        >>> from tsfuzzy.paper import examples
        >>> ex = examples.doa_example()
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
        If ``n != 2``, ``xbar`` is not > 0 or leaves the model's ``region`` (naming the
        coordinate and the region's bound), ``P`` has the wrong shape or is not
        symmetric, or ``resolution`` is not an odd integer >= 11.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> level = tsf.doa.level_set(ex.model, P, ex.xbar, resolution=21)
    >>> level.inside_box, level.n_components, round(level.area_polygon, 2)
    (True, 1, 14.77)
    """
    import contourpy
    from matplotlib.path import Path

    model = check_model(model)
    if model.n != 2:
        raise ValueError(f"level_set works for n = 2 states only, this model has n = "
                         f"{model.n}")
    P = _validation.lyapunov_matrices(model, P)
    xbar = _validation.box(xbar, 2, region=model.region)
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
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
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
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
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




# -- where a ray leaves a level set -------------------------------------------------------

def ray_exit(model: TSModel | None, P: Any, directions: ArrayLike, level: float = 1.0, *,
             xbar: ArrayLike | None = None, samples: int = 1600, refine: bool = True,
             xtol: float = 1e-14) -> np.ndarray:
    """Where rays from the origin first leave a level set ``{x : V(x) <= level}``.

    For each direction ``d`` (a row of ``directions``), the smallest ``s > 0`` with
    ``V(s d) > level`` just beyond it, so that ``s d`` is where the ray leaves the set:

    * quadratic, ``V(x) = x'Px`` with ``P`` of shape (n, n): in closed form,
      ``s = sqrt(level / d'Pd)`` (``inf`` if ``d'Pd <= 0``: the ray never leaves);
    * fuzzy, ``V(x) = x'P(h(x))x`` (:func:`lyapunov_values`) with ``P`` of shape
      (r, n, n) or a design: ``V(s d)`` need not grow with ``s``, so it is sampled at
      ``s_j = (j / samples) s_max``, ``j = 1, ..., samples``, and the first crossing is
      refined by Brent's method (:func:`scipy.optimize.brentq`) between the last sample
      with ``V <= level`` and the first with ``V > level`` (with ``refine=False`` that
      first sample outside the set is returned, at most ``s_max / samples`` beyond the
      crossing). An excursion above ``level`` narrower than the sampling step can be
      missed. ``s_max`` is where the ray meets the box if ``xbar`` is given, otherwise
      ``sqrt(level / (|d|^2 min_i lambda_min(P_i)))`` (beyond it ``V > level`` for every
      ``h``).

    With ``xbar`` the ray is cut at the box ``|x_k| <= xbar_k``: a ray that does not
    leave the set inside the box gives the distance to the box.

    Parameters
    ----------
    model : TSModel or None
        With membership functions, for a fuzzy ``P``; may be None for a quadratic one.
    P : (n, n) or (r, n, n) array_like, or a Design / Gains carrying ``P``
        Symmetric matrix of a quadratic ``V``, or the Lyapunov matrices of a fuzzy one.
    directions : (k, n) or (n,) array_like
        Nonzero directions, one per row (not necessarily of unit length: the answer is
        the multiple ``s`` of each).
    level : float, optional
        The level, > 0 (1, the paper's ``Omega*(1)``, by default).
    xbar : (n,) array_like, optional
        The box, > 0.
    samples : int, optional
        Samples per ray of the fuzzy search (>= 1); unused for a quadratic ``V``.
    refine : bool, optional
        Refine the first crossing by a root search (default), or return the first
        sample outside the set; unused for a quadratic ``V``.
    xtol : float, optional
        Absolute tolerance of the root search in ``s``, > 0.

    Returns
    -------
    (k,) ndarray, or float for a single (n,) direction
        ``s`` per direction: the exit point is ``s * d``.

    Raises
    ------
    TypeError
        If ``model`` is neither a TSModel nor None, an argument is not numeric, or
        ``refine`` is not a boolean.
    ValueError
        If ``model`` is None for a fuzzy ``P``, a shape is wrong, ``P`` is not symmetric,
        a direction is zero, ``level``, ``xtol`` or ``xbar`` is not > 0, ``xbar`` leaves
        the ``region`` of ``model``, ``samples`` is not a positive integer, or, for a
        fuzzy ``P`` without ``xbar``, some ``P_i`` is not positive definite.

    Examples
    --------
    The ellipse ``x_1^2 / 4 + x_2^2 <= 1``, along the axes and the diagonal:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> P = np.diag([0.25, 1.0])
    >>> s = tsf.doa.ray_exit(None, P, [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    >>> np.round(s, 4)
    array([2.    , 1.    , 0.8944])
    >>> tsf.doa.ray_exit(None, P, [1.0, 0.0], xbar=[1.5, 1.5])
    1.5

    The estimate ``Omega*(1)`` of a fuzzy Lyapunov function: the exit points lie on
    ``V = 1``.

    >>> ex = examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> rays = np.array([[1.0, 0.0], [0.0, 1.0], [-0.6, 0.8]])
    >>> s = tsf.doa.ray_exit(ex.model, P, rays, xbar=ex.xbar)
    >>> np.round(tsf.doa.lyapunov_values(ex.model, P, s[:, None] * rays), 10)
    array([1., 1., 1.])
    """
    if model is not None:
        model = check_model(model)
    fuzzy = hasattr(P, "P") and hasattr(P, "K")
    if not fuzzy:
        P = real_array("P", P)
        fuzzy = P.ndim != 2
    if fuzzy:
        if model is None:
            raise ValueError("model is required for a fuzzy P (shape (r, n, n) or a "
                             "design); pass model=None only with a quadratic P (n, n)")
        P = _validation.lyapunov_matrices(model, P)
        n = model.n
    else:
        n = P.shape[0] if model is None else model.n
        if P.shape != (n, n):
            raise ValueError(f"P must have shape ({n}, {n}) (or ({n}, {n}) per rule with "
                             f"a model), got shape {P.shape}")
        if np.abs(P - P.T).max() > 1e-9 * max(1.0, np.abs(P).max()):
            raise ValueError("P must be symmetric")
        P = 0.5 * (P + P.T)
    D = real_array("directions", directions)
    single = D.ndim == 1
    D = D[None, :] if single else D
    if D.ndim != 2 or D.shape[1] != n or D.shape[0] == 0:
        raise ValueError(f"directions must have shape (k, {n}) or ({n},), got shape "
                         f"{np.shape(directions)}")
    if np.any(np.all(D == 0, axis=1)):
        raise ValueError("directions must be nonzero (a row is zero)")
    level = _validation.positive_scalar("level", level)
    samples = _validation.integer("samples", samples, minimum=1)
    refine = _validation.boolean("refine", refine)
    xtol = _validation.positive_scalar("xtol", xtol)
    reach = None
    if xbar is not None:
        box = _validation.box(xbar, n, region=None if model is None else model.region)
        reach = 1.0 / np.max(np.abs(D) / box, axis=1)
    if not fuzzy:
        q = np.einsum("ki,ij,kj->k", D, P, D)
        with np.errstate(divide="ignore"):
            s = np.where(q > 0, np.sqrt(level / np.where(q > 0, q, 1.0)), np.inf)
        s = s if reach is None else np.minimum(s, reach)
        return float(s[0]) if single else s
    if reach is None:
        lam = float(min(np.linalg.eigvalsh(Pi)[0] for Pi in P))
        if lam <= 0:
            raise ValueError("without xbar, every P_i must be positive definite (the "
                             f"search needs a bound on s); the smallest eigenvalue is {lam:.3g}")
        reach = np.sqrt(level / (lam * (D ** 2).sum(axis=1)))
    steps = np.linspace(0.0, 1.0, samples + 1)[1:]
    S = steps[None, :] * reach[:, None]  # (k, samples)
    V = lyapunov_values(model, P, (S[:, :, None] * D[:, None, :]).reshape(-1, n))
    above = V.reshape(S.shape) > level
    s = reach.copy()
    for j in np.flatnonzero(above.any(axis=1)):
        k = int(np.argmax(above[j]))
        if not refine:
            s[j] = S[j, k]
            continue
        lo = S[j, k - 1] if k else 0.0
        d = D[j]
        s[j] = brentq(lambda t, d=d: lyapunov_values(model, P, (t * d)[None])[0] - level,
                      lo, S[j, k], xtol=xtol)
    return float(s[0]) if single else s
