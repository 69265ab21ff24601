"""The fast path: re-solve a compiled DPP problem by calling Clarabel on cvxpy's
re-parametrised data. The one module of tsfuzzy that reads cvxpy's internals.

Besides :class:`FastPath`, the other modules of the solve layer reach cvxpy's solver
interfaces only through the small functions here: :func:`clarabel_settings` and
:func:`clarabel_status` (settings and statuses of every Clarabel run,
:func:`tsfuzzy._solve.clarabel.run_clarabel`) and :func:`scs_settings` (the probe of
SCS's settings, :mod:`tsfuzzy._solve.options`), each parsing exactly as cvxpy does.

cvxpy stores, for a DPP problem, a sparse map from the parameter vector to the values of
the solver's constraint matrix (with a fixed sparsity pattern, ``ParamConeProg``).
Applying it is one sparse product; everything else about the data (cones, objective) is
fixed for the compiled structure. Because it reads internals, it is checked against
cvxpy's own data when it is set up, and any failure there makes the caller fall back to
``problem.solve`` (recorded on the result); ``tests/test_solve.py`` compares the two
on random problems of every method.
"""

from __future__ import annotations

import threading
from typing import Any

import cvxpy as cp
import numpy as np
from scipy import sparse

from .cache import buffer_bytes
from .clarabel import STOPPED_EARLY, run_clarabel
from .cvxpy_path import CvxpyProblem
from .normalise import RowLayout, normalise_rows


def clarabel_settings(settings: dict) -> Any:
    """``clarabel.DefaultSettings`` of ``settings``, parsed as cvxpy parses them (its
    defaults beneath the given ones; an unknown name raises). Parsed once per distinct
    settings (Clarabel copies them into each solver, so one object serves every run)."""
    try:
        key = tuple(sorted(settings.items()))
        hash(key)
    except TypeError:  # an unhashable value: parse it every time
        return _parse_settings(settings)
    with _SETTINGS_LOCK:
        found = _SETTINGS.get(key)
    if found is None:
        found = _parse_settings(settings)
        with _SETTINGS_LOCK:
            if len(_SETTINGS) >= 64:
                _SETTINGS.clear()
            _SETTINGS[key] = found
    return found


_SETTINGS: dict[tuple, Any] = {}
_SETTINGS_LOCK = threading.Lock()


def _parse_settings(settings: dict) -> Any:
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL as CONIF

    return CONIF.parse_solver_opts(False, dict(settings))


def clarabel_status(name: str) -> str:
    """cvxpy's word for Clarabel's status ``name`` (``"Solved"`` -> ``"optimal"``, ...);
    ``"solver_error"`` for a status cvxpy does not know."""
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL as CONIF

    return CONIF.STATUS_MAP.get(name, "solver_error")


def cvxpy_status(status: str) -> str:
    """The status of :func:`~tsfuzzy._solve.clarabel.run_clarabel` in cvxpy's words
    (:data:`~tsfuzzy._solve.clarabel.STOPPED_EARLY` kept as it is)."""
    return status if status == STOPPED_EARLY else clarabel_status(status)


def scs_settings(settings: dict) -> dict:
    """The keywords of ``scs.SCS`` for ``settings``, translated as cvxpy translates them
    (``eps``, ``use_indirect``)."""
    from cvxpy.reductions.solvers.conic_solvers.scs_conif import SCS as S

    return S.parse_solver_options(dict(settings))


class FastPath:
    """Clarabel on the re-parametrised data of one compiled cvxpy problem."""

    def __init__(self, prob: CvxpyProblem) -> None:
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import dims_to_solver_cones

        data, _, _ = prob.problem_data(cp.CLARABEL)
        pp = data[cp.settings.PARAM_PROB]
        if pp.P is not None or pp.lb_tensor is not None or pp.ub_tensor is not None:
            raise RuntimeError("unexpected problem form")
        reduced = pp.reduced_A
        reduced.cache(keep_zeros=True)
        if reduced.problem_data_index is None:
            raise RuntimeError("no parametric data")
        self.reduced_mat = reduced.reduced_mat.tocsr()
        indices, indptr, shape = reduced.problem_data_index
        self.nvar = nvar = pp.x.size
        self.nrows = shape[0]
        self.split = split = indptr[nvar]
        self.A_indices = np.asarray(indices[:split])
        self.A_indptr = np.asarray(indptr[:nvar + 1])
        self.b_rows = np.asarray(indices[split:])
        self.param_cols = [(p.id, pp.param_id_to_col[p.id], p.size)
                           for p in prob.problem.parameters()]
        self.const_col = pp.param_id_to_col[-1]
        self.param_size = pp.total_param_size
        self.q = np.asarray(data[cp.settings.C], dtype=float)
        self.P = sparse.csc_matrix((nvar, nvar))
        dims = data["dims"]
        self.cones = dims_to_solver_cones(dims)
        self.psd_start = int(dims.zero + dims.nonneg)
        self.psd_sizes = [int(s) for s in dims.psd]
        self.psd_ok = (not dims.soc and not dims.exp and not getattr(dims, "p3d", None)
                       and len(self.psd_sizes) == len(prob.block_constraints))
        self._A = None
        self._layout: RowLayout | None = None
        self.leaves = prob.leaves + [prob.t]
        self.slices = [(pp.var_id_to_col[leaf.id], leaf.size) for leaf in self.leaves]
        # sanity check against cvxpy's own data at the current parameter values
        A_fast, b_fast = self.data({p.id: p.value for p in prob.problem.parameters()})
        if (abs(A_fast - data[cp.settings.A]).max() > 1e-12
                or np.abs(b_fast - data[cp.settings.B]).max() > 1e-12):
            raise RuntimeError("re-parametrised data differ from cvxpy's")
        #: the bytes of the arrays built here (the cones, the leaves and the slices,
        #: a few small objects each, are counted by their headers only)
        self._nbytes = buffer_bytes(self.reduced_mat, self.A_indices, self.A_indptr,
                                    self.b_rows, self.q, self.P, self._A, self.cones,
                                    self.param_cols, self.slices, self.psd_sizes)

    def nbytes(self) -> int:
        """The bytes of the arrays and sparse matrices of this path (computed when it
        was built; the compiled cvxpy problem it reads is counted by
        :meth:`CvxpyProblem.nbytes <tsfuzzy._solve.cvxpy_path.CvxpyProblem.nbytes>`)."""
        return self._nbytes

    def data(self, values: dict[int, np.ndarray]) -> tuple[Any, np.ndarray]:
        """``(A, b)`` of Clarabel's ``A x + s = b`` at the parameter ``values``."""
        theta = np.zeros(self.param_size + 1)
        for pid, col, size in self.param_cols:
            theta[col:col + size] = np.ravel(values[pid], order="F")
        theta[self.const_col] = 1.0
        vals = self.reduced_mat @ theta
        if self._A is None:
            self._A = sparse.csc_matrix(
                (-vals[:self.split], self.A_indices, self.A_indptr),
                shape=(self.nrows, self.nvar))
            A = self._A
        else:  # the sparsity pattern is fixed: only the values change
            A = self._A
            A.data = -vals[:self.split]
        b = np.zeros(self.nrows)
        np.add.at(b, self.b_rows, vals[self.split:])
        return A, b

    def solve(self, values: dict[int, np.ndarray], settings: dict,
              early_stop: float | None = None,
              ) -> tuple[str, float, np.ndarray | None, np.ndarray | None,
                         np.ndarray | None]:
        """``(status, solve_time, x, duals, shifts)``: the block multipliers are the
        PSD cones of Clarabel's ``z``, which cvxpy lays out after the zero and nonnegative
        cones in the order of the block constraints, each in Clarabel's svec (a wrong
        reading can only fail the Farkas check). Each svec row of the blocks is divided
        by ``2**shifts[i]`` before the solve (:mod:`tsfuzzy._solve.normalise`; the
        scales of the cvxpy problem's ``W_k`` are 1 here), so the multipliers are those
        of the normalised blocks; ``shifts`` is None when the cones are not only the
        blocks' (then nothing is normalised)."""
        A, b = self.data(values)
        shifts = None
        if self.psd_ok:  # each block normalised by powers of two (normalise)
            tcol = self.slices[-1][0]
            if self._layout is None:  # the pattern of A is fixed: its rows sorted once
                self._layout = RowLayout(A, self.psd_start, self.psd_sizes, tcol)
            shifts = self._layout.shifts(A.data, b)
            A, b = normalise_rows(A, b, self.psd_start, shifts, tcol)
        status, solve_time, x, z = run_clarabel(self.P, self.q, A, b, self.cones,
                                                clarabel_settings(settings), early_stop)
        status = cvxpy_status(status)
        duals = z[self.psd_start:] if self.psd_ok and z is not None else None
        return status, solve_time, x, duals, shifts

    def value(self, k: int, x: np.ndarray) -> np.ndarray:
        """Entries of the ``k``-th variable (``k = len(specs)``: ``t``)."""
        col, size = self.slices[k]
        return x[col:col + size].reshape(self.leaves[k].shape, order="F")
