"""Sampled checks of what a design promises along its closed loop.

* :func:`check_decrease` samples the decrease that a global design promises,
  ``A_cl' P(h) + P(h) A_cl + P(hdot) < 0`` and ``P(h) > 0`` (eq-der-lyap-fuzzy-new-cl);
* :func:`lyapunov_derivative` and :func:`audit` check a local design against what
  Theorem 3 promises on ``Omega*(1)`` (chapter 6): along the true closed loop (with
  ``hdot`` solved exactly from the algebraic loop,
  :func:`tsfuzzy.simulation.closed_loop_field`), ``Vdot = 2 x'P(h) xdot + x'P(hdot) x < 0``,
  ``|hdot_v| <= phi_v`` and ``|1 - grad h_v B(h) L_v x| >= mu_v``; the audit returns the
  points where a check fails. It takes raw ``(K, L, P)``, so gains printed in a paper can
  be audited too.

These are samples of the closed loop: evidence for what the theorem proves, not
certificates (the certificates of the LMIs themselves are :mod:`tsfuzzy.certificates`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _validation
from .doa import level_set
from .models import TSModel, blend, check_model
from .results import AuditResult, DecreaseCheck, Design
from .simulation import AlgebraicLoopError, Gains, closed_loop_field

__all__ = ["audit", "check_decrease", "lyapunov_derivative"]


# -- the sampled decrease of a global design ---------------------------------------------

def _simplex_samples(r: int, n_samples: int, rng: np.random.Generator) -> np.ndarray:
    eye = np.eye(r)
    mids = [(eye[i] + eye[j]) / 2 for i in range(r) for j in range(i + 1, r)]
    rand = rng.dirichlet(np.ones(r), size=n_samples) if n_samples > 0 else np.zeros((0, r))
    return np.vstack([eye, *([np.array(mids)] if mids else []), rand])


def check_decrease(design: Design, n_samples: int = 200, seed: int = 0,
                   hdot: ArrayLike | None = None) -> DecreaseCheck:
    """Check the Lyapunov decrease that a design promises, from ``K``, ``L`` and ``P`` only.

    For membership vectors ``h`` on the unit simplex (its vertices, the midpoints of its
    edges and ``n_samples`` uniform random points) and every ``hdot`` in ``hdot`` (by
    default the vertices of the design's derivative polytope), evaluates

    ``A_cl' P(h) + P(h) A_cl + P(hdot)`` with ``A_cl = A(h) + B(h) [K(h) + L(hdot)]``

    and ``P(h)``. Both are affine in ``hdot``, so the vertices cover the polytope.

    Parameters
    ----------
    design : Design
    n_samples : int, optional
        Number of random ``h``.
    seed : int, optional
        Seed of the random ``h``.
    hdot : (q, r) array_like, optional
        Derivative vectors to check instead of the design's vertices.

    Returns
    -------
    DecreaseCheck

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_global(examples.stabilization_example(8.0, 1.4), alpha=0.04, phi=1.0)
    >>> c = tsf.check_decrease(d, n_samples=50, seed=1)
    >>> c.ok, c.n_hdot
    (True, 2)
    >>> tsf.check_decrease(d, hdot=[[0.0, 0.0]]).n_hdot  # only hdot = 0
    1
    """
    if not isinstance(design, Design):
        raise TypeError(f"design must be a tsfuzzy.Design, got {type(design).__name__}")
    design.require_gains()
    model = design.model
    r = model.r
    if hdot is None:
        H = design.vertices if design.vertices is not None else np.zeros((1, r))
    else:
        H = _validation.real_array("hdot", hdot, ndim=2)
        if H.shape[1] != r:
            raise ValueError(f"hdot must have shape (q, {r}), got {H.shape}")
    n_samples = _validation.integer("n_samples", n_samples)
    hs = _simplex_samples(r, n_samples, np.random.default_rng(seed))
    worst, min_p = -np.inf, np.inf
    n = model.n
    Lq, Pq = blend(H, design.L), blend(H, design.P)  # (q, m, n), (q, n, n)
    # all samples at once, in chunks of at most about 2e6 numbers per (h, hdot) array
    step = max(1, int(2e6 // max(1, len(H) * n * n)))
    for start in range(0, len(hs), step):
        h = hs[start:start + step]
        Ph = blend(h, design.P)  # (S, n, n)
        min_p = min(min_p, float(np.linalg.eigvalsh(Ph).min()))
        Ah, Bh, Kh = blend(h, model.A), blend(h, model.B), blend(h, design.K)
        Acl = Ah[:, None] + Bh[:, None] @ (Kh[:, None] + Lq[None])  # (S, q, n, n)
        PhS = Ph[:, None]
        Q = np.swapaxes(Acl, -1, -2) @ PhS + PhS @ Acl + Pq[None]
        Q = 0.5 * (Q + np.swapaxes(Q, -1, -2))
        worst = max(worst, float(np.linalg.eigvalsh(Q).max()))
    return DecreaseCheck(ok=bool(worst < 0 and min_p > 0), max_decrease=worst, min_P=min_p,
                         n_h=len(hs), n_hdot=len(H))


# -- the audit of a local design ---------------------------------------------------------

def _arrays(model: TSModel, K: Any, L: Any, P: Any) -> tuple[np.ndarray, ...]:
    if isinstance(K, (Design, Gains)):
        if L is not None or P is not None:
            raise ValueError("give either a Design (or Gains) as K, or the arrays K, L, P")
        src = K
        if isinstance(src, Design):
            src.require_gains()
        K, L, P = src.K, src.L, src.P
    r, n, m = model.r, model.n, model.m
    K = _validation.real_array("K", K)
    L = _validation.real_array("L", L)
    for name, arr in (("K", K), ("L", L)):
        if arr.shape != (r, m, n):
            raise ValueError(f"{name} must have shape ({r}, {m}, {n}), got shape {arr.shape}")
    P = _validation.lyapunov_matrices(model, P)
    return K, L, P


def lyapunov_derivative(model: TSModel, K: Any, L: Any = None, P: Any = None,
                        X: ArrayLike | None = None) -> np.ndarray:
    """The true ``Vdot = 2 x'P(h) xdot + x'P(hdot) x`` along the closed loop.

    ``xdot`` and ``hdot`` are those of the law ``u = [K(h) + L(hdot)] x`` with the
    algebraic loop solved exactly; a point where the loop is ill-posed gives ``nan``.

    Parameters
    ----------
    model : TSModel
        With membership functions and gradients.
    K : (r, m, n) array_like, or a Design / Gains (then ``L`` and ``P`` are omitted)
    L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric.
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
    >>> K = np.array([[[11.003, -8.742]], [[12.179, -12.03]]])
    >>> L = np.array([[[-0.13, 0.134]], [[0.13, -0.134]]])
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> vdot = tsf.checks.lyapunov_derivative(ex.model, K, L, P, [[0.0, 0.0], [1.0, 0.0]])
    >>> vdot.shape, float(vdot[0]), bool(vdot[1] < 0)
    ((2,), 0.0, True)
    """
    model = check_model(model)
    K, L, P = _arrays(model, K, L, P)
    X = _validation.real_array("X", X)
    if X.ndim != 2 or X.shape[1] != model.n:
        raise ValueError(f"X must have shape (N, {model.n}), got shape {X.shape}")
    gains = Gains(K, L)
    out = np.empty(X.shape[0])
    for k, x in enumerate(X):
        try:
            xdot, hdot, _ = closed_loop_field(model, gains, x)
        except AlgebraicLoopError:
            out[k] = np.nan
            continue
        h = model.memberships(x)
        out[k] = 2 * x @ blend(h, P) @ xdot + x @ blend(hdot, P) @ x
    return out


def audit(model: TSModel, K: Any, L: Any = None, P: Any = None, phi: ArrayLike = None,
          mu: ArrayLike | None = None, xbar: ArrayLike = None, n_points: int = 4000,
          seed: int = 0, resolution: int = 201, ball: float = 1e-3) -> AuditResult:
    """Sample what Theorem 3 promises on ``Omega*(1)``, without its LMIs.

    The points are the grid nodes of the component of ``Omega*(1)`` that holds the
    origin (:func:`tsfuzzy.doa.level_set` at ``resolution``; at most ``n_points`` of them, drawn
    with ``seed`` if there are more), minus those in the ball ``|x / xbar| < ball``
    around the origin (where every quantity vanishes), plus every vertex of the boundary
    polygon (clipped to the box). At each point the closed loop is evaluated exactly
    (:func:`tsfuzzy.simulation.solve_hdot`) and the audit checks ``Vdot < 0``,
    ``|hdot_v| <= phi_v`` and ``|1 - grad h_v B(h) L_v x| >= mu_v``.

    Parameters
    ----------
    model : TSModel
        With membership functions, gradients and ``n = 2``.
    K : (r, m, n) array_like, or a Design / Gains (then ``L`` and ``P`` are omitted)
    L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric (an asymmetric ``P`` raises: symmetrise it yourself).
    phi : float or (r,) array_like
        The bounds on ``|hdot_v|``.
    mu : float or (r,) array_like, optional
        The bounds on ``|1 - grad h_v B(h) L_v x|``; None skips that check.
    xbar : (2,) array_like
        The box; inside the model's ``region`` when it has one (a ``ValueError`` names
        the coordinate that leaves it).
    n_points : int, optional
    seed : int, optional
    resolution : int, optional
    ball : float, optional
        Relative radius of the excluded ball around the origin.

    Returns
    -------
    AuditResult
        With the audited ``points`` and, per check, where it ``failing``.

    Examples
    --------
    Gains that design_local finds for the paper's example with the paper's parameters
    (rounded to three decimals; not the matrices printed in the paper), audited on a
    coarse grid:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> K = np.array([[[11.003, -8.742]], [[12.179, -12.03]]])
    >>> L = np.array([[[-0.13, 0.134]], [[0.13, -0.134]]])
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> result = tsf.checks.audit(ex.model, K, L, P, phi=28.5, mu=0.83, xbar=ex.xbar,
    ...                        resolution=21)
    >>> result.ok, result.inside_box, round(result.area, 2)
    (True, True, 14.77)
    """
    model = check_model(model)
    K, L, P = _arrays(model, K, L, P)
    r = model.r
    if phi is None:
        raise ValueError("phi is required (the bound |hdot_v| <= phi_v to audit)")
    phi = _validation.positive_vector("phi", phi, r)
    if mu is not None:
        mu = _validation.unit_interval("mu", mu, r)
    if xbar is None:
        raise ValueError("xbar is required (the state box)")
    xbar = _validation.box(xbar, model.n, region=model.region)
    n_points = _validation.integer("n_points", n_points, minimum=1)
    ls = level_set(model, P, xbar, resolution)
    pts = _audit_points(ls, xbar, n_points, seed, ball)
    ev = _audit_evaluate(model, K, L, P, pts)
    good = np.isfinite(ev["vdot"])
    failing = {"vdot": good & (np.nan_to_num(ev["vdot"], nan=0.0) >= 0),
               "hdot": good & np.any(np.abs(np.nan_to_num(ev["hdot"])) > phi, axis=1),
               "mu": (np.zeros(len(pts), bool) if mu is None
                      else np.any(ev["factor"] < mu, axis=1)),
               "loop": ~good, "P": ev["min_P"] <= 0}
    nmax = lambda a: float(np.max(a)) if a.size else float("nan")
    share = lambda f: float(np.mean(f[good])) if good.any() else float("nan")
    share_mu = 0.0 if mu is None else float(np.mean(failing["mu"]))
    min_p = float(ev["min_P"].min()) if len(pts) else float("inf")
    ok = bool(good.all() and share(failing["vdot"]) == 0 and share(failing["hdot"]) == 0
              and share_mu == 0 and ls.inside_box and min_p > 0)
    return AuditResult(
        ok=ok, n_points=len(pts), max_vdot=nmax(ev["vdot"][good]),
        max_vdot_rate=nmax(ev["vdot"][good] / ev["V"][good]),
        share_vdot=share(failing["vdot"]),
        max_abs_hdot=(np.nanmax(np.abs(ev["hdot"]), axis=0) if good.any()
                      else np.full(r, np.nan)),
        share_hdot=share(failing["hdot"]), min_loop_factor=ev["factor"].min(axis=0),
        share_mu=share_mu, min_P=min_p, loop_failures=int((~good).sum()),
        inside_box=bool(ls.inside_box), area=float(ls.area_polygon), phi=phi, mu=mu,
        points=pts, failing=failing)


def _audit_points(ls: Any, xbar: np.ndarray, n_points: int, seed: int,
                  ball: float) -> np.ndarray:
    """Grid nodes of the component (at most ``n_points``, outside the ball) + boundary."""
    X1, X2 = np.meshgrid(ls.x1, ls.x2)
    pts = np.column_stack([X1[ls.mask], X2[ls.mask]])
    pts = pts[np.max(np.abs(pts) / xbar, axis=1) >= ball]
    if len(pts) > n_points:
        idx = np.random.default_rng(seed).choice(len(pts), size=n_points, replace=False)
        pts = pts[np.sort(idx)]
    if ls.polygons:
        bnd = np.clip(ls.polygons[0][:-1], -xbar, xbar)
        pts = np.vstack([pts, bnd])
    return pts


def _audit_evaluate(model: TSModel, K: np.ndarray, L: np.ndarray, P: np.ndarray,
                    pts: np.ndarray) -> dict[str, np.ndarray]:
    """``Vdot``, ``V``, ``hdot``, loop factors and ``min eig P(h)`` at every point."""
    N, r = len(pts), model.r
    out = {"vdot": np.full(N, np.nan), "V": np.full(N, np.nan),
           "hdot": np.full((N, r), np.nan), "factor": np.full((N, r), np.nan),
           "min_P": np.full(N, np.inf)}
    gains = Gains(K, L)
    for k, x in enumerate(pts):
        h = model.memberships(x)
        Ph = blend(h, P)
        out["min_P"][k] = float(np.linalg.eigvalsh(Ph).min())
        G = model.gradients(x)
        out["factor"][k] = np.abs(1.0 - np.einsum("vn,nm,vm->v", G, model.B_of(h), L @ x))
        try:
            xdot, hdot, _ = closed_loop_field(model, gains, x)
        except AlgebraicLoopError:
            continue
        out["hdot"][k] = hdot
        out["V"][k] = x @ Ph @ x
        out["vdot"][k] = 2 * x @ Ph @ xdot + x @ blend(hdot, P) @ x
    return out
