"""Many initial states at once: the transient and the true domain of attraction.

The paper's introduction motivates the law ``u = [K(h) + L(hdot)] x`` (eq. newPDC) by an
"anticipatory behavior, dampening the transient response", and section 3.2 defines the
domain of attraction ``Omega`` (the initial states whose trajectories converge without
leaving the box ``Upsilon`` of eq. hyper_rect) before estimating it by ``Omega*(1)``.
Neither is measured in the paper. This module measures both, by simulating a whole
array of initial states at once:

* :func:`simulate_batch` integrates the closed loop from an ``(N, n)`` array of initial
  states with a fixed-step classical Runge-Kutta scheme; at every stage the algebraic
  loop ``(I_r - G C) hdot = G (A(h) + B(h) K(h)) x`` of
  :mod:`tsfuzzy.simulation` is solved exactly, for all states in one batched solve.
  Along the way it records, per trajectory, the transient figures (settling time, peak
  ``|x| / |x0|``, peak ``|u|``, the integral of ``|u|^2``, this last one integrated as an
  extra state by the same Runge-Kutta scheme) and what ended the trajectory: convergence
  to the origin, leaving the box (and which coordinate left it, on which side), or an
  ill-posed loop. On a plant (``plant=``, input-affine) the state follows the plant's
  field; a plant declared ``vectorized`` is evaluated in one call per stage.
* :func:`basin` runs it from every node of a grid over a two-dimensional box and returns
  the true domain of attraction inside the box on that grid (:class:`Basin`), with the
  time at which each trajectory was decided, so that the area can be read off at any
  horizon up to the simulated one, and on every coarser grid nested in it.
* :func:`coverage` compares an estimate (a mask on the same grid, e.g.
  :attr:`tsfuzzy.doa.LevelSet.mask`) with the true region.

The membership functions and their gradients are needed for many states at once; pass
them as vectorised callables (``membership(X) -> (N, r)``, ``gradient(X) -> (N, r, n)``;
for the paper's example, :func:`tsfuzzy.paper.examples.doa_memberships` and
:func:`tsfuzzy.paper.examples.doa_gradients`).
They are checked against the model's own pointwise :meth:`tsfuzzy.TSModel.memberships`
and :meth:`tsfuzzy.TSModel.gradients` at a few states. Without them the model's
pointwise functions are called state by state (correct, but slow).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from . import _validation
from ._validation import positive_scalar, real_array
from .models import TSModel
from .plant_simulation import check_plant_model
from .plants import Plant
from .results import Design
from .simulation import COND_MAX, Gains

__all__ = [
    "STATUS",
    "Basin",
    "EnsembleResult",
    "basin",
    "coverage",
    "simulate_batch",
]

#: The codes of :attr:`EnsembleResult.status` and :attr:`Basin.status`.
STATUS = {0: "undecided at the horizon", 1: "converged", 2: "left the box",
          3: "ill-posed algebraic loop"}


# -- validation -------------------------------------------------------------------------

def _batch_functions(model: TSModel, membership: Callable | None,
                     gradient: Callable | None, probe: np.ndarray):
    """Vectorised ``h(X)`` (N, r) and ``grad h(X)`` (N, r, n), checked on ``probe``."""
    r, n = model.r, model.n
    for name, fn in (("membership", membership), ("gradient", gradient)):
        if fn is not None and not callable(fn):
            raise TypeError(f"{name} must be a callable of an (N, {n}) array, or None")
    if membership is None:  # vectorised where the model's function broadcasts
        membership = model.memberships_many
    if gradient is None:
        gradient = model.gradients_many
    H = np.asarray(membership(probe), dtype=float)
    G = np.asarray(gradient(probe), dtype=float)
    if H.shape != (len(probe), r):
        raise ValueError(f"membership(X) must return shape (N, {r}) for X of shape (N, {n}), "
                         f"got {H.shape}")
    if G.shape != (len(probe), r, n):
        raise ValueError(f"gradient(X) must return shape (N, {r}, {n}), got {G.shape}")
    for k, x in enumerate(probe):
        if not np.allclose(H[k], model.memberships(x), rtol=1e-10, atol=1e-12):
            raise ValueError(f"membership(X) disagrees with model.memberships at x = {x}")
        if not np.allclose(G[k], model.gradients(x), rtol=1e-10, atol=1e-12):
            raise ValueError(f"gradient(X) disagrees with model.gradients at x = {x}")
    return membership, gradient


# -- the batched closed loop ------------------------------------------------------------

def _field(A, B, K, L, has_l, membership, gradient, X, cond_max, plant=None):
    """``(xdot (N, n), u (N, m), bad (N,))`` of the closed loop at the rows of ``X``.

    With ``plant`` (input-affine) the field is the plant's, ``f(x) + g(x) u``, in place
    of the model's ``A(h) x + B(h) u``; the law still reads the model's memberships.

    The products are taken with the batch axis last (``(n, N)``, ``(n, n, N)``, ...):
    each small matrix product is then a few contiguous vector operations of length N,
    many times faster than ``matmul`` on a stack of tiny matrices.
    """
    N, n = X.shape
    r, m = B.shape[0], B.shape[2]
    Xt = np.ascontiguousarray(X.T)                                  # (n, N)
    Ht = np.ascontiguousarray(np.asarray(membership(X), dtype=float).T)  # (r, N)
    if plant is None:
        Ah = (A.reshape(r, n * n).T @ Ht).reshape(n, n, N)          # A(h)
        Bh = (B.reshape(r, n * m).T @ Ht).reshape(n, m, N)          # B(h)
        Ax = np.einsum("jkN,kN->jN", Ah, Xt)
    else:
        # f(x) (N, n), g(x) (N, n, m); a vectorized plant was checked once, at the start
        F, Gx = plant.affine_terms_many(X, check=False)
        Ax = np.ascontiguousarray(F.T)
        Bh = np.ascontiguousarray(Gx.transpose(1, 2, 0))
    KX = (K.reshape(r * m, n) @ Xt).reshape(r, m, N)                # K_i x
    u = np.einsum("iN,imN->mN", Ht, KX)                             # K(h) x, (m, N)
    bad = np.zeros(N, dtype=bool)
    if has_l:
        G = np.ascontiguousarray(
            np.asarray(gradient(X), dtype=float).transpose(1, 2, 0))  # (r, n, N)
        xd0 = Ax + np.einsum("jmN,mN->jN", Bh, u)
        rhs = np.einsum("wjN,jN->wN", G, xd0)                       # (r, N)
        LX = (L.reshape(r * m, n) @ Xt).reshape(r, m, N)            # L_w x, (r, m, N)
        C = np.einsum("jmN,wmN->jwN", Bh, LX)                       # (n, r, N)
        M = np.eye(r)[:, :, None] - np.einsum("vjN,jwN->vwN", G, C)  # (r, r, N)
        hdot = np.zeros((r, N))
        if r == 2:
            # closed form: inverse = adjugate / det, and |adj|_F = |M|_F
            a, b, c, d = M[0, 0], M[0, 1], M[1, 0], M[1, 1]
            det = a * d - b * c
            with np.errstate(divide="ignore", invalid="ignore"):
                cond = (a * a + b * b + c * c + d * d) / np.abs(det)
            ok = np.isfinite(cond) & (cond <= cond_max)
            safe = np.where(ok, det, 1.0)
            hdot[0] = np.where(ok, (d * rhs[0] - b * rhs[1]) / safe, 0.0)
            hdot[1] = np.where(ok, (a * rhs[1] - c * rhs[0]) / safe, 0.0)
        else:
            Mn = M.transpose(2, 0, 1)                               # (N, r, r)
            det = np.linalg.det(Mn)
            ok = np.abs(det) > 1e-300
            if ok.any():
                Minv = np.linalg.inv(Mn[ok])
                # Frobenius estimate of the condition number, an upper bound of the 2-norm one
                cond = np.linalg.norm(Mn[ok], axis=(1, 2)) * np.linalg.norm(Minv, axis=(1, 2))
                good = np.isfinite(cond) & (cond <= cond_max)
                idx = np.flatnonzero(ok)
                hdot[:, idx[good]] = np.einsum("sij,js->is", Minv[good], rhs[:, idx[good]])
                ok[idx[~good]] = False
        bad = ~ok
        u = u + np.einsum("wN,wmN->mN", hdot, LX)
    xdot = Ax + np.einsum("jmN,mN->jN", Bh, u)
    return np.ascontiguousarray(xdot.T), np.ascontiguousarray(u.T), bad


@dataclass(frozen=True, eq=False)
class EnsembleResult:
    """Outcome of :func:`simulate_batch`, one entry per initial state.

    Attributes
    ----------
    x0 : (N, n) ndarray
        The initial states.
    x_final : (N, n) ndarray
        The state when the trajectory was decided (converged, left the box, loop failed)
        or at the horizon.
    status : (N,) ndarray of int
        Codes of :data:`STATUS`: 0 undecided at the horizon, 1 converged, 2 left the box,
        3 ill-posed algebraic loop.
    decided_at : (N,) ndarray
        Time at which the status was reached (``inf`` for status 0).
    settling_time : (N,) ndarray
        Smallest sampled ``t_s`` with ``|x(t)| <= band |x0|`` at every sample from
        ``t_s`` on (``nan`` if the trajectory is outside the band at the last sample or
        did not converge).
    peak_ratio : (N,) ndarray
        Largest ``|x(t)| / |x0|`` over the samples (Euclidean norms).
    peak_u : (N,) ndarray
        Largest ``|u(t)|`` over the samples.
    energy : (N,) ndarray
        The integral of ``|u(t)|^2`` up to ``decided_at`` (or the horizon).
    t : (k,) ndarray
        Stored sample times (empty unless ``store_every`` was given).
    x : (k, N, n) ndarray
        Stored states (after a trajectory is decided, its last state is repeated).
    u : (k, N, m) ndarray
        Stored control signals (zero after a trajectory is decided).
    t_final : float
        The horizon.
    dt : float
        The step.
    band : float
        The relative band of the settling time.
    exit_coordinate : (N,) ndarray of int
        For a trajectory that left the box (status 2), which coordinate left it: the
        index ``k`` (0-based, the state ``x_{k+1}``) of the one farthest beyond its
        bound, ``|x_k| / xbar_k`` largest, at the first step outside; -1 for the others.
    exit_side : (N,) ndarray of int
        The face it crossed: +1 for ``x_k > xbar_k``, -1 for ``x_k < -xbar_k``, 0 for a
        trajectory that did not leave the box.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> res = tsf.ensemble.simulate_batch(ex.model, gains, [[0.5, 0.5], [-0.5, 1.0]],
    ...                                   t_final=8.0, dt=0.01, box=ex.xbar)
    >>> res.status, [tsf.ensemble.STATUS[s] for s in res.status]
    (array([1, 1]), ['converged', 'converged'])
    >>> bool(np.all(res.peak_ratio >= 1.0)), res.settling_time.shape
    (True, (2,))
    >>> res.exit_coordinate, res.exit_side
    (array([-1, -1]), array([0, 0]))
    """

    x0: np.ndarray
    x_final: np.ndarray
    status: np.ndarray
    decided_at: np.ndarray
    settling_time: np.ndarray
    peak_ratio: np.ndarray
    peak_u: np.ndarray
    energy: np.ndarray
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    t_final: float = 0.0
    dt: float = 0.0
    band: float = 0.02
    exit_coordinate: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int),
                                        repr=False)
    exit_side: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int),
                                  repr=False)


def simulate_batch(model: TSModel, gains: Design | Gains, x0: ArrayLike, t_final: float,
                   dt: float, *, membership: Callable | None = None,
                   gradient: Callable | None = None, box: ArrayLike | None = None,
                   band: float = 0.02, converged: float = 1e-9, store_every: int = 0,
                   cond_max: float = COND_MAX, plant: Plant | None = None,
                   approximate: bool = False) -> EnsembleResult:
    """Integrate the closed loop of eq. closed_loop_new from many initial states at once.

    Classical fourth-order Runge-Kutta with the fixed step ``dt`` on the state and on
    ``J = int |u|^2 dt``; at every stage the algebraic loop of the law is solved exactly,
    for all active states in one batch. A trajectory stops (its status is decided) when
    ``|x_k| <= converged * xbar_k`` for every ``k`` (converged; with ``box=None``,
    ``|x| <= converged``), when some ``|x_k| > xbar_k`` (left the box), or when the loop
    matrix ``I_r - G C`` is singular or has a condition number (Frobenius estimate,
    an upper bound of the 2-norm one) above ``cond_max`` at some stage (ill-posed).

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    gains : Design or Gains
        ``K`` and ``L``, (r, m, n). ``L = 0`` gives the traditional PDC law.
    x0 : (N, n) array_like
        Initial states, one per row (a single (n,) state is accepted).
    t_final : float
        The horizon, > 0.
    dt : float
        The step, > 0 and at most ``t_final``. The scheme is explicit: ``dt`` times the
        largest closed-loop eigenvalue modulus must stay below about 2.8.
    membership : callable, optional
        ``membership(X) -> (N, r)``, the grades at the rows of ``X`` (N, n). Default:
        the model's :meth:`~tsfuzzy.TSModel.memberships_many` (its membership function
        on all rows at once where it broadcasts, else row by row).
    gradient : callable, optional
        ``gradient(X) -> (N, r, n)``, the gradients of the grades at the rows of ``X``.
        Default: :meth:`~tsfuzzy.TSModel.gradients_many`.
    box : (n,) array_like, optional
        Half-widths ``xbar`` of the box; initial states outside it raise.
    band : float, optional
        Relative band of the settling time (2 % by default).
    converged : float, optional
        Relative size (in units of ``xbar``) under which a state counts as converged.
    store_every : int, optional
        Store ``x`` and ``u`` every this many steps (0: store nothing).
    cond_max : float, optional
        Largest accepted condition number of the loop matrix.
    plant : Plant, optional
        An input-affine plant (:meth:`tsfuzzy.plants.Plant.affine`) to simulate in place
        of the TS model: the state follows ``f(x) + g(x) u``, the law reads the model's
        memberships and ``hdot = grad h(x) xdot`` with the plant's ``xdot``, the loop
        ``(I_r - G g(x) [L_1 x, ...]) hdot = G (f(x) + g(x) K(h) x)`` solved in the
        same batch. Keep ``box`` inside the model's region (a sector model is not
        valid outside it). A plant declared ``vectorized`` (its ``f`` and ``g``
        broadcast over an ``(n, N)`` array of states) is checked once, against its
        pointwise evaluation at three of the initial states, and then evaluated by one
        call of ``f`` and one of ``g`` per stage; another plant's functions are tried
        on the batch at every stage and checked there, else evaluated state by state
        (correct, but slow). The model's own memberships and gradients (the defaults)
        are compared with their pointwise evaluation the first time only, as are a
        sector model's premises: with them the batch is fastest. The plant is first
        compared with the model on a sample of its region
        (:func:`tsfuzzy.plant_simulation.check_plant_model`) and refused if they
        disagree, unless ``approximate`` is True.
    approximate : bool, optional
        The model is an approximation of ``plant`` (not an exact model of it): skip the
        comparison, as :func:`tsfuzzy.plant_simulation.simulate_plant` does.

    Returns
    -------
    EnsembleResult

    Raises
    ------
    ValueError
        If ``x0`` has the wrong shape or lies outside the box, a scalar is not > 0,
        the vectorised callables disagree with the model's pointwise functions, a
        plant declared ``vectorized`` does not broadcast over states (the message
        names ``vectorized``), or the plant disagrees with the model on its region.
    TypeError
        If ``model`` is not a :class:`tsfuzzy.TSModel` or ``gains`` not a Design/Gains.

    Examples
    --------
    The same initial state as :func:`tsfuzzy.simulation.simulate`, checked against it:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> res = tsf.ensemble.simulate_batch(ex.model, gains, [[0.5, 0.5]], t_final=1.0,
    ...                                   dt=0.005, store_every=200)
    >>> ref = tsf.simulation.simulate(ex.model, gains, [0.5, 0.5], (0.0, 1.0), t_eval=[1.0])
    >>> res.t, bool(np.allclose(res.x[-1, 0], ref.x[-1], atol=1e-7))
    (array([0., 1.]), True)
    """
    K, L, X0, t_final, dt, box, band, converged, store_every, cond_max = _batch_inputs(
        model, gains, x0, t_final, dt, box, band, converged, store_every, cond_max)
    scale = box if box is not None else np.ones(model.n)
    probe = X0[np.unique(np.linspace(0, len(X0) - 1, 3).astype(int))]
    membership, gradient = _batch_functions(model, membership, gradient, probe)
    A, B = np.asarray(model.A), np.asarray(model.B)
    has_l = bool(np.any(L != 0))
    if plant is not None:
        if not isinstance(plant, Plant):
            raise TypeError(f"plant must be a tsfuzzy.plants.Plant or None, got "
                            f"{type(plant).__name__}")
        if (plant.n, plant.m) != (model.n, model.m):
            raise ValueError(f"plant has n = {plant.n}, m = {plant.m} but the model has "
                             f"n = {model.n}, m = {model.m}")
        if not plant.is_affine:
            raise ValueError("plant must be input-affine (Plant.affine(f, g, n, m)) for "
                             "the batched simulation; tsfuzzy.plant_simulation.simulate_plant "
                             "takes any plant, one initial state at a time")
        if plant.vectorized:  # once: its batched evaluations against the pointwise ones
            plant.affine_terms_many(X0, check=True)
        if not _validation.boolean("approximate", approximate) and model.region is not None:
            check_plant_model(plant, model)

    def f(X):
        return _field(A, B, K, L, has_l, membership, gradient, X, cond_max, plant)

    run = _start(f, X0, scale, band, converged, store_every)
    steps = int(np.ceil(t_final / dt - 1e-9))
    t = 0.0
    for step in range(1, steps + 1):
        h = min(dt, t_final - t)
        store = bool(store_every) and step % store_every == 0
        u_stored = _step(run, f, h, t + h, box, scale, band, converged, store)
        t = t + h
        if store:
            run.ts.append(t)
            run.xs.append(run.X.copy())
            run.us.append(u_stored)
    return _result(run, X0, t, t_final, dt, band)


def _batch_inputs(model, gains, x0, t_final, dt, box, band, converged, store_every,
                  cond_max) -> tuple:
    """The checked arguments of :func:`simulate_batch` (``box`` None or (n,) ndarray)."""
    if not isinstance(model, TSModel):
        raise TypeError(f"model must be a tsfuzzy.TSModel, got {type(model).__name__}")
    if not (model.has_membership and model.has_gradient):
        raise ValueError("model must have membership functions and gradients")
    K, L = _validation.gains(model, gains, "gains")
    n = model.n
    X0 = real_array("x0", x0)
    if X0.ndim == 1:
        X0 = X0[None, :]
    if X0.ndim != 2 or X0.shape[1] != n or X0.shape[0] == 0:
        raise ValueError(f"x0 must have shape (N, {n}) with N >= 1, got shape {X0.shape}")
    t_final = positive_scalar("t_final", t_final)
    dt = positive_scalar("dt", dt)
    if dt > t_final:
        raise ValueError(f"dt must be at most t_final = {t_final}, got {dt}")
    band = positive_scalar("band", band)
    converged = positive_scalar("converged", converged)
    cond_max = positive_scalar("cond_max", cond_max)
    if isinstance(store_every, bool) or not isinstance(store_every, (int, np.integer)) \
            or store_every < 0:
        raise ValueError(f"store_every must be an integer >= 0, got {store_every!r}")
    if box is not None:
        box = real_array("box", box)
        if box.shape != (n,) or np.any(box <= 0):
            raise ValueError(f"box must have shape ({n},) with entries > 0, got {box}")
        if np.any(np.abs(X0) > box):
            raise ValueError("x0 must lie in the box |x_k| <= xbar_k (some rows do not)")
    return K, L, X0, t_final, dt, box, band, converged, store_every, cond_max


@dataclass(eq=False)
class _Run:
    """The running state of :func:`simulate_batch`, one entry per trajectory.

    ``X``, ``J``, ``status``, ``decided``, ``peak_ratio``, ``peak_u`` become the fields of
    :class:`EnsembleResult`; ``last_out`` is the last sample time outside the band;
    ``active`` the indices of the undecided trajectories and ``first`` the field
    ``(xdot, u)`` at their states (the first stage of the next step, FSAL);
    ``exit_coordinate`` and ``exit_side`` where a trajectory left the box; ``ts``,
    ``xs``, ``us`` the stored samples.
    """

    X: np.ndarray
    J: np.ndarray
    status: np.ndarray
    decided: np.ndarray
    peak_ratio: np.ndarray
    peak_u: np.ndarray
    last_out: np.ndarray
    norm0_safe: np.ndarray
    active: np.ndarray
    first: tuple
    m: int
    exit_coordinate: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    exit_side: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    ts: list = field(default_factory=list)
    xs: list = field(default_factory=list)
    us: list = field(default_factory=list)


def _start(f: Callable, X0: np.ndarray, scale: np.ndarray, band: float, converged: float,
           store_every: int) -> _Run:
    """The run at ``t = 0``: the states already converged or with an ill-posed loop."""
    N = len(X0)
    norm0 = np.linalg.norm(X0, axis=1)
    status = np.zeros(N, dtype=int)
    decided = np.full(N, np.inf)
    # last sample time outside the band (the start is outside it unless band >= 1)
    last_out = np.where(band < 1.0, 0.0, -1.0) * np.ones(N)
    status[np.max(np.abs(X0) / scale, axis=1) <= converged] = 1
    decided[status == 1] = 0.0
    k0, u0, bad0 = f(X0)
    status[bad0] = 3
    decided[bad0] = 0.0
    active = np.flatnonzero(status == 0)
    run = _Run(X=X0.copy(), J=np.zeros(N), status=status, decided=decided,
               peak_ratio=np.ones(N), peak_u=np.linalg.norm(u0, axis=1),
               last_out=last_out, norm0_safe=np.where(norm0 > 0, norm0, 1.0),
               active=active, first=(k0[active], u0[active]), m=u0.shape[1],
               exit_coordinate=np.full(N, -1), exit_side=np.zeros(N, dtype=int))
    if store_every:
        run.ts.append(0.0)
        run.xs.append(run.X.copy())
        run.us.append(np.where((status == 0)[:, None], u0, 0.0))
    return run


def _step(run: _Run, f: Callable, h: float, t_new: float, box: np.ndarray | None,
          scale: np.ndarray, band: float, converged: float, store: bool):
    """One Runge-Kutta step of the active trajectories, ``run`` updated in place.

    Returns the control to store at ``t_new`` ((N, m), zero for the decided
    trajectories) if ``store``, else None.
    """
    u_stored = np.zeros((len(run.X), run.m)) if store else None
    active = run.active
    if not active.size:
        return u_stored
    x = run.X[active]
    k1, u1 = run.first
    k2, u2, b2 = f(x + 0.5 * h * k1)
    k3, u3, b3 = f(x + 0.5 * h * k2)
    k4, u4, b4 = f(x + h * k3)
    xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    jn = run.J[active] + h / 6 * ((u1 ** 2).sum(1) + 2 * (u2 ** 2).sum(1)
                                  + 2 * (u3 ** 2).sum(1) + (u4 ** 2).sum(1))
    bad = b2 | b3 | b4
    kn, un, bn = f(xn)
    bad |= bn
    out = np.any(np.abs(xn) > (box if box is not None else np.inf), axis=1) & ~bad
    ok = ~bad & ~out
    run.X[active[ok]] = xn[ok]
    run.J[active[ok]] = jn[ok]
    ratio = np.linalg.norm(xn, axis=1) / run.norm0_safe[active]
    run.peak_ratio[active[ok]] = np.maximum(run.peak_ratio[active[ok]], ratio[ok])
    run.peak_u[active[ok]] = np.maximum(run.peak_u[active[ok]],
                                        np.linalg.norm(un[ok], axis=1))
    run.last_out[active[ok & (ratio > band)]] = t_new
    conv = ok & (np.max(np.abs(xn) / scale, axis=1) <= converged)
    run.status[active[bad]] = 3
    run.status[active[out]] = 2
    if out.any():  # the coordinate farthest beyond its bound, and the face it crossed
        x_out = xn[out]
        k = np.argmax(np.abs(x_out) / box, axis=1)
        run.exit_coordinate[active[out]] = k
        run.exit_side[active[out]] = np.where(x_out[np.arange(len(k)), k] > 0, 1, -1)
    run.status[active[conv]] = 1
    run.decided[active[bad | out | conv]] = t_new
    if store:
        u_stored[active[ok & ~conv]] = un[ok & ~conv]
    still = run.status[active] == 0
    run.first = (kn[still], un[still])
    run.active = active[still]
    return u_stored


def _result(run: _Run, X0: np.ndarray, t: float, t_final: float, dt: float,
            band: float) -> EnsembleResult:
    """The :class:`EnsembleResult` of a run that reached ``t`` (the horizon)."""
    N, n = X0.shape
    status, last_out = run.status, run.last_out
    # settled: inside the band from the sample after the last one outside it on
    still_out = (status == 0) & (last_out >= t - 0.5 * dt)
    settle = np.where(((status == 1) | (status == 0)) & ~still_out,
                      np.where(last_out < 0, 0.0, last_out + dt), np.nan)
    return EnsembleResult(
        x0=X0, x_final=run.X.copy(), status=status, decided_at=run.decided,
        settling_time=settle, peak_ratio=run.peak_ratio, peak_u=run.peak_u, energy=run.J,
        t=np.array(run.ts), x=np.array(run.xs).reshape(len(run.xs), N, n),
        u=np.array(run.us).reshape(len(run.us), N, run.m), t_final=t_final, dt=dt,
        band=band, exit_coordinate=run.exit_coordinate, exit_side=run.exit_side)


# -- the true domain of attraction --------------------------------------------------------

def _weights(res: int) -> np.ndarray:
    """Trapezoid weights of ``res`` nodes spanning [-1, 1] (edges count half)."""
    w = np.ones(res)
    w[[0, -1]] = 0.5
    return w


@dataclass(frozen=True, eq=False)
class Basin:
    """The true domain of attraction inside a box, on a grid, from :func:`basin`.

    The grid is that of :func:`tsfuzzy.doa.level_set` at the same resolution (nodes
    ``x1``, ``x2`` spanning the box, edges included), so that :attr:`mask` and a
    :attr:`tsfuzzy.doa.LevelSet.mask` can be compared node by node.

    Attributes
    ----------
    x1, x2 : (N1,), (N2,) ndarray
        Grid coordinates.
    status : (N2, N1) ndarray of int
        The :data:`STATUS` code of the trajectory from each node, ``status[j, i]`` at
        ``(x1[i], x2[j])``.
    decided_at : (N2, N1) ndarray
        When it was decided (``inf`` if undecided at the horizon).
    mask : (N2, N1) bool ndarray
        Nodes whose trajectory converged within the box by the horizon.
    area : float
        Area of the region: trapezoid weights of the nodes in ``mask`` (an edge node
        counts half, a corner a quarter) times the cell area.
    resolution : int
        Nodes per axis.
    xbar : (2,) ndarray
        The box.
    t_final, dt : float
        Horizon and step of the simulation.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.zeros((2, 1, 2)))
    >>> b = tsf.ensemble.basin(ex.model, gains, ex.xbar, resolution=11, t_final=6.0,
    ...                        dt=0.02)
    >>> b.mask.shape, bool(b.mask[5, 5]), bool(0 < b.area < 4 * ex.xbar.prod())
    ((11, 11), True, True)
    >>> b.coarsened(2).resolution, round(b.area_at(6.0) - b.area, 12)
    (6, 0.0)
    """

    x1: np.ndarray
    x2: np.ndarray
    status: np.ndarray = field(repr=False)
    decided_at: np.ndarray = field(repr=False)
    mask: np.ndarray = field(repr=False)
    area: float
    resolution: int
    xbar: np.ndarray
    t_final: float
    dt: float

    def area_at(self, horizon: float) -> float:
        """The area of the region had the simulation stopped at ``horizon``.

        Parameters
        ----------
        horizon : float
            At most ``t_final``.

        Returns
        -------
        float

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> ex = examples.doa_example()
        >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
        ...                              L=np.zeros((2, 1, 2)))
        >>> b = tsf.ensemble.basin(ex.model, gains, ex.xbar, resolution=11, t_final=6.0,
        ...                        dt=0.02)
        >>> bool(b.area_at(1.0) <= b.area_at(6.0))
        True
        """
        horizon = positive_scalar("horizon", horizon)
        if horizon > self.t_final + 1e-12:
            raise ValueError(f"horizon must be at most t_final = {self.t_final}")
        m = (self.status == 1) & (self.decided_at <= horizon + 1e-12)
        return self._area(m)

    def _area(self, m: np.ndarray) -> float:
        res = self.resolution
        dx1 = 2 * self.xbar[0] / (res - 1)
        dx2 = 2 * self.xbar[1] / (res - 1)
        return float(np.outer(_weights(res), _weights(res))[m].sum() * dx1 * dx2)

    def coarsened(self, factor: int) -> Basin:
        """The same region on the grid of every ``factor``-th node (nested in this one).

        Parameters
        ----------
        factor : int
            ``resolution - 1`` must be divisible by it.

        Returns
        -------
        Basin

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> ex = examples.doa_example()
        >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
        ...                              L=np.zeros((2, 1, 2)))
        >>> b = tsf.ensemble.basin(ex.model, gains, ex.xbar, resolution=9, t_final=2.0,
        ...                        dt=0.05)
        >>> c = b.coarsened(4)
        >>> c.resolution, bool(np.array_equal(c.mask, b.mask[::4, ::4]))
        (3, True)
        """
        if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) \
                or factor < 1 or (self.resolution - 1) % factor:
            raise ValueError(f"factor must be a positive integer dividing resolution - 1 "
                             f"= {self.resolution - 1}, got {factor!r}")
        s = slice(None, None, int(factor))
        res = (self.resolution - 1) // int(factor) + 1
        status, dec, mask = self.status[s, s], self.decided_at[s, s], self.mask[s, s]
        area = float(np.outer(_weights(res), _weights(res))[mask].sum()
                     * (2 * self.xbar[0] / (res - 1)) * (2 * self.xbar[1] / (res - 1)))
        return Basin(x1=self.x1[s], x2=self.x2[s], status=status, decided_at=dec,
                     mask=mask, area=area, resolution=res, xbar=self.xbar,
                     t_final=self.t_final, dt=self.dt)


def basin(model: TSModel, gains: Design | Gains, xbar: ArrayLike, resolution: int,
          t_final: float, dt: float, *, membership: Callable | None = None,
          gradient: Callable | None = None, converged: float = 1e-6,
          cond_max: float = COND_MAX, plant: Plant | None = None,
          approximate: bool = False) -> Basin:
    """The true domain of attraction inside the box ``|x_k| <= xbar_k``, for ``n = 2``.

    Simulates (:func:`simulate_batch`) the closed loop from every node of a
    ``resolution x resolution`` grid spanning the box, and keeps the nodes whose
    trajectory converges (``|x_k| <= converged * xbar_k``) without leaving the box and
    with a well-posed algebraic loop, within the horizon ``t_final``.

    Parameters
    ----------
    model : TSModel
        With membership functions, gradients and ``n = 2``.
    gains : Design or Gains
        ``K`` and ``L`` of the law.
    xbar : (2,) array_like
        The box, > 0.
    resolution : int
        Odd number of nodes per axis, >= 5 (the origin is a node).
    t_final : float
        The horizon.
    dt : float
        The step of the Runge-Kutta scheme.
    membership : callable, optional
        As in :func:`simulate_batch`.
    gradient : callable, optional
        As in :func:`simulate_batch`.
    converged : float, optional
        As in :func:`simulate_batch`.
    cond_max : float, optional
        As in :func:`simulate_batch`.
    plant : Plant, optional
        As in :func:`simulate_batch`: the true domain of attraction of the law on the
        plant, not on the model.
    approximate : bool, optional
        As in :func:`simulate_batch`.

    Returns
    -------
    Basin

    Raises
    ------
    ValueError
        If ``n != 2``, ``xbar`` is not > 0, or ``resolution`` is not an odd integer >= 5.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> b = tsf.ensemble.basin(ex.model, gains, ex.xbar, resolution=11, t_final=6.0,
    ...                        dt=0.02)
    >>> set(b.status.ravel().tolist()) <= {0, 1, 2, 3}, b.x1.shape
    (True, (11,))
    """
    if not isinstance(model, TSModel):
        raise TypeError(f"model must be a tsfuzzy.TSModel, got {type(model).__name__}")
    if model.n != 2:
        raise ValueError(f"basin works for n = 2 states only, this model has n = {model.n}")
    xbar = real_array("xbar", xbar)
    if xbar.shape != (2,) or np.any(xbar <= 0):
        raise ValueError(f"xbar must have shape (2,) with entries > 0, got {xbar}")
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) \
            or resolution < 5 or resolution % 2 == 0:
        raise ValueError(f"resolution must be an odd integer >= 5 (so the origin is a grid "
                         f"node), got {resolution!r}")
    res = int(resolution)
    x1 = np.linspace(-xbar[0], xbar[0], res)
    x2 = np.linspace(-xbar[1], xbar[1], res)
    X1, X2 = np.meshgrid(x1, x2)
    pts = np.column_stack([X1.ravel(), X2.ravel()])
    out = simulate_batch(model, gains, pts, t_final, dt, membership=membership,
                         gradient=gradient, box=xbar, converged=converged,
                         cond_max=cond_max, plant=plant, approximate=approximate)
    status = out.status.reshape(res, res)
    dec = out.decided_at.reshape(res, res)
    mask = status == 1
    area = float(np.outer(_weights(res), _weights(res))[mask].sum()
                 * (x1[1] - x1[0]) * (x2[1] - x2[0]))
    return Basin(x1=x1, x2=x2, status=status, decided_at=dec, mask=mask, area=area,
                 resolution=res, xbar=xbar, t_final=float(t_final), dt=float(dt))


def coverage(region: Basin, estimate: ArrayLike) -> dict[str, float]:
    """How an estimate (a mask on the same grid) relates to the true region.

    Parameters
    ----------
    region : Basin
        The true region.
    estimate : (N2, N1) bool array_like
        The nodes of the estimate, on the grid of ``region`` (e.g. the ``mask`` of
        :func:`tsfuzzy.doa.level_set` at the same resolution and box).

    Returns
    -------
    dict of str to float
        ``"estimate_area"``; ``"covered"``, the share of the region's area inside the
        estimate; ``"outside"``, the share of the estimate's area outside the region
        (0 for a valid inner estimate).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.zeros((2, 1, 2)))
    >>> b = tsf.ensemble.basin(ex.model, gains, ex.xbar, resolution=11, t_final=6.0,
    ...                        dt=0.02)
    >>> cov = tsf.ensemble.coverage(b, b.mask)
    >>> round(cov["covered"], 12), cov["outside"]
    (1.0, 0.0)
    """
    if not isinstance(region, Basin):
        raise TypeError(f"region must be a tsfuzzy.ensemble.Basin, got "
                        f"{type(region).__name__}")
    est = np.asarray(estimate)
    if est.shape != region.mask.shape:
        raise ValueError(f"estimate must have the grid's shape {region.mask.shape}, got "
                         f"{est.shape}")
    if est.dtype != bool:
        raise TypeError("estimate must be a boolean mask")
    a_est = region._area(est)
    both = region._area(est & region.mask)
    return {"estimate_area": a_est,
            "covered": both / region.area if region.area > 0 else float("nan"),
            "outside": (a_est - both) / a_est if a_est > 0 else 0.0}
