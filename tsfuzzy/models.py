"""Takagi-Sugeno fuzzy models: eq-ts-model, ``xdot = A(h)x + B(h)u``.

A TS model is ``r`` linear local models ``(A_i, B_i)`` blended by membership grades
``h(x)`` that are non-negative and sum to one (section 2 of the paper). The gradients of
the membership functions, ``grad h_v``, are what the local results of section 3.2 need
to relate ``hdot`` to ``xdot``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import real_array

__all__ = ["TSModel", "blend", "check_model"]

_SUM_TOL = 1e-8


def blend(weights: ArrayLike, stack: ArrayLike) -> np.ndarray:
    """The convex combination ``sum_i w_i X_i`` of a stack of matrices.

    This is how every blended quantity of a TS model is formed (``A(h)``, ``K(h)``,
    ``P(h)``, and ``P(hdot)`` or ``L(hdot)`` with the derivatives as weights).

    Parameters
    ----------
    weights : (r,) or (N, r) array_like
        One weight per matrix (or N rows of weights).
    stack : (r, ...) array_like
        The ``r`` matrices.

    Returns
    -------
    ndarray
        Shape ``stack.shape[1:]``, or ``(N,) + stack.shape[1:]`` for N rows of weights.

    Raises
    ------
    ValueError
        If the last axis of ``weights`` does not match ``stack.shape[0]``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> tsf.models.blend([0.25, 0.75], np.stack([np.eye(2), 2 * np.eye(2)]))
    array([[1.75, 0.  ],
           [0.  , 1.75]])
    """
    w = real_array("weights", weights)
    X = real_array("stack", stack)
    if w.ndim not in (1, 2) or X.ndim < 1 or w.shape[-1] != X.shape[0]:
        raise ValueError(f"weights must have shape (r,) or (N, r) with r = stack.shape[0] "
                         f"= {X.shape[0] if X.ndim else 0}, got shape {w.shape}")
    return _combine(w, X)


def _combine(w: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``np.tensordot(w, X, axes=1)`` for checked arrays, computed the same way (one
    matrix product of ``w`` as rows with ``X`` flattened), without its overhead."""
    lead = w.shape[:-1]
    out = np.dot(w.reshape(-1, w.shape[-1]), X.reshape(X.shape[0], -1))
    return out.reshape(lead + X.shape[1:])


class TSModel:
    """A continuous-time Takagi-Sugeno fuzzy model.

    Parameters
    ----------
    A : (r, n, n) array_like
        State matrices of the ``r`` local models.
    B : (r, n, m) array_like
        Input matrices of the local models.
    membership : callable, optional
        ``membership(x) -> (r,)``: the normalized membership grades ``h(x)``, which must
        be non-negative and sum to one. Needed only for simulation and for evaluating a
        controller at a state; the global LMI designs do not use it.
    gradient : callable, optional
        ``gradient(x) -> (r, n)``: row ``v`` is the gradient of ``h_v`` at ``x``, so that
        ``hdot = gradient(x) @ xdot``. Needed by the local results of section 3.2.
    region : (2, n) array_like, optional
        Rows ``[lo, hi]``: the box of states where the model is valid (a sector model,
        :func:`tsfuzzy.sector.sector_model`, is exact there and undefined outside).
        Keyword-only; None (the default) means no stated region.

    Raises
    ------
    ValueError
        If the shapes do not match, ``r = 0``, or an entry is NaN or infinite. If the
        membership function (probed at the origin) does not return ``r`` non-negative
        values summing to one, or the gradient does not return an ``(r, n)`` array.
    TypeError
        If ``membership`` or ``gradient`` is given but not callable.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> A = [[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [-2.0, -1.0]]]
    >>> B = [[[0.0], [1.0]], [[0.0], [1.0]]]
    >>> model = tsf.TSModel(A, B)
    >>> model.r, model.n, model.m
    (2, 2, 1)
    >>> model.A_of([0.5, 0.5])
    array([[ 0. ,  1. ],
           [-1.5, -0.5]])
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        membership: Callable[[np.ndarray], ArrayLike] | None = None,
        gradient: Callable[[np.ndarray], ArrayLike] | None = None,
        *,
        region: ArrayLike | None = None,
    ) -> None:
        A = real_array("A", A)
        B = real_array("B", B)
        if A.ndim != 3 or A.shape[1] != A.shape[2]:
            raise ValueError(f"A must have shape (r, n, n) (a stack of square matrices), "
                             f"got shape {A.shape}")
        if A.shape[0] == 0:
            raise ValueError("A must hold at least one local model (r >= 1), got r = 0")
        if A.shape[1] == 0:
            raise ValueError("A must have at least one state (n >= 1)")
        r, n, _ = A.shape
        if B.ndim != 3:
            raise ValueError(f"B must have shape (r, n, m) = ({r}, {n}, m), got shape {B.shape}")
        if B.shape[0] != r:
            raise ValueError(f"B has {B.shape[0]} local models but A has {r}")
        if B.shape[1] != n:
            raise ValueError(f"B has {B.shape[1]} rows but A has n = {n} states")
        if B.shape[2] == 0:
            raise ValueError("B must have at least one input column (m >= 1)")
        if membership is not None and not callable(membership):
            raise TypeError("membership must be a callable x -> (r,) array, or None")
        if gradient is not None and not callable(gradient):
            raise TypeError("gradient must be a callable x -> (r, n) array, or None")
        self._A = A
        self._B = B
        self._A.setflags(write=False)
        self._B.setflags(write=False)
        self._membership = membership
        self._gradient = gradient
        # which of the two functions was seen to broadcast over states (memberships_many)
        self._broadcasts: dict[str, bool] = {}
        self._region = None
        if region is not None:
            reg = real_array("region", region)
            if reg.shape != (2, n):
                raise ValueError(f"region must have shape (2, {n}) (rows lo and hi), got "
                                 f"shape {reg.shape}")
            if np.any(reg[0] >= reg[1]):
                k = int(np.flatnonzero(reg[0] >= reg[1])[0])
                raise ValueError(f"region must have lo < hi in every coordinate; "
                                 f"coordinate {k} has lo = {reg[0, k]:g} >= hi = "
                                 f"{reg[1, k]:g}")
            reg.setflags(write=False)
            self._region = reg
        probe = np.zeros(n)
        if self._region is not None and not self.in_region(probe):
            probe = self._region.mean(axis=0)
        if membership is not None:
            self.memberships(probe)
        if gradient is not None:
            self.gradients(probe)

    # -- sizes and data -------------------------------------------------------------
    @property
    def A(self) -> np.ndarray:
        """(r, n, n) ndarray: the local state matrices (read-only)."""
        return self._A

    @property
    def B(self) -> np.ndarray:
        """(r, n, m) ndarray: the local input matrices (read-only)."""
        return self._B

    @property
    def r(self) -> int:
        """int: number of rules (local models)."""
        return self._A.shape[0]

    @property
    def n(self) -> int:
        """int: number of states."""
        return self._A.shape[1]

    @property
    def m(self) -> int:
        """int: number of inputs."""
        return self._B.shape[2]

    @property
    def has_membership(self) -> bool:
        """bool: whether membership functions were given."""
        return self._membership is not None

    @property
    def has_gradient(self) -> bool:
        """bool: whether membership gradients were given."""
        return self._gradient is not None

    @property
    def region(self) -> np.ndarray | None:
        """(2, n) ndarray or None: rows ``[lo, hi]`` of the box where the model is valid."""
        return self._region

    def in_region(self, X: ArrayLike) -> np.ndarray | bool:
        """Whether states lie in the model's region (every state does without one).

        Parameters
        ----------
        X : (n,) or (N, n) array_like

        Returns
        -------
        bool or (N,) bool ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> A = [[[0.0, 1.0], [-1.0, 0.0]], [[0.0, 1.0], [-2.0, -1.0]]]
        >>> B = [[[0.0], [1.0]], [[0.0], [1.0]]]
        >>> model = tsf.TSModel(A, B, region=[[-1.0, -1.0], [1.0, 1.0]])
        >>> model.in_region([0.5, 0.5]), model.in_region([[0.0, 0.0], [2.0, 0.0]])
        (True, array([ True, False]))
        """
        X = real_array("X", X)
        if X.shape[-1:] != (self.n,) or X.ndim not in (1, 2):
            raise ValueError(f"X must have shape ({self.n},) or (N, {self.n}), got shape "
                             f"{X.shape}")
        if self._region is None:
            inside = np.ones(X.shape[:-1], dtype=bool)
        else:
            inside = np.all((X >= self._region[0]) & (X <= self._region[1]), axis=-1)
        return bool(inside) if X.ndim == 1 else inside

    def __repr__(self) -> str:
        return (f"TSModel(r={self.r}, n={self.n}, m={self.m}, "
                f"membership={'yes' if self.has_membership else 'no'}, "
                f"gradient={'yes' if self.has_gradient else 'no'}"
                + (", region=yes)" if self._region is not None else ")"))

    # -- blending -----------------------------------------------------------------
    def weights(self, h: ArrayLike, name: str = "h") -> np.ndarray:
        """Check one weight per rule (memberships ``h`` or derivatives ``hdot``).

        Parameters
        ----------
        h : (r,) array_like
            The weights.
        name : str, optional
            The argument's name in the error message.

        Returns
        -------
        (r,) ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> examples.stabilization_example(0.0, 1.0).weights([0.5, 0.5])
        array([0.5, 0.5])
        """
        h = real_array(name, h)
        if h.shape != (self.r,):
            raise ValueError(f"{name} must have shape ({self.r},) (one weight per rule), "
                             f"got shape {h.shape}")
        return h

    def A_of(self, h: ArrayLike) -> np.ndarray:
        """Blend the state matrices: ``A(h) = sum_i h_i A_i``.

        Parameters
        ----------
        h : (r,) array_like
            Weights, normally membership grades on the unit simplex.

        Returns
        -------
        (n, n) ndarray
        """
        return _combine(self.weights(h), self._A)

    def B_of(self, h: ArrayLike) -> np.ndarray:
        """Blend the input matrices: ``B(h) = sum_i h_i B_i``.

        Parameters
        ----------
        h : (r,) array_like

        Returns
        -------
        (n, m) ndarray
        """
        return _combine(self.weights(h), self._B)

    # -- state-dependent quantities -----------------------------------------------
    def state(self, x: ArrayLike) -> np.ndarray:
        """Check a state vector of this model.

        Parameters
        ----------
        x : (n,) array_like

        Returns
        -------
        (n,) ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> examples.doa_example().model.state([1, 0])
        array([1., 0.])
        """
        x = real_array("x", x)
        if x.shape != (self.n,):
            raise ValueError(f"x must have shape ({self.n},), got shape {x.shape}")
        return x

    def memberships(self, x: ArrayLike) -> np.ndarray:
        """Membership grades ``h(x)``, checked to lie on the unit simplex.

        Parameters
        ----------
        x : (n,) array_like

        Returns
        -------
        (r,) ndarray

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.doa_example().model  # h_1 = (1 + sin x_1) / 2
        >>> np.round(model.memberships([np.pi / 2, 0.0]), 3)
        array([1., 0.])
        """
        if self._membership is None:
            raise ValueError("this TSModel has no membership functions; pass "
                             "membership= to TSModel to evaluate h(x)")
        x = self.state(x)
        try:
            h = np.asarray(self._membership(x), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"membership(x) did not return numbers: {exc}") from None
        if h.shape != (self.r,):
            raise ValueError(f"membership(x) must return {self.r} values (one per rule), "
                             f"got shape {h.shape} at x = {x}")
        if not np.all(np.isfinite(h)):
            raise ValueError(f"membership(x) returned NaN or inf at x = {x}")
        if np.any(h < -_SUM_TOL) or abs(h.sum() - 1.0) > _SUM_TOL:
            where = ""
            if self._region is not None and not self.in_region(x):
                where = (f"; x lies outside the model's region {self._region[0]} <= x <= "
                         f"{self._region[1]}, where it is not valid")
            raise ValueError(f"membership(x) must return non-negative values summing to one; "
                             f"got {h} (sum {h.sum():.6g}) at x = {x}{where}")
        return h

    def memberships_many(self, X: ArrayLike) -> np.ndarray:
        """Membership grades at many states at once.

        The membership function is first tried on the whole ``(n, N)`` array (most are
        written with numpy and broadcast); that answer is accepted only if it has shape
        ``(r, N)`` and matches the pointwise, validated :meth:`memberships` at three
        rows. Otherwise the states are evaluated one by one.

        Parameters
        ----------
        X : (N, n) array_like
            States, one per row.

        Returns
        -------
        (N, r) ndarray

        Examples
        --------
        >>> import numpy as np
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.doa_example().model
        >>> np.round(model.memberships_many([[np.pi / 2, 0.0], [0.0, 0.0]]), 3)
        array([[1. , 0. ],
               [0.5, 0.5]])
        """
        X = real_array("X", X)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (N, {self.n}), got shape {X.shape}")
        if self._membership is None:
            raise ValueError("this TSModel has no membership functions; pass "
                             "membership= to TSModel to evaluate h(x)")
        return _many(self._membership, self.memberships, X, (self.r,), self._broadcasts,
                     "membership")

    def gradients(self, x: ArrayLike) -> np.ndarray:
        """Gradients of the membership functions at ``x``.

        Parameters
        ----------
        x : (n,) array_like

        Returns
        -------
        (r, n) ndarray
            Row ``v`` is ``grad h_v(x)``.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.doa_example().model
        >>> model.gradients([0.0, 0.0])
        array([[ 0.5,  0. ],
               [-0.5,  0. ]])
        """
        if self._gradient is None:
            raise ValueError("this TSModel has no membership gradients; pass gradient= "
                             "to TSModel")
        x = self.state(x)
        try:
            g = np.asarray(self._gradient(x), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"gradient(x) did not return numbers: {exc}") from None
        if g.shape != (self.r, self.n):
            raise ValueError(f"gradient(x) must return shape ({self.r}, {self.n}), got "
                             f"shape {g.shape} at x = {x}")
        if not np.all(np.isfinite(g)):
            raise ValueError(f"gradient(x) returned NaN or inf at x = {x}")
        return g

    def gradients_many(self, X: ArrayLike) -> np.ndarray:
        """Gradients of the membership functions at many states at once.

        Like :meth:`memberships_many`: the gradient function is first tried on the whole
        ``(n, N)`` array, expecting shape ``(r, n, N)``; that answer is accepted only if
        it matches the pointwise, validated :meth:`gradients` at three rows. Otherwise
        the states are evaluated one by one.

        Parameters
        ----------
        X : (N, n) array_like
            States, one per row.

        Returns
        -------
        (N, r, n) ndarray
            ``[k, v]`` is ``grad h_v`` at ``X[k]``.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.doa_example().model
        >>> model.gradients_many([[0.0, 0.0], [0.0, 1.0]]).shape
        (2, 2, 2)
        """
        X = real_array("X", X)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (N, {self.n}), got shape {X.shape}")
        if self._gradient is None:
            raise ValueError("this TSModel has no membership gradients; pass gradient= "
                             "to TSModel")
        return _many(self._gradient, self.gradients, X, (self.r, self.n), self._broadcasts,
                     "gradient")

    def dynamics(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """Open-loop vector field ``xdot = A(h(x)) x + B(h(x)) u``.

        Parameters
        ----------
        x : (n,) array_like
        u : (m,) array_like

        Returns
        -------
        (n,) ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> from tsfuzzy.paper import examples
        >>> model = examples.doa_example().model  # h = (1/2, 1/2) at x_1 = 0
        >>> model.dynamics([0.0, 1.0], [1.0])
        array([-3. ,  3.5])
        """
        x = self.state(x)
        u = real_array("u", u)
        if u.shape != (self.m,):
            raise ValueError(f"u must have shape ({self.m},), got shape {u.shape}")
        h = self.memberships(x)
        return self.A_of(h) @ x + self.B_of(h) @ u


def check_model(value: Any, name: str = "model") -> TSModel:
    """Return ``value`` if it is a :class:`TSModel`, or raise ``TypeError``.

    Parameters
    ----------
    value : object
        The argument to check.
    name : str, optional
        Its name, used in the error message.

    Returns
    -------
    TSModel

    Raises
    ------
    TypeError
        If ``value`` is not a :class:`TSModel`.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.models.check_model([1.0, 2.0])
    Traceback (most recent call last):
    TypeError: model must be a tsfuzzy.TSModel, got list
    """
    if not isinstance(value, TSModel):
        raise TypeError(f"{name} must be a tsfuzzy.TSModel, got {type(value).__name__}")
    return value


def _many(raw: Callable, pointwise: Callable, X: np.ndarray,
          shape: tuple[int, ...], seen: dict[str, bool], name: str) -> np.ndarray:
    """``(N, *shape)``: ``raw`` tried on the whole ``(n, N)`` array ``X.T`` (answer of
    shape ``(*shape, N)``), accepted only if it matches the validated ``pointwise`` at
    three rows the first time (``seen[name]`` records the outcome; afterwards a finite
    answer of the right shape is taken, as the ensemble's every Runge-Kutta stage asks);
    otherwise ``pointwise`` at every row."""
    N = X.shape[0]
    if seen.get(name) is not False:
        try:
            Y = np.asarray(raw(X.T), dtype=float)
            if Y.shape == (*shape, N) and np.all(np.isfinite(Y)):
                if seen.get(name):
                    return np.moveaxis(Y, -1, 0)
                probe = np.unique(np.array([0, N // 2, N - 1]))
                if all(np.allclose(Y[..., k], pointwise(X[k]), rtol=1e-12, atol=1e-14)
                       for k in probe):
                    seen[name] = N >= 3  # three distinct rows compared
                    return np.moveaxis(Y, -1, 0)
                seen[name] = False
        except Exception:  # noqa: BLE001 - not vectorisable: evaluate point by point
            if not seen.get(name):
                seen[name] = False
    return np.array([pointwise(x) for x in X]).reshape(N, *shape)
