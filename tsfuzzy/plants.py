"""Plants: the nonlinear system itself, ``xdot = f(x, u)`` or ``f(x) + g(x) u``.

A design is made for a TS model; the model stands for a plant ``xdot = f(x, u)``
(:class:`Plant`), or ``f(x) + g(x) u`` (:meth:`Plant.affine`). A plant evaluates its
field, checked at every call (``n`` finite numbers), its input matrix ``df/du`` (``g(x)``
of an input-affine plant, else central differences), and the terms ``f(X)``, ``g(X)``
of an input-affine plant at many states at once. A design's closed loop on the plant is
:func:`tsfuzzy.plant_simulation.simulate_plant`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _validation
from ._validation import real_array

__all__ = ["Plant", "check_plant"]


def _note(exc: BaseException, where: str) -> None:
    exc.add_note(f"tsfuzzy: raised by {where}")


class Plant:
    """A nonlinear plant ``xdot = f(x, u)``, or ``f(x) + g(x) u`` (:meth:`affine`).

    Parameters
    ----------
    f : callable
        ``f(x, u) -> (n,)`` for ``x`` of shape ``(n,)`` and ``u`` of shape ``(m,)``.
    n : int
        Number of states.
    m : int
        Number of inputs.
    name : str, optional
        A name for messages and ``repr``.

    Raises
    ------
    TypeError
        If ``f`` is not callable.
    ValueError
        If ``n`` or ``m`` is not a positive integer.

    Notes
    -----
    Every evaluation is checked: ``f`` must return ``n`` finite numbers (a ``ValueError``
    names the point otherwise). An exception raised by ``f`` itself propagates as it is,
    with a note naming the point where it happened.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> pend = tsf.plants.Plant(lambda x, u: np.array([x[1], np.sin(x[0]) + u[0]]), 2, 1,
    ...                         name="pendulum")
    >>> pend
    Plant('pendulum', n=2, m=1, input-affine: no)
    >>> pend.field([0.0, 1.0], [0.5])
    array([1. , 0.5])
    """

    def __init__(self, f: Callable[[np.ndarray, np.ndarray], ArrayLike], n: int, m: int,
                 *, name: str = "plant") -> None:
        if not callable(f):
            raise TypeError(f"f must be a callable f(x, u) -> (n,), got {type(f).__name__}")
        self._n = _validation.integer("n", n, 1)
        self._m = _validation.integer("m", m, 1)
        if not isinstance(name, str):
            raise TypeError(f"name must be a str, got {type(name).__name__}")
        self._f = f
        self._drift: Callable | None = None
        self._g: Callable | None = None
        self.name = name

    @classmethod
    def affine(cls, f: Callable[[np.ndarray], ArrayLike],
               g: Callable[[np.ndarray], ArrayLike], n: int, m: int, *,
               name: str = "plant") -> Plant:
        """An input-affine plant ``xdot = f(x) + g(x) u``.

        Parameters
        ----------
        f : callable
            ``f(x) -> (n,)``, the drift.
        g : callable
            ``g(x) -> (n, m)``, the input matrix.
        n : int
            Number of states.
        m : int
            Number of inputs.
        name : str, optional

        Returns
        -------
        Plant

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> plant = tsf.plants.Plant.affine(lambda x: np.array([x[1], -x[0]]),
        ...                                 lambda x: np.array([[0.0], [1.0]]), 2, 1)
        >>> plant.is_affine, plant.input_matrix([0.0, 0.0]).shape
        (True, (2, 1))
        """
        for label, fn in (("f", f), ("g", g)):
            if not callable(fn):
                raise TypeError(f"{label} must be callable, got {type(fn).__name__}")
        plant = cls(lambda x, u: np.asarray(f(x), dtype=float)
                    + np.asarray(g(x), dtype=float) @ u, n, m, name=name)
        plant._drift, plant._g = f, g
        return plant

    def __repr__(self) -> str:
        return (f"Plant({self.name!r}, n={self.n}, m={self.m}, input-affine: "
                f"{'yes' if self.is_affine else 'no'})")

    @property
    def n(self) -> int:
        """int: number of states."""
        return self._n

    @property
    def m(self) -> int:
        """int: number of inputs."""
        return self._m

    @property
    def is_affine(self) -> bool:
        """bool: whether the plant was given as ``f(x) + g(x) u``."""
        return self._g is not None

    def _x(self, x: ArrayLike) -> np.ndarray:
        x = real_array("x", x)
        if x.shape != (self.n,):
            raise ValueError(f"x must have shape ({self.n},), got shape {x.shape}")
        return x

    def _u(self, u: ArrayLike) -> np.ndarray:
        u = real_array("u", u)
        if u.shape != (self.m,):
            raise ValueError(f"u must have shape ({self.m},), got shape {u.shape}")
        return u

    def field(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """The plant's vector field ``xdot = f(x, u)``, checked.

        Parameters
        ----------
        x : (n,) array_like
        u : (m,) array_like

        Returns
        -------
        (n,) ndarray
        """
        x, u = self._x(x), self._u(u)
        return self.field_unchecked(x, u)

    def field_unchecked(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``f(x, u)`` for float arrays ``x`` (n,) and ``u`` (m,), as given.

        The closed loop's evaluation (:func:`tsfuzzy.plant_simulation.simulate_plant`):
        the arguments are neither converted nor checked, the returned value is (shape,
        finite numbers), as by :meth:`field`.

        Parameters
        ----------
        x : (n,) ndarray
        u : (m,) ndarray

        Returns
        -------
        (n,) ndarray
        """
        try:
            value = self._f(x, u)
        except Exception as exc:
            _note(exc, f"the plant {self.name!r} at x = {x!r}, u = {u!r}")
            raise
        xdot = _numbers(value, f"the plant {self.name!r}'s f(x, u)", x)
        if xdot.shape != (self.n,):
            raise ValueError(f"the plant {self.name!r}'s f(x, u) must return shape "
                             f"({self.n},), got shape {xdot.shape} at x = {x}")
        if not np.all(np.isfinite(xdot)):
            raise ValueError(f"the plant {self.name!r}'s f(x, u) returned NaN or inf at "
                             f"x = {x}, u = {u}")
        return xdot

    def drift(self, x: ArrayLike) -> np.ndarray:
        """``f(x, 0)``: the field without input (``f(x)`` of an input-affine plant).

        Parameters
        ----------
        x : (n,) array_like

        Returns
        -------
        (n,) ndarray
        """
        return self.field_unchecked(self._x(x), np.zeros(self.m))

    def input_matrix(self, x: ArrayLike, u: ArrayLike | None = None) -> np.ndarray:
        """``df/du`` at ``(x, u)``: ``g(x)`` of an input-affine plant, else by differences.

        Parameters
        ----------
        x : (n,) array_like
        u : (m,) array_like, optional
            Default zero (ignored by an input-affine plant).

        Returns
        -------
        (n, m) ndarray
        """
        x = self._x(x)
        u = np.zeros(self.m) if u is None else self._u(u)
        return self.input_matrix_unchecked(x, u)

    def input_matrix_unchecked(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``df/du`` at float arrays ``x`` (n,) and ``u`` (m,), as given (see
        :meth:`field_unchecked`; the returned value is checked).

        Parameters
        ----------
        x : (n,) ndarray
        u : (m,) ndarray

        Returns
        -------
        (n, m) ndarray
        """
        if self._g is not None:
            try:
                value = self._g(x)
            except Exception as exc:
                _note(exc, f"the plant {self.name!r}'s g at x = {x!r}")
                raise
            g = _numbers(value, f"the plant {self.name!r}'s g(x)", x)
            if g.shape != (self.n, self.m):
                raise ValueError(f"the plant {self.name!r}'s g(x) must return shape "
                                 f"({self.n}, {self.m}), got shape {g.shape} at x = {x}")
            if not np.all(np.isfinite(g)):
                raise ValueError(f"the plant {self.name!r}'s g(x) returned NaN or inf at "
                                 f"x = {x}")
            return g
        J = np.empty((self.n, self.m))
        for j in range(self.m):
            step = 1e-6 * max(1.0, abs(u[j]))
            e = np.zeros(self.m)
            e[j] = step
            J[:, j] = (self.field_unchecked(x, u + e) - self.field_unchecked(x, u - e)) / (2 * step)
        return J


    def affine_terms_many(self, X: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``f(X)`` (N, n) and ``g(X)`` (N, n, m) of an input-affine plant at many states.

        ``f`` and ``g`` are first tried on the whole ``(n, N)`` array ``X.T`` (functions
        written with numpy often broadcast); that answer is used only if it has the
        right shape and matches the pointwise evaluation at three rows. Otherwise the
        states are evaluated one by one. For :func:`tsfuzzy.ensemble.simulate_batch`.

        Parameters
        ----------
        X : (N, n) array_like

        Returns
        -------
        (N, n) ndarray, (N, n, m) ndarray

        Raises
        ------
        ValueError
            If the plant is not input-affine, or ``X`` has the wrong shape.

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> plant = examples.inverted_pendulum().plant
        >>> F, G = plant.affine_terms_many(np.zeros((3, 2)))
        >>> F.shape, G.shape
        ((3, 2), (3, 2, 1))
        """
        if not self.is_affine:
            raise ValueError(f"the plant {self.name!r} is not input-affine: build it with "
                             f"Plant.affine(f, g, n, m) to evaluate f(x) and g(x) apart")
        X = real_array("X", X)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (N, {self.n}), got shape {X.shape}")
        N = X.shape[0]
        probe = np.unique([0, N // 2, N - 1])
        F = G = None
        try:
            F = np.asarray(self._drift(X.T), dtype=float)
            G = np.asarray(self._g(X.T), dtype=float)
            if F.shape == (self.n, N) and G.shape == (self.n, self.m, N):
                F, G = F.T, np.moveaxis(G, 2, 0)
                for k in probe:
                    if not (np.allclose(F[k], self.drift(X[k]), rtol=1e-12, atol=1e-14)
                            and np.allclose(G[k], self.input_matrix(X[k]), rtol=1e-12,
                                            atol=1e-14)):
                        F = G = None
                        break
            else:
                F = G = None
        except Exception:  # noqa: BLE001 - not vectorisable: evaluate point by point
            F = G = None
        if F is None or not (np.all(np.isfinite(F)) and np.all(np.isfinite(G))):
            F = np.array([self.drift(x) for x in X]).reshape(N, self.n)
            G = np.array([self.input_matrix(x) for x in X]).reshape(N, self.n, self.m)
        return F, G


def _numbers(value: Any, what: str, x: np.ndarray) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must return numbers, got {type(value).__name__} at "
                        f"x = {x}") from None


def check_plant(value: Any, name: str = "plant") -> Plant:
    """``value`` if it is a :class:`Plant`, else a ``TypeError`` naming the argument.

    Parameters
    ----------
    value : object
    name : str, optional
        The argument's name, for the message.

    Returns
    -------
    Plant

    Examples
    --------
    >>> from tsfuzzy.plants import check_plant
    >>> check_plant(None)
    Traceback (most recent call last):
    ...
    TypeError: plant must be a tsfuzzy.plants.Plant, got NoneType
    """
    if not isinstance(value, Plant):
        raise TypeError(f"{name} must be a tsfuzzy.plants.Plant, got "
                        f"{type(value).__name__}")
    return value
