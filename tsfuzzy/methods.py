"""The registry of design methods: one entry per condition of the book.

Each :class:`Method` says, for one condition, which decision variables it has
(:mod:`tsfuzzy.lmis`), which LMI blocks it poses (grouped in families; chapter 4's
eq-theo-suff for Theorem 2, chapter 5's eq-theo-suff, eq-omega1, eq-qii / eq-qij, eq-xiuq
and eq-lyapqf for Theorem 3), how the gains are recovered from the variables (the change
of variables of eq-thm1-change-vars) and how the book names it. The backend, the
designs, the certificates, the regions and searches, the plots and the chapters all read
the method names and labels from here; nothing else spells them.

The conditions of the stabilization regions (:data:`REGION_METHODS`, from the most to the
least conservative) are ``"quadratic"``, ``"nullsum"``, ``"global-noL"`` and ``"global"``;
the local designs of Theorem 3 are ``"local"`` and ``"local-noL"``. ``"quadratic-region"``
is the quadratic PDC posed to maximise the region of attraction its level set gives on a
plant's box (the textbook's largest invariant ellipsoid inside the region, in the log det
form); that region is proven on the plant only where the model's premise bounds
(interval arithmetic) and its identity with the plant (SymPy) are proven
(:func:`tsfuzzy.attraction.region_of_attraction` lists what each rests on).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import lmis

__all__ = ["BOOK_METHODS", "METHODS", "QUADRATIC_REGION_FAMILIES", "REGION_METHODS",
           "SCALED_FAMILIES", "THEOREM3_FAMILIES", "Method", "get", "label", "model_data",
           "recover_flf", "recover_quadratic", "register", "unregister"]


def model_data(model: Any, alpha: float | None) -> dict:
    """The model data every condition reads: ``A``, ``B``, ``alpha A``, ``alpha B``, ``alpha``.

    Parameters
    ----------
    model : TSModel
        ``model.A`` of shape ``(r, n, n)`` and ``model.B`` of shape ``(r, n, m)``.
    alpha : float or None
        The scalar of Theorem 1 (None: 0, for the quadratic design).

    Returns
    -------
    dict
        ``"A"``, ``"B"``, ``"aA"``, ``"aB"``: lists of ``r`` arrays; ``"alpha"``: float.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> data = tsf.methods.model_data(examples.stabilization_example(0.0, 1.0), 0.5)
    >>> sorted(data), len(data["aA"]), data["alpha"]
    (['A', 'B', 'aA', 'aB', 'alpha'], 2, 0.5)
    """
    a = 0.0 if alpha is None else float(alpha)
    return {"A": list(model.A), "B": list(model.B), "aA": [a * x for x in model.A],
            "aB": [a * x for x in model.B], "alpha": a}


def recover_quadratic(V: dict, r: int, n: int, m: int) -> tuple[np.ndarray, ...]:
    """``K_j = M_j X^{-1}``, ``L = 0`` and ``P_k = X^{-1}`` from the quadratic variables.

    Parameters
    ----------
    V : dict
        ``"X"`` (n, n) and ``"M"`` (r, m, n) numpy arrays.
    r, n, m : int
        Numbers of rules, states and inputs.

    Returns
    -------
    (K, L, P) : (r, m, n), (r, m, n), (r, n, n) ndarrays

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``X`` is singular.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> V = {"X": 2 * np.eye(2), "M": np.ones((2, 1, 2))}
    >>> K, L, P = tsf.methods.recover_quadratic(V, 2, 2, 1)
    >>> K[0], float(P[1][0, 0]), bool((L == 0).all())
    (array([[0.5, 0.5]]), 0.5, True)
    """
    Xinv = np.linalg.inv(V["X"])
    K = np.asarray(V["M"], dtype=float).reshape(r, m, n) @ Xinv
    return K, np.zeros((r, m, n)), np.repeat(Xinv[None], r, axis=0)


def recover_flf(V: dict, r: int, n: int, m: int) -> tuple[np.ndarray, ...]:
    """``K_j = S_j R^{-1}``, ``L_k = U_k R^{-1}``, ``P_k = R^{-T} T_k R^{-1}`` (eq-thm1-change-vars).

    Parameters
    ----------
    V : dict
        ``"T"`` (r, n, n), ``"R"`` (n, n), ``"S"`` (r, m, n) and optionally ``"U"``
        (r, m, n) numpy arrays (``L = 0`` without ``"U"``).
    r, n, m : int
        Numbers of rules, states and inputs.

    Returns
    -------
    (K, L, P) : (r, m, n), (r, m, n), (r, n, n) ndarrays
        ``P`` symmetrised.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``R`` is singular.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> V = {"T": np.stack([np.eye(2)] * 2), "R": 2 * np.eye(2), "S": np.ones((2, 1, 2))}
    >>> K, L, P = tsf.methods.recover_flf(V, 2, 2, 1)
    >>> K[0], float(P[0][0, 0]), bool((L == 0).all())
    (array([[0.5, 0.5]]), 0.25, True)
    """
    Rinv = np.linalg.inv(V["R"])
    K = np.asarray(V["S"], dtype=float).reshape(r, m, n) @ Rinv
    L = (np.asarray(V["U"], dtype=float).reshape(r, m, n) @ Rinv if "U" in V
         else np.zeros((r, m, n)))
    P = Rinv.T @ np.asarray(V["T"], dtype=float).reshape(r, n, n) @ Rinv
    return K, L, 0.5 * (P + np.transpose(P, (0, 2, 1)))


@dataclass(frozen=True)
class Method:
    """One condition: its variables, blocks, recovery and names.

    Attributes
    ----------
    name : str
        The method's name, as in :attr:`tsfuzzy.Design.method`.
    label : str
        Plain-text name for tables and printed lines (e.g. ``"Theorem 2"``).
    legend : str
        Legend label of the figures (may hold matplotlib math).
    variables : callable
        ``variables(r, n, m) -> list of VariableSpec``.
    blocks : callable
        ``blocks(V, data, bmat) -> dict of family to list of (BlockLabel, matrix)``;
        ``data`` holds ``"A"``, ``"B"``, ``"aA"``, ``"aB"`` (lists of r matrices; ``aA`` is
        ``alpha A_i``) and whatever the condition needs of ``"alpha"``, ``"phi"``,
        ``"vertices"``, ``"mu"``, ``"xbar"``, ``"zeta"`` (and optionally ``"weights"``, the
        :func:`tsfuzzy.lmis.vertex_products` of the vertices).
    strict : tuple of str
        The families posed and certified strictly (``< 0``); the others are ``<= 0``.
    recover : callable
        ``recover(V, r, n, m) -> (K, L, P)`` (raises ``LinAlgError`` if singular).
    uses_alpha : bool
        Whether the condition has Theorem 1's scalar ``alpha``.
    bound : {"none", "nullsum", "vertices"}
        How ``hdot`` enters: not at all, through the null-sum bound ``phi``, or at the
        vertices of the exact polytope (eq-exact-poly).
    derivative_gain : bool
        Whether the law has the derivative gain ``L(hdot)``.
    local : bool
        A local design of Theorem 3 (box, gradient vertices, ``log det H``).
    inputs : tuple of str
        The entries of ``data`` the blocks read beyond the model data (``"A"``,
        ``"B"``, ``"aA"``, ``"aB"``, ``"alpha"``): a design or a check of another
        solver's answer must give each of them.
    parameters : tuple of str
        The entries of ``data`` posed as ``cvxpy.Parameter`` in the bounded form (one
        compiled problem serves every value of them); every other entry is a constant
        of the compiled problem and must be fixed by :attr:`structure`.
    structure : callable
        ``structure(data) -> tuple``: what of the constant data fixes the compiled
        problem (part of its cache key), e.g. the number of derivative vertices and
        their zero pattern. Default: nothing.
    pattern_only : tuple of str
        Constant entries that the blocks read only through their zero pattern (their
        values enter through a parameter, as ``vertices`` through ``weights``).
    objective : {"bounded", "logdet"}
        The form the condition is solved in: the bounded feasibility form (minimise
        ``t``, certified both ways) or the log det form (maximise ``log det H``,
        certified feasible only).
    scale_corners : tuple of str
        Families posed with their constant corner scaled to -1 by a congruence (log det
        form only; the certificate re-evaluates the unscaled blocks).
    takes_specs : bool
        Whether the design specifications (:mod:`tsfuzzy.specs`) can be added to it.
    derive : callable
        ``derive(data) -> data``: the data the blocks read that follow from the inputs
        (Theorem 2's ``weights``, the products of the vertices with ``B`` and
        ``alpha B``). Default: the data as given.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> m = tsf.methods.get("global")
    >>> m.label, m.bound, m.derivative_gain, m.strict
    ('Theorem 2', 'vertices', True, ('global',))
    >>> [s.name for s in m.variables(2, 2, 1)]
    ['T', 'T', 'R', 'S', 'S', 'U', 'U']
    """

    name: str
    label: str
    legend: str
    variables: Callable[[int, int, int], list]
    blocks: Callable[..., dict]
    strict: tuple[str, ...]
    recover: Callable[..., tuple]
    uses_alpha: bool
    bound: str
    derivative_gain: bool
    local: bool = False
    inputs: tuple[str, ...] = ()
    parameters: tuple[str, ...] = ("A", "B")
    structure: Callable[[dict], tuple] = field(default=lambda data: (), repr=False)
    pattern_only: tuple[str, ...] = ()
    objective: str = "bounded"
    scale_corners: tuple[str, ...] = ()
    takes_specs: bool = False
    derive: Callable[[dict], dict] = field(default=lambda data: data, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"Method name must be a non-empty str, got {self.name!r}")
        for name in ("variables", "blocks", "recover", "structure", "derive"):
            if not callable(getattr(self, name)):
                raise TypeError(f"Method {name} must be callable, got "
                                f"{type(getattr(self, name)).__name__}")
        if self.objective not in ("bounded", "logdet"):
            raise ValueError(f"Method objective must be 'bounded' or 'logdet', got "
                             f"{self.objective!r}")
        if self.bound not in ("none", "nullsum", "vertices"):
            raise ValueError(f"Method bound must be 'none', 'nullsum' or 'vertices', got "
                             f"{self.bound!r}")
        for name in ("strict", "inputs", "parameters", "pattern_only", "scale_corners"):
            value = getattr(self, name)
            if not (isinstance(value, tuple) and all(isinstance(v, str) for v in value)):
                raise TypeError(f"Method {name} must be a tuple of str, got {value!r}")


def _vertex_structure(data: dict) -> tuple:
    # the vertex values are parameters (``weights``): only their number and zero pattern
    # fix the compiled problem, so a sweep over phi (or lower/upper) re-solves one problem
    V = np.asarray(data["vertices"])
    return (V.shape, (V != 0).tobytes())


def _vertex_weights(data: dict) -> dict:
    # the vertex values enter through these parameters (lmis.vertex_products)
    if data.get("weights") is not None:
        return data
    return {**data, "weights": lmis.vertex_products(data["B"], data["aB"],
                                                    np.asarray(data["vertices"]))}


def _local_structure(data: dict) -> tuple:
    # the log det form's data enter at each solve; the gradient rows' counts and the
    # reading (q_form, x_corner) fix the blocks' sizes and form
    return (tuple(len(z) for z in data["zeta"]), data.get("q_form", lmis.Q_FORMS[0]),
            data.get("x_corner", lmis.X_CORNERS[0]))


def _quadratic_blocks(V: dict, data: dict, bmat: Callable) -> dict:
    return {"quadratic": lmis.quadratic_blocks(V, data["A"], data["B"], bmat)}


def _nullsum_blocks(V: dict, data: dict, bmat: Callable) -> dict:
    return {"nullsum": lmis.nullsum_blocks(V, data["A"], data["B"], data["aA"], data["aB"],
                                           data["alpha"], data["phi"], bmat)}


def _global_blocks(name: str) -> Callable[..., dict]:
    def blocks(V: dict, data: dict, bmat: Callable) -> dict:
        return {name: lmis.global_blocks(V, data["A"], data["B"], data["aA"], data["aB"],
                                         data["alpha"], data["vertices"], bmat,
                                         weights=data.get("weights"))}
    return blocks


def _local_blocks(V: dict, data: dict, bmat: Callable) -> dict:
    out = {"theo_suff": lmis.global_blocks(V, data["A"], data["B"], data["aA"], data["aB"],
                                           data["alpha"], data["vertices"], bmat)}
    out.update(lmis.local_blocks(V, data["A"], data["B"], data["alpha"], data["phi"],
                                 data["mu"], data["xbar"], data["zeta"], data["vertices"],
                                 bmat, q_form=data.get("q_form", lmis.Q_FORMS[0]),
                                 x_corner=data.get("x_corner", lmis.X_CORNERS[0])))
    return out


def _flf(derivative_gain: bool, nullsum: bool = False) -> Callable[[int, int, int], list]:
    def variables(r: int, n: int, m: int) -> list:
        return lmis.flf_variables(r, n, m, derivative_gain=derivative_gain, nullsum=nullsum)
    return variables


def _local(derivative_gain: bool) -> Callable[[int, int, int], list]:
    def variables(r: int, n: int, m: int) -> list:
        return lmis.local_variables(r, n, m, derivative_gain=derivative_gain)
    return variables


def _ellipse_variables(r: int, n: int, m: int) -> list:
    return [lmis.VariableSpec("H", None, (n, n), True)]


def _ellipse_blocks(V: dict, data: dict, bmat: Callable) -> dict:
    return lmis.common_ellipse_blocks(V, data["P_inv"])


def _no_gains(V: dict, r: int, n: int, m: int) -> tuple[np.ndarray, ...]:
    return np.zeros((r, m, n)), np.zeros((r, m, n)), np.zeros((r, n, n))


def _region_variables(r: int, n: int, m: int) -> list:
    # the quadratic PDC's X (named H: the log det form maximises log det H) and M_j
    return [lmis.VariableSpec("H", None, (n, n), True)] + lmis.quadratic_variables(r, n, m)[1:]


def _region_blocks(V: dict, data: dict, bmat: Callable) -> dict:
    # the quadratic PDC's blocks at X = H; the faces e_k'X e_k - xbar_k^2 <= 0 (the Schur
    # complement of [[xbar_k^2, e_k'X], [X e_k, X]] >= 0 given X > 0: the ellipse
    # x'X^{-1}x <= 1 lies in |x_k| <= xbar_k); and, with an input bound u, the blocks
    # -[[X, M_j'/u], [M_j/u, I]] <= 0 (the congruence diag(I, 1/u) of
    # [[X, M_j'], [M_j, u^2 I]] >= 0: |K_j x| <= u on that ellipse)
    X = V["H"]
    n = data["A"][0].shape[0]
    eye = np.eye(n)
    out = {"quadratic": lmis.quadratic_blocks({"X": X, "M": V["M"]}, data["A"], data["B"],
                                              bmat),
           "faces": [(lmis.BlockLabel("face", (k,), f"face[{k}]"),
                      eye[:, [k]].T @ X @ eye[:, [k]] - np.array([[float(xb) ** 2]]))
                     for k, xb in enumerate(np.asarray(data["xbar"], dtype=float))]}
    bound = data.get("input_bound")
    if bound is not None:
        m = data["B"][0].shape[1]
        w = 1.0 / float(bound)
        out["input"] = [(lmis.BlockLabel("input", (j,), f"input[{j}]"),
                         -1.0 * bmat([[X, w * Mj.T], [w * Mj, np.eye(m)]]))
                        for j, Mj in enumerate(V["M"])]
    return out


def _recover_region(V: dict, r: int, n: int, m: int) -> tuple[np.ndarray, ...]:
    return recover_quadratic({"X": V["H"], "M": V["M"]}, r, n, m)


#: The LMI families of ``"quadratic-region"``: the quadratic PDC's, the region's faces and
#: (with an input bound) the input blocks; all strict (posed ``<= -eps I``).
QUADRATIC_REGION_FAMILIES: tuple[str, ...] = ("quadratic", "faces", "input")

_LOCAL_FAMILIES = ("theo_suff",)
#: The LMI families of Theorem 3, in the order the paper lists them (chapter 5).
THEOREM3_FAMILIES: tuple[str, ...] = ("theo_suff", "omega1", "Q", "X", "lyapQF")

#: The families of Theorem 3 posed with their constant corner (-xbar_k^2 in omega1,
#: -(mu_v phi_v)^2 in Q, -(1 - mu_v)^2 in X) scaled to -1 by the congruence
#: ``diag(I, 1/sqrt(|corner|))``: the same condition, with the entries of the blocks brought
#: to one order of magnitude, which Clarabel needs to reach its default accuracy.
#: lyapQF has no constant corner and is posed as it is.
SCALED_FAMILIES: tuple[str, ...] = ("omega1", "Q", "X")

_FLF_PARAMETERS = ("A", "B", "aA", "aB", "alpha")
_LOCAL_INPUTS = ("alpha", "phi", "xbar", "zeta", "vertices")  # and mu with L

#: Every method, by name (:func:`register` adds one of your own).
METHODS: dict[str, Method] = {m.name: m for m in (
    Method("quadratic", "quadratic PDC", "quadratic PDC", lmis.quadratic_variables,
           _quadratic_blocks, ("quadratic",), recover_quadratic, False, "none", False,
           takes_specs=True),
    Method("nullsum", "FLF PDC, null-sum", "FLF PDC, null-sum bound", _flf(False, True),
           _nullsum_blocks, ("nullsum",), recover_flf, True, "nullsum", False,
           inputs=("alpha", "phi"), parameters=_FLF_PARAMETERS + ("phi",),
           takes_specs=True),
    Method("global-noL", "Theorem 2 without L", "Theorem 2 without $L$", _flf(False),
           _global_blocks("global-noL"), ("global-noL",), recover_flf, True, "vertices",
           False, inputs=("alpha", "vertices"), parameters=_FLF_PARAMETERS + ("weights",),
           structure=_vertex_structure, pattern_only=("vertices",), takes_specs=True,
           derive=_vertex_weights),
    Method("global", "Theorem 2", r"Theorem 2 with $L(\dot h)$", _flf(True),
           _global_blocks("global"), ("global",), recover_flf, True, "vertices", True,
           inputs=("alpha", "vertices"), parameters=_FLF_PARAMETERS + ("weights",),
           structure=_vertex_structure, pattern_only=("vertices",), takes_specs=True,
           derive=_vertex_weights),
    Method("local", "Theorem 3", r"Theorem 3 with $L(\dot h)$", _local(True), _local_blocks,
           _LOCAL_FAMILIES, recover_flf, True, "vertices", True, local=True,
           inputs=_LOCAL_INPUTS + ("mu",), parameters=(), structure=_local_structure,
           objective="logdet", scale_corners=SCALED_FAMILIES, takes_specs=True),
    Method("local-noL", "Theorem 3 without L", "Theorem 3 without $L$", _local(False),
           _local_blocks, _LOCAL_FAMILIES, recover_flf, True, "vertices", False, local=True,
           inputs=_LOCAL_INPUTS, parameters=(), structure=_local_structure,
           objective="logdet", scale_corners=SCALED_FAMILIES, takes_specs=True),
    # not a control law: the largest common ellipse of printed P_i (chapter 8)
    Method("common-ellipse", "common ellipse", "largest ellipse inside every x'P_i x <= 1",
           _ellipse_variables, _ellipse_blocks, ("H",), _no_gains, False, "none", False,
           inputs=("P_inv",), parameters=(), objective="logdet"),
    # the quadratic PDC with the largest ellipse x'X^{-1}x <= 1 inside the box |x| <= xbar
    # (the textbook's largest invariant ellipsoid in the region, maximise log det X)
    Method("quadratic-region", "quadratic PDC, largest ellipse",
           "quadratic PDC, largest invariant ellipse in the region", _region_variables,
           _region_blocks, QUADRATIC_REGION_FAMILIES, _recover_region, False, "none", False,
           inputs=("xbar",), parameters=(), objective="logdet"),
)}


def register(method: Method, *, replace: bool = False) -> Method:
    """Add a condition of your own to the registry, so that every design path poses it.

    A registered method is designed by :func:`tsfuzzy.designs.design_condition`,
    certified both ways by the same numpy checks as the book's (the blocks re-evaluated
    at the solver's numbers; the Farkas check of its multipliers, in the bounded form),
    and checked on another solver's answer by :func:`tsfuzzy.certificates.check_answer`.

    Parameters
    ----------
    method : Method
        The condition: its variables, blocks (with ``strict`` families), recovery of
        the gains, the inputs it reads, its parameters and structure.
    replace : bool, optional
        Replace a method of the same name (refused for the book's own methods).

    Returns
    -------
    Method
        ``method``, now ``METHODS[method.name]``.

    Raises
    ------
    TypeError
        If ``method`` is not a :class:`Method`.
    ValueError
        If the name is taken (and ``replace`` is False), or is one of the book's.

    Examples
    --------
    >>> import dataclasses
    >>> import tsfuzzy as tsf
    >>> mine = dataclasses.replace(tsf.methods.get("quadratic"), name="my-quadratic",
    ...                            label="my quadratic PDC", takes_specs=False)
    >>> tsf.methods.register(mine).name in tsf.methods.METHODS
    True
    >>> tsf.methods.unregister("my-quadratic")
    """
    if not isinstance(method, Method):
        raise TypeError(f"method must be a tsfuzzy.methods.Method, got "
                        f"{type(method).__name__}")
    if method.name in BOOK_METHODS:
        raise ValueError(f"{method.name!r} is one of the book's methods; choose another name")
    if method.name in METHODS and not replace:
        raise ValueError(f"a method {method.name!r} is registered already (replace=True "
                         f"replaces it)")
    METHODS[method.name] = method
    return method


def unregister(name: str) -> None:
    """Remove a method added by :func:`register` (the book's own stay).

    Parameters
    ----------
    name : str
        The method's name.

    Raises
    ------
    ValueError
        If ``name`` is one of the book's methods or not registered.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.methods.unregister("global")
    Traceback (most recent call last):
        ...
    ValueError: 'global' is one of the book's methods; it cannot be removed
    """
    if name in BOOK_METHODS:
        raise ValueError(f"{name!r} is one of the book's methods; it cannot be removed")
    if name not in METHODS:
        raise ValueError(f"no method {name!r} is registered")
    del METHODS[name]


#: The book's own methods (:func:`register` adds others beside them).
BOOK_METHODS: tuple[str, ...] = tuple(METHODS)

#: The methods of the stabilization regions, from the most to the least conservative.
REGION_METHODS: tuple[str, ...] = ("quadratic", "nullsum", "global-noL", "global")


def get(name: Any, allowed: tuple[str, ...] | None = None) -> Method:
    """The method called ``name``, or a ``ValueError`` naming the choices.

    Parameters
    ----------
    name : str
        A key of :data:`METHODS`.
    allowed : tuple of str, optional
        Restrict the choice (e.g. to :data:`REGION_METHODS`).

    Returns
    -------
    Method

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.methods.get("nullsum").legend
    'FLF PDC, null-sum bound'
    >>> tsf.methods.get("cubic")
    Traceback (most recent call last):
        ...
    ValueError: unknown method 'cubic'; choose from ('quadratic', 'nullsum', 'global-noL', 'global', 'local', 'local-noL', 'common-ellipse', 'quadratic-region')
    """
    choices = tuple(METHODS) if allowed is None else tuple(allowed)
    if not isinstance(name, str) or name not in choices:
        raise ValueError(f"unknown method {name!r}; choose from {choices}")
    return METHODS[name]


def label(name: str) -> str:
    """The plain-text label of a method (for tables and printed lines).

    Parameters
    ----------
    name : str
        A key of :data:`METHODS`.

    Returns
    -------
    str

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> [tsf.methods.label(m) for m in tsf.methods.REGION_METHODS]
    ['quadratic PDC', 'FLF PDC, null-sum', 'Theorem 2 without L', 'Theorem 2']
    """
    return get(name).label
