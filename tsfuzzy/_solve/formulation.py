"""The problem a design asks for, as data: a method, its sizes, its data and its form.

Two forms exist. The *bounded* form (the global conditions: every block ``G <= t I``,
every decision entry in ``[-1, 1]``, minimise ``t``; feasible iff ``t* < 0``) keeps the
model data as ``cvxpy.Parameter`` (DPP), so one compiled problem serves every model of
the same structure. The *log det* form (Theorem 3: strict blocks ``<= -eps I``, the
others ``<= 0``, maximise ``log det H``) holds its data as constants: with Clarabel, the
local methods' problem is assembled from the data at every solve
(:mod:`tsfuzzy._solve.logdet`), so that one entry of the cache serves every design of a
structure; through cvxpy it is compiled for the data of each solve.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .. import methods as _methods
from .._coefficients import group_variables, np_bmat

#: The margin the log det form poses its non-strict families with: each block
#: ``<= -NONSTRICT_MARGIN I`` on the diagonal entries that depend on a variable or hold a
#: constant (a structurally zero one is left at 0), so that the solver's point, which
#: misses a constraint by its tolerance, still satisfies the block as written
#: (``<= 0``) and the certificate proves it; the certificate reads the blocks as written.
NONSTRICT_MARGIN = 1e-7


@dataclass(frozen=True, eq=False)
class Formulation:
    """What to compile: a method at sizes ``(r, n, m)``, its data and its form.

    ``parameters`` names the data entries that are ``cvxpy.Parameter`` (their shapes are
    read from the first values); every other entry of ``data`` is a constant and must be
    part of ``structure`` (the cache key) unless ``cache`` is False, or the form is the
    log det form of a local method (whose data enter at each solve: ``structure`` then
    holds only what fixes the sizes and the form of the blocks).
    """

    method: _methods.Method
    r: int
    n: int
    m: int
    data: dict
    parameters: tuple[str, ...]
    structure: tuple
    objective: str = "bounded"      # or "logdet"
    eps: float = 0.0                # margin of the strict families in the log det form
    nonstrict_margin: float = 0.0   # margin of the non-strict ones (NONSTRICT_MARGIN)
    svec: bool = False              # symmetric variables by their upper triangle
    cache: bool = True
    #: families whose blocks are posed as ``D G D`` with ``D = diag(I, 1 / sqrt(-c))``,
    #: ``c < 0`` the block's constant last diagonal entry (its corner at zero variables):
    #: a congruence, the same condition with the corner scaled to -1; the certificate
    #: always re-evaluates the unscaled ``G``. Log det form only.
    scale_corners: tuple[str, ...] = ()
    #: constant entries of ``data`` that the blocks read only through their zero pattern
    #: (``vertices`` where the vertex values enter through the parameters ``weights``);
    #: their pattern must be part of ``structure``. The coefficient map of a compiled
    #: problem serves data that differ from its own in their values
    #: (:meth:`tsfuzzy._solve.problem.Compiled.coefficients`).
    pattern_only: tuple[str, ...] = ()

    def key(self) -> tuple:
        """The cache key: everything but the parameter values."""
        return (self.method.name, self.r, self.n, self.m, self.objective, self.eps,
                self.nonstrict_margin, self.svec, self.parameters, self.scale_corners) + self.structure


@functools.lru_cache(maxsize=32)
def duplication(n: int) -> np.ndarray:
    """``D`` with ``vec(S) = D svec(S)`` (column-major ``vec``, upper-triangle ``svec``)."""
    D = np.zeros((n * n, n * (n + 1) // 2))
    k = 0
    for j in range(n):
        for i in range(j + 1):
            D[i + j * n, k] = 1.0
            D[j + i * n, k] = 1.0
            k += 1
    D.setflags(write=False)  # shared by every caller (cached)
    return D


def congruences(form: Formulation, specs: list) -> dict[str, list[np.ndarray]]:
    """The matrices ``D = diag(I, 1 / sqrt(-c))`` of the blocks of
    :attr:`Formulation.scale_corners` (``c`` a block's corner at zero variables), by
    family, for the cvxpy path; raises ``ValueError`` if a corner is not negative."""
    method, data, families = form.method, form.data, form.scale_corners
    zeros = group_variables(specs, lambda spec: np.zeros(spec.shape))
    out: dict[str, list[np.ndarray]] = {}
    for fam, blocks in method.blocks(zeros, data, np_bmat).items():
        if fam not in families:
            continue
        out[fam] = []
        for _, G0 in blocks:
            D = np.eye(G0.shape[0])
            if not G0[-1, -1] < 0:
                raise ValueError(f"a block of {fam} has a corner that is not negative")
            D[-1, -1] = 1.0 / np.sqrt(-G0[-1, -1])
            out[fam].append(D)
    return out
