"""Design specifications: decay rate, input and output bounds, gain bounds (chapter 11).

The paper's conditions (and the baselines) are feasibility problems: they prove that
``V`` decreases, nothing more. This module adds the specifications engineers design to,
as extra LMI blocks posed and certified with the stability blocks of a design (the same
bounded form, the same numpy re-evaluation, the same Farkas check). For the quadratic PDC
they are those of Tanaka and Wang (2001, chapter 3); for the fuzzy Lyapunov function
``V = x' P(h) x`` of Theorem 2 (and of the null-sum baseline) they are derived in
chapter 11. With ``T_k = R' P_k R`` and ``P_k^{-1} = R T_k^{-1} R'``:

* **decay rate** ``beta``: ``Vdot <= -2 beta V`` along the TS closed loop. Quadratic:
  ``2 beta X`` is added to every ``N_ii`` (``4 beta X`` to ``N_ij + N_ji``). Fuzzy
  Lyapunov: ``2 beta P(h)`` joins ``P(hdot)`` in Theorem 1's ``Xi``, so after the
  congruence ``2 beta T_i`` is added to the upper-left block of every ``M_{i,j,l}``
  (``2 beta (T_i + T_j)`` to ``M_{i,j,l} + M_{j,i,l}``).
* **initial set** (for the bounds): states ``x0`` with ``x0' X0^{-1} x0 <= 1`` (an
  ellipsoid), or the convex hull of given states (:class:`Hull`), lie in the level set
  ``Omega = {x : V(x) <= 1/s}`` with a new scalar ``s > 0``: ``X >= s X0`` (quadratic),
  ``R + R' - T_k >= s X0`` for every ``k`` (fuzzy Lyapunov: ``P_k^{-1} >= R + R' - T_k``,
  so each ellipse ``x' P_k x <= 1/s`` holds ``X0``, and ``V = sum h_k x' P_k x``); a hull
  point ``x0`` enters as ``X0 = x0 x0'``. ``Omega`` is invariant because ``V`` decreases.
* **input bound** ``||u|| <= u_max`` on ``Omega``: ``[[X, M_j'], [M_j, s u_max^2 I]] >= 0``
  (quadratic); ``[[T_k, W'], [W, s u_max^2 I]] >= 0`` with ``W = S_j + sum_k v^l_k U_k``
  for every rule ``j``, ``k`` and derivative vertex ``v^l`` (fuzzy Lyapunov:
  ``Omega`` lies in the union of the ellipses ``x' P_k x <= 1/s``, and
  ``u = sum_j sum_l h_j lambda_l (K_j + L(v^l)) x`` is a convex combination).
* **output bound** ``||C x|| <= y_max`` on ``Omega``: the same with ``C X`` (quadratic)
  or ``C R`` (fuzzy Lyapunov) in place of the gain.
* **gain bounds** ``||K_j|| <= k_K``, ``||L_k|| <= k_L`` (spectral norm), with a new scalar
  ``g > 0``: ``X >= g I`` and ``||M_j|| <= k_K g`` (quadratic, since ``K_j = M_j X^{-1}``);
  ``R + R' >= 2 g I`` (so ``sigma_min(R) >= g``) and ``||S_j|| <= k_K g``,
  ``||U_k|| <= k_L g`` (fuzzy Lyapunov).

Every block is homogeneous in the decision variables (``s`` and ``g`` scale with them),
so the bounded form's normalisation loses nothing, and every block is strict. The
specification's numbers (``2 beta``, ``u_max^2``, ``X0``, ``C``, ``y_max^2``, ``1/k``)
are parameters of the compiled problem: a search over one of them re-solves one
problem.

**Theorem 3** (``"local"``, ``"local-noL"``): its family eq-theo-suff is Theorem 2's,
so the decay rate and the gain bounds are posed there exactly as above, and they hold
on the estimate ``Omega*(1) = {V <= 1}`` (inside the box), where the local families
prove ``|hdot_v| <= phi_v``. Its blocks are not homogeneous (the corners of eq-omega1,
eq-qii / eq-qij and eq-xiuq fix the scale of ``P``), so an input or output bound adds
the block ``s >= 1``: the level set ``{V <= 1/s}`` then lies inside ``Omega*(1)``, hence
inside the box, and is invariant because ``V`` decreases there; without it the level
set could reach outside the box, where nothing is proved. The bounds then hold from the
given initial set (not from the whole ellipse ``x' H^{-1} x <= 1`` that is maximised).
Theorem 3's log det form has no Farkas check: an impossible specification is
``"undecided"``.

What the fuzzy Lyapunov function loses: its level sets are not ellipses, so the bounds
are asked on the union of the ellipses ``x' P_k x <= 1/s`` (which contains ``Omega``)
for initial states in their intersection (which ``Omega`` contains), through the bound
``P_k^{-1} >= R + R' - T_k``. Every guarantee of a global design holds on the TS model
while ``hdot`` stays in the polytope the design assumed, and on the plant while the
trajectory also stays in the model's region (an output bound with ``C`` selecting a
premise variable can keep ``Omega`` inside it).
"""

from __future__ import annotations

import dataclasses
import inspect
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import methods as _methods
from ._validation import positive_scalar, real_array
from .lmis import BlockLabel, VariableSpec

__all__ = ["KEYWORDS", "SPEC_METHODS", "Hull", "Specs", "level", "parse", "spec_keywords",
           "with_specs"]

#: The methods of the book that take the specifications: the global ones and Theorem
#: 3's (a registered method says so with ``Method.takes_specs``).
SPEC_METHODS: tuple[str, ...] = tuple(name for name, m in _methods.METHODS.items()
                                      if m.takes_specs)

#: The specification keywords of every design, declared once: name -> its documentation
#: (numpydoc, as it appears under Parameters). :func:`spec_keywords` adds them to a
#: design's signature and documentation, and :func:`parse` reads them.
KEYWORDS: dict[str, str] = {
    "decay_rate": """decay_rate : float, optional
        ``beta >= 0``: ``Vdot <= -2 beta V`` along the TS closed loop, so
        ``||x(t)|| <= sqrt(p_max / p_min) exp(-beta t) ||x(0)||`` (``p_max``, ``p_min``
        the extreme eigenvalues over the ``P_k``). On the plant it holds while the
        state stays in the model's region (and, for the fuzzy Lyapunov designs, while
        ``hdot`` stays in the assumed bounds).""",
    "input_bound": """input_bound : (u_max, X0), optional
        ``||u(t)|| <= u_max`` for every ``t >= 0`` from every initial state of the set
        ``X0``: an ``(n, n)`` positive definite matrix (the ellipsoid
        ``x' X0^{-1} x <= 1``) or a :class:`tsfuzzy.specs.Hull` of states. The bound is
        proved on the invariant level set ``Omega = {V <= 1/s}`` that holds the set
        (``tsfuzzy.specs.level``); for the fuzzy Lyapunov designs on the union of the
        ellipses ``x' P_k x <= 1/s`` for initial states in their intersection (see
        :mod:`tsfuzzy.specs`). The same conditions of validity as ``decay_rate``.""",
    "output_bound": """output_bound : (C, y_max) or (C, y_max, X0), optional
        ``||C x(t)|| <= y_max`` on the same level set (``C`` of shape ``(q, n)``), or,
        with ``y_max`` a vector of ``q`` numbers, ``|(C x(t))_i| <= y_max_i`` for each
        output (``C = I`` and ``y_max = xbar`` keep ``Omega`` in the box
        ``|x_k| <= xbar_k``); with ``C`` selecting the premise variables it keeps
        ``Omega`` inside the model's region. Without ``X0`` the initial set of
        ``input_bound`` is used.""",
    "gain_bound": """gain_bound : float or (k_K, k_L), optional
        Spectral-norm bounds ``||K_j|| <= k_K`` (and ``||L_k|| <= k_L`` for the law with
        ``L``; one number bounds both), through ``||K_j|| <= ||M_j|| ||X^{-1}||``
        (quadratic) or ``||S_j|| ||R^{-1}||`` (fuzzy Lyapunov): sufficient, not exact.
        Every specification is posed as LMI blocks of the same family as the stability
        blocks and certified with them; an impossible one gives an ``"infeasible"``
        or ``"undecided"`` verdict, never an exception.""",
}

#: Where :func:`spec_keywords` puts the keywords' documentation in a docstring.
DOC_PLACEHOLDER = "    specification keywords\n"


def spec_keywords(func: Callable) -> Callable:
    """Give a design the specification keywords of :data:`KEYWORDS`, declared once.

    The design is written with ``**specifications`` last and passes them to
    :func:`parse` (which refuses an unknown keyword with a ``TypeError``); this
    decorator shows them in its signature, keyword-only with default None, and puts
    their documentation where its docstring says ``specification keywords``.

    Parameters
    ----------
    func : callable
        A design ``func(model, *, ..., **specifications)``.

    Returns
    -------
    callable
        ``func`` itself, with ``__signature__`` and ``__doc__`` set.

    Examples
    --------
    >>> import inspect
    >>> import tsfuzzy as tsf
    >>> list(inspect.signature(tsf.design_quadratic).parameters)[-4:]
    ['decay_rate', 'input_bound', 'output_bound', 'gain_bound']
    """
    sig = inspect.signature(func)
    params = list(sig.parameters.values())
    if not params or params[-1].kind is not inspect.Parameter.VAR_KEYWORD:
        raise TypeError(f"{func.__name__} must take **specifications last")
    params = params[:-1] + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY,
                                              default=None) for name in KEYWORDS]
    func.__signature__ = sig.replace(parameters=params)
    if func.__doc__ and DOC_PLACEHOLDER in func.__doc__:
        func.__doc__ = func.__doc__.replace(
            DOC_PLACEHOLDER, "    " + "\n    ".join(KEYWORDS.values()) + "\n")
    return func


@dataclass(frozen=True, eq=False)
class Hull:
    """The convex hull of given initial states, for ``input_bound=(u_max, Hull(points))``.

    Attributes
    ----------
    points : (q, n) ndarray
        The states; each enters the design as ``X0 = x0 x0'`` (a degenerate ellipsoid).
        The blocks put every point in the ellipse ``x' P x <= 1/s`` (quadratic) or in
        every ellipse ``x' P_k x <= 1/s`` (fuzzy Lyapunov), a convex set symmetric about
        0 that ``Omega`` contains: so the hull of the points and of their mirror images
        ``-x0`` lies in ``Omega``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> tsf.specs.Hull([[1.4, 0.0]]).points.shape
    (1, 2)
    >>> tsf.specs.Hull.box([1.0, 2.0]).points   # the box |x_1| <= 1, |x_2| <= 2
    array([[ 1.,  2.],
           [ 1., -2.]])
    """

    points: np.ndarray

    @classmethod
    def box(cls, lo: ArrayLike, hi: ArrayLike | None = None) -> Hull:
        """The box of initial states ``lo <= x <= hi``, or ``|x_k| <= lo_k``, as a hull.

        The hull of a box's corners is the box. For the symmetric box ``|x_k| <= xbar_k``
        the ``2^(n-1)`` corners with a positive first coordinate suffice (the hull
        holds every point's mirror image ``-x0``); a box ``[lo, hi]`` gives all ``2^n``.

        Parameters
        ----------
        lo : (n,) array_like
            Half-widths ``xbar > 0`` (with ``hi`` omitted), or the lower corner.
        hi : (n,) array_like, optional
            The upper corner (``lo < hi`` in every coordinate).

        Returns
        -------
        Hull

        Raises
        ------
        ValueError
            Half-widths that are not > 0, corners with ``lo >= hi``, or more than 16
            states (65536 corners).

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> tsf.specs.Hull.box([1.0, 1.0, 0.5, 1.0]).points.shape   # ball and beam
        (8, 4)
        >>> tsf.specs.Hull.box([0.0, -1.0], [1.0, 1.0]).points.shape
        (4, 2)
        """
        lo = real_array("lo", lo)
        if lo.ndim != 1 or lo.size == 0 or lo.size > 16:
            raise ValueError(f"lo must be a vector of 1 to 16 coordinates, got shape "
                             f"{lo.shape}")
        n = lo.size
        if hi is None:
            if not np.all(lo > 0):
                raise ValueError(f"the half-widths of the box must be > 0, got {lo}")
            signs = np.array(list(itertools.product((1.0, -1.0), repeat=n - 1)))
            signs = np.hstack([np.ones((len(signs), 1)), signs]) if n > 1 else np.ones((1, 1))
            return cls(signs * lo)
        hi = real_array("hi", hi)
        if hi.shape != lo.shape:
            raise ValueError(f"hi must have the shape of lo {lo.shape}, got {hi.shape}")
        if not np.all(lo < hi):
            raise ValueError(f"the box needs lo < hi in every coordinate, got lo = {lo}, "
                             f"hi = {hi}")
        pick = np.array(list(itertools.product((0, 1), repeat=n)), dtype=bool)
        return cls(np.where(pick, hi, lo))

    def __post_init__(self) -> None:
        pts = real_array("Hull points", self.points)
        if pts.ndim == 1:
            pts = pts[None, :]
        if pts.ndim != 2 or pts.shape[0] == 0 or not np.any(pts):
            raise ValueError(f"Hull points must be a (q, n) array of states, not all zero; "
                             f"got shape {pts.shape}")
        object.__setattr__(self, "points", pts)


@dataclass(frozen=True, eq=False)
class Specs:
    """The specifications of one design, validated (from :func:`parse`).

    Attributes
    ----------
    decay_rate : float or None
        ``beta >= 0`` of ``Vdot <= -2 beta V`` (None: not asked).
    u_max : float or None
        Bound on ``||u||`` on the invariant level set ``Omega``.
    C : (q, n) ndarray or None
        Output matrix of the output bound.
    y_max : float, (q,) ndarray or None
        Bound on ``||C x||`` on ``Omega`` (a number), or on each output,
        ``|(C x)_i| <= y_max_i`` (a vector).
    initial : tuple of (n, n) ndarray
        The matrices ``X0`` of the initial set (one ellipsoid, or ``x0 x0'`` per hull
        point); empty without input or output bound.
    gain_K, gain_L : float or None
        Bounds on the spectral norms ``||K_j||`` and ``||L_k||``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> s = tsf.specs.parse(model, decay_rate=0.5, input_bound=(10.0, np.eye(2)))
    >>> s.decay_rate, s.u_max, len(s.initial), s.gain_K
    (0.5, 10.0, 1, None)
    """

    decay_rate: float | None = None
    u_max: float | None = None
    C: np.ndarray | None = None
    y_max: float | np.ndarray | None = None
    initial: tuple = ()
    gain_K: float | None = None
    gain_L: float | None = None

    @property
    def bounds(self) -> bool:
        """Whether an input or output bound is asked (then ``s`` exists)."""
        return self.u_max is not None or self.y_max is not None

    @property
    def gains(self) -> bool:
        """Whether a gain bound is asked (then ``g`` exists)."""
        return self.gain_K is not None or self.gain_L is not None

    def data(self) -> dict:
        """The specification's numbers as model data (parameters of the compiled problem)."""
        out: dict = {}
        if self.decay_rate is not None:
            out["beta2"] = 2.0 * self.decay_rate
        if self.bounds:
            out["X0"] = list(self.initial)
        if self.u_max is not None:
            out["u2"] = self.u_max ** 2
        if self.y_max is not None:
            out["C"] = self.C
            out["y2"] = self.y_max ** 2
        if self.gain_K is not None:
            out["kK_inv"] = 1.0 / self.gain_K
        if self.gain_L is not None:
            out["kL_inv"] = 1.0 / self.gain_L
        return out

    def structure(self) -> tuple:
        """What the compiled problem's shape depends on (part of its cache key)."""
        q = None if self.C is None else self.C.shape[0]
        per_output = self.y_max is not None and np.ndim(self.y_max) == 1
        return ("specs", self.decay_rate is not None, self.u_max is not None, q, per_output,
                len(self.initial), self.gain_K is not None, self.gain_L is not None)


def _initial_set(name: str, value: Any, n: int) -> tuple:
    """``X0`` (n, n) positive definite, or a :class:`Hull`, as a tuple of matrices."""
    if isinstance(value, Hull):
        if value.points.shape[1] != n:
            raise ValueError(f"{name}: Hull points must have {n} columns, got shape "
                             f"{value.points.shape}")
        return tuple(np.outer(p, p) for p in value.points)
    X0 = real_array(name, value)
    if X0.shape != (n, n):
        raise ValueError(f"{name} must be an ({n}, {n}) positive definite matrix (the "
                         f"ellipsoid x' X0^-1 x <= 1) or a tsfuzzy.specs.Hull, got shape "
                         f"{X0.shape}")
    if not np.allclose(X0, X0.T, rtol=0, atol=1e-12 * max(1.0, np.abs(X0).max())):
        raise ValueError(f"{name} must be symmetric")
    X0 = 0.5 * (X0 + X0.T)
    try:
        np.linalg.cholesky(X0)
    except np.linalg.LinAlgError:
        raise ValueError(f"{name} must be positive definite (for states on a segment or "
                         f"a polygon give tsfuzzy.specs.Hull(points))") from None
    return (X0,)


def _pair(name: str, value: Any, length: int) -> tuple:
    if not isinstance(value, (tuple, list)) or len(value) != length:
        raise ValueError(f"{name} must be a tuple of {length} items, got {value!r}")
    return tuple(value)


def parse(model: Any, *, derivative_gain: bool = False, **specifications: Any
          ) -> Specs | None:
    """Validate the specification keywords of a design.

    Parameters
    ----------
    model : TSModel
        Gives ``n`` (for ``X0`` and ``C``).
    decay_rate : float, optional
        ``beta >= 0``.
    input_bound : (u_max, X0), optional
        ``u_max > 0`` and ``X0``, an ``(n, n)`` positive definite matrix (initial states
        ``x' X0^{-1} x <= 1``) or a :class:`Hull` of initial states.
    output_bound : (C, y_max) or (C, y_max, X0), optional
        ``C`` of shape ``(q, n)``, ``y_max > 0``; without ``X0`` the initial set of
        ``input_bound`` is used (one of them must give it).
    gain_bound : float or (k_K, k_L), optional
        ``||K_j|| <= k_K`` (and ``||L_k|| <= k_L``; ``k_L`` may be None). A single
        number bounds both when the law has the derivative gain.
    derivative_gain : bool, optional
        Whether the law has ``L`` (a ``k_L`` is refused otherwise).
    **specifications
        The keywords of :data:`KEYWORDS` (any other raises ``TypeError``).

    Returns
    -------
    Specs or None
        None when nothing is asked.

    Raises
    ------
    ValueError
        A negative ``decay_rate``, ``u_max <= 0``, ``y_max <= 0``, an ``X0`` that is not
        positive definite, a ``C`` of the wrong shape, a bound ``<= 0``, naming the
        argument.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> tsf.specs.parse(model, decay_rate=-1.0)
    Traceback (most recent call last):
        ...
    ValueError: decay_rate must be a finite number >= 0, got -1.0
    >>> tsf.specs.parse(model) is None
    True
    """
    unknown = sorted(set(specifications) - set(KEYWORDS))
    if unknown:
        raise TypeError(f"unexpected keyword argument(s) {unknown}; the specification "
                        f"keywords are {list(KEYWORDS)}")
    decay_rate, input_bound, output_bound, gain_bound = (
        specifications.get(name) for name in KEYWORDS)
    n = model.n
    if all(v is None for v in (decay_rate, input_bound, output_bound, gain_bound)):
        return None
    beta = None
    if decay_rate is not None:
        arr = real_array("decay_rate", decay_rate)
        if arr.shape != () or not float(arr) >= 0:
            raise ValueError(f"decay_rate must be a finite number >= 0, got {decay_rate}")
        beta = float(arr)
    initial: tuple = ()
    u_max = C = y_max = None
    if input_bound is not None:
        u, X0 = _pair("input_bound", input_bound, 2)
        u_max = positive_scalar("input_bound u_max", u)
        initial += _initial_set("input_bound X0", X0, n)
    if output_bound is not None:
        if not isinstance(output_bound, (tuple, list)) or len(output_bound) not in (2, 3):
            raise ValueError(f"output_bound must be (C, y_max) or (C, y_max, X0), got "
                             f"{output_bound!r}")
        C = real_array("output_bound C", output_bound[0])
        if C.ndim == 1:
            C = C[None, :]
        if C.ndim != 2 or C.shape[1] != n or C.shape[0] == 0:
            raise ValueError(f"output_bound C must have shape (q, {n}), got shape "
                             f"{np.shape(output_bound[0])}")
        y_arr = real_array("output_bound y_max", output_bound[1])
        if y_arr.ndim == 0:
            y_max = positive_scalar("output_bound y_max", output_bound[1])
        elif y_arr.shape == (C.shape[0],) and np.all(y_arr > 0):
            y_max = y_arr.copy()
        else:
            raise ValueError(f"output_bound y_max must be a number > 0 (a bound on ||C x||)"
                             f" or {C.shape[0]} numbers > 0 (|(C x)_i| <= y_max_i), got "
                             f"{output_bound[1]!r}")
        if len(output_bound) == 3:
            initial += _initial_set("output_bound X0", output_bound[2], n)
        elif not initial:
            raise ValueError("output_bound needs an initial set: give (C, y_max, X0) or "
                             "input_bound=(u_max, X0)")
    gK = gL = None
    if gain_bound is not None:
        if isinstance(gain_bound, (tuple, list)):
            a, b = _pair("gain_bound", gain_bound, 2)
            gK = None if a is None else positive_scalar("gain_bound k_K", a)
            gL = None if b is None else positive_scalar("gain_bound k_L", b)
            if gK is None and gL is None:
                raise ValueError("gain_bound: give k_K, k_L or both")
        else:
            gK = positive_scalar("gain_bound", gain_bound)
            gL = gK if derivative_gain else None
        if gL is not None and not derivative_gain:
            raise ValueError("gain_bound k_L: this law has no derivative gain L")
    return Specs(beta, u_max, C, y_max, initial, gK, gL)


def level(design: Any) -> float:
    """The level ``1/s`` of the invariant set ``Omega = {x : V(x) <= 1/s}`` of a design
    with an input or output bound (``V = x' P(h) x`` with the design's ``P``).

    Parameters
    ----------
    design : Design
        Feasible, with ``specs`` holding an input or output bound.

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0),
    ...                          input_bound=(100.0, 0.01 * np.eye(2)))
    >>> d.feasible, bool(tsf.specs.level(d) > 0)
    (True, True)
    """
    specs = getattr(design, "specs", None)
    if specs is None or not specs.bounds:
        raise ValueError("design has no input or output bound (no level set)")
    if not design.feasible:
        raise ValueError(f"design is not feasible (verdict {design.verdict!r})")
    return 1.0 / float(np.asarray(design.variables["s"]).reshape(-1)[0])


# -- the blocks --------------------------------------------------------------------------

def _lab(text: str, indices: tuple = ()) -> BlockLabel:
    return BlockLabel("spec", indices, text)


def _times_eye(s: Any, k: int) -> Any:
    """``s I_k`` for a (1, 1) matrix ``s`` (constant products only: any block algebra)."""
    if k == 1:
        return s
    E = np.eye(k)
    out = E[:, [0]] @ s @ E[[0], :]
    for i in range(1, k):
        out = out + E[:, [i]] @ s @ E[[i], :]
    return out


def _decay(blocks: list, V: dict, beta2: Any, flf: bool, n: int, bmat: Callable) -> list:
    """The stability blocks with ``2 beta X`` (or ``2 beta T_i``) added, by label."""
    out = []
    Z = np.zeros((n, n))
    for lab, G in blocks:
        if lab.family == "N":  # quadratic: N_ii + 2 beta X, N_ij + N_ji + 4 beta X
            i, j = lab.indices[:2]
            add = beta2 * V["X"] if i == j else 2.0 * (beta2 * V["X"])
            G = G + add
        elif lab.family == "M" and flf:
            i, j = lab.indices[:2]
            T = V["T"][i] if i == j else V["T"][i] + V["T"][j]
            G = G + bmat([[beta2 * T, Z], [Z, Z]])
        out.append((lab, G))
    return out


def _spec_blocks(V: dict, data: dict, bmat: Callable, specs: Specs, flf: bool,
                 r: int, n: int, m: int) -> list:
    """The blocks of the input, output and gain bounds (each ``< 0``)."""
    out: list = []
    if specs.bounds:
        sI = _times_eye(V["s"], n)
        for p, X0 in enumerate(data["X0"]):
            if flf:
                for k in range(r):
                    W = V["R"] + V["R"].T - V["T"][k]
                    out.append((_lab(f"init[{p},{k}]", (p, k)), -(W - X0 @ sI)))
            else:
                out.append((_lab(f"init[{p}]", (p,)), -(V["X"] - X0 @ sI)))
    if specs.u_max is not None:
        sI = _times_eye(V["s"], m)
        U = V.get("U")
        if flf and U is not None:
            verts = np.asarray(data["vertices"], dtype=float)
            # the vertex values: parameters of the global designs, constants of Theorem 3
            wv = data["weights"]["v"] if data.get("weights") is not None else verts
        else:
            verts, wv = np.zeros((1, r)), None
        for j in range(r):
            for ell, v in enumerate(verts):
                W = V["S"][j] if flf else V["M"][j]
                if wv is not None:
                    for k in range(r):
                        if v[k] != 0.0:
                            W = W + wv[ell][k] * U[k]
                for k in range(r) if flf else range(1):
                    top = V["T"][k] if flf else V["X"]
                    text = (f"input[{j},{k},v{ell}]" if flf and wv is not None else
                            f"input[{j},{k}]" if flf else f"input[{j}]")
                    out.append((_lab(text, (j, k, ell)),
                                -bmat([[top, W.T], [W, data["u2"] * sI]])))
    if specs.y_max is not None and np.ndim(specs.y_max) == 1:  # |(C x)_i| <= y_max_i
        for i in range(specs.y_max.shape[0]):
            sI = data["y2"][i] * V["s"]
            CR = data["C"][i:i + 1] @ (V["R"] if flf else V["X"])
            for k in range(r) if flf else range(1):
                top = V["T"][k] if flf else V["X"]
                out.append((_lab(f"output[{i},{k}]" if flf else f"output[{i}]", (i, k)),
                            -bmat([[top, CR.T], [CR, sI]])))
    elif specs.y_max is not None:
        sI = data["y2"] * _times_eye(V["s"], data["C"].shape[0])
        CR = data["C"] @ (V["R"] if flf else V["X"])
        for k in range(r) if flf else range(1):
            top = V["T"][k] if flf else V["X"]
            out.append((_lab(f"output[{k}]" if flf else "output", (k,)),
                        -bmat([[top, CR.T], [CR, sI]])))
    if specs.gains:
        gn = _times_eye(V["g"], n)
        gm = _times_eye(V["g"], m)
        if flf:
            out.append((_lab("gain:R+R'>=2gI"), -(V["R"] + V["R"].T - 2.0 * gn)))
        else:
            out.append((_lab("gain:X>=gI"), -(V["X"] - gn)))
        pairs = []
        if specs.gain_K is not None:
            pairs += [(f"gain:K[{j}]", data["kK_inv"] * (V["S"][j] if flf else V["M"][j]))
                      for j in range(r)]
        if specs.gain_L is not None:
            pairs += [(f"gain:L[{k}]", data["kL_inv"] * V["U"][k]) for k in range(r)]
        for text, W in pairs:
            out.append((_lab(text), -bmat([[gn, W.T], [W, gm]])))
    return out


def with_specs(method: _methods.Method, specs: Specs | None) -> _methods.Method:
    """The method with the specification's variables and blocks added to its own.

    The new blocks join the method's (single, strict) family, so every certificate of
    the package decides them with the stability blocks (for Theorem 3: eq-theo-suff,
    posed ``<= -eps I`` and certified ``< 0`` with it).

    Parameters
    ----------
    method : Method
        One of :data:`tsfuzzy.specs.SPEC_METHODS`: ``"quadratic"``, ``"nullsum"``,
        ``"global-noL"``, ``"global"``, or Theorem 3's ``"local"``, ``"local-noL"``
        (whose input and output bounds add the block ``s >= 1``).
    specs : Specs or None
        None returns ``method`` itself.

    Returns
    -------
    Method

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> m = tsf.specs.with_specs(tsf.methods.get("quadratic"),
    ...                          tsf.specs.parse(model, gain_bound=50.0))
    >>> [s.name for s in m.variables(2, 2, 1)]
    ['X', 'M', 'M', 'g']
    """
    if specs is None:
        return method
    if not method.takes_specs:
        raise ValueError(f"specifications apply to the methods that take them "
                         f"({SPEC_METHODS} of the book's), not {method.name!r}")
    flf = method.bound != "none"  # a fuzzy Lyapunov function (T, R, S, U), else X, M
    family = method.strict[0]
    base_vars, base_blocks = method.variables, method.blocks

    def variables(r: int, n: int, m: int) -> list:
        out = list(base_vars(r, n, m))
        if specs.bounds:
            out.append(VariableSpec("s", None, (1, 1), True))
        if specs.gains:
            out.append(VariableSpec("g", None, (1, 1), True))
        return out

    def blocks(V: dict, data: dict, bmat: Callable) -> dict:
        fams = base_blocks(V, data, bmat)
        own = fams[family]
        r, n = len(data["A"]), data["A"][0].shape[0]
        m = data["B"][0].shape[1]
        if specs.decay_rate is not None:
            own = _decay(own, V, data["beta2"], flf, n, bmat)
        own = own + _spec_blocks(V, data, bmat, specs, flf, r, n, m)
        if method.local and specs.bounds:  # {V <= 1/s} inside Omega*(1) = {V <= 1}
            own.append((_lab("level:s>=1"), -(V["s"] - np.eye(1))))
        return {**fams, family: own}

    # the specification's numbers are parameters of the bounded form (a search over one
    # re-solves one problem); in the log det form every datum is a constant
    parameters = method.parameters + (tuple(specs.data()) if method.objective == "bounded"
                                      else ())
    return dataclasses.replace(method, variables=variables, blocks=blocks,
                               parameters=parameters)
