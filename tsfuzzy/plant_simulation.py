"""A design's closed loop on the plant itself.

:func:`simulate_plant` closes the loop of a design on a :class:`tsfuzzy.plants.Plant`:
the controller evaluates the model's memberships ``h(x)`` and the law
``u = [K(h) + L(hdot)] x`` (eq-new-pdc), with ``hdot = grad h(x) xdot`` and ``xdot`` the
*plant's*. The algebraic loop is solved as for the TS model (:mod:`tsfuzzy.simulation`):
for an input-affine plant it is the linear system
``(I_r - G g(x) [L_1 x, ..., L_r x]) hdot = G (f(x) + g(x) K(h) x)``; for a general
plant, Newton's iteration on ``u`` solves that same linear system with ``f`` linearised
in ``u`` (``df/du`` by central differences) until ``u`` settles.

The result (:class:`PlantSimulation`) says, along the trajectory, when the state left
the model's region (where a sector model is exact and its memberships are defined),
when some ``hdot_k`` left the bounds the design assumed (``|hdot_k| <= phi_k`` of
Theorems 2 and 3, read from the design), and the smallest determinant of the loop
matrix (where it nears zero the law is not defined).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from . import _validation
from ._validation import real_array
from .models import TSModel, blend, check_model
from .plants import Plant, check_plant
from .simulation import AlgebraicLoopError, loop_system, solve_loop

__all__ = ["DET_MIN", "PlantSimulation", "simulate_plant"]

#: The integration stops when ``|det(I_r - G C)|`` falls below this (the law is not
#: defined where the loop matrix is singular).
DET_MIN = 1e-6

_NEWTON_ITERATIONS = 50


# -- the closed loop on the plant -------------------------------------------------------

def _plant_loop(plant: Plant, model: TSModel, K: np.ndarray, L: np.ndarray,
                x: np.ndarray, has_l: bool):
    """``(xdot, hdot, u, h, det)`` of the law on the plant at ``x``.

    Outside the model's region the controller reads its memberships and gradients at
    the nearest point of the region (``x`` clipped to the box).
    """
    xc = x if model.region is None else np.clip(x, model.region[0], model.region[1])
    h = model.memberships(xc)
    G = model.gradients(xc)
    Kh = blend(h, K)
    u = Kh @ x
    affine = plant.is_affine
    for _ in range(1 if affine else _NEWTON_ITERATIONS):
        Bx = plant.input_matrix_unchecked(x, u)
        drift = plant.field_unchecked(x, u) - Bx @ u
        M, rhs = loop_system(G, drift, Bx, Kh, L, x)
        hdot = solve_loop(M, rhs, x, has_l)
        u_new = (Kh + blend(hdot, L)) @ x
        if affine:  # one pass solves the loop: no convergence test
            u = u_new
            break
        done = np.linalg.norm(u_new - u) <= 1e-12 * (1.0 + np.linalg.norm(u_new))
        u = u_new
        if done:
            break
    else:
        raise AlgebraicLoopError(f"the algebraic loop of the law on the plant did not "
                                 f"converge at x = {x} ({_NEWTON_ITERATIONS} Newton "
                                 f"iterations)")
    xdot = plant.field_unchecked(x, u)
    hdot = G @ xdot
    return xdot, hdot, u, h, float(np.linalg.det(M))


def _design_bounds(design: Any, r: int) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """The bounds ``lower <= hdot <= upper`` the design assumed, and where from."""
    phi = getattr(design, "phi", None)
    if phi is not None:
        phi = np.broadcast_to(np.asarray(phi, dtype=float), (r,))
        return -phi, phi.copy(), "the design's phi (Theorem 3)"
    vertices = getattr(design, "vertices", None)
    if vertices is not None:
        V = np.asarray(vertices, dtype=float)
        return V.min(axis=0), V.max(axis=0), "the design's derivative vertices"
    return None, None, "none: the design assumes no bound on hdot"


@dataclass(frozen=True, eq=False)
class PlantSimulation:
    """Outcome of :func:`simulate_plant`: a design's closed loop on the plant.

    Times are ``inf`` for an event that did not happen.

    Attributes
    ----------
    t : (k,) ndarray
        Times.
    x : (k, n) ndarray
        States of the plant.
    u : (k, m) ndarray
        Control signal.
    h : (k, r) ndarray
        The model's memberships along the trajectory (``nan`` outside its region).
    hdot : (k, r) ndarray
        Their time derivatives along the plant's trajectory (``grad h(x) f(x, u)``).
    loop_det : (k,) ndarray
        ``det(I_r - G C)`` of the algebraic loop at each time (1 without ``L``).
    region_exit : float
        When the state first left the model's region (``inf`` if never, or if the
        model states no region).
    region_exit_coordinate : int or None
        Which coordinate left the region then: the index ``k`` (0-based) of the
        state ``x_{k+1}`` that reached a face of the box first (None if the state did
        not leave it).
    region_exit_face : str
        That face in words, ``"x3 > 0.5"`` (coordinates numbered from 1, as ``x1``,
        ``x2``, ... in the book; the bound crossed, ``region[1, k]`` or
        ``region[0, k]``), or ``""`` if the state did not leave the region.
    hdot_exit : float
        When some ``hdot_k`` first left ``[lower_k, upper_k]`` (``inf`` if never or if
        no bound was assumed).
    lower, upper : (r,) ndarray or None
        The bounds on ``hdot`` the design assumed (``-phi``, ``phi``), or None.
    bounds_from : str
        Where ``lower`` and ``upper`` came from.
    max_abs_hdot : (r,) ndarray
        Largest ``|hdot_k|`` over the stored times.
    min_loop_det : float
        Smallest ``|det(I_r - G C)|`` over the stored times.
    success : bool
        ``solve_ivp``'s success flag (True also when stopped by an event).
    message : str
        Why the integration stopped (``""`` if it reached the end of ``t_span``).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> d = tsf.design_quadratic(ex.approximation)
    >>> res = tsf.simulate_plant(ex.plant, d, [np.radians(60.0), 0.0], (0.0, 3.0))
    >>> res.ok, res.region_exit, res.bounds_from
    (True, inf, 'none: the design assumes no bound on hdot')
    >>> bool(abs(res.x[-1, 0]) < 1e-2)
    True
    >>> res.region_exit_coordinate, res.region_exit_face
    (None, '')
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    h: np.ndarray = field(repr=False)
    hdot: np.ndarray = field(repr=False)
    loop_det: np.ndarray = field(repr=False)
    region_exit: float
    hdot_exit: float
    lower: np.ndarray | None
    upper: np.ndarray | None
    bounds_from: str
    max_abs_hdot: np.ndarray
    min_loop_det: float
    success: bool
    message: str
    region_exit_coordinate: int | None = field(default=None, repr=False)
    region_exit_face: str = field(default="", repr=False)

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: the integration reached the end of its
        span without leaving the region, without ``hdot`` leaving its bounds and with a
        well-posed loop."""
        return (self.success and self.message == "" and not np.isfinite(self.region_exit)
                and not np.isfinite(self.hdot_exit))


def simulate_plant(plant: Plant, design: Any, x0: ArrayLike, t_span: tuple[float, float],
                   *, model: TSModel | None = None, t_eval: ArrayLike | None = None,
                   phi: ArrayLike | None = None, stop_outside: bool = True,
                   det_min: float = DET_MIN, **solve_ivp_kwargs: Any) -> PlantSimulation:
    """Integrate a design's closed loop on the plant itself.

    Parameters
    ----------
    plant : Plant
        The plant, with ``n`` and ``m`` those of the model.
    design : Design or Gains
        ``K`` and ``L`` (r, m, n) of the law ``u = [K(h) + L(hdot)] x``.
    x0 : (n,) array_like
        Initial state (inside the model's region, if it states one).
    t_span : (2,) tuple of float
        ``(t0, tf)``.
    model : TSModel, optional
        The model whose memberships the controller evaluates; by default
        ``design.model``.
    t_eval : (k,) array_like, optional
        Times at which to store the solution (passed to ``solve_ivp``).
    phi : float or (r,) array_like, optional
        Bounds ``|hdot_k| <= phi_k`` to watch, in place of those the design assumed
        (``LocalDesign.phi``; the range of a global design's derivative vertices).
    stop_outside : bool, optional
        Stop when the state leaves the model's region (default; outside it a sector
        model's memberships are not defined). With False the exit is recorded and the
        integration goes on, the controller reading its memberships and gradients at
        the nearest point of the region (the state clipped to the box), as it does
        for the Runge-Kutta stages that step beyond the exit before the event stops
        the integration.
    det_min : float, optional
        Stop when ``|det(I_r - G C)|`` falls below it (:data:`DET_MIN`).
    **solve_ivp_kwargs
        Passed to ``scipy.integrate.solve_ivp``; defaults ``rtol=1e-8``,
        ``atol=1e-10``, ``method="RK45"``.

    Returns
    -------
    PlantSimulation
        With ``region_exit`` and, for it, which coordinate left the region and through
        which face (``region_exit_coordinate``, ``region_exit_face``).

    Raises
    ------
    TypeError
        If ``plant`` is not a :class:`Plant`, or no model is given or found.
    ValueError
        If the sizes of plant, model and gains differ, ``x0`` lies outside the region or
        has the wrong shape, or ``t_span`` is not increasing. An exception of the
        plant's own functions propagates, with a note naming the state.

    Notes
    -----
    Exits are located by ``solve_ivp``'s events: the region's faces, ``hdot_k`` at
    ``lower_k`` or ``upper_k`` (non-terminal) and ``|det| = det_min`` (terminal). The
    maxima (``max_abs_hdot``, ``min_loop_det``) are over the stored times only.

    Examples
    --------
    The pendulum from 80 degrees under Theorem 2's design for the two-rule model, with
    the plant's ``hdot`` watched against the ``phi = 1`` the design assumed:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> d = tsf.design_global(ex.approximation, alpha=0.05, phi=1.0)
    >>> res = tsf.simulate_plant(ex.plant, d, [np.radians(80.0), 0.0], (0.0, 3.0))
    >>> res.bounds_from, res.upper
    ("the design's derivative vertices", array([1., 1.]))
    >>> bool(res.max_abs_hdot.max() > 0), res.min_loop_det > 0
    (True, True)
    """
    plant = check_plant(plant)
    if model is None:
        model = getattr(design, "model", None)
        if model is None:
            raise TypeError("model: give the TS model whose memberships the controller "
                            "evaluates (the design carries none)")
    model = check_model(model)
    if not (model.has_membership and model.has_gradient):
        raise ValueError("model must have membership functions and gradients (the law "
                         "needs h(x) and hdot = grad h(x) xdot)")
    if (plant.n, plant.m) != (model.n, model.m):
        raise ValueError(f"plant has n = {plant.n}, m = {plant.m} but the model has "
                         f"n = {model.n}, m = {model.m}")
    K, L = _validation.gains(model, design, "design")
    has_l = bool(np.any(L))
    x0 = real_array("x0", x0)
    if x0.shape != (model.n,):
        raise ValueError(f"x0 must have shape ({model.n},), got shape {x0.shape}")
    t_span = real_array("t_span", t_span)
    if t_span.shape != (2,) or not t_span[1] > t_span[0]:
        raise ValueError(f"t_span must be (t0, tf) with tf > t0, got {t_span}")
    stop_outside = _validation.boolean("stop_outside", stop_outside)
    det_min = _validation.positive_scalar("det_min", det_min)
    region = model.region
    if region is not None and not model.in_region(x0):
        raise ValueError(f"x0 = {x0} lies outside the model's region "
                         f"{region[0]} <= x <= {region[1]}")
    lower, upper, bounds_from = _design_bounds(design, model.r)
    if phi is not None:
        phi = _validation.bound_vector("phi", phi, model.r, nonnegative=True)
        lower, upper, bounds_from = -phi, phi.copy(), "phi given to simulate_plant"

    cache: dict[bytes, tuple] = {}

    def evaluate(x: np.ndarray) -> tuple:
        key = x.tobytes()
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = _plant_loop(plant, model, K, L, x, has_l)
        return cache[key]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return evaluate(np.asarray(x, dtype=float))[0]

    events = []
    if region is not None:
        width = region[1] - region[0]

        def leave(t: float, x: np.ndarray) -> float:
            return float(np.min(np.minimum(x - region[0], region[1] - x) / width))

        leave.terminal = stop_outside
        leave.direction = -1
        events.append(leave)

    def singular(t: float, x: np.ndarray) -> float:
        return abs(evaluate(np.asarray(x, dtype=float))[4]) - det_min

    singular.terminal = True
    singular.direction = -1
    events.append(singular)
    if lower is not None:
        scale = np.maximum(upper - lower, 1.0)

        def outside_bounds(t: float, x: np.ndarray) -> float:
            hd = evaluate(np.asarray(x, dtype=float))[1]
            return float(np.min(np.minimum(hd - lower, upper - hd) / scale))

        outside_bounds.terminal = False
        outside_bounds.direction = -1
        events.append(outside_bounds)

    opts = {"rtol": 1e-8, "atol": 1e-10, "method": "RK45"}
    opts.update(solve_ivp_kwargs)
    sol = solve_ivp(rhs, tuple(t_span), x0, t_eval=t_eval, events=events, **opts)
    X = np.asarray(sol.y, dtype=float).reshape(model.n, -1).T
    t = np.asarray(sol.t, dtype=float)
    if sol.status == 1:  # a terminal event: keep the point where it happened
        for k, ev in enumerate(events):
            if (getattr(ev, "terminal", False) and sol.t_events[k].size
                    and (not t.size or t[-1] < sol.t_events[k][0])):
                t = np.concatenate([t, sol.t_events[k][:1]])
                X = np.vstack([X, sol.y_events[k][:1]])
    names = (["region"] if region is not None else []) + ["singular"] + (
        ["hdot"] if lower is not None else [])
    first = {name: (float(sol.t_events[k][0]) if sol.t_events[k].size else np.inf)
             for k, name in enumerate(names)}
    # an initial state already outside the bounds of hdot is an exit at t0
    N = len(t)
    U = np.full((N, model.m), np.nan)
    H = np.full((N, model.r), np.nan)
    HD = np.full((N, model.r), np.nan)
    DET = np.full(N, np.nan)
    for k, xk in enumerate(X):
        try:
            _, HD[k], U[k], H[k], DET[k] = evaluate(xk)
        except (ValueError, AlgebraicLoopError):  # at the exit point: not defined
            pass
    if lower is not None and N and np.any((HD[0] < lower) | (HD[0] > upper)):
        first["hdot"] = float(t[0])
    message = ""
    if sol.status == 1:
        if np.isfinite(first.get("singular", np.inf)):
            message = (f"the loop matrix became nearly singular (|det| = {det_min:g}) at "
                       f"t = {first['singular']:.4g}")
        elif stop_outside and np.isfinite(first.get("region", np.inf)):
            message = f"the state left the model's region at t = {first['region']:.4g}"
    elif not sol.success:
        message = str(sol.message)
    coordinate, face = (_exit_face(region, sol.y_events[0][0])
                        if np.isfinite(first.get("region", np.inf)) else (None, ""))
    with np.errstate(invalid="ignore"):
        max_abs = np.nanmax(np.abs(HD), axis=0) if np.isfinite(HD).any() else \
            np.full(model.r, np.nan)
    return PlantSimulation(
        t=t, x=X, u=U, h=H, hdot=HD, loop_det=DET,
        region_exit=first.get("region", np.inf), hdot_exit=first.get("hdot", np.inf),
        lower=lower, upper=upper, bounds_from=bounds_from, max_abs_hdot=max_abs,
        min_loop_det=float(np.nanmin(np.abs(DET))) if np.isfinite(DET).any() else np.nan,
        success=bool(sol.success), message=message, region_exit_coordinate=coordinate,
        region_exit_face=face)


def _exit_face(region: np.ndarray, x: np.ndarray) -> tuple[int, str]:
    """The coordinate of ``x`` (a state on the region's boundary) nearest a face of the
    region, relative to the region's width, and that face in words (``"x3 > 0.5"``)."""
    width = region[1] - region[0]
    below, above = (x - region[0]) / width, (region[1] - x) / width
    k = int(np.argmin(np.minimum(below, above)))
    if above[k] <= below[k]:
        return k, f"x{k + 1} > {region[1, k]:g}"
    return k, f"x{k + 1} < {region[0, k]:g}"
