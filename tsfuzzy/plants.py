"""Plants: the nonlinear system itself, ``xdot = f(x, u)`` or ``f(x) + g(x) u``.

A design is made for a TS model; the model stands for a plant ``xdot = f(x, u)``
(:class:`Plant`), or ``f(x) + g(x) u`` (:meth:`Plant.affine`). A plant evaluates its
field, checked at every call (``n`` finite numbers), its input matrix ``df/du`` (``g(x)``
of an input-affine plant, else central differences), and the terms ``f(X)``, ``g(X)``
of an input-affine plant at many states at once. A plant whose functions broadcast over
an ``(n, N)`` array of states says so (``vectorized=True``): its batched evaluations
(:meth:`Plant.affine_terms_many`, :meth:`Plant.field_many`) are then one call each,
checked against the pointwise evaluation where asked, as the ensemble asks once per
run (:func:`tsfuzzy.ensemble.simulate_batch`). A design's closed loop on the plant is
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
    vectorized : bool, optional
        Whether ``f`` also broadcasts over many states: ``f(X, U) -> (n, N)`` for ``X``
        of shape ``(n, N)`` and ``U`` of shape ``(m, N)``, column ``k`` being
        ``f(X[:, k], U[:, k])`` (a plant written as numpy expressions of ``x[0]``,
        ``x[1]``, ... does, if its constants are written as ``0.0 * x[0]``,
        ``np.zeros_like(x[0])``, ...). Default False. Declared, the batched
        evaluations (:meth:`field_many`, :meth:`affine_terms_many`) are one call each,
        compared with the pointwise evaluation at three states unless told not to; a
        declared plant whose function does not broadcast is refused there with a
        ``ValueError`` naming ``vectorized``.

    Raises
    ------
    TypeError
        If ``f`` is not callable, or ``vectorized`` is not a bool.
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

    The same field written to broadcast over states, and declared so:

    >>> fast = tsf.plants.Plant(lambda x, u: np.array([x[1], np.sin(x[0]) + u[0]]), 2, 1,
    ...                         name="pendulum", vectorized=True)
    >>> fast
    Plant('pendulum', n=2, m=1, input-affine: no, vectorized: yes)
    >>> fast.field_many([[0.0, 1.0], [0.0, 0.0]], [[0.5], [0.0]])
    array([[1. , 0.5],
           [0. , 0. ]])
    """

    def __init__(self, f: Callable[[np.ndarray, np.ndarray], ArrayLike], n: int, m: int,
                 *, name: str = "plant", vectorized: bool = False) -> None:
        if not callable(f):
            raise TypeError(f"f must be a callable f(x, u) -> (n,), got {type(f).__name__}")
        self._n = _validation.integer("n", n, 1)
        self._m = _validation.integer("m", m, 1)
        if not isinstance(name, str):
            raise TypeError(f"name must be a str, got {type(name).__name__}")
        self._vectorized = _validation.boolean("vectorized", vectorized)
        self._f = f
        self._drift: Callable | None = None
        self._g: Callable | None = None
        self.name = name

    @classmethod
    def affine(cls, f: Callable[[np.ndarray], ArrayLike],
               g: Callable[[np.ndarray], ArrayLike], n: int, m: int, *,
               name: str = "plant", vectorized: bool = False) -> Plant:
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
        vectorized : bool, optional
            Whether ``f`` and ``g`` also broadcast over many states: ``f(X) -> (n, N)``
            and ``g(X) -> (n, m, N)`` for ``X`` of shape ``(n, N)`` (write a constant
            entry as ``0.0 * x[0]`` or ``np.ones_like(x[0])``, so that it takes the
            shape of the batch). Default False; see :class:`Plant`.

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

        Written to broadcast (``g``'s constant entries take the batch's shape):

        >>> fast = tsf.plants.Plant.affine(
        ...     lambda x: np.array([x[1], -x[0]]),
        ...     lambda x: np.array([[0.0 * x[0]], [np.ones_like(x[0])]]), 2, 1,
        ...     vectorized=True)
        >>> fast.vectorized, fast.affine_terms_many(np.zeros((5, 2)))[1].shape
        (True, (5, 2, 1))
        """
        for label, fn in (("f", f), ("g", g)):
            if not callable(fn):
                raise TypeError(f"{label} must be callable, got {type(fn).__name__}")
        plant = cls(lambda x, u: np.asarray(f(x), dtype=float)
                    + np.asarray(g(x), dtype=float) @ u, n, m, name=name,
                    vectorized=vectorized)
        plant._drift, plant._g = f, g
        return plant

    def __repr__(self) -> str:
        return (f"Plant({self.name!r}, n={self.n}, m={self.m}, input-affine: "
                f"{'yes' if self.is_affine else 'no'}"
                + (", vectorized: yes)" if self.vectorized else ")"))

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

    @property
    def vectorized(self) -> bool:
        """bool: whether the plant's functions were declared to broadcast over states."""
        return self._vectorized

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


    def _states(self, X: ArrayLike) -> np.ndarray:
        X = real_array("X", X)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (N, {self.n}), got shape {X.shape}")
        return X

    def _broadcast(self, label: str, fn: Callable, args: tuple, shape: tuple,
                   X: np.ndarray) -> np.ndarray:
        """``fn(*args)`` of a plant declared vectorized, of shape ``shape``, finite."""
        try:
            value = np.asarray(fn(*args), dtype=float)
        except Exception as exc:
            raise ValueError(f"vectorized=True, but the plant {self.name!r}'s {label} "
                             f"does not broadcast over an (n, N) array of states: it "
                             f"raised {type(exc).__name__}: {exc}") from exc
        if value.shape != shape:
            raise ValueError(f"vectorized=True, but the plant {self.name!r}'s {label} "
                             f"returned shape {value.shape} for {X.shape[0]} states "
                             f"(expected {shape}): it does not broadcast over states")
        if not np.all(np.isfinite(value)):
            k = int(np.flatnonzero(~np.all(np.isfinite(value.reshape(-1, X.shape[0])),
                                          axis=0))[0])
            raise ValueError(f"the plant {self.name!r}'s {label} returned NaN or inf at "
                             f"x = {X[k]}")
        return value

    def _agrees(self, label: str, batch: np.ndarray, pointwise: Callable,
                X: np.ndarray) -> None:
        """The batch (N, ...) against ``pointwise(k)`` at three rows, else ValueError."""
        N = X.shape[0]
        for k in np.unique([0, N // 2, N - 1]):
            ref = pointwise(k)
            tol = 1e-10 * (1.0 + float(np.max(np.abs(ref), initial=0.0)))
            if not np.allclose(batch[k], ref, rtol=1e-10, atol=tol):
                raise ValueError(f"vectorized=True, but the plant {self.name!r}'s {label} "
                                 f"evaluated on many states differs from its pointwise "
                                 f"value at x = {X[k]} ({batch[k]} against {ref}): it "
                                 f"does not broadcast over states")

    def affine_terms_many(self, X: ArrayLike, *,
                          check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``f(X)`` (N, n) and ``g(X)`` (N, n, m) of an input-affine plant at many states.

        A plant declared ``vectorized`` is evaluated by one call of ``f`` and one of
        ``g`` on the ``(n, N)`` array ``X.T``, checked for shape and finite values, and,
        with ``check``, against the pointwise evaluation at three rows (a disagreement
        or a wrong shape raises a ``ValueError`` naming ``vectorized``). Otherwise
        ``f`` and ``g`` are first tried on ``X.T`` all the same (functions written with
        numpy often broadcast); that answer is used only if it has the right shape and
        matches the pointwise evaluation at three rows, else the states are evaluated
        one by one. For :func:`tsfuzzy.ensemble.simulate_batch`, which checks a
        vectorized plant once per run and then evaluates it with ``check=False``.

        Parameters
        ----------
        X : (N, n) array_like
        check : bool, optional
            For a plant declared ``vectorized``: compare with the pointwise evaluation
            at three rows (default). Ignored by the others, always compared.

        Returns
        -------
        (N, n) ndarray, (N, n, m) ndarray

        Raises
        ------
        ValueError
            If the plant is not input-affine, ``X`` has the wrong shape, or a plant
            declared ``vectorized`` does not broadcast.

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
        X = self._states(X)
        check = _validation.boolean("check", check)
        if self._vectorized:
            N, Xt = X.shape[0], X.T
            F = self._broadcast("f(x)", self._drift, (Xt,), (self.n, N), X).T
            G = np.moveaxis(self._broadcast("g(x)", self._g, (Xt,), (self.n, self.m, N),
                                            X), 2, 0)
            if check and N:
                self._agrees("f(x)", F, lambda k: self.drift(X[k]), X)
                self._agrees("g(x)", G, lambda k: self.input_matrix(X[k]), X)
            return F, G
        return self._affine_terms_tried(X)

    def _affine_terms_tried(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`affine_terms_many` of a plant not declared vectorized."""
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

    def field_many(self, X: ArrayLike, U: ArrayLike, *, check: bool = True) -> np.ndarray:
        """The field ``f(x, u)`` at many states and inputs, one per row.

        An input-affine plant: ``f(X) + g(X) u`` from :meth:`affine_terms_many`. A
        general plant declared ``vectorized``: one call ``f(X.T, U.T) -> (n, N)``,
        checked as in :meth:`affine_terms_many`; otherwise row by row, each row checked
        as by :meth:`field`.

        Parameters
        ----------
        X : (N, n) array_like
            States.
        U : (N, m) array_like
            Inputs.
        check : bool, optional
            For a plant declared ``vectorized``: compare with the pointwise evaluation
            at three rows (default).

        Returns
        -------
        (N, n) ndarray

        Raises
        ------
        ValueError
            If ``X`` or ``U`` has the wrong shape, or a plant declared ``vectorized``
            does not broadcast.

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> plant = examples.inverted_pendulum().plant
        >>> plant.field_many(np.zeros((3, 2)), np.ones((3, 1))).shape
        (3, 2)
        """
        X = self._states(X)
        U = real_array("U", U)
        if U.shape != (X.shape[0], self.m):
            raise ValueError(f"U must have shape ({X.shape[0]}, {self.m}) (one input per "
                             f"row of X), got shape {U.shape}")
        check = _validation.boolean("check", check)
        if self.is_affine:
            F, G = self.affine_terms_many(X, check=check)
            return F + np.einsum("kij,kj->ki", G, U)
        if not self._vectorized:
            return np.array([self.field_unchecked(x, u) for x, u in zip(X, U)]).reshape(
                X.shape)
        out = self._broadcast("f(x, u)", self._f, (X.T, U.T), (self.n, X.shape[0]), X).T
        if check and len(X):
            self._agrees("f(x, u)", out, lambda k: self.field_unchecked(X[k], U[k]), X)
        return out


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
