"""Controller designs and their certificates: the paper's Theorem 2 and two baselines.

Each design poses its LMI condition in a bounded form whose optimum measures how
feasible it is, solves it with Clarabel through cvxpy, and certifies the answer
independently of the solver's status:

* every LMI block ``G`` is posed as ``G <= t I``; every entry of every decision variable
  is bounded by 1 (the conditions are homogeneous, so this normalisation loses
  nothing), and ``t`` is minimised. The condition is feasible iff ``t* < 0``;
* at the returned numbers each block is re-evaluated with numpy, and the design is
  reported ``feasible`` only if the largest eigenvalue over all blocks (the ``margin``)
  is below ``-margin_tol``. A solver exception or failure becomes a ``Design`` with
  ``feasible=False`` and the reason in ``message``.

Problems with the same structure (method, r, n, m, polytope vertices) are compiled once
and re-solved with new model data through ``cvxpy.Parameter`` (DPP); ``alpha`` and the
null-sum bounds ``phi`` are parameters too.

:func:`check_decrease` is a second, sampling-based certificate that uses only the
recovered ``K``, ``L`` and ``P``: ``A_cl' P(h) + P(h) A_cl + P(hdot) < 0`` and ``P(h) > 0``.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from . import lmis
from ._validation import bound_vector, integer, positive_scalar, real_array
from .models import TSModel
from .polytope import derivative_vertices

__all__ = [
    "DecreaseCheck",
    "Design",
    "check_decrease",
    "clear_problem_cache",
    "design_flf_nullsum",
    "design_global",
    "design_quadratic",
    "evaluate_blocks",
    "problem_cache_info",
]

MARGIN_TOL = 1e-9
_CACHE_SIZE = 64


# -- result objects ---------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Design:
    """Result of an LMI design.

    Attributes
    ----------
    method : str
        ``"quadratic"``, ``"nullsum"``, ``"global"`` or ``"global-noL"``.
    feasible : bool
        True only if the numpy re-evaluation of every LMI block at the returned numbers
        gives a largest eigenvalue ``margin < -margin_tol``.
    K : (r, m, n) ndarray
        PDC gains, ``u = sum_i h_i K_i x + ...`` (NaN if the solver returned nothing).
    L : (r, m, n) ndarray
        Derivative gains, ``L(hdot) = sum_k hdot_k L_k`` (zeros without derivative gain).
    P : (r, n, n) ndarray
        Lyapunov matrices, ``V = x' P(h) x`` (all equal for the quadratic design).
    margin : float
        Largest eigenvalue over every LMI block (the condition asks for all < 0), or
        ``nan`` when there are no numbers to evaluate.
    status : str
        The solver's status, or ``"solver_error"``.
    solve_time : float
        Clarabel's own solve time in seconds (``nan`` on a solver error).
    wall_time : float
        Wall time of the whole design call in seconds (set-up, solve and certificate).
    objective : float
        The optimal ``t`` of the bounded form (``nan`` if none).
    variables : dict of str to ndarray
        The raw decision variables (``T``, ``R``, ``S``, ``U``, ``Y``, or ``X``, ``M``), each a
        single array or a stacked ``(r, ...)`` array.
    block_margins : dict of str to float
        Largest eigenvalue of each LMI block, by label.
    message : str
        Why a design is infeasible, or ``""``.
    alpha : float or None
        The scalar of Theorem 1 (None for the quadratic design).
    vertices : (p, r) ndarray or None
        The derivative vertices the condition was posed on.
    model : TSModel
        The model the design was made for.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> d = tsf.design_quadratic(tsf.examples.stabilization_example(0.0, 1.0))
    >>> d.method, d.feasible, d.K.shape, d.L.shape, d.P.shape
    ('quadratic', True, (2, 1, 2), (2, 1, 2), (2, 2, 2))
    >>> bool(np.allclose(d.P[0], d.P[1])), bool(d.margin < 0)
    (True, True)
    >>> d.K_of([0.5, 0.5]).shape, d.control([1.0, 0.0], hdot=[0.0, 0.0], h=[0.5, 0.5]).shape
    ((1, 2), (1,))
    """

    method: str
    feasible: bool
    K: np.ndarray
    L: np.ndarray
    P: np.ndarray
    margin: float
    status: str
    solve_time: float
    wall_time: float
    objective: float
    variables: dict[str, np.ndarray]
    block_margins: dict[str, float]
    message: str
    alpha: float | None
    vertices: np.ndarray | None
    model: TSModel = field(repr=False)

    def __repr__(self) -> str:
        return (f"Design(method={self.method!r}, feasible={self.feasible}, "
                f"margin={self.margin:.3g}, status={self.status!r}, "
                f"r={self.model.r}, n={self.model.n}, m={self.model.m})")

    def _require_numbers(self) -> None:
        if np.isnan(self.K).any():
            raise ValueError(f"this {self.method} design has no gains ({self.message or self.status})")

    def K_of(self, h: ArrayLike) -> np.ndarray:
        """``K(h) = sum_i h_i K_i``, shape (m, n)."""
        self._require_numbers()
        return np.tensordot(self.model._weights("h", h), self.K, axes=1)

    def L_of(self, hdot: ArrayLike) -> np.ndarray:
        """``L(hdot) = sum_k hdot_k L_k``, shape (m, n)."""
        self._require_numbers()
        return np.tensordot(self.model._weights("hdot", hdot), self.L, axes=1)

    def P_of(self, h: ArrayLike) -> np.ndarray:
        """``P(h) = sum_i h_i P_i``, shape (n, n); also used for ``P(hdot)``."""
        self._require_numbers()
        return np.tensordot(self.model._weights("h", h), self.P, axes=1)

    def control(self, x: ArrayLike, hdot: ArrayLike, h: ArrayLike | None = None) -> np.ndarray:
        """The control law ``u = [K(h) + L(hdot)] x`` (the paper's eq. newPDC).

        Parameters
        ----------
        x : (n,) array_like
            State.
        hdot : (r,) array_like
            Time derivative of the membership grades (ignored when ``L = 0``, but its
            shape is still checked).
        h : (r,) array_like, optional
            Membership grades; by default ``model.memberships(x)``.

        Returns
        -------
        (m,) ndarray

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> d = tsf.design_global(tsf.examples.stabilization_example(8.0, 1.4), alpha=0.04,
        ...                       phi=1.0)
        >>> u = d.control([1.0, 0.0], hdot=[0.5, -0.5], h=[0.5, 0.5])
        >>> u.shape, bool(u[0] == (d.K_of([0.5, 0.5]) + d.L_of([0.5, -0.5]))[0, 0])
        ((1,), True)
        """
        x = self.model._state(x)
        if h is None:
            h = self.model.memberships(x)
        return (self.K_of(h) + self.L_of(hdot)) @ x


@dataclass(frozen=True)
class DecreaseCheck:
    """Outcome of :func:`check_decrease`.

    Attributes
    ----------
    ok : bool
        Both ``max_decrease < 0`` and ``min_P > 0``.
    max_decrease : float
        Largest eigenvalue of ``A_cl' P(h) + P(h) A_cl + P(hdot)`` over the samples.
    min_P : float
        Smallest eigenvalue of ``P(h)`` over the samples.
    n_h : int
        Number of membership vectors ``h`` sampled.
    n_hdot : int
        Number of derivative vectors ``hdot`` (the polytope's vertices).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> d = tsf.design_global(tsf.examples.stabilization_example(8.0, 1.4), alpha=0.04, phi=1.0)
    >>> c = tsf.check_decrease(d, n_samples=20)
    >>> c.ok, c.n_h, c.n_hdot  # 2 vertices + 1 edge midpoint + 20 random h; 2 vertices of D_p
    (True, 23, 2)
    >>> bool(c.max_decrease < 0 < c.min_P)
    True
    """

    ok: bool
    max_decrease: float
    min_P: float
    n_h: int
    n_hdot: int


# -- compiled problems ------------------------------------------------------------------

class _Compiled:
    """One cvxpy problem in bounded form, with the model data as parameters.

    Symmetric decision matrices are parametrised by their upper triangle (a plain
    vector variable and a constant duplication map), so that every cvxpy leaf maps to a
    contiguous slice of the solver's vector. The problem is compiled once; a re-solve
    multiplies cvxpy's stored parameter-to-data map by the new parameter vector and calls
    Clarabel directly (:class:`_FastPath`), falling back to ``problem.solve`` if that
    path cannot be set up.
    """

    def __init__(self, r: int, n: int, m: int, specs: list[lmis.VariableSpec],
                 blocks_fn: Callable[..., list], extra_params: dict[str, tuple]) -> None:
        self.lock = threading.Lock()
        self.specs = specs
        self.A = [cp.Parameter((n, n), name=f"A{i}") for i in range(r)]
        self.B = [cp.Parameter((n, m), name=f"B{i}") for i in range(r)]
        self.aA = [cp.Parameter((n, n), name=f"alphaA{i}") for i in range(r)]
        self.aB = [cp.Parameter((n, m), name=f"alphaB{i}") for i in range(r)]
        self.extra = {k: cp.Parameter(shape, name=k, **kw) for k, (shape, kw) in
                      extra_params.items()}
        self.leaves: list[cp.Variable] = []
        self.vars = _make_variables(specs, self._variable)
        self.t = cp.Variable(name="t")
        constraints = []
        for _label, G in blocks_fn(self.vars, self.A, self.B, self.aA, self.aB,
                                  bmat=cp.bmat, **self.extra):
            s = G.shape[0]
            constraints.append(self.t * np.eye(s) - G >> 0)
        for leaf in self.leaves:
            constraints += [leaf <= 1, leaf >= -1]
        self.problem = cp.Problem(cp.Minimize(self.t), constraints)
        if not self.problem.is_dpp():  # pragma: no cover - a programming error
            raise RuntimeError("internal error: the LMI problem is not DPP")
        self.fast: _FastPath | None = None
        self.fast_error = ""

    def _variable(self, spec: lmis.VariableSpec) -> Any:
        name = spec.name if spec.index is None else f"{spec.name}{spec.index}"
        rows, cols = spec.shape
        if spec.symmetric:
            leaf = cp.Variable(rows * (rows + 1) // 2, name=name)
            expr = cp.reshape(_duplication(rows) @ leaf, (rows, rows), order="F")
        else:
            leaf = cp.Variable((rows, cols), name=name)
            expr = leaf
        self.leaves.append(leaf)
        return expr

    def parameter_values(self, model: TSModel, alpha: float | None,
                         extra: dict) -> dict[int, np.ndarray]:
        """Map parameter ids to the values of this model, ``alpha`` and ``extra``."""
        a = 0.0 if alpha is None else alpha
        out = {}
        for i in range(model.r):
            out[self.A[i].id] = model.A[i]
            out[self.B[i].id] = model.B[i]
            out[self.aA[i].id] = a * model.A[i]
            out[self.aB[i].id] = a * model.B[i]
        for k, val in extra.items():
            out[self.extra[k].id] = np.asarray(val, dtype=float)
        return out

    def set_parameters(self, values: dict[int, np.ndarray]) -> None:
        """Give cvxpy's parameters these values (validated by cvxpy; the slow path)."""
        for p in self.problem.parameters():
            p.value = values[p.id]


def _duplication(n: int) -> np.ndarray:
    """``D`` with ``vec(S) = D svec(S)`` (column-major ``vec``, upper-triangle ``svec``)."""
    D = np.zeros((n * n, n * (n + 1) // 2))
    k = 0
    for j in range(n):
        for i in range(j + 1):
            D[i + j * n, k] = 1.0
            D[j + i * n, k] = 1.0
            k += 1
    return D


class _FastPath:
    """Re-solve a compiled DPP problem by calling Clarabel on re-parametrised data.

    cvxpy stores, for a DPP problem, a sparse map from the parameter vector to the
    values of the solver's constraint matrix (with a fixed sparsity pattern). Applying
    it is one sparse product; everything else about the data (cones, objective) is
    fixed for the compiled structure.
    """

    def __init__(self, prob: _Compiled) -> None:
        import clarabel
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import (
            CLARABEL,
            dims_to_solver_cones,
        )
        from scipy import sparse

        self._clarabel = clarabel
        self._status_map = CLARABEL.STATUS_MAP
        self._parse_opts = CLARABEL.parse_solver_opts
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
        nvar = pp.x.size
        self.nvar = nvar
        self.nrows = shape[0]
        split = indptr[nvar]
        self.split = split
        self.A_indices = np.asarray(indices[:split])
        self.A_indptr = np.asarray(indptr[:nvar + 1])
        self.b_rows = np.asarray(indices[split:])
        self.param_cols = [(p.id, pp.param_id_to_col[p.id], p.size)
                           for p in prob.problem.parameters()]
        self.const_col = pp.param_id_to_col[-1]
        self.param_size = pp.total_param_size
        self.q = np.asarray(data[cp.settings.C], dtype=float)
        self.P = sparse.csc_matrix((nvar, nvar))
        self.cones = dims_to_solver_cones(data["dims"])
        self.slices = {}
        for leaf in prob.leaves + [prob.t]:
            col = pp.var_id_to_col[leaf.id]
            self.slices[leaf.id] = (col, leaf.size)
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
        A = self._sparse.csc_matrix((-vals[:self.split], self.A_indices, self.A_indptr),
                                    shape=(self.nrows, self.nvar))
        b = np.zeros(self.nrows)
        np.add.at(b, self.b_rows, vals[self.split:])
        return A, b

    def solve(self, values: dict[int, np.ndarray],
              opts: dict) -> tuple[str, float, np.ndarray | None]:
        A, b = self.data(values)
        settings = self._parse_opts(False, opts)
        solver = self._clarabel.DefaultSolver(self.P, self.q, A, b, self.cones, settings)
        sol = solver.solve()
        status = self._status_map.get(str(sol.status), "solver_error")
        x = np.asarray(sol.x, dtype=float) if sol.x is not None else None
        if x is not None and (x.size != self.nvar or not np.all(np.isfinite(x))):
            x = None
        return status, float(sol.solve_time), x

    def value(self, leaf: cp.Variable, x: np.ndarray) -> np.ndarray:
        col, size = self.slices[leaf.id]
        return x[col:col + size].reshape(leaf.shape, order="F")


def _make_variables(specs: list[lmis.VariableSpec], make: Callable) -> dict:
    V: dict[str, Any] = {}
    for spec in specs:
        if spec.index is None:
            V[spec.name] = make(spec)
        else:
            V.setdefault(spec.name, []).append(make(spec))
    return V


_cache: OrderedDict[tuple, _Compiled] = OrderedDict()
_cache_lock = threading.Lock()
_cache_counts = {"compiled": 0, "reused": 0}


def _compiled(key: tuple, build: Callable[[], _Compiled]) -> _Compiled:
    with _cache_lock:
        if key in _cache:
            _cache.move_to_end(key)
            _cache_counts["reused"] += 1
            return _cache[key]
    prob = build()
    with _cache_lock:
        _cache_counts["compiled"] += 1
        _cache[key] = prob
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    return prob


def clear_problem_cache() -> None:
    """Forget every compiled problem (the next design compiles afresh).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.clear_problem_cache()
    >>> tsf.design_quadratic(tsf.examples.stabilization_example(0.0, 1.0)).feasible
    True
    """
    with _cache_lock:
        _cache.clear()
        _cache_counts.update(compiled=0, reused=0)


def problem_cache_info() -> dict[str, int]:
    """What this process's cache of compiled problems holds and has done.

    The designs of this module compile one cvxpy problem per structure (method, sizes
    and derivative vertices) and re-solve it for new model data. The cache lives in each
    process: on a process pool or a Dask cluster every worker has its own (a forked worker
    starts with a copy of its parent's), so ``client.run(tsf.problem_cache_info)`` shows
    how often each worker of a Dask cluster compiled.

    Returns
    -------
    dict of str to int
        ``"compiled"``: problems compiled, ``"reused"``: designs that found their problem
        already compiled, both since the start of the process or the last
        :func:`clear_problem_cache`; ``"size"``: problems held now.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.clear_problem_cache()
    >>> model = tsf.examples.stabilization_example(0.0, 1.0)
    >>> [tsf.design_quadratic(model).feasible for _ in range(3)]
    [True, True, True]
    >>> tsf.problem_cache_info()
    {'compiled': 1, 'reused': 2, 'size': 1}
    """
    with _cache_lock:
        return {**_cache_counts, "size": len(_cache)}


# -- solving and certifying -------------------------------------------------------------

def _model(model: Any) -> TSModel:
    if not isinstance(model, TSModel):
        raise TypeError(f"model must be a tsfuzzy.TSModel, got {type(model).__name__}")
    return model


def evaluate_blocks(method: str, model: TSModel, variables: dict[str, np.ndarray],
                    alpha: float | None = None, vertices: np.ndarray | None = None,
                    phi: np.ndarray | None = None) -> list[tuple[str, np.ndarray]]:
    """Evaluate the LMI blocks of a condition with numpy.

    Parameters
    ----------
    method : {"quadratic", "nullsum", "global", "global-noL"}
    model : TSModel
    variables : dict
        Decision variables as in ``Design.variables`` (stacked arrays for families).
    alpha : float, optional
        Required for the fuzzy-Lyapunov methods.
    vertices : (p, r) ndarray, optional
        Required for ``"global"`` and ``"global-noL"``.
    phi : (r,) ndarray, optional
        Required for ``"nullsum"``.

    Returns
    -------
    list of (label, ndarray)
        Every block ``G`` of the condition (each must be ``< 0``).

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> model = tsf.examples.stabilization_example(0.0, 1.0)
    >>> d = tsf.design_quadratic(model)
    >>> blocks = tsf.evaluate_blocks("quadratic", model, d.variables)
    >>> [label for label, _ in blocks]
    ['X>0', 'N[0,0]', 'N[0,1]+N[1,0]', 'N[1,1]']
    >>> worst = max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)
    >>> bool(np.isclose(worst, d.margin))
    True
    """
    A, B = list(model.A), list(model.B)
    V = {k: (list(v) if k in ("T", "S", "U", "M") else v) for k, v in variables.items()}
    if method == "quadratic":
        return lmis.quadratic_blocks(V, A, B, _np_bmat)
    aA = [alpha * a for a in A]
    aB = [alpha * b for b in B]
    if method == "nullsum":
        return lmis.nullsum_blocks(V, A, B, aA, aB, alpha, phi, _np_bmat)
    if method in ("global", "global-noL"):
        return lmis.global_blocks(V, A, B, aA, aB, alpha, vertices, _np_bmat)
    raise ValueError(f"unknown method {method!r}")


def _margins(blocks: list[tuple[str, np.ndarray]]) -> dict[str, float]:
    """Largest eigenvalue of the symmetric part of each block (one batched call per size)."""
    by_size: dict[int, list[int]] = {}
    mats = [np.asarray(G, dtype=float) for _, G in blocks]
    for k, G in enumerate(mats):
        by_size.setdefault(G.shape[0], []).append(k)
    top = np.empty(len(mats))
    for idx in by_size.values():
        stack = np.stack([mats[k] for k in idx])
        stack = 0.5 * (stack + np.transpose(stack, (0, 2, 1)))
        top[idx] = np.linalg.eigvalsh(stack)[:, -1]
    return {label: float(v) for (label, _), v in zip(blocks, top)}


def _np_bmat(rows: list[list[np.ndarray]]) -> np.ndarray:
    """``numpy.block`` for a list of rows of 2-D arrays, without its generality (faster)."""
    return np.concatenate([np.concatenate(row, axis=1) for row in rows], axis=0)


def _solve(prob: _Compiled, model: TSModel, alpha: float | None, extra: dict[str, Any],
           solver_options: dict | None) -> tuple[str, float, float, dict | None, str]:
    """Set the parameters, solve, and return (status, solve_time, t, values, message)."""
    opts = dict(solver_options or {})
    values_in = prob.parameter_values(model, alpha, extra)
    with prob.lock:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if prob.fast is None and not prob.fast_error:
                    prob.set_parameters(values_in)
                    try:
                        prob.fast = _FastPath(prob)
                    except Exception as exc:  # noqa: BLE001 - any failure means: use the slow path
                        prob.fast_error = f"{type(exc).__name__}: {exc}"
                if prob.fast is not None:
                    status, solve_time, x = prob.fast.solve(values_in, opts)
                    if x is None:
                        return status, solve_time, float("nan"), None, \
                            f"the solver returned no point (status {status})"
                    leaf_value = lambda leaf: prob.fast.value(leaf, x)
                else:  # pragma: no cover
                    prob.set_parameters(values_in)
                    prob.problem.solve(solver=cp.CLARABEL, **opts)
                    status = str(prob.problem.status)
                    stats = prob.problem.solver_stats
                    solve_time = float(stats.solve_time) if stats and \
                        stats.solve_time is not None else float("nan")
                    if prob.t.value is None:
                        return status, solve_time, float("nan"), None, \
                            f"the solver returned no point (status {status})"
                    leaf_value = lambda leaf: np.asarray(leaf.value, dtype=float)
        except Exception as exc:  # noqa: BLE001 - no solver exception reaches the caller
            return "solver_error", float("nan"), float("nan"), None, \
                f"the solver failed: {type(exc).__name__}: {exc}"
        values: dict[str, Any] = {}
        for spec, leaf in zip(prob.specs, prob.leaves):
            val = np.array(leaf_value(leaf), dtype=float)
            if spec.symmetric:
                val = (_duplication(spec.shape[0]) @ val).reshape(spec.shape, order="F")
            if spec.index is None:
                values[spec.name] = val
            else:
                values.setdefault(spec.name, []).append(val)
        values = {k: (np.stack(v) if isinstance(v, list) else v) for k, v in values.items()}
        t_opt = float(np.asarray(leaf_value(prob.t)).reshape(-1)[0])
        return status, solve_time, t_opt, values, ""


def _finish(method: str, model: TSModel, prob: _Compiled, start: float, alpha: float | None,
            vertices: np.ndarray | None, phi: np.ndarray | None, extra: dict,
            solver_options: dict | None, margin_tol: float) -> Design:
    r, n, m = model.r, model.n, model.m
    status, solve_time, t_opt, values, message = _solve(prob, model, alpha, extra,
                                                        solver_options)
    nan = np.full
    K = nan((r, m, n), np.nan)
    L = np.zeros((r, m, n)) if method != "global" else nan((r, m, n), np.nan)
    P = nan((r, n, n), np.nan)
    margin = float("nan")
    block_margins: dict[str, float] = {}
    feasible = False
    if values is not None:
        blocks = evaluate_blocks(method, model, values, alpha=alpha, vertices=vertices,
                                 phi=phi)
        block_margins = _margins(blocks)
        margin = max(block_margins.values())
        feasible = bool(margin < -margin_tol)
        K, L, P, inv_msg = _recover(method, values, r, n, m)
        if inv_msg:
            feasible = False
            message = inv_msg
        elif not feasible:
            worst = max(block_margins, key=block_margins.get)
            message = (f"infeasible: the largest LMI eigenvalue is {margin:.3g} "
                       f"(block {worst}) with solver status {status}; feasibility needs "
                       f"< -{margin_tol:g}")
    return Design(method=method, feasible=feasible, K=K, L=L, P=P, margin=margin,
                  status=status, solve_time=solve_time, wall_time=time.perf_counter() - start,
                  objective=t_opt, variables=values or {}, block_margins=block_margins,
                  message=message, alpha=alpha, vertices=vertices, model=model)


def _recover(method: str, V: dict, r: int, n: int, m: int):
    """Gains and Lyapunov matrices from the decision variables."""
    try:
        if method == "quadratic":
            X = V["X"]
            Xinv = np.linalg.inv(X)
            K = np.stack([V["M"][j] @ Xinv for j in range(r)])
            P = np.stack([Xinv] * r)
            return K, np.zeros((r, m, n)), P, ""
        R = V["R"]
        Rinv = np.linalg.inv(R)
        K = np.stack([V["S"][j] @ Rinv for j in range(r)])
        if "U" in V:
            L = np.stack([V["U"][k] @ Rinv for k in range(r)])
        else:
            L = np.zeros((r, m, n))
        P = np.stack([Rinv.T @ V["T"][k] @ Rinv for k in range(r)])
        P = 0.5 * (P + np.transpose(P, (0, 2, 1)))
        return K, L, P, ""
    except np.linalg.LinAlgError:
        nanK = np.full((r, m, n), np.nan)
        return nanK, nanK.copy(), np.full((r, n, n), np.nan), \
            "the returned slack matrix is singular: no gains can be recovered"


def _check_common(model: Any, alpha: Any, margin_tol: float) -> tuple[TSModel, float]:
    model = _model(model)
    alpha = positive_scalar("alpha", alpha)
    positive_scalar("margin_tol", margin_tol)
    return model, alpha


# -- the three designs ------------------------------------------------------------------

def design_quadratic(model: TSModel, *, solver_options: dict | None = None,
                     margin_tol: float = MARGIN_TOL) -> Design:
    """PDC design with a common quadratic Lyapunov function.

    Finds ``X = P^{-1} > 0`` and ``M_j = K_j X`` with ``N_ii < 0`` and
    ``N_ij + N_ji < 0`` (``i < j``), where
    ``N_ij = A_i X + X A_i' + B_i M_j + M_j' B_i'`` (Tanaka and Wang's relaxed PDC
    conditions; the "quadratic" method of the paper's figure fig:stab_space).

    Parameters
    ----------
    model : TSModel
        The TS model, any ``r``, ``n``, ``m``.
    solver_options : dict, optional
        Keyword options passed to Clarabel (e.g. ``{"max_iter": 500}``).
    margin_tol : float, optional
        The design is feasible if every block's largest eigenvalue is ``< -margin_tol``.

    Returns
    -------
    Design
        With ``L = 0`` and ``P`` the same ``X^{-1}`` for every rule.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> d = tsf.design_quadratic(tsf.examples.stabilization_example(0.0, 1.0))
    >>> d.feasible
    True
    """
    start = time.perf_counter()
    model = _model(model)
    positive_scalar("margin_tol", margin_tol)
    r, n, m = model.r, model.n, model.m
    specs = lmis.quadratic_variables(r, n, m)

    def blocks(V, A, B, aA, aB, bmat):
        return lmis.quadratic_blocks(V, A, B, bmat)

    prob = _compiled(("quadratic", r, n, m),
                     lambda: _Compiled(r, n, m, specs, blocks, {}))
    return _finish("quadratic", model, prob, start, None, None, None, {}, solver_options,
                   margin_tol)


def design_flf_nullsum(model: TSModel, alpha: float, phi: ArrayLike, *,
                       solver_options: dict | None = None,
                       margin_tol: float = MARGIN_TOL) -> Design:
    """Fuzzy-Lyapunov PDC with the null-sum bound of Mozelli et al. (2009).

    The slack variables and scalar ``alpha`` are those of the paper's Theorem 1 with
    ``L = 0``; the term ``T(hdot)`` is replaced by its bound ``sum_k phi_k (T_k + Y)``,
    valid when ``T_k + Y >= 0`` and ``|hdot_k| <= phi_k``, with a free symmetric ``Y``
    (this uses ``sum_k hdot_k = 0``). It stands in for the PDC baseline of Lazarini et al.
    (2021), whose conditions are not given in the paper.

    Parameters
    ----------
    model : TSModel
    alpha : float
        The scalar ``alpha > 0`` of ``M2 = alpha M1``.
    phi : float or (r,) array_like
        Symmetric bounds ``|hdot_k| <= phi_k`` (>= 0).
    solver_options : dict, optional
    margin_tol : float, optional

    Returns
    -------
    Design
        With ``L = 0``; ``variables["Y"]`` holds the slack ``Y`` (in the ``T`` coordinates).
        ``vertices`` are those of ``{|v| <= phi, sum v = 0}``, for :func:`check_decrease`.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> model = tsf.examples.stabilization_example(0.0, 1.0)
    >>> d = tsf.design_flf_nullsum(model, alpha=0.04, phi=1.0)
    >>> d.method, d.feasible, d.variables["Y"].shape
    ('nullsum', True, (2, 2))
    >>> bool((d.L == 0).all()), d.vertices.shape
    (True, (2, 2))
    """
    start = time.perf_counter()
    model, alpha = _check_common(model, alpha, margin_tol)
    r, n, m = model.r, model.n, model.m
    phi = bound_vector("phi", phi, r, nonnegative=True)
    specs = lmis.flf_variables(r, n, m, derivative_gain=False, nullsum=True)

    def blocks(V, A, B, aA, aB, bmat, alpha, phi):
        return lmis.nullsum_blocks(V, A, B, aA, aB, alpha, phi, bmat)

    prob = _compiled(("nullsum", r, n, m), lambda: _Compiled(
        r, n, m, specs, blocks, {"alpha": ((), {"nonneg": True}),
                                 "phi": ((r,), {"nonneg": True})}))
    vertices = derivative_vertices(-phi, phi)
    return _finish("nullsum", model, prob, start, alpha, vertices, phi,
                   {"alpha": alpha, "phi": phi}, solver_options, margin_tol)


def design_global(model: TSModel, alpha: float, phi: ArrayLike | None = None, *,
                  lower: ArrayLike | None = None, upper: ArrayLike | None = None,
                  derivative_gain: bool = True, solver_options: dict | None = None,
                  margin_tol: float = MARGIN_TOL) -> Design:
    """The paper's Theorem 2: the new PDC law ``u = [K(h) + L(hdot)] x``.

    Poses ``T_i > 0``, ``M_{i,i,l} < 0`` and ``M_{i,j,l} + M_{j,i,l} < 0`` (``i < j``) at
    every vertex ``v^l`` of the exact polytope ``D_p`` of the membership derivatives
    (:func:`tsfuzzy.polytope.derivative_vertices`), and recovers ``K_j = S_j R^{-1}``,
    ``L_k = U_k R^{-1}`` and ``P_k = R^{-T} T_k R^{-1}``.

    Parameters
    ----------
    model : TSModel
    alpha : float
        The scalar ``alpha > 0`` of Theorem 1.
    phi : float or (r,) array_like, optional
        Symmetric bounds ``|hdot_i| <= phi_i``. Give either ``phi`` or both ``lower``
        and ``upper``.
    lower, upper : float or (r,) array_like, optional
        Asymmetric bounds ``lower_i <= hdot_i <= upper_i``.
    derivative_gain : bool, optional
        ``False`` fixes every ``U_k = 0``: the traditional PDC with a fuzzy Lyapunov
        function, the paper's special case.
    solver_options : dict, optional
        Keyword options passed to Clarabel.
    margin_tol : float, optional
        Feasible iff every block's largest eigenvalue is ``< -margin_tol``.

    Returns
    -------
    Design
        ``method`` is ``"global"`` or ``"global-noL"``.

    Raises
    ------
    ValueError
        Bad shapes or values, ``lower > upper``, or an empty polytope.
    TypeError
        If ``model`` is not a :class:`~tsfuzzy.models.TSModel`.

    Notes
    -----
    The number of LMIs is ``r + p r (r + 1) / 2`` for ``p`` vertices.

    References
    ----------
    The paper's eqs. (theo_suff) and (vertexH); Theorem 1's eq. (theo:linear).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> model = tsf.examples.stabilization_example(a=8.0, b=1.4)
    >>> d = tsf.design_global(model, alpha=0.04, phi=1.0)
    >>> d.feasible, d.K.shape, d.L.shape
    (True, (2, 1, 2), (2, 1, 2))
    """
    start = time.perf_counter()
    model, alpha = _check_common(model, alpha, margin_tol)
    if not isinstance(derivative_gain, (bool, np.bool_)):
        raise TypeError(f"derivative_gain must be True or False, got {derivative_gain!r}")
    r, n, m = model.r, model.n, model.m
    if phi is not None:
        if lower is not None or upper is not None:
            raise ValueError("give either phi (symmetric bounds) or lower= and upper=, "
                             "not both")
        phi = bound_vector("phi", phi, r, nonnegative=True)
        lo, up = -phi, phi
    else:
        if lower is None or upper is None:
            raise ValueError("give phi (symmetric bounds |hdot_i| <= phi_i) or both "
                             "lower= and upper=")
        lo = bound_vector("lower", real_array("lower", lower), r)
        up = bound_vector("upper", real_array("upper", upper), r)
    vertices = derivative_vertices(lo, up)
    method = "global" if derivative_gain else "global-noL"
    specs = lmis.flf_variables(r, n, m, derivative_gain=bool(derivative_gain))

    def blocks(V, A, B, aA, aB, bmat, alpha):
        return lmis.global_blocks(V, A, B, aA, aB, alpha, vertices, bmat)

    key = (method, r, n, m, vertices.shape, vertices.tobytes())
    prob = _compiled(key, lambda: _Compiled(r, n, m, specs, blocks,
                                            {"alpha": ((), {"nonneg": True})}))
    return _finish(method, model, prob, start, alpha, vertices, None, {"alpha": alpha},
                   solver_options, margin_tol)


# -- the closed-loop certificate --------------------------------------------------------

def _simplex_samples(r: int, n_samples: int, rng: np.random.Generator) -> np.ndarray:
    eye = np.eye(r)
    mids = [(eye[i] + eye[j]) / 2 for i in range(r) for j in range(i + 1, r)]
    rand = rng.dirichlet(np.ones(r), size=n_samples) if n_samples > 0 else np.zeros((0, r))
    return np.vstack([eye, *([np.array(mids)] if mids else []), rand])


def check_decrease(design: Design, n_samples: int = 200, seed: int = 0,
                   hdot: ArrayLike | None = None) -> DecreaseCheck:
    """Check the Lyapunov decrease that a design promises, from ``K``, ``L`` and ``P`` only.

    For membership vectors ``h`` on the unit simplex (its vertices, the midpoints of its
    edges and ``n_samples`` uniform random points) and every ``hdot`` in ``hdot`` (by
    default the vertices of the design's derivative polytope), evaluates

    ``A_cl' P(h) + P(h) A_cl + P(hdot)`` with ``A_cl = A(h) + B(h) [K(h) + L(hdot)]``

    and ``P(h)``. Both are affine in ``hdot``, so the vertices cover the polytope.

    Parameters
    ----------
    design : Design
    n_samples : int, optional
        Number of random ``h``.
    seed : int, optional
        Seed of the random ``h``.
    hdot : (q, r) array_like, optional
        Derivative vectors to check instead of the design's vertices.

    Returns
    -------
    DecreaseCheck

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> d = tsf.design_global(tsf.examples.stabilization_example(8.0, 1.4), alpha=0.04, phi=1.0)
    >>> c = tsf.check_decrease(d, n_samples=50, seed=1)
    >>> c.ok, c.n_hdot
    (True, 2)
    >>> tsf.check_decrease(d, hdot=[[0.0, 0.0]]).n_hdot  # only hdot = 0
    1
    """
    if not isinstance(design, Design):
        raise TypeError(f"design must be a tsfuzzy.Design, got {type(design).__name__}")
    design._require_numbers()
    model = design.model
    r = model.r
    if hdot is None:
        H = design.vertices if design.vertices is not None else np.zeros((1, r))
    else:
        H = real_array("hdot", hdot, ndim=2)
        if H.shape[1] != r:
            raise ValueError(f"hdot must have shape (q, {r}), got {H.shape}")
    n_samples = integer("n_samples", n_samples)
    hs = _simplex_samples(r, n_samples, np.random.default_rng(seed))
    worst, min_p = -np.inf, np.inf
    for h in hs:
        Ph = np.tensordot(h, design.P, axes=1)
        min_p = min(min_p, float(np.linalg.eigvalsh(Ph).min()))
        Ah, Bh, Kh = model.A_of(h), model.B_of(h), np.tensordot(h, design.K, axes=1)
        for hd in H:
            Acl = Ah + Bh @ (Kh + np.tensordot(hd, design.L, axes=1))
            Q = Acl.T @ Ph + Ph @ Acl + np.tensordot(hd, design.P, axes=1)
            worst = max(worst, float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).max()))
    return DecreaseCheck(ok=bool(worst < 0 and min_p > 0), max_decrease=worst, min_P=min_p,
                         n_h=len(hs), n_hdot=len(H))
