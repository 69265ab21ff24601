"""Local stabilization: the paper's Theorem 3 (section 3.2, "Local Conditions").

The state is confined to the box ``Upsilon = {|x_k| <= xbar_k}`` (eq. hyper_rect); inside
the 1-sublevel set ``Omega*(1) = {x : x'P(h(x))x <= 1}`` of the fuzzy Lyapunov function the
membership derivatives obey ``|hdot_v| <= phi_v``, so that Theorem 2's conditions
(eq. theo_suff, posed on the vertices of ``D_p = {|v| <= phi, sum v = 0}``) certify the
decrease of ``V`` there. Theorem 3 adds, in the variables ``T_i = R'P_iR``, ``S_j = K_jR``,
``U_k = L_kR``:

* ``omega1`` (eq. omega1): ``[[-T_i, R'e_k], [e_k'R, -xbar_k^2]] <= 0`` for every rule
  ``i`` and state ``k``, which puts ``Omega*(1)`` inside the box;
* ``Q`` (eqs. qii and qij): ``Q_{ii v q l} <= 0`` and ``Q_{ij v q l} + Q_{ji v q l} <= 0``
  (``i < j``) with ``Q_{ij v q l} = [[-T_i, .], [zeta^v_q (A_i R + B_i S_j +
  B_i sum_{w != v} v^l_w U_w), -mu_v^2 phi_v^2]]``, which bound ``|hdot_v|`` by ``phi_v``
  on ``Omega*(1)``;
* ``X`` (eq. Xiuq): ``[[-T_i, .], [zeta^v_q B_i U_v, -(1 - mu_v)^2]] <= 0``, which keeps
  ``|1 - grad h_v B(h) L_v x| >= mu_v`` (the algebraic loop stays well posed);
* ``lyapQF`` (eq. lyapQF): ``-R - R' + T_i + H <= 0``, so that the ellipse
  ``{x'H^{-1}x <= 1}`` lies inside ``Omega*(1)``; ``log det H`` is maximised.

Without the derivative gain, ``U = 0``: the ``X`` conditions vanish and ``mu`` drops out
of ``Q`` (whose corner becomes ``-phi_v^2``). :func:`evaluate_local_blocks` evaluates every
family with numpy from the decision variables; :func:`gain_form_margins` evaluates the
equivalent conditions written with ``K``, ``L`` and ``P`` only, so that matrices printed
in a paper (without their slack ``R``) can be checked as well.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from . import lmis
from ._validation import bound_vector, positive_scalar, real_array
from .designs import Design, _margins, _model, _recover
from .models import TSModel
from .polytope import derivative_vertices

__all__ = [
    "EPS",
    "FAMILIES",
    "FAMILY_TOL",
    "Q_FORMS",
    "SOLVER_DEFAULTS",
    "X_CORNERS",
    "LocalDesign",
    "check_local_inputs",
    "design_local",
    "evaluate_local_blocks",
    "gain_form_margins",
    "local_blocks",
]

#: Margin by which the strict inequalities of eq. theo_suff are posed (``<= -EPS I``).
EPS = 1e-6
#: Tolerance on the non-strict families (omega1, Q, X, lyapQF) in the numpy certificate.
FAMILY_TOL = 1e-7
#: Clarabel options used unless ``solver_options`` overrides them. With ``log det`` the
#: interior-point iterations stall near a duality gap of 1e-6 on the paper's example
#: (Clarabel's default 1e-8 then ends "almost solved"); feasibility never rests on the
#: status anyway, only on the numpy certificate.
SOLVER_DEFAULTS = {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6}
#: The LMI families of Theorem 3, in the order the paper lists them.
FAMILIES = ("theo_suff", "omega1", "Q", "X", "lyapQF")

Block = tuple[str, Any]


# -- validation -------------------------------------------------------------------------

def _unit_interval(name: str, value: Any, r: int) -> np.ndarray:
    arr = bound_vector(name, real_array(name, value), r)
    if np.any(arr <= 0) or np.any(arr >= 1):
        raise ValueError(f"{name} must lie in the open interval (0, 1), got {arr}")
    return arr


def _positive_vector(name: str, value: Any, r: int) -> np.ndarray:
    arr = bound_vector(name, real_array(name, value), r)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {arr}")
    return arr


def _xbar(xbar: Any, n: int) -> np.ndarray:
    arr = real_array("xbar", xbar)
    if arr.shape != (n,):
        raise ValueError(f"xbar must have shape ({n},) (one half-width per state), got "
                         f"shape {arr.shape}")
    if np.any(arr <= 0):
        raise ValueError(f"xbar must be > 0 in every coordinate, got {arr}")
    return arr


def _zeta(zeta: Any, r: int, n: int) -> list[np.ndarray]:
    if isinstance(zeta, np.ndarray) and zeta.ndim == 3:
        zeta = list(zeta)
    if not isinstance(zeta, (list, tuple)):
        raise TypeError(f"zeta must be a list of {r} arrays of shape (s_v, {n}), got "
                        f"{type(zeta).__name__}")
    if len(zeta) != r:
        raise ValueError(f"zeta must hold one array per rule ({r}), got {len(zeta)}")
    out = []
    for v, z in enumerate(zeta):
        z = real_array(f"zeta[{v}]", z)
        if z.ndim == 1:
            z = z[None, :]
        if z.ndim != 2 or z.shape[1] != n:
            raise ValueError(f"zeta[{v}] must have shape (s_v, {n}) (rows are gradient "
                             f"vertices of h_{v + 1}), got shape {z.shape}")
        if z.shape[0] < 1:
            raise ValueError(f"zeta[{v}] must hold at least one row (s_v >= 1)")
        out.append(z)
    return out


#: Forms of the Q blocks (see :func:`local_blocks`); the first is the statement.
Q_FORMS = ("statement", "no-mu", "pdc")
#: Corners of the X blocks (see :func:`local_blocks`); the first is eq. Xiuq.
X_CORNERS = ("(1-mu)^2", "1-mu^2")


def _reading(q_form: Any, x_corner: Any) -> tuple[str, str]:
    if q_form not in Q_FORMS:
        raise ValueError(f"q_form must be one of {Q_FORMS}, got {q_form!r}")
    if x_corner not in X_CORNERS:
        raise ValueError(f"x_corner must be one of {X_CORNERS}, got {x_corner!r}")
    return q_form, x_corner


def check_local_inputs(model: Any, phi: Any, mu: Any, xbar: Any, zeta: Any,
                       derivative_gain: bool = True) -> tuple:
    """Validate the data of Theorem 3 and broadcast it.

    Parameters
    ----------
    model : TSModel
    phi : float or (r,) array_like
        Bounds ``|hdot_v| <= phi_v``, > 0.
    mu : float or (r,) array_like or None
        Lower bounds ``mu_v`` in the open interval (0, 1); ignored (may be None) when
        ``derivative_gain`` is False.
    xbar : (n,) array_like
        Half-widths of the state box, > 0.
    zeta : list of r (s_v, n) array_like
        Rows whose convex hull holds ``grad h_v`` on the box.
    derivative_gain : bool

    Returns
    -------
    tuple
        ``(model, phi (r,), mu (r,) or None, xbar (n,), zeta list)``.

    Raises
    ------
    ValueError, TypeError
        With the name of the offending argument.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> model, phi, mu, xbar, zeta = tsf.local.check_local_inputs(ex.model, 28.5, 0.83,
    ...                                                           ex.xbar, ex.zeta)
    >>> phi, mu, len(zeta)
    (array([28.5, 28.5]), array([0.83, 0.83]), 2)
    >>> tsf.local.check_local_inputs(ex.model, 28.5, None, ex.xbar, ex.zeta,
    ...                              derivative_gain=False)[2] is None
    True
    """
    model = _model(model)
    r, n = model.r, model.n
    phi = _positive_vector("phi", phi, r)
    if derivative_gain:
        if mu is None:
            raise ValueError("mu is required with the derivative gain (mu in (0, 1))")
        mu = _unit_interval("mu", mu, r)
    elif mu is not None:
        mu = _unit_interval("mu", mu, r)
    xbar = _xbar(xbar, n)
    zeta = _zeta(zeta, r, n)
    return model, phi, mu, xbar, zeta


# -- the LMI blocks ---------------------------------------------------------------------

def _q_block(V: dict, A: Sequence, B: Sequence, z: np.ndarray, vert: np.ndarray, v: int,
             i: int, j: int, corner: float, bmat: Callable) -> Any:
    """``Q_{ij v q l}``: ``[[-T_i, .], [z (A_i R + B_i S_j + B_i sum_{w != v} vert_w U_w),
    corner]]`` for the gradient row ``z`` (1, n) and the derivative vertex ``vert``."""
    T, R, S, U = V["T"], V["R"], V["S"], V.get("U")
    W = A[i] @ R + B[i] @ S[j]
    if U is not None:
        for w in range(len(A)):
            if w != v and vert[w] != 0.0:
                W = W + float(vert[w]) * (B[i] @ U[w])
    low = z @ W  # (1, n)
    return bmat([[-T[i], low.T], [low, np.array([[float(corner)]])]])


def local_blocks(V: dict, A: Sequence, B: Sequence, alpha: float, phi: np.ndarray,
                 mu: np.ndarray | None, xbar: np.ndarray, zeta: Sequence[np.ndarray],
                 vertices: np.ndarray, bmat: Callable, *, q_form: str = "statement",
                 x_corner: str = "(1-mu)^2") -> dict[str, list[Block]]:
    """Blocks of Theorem 3 other than eq. theo_suff, by family; each must be ``<= 0``.

    Parameters
    ----------
    V : dict
        ``"T"``: r (n, n); ``"R"``: (n, n); ``"S"``: r (m, n); optionally ``"U"``: r (m, n);
        ``"H"``: (n, n). cvxpy expressions or numpy arrays.
    A, B : sequences of r (n, n) and (n, m) arrays
    alpha : float
        Unused here (eq. theo_suff holds it); kept for a uniform signature.
    phi : (r,) ndarray
    mu : (r,) ndarray or None
        Ignored when ``V`` has no ``"U"``.
    xbar : (n,) ndarray
    zeta : list of r (s_v, n) ndarray
    vertices : (p, r) ndarray
        Vertices of ``D_p``.
    bmat : callable
        ``cvxpy.bmat`` or ``numpy.block``.
    q_form : {"statement", "no-mu", "pdc"}, optional
        The Q blocks as stated (default); ``"no-mu"``: ``mu`` left out of their corner
        (``-phi_v^2`` instead of ``-mu_v^2 phi_v^2``); ``"pdc"``: as for the traditional
        PDC law, corner ``-phi_v^2`` and no ``U`` terms in the row. The last two are not
        Theorem 3: they are readings used to diagnose matrices printed in the paper.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        The corner of the X blocks: ``-(1 - mu_v)^2`` as in eq. Xiuq (default), or
        ``-(1 - mu_v^2)`` as in the scalar step of the paper's proof.

    Returns
    -------
    dict of str to list of (label, matrix)
        Keys ``"omega1"``, ``"Q"``, ``"X"``, ``"lyapQF"``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> A, B = list(ex.model.A), list(ex.model.B)
    >>> V = {"T": [np.eye(2)] * 2, "R": np.eye(2), "S": [np.zeros((1, 2))] * 2,
    ...      "U": [np.zeros((1, 2))] * 2, "H": np.eye(2)}
    >>> phi, mu = np.full(2, 28.5), np.full(2, 0.83)
    >>> vertices = tsf.derivative_vertices(-phi, phi)
    >>> fam = tsf.local.local_blocks(V, A, B, 0.006, phi, mu, ex.xbar, ex.zeta, vertices,
    ...                              np.block)
    >>> {family: len(blocks) for family, blocks in fam.items()}
    {'omega1': 4, 'Q': 24, 'X': 8, 'lyapQF': 2}
    """
    T, R, H = V["T"], V["R"], V["H"]
    U = V.get("U")
    r, n = len(A), A[0].shape[0]
    q_form, x_corner = _reading(q_form, x_corner)
    eye = np.eye(n)
    out: dict[str, list[Block]] = {"omega1": [], "Q": [], "X": [], "lyapQF": []}

    def scal(c: float) -> np.ndarray:
        return np.array([[float(c)]])

    for i in range(r):
        for k in range(n):
            col = R.T @ eye[:, [k]]  # (n, 1): R'e_k
            out["omega1"].append((f"omega1[{i},{k}]",
                                  bmat([[-T[i], col], [col.T, scal(-xbar[k] ** 2)]])))
    for v in range(r):
        corner = (-(mu[v] ** 2) * phi[v] ** 2 if U is not None and q_form == "statement"
                  else -phi[v] ** 2)
        VQ = V if q_form != "pdc" else {k: val for k, val in V.items() if k != "U"}
        for q, zrow in enumerate(zeta[v]):
            z = zrow[None, :]  # (1, n)
            for ell, vert in enumerate(np.asarray(vertices, dtype=float)):
                for i in range(r):
                    out["Q"].append((f"Q[{i},{i},v{v},q{q},l{ell}]",
                                     _q_block(VQ, A, B, z, vert, v, i, i, corner, bmat)))
                    for j in range(i + 1, r):
                        out["Q"].append((f"Q[{i},{j},v{v},q{q},l{ell}]+Q[{j},{i},...]",
                                         _q_block(VQ, A, B, z, vert, v, i, j, corner, bmat)
                                         + _q_block(VQ, A, B, z, vert, v, j, i, corner,
                                                    bmat)))
            if U is not None:
                for i in range(r):
                    lo = z @ (B[i] @ U[v])
                    xc = -(1 - mu[v]) ** 2 if x_corner == "(1-mu)^2" else -(1 - mu[v] ** 2)
                    out["X"].append((f"X[{i},v{v},q{q}]",
                                     bmat([[-T[i], lo.T], [lo, scal(xc)]])))
    for i in range(r):
        out["lyapQF"].append((f"lyapQF[{i}]", -R - R.T + T[i] + H))
    return out


def evaluate_local_blocks(model: TSModel, variables: dict[str, np.ndarray], alpha: float,
                          phi: ArrayLike, mu: ArrayLike | None, xbar: ArrayLike,
                          zeta: Sequence[ArrayLike], *, q_form: str = "statement",
                          x_corner: str = "(1-mu)^2"
                          ) -> dict[str, list[tuple[str, np.ndarray]]]:
    """Every LMI block of Theorem 3 evaluated with numpy, by family.

    Parameters
    ----------
    model : TSModel
    variables : dict
        ``"T"`` (r, n, n), ``"R"`` (n, n), ``"S"`` (r, m, n), ``"H"`` (n, n) and, with the
        derivative gain, ``"U"`` (r, m, n), as in ``LocalDesign.variables``.
    alpha : float
    phi : float or (r,) array_like
    mu : float or (r,) array_like or None
    xbar : (n,) array_like
    zeta : list of r (s_v, n) array_like
    q_form : {"statement", "no-mu", "pdc"}, optional
        As in :func:`local_blocks`.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        As in :func:`local_blocks`.

    Returns
    -------
    dict of str to list of (label, ndarray)
        Keys :data:`FAMILIES`. ``theo_suff`` blocks must be ``< 0``, the others ``<= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> V = {"T": np.stack([np.eye(2)] * 2), "R": np.eye(2), "S": np.zeros((2, 1, 2)),
    ...      "U": np.zeros((2, 1, 2)), "H": np.eye(2)}
    >>> fam = tsf.local.evaluate_local_blocks(ex.model, V, 0.006, 28.5, 0.83, ex.xbar,
    ...                                       ex.zeta)
    >>> {family: len(blocks) for family, blocks in fam.items()}
    {'theo_suff': 8, 'omega1': 4, 'Q': 24, 'X': 8, 'lyapQF': 2}
    """
    has_u = "U" in variables
    model, phi, mu, xbar, zeta = check_local_inputs(model, phi, mu, xbar, zeta,
                                                    derivative_gain=has_u)
    alpha = positive_scalar("alpha", alpha)
    A, B = list(model.A), list(model.B)
    V = {k: (list(v) if k in ("T", "S", "U") else v) for k, v in variables.items()}
    vertices = derivative_vertices(-phi, phi)
    out = {"theo_suff": lmis.global_blocks(V, A, B, [alpha * a for a in A],
                                           [alpha * b for b in B], alpha, vertices,
                                           np.block)}
    out.update(local_blocks(V, A, B, alpha, phi, mu, xbar, zeta, vertices, np.block,
                            q_form=q_form, x_corner=x_corner))
    return {f: out[f] for f in FAMILIES}


def gain_form_margins(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike,
                      phi: ArrayLike, mu: ArrayLike | None, xbar: ArrayLike,
                      zeta: Sequence[ArrayLike], by_block: bool = False, *,
                      q_form: str = "statement", x_corner: str = "(1-mu)^2") -> dict:
    """Largest eigenvalue of the ``R``-free form of each local family.

    The congruence ``diag(R', 1)`` maps the blocks written with ``P_i``, ``K_j``, ``L_k``
    onto those of eqs. omega1, qii/qij and Xiuq, so these conditions can be checked on
    gains printed without their slack matrix ``R``:

    * ``omega1``: ``[[-P_i, e_k], [e_k', -xbar_k^2]] <= 0`` (i.e. ``P_i >= e_k e_k'/xbar_k^2``);
    * ``Q``: the blocks of eqs. qii/qij with ``-P_i`` and ``zeta^v_q (A_i + B_i K_j +
      B_i sum_{w != v} v^l_w L_w)``;
    * ``X``: ``[[-P_i, .], [zeta^v_q B_i L_v, -(1 - mu_v)^2]] <= 0`` (only if ``L != 0``).

    ``theo_suff`` and ``lyapQF`` need ``R`` and ``H`` and are not included (use
    :func:`tsfuzzy.designs.check_decrease` or :func:`tsfuzzy.doa.audit` for the decrease).

    Parameters
    ----------
    model : TSModel
    K, L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric.
    phi : float or (r,) array_like
        As in :func:`design_local`.
    mu : float or (r,) array_like or None
        As in :func:`design_local`; may be None when ``L = 0``.
    xbar : (n,) array_like
        The state box.
    zeta : list of r (s_v, n) array_like
        The gradient vertices.
    by_block : bool, optional
        Return the largest eigenvalue of every block instead of every family.
    q_form : {"statement", "no-mu", "pdc"}, optional
        As in :func:`local_blocks`.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        As in :func:`local_blocks`.

    Returns
    -------
    dict of str to float
        Keys ``"omega1"``, ``"Q"`` and, when ``L != 0``, ``"X"``; with ``by_block``, a
        dict of family to a dict of block label to largest eigenvalue.

    Examples
    --------
    Gains that design_local finds for the paper's example with the paper's parameters
    (rounded to three decimals; not the matrices printed in the paper):

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> K = np.array([[[11.003, -8.742]], [[12.179, -12.03]]])
    >>> L = np.array([[[-0.13, 0.134]], [[0.13, -0.134]]])
    >>> P = np.array([[[0.54, -0.218], [-0.218, 0.168]], [[0.387, -0.155], [-0.155, 0.18]]])
    >>> margins = tsf.local.gain_form_margins(ex.model, K, L, P, 28.5, 0.83, ex.xbar, ex.zeta)
    >>> sorted(margins), bool(margins["omega1"] < 0)
    (['Q', 'X', 'omega1'], True)
    >>> by_block = tsf.local.gain_form_margins(ex.model, K, L, P, 28.5, 0.83, ex.xbar,
    ...                                        ex.zeta, by_block=True)
    >>> len(by_block["omega1"])
    4
    """
    model = _model(model)
    r, n, m = model.r, model.n, model.m
    K = real_array("K", K)
    L = real_array("L", L)
    P = real_array("P", P)
    for name, arr, shape in (("K", K, (r, m, n)), ("L", L, (r, m, n)), ("P", P, (r, n, n))):
        if arr.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    has_l = bool(np.any(L != 0))
    model, phi, mu, xbar, zeta = check_local_inputs(model, phi, mu, xbar, zeta,
                                                    derivative_gain=has_l)
    V = {"T": list(P), "R": np.eye(n), "S": list(K), "H": np.zeros((n, n))}
    if has_l:
        V["U"] = list(L)
    vertices = derivative_vertices(-phi, phi)
    fams = local_blocks(V, list(model.A), list(model.B), 1.0, phi, mu, xbar, zeta,
                        vertices, np.block, q_form=q_form, x_corner=x_corner)
    keys = ["omega1", "Q"] + (["X"] if has_l else [])
    if by_block:
        return {f: _margins(fams[f]) for f in keys}
    return {f: max(_margins(fams[f]).values()) for f in keys}


# -- the result -------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class LocalDesign(Design):
    """Result of :func:`design_local`: a :class:`tsfuzzy.designs.Design` with Theorem 3's extras.

    The fields of :class:`tsfuzzy.designs.Design` keep their meaning, except that ``objective``
    is ``log det H`` and ``margin`` is the largest eigenvalue over the strict family
    eq. theo_suff (``block_margins`` holds every block of every family).

    Attributes
    ----------
    H : (n, n) ndarray
        The matrix whose ellipse ``{x'H^{-1}x <= 1}`` lies inside ``Omega*(1)``.
    log_det_H : float
        ``log det H`` at the returned numbers (``nan`` if none).
    family_margins : dict of str to float
        Largest eigenvalue of each family of :data:`FAMILIES` (``nan`` if none).
    phi : (r,) ndarray
        The bounds ``|hdot_v| <= phi_v``.
    mu : (r,) ndarray or None
        The bounds ``|1 - grad h_v B(h) L_v x| >= mu_v`` (None without derivative gain).
    xbar : (n,) ndarray
        The state box.
    zeta : list of (s_v, n) ndarray
        The gradient vertices.
    eps : float
        The margin with which eq. theo_suff was posed (``<= -eps I``, ``T_i >= eps I``).
    tol : float
        The tolerance on the non-strict families in the certificate.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> d = tsf.design_local(ex.model, 0.006, 28.5, 0.83, ex.xbar, ex.zeta)
    >>> isinstance(d, tsf.Design), d.method
    (True, 'local')
    >>> d.phi, d.mu, sorted(d.family_margins)
    (array([28.5, 28.5]), array([0.83, 0.83]), ['Q', 'X', 'lyapQF', 'omega1', 'theo_suff'])
    >>> bool(np.isclose(d.log_det_H, np.linalg.slogdet(d.H)[1]))
    True
    """

    H: np.ndarray = None
    log_det_H: float = float("nan")
    family_margins: dict = None
    phi: np.ndarray = None
    mu: np.ndarray | None = None
    xbar: np.ndarray = None
    zeta: list = None
    eps: float = EPS
    tol: float = FAMILY_TOL

    def __repr__(self) -> str:
        return (f"LocalDesign(method={self.method!r}, feasible={self.feasible}, "
                f"log_det_H={self.log_det_H:.4g}, margin={self.margin:.3g}, "
                f"status={self.status!r})")


# -- the design -------------------------------------------------------------------------

def design_local(model: TSModel, alpha: float, phi: ArrayLike, mu: ArrayLike | None,
                 xbar: ArrayLike, zeta: Sequence[ArrayLike], derivative_gain: bool = True,
                 solver_options: dict | None = None, *, eps: float = EPS,
                 tol: float = FAMILY_TOL, q_form: str = "statement",
                 x_corner: str = "(1-mu)^2") -> LocalDesign:
    """The paper's Theorem 3: a local design with the largest ellipse ``x'H^{-1}x <= 1``.

    Poses eq. theo_suff on the vertices of ``D_p = {|v| <= phi, sum v = 0}`` with margin
    ``eps`` (``M <= -eps I``, ``T_i >= eps I``), eqs. omega1, qii, qij, Xiuq and lyapQF as
    ``<= 0``, ``H`` symmetric, and maximises ``log det H`` with Clarabel. Every solver
    exception is caught. The numbers returned are certified with numpy: every block of
    every family is re-evaluated (:func:`evaluate_local_blocks`), and the design is
    ``feasible`` only if the largest eigenvalue over eq. theo_suff is ``< 0``, that over
    every other family is ``<= tol``, ``H > 0`` and ``R`` is invertible.

    Parameters
    ----------
    model : TSModel
        With ``r`` rules, ``n`` states and ``m`` inputs.
    alpha : float
        The scalar ``alpha > 0`` of Theorems 1-3.
    phi : float or (r,) array_like
        Bounds ``|hdot_v| <= phi_v`` (> 0), used symmetrically.
    mu : float or (r,) array_like or None
        Bounds ``|1 - grad h_v B(h) L_v x| >= mu_v``, in the open interval (0, 1).
        Required with ``derivative_gain``; ignored (may be None) without it.
    xbar : (n,) array_like
        The box ``|x_k| <= xbar_k`` (eq. hyper_rect), every entry > 0.
    zeta : list of r (s_v, n) array_like
        ``zeta[v]`` holds the rows ``zeta^v_q`` whose convex hull contains
        ``grad h_v(x)`` for every ``x`` in the box; ``s_v >= 1``.
    derivative_gain : bool, optional
        ``False`` fixes ``U = 0`` (the traditional PDC with a fuzzy Lyapunov function):
        the X conditions vanish and the corner of Q is ``-phi_v^2``.
    solver_options : dict, optional
        Keyword options passed to Clarabel through ``cvxpy``; they update
        :data:`SOLVER_DEFAULTS`.
    eps : float, optional
        Margin of the strict inequalities.
    tol : float, optional
        Certificate tolerance on the non-strict families.
    q_form : {"statement", "no-mu", "pdc"}, optional
        The form of the Q blocks (see :func:`local_blocks`); the variants are readings
        used to diagnose the paper's printed matrices, not Theorem 3, and the
        certificate then checks the variant. Default: the statement.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        The corner of the X blocks (see :func:`local_blocks`); ``"1-mu^2"`` is the
        proof's scalar step, a variant for the same purpose.

    Returns
    -------
    LocalDesign
        ``method`` is ``"local"`` or ``"local-noL"`` (followed by the variant in brackets
        when ``q_form`` or ``x_corner`` is not the default); ``K_j = S_j R^{-1}``,
        ``L_k = U_k R^{-1}``, ``P_k = R^{-T} T_k R^{-1}``.

    Raises
    ------
    ValueError
        If ``alpha``, ``phi`` or ``xbar`` are not > 0, ``mu`` is outside (0, 1), or
        ``zeta`` does not hold ``r`` arrays of rows of length ``n``.
    TypeError
        If ``model`` is not a :class:`TSModel` or ``derivative_gain`` is not a bool.

    Notes
    -----
    The problem is built afresh at every call (about 0.3 s of cvxpy compilation against
    about 10 ms of Clarabel time on the paper's example); ``log det H`` is handled by
    Clarabel's exponential cones. The numbers of blocks are ``r + p r (r + 1) / 2``
    (theo_suff), ``r n`` (omega1), ``p r (r + 1) / 2 sum_v s_v`` (Q), ``r sum_v s_v`` (X,
    only with the derivative gain) and ``r`` (lyapQF), for ``p`` derivative vertices.
    The proof's scalar step prints ``1 - mu^2`` where the LMI eq. Xiuq and the logic need
    ``(1 - mu)^2``; the latter is implemented (see chapter 5 of the book).

    References
    ----------
    The paper's Theorem 3 (theo:local_theo) and eqs. theo_suff, omega1, qii, qij, Xiuq
    and lyapQF.

    Examples
    --------
    The paper's example (section 3.2.1) with its parameters:

    >>> import tsfuzzy as tsf
    >>> ex = tsf.examples.doa_example()
    >>> d = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar,
    ...                      zeta=ex.zeta)
    >>> d.feasible, d.K.shape, d.L.shape, d.H.shape
    (True, (2, 1, 2), (2, 1, 2), (2, 2))
    >>> bool(max(d.family_margins.values()) <= d.tol)
    True
    """
    start = time.perf_counter()
    if not isinstance(derivative_gain, (bool, np.bool_)):
        raise TypeError(f"derivative_gain must be True or False, got {derivative_gain!r}")
    derivative_gain = bool(derivative_gain)
    model, phi, mu, xbar, zeta = check_local_inputs(model, phi, mu, xbar, zeta,
                                                    derivative_gain)
    alpha = positive_scalar("alpha", alpha)
    q_form, x_corner = _reading(q_form, x_corner)
    eps = positive_scalar("eps", eps)
    tol = positive_scalar("tol", tol)
    if not derivative_gain:
        mu = None
    if solver_options is not None and not isinstance(solver_options, dict):
        raise TypeError("solver_options must be a dict of Clarabel options, or None")
    r, n, m = model.r, model.n, model.m
    vertices = derivative_vertices(-phi, phi)
    A, B = list(model.A), list(model.B)

    # variables
    Tv = [cp.Variable((n, n), symmetric=True, name=f"T{k}") for k in range(r)]
    Rv = cp.Variable((n, n), name="R")
    Sv = [cp.Variable((m, n), name=f"S{j}") for j in range(r)]
    Hv = cp.Variable((n, n), symmetric=True, name="H")
    V: dict[str, Any] = {"T": Tv, "R": Rv, "S": Sv, "H": Hv}
    if derivative_gain:
        V["U"] = [cp.Variable((m, n), name=f"U{k}") for k in range(r)]

    def sym(G: Any) -> Any:
        return 0.5 * (G + G.T)

    constraints = []
    theo = lmis.global_blocks(V, A, B, [alpha * a for a in A], [alpha * b for b in B],
                              alpha, vertices, cp.bmat)
    for _, G in theo:
        constraints.append(sym(G) << -eps * np.eye(G.shape[0]))
    fams = local_blocks(V, A, B, alpha, phi, mu, xbar, zeta, vertices, cp.bmat,
                        q_form=q_form, x_corner=x_corner)
    for fam in ("omega1", "Q", "X", "lyapQF"):
        for _, G in fams[fam]:
            constraints.append(sym(G) << 0)
    problem = cp.Problem(cp.Maximize(cp.log_det(Hv)), constraints)

    opts = dict(SOLVER_DEFAULTS)
    opts.update(solver_options or {})
    status, solve_time, message = "solver_error", float("nan"), ""
    values: dict[str, np.ndarray] | None = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.solve(solver=cp.CLARABEL, **opts)
        status = str(problem.status)
        stats = problem.solver_stats
        if stats is not None and stats.solve_time is not None:
            solve_time = float(stats.solve_time)
        if Rv.value is None or Hv.value is None:
            message = f"the solver returned no point (status {status})"
        else:
            values = {"T": np.stack([np.asarray(t.value, float) for t in Tv]),
                      "R": np.asarray(Rv.value, float),
                      "S": np.stack([np.asarray(s.value, float) for s in Sv]),
                      "H": np.asarray(Hv.value, float)}
            if derivative_gain:
                values["U"] = np.stack([np.asarray(u.value, float) for u in V["U"]])
            if not all(np.all(np.isfinite(a)) for a in values.values()):
                values, message = None, f"the solver returned NaN (status {status})"
    except Exception as exc:  # noqa: BLE001 - Clarabel's numerical failures, bad options
        status, message = "solver_error", f"the solver failed: {type(exc).__name__}: {exc}"

    method = "local" if derivative_gain else "local-noL"
    if (q_form, x_corner) != (Q_FORMS[0], X_CORNERS[0]):  # a variant, not Theorem 3
        method += f" [q_form={q_form}, x_corner={x_corner}]"
    nanK = np.full((r, m, n), np.nan)
    K, L, P = nanK, (nanK.copy() if derivative_gain else np.zeros((r, m, n))), \
        np.full((r, n, n), np.nan)
    H = np.full((n, n), np.nan)
    log_det_H, margin, feasible = float("nan"), float("nan"), False
    block_margins: dict[str, float] = {}
    family_margins = {f: float("nan") for f in FAMILIES}
    if values is not None:
        values["T"] = 0.5 * (values["T"] + np.transpose(values["T"], (0, 2, 1)))
        values["H"] = 0.5 * (values["H"] + values["H"].T)
        H = values["H"]
        evaluated = evaluate_local_blocks(model, values, alpha, phi, mu, xbar, zeta,
                                          q_form=q_form, x_corner=x_corner)
        for fam, blocks in evaluated.items():
            bm = _margins(blocks)
            block_margins.update({f"{fam}:{k}": val for k, val in bm.items()})
            family_margins[fam] = max(bm.values()) if bm else float("-inf")
        margin = family_margins["theo_suff"]
        h_eigs = np.linalg.eigvalsh(H)
        if h_eigs.min() > 0:
            log_det_H = float(np.sum(np.log(h_eigs)))
        K, L, P, inv_msg = _recover("global" if derivative_gain else "global-noL",
                                    values, r, n, m)
        bad = [f for f in FAMILIES[1:] if family_margins[f] > tol]
        if inv_msg:
            message = inv_msg
        elif not margin < 0:
            message = (f"infeasible: eq. theo_suff has a largest eigenvalue {margin:.3g} "
                       f">= 0 (solver status {status})")
        elif bad:
            message = ("infeasible: " + ", ".join(f"{f} margin {family_margins[f]:.3g}"
                                                  for f in bad)
                       + f" > tol = {tol:g} (solver status {status})")
        elif not h_eigs.min() > 0:
            message = f"H is not positive definite (smallest eigenvalue {h_eigs.min():.3g})"
        else:
            feasible = True
    return LocalDesign(method=method, feasible=feasible, K=K, L=L, P=P, margin=margin,
                       status=status, solve_time=solve_time,
                       wall_time=time.perf_counter() - start, objective=log_det_H,
                       variables=values or {}, block_margins=block_margins,
                       message=message, alpha=alpha, vertices=vertices, model=model,
                       H=H, log_det_H=log_det_H, family_margins=family_margins, phi=phi,
                       mu=mu, xbar=xbar, zeta=zeta, eps=eps, tol=tol)
