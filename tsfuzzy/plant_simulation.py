"""A design's closed loop on the plant itself.

:func:`simulate_plant` closes the loop of a design on a :class:`tsfuzzy.plants.Plant`:
the controller evaluates the model's memberships ``h(x)`` and the law
``u = [K(h) + L(hdot)] x`` (eq-new-pdc), with ``hdot = grad h(x) xdot`` and ``xdot`` the
*plant's*. The algebraic loop is solved as for the TS model (:mod:`tsfuzzy.simulation`):
for an input-affine plant it is the linear system
``(I_r - G g(x) [L_1 x, ..., L_r x]) hdot = G (f(x) + g(x) K(h) x)``; for a general
plant, Newton's iteration on ``u`` solves that same linear system with ``f`` linearised
in ``u`` (``df/du`` by central differences) until ``u`` settles.

Before integrating, the plant is compared with the model it is simulated for: the
plant's field ``f(x, u)`` against the model's ``A(h(x)) x + B(h(x)) u`` on a sample of
the model's region (a grid and seeded random points, a few inputs at each). A plant that
disagrees by more than :data:`MODEL_CHECK_TOL`, relative to the size of the field on the
sample, is refused with the worst point named; a model meant as an approximation of the
plant (the pendulum's two-rule model) is declared so with ``approximate=True``, which
skips the comparison. The sample is evidence that the model is the plant, not a proof;
the result records what was done (``PlantSimulation.model_check``).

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

__all__ = ["DET_MIN", "MODEL_CHECK_TOL", "PlantSimulation", "check_plant_model",
           "simulate_plant"]

#: The integration stops when ``|det(I_r - G C)|`` falls below this (the law is not
#: defined where the loop matrix is singular).
DET_MIN = 1e-6

#: The largest relative disagreement between the plant's field and the model's dynamics
#: that :func:`simulate_plant` accepts on its sample of the model's region:
#: ``max |f(x, u) - A(h(x)) x - B(h(x)) u| / S`` over the sample, with ``S`` the largest
#: entry of either field there. A model that is the plant (a sector model on its region,
#: where its premise bounds hold) differs from its plant by rounding, about ``1e-15`` of ``S``; a model of another plant (a
#: sign flipped, a parameter changed by a part in a thousand) by far more than this.
MODEL_CHECK_TOL = 1e-6

_NEWTON_ITERATIONS = 50

# the sample of the model check: a grid of k^n nodes (k = 5, 4 or 3, the largest with
# at most _CHECK_GRID nodes; beyond, _CHECK_GRID nodes of the 3^n grid drawn at random)
# and _CHECK_RANDOM uniform points, all drawn from a generator seeded with _CHECK_SEED
_CHECK_GRID = 256
_CHECK_RANDOM = 64
_CHECK_SEED = 0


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


# -- the plant against the model -------------------------------------------------------

def _check_sample(region: np.ndarray) -> np.ndarray:
    """``(N, n)`` states of the region: a grid of ``k^n`` nodes and seeded random points."""
    lo, hi = region
    n = lo.size
    rng = np.random.default_rng(_CHECK_SEED)
    k = next((k for k in (5, 4, 3) if k ** n <= _CHECK_GRID), None)
    if k is not None:
        axes = [np.linspace(lo[j], hi[j], k) for j in range(n)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    else:  # n >= 6: nodes of the 3^n grid drawn at random, and the centre
        steps = rng.integers(0, 3, size=(_CHECK_GRID - 1, n)) / 2.0
        grid = np.vstack([(lo + hi) / 2.0, lo + steps * (hi - lo)])
    return np.vstack([grid, lo + rng.random((_CHECK_RANDOM, n)) * (hi - lo)])


def _plant_terms(plant: Plant, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``f(X)`` (N, n) and ``g(X)`` (N, n, m) of an input-affine plant: batched where the
    plant allows it, else state by state (a plant declared vectorized whose functions do
    not broadcast is evaluated pointwise, as the closed loop evaluates it)."""
    try:
        return plant.affine_terms_many(X)
    except ValueError:
        if not plant.vectorized:
            raise
    F = np.array([plant.drift(x) for x in X]).reshape(X.shape)
    G = np.array([plant.input_matrix(x) for x in X]).reshape(*X.shape, plant.m)
    return F, G


def _plant_fields(plant: Plant, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``f(x, u)`` (N, q, n) at states ``X`` (N, n) and inputs ``U`` (q, m), every pair."""
    N, q = X.shape[0], U.shape[0]
    if plant.is_affine:
        F, G = _plant_terms(plant, X)
        return F[:, None, :] + np.einsum("kij,qj->kqi", G, U)
    XX, UU = np.repeat(X, q, axis=0), np.tile(U, (N, 1))
    try:
        out = plant.field_many(XX, UU)
    except ValueError:
        if not plant.vectorized:
            raise
        out = np.array([plant.field_unchecked(x, u) for x, u in zip(XX, UU)])
    return out.reshape(N, q, plant.n)


def check_plant_model(plant: Plant, model: TSModel) -> str:
    """Compare a plant's field with a TS model's dynamics on a sample of the model's region.

    The plant's ``f(x, u)`` against ``A(h(x)) x + B(h(x)) u`` at a grid of the region and
    seeded random points, with the inputs ``0`` and ``+-s_j e_j`` (``s_j`` of the plant's
    size). A sample: evidence that the model is the plant, not a proof
    (:mod:`tsfuzzy.equations` proves the identity of a sector model with its plant).

    Parameters
    ----------
    plant : Plant
    model : TSModel
        With memberships and a ``region``; ``n`` and ``m`` those of the plant.

    Returns
    -------
    str
        What was compared and the largest relative disagreement found.

    Raises
    ------
    ValueError
        If the largest relative disagreement exceeds :data:`MODEL_CHECK_TOL`, naming the
        worst point, the input and both fields; or if the model states no region.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> well = examples.double_well()
    >>> tsf.plant_simulation.check_plant_model(well.plant, well.sector.model)[:40]
    'the model agrees with the plant on a sam'
    """
    if model.region is None:
        raise ValueError("model states no region: the plant cannot be compared with it")
    X = _check_sample(model.region)
    try:
        H = model.memberships_many(X)                               # (N, r)
        # the inputs: 0 and +-s_j e_j, with s_j the input whose effect through the
        # model's largest entry of B_i[:, j] equals the plant's largest drift entry on
        # the sample (an input of the plant's size)
        f0 = _plant_fields(plant, X, np.zeros((1, model.m)))[:, 0]
        size = float(np.abs(f0).max()) or 1.0
        column = np.abs(model.B).max(axis=(0, 1))                   # (m,)
        s = np.array([size / c if c > 0 else 1.0 for c in column])
        U = np.vstack([np.zeros(model.m), np.diag(s), -np.diag(s)])  # (q, m), q = 1 + 2m
        F = np.concatenate([f0[:, None], _plant_fields(plant, X, U[1:])], axis=1)
    except Exception as exc:
        exc.add_note("tsfuzzy: raised while simulate_plant compared the plant with the "
                     "model on a sample of the model's region (approximate=True skips "
                     "the comparison)")
        raise
    drift = np.einsum("kr,rij,kj->ki", H, model.A, X)              # (N, n)
    Bh = np.einsum("kr,rij->kij", H, model.B)                       # (N, n, m)
    M = drift[:, None, :] + np.einsum("kij,qj->kqi", Bh, U)         # (N, q, n)
    scale = max(float(np.abs(F).max()), float(np.abs(M).max()))
    error = np.abs(F - M).max(axis=2)                               # (N, q)
    worst = np.unravel_index(int(np.argmax(error)), error.shape)
    rel = float(error[worst]) / scale if scale > 0 else 0.0
    if rel > MODEL_CHECK_TOL:
        k, j = worst
        shown, tol = _validation.comparable(rel, MODEL_CHECK_TOL)
        with np.printoptions(precision=6, floatmode="maxprec"):
            raise ValueError(
                f"the plant {plant.name!r} disagrees with the model at x = {X[k]}, u = "
                f"{U[j]}: the plant's f(x, u) = {F[k, j]}, the model's A(h(x)) x + "
                f"B(h(x)) u = {M[k, j]} (relative disagreement {shown} > MODEL_CHECK_TOL"
                f" = {tol}, relative to the largest entry of either field, {scale:.6g}, "
                f"on a sample of {X.shape[0]} points of the model's region, "
                f"{U.shape[0]} inputs at each); if the model is an approximation of "
                f"the plant, pass approximate=True to simulate it on the plant all "
                f"the same")
    return (f"the model agrees with the plant on a sample of {X.shape[0]} points of its "
            f"region, {U.shape[0]} inputs at each (largest relative disagreement "
            f"{rel:.1g}, tolerance {MODEL_CHECK_TOL:g}): evidence, not a proof")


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
    model_check : str
        What was checked of the plant against the model before integrating: ``"the
        model agrees with the plant on a sample of N points of its region, ..."``
        (the largest relative disagreement found and :data:`MODEL_CHECK_TOL`; a
        sample is evidence, not a proof), ``"skipped: the model is declared an
        approximation of the plant (approximate=True)"``, or ``"no region: not
        checked ..."`` for a model that states no region. ``""`` for a result built by
        hand.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> d = tsf.design_quadratic(ex.approximation)
    >>> res = tsf.simulate_plant(ex.plant, d, [np.radians(60.0), 0.0], (0.0, 3.0),
    ...                          approximate=True)
    >>> res.ok, res.region_exit, res.bounds_from
    (True, inf, 'none: the design assumes no bound on hdot')
    >>> bool(abs(res.x[-1, 0]) < 1e-2)
    True
    >>> res.region_exit_coordinate, res.region_exit_face
    (None, '')
    >>> res.model_check
    'skipped: the model is declared an approximation of the plant (approximate=True)'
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
    model_check: str = field(default="", repr=False)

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
                   det_min: float = DET_MIN, approximate: bool = False,
                   **solve_ivp_kwargs: Any) -> PlantSimulation:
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
    approximate : bool, optional
        Whether the model is declared an approximation of the plant (as the
        pendulum's two-rule linearisation is), to be simulated on the plant all the
        same. By default (False) the plant's field ``f(x, u)`` is first compared with
        the model's ``A(h(x)) x + B(h(x)) u`` on a sample of the model's region: the
        nodes of a grid (``5^n``, ``4^n`` or ``3^n`` nodes, at most 256) and 64 seeded
        random points, each with the inputs ``0`` and ``+-s_j e_j`` (``s_j`` an input
        of the plant's size: the plant's largest drift entry on the sample over the
        model's largest entry of ``B_i[:, j]``). A largest disagreement above
        :data:`MODEL_CHECK_TOL`, relative to the largest entry of either field on the
        sample, is refused. With True, or for a model without a region, the comparison
        is skipped; ``PlantSimulation.model_check`` records which.
    **solve_ivp_kwargs
        Passed to ``scipy.integrate.solve_ivp``; defaults ``rtol=1e-8``,
        ``atol=1e-10``, ``method="RK45"``.

    Returns
    -------
    PlantSimulation
        With ``region_exit`` and, for it, which coordinate left the region and through
        which face (``region_exit_coordinate``, ``region_exit_face``), and what was
        checked of the plant against the model (``model_check``).

    Raises
    ------
    TypeError
        If ``plant`` is not a :class:`Plant`, or no model is given or found, or
        ``approximate`` or ``stop_outside`` is not a bool.
    ValueError
        If the sizes of plant, model and gains differ, ``x0`` lies outside the region or
        has the wrong shape, or ``t_span`` is not increasing. If the plant disagrees
        with the model on the sample of its region (without ``approximate=True``): the
        message names the worst state ``x``, the input ``u``, both fields there and
        the relative disagreement. An exception of the plant's own functions
        propagates, with a note naming the state.

    Notes
    -----
    The comparison with the model is evidence that the model is the plant on its
    region, not a proof: a disagreement between the sampled points goes unseen. It
    costs about ``(1 + 2m) N`` evaluations of the plant's field (``N <= 320`` states),
    one batched call for a plant whose functions broadcast.

    Exits are located by ``solve_ivp``'s events: the region's faces, ``hdot_k`` at
    ``lower_k`` or ``upper_k`` (non-terminal) and ``|det| = det_min`` (terminal). The
    maxima (``max_abs_hdot``, ``min_loop_det``) are over the stored times only.

    Examples
    --------
    The pendulum from 80 degrees under Theorem 2's design for the two-rule model, with
    the plant's ``hdot`` watched against the ``phi = 1`` the design assumed. The
    two-rule model is an approximation of the pendulum, declared so:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> d = tsf.design_global(ex.approximation, alpha=0.05, phi=1.0)
    >>> res = tsf.simulate_plant(ex.plant, d, [np.radians(80.0), 0.0], (0.0, 3.0),
    ...                          approximate=True)
    >>> res.bounds_from, res.upper
    ("the design's derivative vertices", array([1., 1.]))
    >>> bool(res.max_abs_hdot.max() > 0), res.min_loop_det > 0
    (True, True)

    The double well's sector model is the plant on its region (its identity with the
    plant by SymPy simplification, its premise bounds by interval arithmetic with branch
    and bound, both from its equations), and passes the
    comparison; the same plant with the sign of its input flipped is refused:

    >>> well = examples.double_well()
    >>> d = tsf.design_quadratic(well.sector.model)
    >>> res = tsf.simulate_plant(well.plant, d, [0.5, 0.0], (0.0, 1.0))
    >>> res.model_check.startswith("the model agrees with the plant on a sample of 89")
    True
    >>> flipped = tsf.plants.Plant(lambda x, u: well.plant.field(x, -u), 2, 1,
    ...                            name="flipped")
    >>> tsf.simulate_plant(flipped, d, [0.5, 0.0], (0.0, 1.0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: the plant 'flipped' disagrees with the model at x = [...], u = [...]: ...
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
    approximate = _validation.boolean("approximate", approximate)
    region = model.region
    if region is not None and not model.in_region(x0):
        raise ValueError(f"x0 = {x0} lies outside the model's region "
                         f"{region[0]} <= x <= {region[1]}")
    if approximate:
        model_check = ("skipped: the model is declared an approximation of the plant "
                       "(approximate=True)")
    elif region is None:
        model_check = ("no region: not checked (the model states no region on which "
                       "to compare it with the plant)")
    else:
        model_check = check_plant_model(plant, model)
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
        region_exit_face=face, model_check=model_check)


def _exit_face(region: np.ndarray, x: np.ndarray) -> tuple[int, str]:
    """The coordinate of ``x`` (a state on the region's boundary) nearest a face of the
    region, relative to the region's width, and that face in words (``"x3 > 0.5"``)."""
    width = region[1] - region[0]
    below, above = (x - region[0]) / width, (region[1] - x) / width
    k = int(np.argmin(np.minimum(below, above)))
    if above[k] <= below[k]:
        return k, f"x{k + 1} > {region[1, k]:g}"
    return k, f"x{k + 1} < {region[0, k]:g}"
