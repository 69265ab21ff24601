"""Closed-loop simulation of the new PDC law ``u = [K(h) + L(hdot)] x`` (eq-new-pdc).

The law closes an algebraic loop: ``u`` needs ``hdot``, ``hdot = grad h(x) xdot``
(section 3.2) needs ``xdot``, and ``xdot = A(h)x + B(h)u`` needs ``u``. Writing
``G = grad h(x)`` (r, n) and ``C = B(h) [L_1 x, ..., L_r x]`` (n, r), the loop is the
r x r linear system

    (I_r - G C) hdot = G (A(h) + B(h) K(h)) x,

solved exactly at every evaluation by :func:`solve_hdot`. Where ``I_r - G C`` is
singular or ill-conditioned the law is not defined. The paper's condition
``|1 - grad h_v B(h) L_v x| >= mu_v`` (eq-xiuq) bounds only the diagonal of ``I_r - G C``:
with two rules, or one input, ``G C`` has rank one and the determinant is at least
``sum(mu) - (r - 1)``, so ``mu_1 + mu_2 > 1`` keeps two rules well posed on
``Omega*(1)``; for more rules and inputs it is a hypothesis of its own
(``LocalDesign.well_posed``, chapter 5). :func:`simulate` integrates the loop with ``scipy.integrate.solve_ivp``
and stops at an event when the state leaves the box of eq-hyper-rect.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from . import _validation
from ._validation import real_array
from .models import TSModel, blend, check_model

__all__ = [
    "COND_MAX",
    "AlgebraicLoopError",
    "Gains",
    "SimulationResult",
    "closed_loop",
    "closed_loop_field",
    "loop_matrix",
    "loop_system",
    "simulate",
    "solve_hdot",
    "solve_loop",
]

#: Largest condition number of ``I_r - G C`` accepted by :func:`solve_hdot`.
COND_MAX = 1e12


class AlgebraicLoopError(ValueError):
    """The algebraic loop ``(I - G C) hdot = G (A + B K) x`` is singular at a state.

    Examples
    --------
    It is a ``ValueError``, so code that catches bad inputs catches it too:

    >>> import tsfuzzy as tsf
    >>> issubclass(tsf.simulation.AlgebraicLoopError, ValueError)
    True
    """


@dataclass(frozen=True)
class Gains:
    """The gains of the law ``u = [K(h) + L(hdot)] x``, and optionally ``P``.

    Use it to simulate or audit matrices that do not come from a :class:`Design`
    (for example gains printed in a paper).

    Attributes
    ----------
    K : (r, m, n) ndarray
    L : (r, m, n) ndarray
    P : (r, n, n) ndarray or None

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> gains.K.shape, gains.P is None
    ((2, 1, 2), True)
    >>> ex = examples.doa_example()
    >>> tsf.simulation.solve_hdot(ex.model, gains, [0.0, 0.0])
    array([0., 0.])
    """

    K: np.ndarray
    L: np.ndarray
    P: np.ndarray | None = None


def _gains(model: TSModel, design: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(K, L)`` of a Design or Gains, checked against the model's sizes."""
    return _validation.gains(model, design, "design")


def loop_system(G: np.ndarray, drift: np.ndarray, Bx: np.ndarray, Kh: np.ndarray,
                L: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(M, rhs)`` of the algebraic loop ``M hdot = rhs`` of the new law at one state.

    For ``xdot = drift + Bx u`` with ``u = [K(h) + L(hdot)] x`` and ``hdot = G xdot``:
    ``M = I_r - G Bx [L_1 x, ..., L_r x]`` and ``rhs = G (drift + Bx K(h) x)``. For the
    TS model ``drift = A(h) x`` and ``Bx = B(h)``; for a plant ``f(x) + g(x) u``,
    ``drift = f(x)`` and ``Bx = g(x)`` (:mod:`tsfuzzy.plants`). The arrays are used as
    they are (callers check them).

    Parameters
    ----------
    G : (r, n) ndarray
        The membership gradients at ``x``.
    drift : (n,) ndarray
        The drift at ``x``.
    Bx : (n, m) ndarray
        The input matrix at ``x``.
    Kh : (m, n) ndarray
        ``K(h(x))``.
    L : (r, m, n) ndarray
        The derivative gains.
    x : (n,) ndarray
        The state.

    Returns
    -------
    M : (r, r) ndarray
    rhs : (r,) ndarray

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy.simulation import loop_system
    >>> G = np.array([[0.5, 0.0], [-0.5, 0.0]])
    >>> M, rhs = loop_system(G, np.array([1.0, 0.0]), np.array([[1.0], [0.0]]),
    ...                      np.zeros((1, 2)), np.zeros((2, 1, 2)), np.array([1.0, 0.0]))
    >>> M, rhs
    (array([[1., 0.],
           [0., 1.]]), array([ 0.5, -0.5]))
    """
    C = Bx @ (L @ x).T  # (n, r): column w is Bx L_w x
    return np.eye(G.shape[0]) - G @ C, G @ (drift + Bx @ (Kh @ x))


def solve_loop(M: np.ndarray, rhs: np.ndarray, x: np.ndarray, has_l: bool) -> np.ndarray:
    """``hdot`` from ``M hdot = rhs`` (:func:`loop_system`), refusing an ill-posed loop.

    Parameters
    ----------
    M : (r, r) ndarray
    rhs : (r,) ndarray
    x : (n,) ndarray
        The state, named in the error.
    has_l : bool
        Whether the law has a derivative gain; without one ``M = I`` and ``rhs`` is
        returned as it is.

    Returns
    -------
    (r,) ndarray
        ``hdot``.

    Raises
    ------
    AlgebraicLoopError
        If the condition number of ``M`` is not finite or exceeds :data:`COND_MAX`.

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy.simulation import solve_loop
    >>> solve_loop(np.array([[2.0, 0.0], [0.0, 2.0]]), np.array([1.0, -1.0]),
    ...            np.zeros(2), True)
    array([ 0.5, -0.5])
    """
    if not has_l:
        return rhs
    sv = np.linalg.svd(M, compute_uv=False)  # np.linalg.cond(M), without its overhead
    cond = sv[0] / sv[-1] if sv[-1] > 0 else np.inf
    if not np.isfinite(cond) or cond > COND_MAX:
        raise AlgebraicLoopError(
            f"the algebraic loop of the law u = [K(h) + L(hdot)] x is ill-posed at the "
            f"state x = {x}: the matrix I - grad h B(h) [L_1 x ... L_r x] has condition "
            f"number {cond:.3g} (> {COND_MAX:g})")
    return np.linalg.solve(M, rhs)


def _loop(model: TSModel, K: np.ndarray, L: np.ndarray, x: np.ndarray):
    """``(M, rhs, h, A(h), B(h), K(h))`` of the loop ``M hdot = rhs`` at state ``x``."""
    h = model.memberships(x)
    G = model.gradients(x)
    Ah, Bh = model.A_of(h), model.B_of(h)
    Kh = blend(h, K)
    M, rhs = loop_system(G, Ah @ x, Bh, Kh, L, x)
    return M, rhs, h, Ah, Bh, Kh


def loop_matrix(model: TSModel, design: Any, x: ArrayLike) -> np.ndarray:
    """The matrix ``I_r - grad h(x) B(h) [L_1 x, ..., L_r x]`` of the algebraic loop.

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    design : Design or Gains
    x : (n,) array_like

    Returns
    -------
    (r, r) ndarray
        Its diagonal entries are ``1 - grad h_v B(h) L_v x``, the quantities that the
        paper keeps ``>= mu_v`` in absolute value.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> tsf.simulation.loop_matrix(ex.model, gains, [0.0, 0.0])  # no loop at the origin
    array([[1., 0.],
           [0., 1.]])
    >>> M = tsf.simulation.loop_matrix(ex.model, gains, [0.5, 0.5])
    >>> M.shape, bool(np.all(np.abs(np.diag(M)) >= 0.83))
    ((2, 2), True)
    """
    model = check_model(model)
    K, L = _gains(model, design)
    return _loop(model, K, L, model.state(x))[0]


def _solve(model: TSModel, K: np.ndarray, L: np.ndarray, x: np.ndarray) -> np.ndarray:
    M, rhs, *_ = _loop(model, K, L, x)
    return solve_loop(M, rhs, x, bool(np.any(L)))


def solve_hdot(model: TSModel, design: Any, x: ArrayLike) -> np.ndarray:
    """The membership derivatives ``hdot`` of the closed loop at ``x``, exactly.

    Solves ``(I_r - G C) hdot = G (A(h) + B(h) K(h)) x`` with ``G = grad h(x)`` and
    ``C = B(h) [L_1 x, ..., L_r x]``; this is ``hdot = G xdot`` with
    ``xdot = A(h)x + B(h)[K(h) + L(hdot)]x`` written out.

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    design : Design or Gains
        Supplies ``K`` and ``L``, both (r, m, n).
    x : (n,) array_like

    Returns
    -------
    (r,) ndarray

    Raises
    ------
    AlgebraicLoopError
        (a ``ValueError``) naming the state ``x`` if ``I_r - G C`` is singular or its
        condition number exceeds :data:`COND_MAX`.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> hdot = tsf.simulation.solve_hdot(ex.model, gains, [0.5, 0.5])
    >>> hdot.shape, bool(abs(hdot.sum()) < 1e-12)  # the grades sum to one, so hdot to zero
    ((2,), True)
    """
    model = check_model(model)
    K, L = _gains(model, design)
    return _solve(model, K, L, model.state(x))


def _field(model: TSModel, K: np.ndarray, L: np.ndarray, x: np.ndarray):
    """``(xdot, hdot, u)`` at state ``x`` (h, A(h), B(h), K(h) evaluated once)."""
    M, rhs, _, Ah, Bh, Kh = _loop(model, K, L, x)
    hdot = solve_loop(M, rhs, x, bool(np.any(L)))
    u = (Kh + blend(hdot, L)) @ x
    xdot = Ah @ x + Bh @ u
    return xdot, hdot, u


def closed_loop_field(model: TSModel, design: Any, x: ArrayLike) -> tuple[np.ndarray, ...]:
    """The closed loop at one state: ``(xdot, hdot, u)`` with the algebraic loop solved.

    ``hdot`` solves the loop exactly (:func:`solve_hdot`), ``u = [K(h) + L(hdot)] x``
    (eq-new-pdc) and ``xdot = A(h) x + B(h) u`` (eq-closed-loop-new).

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    design : Design or Gains
        Supplies ``K`` and ``L``, both (r, m, n).
    x : (n,) array_like
        The state.

    Returns
    -------
    (xdot, hdot, u) : (n,), (r,), (m,) ndarrays

    Raises
    ------
    AlgebraicLoopError
        Where the loop is ill-posed.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> xdot, hdot, u = tsf.simulation.closed_loop_field(ex.model, gains, [0.5, 0.5])
    >>> xdot.shape, hdot.shape, u.shape
    ((2,), (2,), (1,))
    >>> bool(np.allclose(xdot, ex.model.dynamics([0.5, 0.5], u)))
    True
    """
    model = check_model(model)
    K, L = _gains(model, design)
    return _field(model, K, L, model.state(x))


def closed_loop(model: TSModel, design: Any) -> Callable[[float, np.ndarray],
                                                                   np.ndarray]:
    """The closed-loop vector field ``f(t, x) = xdot`` of eq-closed-loop-new.

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    design : Design or Gains

    Returns
    -------
    callable
        ``f(t, x) -> (n,) ndarray``; raises :class:`AlgebraicLoopError` where the loop
        is ill-posed.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> f = tsf.simulation.closed_loop(ex.model, gains)
    >>> f(0.0, np.zeros(2))
    array([0., 0.])
    >>> f(0.0, np.array([0.5, 0.5])).shape
    (2,)
    """
    model = check_model(model)
    K, L = _gains(model, design)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return _field(model, K, L, np.asarray(x, dtype=float))[0]

    return f


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    t : (k,) ndarray
        Times.
    x : (k, n) ndarray
        States.
    hdot : (k, r) ndarray
        Membership derivatives along the trajectory (from the exact loop).
    u : (k, m) ndarray
        Control signal.
    left_box : bool
        True if the integration stopped because the state reached the box's edge.
    success : bool
        ``solve_ivp``'s success flag (True also when stopped by the box event); also
        ``ok``, the result vocabulary's pass/fail.
    message : str
        ``solve_ivp``'s message, or why the integration stopped.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> res = tsf.simulation.simulate(ex.model, gains, [0.5, 0.5], (0.0, 2.0),
    ...                               t_eval=np.linspace(0.0, 2.0, 5))
    >>> res.t.shape, res.x.shape, res.hdot.shape, res.u.shape
    ((5,), (5, 2), (5, 2), (5, 1))
    >>> res.success, res.left_box
    (True, False)
    """

    t: np.ndarray
    x: np.ndarray
    hdot: np.ndarray
    u: np.ndarray
    left_box: bool
    success: bool
    message: str

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``success``."""
        return self.success


def simulate(model: TSModel, design: Any, x0: ArrayLike,
             t_span: tuple[float, float], t_eval: ArrayLike | None = None,
             box: ArrayLike | None = None, **solve_ivp_kwargs: Any) -> SimulationResult:
    """Integrate the closed loop with the exact algebraic-loop solution.

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    design : Design or Gains
    x0 : (n,) array_like
        Initial state; must lie in the box if ``box`` is given.
    t_span : (2,) tuple of float
        ``(t0, tf)``.
    t_eval : (k,) array_like, optional
        Times at which to store the solution (passed to ``solve_ivp``).
    box : (n,) array_like, optional
        Half-widths ``xbar``: the integration stops (a terminal event) when some
        ``|x_k|`` reaches ``xbar_k``.
    **solve_ivp_kwargs
        Passed to ``scipy.integrate.solve_ivp``; defaults ``rtol=1e-8``,
        ``atol=1e-10``, ``method="RK45"``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        If ``x0`` has the wrong shape or lies outside the box, ``box`` is not > 0, or
        ``t_span`` is not two increasing numbers.
    AlgebraicLoopError
        If the loop becomes ill-posed along the trajectory.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> res = tsf.simulation.simulate(ex.model, gains, [0.5, 0.5], (0.0, 5.0),
    ...                               t_eval=[0.0, 5.0], box=ex.xbar)
    >>> res.success, res.left_box, res.x.shape
    (True, False, (2, 2))
    >>> bool(np.linalg.norm(res.x[-1]) < 1e-2 * np.linalg.norm(res.x[0]))
    True
    """
    model = check_model(model)
    K, L = _gains(model, design)
    x0 = real_array("x0", x0)
    if x0.shape != (model.n,):
        raise ValueError(f"x0 must have shape ({model.n},), got shape {x0.shape}")
    t_span = real_array("t_span", t_span)
    if t_span.shape != (2,) or not t_span[1] > t_span[0]:
        raise ValueError(f"t_span must be (t0, tf) with tf > t0, got {t_span}")
    events = None
    if box is not None:
        box = real_array("box", box)
        if box.shape != (model.n,) or np.any(box <= 0):
            raise ValueError(f"box must have shape ({model.n},) with entries > 0, got {box}")
        if np.any(np.abs(x0) >= box):
            raise ValueError(f"x0 = {x0} lies outside the open box |x_k| < {box}")

        def leave(t: float, x: np.ndarray) -> float:
            return float(1.0 - np.max(np.abs(x) / box))

        leave.terminal = True
        leave.direction = -1
        events = [leave]
    opts = {"rtol": 1e-8, "atol": 1e-10, "method": "RK45"}
    opts.update(solve_ivp_kwargs)
    f = closed_loop(model, Gains(K, L))
    sol = solve_ivp(f, tuple(t_span), x0, t_eval=t_eval, events=events, **opts)
    # no t_eval point before an early stop: scipy returns an empty list for y
    X = np.asarray(sol.y, dtype=float).reshape(model.n, -1).T
    left = bool(events is not None and sol.status == 1)
    if left and sol.t_events[0].size:
        # keep the exit point so the trajectory ends on the box's edge
        if X.shape[0] == 0 or sol.t[-1] < sol.t_events[0][0]:
            X = np.vstack([X, sol.y_events[0][:1]])
            t = np.concatenate([sol.t, sol.t_events[0][:1]])
        else:
            t = sol.t
    else:
        t = sol.t
    hd = np.empty((len(t), model.r))
    us = np.empty((len(t), model.m))
    for k, xk in enumerate(X):
        _, hd[k], us[k] = _field(model, K, L, xk)
    message = "the state reached the edge of the box" if left else str(sol.message)
    return SimulationResult(t=np.asarray(t), x=X, hdot=hd, u=us, left_box=left,
                            success=bool(sol.success), message=message)
