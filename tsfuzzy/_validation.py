"""Input checks shared by every public function of :mod:`tsfuzzy`.

Each helper takes the *name* of the argument it checks, so that the error a user sees
names the argument and says what was expected, instead of a traceback from numpy or
cvxpy deep inside an LMI.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

__all__ = [
    "bound_vector",
    "positive_scalar",
    "real_array",
]


def real_array(name: str, value: Any, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array, or raise a clear error.

    Parameters
    ----------
    name : str
        Name of the argument, used in the error message.
    value : array_like
        The value to convert.
    ndim : int, optional
        Required number of dimensions.
    """
    if type(value) is np.ndarray and value.dtype == np.float64:
        # the common case, checked the same way without the dtype tests (speed: the
        # closed-loop field calls this a dozen times per evaluation)
        arr = value.copy()
    else:
        arr = _convert(name, value)
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} has NaN or infinite entries")
    return arr


def _convert(name: str, value: Any) -> np.ndarray:
    """``value`` as a float array (a copy), or a ``TypeError``/``ValueError`` naming it."""
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    try:
        arr = np.asarray(value)
    except Exception as exc:  # noqa: BLE001 - ragged lists and the like
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if arr.dtype == object:
        raise ValueError(f"{name} must be a rectangular array of real numbers (it is ragged "
                         "or holds non-numbers)")
    if np.iscomplexobj(arr):
        raise TypeError(f"{name} must be real, got a complex array")
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise TypeError(f"{name} must be numeric, got dtype {arr.dtype}")
    return arr.astype(float)


def positive_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a float that is finite and > 0, or raise."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating,
                                                         np.integer)):
        if isinstance(value, np.ndarray) and value.shape == ():
            value = value.item()
        else:
            raise TypeError(f"{name} must be a real scalar, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


def bound_vector(name: str, value: Any, r: int, *, nonnegative: bool = False) -> np.ndarray:
    """Broadcast a scalar or an ``(r,)`` array of bounds to shape ``(r,)``."""
    arr = real_array(name, value)
    if arr.ndim == 0:
        arr = np.full(r, float(arr))
    elif arr.shape != (r,):
        raise ValueError(f"{name} must be a scalar or have shape ({r},) (one entry per rule), "
                         f"got shape {arr.shape}")
    if nonnegative and np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {arr}")
    return arr


def integer(name: str, value: Any, minimum: int = 0) -> int:
    """Return ``value`` as an ``int >= minimum`` (``bool`` is refused), or raise."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        what = {0: "a non-negative integer", 1: "a positive integer"}.get(
            minimum, f"an integer >= {minimum}")
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return int(value)


def boolean(name: str, value: Any) -> bool:
    """Return ``value`` as a ``bool`` (numpy booleans accepted), or raise ``TypeError``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def executor(value: Any) -> Any:
    """Return ``value`` if it is None or a :class:`concurrent.futures.Executor`, or raise."""
    from concurrent.futures import Executor

    if value is not None and not isinstance(value, Executor):
        raise TypeError(f"executor must be a concurrent.futures.Executor or None, got "
                        f"{type(value).__name__}")
    return value


def options(name: str, value: Any) -> dict:
    """Return a copy of a dict of solver options (``None`` gives ``{}``), or raise."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise TypeError(f"{name} must be a dict of solver options, or None; got "
                        f"{type(value).__name__}")
    return dict(value)


def positive_vector(name: str, value: Any, r: int) -> np.ndarray:
    """A scalar or ``(r,)`` array of bounds, every entry > 0, as shape ``(r,)``."""
    arr = bound_vector(name, real_array(name, value), r)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {arr}")
    return arr


def unit_interval(name: str, value: Any, r: int) -> np.ndarray:
    """A scalar or ``(r,)`` array in the open interval (0, 1), as shape ``(r,)``."""
    arr = bound_vector(name, real_array(name, value), r)
    if np.any(arr <= 0) or np.any(arr >= 1):
        raise ValueError(f"{name} must lie in the open interval (0, 1), got {arr}")
    return arr


def comparable(*values: float, digits: int = 3) -> tuple[str, ...]:
    """``values`` printed so that two different numbers never print alike.

    Each value is printed with the same number of significant digits, the fewest (at
    least ``digits``) at which every pair of different finite values differs in print,
    up to the shortest round trip of a float (17 digits). A zero prints ``0``, never
    ``-0``. Messages that compare two numbers ("margin ... > tol = ...") print them
    with this, so that ``1.00000012e-07 > 1e-07`` does not read ``1e-07 > 1e-07``.
    """
    vals = [float(v) + 0.0 for v in values]  # + 0.0: -0.0 prints as 0
    pairs = [(i, j) for i in range(len(vals)) for j in range(i + 1, len(vals))
             if vals[i] != vals[j] and np.isfinite(vals[i]) and np.isfinite(vals[j])]
    for p in range(max(1, digits), 18):
        out = tuple(f"{v:.{p}g}" for v in vals)
        if all(out[i] != out[j] for i, j in pairs):
            return out
    return tuple(repr(v) for v in vals)


def box(value: Any, n: int, name: str = "xbar", region: Any = None) -> np.ndarray:
    """The half-widths ``xbar`` of a state box: shape ``(n,)``, every entry > 0.

    With ``region`` (a model's ``(2, n)`` rows ``lo`` and ``hi``, or None) the box
    ``|x_k| <= xbar_k`` must also lie inside it, ``lo_k <= -xbar_k`` and
    ``xbar_k <= hi_k``: outside its region a model is not valid (its memberships may
    be negative there), so a larger box is refused here, naming the coordinate and
    the region's bound, rather than deep inside a design or a level set.
    """
    arr = real_array(name, value)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) (one half-width per state), got "
                         f"shape {arr.shape}")
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 in every coordinate, got {arr}")
    if region is not None:
        reg = np.asarray(region, dtype=float)
        reach = np.minimum(-reg[0], reg[1])  # the largest half-width inside, per coordinate
        # a relative slack of a few roundings: an xbar computed from the region's bounds
        over = arr > reach + 1e-12 * np.maximum(1.0, np.abs(reach))
        if np.any(over):
            k = int(np.argmax(arr - reach))  # the coordinate farthest outside
            side = 1 if reg[1, k] <= -reg[0, k] else 0  # the bound the box crosses
            x_s, b_s = comparable(arr[k], reach[k])
            lo_s, hi_s = comparable(reg[0, k], reg[1, k])
            others = [f"{name}[{j}]" for j in np.flatnonzero(over) if j != k]
            fix = (f"take {name}[{k}] <= {b_s}" if reach[k] > 0 else
                   "no box |x| <= xbar lies inside it (the region does not hold the origin "
                   "in its interior)")
            raise ValueError(
                f"{name}[{k}] = {x_s} exceeds the model's region in coordinate {k}: the box "
                f"|x[{k}]| <= {x_s} reaches past the region's bound region[{side}, {k}] = "
                f"{lo_s if side == 0 else hi_s} (the model is valid on {lo_s} <= x[{k}] <= "
                f"{hi_s} only); {fix}"
                + (f" (also outside the region: {', '.join(others)})" if others else ""))
    return arr


def gradient_vertices(zeta: Any, r: int, n: int) -> list[np.ndarray]:
    """``zeta``: a list of ``r`` arrays of shape ``(s_v, n)``, ``s_v >= 1``."""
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


def lyapunov_matrices(model: Any, P: Any) -> np.ndarray:
    """``P`` (r, n, n), symmetric, from an array or from a design / gains carrying ``P``.

    An object with a ``P`` attribute (a :class:`tsfuzzy.Design` or
    :class:`tsfuzzy.simulation.Gains`) gives its ``P``; a design without numbers raises
    through its ``require_gains``.
    """
    if hasattr(P, "P") and hasattr(P, "K"):
        if hasattr(P, "require_gains"):
            P.require_gains()
        P = P.P
        if P is None:
            raise ValueError("P: these Gains carry no Lyapunov matrices (P=None)")
    P = real_array("P", P)
    r, n = model.r, model.n
    if P.shape != (r, n, n):
        raise ValueError(f"P must have shape ({r}, {n}, {n}), got shape {P.shape}")
    asym = np.abs(P - np.transpose(P, (0, 2, 1))).max()
    if asym > 1e-9 * max(1.0, np.abs(P).max()):
        raise ValueError(f"P must be symmetric (largest asymmetry {asym:.3g}); symmetrise "
                         "it explicitly, e.g. 0.5 * (P + P.transpose(0, 2, 1))")
    return 0.5 * (P + np.transpose(P, (0, 2, 1)))


def local_inputs(model: Any, phi: Any, mu: Any, xbar: Any, zeta: Any,
                 derivative_gain: bool) -> tuple:
    """Theorem 3's data, validated and broadcast (see :func:`tsfuzzy.local.check_local_inputs`);
    ``model`` is already checked (:func:`tsfuzzy.models.check_model`)."""
    r, n = model.r, model.n
    phi = positive_vector("phi", phi, r)
    if derivative_gain:
        if mu is None:
            raise ValueError("mu is required with the derivative gain (mu in (0, 1))")
        mu = unit_interval("mu", mu, r)
    elif mu is not None:
        mu = unit_interval("mu", mu, r)
    return (model, phi, mu, box(xbar, n, region=getattr(model, "region", None)),
            gradient_vertices(zeta, r, n))


def gains(model: Any, value: Any, name: str = "design") -> tuple[np.ndarray, np.ndarray]:
    """``(K, L)`` of a Design or Gains, checked against the model's sizes.

    Any object with ``K`` and ``L`` attributes is accepted (the simulations know the
    designs only through these two arrays); one with a ``require_gains`` method (a
    :class:`tsfuzzy.Design`) is asked first whether it has numbers.
    """
    if not (hasattr(value, "K") and hasattr(value, "L")):
        raise TypeError(f"{name} must be a tsfuzzy.Design or a tsfuzzy.simulation.Gains, "
                        f"got {type(value).__name__}")
    if hasattr(value, "require_gains"):
        value.require_gains()
    r, n, m = model.r, model.n, model.m
    K = real_array(f"{name}.K", value.K)
    L = real_array(f"{name}.L", value.L)
    for label, arr in ((f"{name}.K", K), (f"{name}.L", L)):
        if arr.shape != (r, m, n):
            raise ValueError(f"{label} must have shape ({r}, {m}, {n}) for this model, got "
                             f"shape {arr.shape}")
    return K, L
