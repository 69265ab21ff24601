"""A region of attraction on the plant, per design, with what each hypothesis rests on.

On an exact TS model of a plant (:func:`tsfuzzy.sector.sector_model`, the model *is* the
plant on its region where the premises keep to their bounds), a certified design proves
a region of attraction of the plant itself, under hypotheses that differ by design.
:func:`region_of_attraction` names the set, lists every hypothesis with how it is
established, and sizes the set in a reader's terms (:class:`RegionOfAttraction`):

* **quadratic PDC** (``"quadratic"``, ``"quadratic-region"``), ``V = x'X^{-1}x`` with the
  certified ``X = P^{-1}``: the LMIs make ``Vdot < 0`` for every convex blend of the
  memberships, so every level set ``{x'X^{-1}x <= c}`` inside the region is invariant
  and attracted to the origin; no bound on ``hdot`` is needed. On a box the largest one
  has ``c = min_k xbar_k^2 / X_kk`` (``xbar_k = min(-lo_k, hi_k)``: the largest value
  of ``x_k`` on the ellipse is ``sqrt(c X_kk)``), computed so that the float is at most
  the exact value. Hypotheses: the certified verdict; the model is the plant on the
  region (the premise bounds); the level set lies in the region (closed form).
* **Theorem 3** (:class:`~tsfuzzy.results.LocalDesign`): ``Omega*(1)``, the component
  that holds the origin of ``{x in the box : x'P(h(x))x <= 1}``. Hypotheses: eq-theo-suff
  (strict, certified); eq-omega1 puts the set in the box, eq-qii / eq-qij bound
  ``|hdot_v| <= phi_v`` on it (with eq-xiuq's loop factors, with the derivative gain):
  non-strict families, posed with a small margin (``NONSTRICT_MARGIN``, 1e-7) so that
  the solver's point, which misses a constraint by its tolerance, can still satisfy them
  as stated: proven when their certified margins are ``<= 0``, and otherwise accepted at
  the certificate's tolerance ``tol`` (``FAMILY_TOL``), which is said; the
  law is well posed there (:attr:`~tsfuzzy.results.LocalDesign.well_posed`); ``zeta``
  encloses the membership gradients on the box (the sector model's
  ``zeta_provenance``); the model is the plant on the box.
* **Theorem 2** (and the other global designs with a fuzzy Lyapunov function):
  ``V = x'P(h)x`` decreases only while ``hdot`` stays in the set the design assumed,
  and that bound holds a priori on the region only where the memberships depend on
  states whose derivatives do not involve the input (the rows of ``B(z)`` that are zero).
  Where a membership depends on a driven state (its gradient's box in ``zeta`` is not
  zero there), nothing bounds ``hdot`` before the gains are known: *no guarantee on the
  plant*, and the reason. Otherwise the a priori bound ``|hdot_v| <= sum_i
  max |dh_v/dx_i| max |xdot_i|`` is compared with the design's bound (the gradient bounds
  are the sector model's ``zeta``: estimated unless proven).

Each hypothesis is **proven** (by a certified LMI verdict, or a closed-form bound
computed with a stated rounding margin), **within tolerance** (certified to a stated
tolerance, not to ``<= 0``), **estimated** (by samples: a sector model's bounds found or
checked on a grid, ``zeta`` sampled; anything its provenance calls an estimate or
"checked on" a sample), **not established** (nothing implies it), or **not holding**.
The region is *proven* only if every hypothesis is proven; it is *not proven* if some
rest on estimates or tolerances (the result names them); there is *no guarantee* if one
is not established or does not hold.

The proofs are of the certified decision variables (``X`` and ``M_j``; ``T_i``, ``R``,
``S_j``, ``U_k``): a design's ``K``, ``L`` and ``P`` are their floating-point recovery
(``K_j = M_j X^{-1}``, ...), whose rounding the strict margins cover but this module does
not bound. The sets of a fuzzy ``P`` are drawn with the design's ``P``.

The sizes: the share of the region the set covers, the largest ball around the origin
and the largest scaled copy ``|x_k| <= s xbar_k`` of the region's centred box inside it.
For an ellipse they are closed forms (floating point); for ``Omega*(1)`` (a fuzzy ``P``)
they are sampled: the share by counting the nodes of a grid of the box in the component
of the origin, the ball and the box by the first exit along rays from the origin, each
sampled; sampled sizes are estimates, never proofs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import ndimage

from . import _boxes, _validation
from . import methods as _methods
from .doa import lyapunov_values
from .gradients import check_zeta
from .models import TSModel
from .results import FEASIBLE, Design, LocalDesign
from .sector import SectorModel

__all__ = [
    "ESTIMATED",
    "HYPOTHESIS_STATUSES",
    "NOT_ESTABLISHED",
    "NOT_HOLDING",
    "NOT_PROVEN",
    "NO_GUARANTEE",
    "PROVEN",
    "REGION_STATUSES",
    "TOLERANCE",
    "Hypothesis",
    "RegionOfAttraction",
    "region_of_attraction",
]

#: A hypothesis proven: by a certified LMI verdict, or a closed-form bound computed with
#: a stated rounding margin. Also the status of a region whose hypotheses are all proven.
PROVEN = "proven"
#: Certified to a stated tolerance (Theorem 3's non-strict families at ``tol``), not
#: proven to hold as written.
TOLERANCE = "within tolerance"
#: Rests on samples (bounds or gradients found or checked on a grid).
ESTIMATED = "estimated"
#: Nothing implies it (for example a bound on ``hdot`` that a design assumes).
NOT_ESTABLISHED = "not established"
#: It fails (a design that is not certified feasible, a box outside the region).
NOT_HOLDING = "not holding"
#: The statuses of a hypothesis, from the strongest.
HYPOTHESIS_STATUSES: tuple[str, ...] = (PROVEN, TOLERANCE, ESTIMATED, NOT_ESTABLISHED,
                                        NOT_HOLDING)
#: The region rests on estimates or tolerances (it holds if they are right).
NOT_PROVEN = "not proven"
#: Some hypothesis is not established or does not hold: the design proves no region of
#: attraction of the plant.
NO_GUARANTEE = "no guarantee"
#: The statuses of a region.
REGION_STATUSES: tuple[str, ...] = (PROVEN, NOT_PROVEN, NO_GUARANTEE)

_U = np.finfo(float).eps / 2          # unit round-off
_ROUND_DOWN = 16 * _U                 # relative margin taken off a computed level
_TINY = np.finfo(float).tiny          # below it the relative error bounds do not hold
_GRID_POINTS = 40000                  # nodes of the default grid of a sampled share
_RAY_AXIS = {2: 181, 3: 15, 4: 7, 5: 5}  # nodes per edge of the cube of ray directions


@dataclass(frozen=True)
class Hypothesis:
    """One hypothesis of a region of attraction, and how it is established.

    Attributes
    ----------
    name : str
        A short name: ``"certified"``, ``"exact model"``, ``"inside region"``,
        ``"inside box"``, ``"hdot bound"``, ``"loop factors"``, ``"well posed"``,
        ``"zeta"``.
    statement : str
        What it says.
    status : str
        One of :data:`HYPOTHESIS_STATUSES`.
    by : str
        How it is established (by what proof, estimate or tolerance), or why not.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> h = tsf.attraction.Hypothesis("inside region", "the set lies in the region",
    ...                               "proven", "closed form")
    >>> h.ok, str(h)
    (True, 'inside region: proven (closed form)')
    """

    name: str
    statement: str
    status: str
    by: str

    def __post_init__(self) -> None:
        if self.status not in HYPOTHESIS_STATUSES:
            raise ValueError(f"status must be one of {HYPOTHESIS_STATUSES}, got "
                             f"{self.status!r}")

    @property
    def ok(self) -> bool:
        """Whether the hypothesis is proven."""
        return self.status == PROVEN

    def __str__(self) -> str:
        return f"{self.name}: {self.status} ({self.by})"


@dataclass(frozen=True, eq=False)
class RegionOfAttraction:
    """A design's region of attraction on the plant, from :func:`region_of_attraction`.

    Attributes
    ----------
    method : str
        The design's method (``Design.method``).
    label : str
        Its plain-text label (:func:`tsfuzzy.methods.label`).
    status : str
        One of :data:`REGION_STATUSES`: ``"proven"`` only if every hypothesis is proven;
        ``"not proven"`` if some rest on estimates or tolerances; ``"no guarantee"`` if
        one is not established or does not hold.
    hypotheses : tuple of Hypothesis
        Every hypothesis of the guarantee, with its status and how it is established.
    description : str
        The set, in words.
    level : float
        Its level: ``c`` of ``{x'X^{-1}x <= c}`` (quadratic), ``c`` of ``{x'P(h)x <= c}``
        (Theorem 2), 1 (Theorem 3's ``Omega*(1)``); ``nan`` without a certified design.
    ellipse : (n, n) ndarray or None
        For a quadratic design, ``E = c X`` with the set ``{x'E^{-1}x <= 1}``; None for a
        fuzzy ``P``.
    P : (r, n, n) ndarray
        The design's Lyapunov matrices.
    xbar : (n,) ndarray or None
        The centred box ``|x_k| <= xbar_k`` the set lies in (the region's largest one,
        or Theorem 3's box); None if the region holds none.
    region : (2, n) ndarray
        The sector model's region, rows ``lo`` and ``hi``.
    share : float
        The share of the region's volume the set covers (``nan`` without a guarantee).
    share_how : str
        How ``share`` was computed (closed form or sampled).
    ball_radius : float
        The radius of the largest ball around the origin inside the set.
    ball_how : str
        How ``ball_radius`` was computed.
    box_scale : float
        The largest ``s`` with the box ``|x_k| <= s xbar_k`` inside the set.
    box_how : str
        How ``box_scale`` was computed.
    log_det : float
        ``log det E`` of the ellipse (``nan`` for a fuzzy ``P``).
    resolution : int
        Grid nodes per axis of the sampled sizes (0 when they are closed forms or none).
    model : TSModel
        The sector model's TS model.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> sm = examples.double_well().sector
    >>> roa = tsf.attraction.region_of_attraction(tsf.design_quadratic(sm.model), sm)
    >>> roa.status, roa.rests_on
    ('proven', ())
    >>> [(h.name, h.status) for h in roa.hypotheses]
    [('certified', 'proven'), ('exact model', 'proven'), ('inside region', 'proven')]
    >>> round(roa.share, 2), round(roa.ball_radius, 2), round(roa.box_scale, 2)
    (0.33, 0.55, 0.27)
    """

    method: str
    label: str
    status: str
    hypotheses: tuple
    description: str
    level: float
    ellipse: np.ndarray | None
    P: np.ndarray = field(repr=False)
    xbar: np.ndarray | None
    region: np.ndarray
    share: float
    share_how: str
    ball_radius: float
    ball_how: str
    box_scale: float
    box_how: str
    log_det: float
    resolution: int
    model: TSModel = field(repr=False)

    @property
    def ok(self) -> bool:
        """Whether the region is proven (every hypothesis proven)."""
        return self.status == PROVEN

    @property
    def rests_on(self) -> tuple[str, ...]:
        """The names of the hypotheses that are not proven."""
        return tuple(h.name for h in self.hypotheses if h.status != PROVEN)

    @property
    def message(self) -> str:
        """Why the region is not proven (``""`` if it is), naming the hypotheses."""
        if self.ok:
            return ""
        if self.status == NO_GUARANTEE:
            fails = [h for h in self.hypotheses if h.status in (NOT_ESTABLISHED, NOT_HOLDING)]
            return "no guarantee on the plant: " + "; ".join(
                f"{h.name} {h.status} ({h.by})" for h in fails)
        parts = []
        for status, words in ((ESTIMATED, "on an estimate"), (TOLERANCE, "on a tolerance")):
            names = [h.name for h in self.hypotheses if h.status == status]
            if names:
                parts.append(f"{', '.join(names)} rest{'s' if len(names) == 1 else ''} "
                             f"{words}")
        return "not proven: " + "; ".join(parts)

    def hypothesis(self, name: str) -> Hypothesis:
        """The hypothesis called ``name``.

        Parameters
        ----------
        name : str
            One of the names in :attr:`hypotheses`.

        Returns
        -------
        Hypothesis

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> sm = examples.double_well().sector
        >>> roa = tsf.attraction.region_of_attraction(tsf.design_quadratic(sm.model), sm)
        >>> roa.hypothesis("inside region").status
        'proven'
        """
        for h in self.hypotheses:
            if h.name == name:
                return h
        raise ValueError(f"no hypothesis {name!r}; choose from "
                         f"{[h.name for h in self.hypotheses]}")

    def contains(self, X: ArrayLike) -> np.ndarray:
        """Whether states lie in the set: the ellipse, or for a fuzzy ``P`` the
        sublevel set in the box (every piece of it: the guarantee covers the component
        that holds the origin).

        Parameters
        ----------
        X : (N, n) or (n,) array_like

        Returns
        -------
        (N,) bool ndarray, or bool for one state

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> sm = examples.double_well().sector
        >>> roa = tsf.attraction.region_of_attraction(tsf.design_quadratic(sm.model), sm)
        >>> roa.contains([[0.0, 0.0], [1.5, 1.5]]).tolist()
        [True, False]
        """
        n = self.model.n
        X = _validation.real_array("X", X)
        single = X.ndim == 1
        X = X[None, :] if single else X
        if X.ndim != 2 or X.shape[1] != n:
            raise ValueError(f"X must have shape (N, {n}) or ({n},), got shape {X.shape}")
        if not np.isfinite(self.level) or self.xbar is None:
            out = np.zeros(len(X), dtype=bool)
        elif self.ellipse is not None:
            q = np.einsum("ki,ik->k", X, np.linalg.solve(self.ellipse, X.T))
            out = q <= 1.0
        else:
            out = np.all(np.abs(X) <= self.xbar, axis=1)
            if out.any():
                out[out] = lyapunov_values(self.model, self.P, X[out]) <= self.level
        return bool(out[0]) if single else out

    def __str__(self) -> str:
        lines = [f"{self.label}: {self.status} -- {self.description}"]
        lines += [f"  {h}" for h in self.hypotheses]
        if np.isfinite(self.share):
            lines.append(f"  share of the region {100 * self.share:.1f} % ({self.share_how})")
            lines.append(f"  largest ball: radius {self.ball_radius:.4g} ({self.ball_how})")
            lines.append(f"  largest box: {self.box_scale:.4g} x the region's "
                         f"({self.box_how})")
        return "\n".join(lines)


# -- the hypotheses common to every design ----------------------------------------------

def _certified(design: Design, statement: str) -> Hypothesis:
    if design.verdict == FEASIBLE and design.has_gains:
        return Hypothesis("certified", statement, PROVEN,
                          f"the design's verdict 'feasible': its blocks, re-evaluated with "
                          f"numpy at the solver's numbers, passed the acceptance rule "
                          f"(largest eigenvalue of the strict blocks {design.margin:.3g})")
    why = design.message or "no certified numbers"
    return Hypothesis("certified", statement, NOT_HOLDING,
                      f"the design's verdict is {design.verdict!r}: {why}")


def _exact_model(sector: SectorModel, box: np.ndarray | None = None) -> Hypothesis:
    where = "region" if box is None else "box |x| <= xbar"
    statement = (f"on the {where} the TS model is the plant: every premise z_j stays in its "
                 f"bounds [a_j, b_j], so the memberships are a convex blend and "
                 f"sum_i h_i (A_i x + B_i u) = A(z(x)) x + B(z(x)) u (A(z), B(z) affine in z), "
                 f"which is the plant's f(x, u) (the identity); the rule matrices are the "
                 f"corners of the box of z rounded to double precision, a relative 1e-16 "
                 f"that the strict margins are taken to cover")
    lo, hi = sector.region
    if box is not None:
        reach = np.minimum(-lo, hi)
        over = np.flatnonzero(box > reach)
        if over.size:
            k = int(over[0])
            return Hypothesis("exact model", statement, NOT_HOLDING,
                              f"the box reaches beyond the region in x{k + 1}: xbar = "
                              f"{box[k]:.6g} > {reach[k]:.6g}")
    words = [f"z{j + 1} in [{a:.6g}, {b:.6g}]: {how}"
             for j, ((a, b), how) in enumerate(zip(sector.bounds, sector.provenance,
                                                   strict=True))]
    words.append(f"the identity: {sector.identity}")
    if sector.equations is not None:
        words.append("the coefficients of A(z) and B(z) are doubles exactly: "
                     + ("yes" if sector.equations.coefficients_exact else
                        "no (rounded to double precision, as the rule matrices are)"))
    proven = (all(how.startswith(("proven", "given, proven")) for how in sector.provenance)
              and sector.identity.startswith(("proven", "by construction")))
    return Hypothesis("exact model", statement, PROVEN if proven else ESTIMATED,
                      "; ".join(words))


def _overall(hypotheses: list[Hypothesis]) -> str:
    statuses = {h.status for h in hypotheses}
    if statuses & {NOT_ESTABLISHED, NOT_HOLDING}:
        return NO_GUARANTEE
    if statuses & {ESTIMATED, TOLERANCE}:
        return NOT_PROVEN
    return PROVEN


# -- closed forms -----------------------------------------------------------------------

def _level_below(numerators: np.ndarray, denominators: np.ndarray) -> float:
    """``min(numerators / denominators)`` rounded down: at most the exact value.

    The numerators are ``fl(xbar_k^2)`` (one rounding), each quotient is one more and the
    margin one more, so ``q (1 - 16 u)`` is below the exact minimum as long as nothing
    underflows (checked)."""
    q = float(np.min(numerators / denominators))
    if not (np.all(numerators >= _TINY) and q >= _TINY):
        raise ValueError("the region's box is too small for floating point (xbar_k^2 "
                         "underflows): scale the states")
    return q * (1.0 - _ROUND_DOWN)


def _inverse_diagonal_upper(P: np.ndarray) -> np.ndarray | None:
    """Upper bounds of the diagonal of ``P^{-1}`` for a symmetric positive definite
    float ``P`` (n, n), or None if the residual check fails.

    With ``Y = fl(P^{-1})`` and ``R = I - P Y`` (exact), ``P^{-1} = Y + P^{-1} R`` and
    ``||P^{-1}||_2 <= ||Y||_F / (1 - ||R||_F)``, so ``(P^{-1})_kk <= Y_kk +
    ||Y||_F ||R e_k||_2 / (1 - ||R||_F)``. ``|R - fl(I - P Y)| <= gamma_{n+1} (|P||Y| + I)``
    entrywise; every bound is enlarged by ``(1 + 4 (n + 4) u)`` for its own rounding."""
    n = P.shape[0]
    Y = np.linalg.solve(P, np.eye(n))
    g = (n + 1) * _U / (1 - (n + 1) * _U)
    grow = 1.0 + 4 * (n + 4) * _U
    Rb = (np.abs(np.eye(n) - P @ Y) + g * (np.abs(P) @ np.abs(Y) + np.eye(n))) * grow
    r_all = float(np.linalg.norm(Rb)) * grow
    if not r_all < 0.5:
        return None
    y_norm = float(np.linalg.norm(Y)) * grow
    bound = y_norm * np.linalg.norm(Rb, axis=0) * grow / (1.0 - r_all) * grow
    return (np.diag(Y) + bound) * grow


def _ellipse_sizes(E: np.ndarray, xbar: np.ndarray, region: np.ndarray) -> dict:
    """Share, ball and box of ``{x'E^{-1}x <= 1}`` inside the region, in closed form."""
    n = E.shape[0]
    lo, hi = region
    sign, logdet = np.linalg.slogdet(E)
    log_unit = 0.5 * n * math.log(math.pi) - math.lgamma(0.5 * n + 1.0)  # unit ball
    share = math.exp(log_unit + 0.5 * logdet - float(np.sum(np.log(hi - lo))))
    radius = math.sqrt(max(float(np.linalg.eigvalsh(E)[0]), 0.0))
    # a box lies in a convex set iff its corners do: the corners with x_1 > 0 suffice
    signs = _boxes.corners(-np.ones(n), np.ones(n))
    corners = signs[signs[:, 0] > 0] * xbar
    q = np.einsum("ki,ik->k", corners, np.linalg.solve(E, corners.T))
    return {"share": share,
            "share_how": "closed form: the ellipsoid's volume over the region's "
                         "(floating point)",
            "ball_radius": radius,
            "ball_how": "closed form: sqrt(lambda_min(E)) = sqrt(c / lambda_max(P)) "
                        "(floating point)",
            "box_scale": 1.0 / math.sqrt(float(q.max())),
            "box_how": "closed form: the box s xbar lies in the ellipse iff its corners "
                       "do, s = 1 / sqrt(max over the corners v of v'E^{-1}v) "
                       "(floating point)",
            "log_det": float(logdet) if sign > 0 else float("nan"), "resolution": 0}


# -- sampled sizes of a fuzzy level set -------------------------------------------------

def _resolution(resolution: Any, n: int) -> int:
    if resolution is None:
        k = round(_GRID_POINTS ** (1.0 / n))
        return max(11, k // 2 * 2 + 1)
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) \
            or resolution < 11 or resolution % 2 == 0:
        raise ValueError(f"resolution must be an odd integer >= 11 (so the origin is a "
                         f"grid node), got {resolution!r}")
    return int(resolution)


def _directions(n: int) -> np.ndarray:
    """The nodes of a grid on the surface of the cube ``[-1, 1]^n``, (k, n)."""
    k = _RAY_AXIS.get(n, 3)
    pts = _boxes.grid(-np.ones(n), np.ones(n), k)
    return pts[np.abs(pts).max(axis=1) == 1.0]


def _sampled_sizes(model: TSModel, P: np.ndarray, level: float, xbar: np.ndarray,
                   region: np.ndarray, resolution: int) -> dict:
    """Share, ball and box of the component of ``{x in box : x'P(h)x <= level}`` that
    holds the origin, sampled."""
    n = model.n
    lo, hi = region
    # the centres of resolution^n equal cells of the box (the midpoint rule; an odd count
    # puts the origin at the centre of the middle cell)
    half = xbar * (1.0 - 1.0 / resolution)
    axes = [np.linspace(-h, h, resolution) for h in half]
    X = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    V = lyapunov_values(model, P, X).reshape((resolution,) * n)
    labels, _ = ndimage.label(V <= level)
    centre = labels[(resolution // 2,) * n]
    inside = int(np.sum(labels == centre)) if centre else 0
    share = inside / V.size * float(np.prod(2 * xbar) / np.prod(hi - lo))
    # rays from the origin to the nodes of the box's surface: the first sample outside
    U = _directions(n)
    D = U * xbar
    samples = 1000 if n == 2 else 250
    steps = np.arange(1, samples + 1) / samples
    pts = (steps[None, :, None] * D[:, None, :]).reshape(-1, n)
    above = (lyapunov_values(model, P, pts) > level).reshape(len(D), samples)
    first = np.where(above.any(axis=1), np.argmax(above, axis=1), samples)
    s = first / samples  # the last sample inside (1: the ray reaches the box)
    nodes = " x ".join([str(resolution)] * n)
    rays = (f"sampled: the last point inside before the first outside along {len(D)} rays "
            f"from the origin to the box's surface, {samples} points each (an excursion "
            f"between them can be missed)")
    return {"share": share,
            "share_how": f"sampled: the share of the cells of a grid of {nodes} cells of "
                         f"the box whose centre is in the component of the origin"
                         + ("" if np.allclose(2 * xbar, hi - lo) else
                            ", times the box's share of the region"),
            "ball_radius": float(np.min(s * np.linalg.norm(D, axis=1))), "ball_how": rays,
            "box_scale": float(np.min(s)), "box_how": rays, "log_det": float("nan"),
            "resolution": resolution}


def _no_sizes(why: str) -> dict:
    return {"share": float("nan"), "share_how": why, "ball_radius": float("nan"),
            "ball_how": why, "box_scale": float("nan"), "box_how": why,
            "log_det": float("nan"), "resolution": 0}


# -- per design -------------------------------------------------------------------------

def _certified_X(design: Design) -> np.ndarray:
    """The quadratic design's certified ``X = P^{-1}`` (its decision variable)."""
    n = design.model.n
    for key in ("X", "H"):
        value = design.variables.get(key)
        if value is not None and np.shape(value) == (n, n):
            return np.asarray(value, dtype=float)
    raise ValueError(f"the {design.method!r} design has no decision variable X (n, n) "
                     f"= P^{{-1}} among its variables {sorted(design.variables)}")


def _quadratic(design: Design, sector: SectorModel) -> dict:
    hyps = [_certified(design, "the quadratic PDC's LMIs hold at the certified X and M_j: "
                               "X > 0, N_ii < 0, N_ij + N_ji < 0, so V = x'X^{-1}x decreases "
                               "along the closed loop K_j = M_j X^{-1} for every convex "
                               "blend of the memberships (no bound on hdot is needed)"),
            _exact_model(sector)]
    statement = ("the level set {x'X^{-1}x <= c} lies in the region (then it is invariant "
                 "and attracted to the origin)")
    xbar, level, E = sector.xbar, float("nan"), None
    if xbar is None:
        hyps.append(Hypothesis("inside region", statement, NOT_HOLDING,
                               "the region does not contain the origin in its interior: no "
                               "level set around it lies in the region"))
    elif not hyps[0].ok:
        hyps.append(Hypothesis("inside region", statement, NOT_ESTABLISHED,
                               "no certified X"))
    else:
        X = _certified_X(design)
        level = _level_below(xbar ** 2, np.diag(X))
        E = level * X
        hyps.append(Hypothesis(
            "inside region", statement, PROVEN,
            f"closed form: the largest |x_k| on the ellipse is sqrt(c X_kk) <= xbar_k for "
            f"c = min_k xbar_k^2 / X_kk = {level:.10g} (xbar_k = min(-lo_k, hi_k)), "
            f"computed from the certified X and rounded down by a relative 16 u (u the "
            f"unit round-off), so it is at most the exact value"))
    return {"hypotheses": hyps, "level": level, "ellipse": E, "xbar": xbar,
            "description": f"the ellipse {{x'X^{{-1}}x <= c}}, c = {level:.6g}, with the "
                           f"certified X = P^{{-1}} (the largest level set of V = x'Px "
                           f"inside the region)"}


def _apriori_hdot(design: Design, sector: SectorModel) -> Hypothesis:
    statement = ("hdot stays in the set the design assumed (the polytope of its derivative "
                 "vertices) on the level set")
    B = np.asarray(sector.B_coefficients)
    driven = np.any(B != 0, axis=(0, 2))  # rows of B(z): exactly zero on the box or not
    if sector.zeta is None:
        return Hypothesis("hdot bound", statement, NOT_ESTABLISHED,
                          f"the bound on hdot is assumed, not implied: no gradient bounds "
                          f"({sector.zeta_provenance})")
    G = np.array([np.abs(np.asarray(z)).max(axis=0) for z in sector.zeta])  # (r, n)
    hits = np.argwhere(G[:, driven] > 0)
    if hits.size:
        v, k = int(hits[0, 0]), int(np.flatnonzero(driven)[hits[0, 1]])
        return Hypothesis("hdot bound", statement, NOT_ESTABLISHED,
                          f"the bound on hdot is assumed, not implied: h{v + 1} depends on "
                          f"x{k + 1} (its gradient's box in zeta is not zero there), whose "
                          f"derivative involves the input (row {k + 1} of B(z) is nonzero), "
                          f"so nothing bounds hdot before the gains are known")
    if design.vertices is None:
        return Hypothesis("hdot bound", statement, NOT_ESTABLISHED,
                          "the design states no set of derivatives")
    xbar = sector.xbar
    A = np.asarray(design.model.A)
    n = A.shape[-1]
    grow = 1.0 + 4 * (n + 2) * _U  # the rounding of the sums and products below
    xdot = np.max(np.abs(A) @ xbar, axis=0) * grow  # max_k sum_j |A_k,ij| xbar_j, (n,)
    bound = (G @ np.where(driven, 0.0, xdot)) * grow
    vert = np.asarray(design.vertices)
    lower, upper = vert.min(axis=0), vert.max(axis=0)
    words = (f"the memberships depend (by the sector model's zeta) only on "
             f"states whose derivatives do not involve the input, with |xdot_i| <= "
             f"max_k sum_j |A_k,ij| xbar_j on the box: |hdot_v| <= {np.round(bound, 4)}; the "
             f"gradient bounds: {sector.zeta_provenance}")
    if np.all(-bound >= lower) and np.all(bound <= upper):
        proven = sector.zeta_provenance.startswith("proven")
        return Hypothesis("hdot bound", statement, PROVEN if proven else ESTIMATED,
                          f"within the design's bounds [{lower}, {upper}]: {words} (the "
                          f"sums rounded up by a relative 4 (n + 2) u)")
    return Hypothesis("hdot bound", statement, NOT_ESTABLISHED,
                      f"the a priori bound exceeds the design's bounds [{lower}, {upper}]: "
                      f"{words}")


def _global(design: Design, sector: SectorModel) -> dict:
    hyps = [_certified(design, "the design's conditions hold at the derivative vertices it "
                               "assumed, so V = x'P(h)x decreases along the TS closed loop "
                               "wherever hdot stays in their polytope"),
            _exact_model(sector), _apriori_hdot(design, sector)]
    statement = ("{x in the region : x'P(h(x))x <= c} lies in the union of the ellipses "
                 "x'P_k x <= c (V >= min_k x'P_k x), each inside the region")
    xbar, level = sector.xbar, float("nan")
    if xbar is None:
        hyps.append(Hypothesis("inside region", statement, NOT_HOLDING,
                               "the region does not contain the origin in its interior"))
    elif not hyps[0].ok:
        hyps.append(Hypothesis("inside region", statement, NOT_ESTABLISHED,
                               "no certified P"))
    else:
        uppers = [_inverse_diagonal_upper(Pk) for Pk in np.asarray(design.P)]
        if any(u is None for u in uppers):
            hyps.append(Hypothesis("inside region", statement, NOT_ESTABLISHED,
                                   "some P_k is too ill-conditioned to bound its inverse"))
        else:
            level = min(_level_below(xbar ** 2, u) for u in uppers)
            hyps.append(Hypothesis(
                "inside region", statement, PROVEN,
                f"closed form: c = min_k min_i xbar_i^2 / (P_k^-1)_ii = {level:.10g} with "
                f"proven upper bounds of (P_k^-1)_ii for the design's P_k (a residual "
                f"bound of the inverse), "
                f"rounded down by a relative 16 u"))
    return {"hypotheses": hyps, "level": level, "ellipse": None, "xbar": xbar,
            "description": f"the component holding the origin of {{x in the region : "
                           f"x'P(h(x))x <= c}}, c = {level:.6g}"}


def _family(design: LocalDesign, family: str, name: str, statement: str) -> Hypothesis:
    if design.verdict != FEASIBLE:
        return Hypothesis(name, statement, NOT_ESTABLISHED, "the design is not certified "
                                                            "feasible")
    m = float(design.family_margins.get(family, float("nan")))
    if m <= 0:
        return Hypothesis(name, statement, PROVEN,
                          f"its blocks ({family}) certified <= 0: largest eigenvalue "
                          f"{m:.3g}")
    if m <= design.tol:
        return Hypothesis(name, statement, TOLERANCE,
                          f"its blocks ({family}) are accepted at the certificate's "
                          f"tolerance tol = {design.tol:g} on Theorem 3's non-strict "
                          f"families, not proven <= 0: largest eigenvalue {m:.3g} > 0")
    return Hypothesis(name, statement, NOT_HOLDING,
                      f"its blocks ({family}) have largest eigenvalue {m:.3g} > tol")


def _same_zeta(a: list | None, b: list | None) -> bool:
    return (a is not None and b is not None and len(a) == len(b)
            and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b)))


def _zeta(design: LocalDesign, sector: SectorModel) -> Hypothesis:
    statement = ("conv(zeta_v) holds grad h_v(x) at every x of the box (the rows the Q and X "
                 "blocks are posed at)")
    if _same_zeta(design.zeta, sector.zeta) and np.all(design.xbar <= sector.xbar):
        proven = sector.zeta_provenance.startswith("proven")
        return Hypothesis("zeta", statement, PROVEN if proven else ESTIMATED,
                          f"the sector model's zeta: {sector.zeta_provenance}")
    try:
        check_zeta(sector.model, design.zeta, design.xbar)
    except ValueError as exc:
        return Hypothesis("zeta", statement, NOT_HOLDING, str(exc))
    return Hypothesis("zeta", statement, ESTIMATED,
                      "not the sector model's: checked on a grid of the box by "
                      "tsfuzzy.gradients.check_zeta (a sample, not a proof)")


def _theorem3(design: LocalDesign, sector: SectorModel) -> dict:
    with_l = design.mu is not None
    hyps = [_certified(design, "eq-theo-suff holds (strictly) at the vertices of "
                               "D_p = {|v| <= phi, sum v = 0}, with T_i > 0: V = x'P(h)x "
                               "decreases along the TS closed loop wherever |hdot_v| <= "
                               "phi_v"),
            _family(design, "omega1", "inside box", "Omega*(1) lies in the box |x| <= xbar "
                                                    "(eq-omega1: each x'P_i x <= 1 does)"),
            _family(design, "Q", "hdot bound",
                    "|hdot_v| <= phi_v on Omega*(1) (eq-qii, eq-qij), for gradients in "
                    "conv(zeta_v)" + (" and loop factors >= mu_v" if with_l else ""))]
    if with_l:
        hyps.append(_family(design, "X", "loop factors",
                            "|1 - grad h_v B(h) L_v x| >= mu_v on Omega*(1) (eq-xiuq), as "
                            "the Q blocks' corner -mu_v^2 phi_v^2 uses"))
    statement = ("the law u = [K(h) + L(hdot)] x is well posed on Omega*(1) (the loop matrix "
                 "I_r - grad h B(h) [L_1 x, ..., L_r x] is invertible)")
    if design.well_posed:
        hyps.append(Hypothesis("well posed", statement, PROVEN,
                               "LocalDesign.well_posed: the loop matrix is the identity "
                               "(no derivative gain)" if not with_l else
                               "LocalDesign.well_posed: the certified X blocks prove it "
                               "(two rules or one input with sum_v mu_v > r - 1)"))
    else:
        hyps.append(Hypothesis("well posed", statement, NOT_ESTABLISHED,
                               "the certified conditions do not prove it "
                               "(LocalDesign.well_posed is None)"))
    hyps += [_zeta(design, sector), _exact_model(sector, np.asarray(design.xbar))]
    level = 1.0 if design.verdict == FEASIBLE else float("nan")
    return {"hypotheses": hyps, "level": level, "ellipse": None,
            "xbar": np.asarray(design.xbar, dtype=float),
            "description": "Omega*(1), the component holding the origin of {x in the box "
                           "|x| <= xbar : x'P(h(x))x <= 1}"}


def region_of_attraction(design: Design, sector: SectorModel, *,
                         resolution: int | None = None) -> RegionOfAttraction:
    """The region of attraction a design proves on the plant, with its hypotheses.

    See the module's notes for each design: the quadratic PDC's largest level set of
    ``x'X^{-1}x`` inside the region, Theorem 3's ``Omega*(1)``, and Theorem 2's level set
    where a bound on ``hdot`` holds a priori (otherwise "no guarantee on the plant").

    Parameters
    ----------
    design : Design
        A design made for ``sector.model``: the quadratic PDC (``design_quadratic`` or
        ``design_quadratic_region``), Theorem 3 (``design_local``), Theorem 2 or the
        null-sum baseline.
    sector : SectorModel
        The sector model the design was made for (its bounds, ``zeta`` and their
        provenance are the hypotheses' evidence: the model is the plant only where the
        premises keep to those bounds).
    resolution : int, optional
        Grid nodes per axis of the sampled sizes of a fuzzy level set (odd, >= 11; by
        default about 40000 nodes in all). Unused for an ellipse.

    Returns
    -------
    RegionOfAttraction
        ``status`` ``"proven"`` only if every hypothesis is proven; the sizes are ``nan``
        when there is no guarantee.

    Raises
    ------
    TypeError
        If ``design`` is not a :class:`~tsfuzzy.results.Design` or ``sector`` not a
        :class:`~tsfuzzy.sector.SectorModel`.
    ValueError
        If the design was not made for ``sector.model``, is not a control law (the
        common ellipse) or is a reading variant of Theorem 3, or ``resolution`` is not an
        odd integer >= 11.

    Examples
    --------
    The pendulum's sector model, built from its equations: the quadratic PDC proves its
    largest level set inside the region, with the premise bounds (interval arithmetic
    with branch and bound) and the identity with the plant (SymPy simplification)
    proven:

    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> sm = examples.inverted_pendulum().sector
    >>> roa = tsf.attraction.region_of_attraction(tsf.design_quadratic(sm.model), sm)
    >>> roa.status, roa.rests_on, round(roa.share, 2)
    ('proven', (), 0.1)
    >>> roa.hypothesis("exact model").by[:34]
    'z1 in [9.51241, 17.2941]: proven: '

    Theorem 2 on the double well assumes its bound on ``hdot``: the memberships depend
    on ``x2``, which the input drives:

    >>> well = examples.double_well().sector
    >>> d2 = tsf.design_global(well.model, alpha=0.05, phi=1.0)
    >>> roa2 = tsf.attraction.region_of_attraction(d2, well)
    >>> d2.verdict, roa2.status, roa2.hypothesis("hdot bound").status
    ('feasible', 'no guarantee', 'not established')
    """
    if not isinstance(design, Design):
        raise TypeError(f"design must be a tsfuzzy.Design, got {type(design).__name__}")
    if not isinstance(sector, SectorModel):
        raise TypeError(f"sector must be a tsfuzzy.SectorModel, got "
                        f"{type(sector).__name__}")
    if design.model is not sector.model:
        raise ValueError("design was not made for sector.model: design the law on "
                         "sector.model (the hypotheses are those of that model)")
    if isinstance(design, LocalDesign):
        if design.method not in ("local", "local-noL"):
            raise ValueError(f"design is a reading variant of Theorem 3 "
                             f"({design.method!r}), not Theorem 3")
        method = _methods.get(design.method)
        found = _theorem3(design, sector)
    else:
        method = _methods.get(design.method)
        if method.local or method.name == "common-ellipse":
            raise ValueError(f"design {design.method!r} is not a control law whose region "
                             f"this function knows")
        if method.bound == "none":
            found = _quadratic(design, sector)
        else:
            found = _global(design, sector)
    hyps = found["hypotheses"]
    status = _overall(hyps)
    n = sector.model.n
    res = _resolution(resolution, n)
    region = np.asarray(sector.region, dtype=float)
    if status == NO_GUARANTEE or not np.isfinite(found["level"]):
        sizes = _no_sizes("no guarantee: no region")
    elif found["ellipse"] is not None:
        sizes = _ellipse_sizes(found["ellipse"], found["xbar"], region)
    else:
        sizes = _sampled_sizes(sector.model, np.asarray(design.P), found["level"],
                               found["xbar"], region, res)
    return RegionOfAttraction(method=design.method, label=method.label, status=status,
                              hypotheses=tuple(hyps), description=found["description"],
                              level=found["level"], ellipse=found["ellipse"],
                              P=np.asarray(design.P), xbar=found["xbar"], region=region,
                              model=sector.model, **sizes)
