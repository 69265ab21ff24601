"""Readings of a printed local design: which variant of Theorem 3 produced it?

The paper prints, for its example of section 3.2.1, gains ``K_j``, ``L_k`` and Lyapunov
matrices ``P_i`` that violate its own conditions (eqs. omega1, qii/qij, Xiuq) as the
statement reads. A *reading* is a variant of the conditions under which they might have
been computed: another box ``xbar`` (eq. hyper_rect), another form of the Q blocks, the
proof's ``1 - mu^2`` in the X blocks (the options ``q_form`` and ``x_corner`` of
:func:`tsfuzzy.design_local`). For each reading, :func:`diagnose` re-solves Theorem 3
with it (:func:`tsfuzzy.design_local`), compares the re-solved matrices with the printed
ones, and checks the printed ones against the reading's blocks in their ``R``-free form
(:func:`tsfuzzy.certificates.gain_form_margins`). Two helpers check what the ``R``-free blocks
cannot: :func:`decrease_margin`, the Lyapunov decrease that eq. theo_suff implies for
every ``R``, and :func:`common_ellipse`, the largest ellipse ``x'H^{-1}x <= 1`` that
eq. lyapQF allows with the printed ``P`` (``H <= P_i^{-1}``; the paper prints no ``H``).
:func:`rounding_margins` asks, block by block, whether a violation survives a
perturbation of the printed entries within their last printed digit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import _solve
from .. import methods as _methods
from ..certificates import gain_form_margins
from ..lmis import Q_FORMS, X_CORNERS
from ..local import design_local
from ..models import TSModel
from ..polytope import derivative_vertices
from ..results import LocalDesign

__all__ = [
    "Reading",
    "ReadingResult",
    "common_ellipse",
    "decrease_margin",
    "diagnose",
    "rounding_margins",
]


def _stack(name: str, value: ArrayLike, shape: tuple) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers") from None
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


def _matrices(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike):
    if not isinstance(model, TSModel):
        raise TypeError(f"model must be a tsfuzzy.TSModel, got {type(model).__name__}")
    r, n, m = model.r, model.n, model.m
    K = _stack("K", K, (r, m, n))
    L = _stack("L", L, (r, m, n))
    P = _stack("P", P, (r, n, n))
    if np.abs(P - P.transpose(0, 2, 1)).max() > 1e-12 * max(1.0, np.abs(P).max()):
        raise ValueError("P must be symmetric (choose a symmetric reading of printed "
                         "matrices explicitly)")
    return K, L, P


@dataclass(frozen=True)
class Reading:
    """A variant of Theorem 3's conditions under which printed matrices may have arisen.

    Attributes
    ----------
    name : str
        A short label.
    xbar : (n,) ndarray
        The box of eq. hyper_rect.
    q_form : str
        One of :data:`tsfuzzy.lmis.Q_FORMS`.
    x_corner : str
        One of :data:`tsfuzzy.lmis.X_CORNERS`.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import readings
    >>> reading = readings.Reading("box 2.5", np.array([2.5, 1.35 * np.pi]))
    >>> reading.q_form, reading.x_corner
    ('statement', '(1-mu)^2')
    """

    name: str
    xbar: np.ndarray
    q_form: str = "statement"
    x_corner: str = "(1-mu)^2"

    def __post_init__(self) -> None:
        if self.q_form not in Q_FORMS:
            raise ValueError(f"q_form must be one of {Q_FORMS}, got {self.q_form!r}")
        if self.x_corner not in X_CORNERS:
            raise ValueError(f"x_corner must be one of {X_CORNERS}, got {self.x_corner!r}")


@dataclass(frozen=True, eq=False)
class ReadingResult:
    """Outcome of :func:`diagnose` for one reading.

    Attributes
    ----------
    reading : Reading
    design : LocalDesign
        Theorem 3 re-solved under the reading.
    difference : dict of str to float
        ``"K"``, ``"L"``, ``"P"``: largest entry of ``|re-solved - printed|`` divided by
        the largest printed entry of that matrix (``nan`` when the re-solved design is
        not feasible: it has no gains).
    printed_margins : dict of str to dict of str to float
        Largest eigenvalue of every block of the printed matrices, by family
        (``"omega1"``, ``"Q"``, ``"X"``), under the reading.
    violated : dict of str to int
        Blocks of each family with a largest eigenvalue above ``tol``.
    tol : float
        The tolerance of ``violated``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples, readings
    >>> ex = examples.doa_example()
    >>> K = np.array([[[13.755, -11.2376]], [[14.9228, -14.5855]]])
    >>> L = np.array([[[-0.1496, 0.1481]], [[0.1496, -0.1481]]])
    >>> P = np.array([[[0.3621, -0.1559], [-0.1559, 0.1227]],
    ...               [[0.2596, -0.1136], [-0.1136, 0.1296]]])
    >>> res = readings.diagnose(ex.model, K, L, P, [readings.Reading("as stated",
    ...                             ex.xbar)], alpha=0.006, phi=28.5, mu=0.83, zeta=ex.zeta)
    >>> res[0].violated
    {'omega1': 3, 'Q': 12, 'X': 8}
    """

    reading: Reading
    design: LocalDesign
    difference: dict
    printed_margins: dict
    violated: dict
    tol: float


def diagnose(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike,
             readings: Sequence[Reading], alpha: float, phi: ArrayLike, mu: ArrayLike,
             zeta: Sequence[ArrayLike], tol: float = 1e-7) -> list[ReadingResult]:
    """Re-solve Theorem 3 under each reading and set the printed matrices against it.

    Parameters
    ----------
    model : TSModel
    K, L : (r, m, n) array_like
        The printed gains.
    P : (r, n, n) array_like
        The printed Lyapunov matrices, symmetric.
    readings : sequence of Reading
    alpha : float
        As in :func:`tsfuzzy.design_local`.
    phi : float or (r,) array_like
        As in :func:`tsfuzzy.design_local`.
    mu : float or (r,) array_like
        As in :func:`tsfuzzy.design_local`.
    zeta : list of r (s_v, n) array_like
        The gradient vertices.
    tol : float, optional
        A block counts as violated if its largest eigenvalue exceeds ``tol``.

    Returns
    -------
    list of ReadingResult

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples, readings
    >>> ex = examples.doa_example()
    >>> K = np.array([[[13.755, -11.2376]], [[14.9228, -14.5855]]])
    >>> L = np.array([[[-0.1496, 0.1481]], [[0.1496, -0.1481]]])
    >>> P = np.array([[[0.3621, -0.1559], [-0.1559, 0.1227]],
    ...               [[0.2596, -0.1136], [-0.1136, 0.1296]]])
    >>> wide = readings.Reading("box 2.5", np.array([2.5, 1.35 * np.pi]))
    >>> res = readings.diagnose(ex.model, K, L, P, [wide], alpha=0.006, phi=28.5,
    ...                             mu=0.83, zeta=ex.zeta)
    >>> res[0].design.feasible, sorted(res[0].difference)
    (True, ['K', 'L', 'P'])
    """
    K, L, P = _matrices(model, K, L, P)
    if not all(isinstance(rd, Reading) for rd in readings):
        raise TypeError("readings must be a sequence of tsfuzzy.paper.readings.Reading")
    out = []
    for rd in readings:
        d = design_local(model, alpha=alpha, phi=phi, mu=mu, xbar=rd.xbar, zeta=zeta, q_form=rd.q_form,
                         x_corner=rd.x_corner)
        # a design that is not feasible has no gains (NaN): its differences are nan
        diff = {name: float(np.abs(got - ref).max() / np.abs(ref).max())
                for name, got, ref in (("K", d.K, K), ("L", d.L, L), ("P", d.P, P))}
        margins = gain_form_margins(model, K, L, P, phi, mu, rd.xbar, zeta, by_block=True,
                                    q_form=rd.q_form, x_corner=rd.x_corner)
        violated = {f: int(sum(v > tol for v in blocks.values()))
                    for f, blocks in margins.items()}
        out.append(ReadingResult(reading=rd, design=d, difference=diff,
                                 printed_margins=margins, violated=violated, tol=tol))
    return out


def decrease_margin(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike,
                    phi: ArrayLike, n_h: int = 201) -> float:
    """Largest eigenvalue of ``A_cl'P(h) + P(h)A_cl + P(hdot)`` over ``h`` and ``hdot``.

    Eq. theo_suff implies, for any ``R``, that this matrix is negative definite for every
    ``h`` of the simplex and every ``hdot`` of ``D_p = {|v| <= phi, sum v = 0}``, with
    ``A_cl = A(h) + B(h)[K(h) + L(hdot)]``. Being affine in ``hdot``, it is checked at the
    vertices of ``D_p``; ``h`` runs over ``n_h`` points of the simplex's edge (``r = 2``)
    or over its vertices, edge midpoints and centre (``r > 2``).

    Parameters
    ----------
    model : TSModel
    K, L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric.
    phi : float or (r,) array_like
        The derivative bounds.
    n_h : int, optional
        Points of the simplex for ``r = 2``.

    Returns
    -------
    float
        Negative if the decrease holds at every point checked.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples, readings
    >>> ex = examples.doa_example()
    >>> K = np.array([[[13.755, -11.2376]], [[14.9228, -14.5855]]])
    >>> L = np.array([[[-0.1496, 0.1481]], [[0.1496, -0.1481]]])
    >>> P = np.array([[[0.3621, -0.1559], [-0.1559, 0.1227]],
    ...               [[0.2596, -0.1136], [-0.1136, 0.1296]]])
    >>> bool(readings.decrease_margin(ex.model, K, L, P, phi=28.5) < 0)
    True
    """
    K, L, P = _matrices(model, K, L, P)
    r = model.r
    phi = np.broadcast_to(np.asarray(phi, dtype=float), (r,))
    if isinstance(n_h, bool) or not isinstance(n_h, (int, np.integer)) or n_h < 2:
        raise ValueError(f"n_h must be an integer >= 2, got {n_h!r}")
    verts = derivative_vertices(-phi, phi)
    if r == 2:
        a = np.linspace(0.0, 1.0, int(n_h))
        hs = np.column_stack([a, 1 - a])
    else:
        eye = np.eye(r)
        mids = [(eye[i] + eye[j]) / 2 for i in range(r) for j in range(i + 1, r)]
        hs = np.vstack([eye, mids, np.full(r, 1.0 / r)])
    worst = -np.inf
    for h in hs:
        Ah, Bh = model.A_of(h), model.B_of(h)
        Ph, Kh = np.tensordot(h, P, axes=1), np.tensordot(h, K, axes=1)
        for v in verts:
            Acl = Ah + Bh @ (Kh + np.tensordot(v, L, axes=1))
            G = Acl.T @ Ph + Ph @ Acl + np.tensordot(v, P, axes=1)
            worst = max(worst, float(np.linalg.eigvalsh(G).max()))
    return worst


def common_ellipse(P: ArrayLike) -> tuple[np.ndarray, float]:
    """The largest ``H`` (in ``log det``) with ``H <= P_i^{-1}`` for every ``i``.

    Eq. lyapQF, ``-R - R' + T_i + H <= 0``, implies ``P_i <= H^{-1}`` (because
    ``-R'H^{-1}R <= -R - R' + H``), so this ``H`` bounds what any design with these
    ``P_i`` can reach; its ellipse ``x'H^{-1}x <= 1`` has area ``pi sqrt(det H)``.

    Parameters
    ----------
    P : (r, n, n) array_like
        Symmetric positive definite.

    Returns
    -------
    H : (n, n) ndarray
    log_det : float

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import readings
    >>> H, log_det = readings.common_ellipse([np.diag([1.0, 4.0]), np.diag([4.0, 1.0])])
    >>> np.round(H, 3), round(log_det, 3)
    (array([[0.25, 0.  ],
           [0.  , 0.25]]), -2.773)
    """
    try:
        P = np.asarray(P, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("P must be an array of real numbers") from None
    if P.ndim != 3 or P.shape[1] != P.shape[2] or not np.all(np.isfinite(P)):
        raise ValueError(f"P must be a finite (r, n, n) stack, got shape {P.shape}")
    if np.abs(P - P.transpose(0, 2, 1)).max() > 1e-12 * max(1.0, np.abs(P).max()):
        raise ValueError("P must be symmetric")
    if min(np.linalg.eigvalsh(Pi).min() for Pi in P) <= 0:
        raise ValueError("P must be positive definite")
    r, n = P.shape[:2]
    inv = [0.5 * (np.linalg.inv(Pi) + np.linalg.inv(Pi).T) for Pi in P]
    # through the one path of every design (Clarabel with its own default step, cvxpy
    # path); a solver failure is a result: no ellipse. Certified with numpy: H > 0 and
    # H <= P_i^{-1} (to 1e-7) for every rule
    out = _solve.pose(_methods.get("common-ellipse"), (r, n, 0), {"P_inv": inv},
                      solver_options={"max_step_fraction": 0.99}, margin_tol=0.0,
                      tol=1e-7, cache=False)
    if not out.feasible:
        return np.full((n, n), np.nan), float("nan")
    H = out.values["H"]
    return H, float(np.linalg.slogdet(H)[1])


def rounding_margins(model: TSModel, K: ArrayLike, L: ArrayLike, P: ArrayLike,
                     phi: ArrayLike, mu: ArrayLike, xbar: ArrayLike,
                     zeta: Sequence[ArrayLike], half_unit: float = 5e-5, n: int = 200,
                     seed: int = 0, q_form: str = "statement",
                     x_corner: str = "(1-mu)^2") -> dict[str, dict[str, float]]:
    """Smallest largest-eigenvalue of every block over perturbations within rounding.

    Every entry of ``K``, ``L`` and ``P`` is moved by a uniform draw in
    ``[-half_unit, half_unit]`` (``P`` symmetrised afterwards), ``n`` times, and the
    blocks of :func:`tsfuzzy.certificates.gain_form_margins` are evaluated each time. A block
    whose value stays above zero in every draw is violated robustly: no rounding of the
    printed digits explains it (as far as the draws go).

    Parameters
    ----------
    model : TSModel
    K, L : (r, m, n) array_like
    P : (r, n, n) array_like
        Symmetric.
    phi, mu : float or (r,) array_like
        As in :func:`tsfuzzy.design_local`.
    xbar : (n,) array_like
        The box.
    zeta : list of r (s_v, n) array_like
        The gradient vertices.
    half_unit : float, optional
        Half a unit of the last printed digit (``5e-5`` for four decimals).
    n : int, optional
        Number of draws.
    seed : int, optional
    q_form : str, optional
        As in :func:`tsfuzzy.lmis.local_blocks`.
    x_corner : str, optional
        As in :func:`tsfuzzy.lmis.local_blocks`.

    Returns
    -------
    dict of str to dict of str to float
        By family, by block label: the smallest largest-eigenvalue over the draws.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples, readings
    >>> ex = examples.doa_example()
    >>> K = np.array([[[13.755, -11.2376]], [[14.9228, -14.5855]]])
    >>> L = np.array([[[-0.1496, 0.1481]], [[0.1496, -0.1481]]])
    >>> P = np.array([[[0.3621, -0.1559], [-0.1559, 0.1227]],
    ...               [[0.2596, -0.1141], [-0.1141, 0.1296]]])
    >>> low = readings.rounding_margins(ex.model, K, L, P, 28.5, 0.83, ex.xbar, ex.zeta,
    ...                                     n=20)
    >>> {f: sum(v > 0 for v in blocks.values()) for f, blocks in low.items()}
    {'omega1': 2, 'Q': 12, 'X': 8}
    """
    K, L, P = _matrices(model, K, L, P)
    half_unit = float(half_unit)
    if not half_unit > 0:
        raise ValueError(f"half_unit must be > 0, got {half_unit}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    rng = np.random.default_rng(seed)
    low: dict[str, dict[str, float]] = {}
    for _ in range(int(n)):
        Pp = P + rng.uniform(-half_unit, half_unit, size=P.shape)
        Pp = 0.5 * (Pp + Pp.transpose(0, 2, 1))
        Kp = K + rng.uniform(-half_unit, half_unit, size=K.shape)
        Lp = L + rng.uniform(-half_unit, half_unit, size=L.shape)
        g = gain_form_margins(model, Kp, Lp, Pp, phi, mu, xbar, zeta, by_block=True,
                              q_form=q_form, x_corner=x_corner)
        for fam, blocks in g.items():
            cur = low.setdefault(fam, {})
            for label, val in blocks.items():
                cur[label] = min(cur.get(label, np.inf), float(val))
    return low
