"""Plotting helpers for the chapters: each takes a matplotlib ``ax``, draws, and returns it.

No function here calls ``plt.show()`` or changes global ``rcParams``. The legend labels
of the methods come from the registry (:attr:`tsfuzzy.methods.Method.legend`).
"""

import numpy as np

from . import methods as _methods
from .simulation import closed_loop

__all__ = ["FRONTIER_STYLES", "REGION_STYLES", "plot_box", "plot_feasibility_grid",
           "plot_frontier", "plot_level_set", "plot_phase_portrait"]

# -- stabilization regions (chapter 4) -------------------------------------------------------

#: Marker styles of the four methods of :mod:`tsfuzzy.regions` in the region figures: the
#: paper's red up-triangles (quadratic), blue down-triangles (fuzzy-Lyapunov PDC baseline)
#: and black dots (proposed), plus hollow green squares for Theorem 2 without ``L``. The
#: sizes differ so that a point reached by several methods shows their markers one inside
#: the other.
REGION_STYLES = {
    "quadratic": {"marker": "^", "s": 64, "color": "tab:red", "zorder": 3},
    "nullsum": {"marker": "v", "s": 24, "color": "tab:blue", "zorder": 3.5},
    "global-noL": {"marker": "s", "s": 120, "facecolors": "none", "edgecolors": "tab:green",
                   "linewidths": 1.0, "zorder": 2},
    "global": {"marker": "o", "s": 7, "color": "black", "zorder": 4},
}
for _name, _style in REGION_STYLES.items():  # legend labels from the method registry
    _style["label"] = _methods.METHODS[_name].legend
del _name, _style

#: Line styles of the same methods for frontier curves.
FRONTIER_STYLES = {
    "quadratic": {"color": "tab:red", "linestyle": "-."},
    "nullsum": {"color": "tab:blue", "linestyle": "--"},
    "global-noL": {"color": "tab:green", "linestyle": ":"},
    "global": {"color": "black", "linestyle": "-"},
}


def _styles(defaults, styles, method):
    style = dict(defaults.get(method, {}))
    style.update((styles or {}).get(method, {}))
    style.setdefault("label", _methods.METHODS[method].legend if method in _methods.METHODS
                     else method)
    return style


def plot_feasibility_grid(ax, grid, methods=None, styles=None):
    """Mark the grid points where each method is feasible (the paper's stabilization-region figure, chapter 4).

    Points where a method is undecided (neither certified feasible nor certified
    infeasible) are marked with an ``x`` in the method's color and labelled as such.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    grid : tsfuzzy.regions.FeasibilityGrid
        Its ``feasible[method]`` arrays have shape ``(na, nb)``.
    methods : sequence of str, optional
        Which methods to draw (default: all of ``grid.methods``, in that order).
    styles : dict of str to dict, optional
        Keyword arguments of ``ax.scatter`` per method, updating :data:`REGION_STYLES`.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, with ``a`` on the horizontal axis and ``b`` on the vertical one.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> g = tsf.regions.feasibility_grid(examples.stabilization_example, [0.0],
    ...                                  [1.0, 1.5], ["quadratic"], certify=False)
    >>> fig, ax = plt.subplots()
    >>> ax2 = tsf.plots.plot_feasibility_grid(ax, g)
    >>> ax2 is ax
    True
    >>> plt.close(fig)
    """
    import numpy as np

    methods = grid.methods if methods is None else tuple(methods)
    A, B = np.meshgrid(grid.a, grid.b, indexing="ij")
    for method in methods:
        if method not in grid.methods:
            raise ValueError(f"method {method!r} is not in the grid; it has {grid.methods}")
        mask = grid.feasible[method]
        ax.scatter(A[mask], B[mask], **_styles(REGION_STYLES, styles, method))
    for method in methods:  # points that neither certificate decides, if any
        if grid.verdict is None:
            break
        mask = grid.verdict[method] == "undecided"
        if mask.any():
            style = _styles(REGION_STYLES, styles, method)
            ax.scatter(A[mask], B[mask], marker="x", s=40, linewidths=1.2,
                       color=style.get("color", style.get("edgecolors", "k")),
                       label=f"{style.get('label', method)}: undecided", zorder=5)
    ax.set_xlabel("$a$")
    ax.set_ylabel("$b$")
    return ax


def plot_frontier(ax, front, methods=None, styles=None):
    """Draw the frontier ``b_max(a)`` of each method as a curve.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    front : tsfuzzy.regions.Frontier
        Its ``b_max[method]`` arrays have shape ``(na,)`` (``nan`` points are skipped).
    methods : sequence of str, optional
        Which methods to draw (default: all of ``front.methods``).
    styles : dict of str to dict, optional
        Keyword arguments of ``ax.plot`` per method, updating :data:`FRONTIER_STYLES`
        (labels default to those of :data:`REGION_STYLES`).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> f = tsf.regions.frontier(examples.stabilization_example, [0.0, 2.0],
    ...                          ["quadratic"], tol=0.1, certify=False)
    >>> fig, ax = plt.subplots()
    >>> ax2 = tsf.plots.plot_frontier(ax, f)
    >>> ax2 is ax, len(ax.get_lines())
    (True, 1)
    >>> plt.close(fig)
    """
    methods = front.methods if methods is None else tuple(methods)
    for method in methods:
        if method not in front.methods:
            raise ValueError(f"method {method!r} is not in the frontier; it has "
                             f"{front.methods}")
        style = dict(FRONTIER_STYLES.get(method, {}))
        style.setdefault("label", REGION_STYLES.get(method, {}).get("label", method))
        style.update((styles or {}).get(method, {}))
        ax.plot(front.a, front.b_max[method], **style)
    ax.set_xlabel("$a$")
    ax.set_ylabel(r"$b_{\max}(a)$")
    return ax


# -- domains of attraction (chapters 5 and 6) -------------------------------------------------

def plot_box(ax, xbar, **style):
    """Draw the state box ``|x_k| <= xbar_k`` (eq-hyper-rect) as a dashed rectangle.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    xbar : (2,) array_like
        Half-widths of the box.
    **style
        Keyword arguments of ``ax.plot`` (default: grey dashed line).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import tsfuzzy as tsf
    >>> fig, ax = plt.subplots()
    >>> ax2 = tsf.plots.plot_box(ax, [2.0, 1.0], color="k")
    >>> ax2 is ax
    True
    >>> plt.close(fig)
    """
    import numpy as np

    b = np.asarray(xbar, dtype=float)
    style = {"color": "0.5", "linestyle": "--", "linewidth": 0.8, **style}
    ax.plot([-b[0], b[0], b[0], -b[0], -b[0]], [-b[1], -b[1], b[1], b[1], -b[1]], **style)
    return ax


def plot_level_set(ax, level, fill=False, **style):
    """Draw the boundary polygons of an ``Omega*(1)`` estimate.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    level : tsfuzzy.doa.LevelSet
        Its ``polygons`` (outer boundary first, then holes), each ``(k, 2)``.
    fill : bool, optional
        Also fill the outer polygon (with ``alpha=0.15``).
    **style
        Keyword arguments of ``ax.plot`` (``label`` goes on the outer polygon only).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> level = tsf.doa.level_set(ex.model, P, ex.xbar, resolution=21)
    >>> fig, ax = plt.subplots()
    >>> ax2 = tsf.plots.plot_level_set(ax, level, fill=True, label="Omega*(1)")
    >>> ax2 is ax
    True
    >>> plt.close(fig)
    """
    label = style.pop("label", None)
    for k, poly in enumerate(level.polygons):
        line, = ax.plot(poly[:, 0], poly[:, 1], label=label if k == 0 else None, **style)
        if fill and k == 0:
            ax.fill(poly[:, 0], poly[:, 1], color=line.get_color(), alpha=0.15, lw=0)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    return ax


def plot_phase_portrait(ax, model, design, xbar, density=21, mask=None, **style):
    """Arrows of the closed-loop field ``xdot`` on a grid, all of the same length.

    The arrows are normalised and drawn at 0.8 times the smaller grid spacing.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    model : tsfuzzy.TSModel
        With membership functions and gradients.
    design : tsfuzzy.Design or tsfuzzy.simulation.Gains
    xbar : (2,) array_like
        The grid spans the box ``|x_k| <= xbar_k``.
    density : int, optional
        Arrows per axis.
    mask : callable, optional
        ``mask(x) -> bool``: draw an arrow only where it is True.
    **style
        Keyword arguments of ``ax.quiver`` (default: blue arrows).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> fig, ax = plt.subplots()
    >>> ax2 = tsf.plots.plot_phase_portrait(ax, ex.model, gains, ex.xbar, density=5)
    >>> ax2 is ax
    True
    >>> plt.close(fig)
    """
    f = closed_loop(model, design)
    b = np.asarray(xbar, dtype=float)
    pts = [np.array([a, c]) for c in np.linspace(-b[1], b[1], density)
           for a in np.linspace(-b[0], b[0], density)]
    pts = [p for p in pts if mask is None or mask(p)]
    P = np.array(pts)
    F = np.array([f(0.0, p) for p in pts])
    F = F / np.maximum(np.linalg.norm(F, axis=1, keepdims=True), 1e-300)
    spacing = min(2 * b[0], 2 * b[1]) / max(density - 1, 1)
    style = {"color": "tab:blue", "angles": "xy", "scale_units": "xy",
             "scale": 1.0 / (0.8 * spacing), "pivot": "mid", "width": 0.004, **style}
    ax.quiver(P[:, 0], P[:, 1], F[:, 0], F[:, 1], **style)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    return ax
