"""One compiled problem of a formulation and the choice of its path to the solver.

A :class:`Compiled` holds what a formulation needs on each path (the direct assembly,
the cvxpy problem, the fast path over it, each built when first needed; for Theorem 3's
log det form, the direct assembly of :mod:`tsfuzzy._solve.logdet`), picks the path
of :class:`~tsfuzzy._solve.options.SolveOptions`, and returns a :class:`RawSolution`:
the decision variables read back, the multipliers of the block constraints, the path
taken and the reason of any fallback. It never raises: a solver exception becomes a
``"solver_error"`` solution with the reason in its message. It reports its size in bytes
(:meth:`Compiled.nbytes`, what the cache of compiled problems reads): the sum of the
sizes its parts computed when they were built.
"""

from __future__ import annotations

import dataclasses
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._bilinear import BilinearMap, NotBilinear
from .._coefficients import CoefficientMap, Coefficients
from .cache import buffer_bytes
from .cvxpy_path import CvxpyProblem
from .direct import DIRECT_MIN_ENTRIES, Direct, normalised
from .fast_path import FastPath
from .formulation import Formulation, duplication
from .logdet import LogDet
from .normalise import to_normalised
from .options import CLARABEL, SolveOptions

#: A small compiled problem builds its coefficient map for the Farkas check at this
#: many requests (a sweep), not for a single design.
COEF_MAP_AFTER = 3
#: The estimated bytes of a compiled problem's own objects besides the arrays it counts
#: (the object and its attribute dict, its locks, its formulation and method objects):
#: an estimate, from walks of compiled problems without a cvxpy problem
#: (:func:`tsfuzzy._solve.cache.nbytes`) less their data, specs and assemblies (1-3 kB).
COMPILED_OVERHEAD = 2000


@dataclass
class RawSolution:
    """What one solve returned, before any certificate.

    Attributes
    ----------
    status : str
        The solver's status in cvxpy's words, ``"stopped_early"`` or ``"solver_error"``.
    solve_time : float
        The solver's own time, s (NaN if unknown).
    objective : float
        ``t`` of the bounded form at the point (NaN otherwise).
    values : dict or None
        The decision variables by name (stacked ``(r, ...)`` for indexed ones); None if
        the solver returned no finite point.
    message : str
        Why there is no point ("" if there is one).
    duals : list of ndarray, ndarray or None
        The block multipliers: matrices (cvxpy path), or their svec stacked in the order
        of the blocks (fast and direct paths).
    coefficients : Coefficients or None
        The direct path's assembly (reused by the Farkas check).
    path : {"cvxpy", "fast", "direct"}
        The path taken.
    fallback : str
        Why the path asked for was not taken ("" if it was).
    shifts : (N,) ndarray of int or None
        The power of two each svec row of the blocks was divided by before the solve
        (:mod:`tsfuzzy._solve.normalise`; the multipliers are those of the normalised
        blocks); None where the blocks were solved as given.
    """

    status: str
    solve_time: float
    objective: float
    values: dict | None
    message: str = ""
    duals: Any = None
    coefficients: Coefficients | None = None
    path: str = "cvxpy"
    fallback: str = ""
    shifts: np.ndarray | None = None


class Compiled:
    """A formulation ready to be solved on any path, re-solvable with new data.

    Its size in bytes (:meth:`nbytes`) is the sum of the sizes its parts computed when
    they were built: the formulation's data and the direct assemblies (their arrays),
    the cvxpy problem (an estimate from the number of nodes of its expressions,
    :meth:`CvxpyProblem.nbytes <tsfuzzy._solve.cvxpy_path.CvxpyProblem.nbytes>`), the
    fast path and the coefficient map (their arrays).
    """

    def __init__(self, form: Formulation) -> None:
        self.lock = threading.Lock()
        self.form = form
        self.specs = form.method.variables(form.r, form.n, form.m)
        self.direct: Direct | None = None
        self.direct_error = ""
        if form.objective == "bounded" and form.svec and not form.scale_corners:
            try:
                self.direct = Direct(form, self.specs)
            except Exception as exc:  # noqa: BLE001 - recorded; cvxpy compiles instead
                self.direct_error = f"{type(exc).__name__}: {exc}"
        #: Theorem 3's log det form assembled for Clarabel (:mod:`tsfuzzy._solve.logdet`)
        self.logdet: LogDet | None = None
        if form.objective == "logdet" and form.method.local:
            try:
                self.logdet = LogDet(form, self.specs)
            except Exception as exc:  # noqa: BLE001 - recorded; cvxpy compiles instead
                self.direct_error = f"{type(exc).__name__}: {exc}"
        #: ``path="auto"`` takes the direct assembly
        self.auto_direct = (self.direct is not None
                            and self.direct.entries >= DIRECT_MIN_ENTRIES)
        self._cvxpy: CvxpyProblem | None = None
        self.fast: FastPath | None = None
        self.fast_error = ""
        self._coef_lock = threading.Lock()
        self._coef_requests = 0
        self._coef_map: CoefficientMap | None = None
        self._coef_map_failed = False
        self._coef_map_bytes = 0
        #: the bytes of the data, the specs and the direct assemblies (built above)
        self._base_bytes = (COMPILED_OVERHEAD
                            + buffer_bytes(form.data, form.structure, self.specs)
                            + (self.direct.nbytes() if self.direct is not None else 0)
                            + (self.logdet.nbytes() if self.logdet is not None else 0))
        if not self.auto_direct and self.logdet is None:
            self._cvxpy = CvxpyProblem(form, self.specs)

    def nbytes(self) -> int:
        """The bytes this problem holds, as its parts reported them when they were
        built: its data and direct assemblies, the cvxpy problem (an estimate, larger
        once cvxpy has compiled it), the fast path and the coefficient map.

        A sum of a few stored numbers: the cache of compiled problems reads it at every
        access instead of walking the object graph. The tests hold it within a factor of
        that walk (:func:`tsfuzzy._solve.cache.nbytes`).
        """
        total = self._base_bytes + self._coef_map_bytes
        cvx, fast = self._cvxpy, self.fast
        if cvx is not None:
            total += cvx.nbytes()
        if fast is not None:
            total += fast.nbytes()
        return total

    @property
    def cvxpy(self) -> CvxpyProblem:
        """The cvxpy problem, compiled when first needed."""
        if self._cvxpy is None:
            self._cvxpy = CvxpyProblem(self.form, self.specs)
        return self._cvxpy

    def cvxpy_for(self, data: dict) -> CvxpyProblem:
        """The cvxpy problem that solves at ``data``: the compiled one, except for the log
        det form (its data are constants), compiled here for other data than the
        formulation's own."""
        if self.form.objective == "logdet" and data is not self.form.data:
            return CvxpyProblem(dataclasses.replace(self.form, data=data), self.specs)
        return self.cvxpy

    @property
    def problem(self) -> Any:
        """The ``cvxpy.Problem`` (compiled when first needed)."""
        return self.cvxpy.problem

    def coefficients(self, data: dict) -> Coefficients | None:
        """The blocks' coefficients at ``data`` from the coefficient map, or None.

        From the :data:`COEF_MAP_AFTER`-th request on, a small parametric problem builds
        a :class:`~tsfuzzy._coefficients.CoefficientMap` (the coefficients as an affine
        function of the parameter data, numpy only) and serves every data with the same
        constants from it; before that, or for other data, the answer is None and the
        numpy checks evaluate the blocks themselves. Data whose pattern-only entries
        (:attr:`Formulation.pattern_only`, the vertices of a sweep over ``phi``) differ
        from the map's in their values only are served as the map's own.
        """
        f = self.form
        with self._coef_lock:
            self._coef_requests += 1
            cmap = self._coef_map
            if (cmap is None and not self._coef_map_failed and f.parameters
                    and not self.auto_direct and self._coef_requests >= COEF_MAP_AFTER):
                try:
                    cmap = self.coefficient_map()
                except ValueError:
                    self._coef_map_failed = True
                else:
                    self._coef_map_bytes = buffer_bytes(cmap)
                    self._coef_map = cmap
        if cmap is None:
            return None
        served = self._as_built(data)
        if served is not None and cmap.matches(served):
            return cmap(served, check=False)
        return None

    def _as_built(self, data: dict) -> dict | None:
        """``data`` with its pattern-only entries (``Formulation.pattern_only``) replaced
        by those the coefficient map was built with, or None if a zero pattern differs
        (the blocks are then other blocks)."""
        f = self.form
        if not f.pattern_only:
            return data
        out = dict(data)
        for name in f.pattern_only:
            mine, theirs = np.asarray(f.data[name]), np.asarray(data[name])
            if mine.shape != theirs.shape or np.any((mine != 0) != (theirs != 0)):
                return None
            out[name] = f.data[name]
        return out

    def coefficient_map(self) -> BilinearMap | CoefficientMap:
        """A new coefficient map of this structure (what :meth:`coefficients` builds
        once): :class:`~tsfuzzy._bilinear.BilinearMap`, from one evaluation of the block
        functions, or where the blocks are not bilinear in the parameters and the
        decision variables, :class:`~tsfuzzy._coefficients.CoefficientMap` (one
        evaluation per parameter entry); raises ``ValueError`` if neither can be built."""
        f = self.form
        try:
            return BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)
        except NotBilinear:
            return CoefficientMap(f.method, f.data, f.parameters, f.r, f.n, f.m)

    def choose_path(self, options: SolveOptions) -> tuple[str, str]:
        """``(path, fallback)``: the path ``options`` lead to for this problem, and why
        it is not the one asked for ("" if it is)."""
        asked = options.path
        if self.form.objective == "logdet":
            if asked == "cvxpy" or options.solver != CLARABEL:
                return "cvxpy", ""
            if self.logdet is not None:
                return "direct", ""
            why = "direct assembly unavailable: " + (self.direct_error or "not this form")
            return "cvxpy", why if asked == "direct" else ""
        clarabel = options.solver == CLARABEL and self.form.objective == "bounded"
        if asked == "cvxpy" or not clarabel:
            return "cvxpy", ""
        why = ""
        if asked == "direct" or (asked == "auto" and self.auto_direct):
            if self.direct is not None:
                return "direct", ""
            why = "direct assembly unavailable: " + (self.direct_error or "not this form")
        if self.form.svec and self.form.parameters:
            return "fast", why
        if asked != "auto":
            note = "the fast path needs a parametric problem with svec variables"
            why = f"{why}; {note}" if why else note
        return "cvxpy", why

    def solve(self, data: dict, options: SolveOptions,
              early_stop: float | None | str = "auto") -> RawSolution:
        """Solve at ``data`` on the path of ``options``; never raises.

        ``early_stop`` overrides the options' (``"auto"``: keep them); a fallback from
        the fast path to ``problem.solve`` is recorded with its reason.
        """
        path, fallback = self.choose_path(options)
        rho = options.early_stop_on(path) if early_stop == "auto" else early_stop
        with self.lock:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    if path == "direct" and self.logdet is not None:
                        status, time_, x, duals = self.logdet.solve(
                            data, options.solver_settings("direct"))
                        return self._read(status, time_, x, self.logdet.value, duals,
                                          None, path, fallback)
                    if path == "direct":
                        status, time_, x, duals, coef = self.direct.solve(
                            data, options.solver_settings("direct"), rho)
                        return self._read(status, time_, x, self.direct.value, duals,
                                          coef, path, fallback, coef.shifts)
                    cvx = self.cvxpy_for(data)
                    values_in = cvx.parameter_values(data)
                    if path == "fast":
                        fast = self._fast_path(values_in)
                        if fast is not None:
                            status, time_, x, duals, shifts = fast.solve(
                                values_in, options.solver_settings("fast"), rho)
                            return self._read(status, time_, x, fast.value, duals, None,
                                              path, fallback, shifts)
                        note = f"fast path unavailable: {self.fast_error}"
                        fallback = f"{fallback}; {note}" if fallback else note
                    coef, shifts = self._normalisation(data)
                    if shifts is not None:
                        values_in = cvx.parameter_values(data, shifts, coef.sizes)
                    status, time_, value, duals = cvx.solve(
                        values_in, options.solver, options.solver_settings("cvxpy"))
                    if duals is not None and shifts is not None:
                        # the multipliers of F_k <= t W_k, as the normalised blocks' own
                        duals = to_normalised(duals, shifts, coef.sizes)
                    return self._read(status, time_, True if value else None,
                                      (lambda k, _: value(k)) if value else None, duals,
                                      coef, "cvxpy", fallback, shifts)
            except Exception as exc:  # noqa: BLE001 - no solver exception reaches a caller
                return RawSolution("solver_error", float("nan"), float("nan"), None,
                                   f"the solver failed ({options.solver}): "
                                   f"{type(exc).__name__}: {exc}", path=path,
                                   fallback=fallback)

    def _normalisation(self, data: dict) -> tuple[Coefficients | None, np.ndarray | None]:
        """``(coefficients, shifts)`` of the bounded form at ``data`` for
        ``problem.solve``: the blocks normalised (:mod:`tsfuzzy._solve.normalise`) and
        the shifts of their rows; ``(None, None)`` for other forms."""
        f = self.form
        if f.objective != "bounded" or f.scale_corners:
            return None, None
        coef = normalised(Coefficients.of_method(f.method, data, f.r, f.n, f.m))
        return coef, coef.shifts

    def _fast_path(self, values_in: dict) -> FastPath | None:
        if self.fast is None and not self.fast_error:
            self.cvxpy.set_parameters(values_in)
            try:
                self.fast = FastPath(self.cvxpy)
            except Exception as exc:  # noqa: BLE001 - recorded; problem.solve instead
                self.fast_error = f"{type(exc).__name__}: {exc}"
        return self.fast

    def _read(self, status: str, solve_time: float, x: Any, value: Callable | None,
              duals: Any, coef: Coefficients | None, path: str,
              fallback: str, shifts: np.ndarray | None = None) -> RawSolution:
        def raw(objective: float, values: dict | None, message: str) -> RawSolution:
            return RawSolution(status, solve_time, objective, values, message, duals,
                               coef, path, fallback, shifts)

        if x is None:
            return raw(float("nan"), None, f"the solver returned no point (status {status})")
        values: dict[str, Any] = {}
        for k, spec in enumerate(self.specs):
            val = np.array(value(k, x), dtype=float)
            if spec.symmetric:
                if self.form.svec:
                    val = (duplication(spec.shape[0]) @ val).reshape(spec.shape, order="F")
                else:
                    val = 0.5 * (val + val.T)
            if spec.index is None:
                values[spec.name] = val
            else:
                values.setdefault(spec.name, []).append(val)
        values = {k: (np.stack(v) if isinstance(v, list) else v) for k, v in values.items()}
        if not all(np.all(np.isfinite(v)) for v in values.values()):
            return raw(float("nan"), None, f"the solver returned NaN (status {status})")
        t_opt = float("nan") if self.form.objective != "bounded" else \
            float(np.asarray(value(len(self.specs), x)).reshape(-1)[0])
        return raw(t_opt, values, "")
