"""The direct path: the bounded form's conic data assembled with numpy for Clarabel.

Large bounded-form problems (at least :data:`DIRECT_MIN_ENTRIES` block entries) are not
compiled by cvxpy at all: every block is evaluated once on affine variables
(:class:`tsfuzzy._coefficients.Coefficients`, the unit basis of the decision entries), which
gives its coefficients exactly, and the same problem is solved (same variables, box and
objective) without cvxpy's per-expression compilation, which dominates at scale. Every block is
normalised by powers of two first (:mod:`tsfuzzy._solve.normalise`); the same normalised
coefficients serve the checks of the answer, the Farkas check of an infeasible one
included. ``tests/test_solve.py``
checks the assembly against the blocks evaluated in numpy and its answers against
``problem.solve``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import sparse

from .._coefficients import Coefficients, group_variables, np_bmat, variable_layout
from ..lmis import VariableSpec
from .cache import buffer_bytes
from .clarabel import run_clarabel
from .fast_path import clarabel_settings, cvxpy_status
from .formulation import Formulation
from .normalise import coefficient_shifts

#: Bounded-form problems with at least this many block entries (sum of the squared block
#: sizes) take the direct path by default (``path="auto"``): there cvxpy's compilation
#: costs seconds and the re-assembly at each solve a small fraction of Clarabel's time.
DIRECT_MIN_ENTRIES = 2000


def block_entries(form: Formulation, specs: list[VariableSpec]) -> int:
    """The sum of the squared block sizes of ``form`` (blocks evaluated at zero)."""
    zeros = group_variables(specs, lambda spec: np.zeros(spec.shape))
    return sum(G.shape[0] ** 2 for blocks in
               form.method.blocks(zeros, form.data, np_bmat).values() for _, G in blocks)


def bounded_form(coef: Coefficients) -> tuple[Any, np.ndarray, Any, np.ndarray, list]:
    """``(P, q, A, b, cones)``: Clarabel's data of the bounded form of the blocks ``coef``.

    The decision vector is ``(x, t)``, ``x`` the ``coef.nx`` coordinates; the problem is
    ``min t`` subject to ``|x_j| <= 1`` (a nonnegative cone of ``2 nx`` rows) and every
    block ``F_k(x) <= t I`` (one PSD cone per block, in ``svec``: the rows of ``coef``,
    ``t`` on their diagonal). Both the direct path of the designs and
    :func:`tsfuzzy.certify_lmis` pose it from here.
    """
    import clarabel

    nx = coef.nx
    nvar = nx + 1
    box = sparse.vstack([sparse.eye(nx, nvar), -sparse.eye(nx, nvar)])
    diag = np.flatnonzero(coef.diag)  # -t on the diagonal of every block
    tcol = sparse.csr_matrix((-np.ones(len(diag)),
                              (diag, np.zeros(len(diag), dtype=int))),
                             shape=(coef.nrows, 1))
    A = sparse.vstack([box, sparse.hstack([coef.A, tcol])]).tocsc()
    b = np.concatenate([np.ones(2 * nx), -coef.b0])
    cones = [clarabel.NonnegativeConeT(2 * nx)] + \
        [clarabel.PSDTriangleConeT(s) for s in coef.sizes]
    q = np.zeros(nvar)
    q[nx] = 1.0
    return sparse.csc_matrix((nvar, nvar)), q, A, b, cones


def solve_bounded(coef: Coefficients, settings: dict, early_stop: float | None = None,
                  ) -> tuple[str, float, np.ndarray | None, np.ndarray | None]:
    """``(status, solve_time, x, duals)`` of one Clarabel run on :func:`bounded_form`.

    ``x`` is ``(x, t)`` (None if Clarabel returned no finite point); the duals are the
    PSD cones' part of Clarabel's ``z``, the ``svec`` of the block multipliers stacked in
    the rows of ``coef`` (the input of :func:`tsfuzzy._certify.farkas`).
    """
    P, q, A, b, cones = bounded_form(coef)
    status, solve_time, x, z = run_clarabel(P, q, A, b, cones, clarabel_settings(settings),
                                            early_stop)
    status = cvxpy_status(status)
    duals = None if z is None else z[2 * coef.nx:]
    return status, solve_time, x, duals


def normalised(coef: Coefficients) -> Coefficients:
    """``coef`` with every block normalised by powers of two
    (:mod:`tsfuzzy._solve.normalise`): what the direct path and ``certify_lmis`` solve
    and check."""
    return coef.scaled(coefficient_shifts(coef))


class Direct:
    """The bounded form at ``A x + s = b``: the box ``|x| <= 1`` above the blocks' svec
    rows, ``-svec(I)`` in the column of ``t``, ``min t``."""

    def __init__(self, form: Formulation, specs: list[VariableSpec]) -> None:
        import clarabel  # noqa: F401 - fail here (and fall back) if Clarabel is missing

        if form.objective != "bounded" or not form.svec or form.scale_corners:
            raise ValueError("the direct assembly poses the bounded form with svec "
                             "variables and no congruence")
        self.form = form
        self.specs = specs
        self.offsets, self.nx = variable_layout(specs)  # t is x[nx]
        self.nvar = self.nx + 1
        self.entries = block_entries(form, specs)
        #: the bytes of the layout of the variables (the formulation and the specs are
        #: counted by their owner; the data of each solve are assembled then, not kept)
        self._nbytes = buffer_bytes(self.offsets, self.nx, self.nvar, self.entries)

    def nbytes(self) -> int:
        """The bytes of what this assembly holds of its own (computed when it was
        built)."""
        return self._nbytes

    def assemble(self, data: dict) -> tuple[Any, np.ndarray, list, Coefficients]:
        """``(A, b, cones, coefficients)`` of the bounded form at ``data``."""
        f = self.form
        coef = normalised(Coefficients.of_method(f.method, data, f.r, f.n, f.m))
        _, _, A, b, cones = bounded_form(coef)
        return A, b, cones, coef

    def data(self, data: dict) -> tuple[Any, np.ndarray, list]:
        """``(A, b, cones)`` of the bounded form at ``data``."""
        return self.assemble(data)[:3]

    def solve(self, data: dict, settings: dict, early_stop: float | None = None,
              ) -> tuple[str, float, np.ndarray | None, np.ndarray | None, Coefficients]:
        """``(status, solve_time, x, duals, coefficients)`` of one Clarabel run
        (:func:`solve_bounded` on the blocks' coefficients at ``data``, normalised)."""
        f = self.form
        coef = normalised(Coefficients.of_method(f.method, data, f.r, f.n, f.m))
        return (*solve_bounded(coef, settings, early_stop), coef)

    def value(self, k: int, x: np.ndarray) -> np.ndarray:
        """Entries of the ``k``-th variable (``svec`` for a symmetric one) or of ``t``."""
        if k == len(self.specs):
            return x[self.nx:self.nx + 1]
        o, size = self.offsets[k]
        spec = self.specs[k]
        v = x[o:o + size]
        return v if spec.symmetric else v.reshape(spec.shape, order="F")
