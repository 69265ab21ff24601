"""The cvxpy path: a :class:`~tsfuzzy._solve.formulation.Formulation` as a
``cvxpy.Problem``, solved by ``problem.solve`` with any installed cvxpy solver.

The model data named in ``Formulation.parameters`` become ``cvxpy.Parameter`` (the
problem is DPP), so one compiled problem is re-solved for every model of the same
structure. This is also the problem whose compiled data the fast path re-uses
(:mod:`tsfuzzy._solve.fast_path`). The log det form holds its data as constants: it is
compiled for the data of the formulation it is built from.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np

from .._coefficients import group_variables
from ..lmis import VariableSpec
from .cache import buffer_bytes
from .formulation import Formulation, congruences, duplication
from .normalise import block_diagonal_scales

#: The estimated bytes of a cvxpy problem before it is compiled, per distinct node of
#: its expressions (:func:`expression_nodes`). An estimate, not a measurement:
#: :func:`tsfuzzy._solve.cache.nbytes` (a walk of the object graph) gave 1400-1880
#: bytes per node on 38 problems (Theorem 2 with and without L, the quadratic and the
#: null-sum designs at r = 2-6, n = 2-4, m = 1-2, and Theorem 3 through cvxpy; cvxpy
#: 1.9). The nodes, not the sizes of the matrices, set the weight: a Parameter of any
#: shape is one node of a few hundred bytes, its value a small array.
TREE_BYTES_PER_NODE = 1650
#: The estimated bytes once cvxpy has compiled the problem for a solver
#: (``problem.solve`` or ``get_problem_data`` keep the parametrised cone program, the
#: solving chain and the inverse data, which hold the reduced problems' expressions),
#: in all: ``(per distinct node, per node of the expanded trees)`` by solver, fitted to
#: the walk of the problems above (within 0.88-1.09 of it for Clarabel, 0.86-1.18 for
#: SCS; one count alone left 0.65-1.3). A solver not listed takes
#: :data:`COMPILED_BYTES_OTHER` (SCS's, the larger).
COMPILED_BYTES = {"CLARABEL": (3600, 800), "SCS": (3700, 1400)}
COMPILED_BYTES_OTHER = COMPILED_BYTES["SCS"]


def expression_nodes(problem: cp.Problem) -> tuple[int, int]:
    """``(distinct, expanded)``: the nodes of ``problem``'s expressions (its objective
    and constraints, down to variables, parameters and constants), a node shared by
    several expressions counted once, and counted at each of its uses (the size of the
    trees written out; computed from the shared graph, in time linear in its nodes).
    Through cvxpy's public ``args`` only."""
    expanded: dict[int, int] = {}
    roots = [problem.objective, *problem.constraints]
    stack: list[tuple[Any, bool]] = [(node, False) for node in roots]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            expanded[key] = 1 + sum(expanded[id(arg)] for arg in node.args)
        elif key not in expanded:
            expanded[key] = 0  # entered; its count is set once its arguments are
            stack.append((node, True))
            stack.extend((arg, False) for arg in node.args if id(arg) not in expanded)
    return len(expanded), sum(expanded[id(node)] for node in roots)


#: The data path of the blocks' scale parameters (not an entry of any model data).
BLOCK_SCALE = "__block_scale__"


class CvxpyProblem:
    """The cvxpy problem of a formulation, with its parameters, leaves and blocks.

    The bounded form poses ``F_k(x) <= t diag(w_k)``: the normalised block
    ``G_k(x) <= t I`` (:mod:`tsfuzzy._solve.normalise`), with ``w_k`` a parameter set at
    each solve, so that every path solves the same problem.

    Its size (:meth:`nbytes`) is an estimate from the nodes of its expressions, counted
    once when it is built (:data:`TREE_BYTES_PER_NODE`, and :data:`COMPILED_BYTES` once
    cvxpy has compiled it for a solver).
    """

    def __init__(self, form: Formulation, specs: list[VariableSpec]) -> None:
        self.form = form
        self.specs = specs
        self.params: dict[int, tuple] = {}  # parameter id -> its path in the data
        data = {k: self._parameter(k, v) if k in form.parameters else v
                for k, v in form.data.items()}
        self.leaves: list[cp.Variable] = []
        V = group_variables(specs, self._variable)
        self.t = cp.Variable(name="t") if form.objective == "bounded" else None
        #: per block of the bounded form, the diagonal parameter ``w_k`` of
        #: ``F_k <= t diag(w_k)`` (the normalised block, :mod:`tsfuzzy._solve.normalise`)
        self.block_scales: list[cp.Parameter] = []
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
        self.problem = problem
        #: the distinct and the expanded nodes of its expressions (:func:`expression_nodes`)
        self.nodes, self.expanded_nodes = expression_nodes(problem)
        #: the solver cvxpy last compiled the problem for (None: not compiled yet)
        self.compiled_for: str | None = None
        #: the parameters' paths (the formulation's data are counted by its owner)
        self._own_bytes = buffer_bytes(self.params)

    def nbytes(self) -> int:
        """The estimated bytes of this problem: :data:`TREE_BYTES_PER_NODE` per node or,
        once cvxpy has compiled it, :data:`COMPILED_BYTES` of the solver, plus the
        parameters' paths. An estimate (see those constants), read in constant time."""
        if self.compiled_for is None:
            cvx = TREE_BYTES_PER_NODE * self.nodes
        else:
            per_node, per_use = COMPILED_BYTES.get(self.compiled_for.upper(),
                                                   COMPILED_BYTES_OTHER)
            cvx = per_node * self.nodes + per_use * self.expanded_nodes
        return cvx + self._own_bytes

    def problem_data(self, solver: str) -> tuple:
        """``problem.get_problem_data(solver)`` (cvxpy compiles the problem, and keeps
        the compilation: recorded for :meth:`nbytes`)."""
        out = self.problem.get_problem_data(solver)
        self.compiled_for = str(solver)
        return out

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
            expr = cp.reshape(duplication(rows) @ leaf, (rows, rows), order="F")
        else:
            leaf = cp.Variable((rows, cols), symmetric=spec.symmetric)
            expr = leaf
        self.leaves.append(leaf)
        return expr

    def _constraints(self, families: dict) -> list:
        out = []
        strict = self.form.method.strict
        congruence = congruences(self.form, self.specs) if self.form.scale_corners else {}
        for fam, blocks in families.items():
            scale = congruence.get(fam) or [None] * len(blocks)
            for (_, G), D in zip(blocks, scale, strict=True):
                if D is not None:
                    G = D @ G @ D
                s = G.shape[0]
                if self.form.objective == "bounded":
                    w = cp.Parameter(s, nonneg=True, value=np.ones(s))
                    self.block_scales.append(w)
                    self.params[w.id] = (BLOCK_SCALE, len(self.block_scales) - 1)
                    tw = cp.diag(self.t * w)
                    out.append(tw - G >> 0 if self.form.svec
                               else tw - 0.5 * (G + G.T) >> 0)
                elif fam in strict:
                    out.append(0.5 * (G + G.T) << -self.form.eps * np.eye(s))
                elif self.form.nonstrict_margin > 0:
                    S = 0.5 * (G + G.T)
                    alive = [not (S[i, i].is_constant() and float(S[i, i].value) == 0.0)
                             for i in range(s)]
                    out.append(S << -self.form.nonstrict_margin * np.diag(
                        np.asarray(alive, dtype=float)))
                else:
                    out.append(0.5 * (G + G.T) << 0)
        return out

    def parameter_values(self, data: dict, shifts: np.ndarray | None = None,
                         sizes: list[int] | None = None) -> dict[int, np.ndarray]:
        """Map parameter ids to their values in ``data``; the blocks' diagonal scales
        ``w_k`` from the rows' ``shifts`` (blocks of ``sizes``;
        :func:`~tsfuzzy._solve.normalise.block_diagonal_scales`), ones without them
        (the fast path normalises the rows itself)."""
        scales = (None if shifts is None else block_diagonal_scales(shifts, sizes))
        out = {}
        for pid, path in self.params.items():
            if path[0] == BLOCK_SCALE:
                k = path[1]
                out[pid] = (np.ones(self.block_scales[k].shape) if scales is None
                            else scales[k])
                continue
            v = data
            for step in path:
                v = v[step]
            out[pid] = np.asarray(v, dtype=float)
        return out

    def set_parameters(self, values: dict[int, np.ndarray]) -> None:
        for p in self.problem.parameters():
            p.value = values[p.id]

    def solve(self, values: dict[int, np.ndarray], solver: str, settings: dict,
              ) -> tuple[str, float, Any, list | None]:
        """``(status, solve_time, value, duals)`` of ``problem.solve``.

        ``value(k)`` gives the entries of the ``k``-th leaf (``k = len(specs)``: ``t``),
        or is None when the solver returned no point; ``duals`` are the block
        constraints' ``dual_value`` (None if any is missing). Never warm-started: an
        answer does not depend on the previous solve of this problem.
        """
        self.set_parameters(values)
        self.compiled_for = str(solver)  # compiled by the solve (kept if it fails)
        self.problem.solve(solver=solver, warm_start=False, **settings)
        status = str(self.problem.status)
        stats = self.problem.solver_stats
        solve_time = float(stats.solve_time) if stats is not None and \
            stats.solve_time is not None else float("nan")
        duals = [c.dual_value for c in self.block_constraints]
        if any(z is None for z in duals):
            duals = None
        if any(leaf.value is None for leaf in self.leaves):
            return status, solve_time, None, duals
        leaves = self.leaves + [self.t]
        return status, solve_time, \
            (lambda k: np.asarray(leaves[k].value, dtype=float)), duals
