"""Sector-nonlinearity TS models: an exact TS model of a plant on a box of states.

Tanaka and Wang (2001, chapter 2) write a plant as ``xdot = A(z) x + B(z) u`` with ``A``
and ``B`` affine in premise variables ``z_j(x)``, ``j = 1..p``. On a box of states where
``z_j(x)`` lies in ``[a_j, b_j]``, ``z_j = M_j b_j + (1 - M_j) a_j`` with
``M_j = (z_j - a_j) / (b_j - a_j)``, so that the plant *is* the TS model whose ``2^p``
rules sit at the corners of the box of ``z`` and whose memberships are the products of
the ``M_j`` or ``1 - M_j`` each corner picks. The model is exact on the box, not an
approximation; outside it the memberships leave ``[0, 1]`` and nothing holds.

:func:`sector_model` builds that model from the plant's ``A(z)``, ``B(z)``, the premise
functions and their gradients, and the box. It finds the bounds ``[a_j, b_j]`` by
sampling (an estimate, widened by a stated margin) or checks the bounds given (on the
same sample), builds the rules, the memberships and their exact gradients (product
rule, ``grad M_j = grad z_j / (b_j - a_j)``) and the rows ``zeta`` that Theorem 3 needs
(the corners of the box of each membership gradient on the largest box ``|x| <= xbar``
inside the region, sampled and widened), and records how each bound was obtained
(:class:`SectorModel`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _boxes, _validation
from ._validation import real_array
from .gradients import check_gradient
from .models import TSModel

__all__ = ["DEFAULT_MARGIN", "IDENTITY_UNCHECKED", "SectorModel", "assemble_sector_model",
           "given_bounds", "sector_model"]

#: Default relative margin by which sampled bounds are widened on each side (a share of
#: the sampled range).
DEFAULT_MARGIN = 0.01

#: Points of the default sample of the region (about; an odd count per axis).
_SAMPLE_POINTS = 20000

#: The identity record of a sector model built from callables.
IDENTITY_UNCHECKED = ("not proven: the model was built from callables, so the plant's own "
                      "equations f(x, u) are not known to it; A(z(x)) x + B(z(x)) u is the "
                      "plant only as the user wrote A(z), B(z) and z(x) (build it from "
                      "equations, tsfuzzy.equations, for a proof)")


@dataclass(frozen=True, eq=False)
class SectorModel:
    """An exact TS model of a plant on a box, with how each of its bounds was obtained.

    Attributes
    ----------
    model : TSModel
        ``2^p`` rules, memberships, their gradients and the ``region``.
    region : (2, n) ndarray
        Rows ``[lo, hi]``: the box of states where the model is exact.
    bounds : (p, 2) ndarray
        ``[a_j, b_j]``, the bounds of each premise variable on the region.
    provenance : tuple of str
        For each premise, how its bounds were obtained: ``"proven: ..."`` (interval
        arithmetic with branch and bound, :mod:`tsfuzzy.equations`), ``"given, proven:
        ..."`` (a given bound proven the same way), ``"given, checked on ..."`` (a given
        bound checked on a sample) or ``"estimate: sampled on ..., widened by ..."``.
    corners : (r, p) ndarray of int
        Row ``k`` says which bound rule ``k`` takes for each premise (1: ``b_j``, the
        upper; 0: ``a_j``, the lower). Rule ``k``'s membership is the product of the
        ``M_j`` (for a 1) and ``1 - M_j`` (for a 0).
    xbar : (n,) ndarray or None
        Half-widths of the largest box ``|x_k| <= xbar_k`` inside the region (Theorem 3's
        box); None if the region does not contain the origin in its interior.
    zeta : list of r (s_v, n) ndarray or None
        Theorem 3's rows for the box ``|x| <= xbar``: the corners of the box of
        ``grad h_v`` there (entries that are zero at every sample stay zero; the others
        widened as the bounds). None without ``xbar``.
    zeta_provenance : str
        How ``zeta`` was obtained: ``"proven: ..."`` (interval arithmetic with branch and
        bound, from the equations), an estimate by sampling, or why there is none.
    gradient_error : float
        The largest error of the model's gradients against finite differences of its
        memberships on the region (:func:`tsfuzzy.gradients.check_gradient`).
    premises : tuple of callable
        The premise functions ``z_j(x)``.
    premise_gradients : tuple of callable
        Their gradients ``grad z_j(x) -> (n,)``.
    A_coefficients : (p + 1, n, n) ndarray
        ``A(z) = A_0 + sum_j z_j A_j``.
    B_coefficients : (p + 1, n, m) ndarray
        ``B(z) = B_0 + sum_j z_j B_j``.
    identity : str
        How ``A(z(x)) x + B(z(x)) u`` is known to be the plant: ``"proven: ..."`` (a
        symbolic proof, :mod:`tsfuzzy.equations`), ``"by construction: ..."`` (no
        separate field was given) or why it is not (callables: the plant's equations are
        not known to this model).
    equations : PlantEquations or None
        The plant's equations the model was built from (:mod:`tsfuzzy.equations`), or
        None (callables).

    Examples
    --------
    The double well ``x1dot = x2``, ``x2dot = x1 - x1^3 - x2 - x2^3 + u`` with
    ``z1 = x1^2`` and ``z2 = x2^2`` on ``|x| <= 1.5``:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> A = [[[0, 1], [1, -1]], [[0, 0], [-1, 0]], [[0, 0], [0, -1]]]
    >>> B = [[[0], [1]], [[0], [0]], [[0], [0]]]
    >>> sm = tsf.sector.sector_model(
    ...     A, B, [lambda x: x[0] ** 2, lambda x: x[1] ** 2],
    ...     [lambda x: np.array([2 * x[0], 0.0]), lambda x: np.array([0.0, 2 * x[1]])],
    ...     [[-1.5, -1.5], [1.5, 1.5]], bounds=[(0.0, 2.25), (0.0, 2.25)])
    >>> sm.model
    TSModel(r=4, n=2, m=1, membership=yes, gradient=yes, region=yes)
    >>> sm.provenance[0]
    'given, checked on a grid of 141 x 141 points of the region'
    >>> x, u = np.array([0.7, -1.2]), np.array([0.3])
    >>> bool(np.allclose(sm.model.dynamics(x, u), sm.field(x, u)))
    True
    """

    model: TSModel
    region: np.ndarray
    bounds: np.ndarray
    provenance: tuple[str, ...]
    corners: np.ndarray
    xbar: np.ndarray | None
    zeta: list | None
    zeta_provenance: str
    gradient_error: float
    premises: tuple = field(repr=False)
    premise_gradients: tuple = field(repr=False)
    A_coefficients: np.ndarray = field(repr=False)
    B_coefficients: np.ndarray = field(repr=False)
    identity: str = IDENTITY_UNCHECKED
    equations: Any = field(default=None, repr=False)

    @property
    def p(self) -> int:
        """int: number of premise variables."""
        return len(self.premises)

    @property
    def local_inputs(self) -> dict[str, Any]:
        """dict: ``{"xbar": ..., "zeta": ...}`` for :func:`tsfuzzy.design_local`.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> sm = examples.inverted_pendulum().sector
        >>> sorted(sm.local_inputs), [z.shape for z in sm.local_inputs["zeta"]]
        (['xbar', 'zeta'], [(4, 2), (4, 2), (4, 2), (4, 2)])
        """
        if self.xbar is None:
            raise ValueError(f"this sector model has no box |x| <= xbar for Theorem 3: "
                             f"{self.zeta_provenance}")
        return {"xbar": self.xbar, "zeta": self.zeta}

    def premise_values(self, X: ArrayLike) -> np.ndarray:
        """The premise variables ``z_j(x)`` at the rows of ``X``.

        Parameters
        ----------
        X : (N, n) array_like

        Returns
        -------
        (N, p) ndarray
        """
        return _premise_values(self.premises, _states(X, self.model.n))

    def memberships_many(self, X: ArrayLike) -> np.ndarray:
        """The memberships at the rows of ``X``, vectorised (no check of the region).

        For :func:`tsfuzzy.ensemble.simulate_batch` (``membership=``).

        Parameters
        ----------
        X : (N, n) array_like

        Returns
        -------
        (N, r) ndarray
        """
        Z = self.premise_values(X)
        return _memberships(Z, self.bounds, self.corners)

    def gradients_many(self, X: ArrayLike) -> np.ndarray:
        """The membership gradients at the rows of ``X``, vectorised.

        For :func:`tsfuzzy.ensemble.simulate_batch` (``gradient=``).

        Parameters
        ----------
        X : (N, n) array_like

        Returns
        -------
        (N, r, n) ndarray
        """
        X = _states(X, self.model.n)
        Z = _premise_values(self.premises, X)
        DZ = _premise_gradients(self.premise_gradients, X)
        return _gradients(Z, DZ, self.bounds, self.corners)

    def field(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """The plant's field ``A(z(x)) x + B(z(x)) u`` written with the coefficients.

        Parameters
        ----------
        x : (n,) array_like
        u : (m,) array_like

        Returns
        -------
        (n,) ndarray
        """
        x = self.model.state(x)
        u = real_array("u", u)
        if u.shape != (self.model.m,):
            raise ValueError(f"u must have shape ({self.model.m},), got shape {u.shape}")
        z = np.concatenate([[1.0], self.premise_values(x[None, :])[0]])
        A = np.tensordot(z, self.A_coefficients, axes=1)
        B = np.tensordot(z, self.B_coefficients, axes=1)
        return A @ x + B @ u


# -- evaluation -------------------------------------------------------------------------

def _states(X: ArrayLike, n: int) -> np.ndarray:
    X = real_array("X", X)
    if X.ndim == 1 and X.shape == (n,):
        X = X[None, :]
    if X.ndim != 2 or X.shape[1] != n:
        raise ValueError(f"X must have shape (N, {n}), got shape {X.shape}")
    return X


def _call(fn: Callable, x: np.ndarray, name: str) -> np.ndarray:
    """``fn(x)`` as a float array; the user's own exception propagates with the point."""
    try:
        value = fn(x)
    except Exception as exc:
        exc.add_note(f"tsfuzzy: raised by {name} at x = {x!r}")
        raise
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must return numbers, got {type(value).__name__} at "
                        f"x = {x}") from None


def _premise_values(premises: Sequence[Callable], X: np.ndarray,
                    seen: dict | None = None) -> np.ndarray:
    """``(N, p)``: each premise at the rows of ``X`` (vectorised where it broadcasts:
    checked against the pointwise value at three rows, every time, or the first time
    only when ``seen`` records that premise as seen to broadcast)."""
    N = X.shape[0]
    out = np.empty((N, len(premises)))
    for j, z in enumerate(premises):
        col = None
        if N > 1:
            try:
                trial = np.asarray(z(X.T), dtype=float)
                if trial.shape == (N,) and seen is not None and seen.get(("z", j)):
                    col = trial
                elif trial.shape == (N,):
                    probe = np.unique([0, N // 2, N - 1])
                    ref = [float(_call(z, X[k], f"premises[{j}]")) for k in probe]
                    if np.allclose(trial[probe], ref, rtol=1e-12, atol=1e-14,
                                   equal_nan=True):
                        col = trial
                        if seen is not None and N >= 3:
                            seen[("z", j)] = True
            except Exception:  # noqa: BLE001, S110 - not vectorisable: point by point
                pass
        if col is None:
            col = np.empty(N)
            for k in range(N):
                v = _call(z, X[k], f"premises[{j}]")
                if v.size != 1:
                    raise ValueError(f"premises[{j}] must return one number, got shape "
                                     f"{v.shape} at x = {X[k]}")
                col[k] = float(v.reshape(()))
        bad = ~np.isfinite(col)
        if bad.any():
            raise ValueError(f"premises[{j}] returned NaN or inf at x = {X[np.argmax(bad)]}")
        out[:, j] = col
    return out


def _premise_gradients(gradients: Sequence[Callable], X: np.ndarray,
                       seen: dict | None = None) -> np.ndarray:
    """``(N, p, n)``: each premise's gradient at the rows of ``X`` (checked as
    :func:`_premise_values` checks the premises)."""
    N, n = X.shape
    out = np.empty((N, len(gradients), n))
    for j, g in enumerate(gradients):
        block = None
        if N > 1:
            try:
                trial = np.asarray(g(X.T), dtype=float)
                if trial.shape == (n, N) and seen is not None and seen.get(("g", j)):
                    block = trial.T
                elif trial.shape == (n, N):
                    probe = np.unique([0, N // 2, N - 1])
                    ref = np.array([_call(g, X[k], f"gradients[{j}]") for k in probe])
                    if np.allclose(trial[:, probe].T, ref, rtol=1e-12, atol=1e-14):
                        block = trial.T
                        if seen is not None and N >= 3:
                            seen[("g", j)] = True
            except Exception:  # noqa: BLE001, S110 - not vectorisable: point by point
                pass
        if block is None:
            block = np.empty((N, n))
            for k in range(N):
                v = _call(g, X[k], f"gradients[{j}]")
                if v.shape != (n,):
                    raise ValueError(f"gradients[{j}] must return shape ({n},), got shape "
                                     f"{v.shape} at x = {X[k]}")
                block[k] = v
        bad = ~np.all(np.isfinite(block), axis=1)
        if bad.any():
            raise ValueError(f"gradients[{j}] returned NaN or inf at x = "
                             f"{X[np.argmax(bad)]}")
        out[:, j] = block
    return out


def _factors(Z: np.ndarray, bounds: np.ndarray, corners: np.ndarray):
    """``M`` (N, p) and the factor of each rule and premise, (N, r, p)."""
    M = (Z - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
    F = np.where(corners[None, :, :] == 1, M[:, None, :], 1.0 - M[:, None, :])
    return M, F


def _memberships(Z: np.ndarray, bounds: np.ndarray, corners: np.ndarray) -> np.ndarray:
    return _factors(Z, bounds, corners)[1].prod(axis=2)


def _gradients(Z: np.ndarray, DZ: np.ndarray, bounds: np.ndarray,
               corners: np.ndarray) -> np.ndarray:
    """``(N, r, n)``: ``grad h_k = sum_j (+-grad z_j / (b_j - a_j)) prod_{i != j} F_ki``."""
    _, F = _factors(Z, bounds, corners)
    N, r, p = F.shape
    sign = np.where(corners == 1, 1.0, -1.0)                          # (r, p)
    dM = DZ / (bounds[:, 1] - bounds[:, 0])[None, :, None]            # (N, p, n)
    out = np.zeros((N, r, DZ.shape[2]))
    for j in range(p):
        others = np.prod(np.delete(F, j, axis=2), axis=2)             # (N, r)
        out += (sign[None, :, j] * others)[:, :, None] * dM[:, None, j, :]
    return out


# -- validation -------------------------------------------------------------------------

def _coefficients(name: str, value: Any, p: int, n: int, cols: int | None,
                  bounds_box: np.ndarray | None = None) -> np.ndarray:
    """``(p + 1, n, cols)`` coefficients from an array or an affine callable of ``z``."""
    what = "(n, n)" if name == "A_of_z" else "(n, m)"
    if callable(value):
        z0 = np.zeros(p) if bounds_box is None else bounds_box.mean(axis=1)
        try:
            M0 = np.asarray(value(z0), dtype=float)
        except Exception as exc:
            exc.add_note(f"tsfuzzy: raised by {name} at z = {z0!r}")
            raise
        if M0.ndim != 2 or M0.shape[0] != n or (cols is not None and M0.shape[1] != cols):
            want = f"({n}, {cols})" if cols is not None else f"({n}, m)"
            raise ValueError(f"{name}(z) must return an array of shape {want} (the region "
                             f"has n = {n} states), got shape {M0.shape}")
        coef = np.empty((p + 1,) + M0.shape)
        base = np.asarray(value(np.zeros(p)), dtype=float)
        coef[0] = base
        for j in range(p):
            e = np.zeros(p)
            e[j] = 1.0
            coef[j + 1] = np.asarray(value(e), dtype=float) - base
        if not np.all(np.isfinite(coef)):
            raise ValueError(f"{name}(z) returned NaN or inf")
        return coef
    arr = real_array(name, value)
    if arr.ndim == 2:  # a constant matrix
        arr = np.concatenate([arr[None], np.zeros((p,) + arr.shape)])
    if arr.ndim != 3 or arr.shape[0] != p + 1 or arr.shape[1] != n or (
            cols is not None and arr.shape[2] != cols):
        want = f"(p + 1, n, {'n' if cols == n and name == 'A_of_z' else 'm'})"
        raise ValueError(f"{name} must be a callable z -> {what} or coefficients "
                         f"[{name[0]}_0, ..., {name[0]}_p] of shape {want} = "
                         f"({p + 1}, {n}, {cols if cols is not None else 'm'}) for p = {p} "
                         f"premises and n = {n} states, got shape {arr.shape}")
    return arr


def _check_affine(name: str, fn: Callable, coef: np.ndarray, bounds: np.ndarray,
                  rng: np.random.Generator) -> None:
    """Raise if ``fn(z)`` is not ``coef[0] + sum_j z_j coef[j + 1]`` on the box of z."""
    p = bounds.shape[0]
    pts = [bounds[:, 0], bounds[:, 1]]
    pts += list(bounds[:, 0] + rng.random((2 * p + 3, p)) * (bounds[:, 1] - bounds[:, 0]))
    for z in pts:
        value = np.asarray(fn(z), dtype=float)
        model = coef[0] + np.tensordot(z, coef[1:], axes=1)
        if value.shape != model.shape:
            raise ValueError(f"{name}(z) changed shape: {value.shape} at z = {z}")
        err = float(np.abs(value - model).max())
        scale = 1.0 + float(np.abs(value).max())
        if not err <= 1e-9 * scale:
            raise ValueError(f"{name} must be affine in z (A0 + sum_j z_j A_j): at z = {z} "
                             f"it differs from the affine map through its values at 0 and "
                             f"at the unit vectors by {err:.3g}")


def _callables(name: str, value: Any) -> tuple:
    if callable(value):
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise TypeError(f"{name} must be a non-empty list of callables x -> ..., got "
                        f"{type(value).__name__}")
    for j, fn in enumerate(value):
        if not callable(fn):
            raise TypeError(f"{name}[{j}] must be callable, got {type(fn).__name__}")
    return tuple(value)


def _grid_words(resolution: int, n: int) -> str:
    return f"a grid of {' x '.join([str(resolution)] * n)} points"


def _check_premise_gradients(premises: tuple, gradients: tuple, X: np.ndarray,
                             width: np.ndarray) -> None:
    """Each ``gradients[j]`` against central differences of ``premises[j]``."""
    step = 1e-6 * width
    G = _premise_gradients(gradients, X)
    for j, z in enumerate(premises):
        FD = np.empty((len(X), X.shape[1]))
        for k in range(X.shape[1]):
            e = np.zeros(X.shape[1])
            e[k] = step[k]
            FD[:, k] = (_premise_values((z,), X + e)[:, 0]
                        - _premise_values((z,), X - e)[:, 0]) / (2 * step[k])
        err = np.abs(G[:, j] - FD).max(axis=1) / (1.0 + np.abs(G[:, j]).max(axis=1))
        worst = int(np.argmax(err))
        if err[worst] > 1e-5:
            raise ValueError(f"gradients[{j}] disagrees with finite differences of "
                             f"premises[{j}] at x = {X[worst]}: it gives {G[worst, j]}, the "
                             f"differences {FD[worst]} (relative error {err[worst]:.3g})")


# -- the model --------------------------------------------------------------------------

def sector_model(A_of_z: Callable[[np.ndarray], ArrayLike] | ArrayLike,
                 B_of_z: Callable[[np.ndarray], ArrayLike] | ArrayLike,
                 premises: Sequence[Callable[[np.ndarray], float]],
                 gradients: Sequence[Callable[[np.ndarray], ArrayLike]],
                 region: ArrayLike, *,
                 bounds: Sequence[tuple[float, float] | None] | None = None,
                 resolution: int | None = None, margin: float = DEFAULT_MARGIN,
                 zeta_margin: float = DEFAULT_MARGIN) -> SectorModel:
    """The exact TS model of ``xdot = A(z) x + B(z) u`` on a box (sector nonlinearity).

    Parameters
    ----------
    A_of_z : callable or (p + 1, n, n) array_like
        ``A(z)`` for ``z`` of shape ``(p,)``, returning ``(n, n)``; it must be affine in
        ``z`` (checked at the corners of the box of ``z`` and at random points in it).
        Or its coefficients ``[A_0, A_1, ..., A_p]``: ``A(z) = A_0 + sum_j z_j A_j``.
    B_of_z : callable or (p + 1, n, m) or (n, m) array_like
        ``B(z)`` likewise (a single ``(n, m)`` matrix is a constant ``B``).
    premises : list of p callables
        ``z_j(x) -> float`` for ``x`` of shape ``(n,)``. Functions that broadcast over
        an ``(n, N)`` array are evaluated that way (checked at three points).
    gradients : list of p callables
        ``grad z_j(x) -> (n,)``; checked against central differences of ``z_j`` at
        about 500 points of the region.
    region : (2, n) or (n,) array_like
        Rows ``[lo, hi]`` of the box of states, or half-widths ``xbar`` of
        ``|x_k| <= xbar_k``; ``lo < hi`` in every coordinate.
    bounds : list of p pairs or None, optional
        ``(a_j, b_j)`` with ``a_j < b_j`` for each premise, or None for a premise whose
        bounds are to be found. Given bounds are checked on the sample (a sample value
        outside them raises); found ones are the sampled range widened by ``margin``.
    resolution : int, optional
        Sample points per axis of the region (a grid, edges included); by default an
        odd number giving about 20000 points.
    margin : float, optional
        Found bounds are the sampled ``[min, max]`` widened by ``margin`` times
        ``max - min`` on each side (default 1 %): sampling misses the extremes between
        the points, the margin covers what it misses for functions that vary little
        between neighbouring points. They are recorded as an estimate.
    zeta_margin : float, optional
        The same margin for the sampled bounds of the membership gradients (``zeta``).

    Returns
    -------
    SectorModel
        With ``model`` (``r = 2^p`` rules, memberships, gradients, ``region``),
        ``bounds``, ``provenance``, ``corners``, ``xbar``, ``zeta``.

    Raises
    ------
    ValueError
        Naming the argument: a region with ``lo >= hi``; ``A_of_z`` or ``B_of_z`` of the
        wrong shape, or not affine in ``z``; a premise (or gradient) that returns NaN or
        inf, a gradient that disagrees with finite differences, a premise constant on
        the region; given bounds with ``a_j >= b_j`` or that a sample value violates (the
        message names the point and the size of the violation).
    TypeError
        If ``premises`` or ``gradients`` are not callables, or return non-numbers. An
        exception raised by a user's function propagates, with a note naming the point.

    Notes
    -----
    The model is exact on the region: ``A(h(x)) = A(z(x))`` and ``B(h(x)) = B(z(x))``
    there (to rounding), because ``A`` and ``B`` are affine in ``z`` and the product
    memberships interpolate multilinearly between the corners. Only the bounds are
    uncertain when they are found by sampling: if some ``z_j`` left its found interval
    between the sample points by more than the margin, the memberships would leave
    ``[0, 1]`` there (the model would still reproduce the plant, but would no longer be
    a convex blend). Give ``bounds`` where they are known exactly (a monotone or
    polynomial premise on a box).

    References
    ----------
    K. Tanaka and H. O. Wang, *Fuzzy Control Systems Design and Analysis*, Wiley, 2001,
    chapter 2 (sector nonlinearity); the paper's eq-ts-model.

    Examples
    --------
    A pendulum ``x1dot = x2``, ``x2dot = -sin(x1) - x2 + u`` with ``z1 = sin(x1)/x1``,
    written as callables: the bounds are found by sampling (an estimate), and nothing
    checks that ``A(z(x)) x + B u`` is the plant (:mod:`tsfuzzy.equations` proves both):

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> sm = tsf.sector.sector_model(
    ...     [[[0, 1], [0, -1]], [[0, 0], [-1, 0]]], [[0], [1]],
    ...     [lambda x: np.sinc(np.asarray(x)[0] / np.pi)],
    ...     [lambda x: np.array([-np.asarray(x)[0] / 3, 0.0 * np.asarray(x)[0]])
    ...      if abs(float(np.asarray(x)[0])) < 1e-6 else
    ...      np.array([(x[0] * np.cos(x[0]) - np.sin(x[0])) / x[0] ** 2, 0.0])],
    ...     [[-1.0, -1.0], [1.0, 1.0]])
    >>> sm.model.r, sm.provenance[0][:9], sm.identity[:11]
    (2, 'estimate:', 'not proven:')
    >>> h = sm.model.memberships([0.3, -0.5])
    >>> bool(np.isclose(h.sum(), 1.0) and h.min() >= 0)
    True
    """
    premises = _callables("premises", premises)
    gradients = _callables("gradients", gradients)
    p = len(premises)
    if len(gradients) != p:
        raise ValueError(f"gradients must hold one callable per premise ({p}), got "
                         f"{len(gradients)}")
    reg = real_array("region", region)
    n = reg.shape[-1] if reg.ndim in (1, 2) else 0
    if reg.ndim not in (1, 2) or n == 0:
        raise ValueError(f"region must be rows [lo, hi] of shape (2, n) or half-widths of "
                         f"shape (n,), got shape {reg.shape}")
    lo, hi = _boxes.box(reg, n)
    margin = _nonnegative("margin", margin)
    zeta_margin = _nonnegative("zeta_margin", zeta_margin)
    if resolution is None:
        resolution = max(3, int(_SAMPLE_POINTS ** (1.0 / n)) // 2 * 2 + 1)
    resolution = _validation.integer("resolution", resolution, 2)
    given = given_bounds(bounds, p)

    # the coefficients first from arrays (shapes known); callables need the bounds
    A_arr = None if callable(A_of_z) else _coefficients("A_of_z", A_of_z, p, n, n)
    B_arr = None if callable(B_of_z) else _coefficients("B_of_z", B_of_z, p, n, None)

    # the premises on the sample, and their bounds
    X = _boxes.grid(lo, hi, resolution)
    Z = _premise_values(premises, X)
    words = _grid_words(resolution, n)
    bnds = np.empty((p, 2))
    provenance = []
    for j in range(p):
        zmin, zmax = float(Z[:, j].min()), float(Z[:, j].max())
        if given[j] is not None:
            a, b = given[j]
            below, above = a - zmin, zmax - b
            if max(below, above) > 1e-12 * max(1.0, abs(a), abs(b)):
                k = int(np.argmin(Z[:, j])) if below >= above else int(np.argmax(Z[:, j]))
                raise ValueError(f"bounds[{j}] = ({a:g}, {b:g}) does not hold premises[{j}] "
                                 f"on the region: at x = {X[k]} it is {Z[k, j]:.6g}, outside "
                                 f"by {max(below, above):.3g}")
            bnds[j] = a, b
            provenance.append(f"given, checked on {words} of the region")
        else:
            width = zmax - zmin
            if not width > 1e-12 * max(1.0, abs(zmin), abs(zmax)):
                raise ValueError(f"premises[{j}] is constant on the region (z = {zmin:.6g} "
                                 f"at every sample point): it is not a premise; fold it into "
                                 f"the constant coefficients")
            bnds[j] = zmin - margin * width, zmax + margin * width
            provenance.append(f"estimate: sampled on {words} of the region, widened by "
                              f"{100 * margin:g} % of the sampled range on each side")
    if callable(A_of_z):
        A_arr = _coefficients("A_of_z", A_of_z, p, n, n, bnds)
        _check_affine("A_of_z", A_of_z, A_arr, bnds, np.random.default_rng(0))
    if callable(B_of_z):
        B_arr = _coefficients("B_of_z", B_of_z, p, n, None, bnds)
        _check_affine("B_of_z", B_of_z, B_arr, bnds, np.random.default_rng(1))
    if B_arr.shape[2] == 0:
        raise ValueError("B_of_z must have at least one input column (m >= 1)")

    # premise gradients against finite differences, on a coarse grid inside the region
    width = hi - lo
    _check_premise_gradients(premises, gradients, _boxes.grid(lo + 2e-6 * width,
                                                        hi - 2e-6 * width, None), width)

    corners = np.array(list(itertools.product((1, 0), repeat=p)), dtype=int)
    xbar, zeta, zeta_words = _theorem3_rows(lo, hi, premises, gradients, bnds, corners,
                                            resolution, zeta_margin)
    return assemble_sector_model(A_arr, B_arr, premises, gradients, np.stack([lo, hi]),
                                 bnds, tuple(provenance), xbar, zeta, zeta_words)


def assemble_sector_model(A_coefficients: np.ndarray, B_coefficients: np.ndarray,
                          premises: Sequence[Callable], gradients: Sequence[Callable],
                          region: np.ndarray, bounds: np.ndarray,
                          provenance: Sequence[str], xbar: np.ndarray | None,
                          zeta: list | None, zeta_provenance: str, *,
                          identity: str = IDENTITY_UNCHECKED,
                          equations: Any = None) -> SectorModel:
    """The sector model from bounds and rows ``zeta`` established elsewhere.

    The last step of :func:`sector_model` and of
    :meth:`tsfuzzy.equations.PlantEquations.sector_model`: the ``2^p`` rules at the
    corners of the box of ``z``, the product memberships and their gradients, and the
    record of how each bound was obtained. No argument is checked here beyond shapes:
    the callers establish the bounds (and say how, in ``provenance``).

    Parameters
    ----------
    A_coefficients : (p + 1, n, n) ndarray
    B_coefficients : (p + 1, n, m) ndarray
    premises, gradients : sequences of p callables
        ``z_j(x)`` and ``grad z_j(x)``, broadcasting over ``(n, N)`` where they can.
    region : (2, n) ndarray
    bounds : (p, 2) ndarray
    provenance : sequence of p str
    xbar : (n,) ndarray or None
    zeta : list of r (s_v, n) ndarray or None
    zeta_provenance : str
    identity : str, optional
        How the model is known to be the plant (:attr:`SectorModel.identity`).
    equations : PlantEquations, optional

    Returns
    -------
    SectorModel

    Examples
    --------
    The provenance strings are recorded as given, and
    :func:`tsfuzzy.attraction.region_of_attraction` counts a bound as proven only when its
    string starts with ``"proven"``: write that only for a bound you have proven, and
    name the proof. One premise ``z = x1^2`` in ``[0, 1]`` on ``|x| <= 1``, a bound
    given by hand:

    >>> import numpy as np
    >>> from tsfuzzy.sector import assemble_sector_model
    >>> sm = assemble_sector_model(
    ...     np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 0.0], [-1.0, 0.0]]]),
    ...     np.array([[[0.0], [1.0]], [[0.0], [0.0]]]),
    ...     [lambda x: np.asarray(x)[0] ** 2],
    ...     [lambda x: np.array([2 * np.asarray(x)[0], 0.0 * np.asarray(x)[0]])],
    ...     np.array([[-1.0, -1.0], [1.0, 1.0]]), np.array([[0.0, 1.0]]),
    ...     ["given: x1^2 increases with |x1|, so it lies in [0, 1] (by hand)"], None,
    ...     None, "none")
    >>> sm.model, sm.provenance[0][:6]
    (TSModel(r=2, n=2, m=1, membership=yes, gradient=yes, region=yes), 'given:')
    """
    premises, gradients = tuple(premises), tuple(gradients)
    p = len(premises)
    bnds = np.asarray(bounds, dtype=float)
    lo, hi = np.asarray(region, dtype=float)
    corners = np.array(list(itertools.product((1, 0), repeat=p)), dtype=int)
    zc = np.where(corners == 1, bnds[:, 1], bnds[:, 0])               # (r, p)
    A_arr, B_arr = np.asarray(A_coefficients, float), np.asarray(B_coefficients, float)
    A_rules = A_arr[0][None] + np.tensordot(zc, A_arr[1:], axes=1)
    B_rules = B_arr[0][None] + np.tensordot(zc, B_arr[1:], axes=1)

    seen: dict = {}  # the premises and gradients seen to broadcast over states

    def membership(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.ndim == 2:  # (n, N): many states, as TSModel.memberships_many asks
            return _memberships(_premise_values(premises, x.T, seen), bnds, corners).T
        return _memberships(_premise_values(premises, x[None, :]), bnds, corners)[0]

    def gradient(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.ndim == 2:  # (n, N): many states, as TSModel.gradients_many asks
            G = _gradients(_premise_values(premises, x.T, seen),
                           _premise_gradients(gradients, x.T, seen), bnds, corners)
            return np.moveaxis(G, 0, 2)
        x = x[None, :]
        return _gradients(_premise_values(premises, x), _premise_gradients(gradients, x),
                          bnds, corners)[0]

    model = TSModel(A_rules, B_rules, membership=membership, gradient=gradient,
                    region=np.stack([lo, hi]))
    gradient_error = check_gradient(model, np.stack([lo, hi]))
    return SectorModel(model=model, region=np.stack([lo, hi]), bounds=bnds,
                       provenance=tuple(provenance), corners=corners, xbar=xbar, zeta=zeta,
                       zeta_provenance=zeta_provenance, gradient_error=gradient_error,
                       premises=premises, premise_gradients=gradients,
                       A_coefficients=A_arr, B_coefficients=B_arr, identity=identity,
                       equations=equations)


def _nonnegative(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number >= 0, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value}")
    return value


def given_bounds(bounds: Any, p: int) -> list:
    """The bounds a user gives for ``p`` premises, checked: a pair or None for each.

    Parameters
    ----------
    bounds : list of p pairs or None, or None
    p : int

    Returns
    -------
    list of p (float, float) or None

    Raises
    ------
    ValueError
        If ``bounds`` does not hold ``p`` entries, or a pair is not ``a_j < b_j``.

    Examples
    --------
    >>> from tsfuzzy.sector import given_bounds
    >>> given_bounds([(0, 2.25), None], 2)
    [(0.0, 2.25), None]
    """
    if bounds is None:
        return [None] * p
    if not isinstance(bounds, (list, tuple, np.ndarray)) or len(bounds) != p:
        raise ValueError(f"bounds must be None or hold one entry per premise ({p}): a pair "
                         f"(a_j, b_j) or None")
    out = []
    for j, pair in enumerate(bounds):
        if pair is None:
            out.append(None)
            continue
        arr = real_array(f"bounds[{j}]", pair)
        if arr.shape != (2,):
            raise ValueError(f"bounds[{j}] must be a pair (a_j, b_j), got shape {arr.shape}")
        if not arr[0] < arr[1]:
            raise ValueError(f"bounds[{j}] must have a_j < b_j, got ({arr[0]:g}, {arr[1]:g})")
        out.append((float(arr[0]), float(arr[1])))
    return out


def _theorem3_rows(lo, hi, premises, gradients, bnds, corners, resolution, zeta_margin):
    """``xbar``, ``zeta`` and how they were obtained, on the largest centred box."""
    if not (np.all(lo < 0) and np.all(hi > 0)):
        return None, None, ("none: the region does not contain the origin in its interior, "
                            "so it holds no box |x| <= xbar")
    xbar = np.minimum(-lo, hi)
    X = _boxes.grid(-xbar, xbar, resolution)
    G = _gradients(_premise_values(premises, X), _premise_gradients(gradients, X), bnds,
                   corners)                                          # (N, r, n)
    gmin, gmax = G.min(axis=0), G.max(axis=0)                        # (r, n)
    width = gmax - gmin
    zero = (gmin == 0) & (gmax == 0)
    gmin = np.where(zero, 0.0, gmin - zeta_margin * width)
    gmax = np.where(zero, 0.0, gmax + zeta_margin * width)
    zeta = [np.unique(_boxes.corners(gmin[v], gmax[v]), axis=0) for v in range(len(corners))]
    words = (f"estimate: the box of grad h_v sampled on "
             f"{_grid_words(resolution, len(lo))} of |x| <= xbar, widened by "
             f"{100 * zeta_margin:g} % of each sampled range on each side (entries zero at "
             f"every sample kept at zero)")
    return xbar, zeta, words
