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
the local designs of Theorem 3 are ``"local"`` and ``"local-noL"``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import lmis

__all__ = ["METHODS", "REGION_METHODS", "THEOREM3_FAMILIES", "Method", "get", "label",
           "model_data", "recover_flf", "recover_quadratic"]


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


_LOCAL_FAMILIES = ("theo_suff",)
#: The LMI families of Theorem 3, in the order the paper lists them (chapter 5).
THEOREM3_FAMILIES: tuple[str, ...] = ("theo_suff", "omega1", "Q", "X", "lyapQF")

#: Every method, by name.
METHODS: dict[str, Method] = {m.name: m for m in (
    Method("quadratic", "quadratic PDC", "quadratic PDC", lmis.quadratic_variables,
           _quadratic_blocks, ("quadratic",), recover_quadratic, False, "none", False),
    Method("nullsum", "FLF PDC, null-sum", "FLF PDC, null-sum bound", _flf(False, True),
           _nullsum_blocks, ("nullsum",), recover_flf, True, "nullsum", False),
    Method("global-noL", "Theorem 2 without L", "Theorem 2 without $L$", _flf(False),
           _global_blocks("global-noL"), ("global-noL",), recover_flf, True, "vertices",
           False),
    Method("global", "Theorem 2", r"Theorem 2 with $L(\dot h)$", _flf(True),
           _global_blocks("global"), ("global",), recover_flf, True, "vertices", True),
    Method("local", "Theorem 3", r"Theorem 3 with $L(\dot h)$", _local(True), _local_blocks,
           _LOCAL_FAMILIES, recover_flf, True, "vertices", True, local=True),
    Method("local-noL", "Theorem 3 without L", "Theorem 3 without $L$", _local(False),
           _local_blocks, _LOCAL_FAMILIES, recover_flf, True, "vertices", False, local=True),
    # not a control law: the largest common ellipse of printed P_i (chapter 8)
    Method("common-ellipse", "common ellipse", "largest ellipse inside every x'P_i x <= 1",
           _ellipse_variables, _ellipse_blocks, ("H",), _no_gains, False, "none", False),
)}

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
    ValueError: unknown method 'cubic'; choose from ('quadratic', 'nullsum', 'global-noL', 'global', 'local', 'local-noL', 'common-ellipse')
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
