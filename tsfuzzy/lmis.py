"""The LMI conditions of the paper (Theorems 1-3) and of the two baselines.

Every condition is written once, as a function that assembles its matrix blocks from
the local models and the decision variables. The same function builds the cvxpy
constraints (with ``bmat=cvxpy.bmat``) and re-evaluates the blocks with numpy at the
numbers the solver returned (with ``bmat=numpy.block``), so the certificate checks
exactly the inequalities that were posed. Each block ``G`` is required to satisfy
``G < 0``.

* :func:`quadratic_blocks` -- PDC with a common quadratic Lyapunov matrix
  (Tanaka and Wang's conditions with the relaxation ``M_ii < 0``, ``M_ij + M_ji < 0``).
* :func:`nullsum_blocks` -- fuzzy-Lyapunov PDC with the null-sum bound of
  Mozelli et al. (2009), ``P(hdot) <= sum_k phi_k (P_k + Y)``.
* :func:`global_blocks` -- the paper's Theorem 2 (eq-theo-suff) over the vertices of
  the exact derivative polytope, with or without the derivative gain ``L(hdot)``.
  :func:`vertex_products` gives its vertex values as data (for compiled sweeps).
* :func:`local_blocks` -- the other families of Theorem 3 (chapter 5: eq-omega1,
  eq-qii / eq-qij, eq-xiuq, eq-lyapqf).

Every block comes with a :class:`BlockLabel`: a string such as ``"M[0,1,v2]+M[1,0,v2]"``
that also carries its family and indices, so that no caller parses labels.

:func:`xi_matrix`, :func:`theorem1_matrix` and :func:`congruence` are the matrices of
the proof of Theorem 1, in numpy, for the chapters and tests that check the proof.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, Self

import numpy as np

__all__ = [
    "Q_FORMS",
    "X_CORNERS",
    "BlockLabel",
    "VariableSpec",
    "check_reading",
    "common_ellipse_blocks",
    "congruence",
    "flf_variables",
    "global_blocks",
    "inertia",
    "local_blocks",
    "local_variables",
    "nullsum_blocks",
    "quadratic_blocks",
    "quadratic_variables",
    "theorem1_matrix",
    "vertex_products",
    "xi_matrix",
]

class BlockLabel(str):
    """The label of one LMI block: its text, and the structured values behind it.

    It is a ``str`` (``"M[0,1,v2]+M[1,0,v2]"``, a key of ``Design.block_margins``) that
    also carries the block's ``family`` (``"M"``) and ``indices`` (``(0, 1, 2)``), so
    callers select blocks by value and never parse the text. A pair of indices
    ``(i, j)`` with ``i < j`` labels the symmetrised sum ``M_ij + M_ji``.

    Parameters
    ----------
    family : str
        The block family: ``"X"``, ``"N"`` (quadratic design); ``"T"``, ``"T+Y"``, ``"M"``
        (fuzzy-Lyapunov designs); ``"omega1"``, ``"Q"``, ``"X"``, ``"lyapQF"`` (Theorem 3).
    indices : tuple of int
        Rules, vertices and gradient rows, in the order of the text.
    text : str
        The printed label.
    group : str or None, optional
        The family of conditions the block belongs to in a design with several (the
        keys of :data:`tsfuzzy.local.FAMILIES`); then the text starts with ``group:``.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> label = tsf.lmis.BlockLabel("Q", (0, 1, 0, 12, 3), "Q[0,1,v0,q12,l3]+Q[1,0,...]")
    >>> label.family, label.indices[3], label == "Q[0,1,v0,q12,l3]+Q[1,0,...]"
    ('Q', 12, True)
    >>> grouped = label.in_group("Q")
    >>> str(grouped), grouped.group, grouped.indices == label.indices
    ('Q:Q[0,1,v0,q12,l3]+Q[1,0,...]', 'Q', True)
    """

    family: str
    indices: tuple[int, ...]
    group: str | None

    def __new__(cls, family: str, indices: tuple[int, ...], text: str,
                group: str | None = None) -> Self:
        obj = super().__new__(cls, text if group is None else f"{group}:{text}")
        obj.family = family
        obj.indices = tuple(int(i) for i in indices)
        obj.group = group
        return obj

    def __getnewargs__(self) -> tuple:
        text = str(self)
        if self.group is not None:
            text = text[len(self.group) + 1:]
        return (self.family, self.indices, text, self.group)

    def in_group(self, group: str) -> BlockLabel:
        """The same block, labelled inside the family of conditions ``group``.

        Parameters
        ----------
        group : str
            Name of the group (e.g. ``"theo_suff"``).

        Returns
        -------
        BlockLabel

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> tsf.lmis.BlockLabel("T", (0,), "T[0]>0").in_group("theo_suff")
        'theo_suff:T[0]>0'
        """
        return BlockLabel(self.family, self.indices, str(self), group)


Block = tuple[BlockLabel, Any]


@functools.lru_cache(maxsize=4096)
def _lab(family: str, indices: tuple[int, ...], text: str) -> BlockLabel:
    return BlockLabel(family, indices, text)


class VariableSpec(tuple):
    """``(name, index, shape, symmetric)`` of one decision variable.

    Parameters
    ----------
    name : str
        The variable's name (``"T"``, ``"R"``, ``"S"``, ``"U"``, ``"Y"``, ``"X"``, ``"M"``).
    index : int or None
        Its position in a family of ``r`` variables (``T_k``, ``S_j``, ...), or None for
        a single variable.
    shape : (int, int)
        The matrix shape.
    symmetric : bool
        Whether the variable is a symmetric matrix.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> spec = tsf.lmis.VariableSpec("T", 0, (2, 2), True)
    >>> spec.name, spec.index, spec.shape, spec.symmetric
    ('T', 0, (2, 2), True)
    """

    __slots__ = ()

    def __new__(cls, name: str, index: int | None, shape: tuple[int, int], symmetric: bool):
        return super().__new__(cls, (name, index, shape, symmetric))

    name = property(lambda self: self[0])
    index = property(lambda self: self[1])
    shape = property(lambda self: self[2])
    symmetric = property(lambda self: self[3])


def quadratic_variables(r: int, n: int, m: int) -> list[VariableSpec]:
    """Variables of the quadratic PDC design: ``X = P^{-1}`` (n, n) and ``M_j = K_j X``.

    Parameters
    ----------
    r, n, m : int
        Numbers of rules, states and inputs.

    Returns
    -------
    list of VariableSpec
        ``X`` (symmetric) first, then ``M_0``, ..., ``M_{r-1}``, each (m, n).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> specs = tsf.lmis.quadratic_variables(r=2, n=2, m=1)
    >>> [(s.name, s.index, s.shape) for s in specs]
    [('X', None, (2, 2)), ('M', 0, (1, 2)), ('M', 1, (1, 2))]
    """
    return [VariableSpec("X", None, (n, n), True)] + [
        VariableSpec("M", j, (m, n), False) for j in range(r)
    ]


def flf_variables(r: int, n: int, m: int, *, derivative_gain: bool,
                  nullsum: bool = False) -> list[VariableSpec]:
    """Variables of the fuzzy-Lyapunov designs (Theorem 1's change of variables).

    ``T_k = R' P_k R`` (n, n) symmetric, ``R`` (n, n), ``S_j = K_j R`` (m, n), and, with
    the derivative gain, ``U_k = L_k R`` (m, n). The null-sum baseline adds a free
    symmetric ``Y`` (n, n).

    Parameters
    ----------
    r, n, m : int
        Numbers of rules, states and inputs.
    derivative_gain : bool
        Include the ``U_k`` of the derivative gain ``L(hdot)``.
    nullsum : bool, optional
        Include the slack ``Y`` of the null-sum baseline.

    Returns
    -------
    list of VariableSpec
        ``T_0..T_{r-1}``, ``R``, ``S_0..S_{r-1}``, then ``U_0..U_{r-1}`` and ``Y`` if
        asked for.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> [s.name for s in tsf.lmis.flf_variables(2, 2, 1, derivative_gain=True)]
    ['T', 'T', 'R', 'S', 'S', 'U', 'U']
    >>> [s.name for s in tsf.lmis.flf_variables(2, 2, 1, derivative_gain=False,
    ...                                         nullsum=True)]
    ['T', 'T', 'R', 'S', 'S', 'Y']
    """
    specs = [VariableSpec("T", k, (n, n), True) for k in range(r)]
    specs.append(VariableSpec("R", None, (n, n), False))
    specs += [VariableSpec("S", j, (m, n), False) for j in range(r)]
    if derivative_gain:
        specs += [VariableSpec("U", k, (m, n), False) for k in range(r)]
    if nullsum:
        specs.append(VariableSpec("Y", None, (n, n), True))
    return specs


def _he(X: Any) -> Any:
    """``X + X'``."""
    return X + X.T


def common_ellipse_blocks(V: dict, P_inv: Sequence) -> dict[str, list[Block]]:
    """Blocks of the largest common ellipse inside every ``x'P_i x <= 1``.

    ``H > 0`` (family ``"H"``, strict) and ``H - P_i^{-1} <= 0`` for every ``i`` (family
    ``"HP"``): the ellipse ``x'H^{-1}x <= 1`` lies inside each ellipse ``x'P_i x <= 1``
    (:func:`tsfuzzy.paper.readings.common_ellipse` maximises ``log det H``).

    Parameters
    ----------
    V : dict
        ``V["H"]`` (n, n), cvxpy or numpy.
    P_inv : sequence of r (n, n) arrays
        The inverses ``P_i^{-1}``.

    Returns
    -------
    dict of str to list of (label, matrix)

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> fams = tsf.lmis.common_ellipse_blocks({"H": np.eye(2)}, [np.eye(2), 2 * np.eye(2)])
    >>> {f: [str(lab) for lab, _ in b] for f, b in fams.items()}
    {'H': ['H>0'], 'HP': ['H-P[0]^-1', 'H-P[1]^-1']}
    """
    H = V["H"]
    return {"H": [(_lab("H", (), "H>0"), -1.0 * H)],
            "HP": [(_lab("HP", (i,), f"H-P[{i}]^-1"), H - Q) for i, Q in enumerate(P_inv)]}


def quadratic_blocks(V: dict, A: Sequence, B: Sequence, bmat: Callable) -> list[Block]:
    """Blocks of the quadratic PDC conditions.

    ``X > 0``; ``N_ii < 0``; ``N_ij + N_ji < 0`` for ``i < j``, with
    ``N_ij = A_i X + X A_i' + B_i M_j + M_j' B_i'``.

    Parameters
    ----------
    V : dict
        ``V["X"]`` (n, n) and ``V["M"]`` a list of r (m, n) matrices (cvxpy or numpy).
    A, B : sequences of r matrices (n, n) and (n, m).
    bmat : callable
        Unused here (the blocks are single matrices); kept for a uniform signature.

    Returns
    -------
    list of (label, matrix)

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> V = {"X": np.eye(2), "M": [np.zeros((1, 2)), np.zeros((1, 2))]}
    >>> blocks = tsf.lmis.quadratic_blocks(V, list(model.A), list(model.B), np.block)
    >>> [label for label, _ in blocks]
    ['X>0', 'N[0,0]', 'N[0,1]+N[1,0]', 'N[1,1]']
    >>> blocks[1][1]  # He(A_1 X) with X = I and M = 0
    array([[ 7.2,  4.6],
           [ 4.6, -8.6]])
    """
    X, M = V["X"], V["M"]
    r = len(A)
    N = [[_he(A[i] @ X + B[i] @ M[j]) for j in range(r)] for i in range(r)]
    blocks: list[Block] = [(_lab("X", (), "X>0"), -X)]
    for i in range(r):
        blocks.append((_lab("N", (i, i), f"N[{i},{i}]"), N[i][i]))
        for j in range(i + 1, r):
            blocks.append((_lab("N", (i, j), f"N[{i},{j}]+N[{j},{i}]"), N[i][j] + N[j][i]))
    return blocks


def _flf_pair(V: dict, A: Sequence, B: Sequence, aA: Sequence, aB: Sequence, alpha: Any,
              i: int, j: int, T_dot: Any, BU_dot: Any | None, bmat: Callable) -> Any:
    """``M_ij`` of Theorem 2 for a given ``T(hdot)`` and ``B_i U(hdot)``.

    ``aA``, ``aB`` are ``alpha A_i`` and ``alpha B_i``; ``BU_dot`` is ``B_i U(hdot)``
    and ``aBU_dot`` follows as ``alpha`` times it (passed through ``aB``).
    """
    R, S, T = V["R"], V["S"], V["T"]
    W = A[i] @ R + B[i] @ S[j]
    aW = aA[i] @ R + aB[i] @ S[j]
    top = T_dot + _he(W)
    low = T[i] - R.T + aW
    if BU_dot is not None:
        top = top + _he(BU_dot[0])
        low = low + BU_dot[1]
    return bmat([[top, low.T], [low, -alpha * _he(R)]])


def _bu_dot(Bi: Any, aBi: Any, U: Sequence | None, v: np.ndarray) -> tuple | None:
    """``(B_i U(v), alpha B_i U(v))`` with ``U(v) = sum_k v_k U_k``, or None if zero."""
    if U is None:
        return None
    terms = [(float(v[k]) * (Bi @ U[k]), float(v[k]) * (aBi @ U[k]))
             for k in range(len(U)) if v[k] != 0.0]
    if not terms:
        return None
    return (sum(t[0] for t in terms), sum(t[1] for t in terms))


def vertex_products(B: Sequence, aB: Sequence, vertices: np.ndarray) -> dict[str, list]:
    """The vertex values of Theorem 2's blocks as data: ``v^l``, ``v^l_k B_i``, ``v^l_k alpha B_i``.

    Given to :func:`global_blocks` as ``weights=``, these make every vertex value enter
    the blocks through data that can be a ``cvxpy.Parameter`` (a product of two
    parameters with a variable would not be DPP), so one compiled problem serves every
    polytope with the same zero pattern (a sweep over ``phi`` or ``lower``/``upper``).

    Parameters
    ----------
    B, aB : sequences of r (n, m) matrices
        The input matrices ``B_i`` and ``alpha B_i``.
    vertices : (p, r) ndarray
        Vertices of the derivative polytope.

    Returns
    -------
    dict
        ``"v"``: the p rows of ``vertices``; ``"vB"`` and ``"vaB"``: ``p r r`` matrices
        (n, m), ``v^l_k B_i`` and ``v^l_k alpha B_i`` at position ``(l r + i) r + k``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> B = [np.ones((2, 1)), 2 * np.ones((2, 1))]
    >>> w = tsf.lmis.vertex_products(B, [0.1 * b for b in B], np.array([[-1.0, 1.0]]))
    >>> len(w["v"]), len(w["vB"]), w["vB"][3].ravel()  # v_1 B_1 of vertex 0
    (1, 4, array([2., 2.]))
    """
    V = np.asarray(vertices, dtype=float)
    r = len(B)
    vB = [V[ell, k] * np.asarray(B[i], dtype=float)
          for ell in range(len(V)) for i in range(r) for k in range(r)]
    vaB = [V[ell, k] * np.asarray(aB[i], dtype=float)
           for ell in range(len(V)) for i in range(r) for k in range(r)]
    return {"v": list(V), "vB": vB, "vaB": vaB}


def _bu_dot_weights(weights: dict, U: Sequence | None, v: np.ndarray, ell: int, i: int,
                    r: int) -> tuple | None:
    """:func:`_bu_dot` with the products ``v_k B_i`` taken from :func:`vertex_products`."""
    if U is None:
        return None
    ks = [k for k in range(r) if v[k] != 0.0]
    if not ks:
        return None
    at = [(ell * r + i) * r + k for k in ks]
    return (sum(weights["vB"][a] @ U[k] for a, k in zip(at, ks)),
            sum(weights["vaB"][a] @ U[k] for a, k in zip(at, ks)))


def global_blocks(V: dict, A: Sequence, B: Sequence, aA: Sequence, aB: Sequence,
                  alpha: Any, vertices: np.ndarray, bmat: Callable,
                  weights: dict | None = None) -> list[Block]:
    """Blocks of the paper's Theorem 2 (eq-theo-suff).

    ``T_i > 0``; ``M_{i,i,l} < 0``; ``M_{i,j,l} + M_{j,i,l} < 0`` for ``i < j`` and every
    vertex ``v^l`` of the derivative polytope, where

    ``M_{i,j,l} = [[sum_k v_k (T_k + B_i U_k + U_k' B_i') + He(A_i R + B_i S_j), .],
    [T_i - R' + alpha (A_i R + B_i S_j + sum_k v_k B_i U_k), -alpha (R + R')]]``.

    Without ``V["U"]`` (no derivative gain) the ``U`` terms vanish.

    Parameters
    ----------
    V : dict
        ``"T"``: r (n, n); ``"R"``: (n, n); ``"S"``: r (m, n); optionally ``"U"``: r (m, n).
    A, B : sequences of r (n, n) and (n, m) matrices.
    aA, aB : the same matrices multiplied by ``alpha`` (so that cvxpy can keep ``alpha``
        as a parameter and stay DPP).
    alpha : float or cvxpy parameter.
    vertices : (p, r) ndarray
        Vertices of the derivative polytope.
    bmat : callable
        ``cvxpy.bmat`` or ``numpy.block``.
    weights : dict, optional
        :func:`vertex_products` of ``vertices`` (numbers or cvxpy parameters): the vertex
        values are then taken from it, and ``vertices`` gives only which are zero. The
        blocks are the same (up to round-off).

    Returns
    -------
    list of (label, matrix)

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> A, B, alpha = list(model.A), list(model.B), 0.1
    >>> V = {"T": [np.eye(2), np.eye(2)], "R": np.eye(2),
    ...      "S": [np.zeros((1, 2)), np.zeros((1, 2))], "U": [np.zeros((1, 2))] * 2}
    >>> vertices = tsf.derivative_vertices(-1.0, 1.0, r=2)
    >>> blocks = tsf.lmis.global_blocks(V, A, B, [alpha * a for a in A],
    ...                                 [alpha * b for b in B], alpha, vertices, np.block)
    >>> len(blocks), blocks[-1][1].shape  # r + p r (r + 1) / 2 blocks, each (2n, 2n)
    (8, (4, 4))
    >>> [label for label, _ in blocks[:4]]
    ['T[0]>0', 'T[1]>0', 'M[0,0,v0]', 'M[0,1,v0]+M[1,0,v0]']
    """
    T = V["T"]
    U = V.get("U")
    r = len(A)
    blocks: list[Block] = [(_lab("T", (i,), f"T[{i}]>0"), -T[i]) for i in range(r)]
    for ell, v in enumerate(np.asarray(vertices, dtype=float)):
        if weights is None:
            T_dot = sum(float(v[k]) * T[k] for k in range(r) if v[k] != 0.0)
            BU = [_bu_dot(B[i], aB[i], U, v) for i in range(r)]
        else:
            T_dot = sum(weights["v"][ell][k] * T[k] for k in range(r) if v[k] != 0.0)
            BU = [_bu_dot_weights(weights, U, v, ell, i, r) for i in range(r)]
        if isinstance(T_dot, int):  # all-zero vertex
            T_dot = 0 * T[0]

        for i in range(r):
            blocks.append((_lab("M", (i, i, ell), f"M[{i},{i},v{ell}]"),
                           _flf_pair(V, A, B, aA, aB, alpha, i, i, T_dot, BU[i], bmat)))
            for j in range(i + 1, r):
                Mij = _flf_pair(V, A, B, aA, aB, alpha, i, j, T_dot, BU[i], bmat)
                Mji = _flf_pair(V, A, B, aA, aB, alpha, j, i, T_dot, BU[j], bmat)
                blocks.append((_lab("M", (i, j, ell), f"M[{i},{j},v{ell}]+M[{j},{i},v{ell}]"),
                               Mij + Mji))
    return blocks


def nullsum_blocks(V: dict, A: Sequence, B: Sequence, aA: Sequence, aB: Sequence,
                   alpha: Any, phi: Any, bmat: Callable) -> list[Block]:
    """Blocks of the null-sum fuzzy-Lyapunov PDC (Mozelli et al., 2009).

    Since ``sum_k hdot_k = 0``, ``T(hdot) = sum_k hdot_k (T_k + Y)`` for any symmetric
    ``Y``; with ``T_k + Y >= 0`` and ``|hdot_k| <= phi_k`` this is at most
    ``sum_k phi_k (T_k + Y)``, which replaces ``T(hdot)`` in ``M_ij``. No derivative
    gain. Blocks: ``T_i > 0``, ``T_k + Y > 0`` (posed strictly, which changes no
    feasibility since ``Y`` may be shifted by a small multiple of ``I``), ``M_ii < 0``
    and ``M_ij + M_ji < 0``.

    Parameters
    ----------
    V : dict
        ``"T"``, ``"R"``, ``"S"`` as in :func:`global_blocks`, and ``"Y"`` (n, n).
    A, B : sequences of r (n, n) and (n, m) matrices.
    aA, aB : the same matrices multiplied by ``alpha`` (as in :func:`global_blocks`).
    alpha : float or cvxpy parameter.
    phi : (r,) array_like or cvxpy parameter
        The bounds ``|hdot_k| <= phi_k``.
    bmat : callable
        ``cvxpy.bmat`` or ``numpy.block``.

    Returns
    -------
    list of (label, matrix)

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(0.0, 1.0)
    >>> A, B, alpha = list(model.A), list(model.B), 0.1
    >>> V = {"T": [np.eye(2), np.eye(2)], "R": np.eye(2),
    ...      "S": [np.zeros((1, 2)), np.zeros((1, 2))], "Y": np.zeros((2, 2))}
    >>> blocks = tsf.lmis.nullsum_blocks(V, A, B, [alpha * a for a in A],
    ...                                  [alpha * b for b in B], alpha, np.ones(2), np.block)
    >>> [label for label, _ in blocks]
    ['T[0]>0', 'T[1]>0', 'T[0]+Y>=0', 'T[1]+Y>=0', 'M[0,0]', 'M[0,1]+M[1,0]', 'M[1,1]']
    """
    T, Y = V["T"], V["Y"]
    r = len(A)
    blocks: list[Block] = [(_lab("T", (i,), f"T[{i}]>0"), -T[i]) for i in range(r)]
    blocks += [(_lab("T+Y", (k,), f"T[{k}]+Y>=0"), -(T[k] + Y)) for k in range(r)]
    bound = sum(phi[k] * (T[k] + Y) for k in range(r))
    for i in range(r):
        blocks.append((_lab("M", (i, i), f"M[{i},{i}]"), _flf_pair(V, A, B, aA, aB, alpha, i, i, bound, None,
                                                bmat)))
        for j in range(i + 1, r):
            Mij = _flf_pair(V, A, B, aA, aB, alpha, i, j, bound, None, bmat)
            Mji = _flf_pair(V, A, B, aA, aB, alpha, j, i, bound, None, bmat)
            blocks.append((_lab("M", (i, j), f"M[{i},{j}]+M[{j},{i}]"), Mij + Mji))
    return blocks


def local_variables(r: int, n: int, m: int, *, derivative_gain: bool) -> list[VariableSpec]:
    """Variables of Theorem 3: those of :func:`flf_variables` and the ellipse's ``H``.

    Parameters
    ----------
    r, n, m : int
        Numbers of rules, states and inputs.
    derivative_gain : bool
        Include the ``U_k`` of the derivative gain ``L(hdot)``.

    Returns
    -------
    list of VariableSpec
        ``T_0..T_{r-1}``, ``R``, ``S_0..S_{r-1}``, ``H`` (symmetric), then ``U_0..U_{r-1}``
        if asked for.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> [s.name for s in tsf.lmis.local_variables(2, 2, 1, derivative_gain=True)]
    ['T', 'T', 'R', 'S', 'S', 'H', 'U', 'U']
    """
    specs = flf_variables(r, n, m, derivative_gain=False)
    specs.append(VariableSpec("H", None, (n, n), True))
    if derivative_gain:
        specs += [VariableSpec("U", k, (m, n), False) for k in range(r)]
    return specs


def _q_block(V: dict, A: Sequence, B: Sequence, z: np.ndarray, vert: np.ndarray, v: int,
             i: int, j: int, corner: float, bmat: Callable) -> Any:
    """``Q_{ij v q l}``: ``[[-T_i, .], [z (A_i R + B_i S_j + B_i sum_{w != v} vert_w U_w),
    corner]]`` for the gradient row ``z`` (1, n) and the derivative vertex ``vert``."""
    T, R, S, U = V["T"], V["R"], V["S"], V.get("U")
    W = A[i] @ R + B[i] @ S[j]
    if U is not None:
        for w in range(len(A)):
            if w != v and vert[w] != 0.0:
                W = W + float(vert[w]) * (B[i] @ U[w])
    low = z @ W  # (1, n)
    return bmat([[-T[i], low.T], [low, np.array([[float(corner)]])]])


#: Forms of the Q blocks (see :func:`local_blocks`); the first is the statement.
Q_FORMS = ("statement", "no-mu", "pdc")
#: Corners of the X blocks (see :func:`local_blocks`); the first is eq-xiuq.
X_CORNERS = ("(1-mu)^2", "1-mu^2")


def check_reading(q_form: Any, x_corner: Any) -> tuple[str, str]:
    """Check the ``q_form`` and ``x_corner`` options of :func:`local_blocks`.

    Parameters
    ----------
    q_form : str
        One of :data:`Q_FORMS`.
    x_corner : str
        One of :data:`X_CORNERS`.

    Returns
    -------
    (str, str)

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.lmis.check_reading("statement", "(1-mu)^2")
    ('statement', '(1-mu)^2')
    """
    if q_form not in Q_FORMS:
        raise ValueError(f"q_form must be one of {Q_FORMS}, got {q_form!r}")
    if x_corner not in X_CORNERS:
        raise ValueError(f"x_corner must be one of {X_CORNERS}, got {x_corner!r}")
    return q_form, x_corner


def local_blocks(V: dict, A: Sequence, B: Sequence, alpha: float, phi: np.ndarray,
                 mu: np.ndarray | None, xbar: np.ndarray, zeta: Sequence[np.ndarray],
                 vertices: np.ndarray, bmat: Callable, *, q_form: str = "statement",
                 x_corner: str = "(1-mu)^2") -> dict[str, list[Block]]:
    """Blocks of Theorem 3 other than eq-theo-suff, by family; each must be ``<= 0``.

    Parameters
    ----------
    V : dict
        ``"T"``: r (n, n); ``"R"``: (n, n); ``"S"``: r (m, n); optionally ``"U"``: r (m, n);
        ``"H"``: (n, n). cvxpy expressions or numpy arrays.
    A, B : sequences of r (n, n) and (n, m) arrays
    alpha : float
        Unused here (eq-theo-suff holds it); kept for a uniform signature.
    phi : (r,) ndarray
    mu : (r,) ndarray or None
        Ignored when ``V`` has no ``"U"``.
    xbar : (n,) ndarray
    zeta : list of r (s_v, n) ndarray
    vertices : (p, r) ndarray
        Vertices of ``D_p``.
    bmat : callable
        ``cvxpy.bmat`` or ``numpy.block``.
    q_form : {"statement", "no-mu", "pdc"}, optional
        The Q blocks as stated (default); ``"no-mu"``: ``mu`` left out of their corner
        (``-phi_v^2`` instead of ``-mu_v^2 phi_v^2``); ``"pdc"``: as for the traditional
        PDC law, corner ``-phi_v^2`` and no ``U`` terms in the row. The last two are not
        Theorem 3: they are readings used to diagnose matrices printed in the paper.
    x_corner : {"(1-mu)^2", "1-mu^2"}, optional
        The corner of the X blocks: ``-(1 - mu_v)^2`` as in eq-xiuq (default), or
        ``-(1 - mu_v^2)`` as in the scalar step of the paper's proof.

    Returns
    -------
    dict of str to list of (label, matrix)
        Keys ``"omega1"``, ``"Q"``, ``"X"``, ``"lyapQF"``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> A, B = list(ex.model.A), list(ex.model.B)
    >>> V = {"T": [np.eye(2)] * 2, "R": np.eye(2), "S": [np.zeros((1, 2))] * 2,
    ...      "U": [np.zeros((1, 2))] * 2, "H": np.eye(2)}
    >>> phi, mu = np.full(2, 28.5), np.full(2, 0.83)
    >>> vertices = tsf.derivative_vertices(-phi, phi)
    >>> fam = tsf.lmis.local_blocks(V, A, B, 0.006, phi, mu, ex.xbar, ex.zeta, vertices,
    ...                              np.block)
    >>> {family: len(blocks) for family, blocks in fam.items()}
    {'omega1': 4, 'Q': 24, 'X': 8, 'lyapQF': 2}
    """
    T, R, H = V["T"], V["R"], V["H"]
    U = V.get("U")
    r, n = len(A), A[0].shape[0]
    q_form, x_corner = check_reading(q_form, x_corner)
    VQ = V if q_form != "pdc" else {k: val for k, val in V.items() if k != "U"}
    eye = np.eye(n)
    out: dict[str, list[Block]] = {"omega1": [], "Q": [], "X": [], "lyapQF": []}

    def scal(c: float) -> np.ndarray:
        return np.array([[float(c)]])

    for i in range(r):
        for k in range(n):
            col = R.T @ eye[:, [k]]  # (n, 1): R'e_k
            out["omega1"].append((_lab("omega1", (i, k), f"omega1[{i},{k}]"),
                                  bmat([[-T[i], col], [col.T, scal(-xbar[k] ** 2)]])))
    for v in range(r):
        corner = (-(mu[v] ** 2) * phi[v] ** 2 if U is not None and q_form == "statement"
                  else -phi[v] ** 2)
        for q, zrow in enumerate(zeta[v]):
            z = zrow[None, :]  # (1, n)
            for ell, vert in enumerate(np.asarray(vertices, dtype=float)):
                for i in range(r):
                    out["Q"].append((_lab("Q", (i, i, v, q, ell), f"Q[{i},{i},v{v},q{q},l{ell}]"),
                                     _q_block(VQ, A, B, z, vert, v, i, i, corner, bmat)))
                    for j in range(i + 1, r):
                        out["Q"].append((_lab("Q", (i, j, v, q, ell),
                                              f"Q[{i},{j},v{v},q{q},l{ell}]+Q[{j},{i},...]"),
                                         _q_block(VQ, A, B, z, vert, v, i, j, corner, bmat)
                                         + _q_block(VQ, A, B, z, vert, v, j, i, corner,
                                                    bmat)))
            if U is not None:
                for i in range(r):
                    lo = z @ (B[i] @ U[v])
                    xc = -(1 - mu[v]) ** 2 if x_corner == X_CORNERS[0] else -(1 - mu[v] ** 2)
                    out["X"].append((_lab("X", (i, v, q), f"X[{i},v{v},q{q}]"),
                                     bmat([[-T[i], lo.T], [lo, scal(xc)]])))
    for i in range(r):
        out["lyapQF"].append((_lab("lyapQF", (i,), f"lyapQF[{i}]"), -R - R.T + T[i] + H))
    return out


# -- the proof of Theorem 1, in numpy ---------------------------------------------------

def xi_matrix(P_h: np.ndarray, P_hdot: np.ndarray, A_cl: np.ndarray, M1: np.ndarray,
              M2: np.ndarray) -> np.ndarray:
    """The matrix ``Xi`` of Theorem 1's proof, with ``xi = [x; xdot]``.

    ``Vdot + 2 (x' M1 + xdot' M2)(A_cl x - xdot) = xi' Xi xi``, where ``A_cl`` is the
    whole closed-loop matrix ``A(h) + B(h) K(h) + B(h) L(hdot)``.

    Parameters
    ----------
    P_h, P_hdot, A_cl, M1, M2 : (n, n) ndarray

    Returns
    -------
    (2n, 2n) ndarray

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> P_h, P_hdot = np.array([[2.0, 0.3], [0.3, 1.0]]), np.diag([0.1, -0.2])
    >>> A_cl, M1 = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.eye(2)
    >>> Xi = tsf.lmis.xi_matrix(P_h, P_hdot, A_cl, M1, 0.1 * M1)
    >>> Xi.shape, bool(np.allclose(Xi, Xi.T))
    ((4, 4), True)
    """
    top = P_hdot + M1 @ A_cl + A_cl.T @ M1.T
    low = P_h - M1.T + M2 @ A_cl
    return np.block([[top, low.T], [low, -(M2 + M2.T)]])


def theorem1_matrix(T_h: np.ndarray, T_hdot: np.ndarray, A_h: np.ndarray, B_h: np.ndarray,
                    R: np.ndarray, S_h: np.ndarray, U_hdot: np.ndarray,
                    alpha: float) -> np.ndarray:
    """``M(h, hdot)`` of Theorem 1 (eq-theo-linear), from blended matrices.

    Parameters
    ----------
    T_h, T_hdot, A_h, R : (n, n) ndarray
    B_h : (n, m) ndarray
    S_h, U_hdot : (m, n) ndarray
    alpha : float

    Returns
    -------
    (2n, 2n) ndarray

    Examples
    --------
    The congruence of the proof maps ``Xi`` (with ``M1' = R^{-1}``, ``M2 = alpha M1``) onto
    ``M(h, hdot)`` with ``T = R' P R``:

    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> R = np.array([[1.0, 0.5], [0.0, 2.0]])
    >>> P_h, P_hdot = np.array([[2.0, 0.3], [0.3, 1.0]]), np.diag([0.1, -0.2])
    >>> A_h, B_h, alpha = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]]), 0.1
    >>> S_h, U_hdot = np.array([[-1.0, 0.0]]), np.array([[0.0, -0.5]])
    >>> M = tsf.lmis.theorem1_matrix(R.T @ P_h @ R, R.T @ P_hdot @ R, A_h, B_h, R, S_h,
    ...                              U_hdot, alpha)
    >>> Rinv = np.linalg.inv(R)
    >>> A_cl = A_h + B_h @ (S_h + U_hdot) @ Rinv
    >>> M1 = Rinv.T
    >>> Xi = tsf.lmis.xi_matrix(P_h, P_hdot, A_cl, M1, alpha * M1)
    >>> Theta = tsf.lmis.congruence(R)
    >>> M.shape, bool(np.allclose(Theta @ Xi @ Theta.T, M))
    ((4, 4), True)
    """
    W = A_h @ R + B_h @ S_h + B_h @ U_hdot
    top = T_hdot + W + W.T
    low = T_h - R.T + alpha * W
    return np.block([[top, low.T], [low, -alpha * (R + R.T)]])


def congruence(R: np.ndarray) -> np.ndarray:
    """``Theta = diag(M1^{-1}, M1^{-1})`` with ``M1' = R^{-1}``, i.e. ``diag(R', R')``.

    Parameters
    ----------
    R : (n, n) ndarray

    Returns
    -------
    (2n, 2n) ndarray

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> tsf.lmis.congruence(np.array([[1.0, 2.0], [0.0, 3.0]]))
    array([[1., 0., 0., 0.],
           [2., 3., 0., 0.],
           [0., 0., 1., 0.],
           [0., 0., 2., 3.]])
    """
    n = R.shape[0]
    Z = np.zeros((n, n))
    return np.block([[R.T, Z], [Z, R.T]])


def inertia(S: np.ndarray, tol: float = 1e-9) -> tuple[int, int, int]:
    """The inertia of a symmetric matrix: numbers of negative, zero and positive eigenvalues.

    Sylvester's law of inertia is why the congruences of Theorem 1's proof (eq-thm1-xi to
    eq-theo-linear) and of Theorem 3's blocks preserve the sign of an LMI.

    Parameters
    ----------
    S : (k, k) ndarray
        Its symmetric part is used.
    tol : float, optional
        Eigenvalues with ``|lambda| <= tol`` count as zero.

    Returns
    -------
    (int, int, int)
        ``(negative, zero, positive)``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> tsf.lmis.inertia(np.diag([-2.0, 0.0, 3.0, 4.0]))
    (1, 1, 2)
    >>> R = np.array([[1.0, 2.0], [0.0, 3.0]])
    >>> tsf.lmis.inertia(R.T @ np.diag([-1.0, 5.0]) @ R)
    (1, 0, 1)
    """
    S = np.asarray(S, dtype=float)
    if S.ndim != 2 or S.shape[0] != S.shape[1]:
        raise ValueError(f"S must be a square matrix, got shape {S.shape}")
    ev = np.linalg.eigvalsh(0.5 * (S + S.T))
    return int((ev < -tol).sum()), int((abs(ev) <= tol).sum()), int((ev > tol).sum())
