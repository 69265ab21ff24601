"""The one solve-and-certify path behind every design (private).

A design names a :class:`~tsfuzzy.methods.Method`, the model data and the solver; this
module poses the method's blocks with cvxpy, solves, reads the decision variables back,
re-evaluates every block with numpy at those numbers, recovers the gains and applies the
one acceptance rule of the book:

* a block of a *strict* family (chapter 4's eq-theo-suff, the baselines, the strict part
  of Theorem 3) must have its largest eigenvalue ``< -margin_tol``;
* a block of any other family (Theorem 3's eq-omega1, eq-qii / eq-qij, eq-xiuq,
  eq-lyapqf) must have it ``<= tol``;
* the slack matrix must be invertible. The solver's status decides nothing.

A bounded-form answer that fails the rule is passed, with the solver's dual multipliers of
the block constraints, to the Farkas check of :mod:`tsfuzzy._certify` (numpy only): the
verdict is ``"infeasible"`` if it proves that no decision variables satisfy the blocks,
``"undecided"`` otherwise. The multipliers come from Clarabel's ``z`` on the fast and
direct paths (the PSD cones, in the order of the blocks) and from cvxpy's
``dual_value`` on the cvxpy path; a wrong reading can only make the check fail.

Two problem forms exist. The *bounded* form (the global conditions: every block
``G <= t I``, every decision entry in ``[-1, 1]``, minimise ``t``; feasible iff ``t* < 0``)
keeps the model data as ``cvxpy.Parameter`` (DPP), so one compiled problem serves every
model of the same structure. The *log det* form (Theorem 3: strict blocks
``<= -eps I``, the others ``<= 0``, maximise ``log det H``) holds its data as constants.

Compiled problems live in one bounded LRU cache. With Clarabel a parametric problem is
re-solved on the fast path: cvxpy's stored parameter-to-data map (``ParamConeProg``) is
applied to the new parameter vector and Clarabel is called directly. That reads cvxpy
internals, so it is checked against cvxpy's own data when it is set up and any failure
falls back to ``problem.solve``; ``tests/test_backend.py`` compares the two on random
problems of every method.

Large bounded-form problems (at least :data:`DIRECT_MIN_ENTRIES` block entries) are not
compiled by cvxpy at all: :class:`_Direct` assembles Clarabel's data itself, by evaluating
the method's block functions on :class:`_Affine` variables (a batch of unit matrices, which
yields each block's coefficients exactly), and solves the same problem (same variables,
box and objective). cvxpy's problem is then built only if a caller asks for it
(``fast=False``, another solver); ``tests/test_backend.py`` checks the assembly against
the blocks evaluated in numpy and its answers against ``problem.solve``. The vertex values
of Theorem 2 are parameters (:func:`tsfuzzy.lmis.vertex_products`), so a sweep over the
derivative bounds re-solves one cached problem on either path.

On the direct path Clarabel is by default stopped early (:func:`early_stop_rule`): the
bounded form only has to show ``t* < 0``, and once an iterate with ``t < 0`` is nearly
feasible and close to Clarabel's dual bound, the remaining iterations (on large feasible
problems often about half of the run, which then ends "almost solved") refine a point
that already answers. The point is certified like any other; a stopped point that fails the
certificate is solved again without the stop, so a verdict is never decided by the stop.
``benchmarks/early_stop.py`` measures verdicts, times and the margin kept against full
solves.

Every solver warning is handled here and nowhere else, and no solver exception reaches a
caller: it becomes a failed :class:`Outcome`.
"""

from __future__ import annotations

import functools
import numbers
import threading
import warnings
from collections import OrderedDict, namedtuple
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from . import methods as _methods
from ._certify import (
    CoefficientMap,
    Coefficients,
    evaluate,
    farkas,
    group_variables,
    margins,
    np_bmat,
    variable_layout,
)
from .lmis import BlockLabel, VariableSpec
from .results import FEASIBLE, INFEASIBLE, UNDECIDED, FarkasCertificate

CLARABEL = "CLARABEL"
#: Options given to a solver unless the caller overrides them. SCS's own default linear
#: solver ("auto") is MKL wherever the MKL module of the scs wheel imports, and MKL takes
#: another code path on each CPU family; its bundled QDLDL gives the same answer on
#: every CPU.
SOLVER_DEFAULTS: dict[str, dict[str, Any]] = {
    "SCS": {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 5000, "linear_solver": "qdldl"},
}
CACHE_SIZE = 64
#: A small compiled problem builds its coefficient map for the Farkas check at this
#: many requests (a sweep), not for a single design.
COEF_MAP_AFTER = 3
#: Bounded-form problems with at least this many block entries (sum of the squared block
#: sizes) are assembled directly instead of compiled by cvxpy: there cvxpy's compilation
#: costs seconds and the re-assembly at each solve a small fraction of Clarabel's time.
DIRECT_MIN_ENTRIES = 2000
#: Clarabel options of the direct path unless the caller overrides them: no iterative
#: refinement of the KKT solves, and the faer factorisation on one thread (Clarabel's
#: "auto" picks faer on all cores for the largest problems, which on a shared 2-core
#: machine was slower: 14.5 s against 8.4 s at r = 6, n = 6). On random models of
#: r = 3..6 rules the statuses, iterations and verdicts were the same as with Clarabel's
#: defaults, 10-40 % faster (``benchmarks/scaling.py`` counts the verdicts against the
#: record).
DIRECT_DEFAULTS: dict[str, Any] = {"iterative_refinement_enable": False,
                                   "direct_solve_method": "faer", "max_threads": 1}
#: ``early_stop`` of the direct path unless the caller sets it (``solver_options``): stop
#: Clarabel at the first iterate whose ``t`` is negative, nearly primal feasible and
#: within this fraction of Clarabel's dual bound (see :func:`early_stop_rule`). The
#: point is then certified like any other; if it fails, the problem is solved again to
#: Clarabel's own tolerances, so a verdict is never decided by the stop. On the other
#: paths the default is ``None`` (solve to Clarabel's tolerances).
EARLY_STOP = 0.1
#: Largest relative primal residual (Clarabel's ``res_primal``) at which an iterate may
#: be stopped early.
EARLY_STOP_RES = 1e-6
#: The status of a design whose Clarabel run was stopped by :func:`early_stop_rule`.
STOPPED_EARLY = "stopped_early"

CacheInfo = namedtuple("CacheInfo", ["hits", "misses", "size", "maxsize"])


def early_stop_rule(rho: float) -> Callable[[Any], bool]:
    """Clarabel termination callback of the bounded form: stop once ``t`` is won.

    The bounded form minimises ``t`` and the condition holds iff ``t* < 0``. Once an
    iterate has ``t < 0``, relative primal residual at most :data:`EARLY_STOP_RES` and a
    duality gap ``t - d`` at most ``rho |t|`` (``d``: Clarabel's dual objective), the
    remaining iterations only refine a point that already answers the question; they
    are skipped. An iterate that never meets the rule (``t* >= 0``, or a thin margin that
    is not resolved before Clarabel's own tolerances) is not stopped: the run is the
    full one.

    Parameters
    ----------
    rho : float
        Relative gap ``(t - d) / |t|`` at which to stop, in ``(0, 1]``.

    Returns
    -------
    callable
        ``rule(info) -> bool`` for ``clarabel.DefaultSolver.set_termination_callback``.
    """
    def rule(info: Any) -> bool:
        t, d = info.cost_primal, info.cost_dual
        return bool(t < 0.0 and info.res_primal <= EARLY_STOP_RES
                    and t - d <= rho * abs(t))
    return rule


def early_stop_option(options: dict, solver: str) -> tuple[float | None, dict]:
    """Split tsfuzzy's ``early_stop`` from the solver's own options.

    Returns ``(rho, rest)``: ``rho`` is the value given (``None``: no stop, accepted by
    every solver and form) or, if none is given, the string ``"default"`` (the direct
    path's :data:`EARLY_STOP`, no early stop elsewhere).

    Raises
    ------
    ValueError
        If ``early_stop`` is not None or a number in ``(0, 1]``, or is a number given to
        a solver other than Clarabel.
    """
    rest = dict(options)
    if "early_stop" not in rest:
        return "default", rest  # type: ignore[return-value]
    rho = rest.pop("early_stop")
    if rho is None:
        return None, rest
    if solver != CLARABEL:
        raise ValueError(f"solver_options 'early_stop' is an option of Clarabel's runs; "
                         f"{solver} takes only None")
    if isinstance(rho, bool) or not isinstance(rho, numbers.Real) or not 0 < rho <= 1:
        raise ValueError(f"solver_options 'early_stop' must be None or a number in (0, 1], "
                         f"got {rho!r}")
    return float(rho), rest


def solver_name(solver: Any) -> str:
    """``None`` -> Clarabel; a name of an installed cvxpy solver, upper-cased; or raise."""
    if solver is None:
        return CLARABEL
    if not isinstance(solver, str):
        raise TypeError(f"solver must be a cvxpy solver name such as 'SCS', or None, got "
                        f"{type(solver).__name__}")
    name = solver.upper()
    if name not in cp.installed_solvers():
        raise ValueError(f"solver {solver!r} is not installed; cvxpy has "
                         f"{sorted(cp.installed_solvers())}")
    return name


# -- the problem a design asks for ------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Formulation:
    """What to compile: a method at sizes ``(r, n, m)``, its data and its form.

    ``parameters`` names the data entries that are ``cvxpy.Parameter`` (their shapes are
    read from the first values); every other entry of ``data`` is a constant and must be
    part of ``structure`` (the cache key) unless ``cache`` is False.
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
    svec: bool = False              # symmetric variables by their upper triangle
    cache: bool = True
    #: per family, one constant matrix ``D`` per block (or None): the block is posed as
    #: ``D G D`` (a congruence: the same condition, better scaled); the certificate
    #: always re-evaluates the unscaled ``G``. Constant data: only with ``cache=False``.
    congruence: dict | None = None

    def key(self) -> tuple:
        return (self.method.name, self.r, self.n, self.m, self.objective, self.eps,
                self.svec, self.parameters) + self.structure


def model_data(model: Any, alpha: float | None) -> dict:
    """``A``, ``B``, ``alpha A``, ``alpha B`` (lists of r arrays) and ``alpha``."""
    a = 0.0 if alpha is None else float(alpha)
    return {"A": list(model.A), "B": list(model.B), "aA": [a * x for x in model.A],
            "aB": [a * x for x in model.B], "alpha": a}


@functools.lru_cache(maxsize=32)
def _duplication(n: int) -> np.ndarray:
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


# -- compiled problems ------------------------------------------------------------------

class _Compiled:
    """One cvxpy problem of a :class:`Formulation`, re-solvable with new parameters."""

    def __init__(self, form: Formulation) -> None:
        self.lock = threading.Lock()
        self.form = form
        self.specs = form.method.variables(form.r, form.n, form.m)
        self.fast: _FastPath | None = None
        self.fast_error = ""
        self._problem: cp.Problem | None = None
        #: the direct assembly (no cvxpy) of the bounded form with Clarabel, used for
        #: large problems (see :data:`DIRECT_MIN_ENTRIES`)
        self.direct: _Direct | None = None
        if form.objective == "bounded" and form.svec and form.congruence is None:
            try:
                self.direct = _Direct(self)
            except Exception:  # noqa: BLE001 - any failure means: compile with cvxpy
                self.direct = None
        self.auto_direct = (self.direct is not None
                            and self.direct.entries >= DIRECT_MIN_ENTRIES)
        self._coef_lock = threading.Lock()
        self._coef_requests = 0
        self._coef_map: CoefficientMap | None = None
        self._coef_map_failed = False
        if not self.auto_direct:
            self._build()

    def coefficients(self, data: dict) -> Coefficients:
        """The blocks' coefficients at ``data`` for the Farkas check.

        Evaluated with numpy (``tsfuzzy._certify``); from the :data:`COEF_MAP_AFTER`-th
        request on, a small parametric problem builds a
        :class:`~tsfuzzy._certify.CoefficientMap` (the coefficients as an affine
        function of the parameter data) and serves every data with the same constants
        from it.
        """
        f = self.form
        with self._coef_lock:
            self._coef_requests += 1
            cmap = self._coef_map
            if (cmap is None and not self._coef_map_failed and f.parameters
                    and not self.auto_direct and self._coef_requests >= COEF_MAP_AFTER):
                try:
                    cmap = self._coef_map = CoefficientMap(f.method, f.data, f.parameters,
                                                           f.r, f.n, f.m)
                except ValueError:
                    self._coef_map_failed = True
        if cmap is not None and cmap.matches(data):
            return cmap(data, check=False)
        return Coefficients.of_method(f.method, data, f.r, f.n, f.m)

    @property
    def problem(self) -> cp.Problem:
        """The cvxpy problem, compiled when first needed."""
        if self._problem is None:
            self._build()
        return self._problem

    def _build(self) -> None:
        form = self.form
        self.params: dict[int, tuple] = {}  # parameter id -> its path in the data
        data = {k: self._parameter(k, v) if k in form.parameters else v
                for k, v in form.data.items()}
        self.leaves: list[cp.Variable] = []
        V = group_variables(self.specs, self._variable)
        self.t = cp.Variable(name="t") if form.objective == "bounded" else None
        constraints = self._constraints(form.method.blocks(V, data, cp.bmat))
        self.block_constraints = list(constraints)
        if form.objective == "bounded":
            for leaf in self.leaves:
                constraints += [leaf <= 1, leaf >= -1]
            problem = cp.Problem(cp.Minimize(self.t), constraints)
        else:
            problem = cp.Problem(cp.Maximize(cp.log_det(V["H"])), constraints)
        if form.parameters and not problem.is_dpp():  # pragma: no cover - a bug
            raise RuntimeError("internal error: the LMI problem is not DPP")
        self._problem = problem

    def _parameter(self, name: str, value: Any, path: tuple = ()) -> Any:
        """Parameters shaped like ``value``: an array, a list or a dict of those."""
        path = path or (name,)
        if isinstance(value, dict):
            return {k: self._parameter(name, v, path + (k,)) for k, v in value.items()}
        if isinstance(value, list):
            return [self._parameter(name, v, path + (i,)) for i, v in enumerate(value)]
        arr = np.asarray(value, dtype=float)
        p = cp.Parameter(arr.shape, nonneg=bool(name in ("alpha", "phi")))
        self.params[p.id] = path
        return p

    def _variable(self, spec: VariableSpec) -> Any:
        rows, cols = spec.shape
        if spec.symmetric and self.form.svec:
            leaf = cp.Variable(rows * (rows + 1) // 2)
            expr = cp.reshape(_duplication(rows) @ leaf, (rows, rows), order="F")
        else:
            leaf = cp.Variable((rows, cols), symmetric=spec.symmetric)
            expr = leaf
        self.leaves.append(leaf)
        return expr

    def _constraints(self, families: dict) -> list:
        out = []
        strict = self.form.method.strict
        congruence = self.form.congruence or {}
        for fam, blocks in families.items():
            scale = congruence.get(fam) or [None] * len(blocks)
            for (_, G), D in zip(blocks, scale, strict=True):
                if D is not None:
                    G = D @ G @ D
                s = G.shape[0]
                if self.form.objective == "bounded":
                    out.append(self.t * np.eye(s) - G >> 0 if self.form.svec
                               else self.t * np.eye(s) - 0.5 * (G + G.T) >> 0)
                elif fam in strict:
                    out.append(0.5 * (G + G.T) << -self.form.eps * np.eye(s))
                else:
                    out.append(0.5 * (G + G.T) << 0)
        return out

    def parameter_values(self, data: dict) -> dict[int, np.ndarray]:
        """Map parameter ids to their values in ``data``."""
        self.problem  # noqa: B018 - compiles the cvxpy problem (and its parameters)
        out = {}
        for pid, path in self.params.items():
            v = data
            for step in path:
                v = v[step]
            out[pid] = np.asarray(v, dtype=float)
        return out

    def set_parameters(self, values: dict[int, np.ndarray]) -> None:
        for p in self.problem.parameters():
            p.value = values[p.id]

    def solve(self, data: dict, solver: str, options: dict, fast: bool = True,
              direct: bool | None = None, early_stop: float | None | str = "default",
              ) -> tuple:
        """``(status, solve_time, objective, values, message, duals, coefficients)``;
        never raises.

        ``duals`` are the multipliers of the block constraints: a list of matrices (cvxpy
        path), their ``svec`` stacked in the order of the blocks (the PSD part of
        Clarabel's dual vector), or None if the solver gave none; ``coefficients`` the
        direct path's assembly (None on the other paths).

        With Clarabel and ``fast``, the bounded form is solved through the direct
        assembly if ``direct`` (``None``: if the problem is large) and otherwise through
        cvxpy's parameter map; ``fast=False`` always calls cvxpy's ``problem.solve``.
        ``early_stop`` (see :func:`early_stop_rule`) applies to the two Clarabel calls of
        our own; ``"default"`` means :data:`EARLY_STOP` on the direct path, ``None``
        elsewhere.
        """
        opts = dict(options)
        if direct is None:
            direct = self.auto_direct
        with self.lock:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    if fast and solver == CLARABEL and direct and self.direct is not None:
                        rho = EARLY_STOP if early_stop == "default" else early_stop
                        status, solve_time, x, duals, coef = self.direct.solve(data, opts,
                                                                               rho)
                        return self._read(status, solve_time, x, self.direct.value,
                                          duals, coef)
                    values_in = self.parameter_values(data)
                    if fast and solver == CLARABEL and self.form.svec and self.params:
                        path = self._fast_path(values_in)
                        if path is not None:
                            rho = None if early_stop == "default" else early_stop
                            status, solve_time, x, duals = path.solve(values_in, opts,
                                                                      rho)
                            return self._read(status, solve_time, x, path.value, duals)
                    return self._solve_cvxpy(values_in, solver, opts)
            except Exception as exc:  # noqa: BLE001 - no solver exception reaches a caller
                return "solver_error", float("nan"), float("nan"), None, \
                    f"the solver failed ({solver}): {type(exc).__name__}: {exc}", None, None

    def _fast_path(self, values_in: dict) -> _FastPath | None:
        if self.fast is None and not self.fast_error:
            self.set_parameters(values_in)
            try:
                self.fast = _FastPath(self)
            except Exception as exc:  # noqa: BLE001 - any failure means: use problem.solve
                self.fast_error = f"{type(exc).__name__}: {exc}"
        return self.fast

    def _solve_cvxpy(self, values_in: dict, solver: str, opts: dict) -> tuple:
        self.set_parameters(values_in)
        # cvxpy warm-starts by default from the previous solve of this compiled problem,
        # which would make an answer depend on the order of the calls
        warm = bool(opts.pop("warm_start", False))
        self.problem.solve(solver=solver, warm_start=warm, **opts)
        status = str(self.problem.status)
        stats = self.problem.solver_stats
        solve_time = float(stats.solve_time) if stats is not None and \
            stats.solve_time is not None else float("nan")
        duals = [c.dual_value for c in self.block_constraints]
        if any(z is None for z in duals):
            duals = None
        if any(leaf.value is None for leaf in self.leaves):
            return self._read(status, solve_time, None, None, duals)
        leaves = self.leaves + [self.t]
        return self._read(status, solve_time, True,
                          lambda k, _: np.asarray(leaves[k].value, dtype=float), duals)

    def _read(self, status: str, solve_time: float, x: Any, value: Callable | None,
              duals: list | None = None, coef: Coefficients | None = None) -> tuple:
        if x is None:
            return status, solve_time, float("nan"), None, \
                f"the solver returned no point (status {status})", duals, coef
        values: dict[str, Any] = {}
        for k, spec in enumerate(self.specs):
            val = np.array(value(k, x), dtype=float)
            if spec.symmetric:
                if self.form.svec:
                    val = (_duplication(spec.shape[0]) @ val).reshape(spec.shape, order="F")
                else:
                    val = 0.5 * (val + val.T)
            if spec.index is None:
                values[spec.name] = val
            else:
                values.setdefault(spec.name, []).append(val)
        values = {k: (np.stack(v) if isinstance(v, list) else v) for k, v in values.items()}
        if not all(np.all(np.isfinite(v)) for v in values.values()):
            return status, solve_time, float("nan"), None, \
                f"the solver returned NaN (status {status})", duals, coef
        t_opt = float("nan") if self.form.objective != "bounded" else \
            float(np.asarray(value(len(self.specs), x)).reshape(-1)[0])
        return status, solve_time, t_opt, values, "", duals, coef


class _FastPath:
    """Re-solve a compiled DPP problem by calling Clarabel on re-parametrised data.

    cvxpy stores, for a DPP problem, a sparse map from the parameter vector to the
    values of the solver's constraint matrix (with a fixed sparsity pattern). Applying
    it is one sparse product; everything else about the data (cones, objective) is
    fixed for the compiled structure.
    """

    def __init__(self, prob: _Compiled) -> None:
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import dims_to_solver_cones
        from scipy import sparse

        self._sparse = sparse
        data, _, _ = prob.problem.get_problem_data(cp.CLARABEL)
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
        self.leaves = prob.leaves + [prob.t]
        self.slices = [(pp.var_id_to_col[leaf.id], leaf.size) for leaf in self.leaves]
        # sanity check against cvxpy's own data at the current parameter values
        A_fast, b_fast = self.data({p.id: p.value for p in prob.problem.parameters()})
        if (abs(A_fast - data[cp.settings.A]).max() > 1e-12
                or np.abs(b_fast - data[cp.settings.B]).max() > 1e-12):
            raise RuntimeError("re-parametrised data differ from cvxpy's")

    def data(self, values: dict[int, np.ndarray]) -> tuple[Any, np.ndarray]:
        theta = np.zeros(self.param_size + 1)
        for pid, col, size in self.param_cols:
            theta[col:col + size] = np.ravel(values[pid], order="F")
        theta[self.const_col] = 1.0
        vals = self.reduced_mat @ theta
        if self._A is None:
            self._A = self._sparse.csc_matrix(
                (-vals[:self.split], self.A_indices, self.A_indptr),
                shape=(self.nrows, self.nvar))
            A = self._A
        else:  # the sparsity pattern is fixed: only the values change
            A = self._A
            A.data = -vals[:self.split]
        b = np.zeros(self.nrows)
        np.add.at(b, self.b_rows, vals[self.split:])
        return A, b

    def solve(self, values: dict[int, np.ndarray], opts: dict,
              early_stop: float | None = None,
              ) -> tuple[str, float, np.ndarray | None, list | None]:
        """``(status, solve_time, x, duals)``: the block multipliers are the PSD cones of
        Clarabel's ``z``, which cvxpy lays out after the zero and nonnegative cones in the
        order of the block constraints (a wrong reading can only fail the Farkas check)."""
        A, b = self.data(values)
        status, solve_time, x, z = _run_clarabel(self.P, self.q, A, b, self.cones, opts,
                                                 early_stop)
        # cvxpy lays out the PSD cones in the order of the block constraints, each in
        # Clarabel's svec: the stacked svec of the block multipliers
        duals = z[self.psd_start:] if self.psd_ok and z is not None else None
        return status, solve_time, x, duals

    def value(self, k: int, x: np.ndarray) -> np.ndarray:
        """Entries of the ``k``-th variable (``k = len(specs)``: ``t``)."""
        col, size = self.slices[k]
        return x[col:col + size].reshape(self.leaves[k].shape, order="F")


# -- direct assembly of the conic data (no cvxpy) ---------------------------------------

def _run_clarabel(P: Any, q: np.ndarray, A: Any, b: np.ndarray, cones: list, opts: dict,
                  early_stop: float | None,
                  ) -> tuple[str, float, np.ndarray | None, np.ndarray | None]:
    """One Clarabel run of our own data: ``(status, solve_time, x, z)`` (None if absent).

    ``opts`` are Clarabel's options (parsed as cvxpy does); the run is stopped by
    :func:`early_stop_rule` if ``early_stop`` is a number.
    """
    import clarabel
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL as CONIF

    solver = clarabel.DefaultSolver(P, q, A, b, cones, CONIF.parse_solver_opts(False, opts))
    if early_stop is not None:
        solver.set_termination_callback(early_stop_rule(early_stop))
    sol = solver.solve()
    name = str(sol.status)
    status = STOPPED_EARLY if name == "CallbackTerminated" else \
        CONIF.STATUS_MAP.get(name, "solver_error")
    x = np.asarray(sol.x, dtype=float) if sol.x is not None else None
    if x is not None and (x.size != q.size or not np.all(np.isfinite(x))):
        x = None
    z = np.asarray(sol.z, dtype=float) if sol.z is not None else None
    if z is not None and (z.size != b.size or not np.all(np.isfinite(z))):
        z = None
    return status, float(sol.solve_time), x, z


class _Direct:
    """The bounded form's conic data assembled with numpy, solved by Clarabel directly.

    Every block is evaluated once on affine variables (``tsfuzzy._certify.Coefficients``:
    the unit basis of the decision entries), which gives its coefficients exactly; the
    symmetric parts, in Clarabel's ``svec``, are the rows of ``A`` in ``A x + s = b``, with
    ``-svec(I)`` in the column of ``t`` and the box ``|x| <= 1`` above them. This is the
    problem the cvxpy path compiles (same variables, same box, same objective ``min t``),
    without cvxpy's per-expression compilation, which dominates at scale. The same
    coefficients serve the Farkas check of an infeasible answer.
    """

    def __init__(self, prob: _Compiled) -> None:
        import clarabel
        from scipy import sparse

        self._clarabel = clarabel
        self._sparse = sparse
        self.form = prob.form
        self.specs = prob.specs
        self.offsets, self.nx = variable_layout(self.specs)  # t is x[nx]
        self.nvar = self.nx + 1
        zeros = group_variables(self.specs, lambda spec: np.zeros(spec.shape))
        self.entries = sum(G.shape[0] ** 2 for blocks in
                           self.form.method.blocks(zeros, self.form.data, np_bmat).values()
                           for _, G in blocks)

    def assemble(self, data: dict) -> tuple[Any, np.ndarray, list, Coefficients]:
        """``(A, b, cones, coefficients)`` of the bounded form at ``data``."""
        f = self.form
        coef = Coefficients.of_method(f.method, data, f.r, f.n, f.m)
        nx, sp = self.nx, self._sparse
        box = sp.vstack([sp.eye(nx, self.nvar), -sp.eye(nx, self.nvar)])
        diag = np.flatnonzero(coef.diag)  # -t on the diagonal of every block
        tcol = sp.csr_matrix((-np.ones(len(diag)), (diag, np.zeros(len(diag), dtype=int))),
                             shape=(coef.nrows, 1))
        A = sp.vstack([box, sp.hstack([coef.A, tcol])]).tocsc()
        b = np.concatenate([np.ones(2 * nx), -coef.b0])
        cones = [self._clarabel.NonnegativeConeT(2 * nx)] + \
            [self._clarabel.PSDTriangleConeT(s) for s in coef.sizes]
        return A, b, cones, coef

    def data(self, data: dict) -> tuple[Any, np.ndarray, list]:
        """``(A, b, cones)`` of the bounded form at ``data``."""
        return self.assemble(data)[:3]

    def solve(self, data: dict, opts: dict, early_stop: float | None = None,
              ) -> tuple[str, float, np.ndarray | None, list | None, Coefficients]:
        """``(status, solve_time, x, duals, coefficients)`` of one Clarabel run."""
        A, b, cones, coef = self.assemble(data)
        q = np.zeros(self.nvar)
        q[self.nx] = 1.0
        P = self._sparse.csc_matrix((self.nvar, self.nvar))
        status, solve_time, x, z = _run_clarabel(P, q, A, b, cones,
                                                 {**DIRECT_DEFAULTS, **opts}, early_stop)
        # the PSD cones' part of Clarabel's z is the svec of the block multipliers,
        # stacked in the rows of the coefficients
        duals = None if z is None else z[2 * self.nx:]
        return status, solve_time, x, duals, coef

    def value(self, k: int, x: np.ndarray) -> np.ndarray:
        """Entries of the ``k``-th variable (``svec`` for a symmetric one) or of ``t``."""
        if k == len(self.specs):
            return x[self.nx:self.nx + 1]
        o, size = self.offsets[k]
        spec = self.specs[k]
        v = x[o:o + size]
        return v if spec.symmetric else v.reshape(spec.shape, order="F")


# -- the cache --------------------------------------------------------------------------

_cache: OrderedDict[tuple, _Compiled] = OrderedDict()
_cache_lock = threading.Lock()
_stats = {"hits": 0, "misses": 0}


def compiled(form: Formulation) -> _Compiled:
    """The compiled problem of ``form``, from the cache or built (and cached)."""
    if not form.cache:
        with _cache_lock:
            _stats["misses"] += 1
        return _Compiled(form)
    key = form.key()
    with _cache_lock:
        if key in _cache:
            _cache.move_to_end(key)
            _stats["hits"] += 1
            return _cache[key]
        _stats["misses"] += 1
    prob = _Compiled(form)
    with _cache_lock:
        _cache[key] = prob
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return prob


def clear_cache() -> None:
    with _cache_lock:
        _cache.clear()
        _stats.update(hits=0, misses=0)


def cache_info() -> CacheInfo:
    with _cache_lock:
        return CacheInfo(_stats["hits"], _stats["misses"], len(_cache), CACHE_SIZE)


# -- the numpy certificate --------------------------------------------------------------

@dataclass
class Outcome:
    """A solved and certified condition: what every design result is made of."""

    status: str
    solve_time: float
    objective: float
    values: dict = field(default_factory=dict)
    message: str = ""
    margin: float = float("nan")
    block_margins: dict = field(default_factory=dict)
    family_margins: dict = field(default_factory=dict)
    K: np.ndarray | None = None
    L: np.ndarray | None = None
    P: np.ndarray | None = None
    verdict: str = UNDECIDED
    infeasibility: FarkasCertificate | None = None

    @property
    def feasible(self) -> bool:
        """Whether the numbers passed the acceptance rule (``verdict == "feasible"``)."""
        return self.verdict == FEASIBLE


def _accept(out: Outcome, method: _methods.Method, margin_tol: float, tol: float) -> None:
    """The acceptance rule: strict families ``< -margin_tol``, the others ``<= tol``."""
    strict = [f for f in out.family_margins if f in method.strict]
    out.margin = max(out.family_margins[f] for f in strict)
    worst_strict = max((lab for lab in out.block_margins if _family_of(lab, method) in strict),
                       key=out.block_margins.get)
    loose = [f for f in out.family_margins
             if f not in method.strict and out.family_margins[f] > tol]
    if out.message:
        return
    if not out.margin < -margin_tol:
        out.message = (f"not certified feasible: the largest LMI eigenvalue is "
                       f"{out.margin:.3g} "
                       f"(block {worst_strict}) with solver status {out.status}; "
                       f"feasibility needs < {-margin_tol:g}")
    elif loose:
        out.message = ("not certified feasible: " + ", ".join(
            f"{f} margin {out.family_margins[f]:.3g}" for f in loose)
            + f" > tol = {tol:g} (solver status {out.status})")
    else:
        out.verdict = FEASIBLE


def _family_of(label: BlockLabel, method: _methods.Method) -> str:
    return label.group if label.group is not None else method.strict[0]


def solve_and_certify(form: Formulation, solver: str, options: dict, *,
                      margin_tol: float, tol: float = 0.0, fast: bool = True,
                      direct: bool | None = None) -> Outcome:
    """Compile (or reuse), solve, read back, re-evaluate with numpy, recover, decide.

    A run stopped early (:func:`early_stop_rule`) whose point is not certified is
    solved again without the stop; its ``solve_time`` is then the sum of both runs.

    Raises
    ------
    ValueError
        If ``options`` holds an invalid ``early_stop`` (:func:`early_stop_option`), or
        one for the log det form.
    """
    rho, opts = early_stop_option(options, solver)
    if rho not in ("default", None) and form.objective != "bounded":
        raise ValueError("solver_options 'early_stop' applies to the bounded form of the "
                         "global conditions only, not to Theorem 3's log det problem")
    prob = compiled(form)
    first = prob.solve(form.data, solver, opts, fast=fast, direct=direct, early_stop=rho)
    if first[0] == STOPPED_EARLY:
        out = _outcome(form, *first, margin_tol=margin_tol, tol=tol, farkas_check=False)
        if out.feasible:
            return out
        again = prob.solve(form.data, solver, opts, fast=fast, direct=direct,
                           early_stop=None)
        out = _outcome(form, *again, margin_tol=margin_tol, tol=tol, prob=prob)
        out.solve_time += first[1]
        return out
    return _outcome(form, *first, margin_tol=margin_tol, tol=tol, prob=prob)


def _outcome(form: Formulation, status: str, solve_time: float, t_opt: float,
             values: dict | None, message: str, duals: list | None = None,
             coef: Coefficients | None = None, *, margin_tol: float, tol: float,
             farkas_check: bool = True, prob: _Compiled | None = None) -> Outcome:
    """Read back, re-evaluate with numpy, recover and decide one solver answer.

    The verdict is ``"feasible"`` if the numbers pass :func:`_accept`; otherwise, for the
    bounded form, ``"infeasible"`` if the multipliers pass the Farkas check
    (``tsfuzzy._certify.farkas``), else ``"undecided"``.
    """
    method, r, n, m = form.method, form.r, form.n, form.m
    nan_g = np.full((r, m, n), np.nan)
    out = Outcome(status, solve_time, t_opt, values or {}, message,
                  K=nan_g, L=nan_g.copy() if method.derivative_gain else np.zeros((r, m, n)),
                  P=np.full((r, n, n), np.nan))
    if values is not None:
        _primal(out, form, values, margin_tol, tol)
    if not out.feasible and farkas_check and form.objective == "bounded":
        _infeasibility(out, form, duals, coef, prob)
    return out


def _infeasibility(out: Outcome, form: Formulation, duals: list | None,
                   coef: Coefficients | None, prob: _Compiled | None = None) -> None:
    """Run the Farkas check on the multipliers and set the verdict and message."""
    if form.congruence is not None:  # pragma: no cover - the bounded forms have none
        out.infeasibility = FarkasCertificate(False, "the blocks are posed scaled")
    else:
        if coef is None and duals is not None:
            coef = prob.coefficients(form.data) if prob is not None else \
                Coefficients.of_method(form.method, form.data, form.r, form.n, form.m)
        out.infeasibility = farkas(coef, duals)
    cert = out.infeasibility
    if cert.certified:
        out.verdict = INFEASIBLE
        out.message = ("certified infeasible: the solver's multipliers, projected onto the "
                       "equations of a Farkas certificate, are proven positive definite, so "
                       "no decision variables satisfy the blocks (see infeasibility)")
    else:
        note = f"undecided: no Farkas certificate ({cert.message})"
        out.message = f"{out.message}; {note}" if out.message else note


def _primal(out: Outcome, form: Formulation, values: dict, margin_tol: float,
            tol: float) -> None:
    """Re-evaluate the blocks at ``values``, recover the gains, apply :func:`_accept`."""
    method, r, n, m = form.method, form.r, form.n, form.m
    nan_g = np.full((r, m, n), np.nan)
    families = evaluate(method, values, form.data, r, n, m)
    grouped = len(families) > 1
    for fam, blocks in families.items():
        bm = margins(blocks)
        out.block_margins.update({(lab.in_group(fam) if grouped else lab): v
                                  for lab, v in bm.items()})
        out.family_margins[fam] = max(bm.values()) if bm else float("-inf")
    try:
        out.K, out.L, out.P = method.recover(values, r, n, m)
    except np.linalg.LinAlgError:
        out.L = nan_g.copy()
        out.message = "the returned slack matrix is singular: no gains can be recovered"
    _accept(out, method, margin_tol, tol)
