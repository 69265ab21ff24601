"""How a condition is solved: the solver, its settings, the early stop and the path.

:class:`SolveOptions` is parsed and checked once, before any solve, from the
``solver=`` and ``solver_options=`` arguments of every design; every default of the solve
layer is in this module. A setting the solver does not know is bad input and raises
``ValueError`` naming it and listing what the solver accepts (the solver is asked:
Clarabel's settings object lists its fields, SCS is probed on a one-variable problem,
any other cvxpy solver through cvxpy on a one-variable problem), so a typo never
becomes a failed solve drawn as an "infeasible" point.

Two keys of ``solver_options`` are tsfuzzy's own, not the solver's:

``"early_stop"``
    ``None`` (solve to the solver's tolerances) or a number in ``(0, 1]``, the relative
    gap at which Clarabel is stopped once the bounded form's ``t`` is won
    (:func:`tsfuzzy._solve.clarabel.early_stop_rule`). Unset, it is :data:`EARLY_STOP`
    on the direct path and ``None`` on the others (:meth:`SolveOptions.early_stop_on`).
``"path"``
    ``"auto"`` (default), ``"cvxpy"``, ``"fast"`` or ``"direct"``: which of the three
    ways to the solver is taken (see :mod:`tsfuzzy._solve`). ``"auto"`` takes the direct
    assembly for bounded-form problems of at least
    :data:`tsfuzzy._solve.direct.DIRECT_MIN_ENTRIES` block entries and for Theorem 3's
    log det form with Clarabel (:mod:`tsfuzzy._solve.logdet`), cvxpy's parameter map
    (the fast path) for the other parametric bounded-form problems with Clarabel, and
    ``cvxpy.Problem.solve`` otherwise. The log det form has no fast path. The path
    taken, and any fallback with its reason, are recorded on the result.

``warm_start`` is refused: a design's answer must not depend on which design was solved
before it on the same compiled problem.
"""

from __future__ import annotations

import functools
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .fast_path import clarabel_settings, scs_settings

CLARABEL = "CLARABEL"
#: The ways to the solver (``solver_options={"path": ...}``).
PATHS = ("auto", "cvxpy", "fast", "direct")
#: Keys of ``solver_options`` that are tsfuzzy's, not the solver's.
OWN_KEYS = ("early_stop", "path")
#: Settings given to a solver unless the caller overrides them, per solver and form
#: (``"bounded"``: the global conditions, ``"logdet"``: Theorem 3). SCS's own default
#: linear solver ("auto") is MKL wherever the MKL module of the scs wheel imports, and MKL
#: takes another code path on each CPU family; its bundled QDLDL gives the same answer on
#: every CPU. For Theorem 3, Clarabel's default tolerances (1e-8) with a step of at most
#: 0.95 of the way to the cone boundary (Clarabel's default 0.99 lets the dual residual
#: jump back up near a gap of 1e-9, ending "almost solved"): the paper's examples end
#: ``optimal``.
DEFAULTS: dict[tuple[str, str], dict[str, Any]] = {
    ("SCS", "bounded"): {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 5000,
                         "linear_solver": "qdldl"},
    ("SCS", "logdet"): {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 5000,
                        "linear_solver": "qdldl"},
    (CLARABEL, "logdet"): {"max_step_fraction": 0.95},
}
#: Clarabel settings of the direct path unless the caller sets them: no iterative
#: refinement of the KKT solves, and the faer factorisation on one thread (Clarabel's
#: "auto" picks faer on all cores for the largest problems, which on a shared 2-core
#: machine was slower: 14.5 s against 8.4 s at r = 6, n = 6). On random models of
#: r = 3..6 rules the statuses, iterations and verdicts were the same as with Clarabel's
#: defaults, 10-40 % faster (``benchmarks/scaling.py`` counts the verdicts against the
#: record).
DIRECT_DEFAULTS: dict[str, Any] = {"iterative_refinement_enable": False,
                                   "direct_solve_method": "faer", "max_threads": 1}
#: ``early_stop`` of the direct path unless the caller sets it: stop Clarabel at the
#: first iterate whose ``t`` is negative, nearly primal feasible and within this fraction
#: of Clarabel's dual bound. The point is then certified like any other; if it fails,
#: the problem is solved again to Clarabel's own tolerances, so a verdict is never
#: decided by the stop.
EARLY_STOP = 0.1
#: Clarabel's tolerances of the second solve of a bounded form left undecided: a
#: solver's multipliers (and point) are accurate to about its tolerances, which is what
#: leaves a bounded certificate with ``eps`` just above the acceptance margin, or a point
#: just short of it; the design is solved once more to these (more iterations, often
#: ``optimal_inaccurate``: the status decides nothing) and the checks run again. The first
#: answer stands if the second decides nothing either.
REFINE: dict[str, float] = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
#: Clarabel's ``max_step_fraction`` for the log det form solved again after a run that
#: ended ``solver_error`` (its point, when certified feasible, can be far from the
#: optimum: on the double well's sector model log det H 1.58 instead of 1.62), tried in
#: turn below the caller's value until a run ends otherwise.
SHORTER_STEPS: tuple[float, ...] = (0.8, 0.7, 0.6)
#: The settings of SCS 3 (``scs.SCS(data, cone, **settings)``), and the two that cvxpy
#: translates (``eps``, ``use_indirect``). ``tests/test_solve_options.py`` asks SCS to
#: accept each of them.
SCS_SETTINGS = ("normalize", "scale", "adaptive_scale", "rho_x", "max_iters", "eps_abs",
                "eps_rel", "eps_infeas", "alpha", "time_limit_secs", "verbose",
                "acceleration_lookback", "acceleration_interval", "write_data_filename",
                "log_csv_filename", "linear_solver", "eps", "use_indirect")


def solver_name(solver: Any) -> str:
    """``None`` -> Clarabel; a name of an installed cvxpy solver, upper-cased; or raise."""
    import cvxpy as cp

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


@dataclass(frozen=True)
class SolveOptions:
    """Solver, settings, early stop and path of one design, checked once.

    Build it with :meth:`parse` (which checks everything); the fields are what a result
    records (``Design.options``).

    Attributes
    ----------
    solver : str
        The cvxpy name of the solver, upper case (``"CLARABEL"``, ``"SCS"``, ...).
    settings : tuple of (str, object)
        The solver's own settings: :data:`DEFAULTS` of the solver and form, updated with
        the caller's (the direct path adds :data:`DIRECT_DEFAULTS` beneath them).
    early_stop : float, None or "auto"
        The caller's ``early_stop``; ``"auto"`` if none was given
        (:meth:`early_stop_on` resolves it for a path).
    path : {"auto", "cvxpy", "fast", "direct"}
        The path asked for.
    objective : {"bounded", "logdet"}
        The form of the problem the options are for.
    """

    solver: str = CLARABEL
    settings: tuple[tuple[str, Any], ...] = ()
    early_stop: float | None | str = "auto"
    path: str = "auto"
    objective: str = "bounded"

    @classmethod
    def parse(cls, solver: Any = None, solver_options: Any = None, *,
              objective: str = "bounded") -> SolveOptions:
        """Check ``solver`` and ``solver_options`` and return the options of a solve.

        Parameters
        ----------
        solver : str or None
            A cvxpy solver name; ``None`` for Clarabel.
        solver_options : dict, SolveOptions or None
            The solver's settings and tsfuzzy's ``"early_stop"`` and ``"path"``. A
            :class:`SolveOptions` is returned as it is (its solver must agree).
        objective : {"bounded", "logdet"}
            The form of the problem.

        Raises
        ------
        TypeError
            If ``solver`` is not a string or ``solver_options`` not a dict.
        ValueError
            If the solver is not installed, a setting is unknown to the solver or refused
            by it, ``warm_start`` is given, or ``early_stop`` / ``path`` are invalid or
            do not apply to the solver or the form.
        """
        if objective not in ("bounded", "logdet"):
            raise ValueError(f"objective must be 'bounded' or 'logdet', got {objective!r}")
        if solver is None and (solver_options is None or (
                isinstance(solver_options, Mapping) and not solver_options)):
            # the common case: Clarabel's defaults
            return _default(objective)
        if isinstance(solver_options, SolveOptions):
            if solver is not None and solver_name(solver) != solver_options.solver:
                raise ValueError(f"solver {solver!r} disagrees with solver_options, which "
                                 f"are for {solver_options.solver}")
            if solver_options.objective != objective:
                raise ValueError(f"solver_options are for the {solver_options.objective} "
                                 f"form, not the {objective} form")
            return solver_options
        name = solver_name(solver)
        if solver_options is None:
            given: dict = {}
        elif isinstance(solver_options, Mapping):
            given = dict(solver_options)
        else:
            raise TypeError(f"solver_options must be a dict of solver options, or None; "
                            f"got {type(solver_options).__name__}")
        bad = [k for k in given if not isinstance(k, str)]
        if bad:
            raise TypeError(f"solver_options keys must be strings, got {bad[0]!r}")
        early = _early_stop(given.pop("early_stop", "auto"), name)
        path = _path(given.pop("path", "auto"), name, objective)
        if early not in ("auto", None):
            if objective != "bounded":
                raise ValueError("solver_options 'early_stop' applies to the bounded form "
                                 "of the global conditions only, not to Theorem 3's log "
                                 "det problem")
            if path == "cvxpy":
                raise ValueError("solver_options 'early_stop' needs Clarabel called by "
                                 "tsfuzzy (path 'auto', 'fast' or 'direct'); cvxpy's "
                                 "problem.solve cannot stop early")
        if "warm_start" in given:
            raise ValueError("solver_options 'warm_start' is not supported: a design's "
                             "answer must not depend on which design was solved before "
                             "it on the same compiled problem")
        settings = dict(DEFAULTS.get((name, objective), {}))
        settings.update(given)
        check_settings(name, settings)
        return cls(solver=name, settings=tuple(settings.items()), early_stop=early,
                   path=path, objective=objective)

    def solver_settings(self, path: str = "cvxpy") -> dict[str, Any]:
        """The solver's settings on ``path`` (the direct path of the bounded form adds its
        defaults, :data:`DIRECT_DEFAULTS`)."""
        base = dict(DIRECT_DEFAULTS) if path == "direct" and self.objective == "bounded" \
            else {}
        base.update(self.settings)
        return base

    def early_stop_on(self, path: str) -> float | None:
        """The early stop used on ``path``: :data:`EARLY_STOP` by default on the direct
        path, ``None`` (no stop) by default elsewhere and always on the cvxpy path."""
        if path == "cvxpy":
            return None
        if self.early_stop == "auto":
            return EARLY_STOP if path == "direct" else None
        return self.early_stop  # type: ignore[return-value]

    def without_early_stop(self) -> SolveOptions:
        """The same options solving to the solver's tolerances."""
        return SolveOptions(self.solver, self.settings, None, self.path, self.objective)

    def refined(self) -> SolveOptions | None:
        """The options of the second solve of an undecided bounded form
        (:data:`REFINE`: Clarabel's tolerances tightened where the caller's are looser,
        no early stop); None when they would not change (another solver, or tolerances
        already at least as tight)."""
        if self.solver != CLARABEL or self.objective != "bounded":
            return None
        settings = dict(self.settings)
        tighter = {k: v for k, v in REFINE.items() if settings.get(k, 1.0) > v}
        if not tighter:
            return None
        settings.update(tighter)
        return SolveOptions(self.solver, tuple(settings.items()), None, self.path,
                            self.objective)


    def shorter_steps(self) -> list[SolveOptions]:
        """The options of the solves of the log det form after a ``solver_error``:
        Clarabel's ``max_step_fraction`` at each value of :data:`SHORTER_STEPS` below
        the current one (none for another solver or the bounded form)."""
        if self.solver != CLARABEL or self.objective != "logdet":
            return []
        settings = dict(self.settings)
        now = float(settings.get("max_step_fraction", 0.99))
        out = []
        for step in SHORTER_STEPS:
            if step < now:
                out.append(SolveOptions(self.solver, tuple({**settings,
                                                            "max_step_fraction": step
                                                            }.items()),
                                        self.early_stop, self.path, self.objective))
        return out


@functools.lru_cache(maxsize=2)
def _default(objective: str) -> SolveOptions:
    settings = DEFAULTS.get((CLARABEL, objective), {})
    check_settings(CLARABEL, settings)
    return SolveOptions(solver=CLARABEL, settings=tuple(settings.items()),
                        objective=objective)


def _early_stop(rho: Any, solver: str) -> float | None | str:
    if rho in ("auto", None):
        return rho
    if solver != CLARABEL:
        raise ValueError(f"solver_options 'early_stop' is an option of Clarabel's runs; "
                         f"{solver} takes only None")
    if isinstance(rho, bool) or not isinstance(rho, numbers.Real) or not 0 < rho <= 1:
        raise ValueError(f"solver_options 'early_stop' must be None or a number in (0, 1], "
                         f"got {rho!r}")
    return float(rho)


def _path(path: Any, solver: str, objective: str) -> str:
    if path not in PATHS:
        raise ValueError(f"solver_options 'path' must be one of {PATHS}, got {path!r}")
    if path in ("fast", "direct"):
        if solver != CLARABEL:
            raise ValueError(f"solver_options 'path' {path!r} calls Clarabel; {solver} is "
                             f"solved through cvxpy (path 'auto' or 'cvxpy')")
        if objective != "bounded" and path == "fast":
            raise ValueError("solver_options 'path' 'fast' applies to the bounded form "
                             "of the global conditions only; Theorem 3's log det problem "
                             "takes the direct assembly or cvxpy ('auto', 'direct' or "
                             "'cvxpy')")
    return path


@functools.lru_cache(maxsize=16)
def accepted_settings(solver: str) -> tuple[str, ...]:
    """The names of the settings ``solver`` accepts (as far as it can be asked), sorted."""
    if solver == CLARABEL:
        import clarabel

        return tuple(sorted(k for k in dir(clarabel.DefaultSettings())
                            if not k.startswith("_") and k != "default"))
    if solver == "SCS":
        return tuple(sorted(SCS_SETTINGS))
    return ()


def check_settings(solver: str, settings: dict[str, Any]) -> None:
    """Ask ``solver`` whether it accepts ``settings``; raise ``ValueError`` if not."""
    known = accepted_settings(solver)
    if known:
        unknown = sorted(k for k in settings if k not in known)
        if unknown:
            raise ValueError(f"solver_options {unknown} unknown to {solver}; it accepts "
                             f"{list(known)}, and tsfuzzy's own {list(OWN_KEYS)}")
    try:
        key = (solver, repr(sorted(settings.items())))
    except TypeError:  # pragma: no cover - unorderable keys were refused above
        key = None
    error = _probe_cached(key, settings) if key is not None else _probe(solver, settings)
    if error:
        raise ValueError(f"solver_options refused by {solver}: {error}")


_probe_memo: dict[tuple, str] = {}


def _probe_cached(key: tuple, settings: dict[str, Any]) -> str:
    if key not in _probe_memo:
        if len(_probe_memo) > 256:
            _probe_memo.clear()
        _probe_memo[key] = _probe(key[0], settings)
    return _probe_memo[key]


def _probe(solver: str, settings: dict[str, Any]) -> str:
    """The solver's complaint about ``settings`` on a one-variable problem ("" if none)."""
    try:
        if solver == CLARABEL:
            clarabel_settings(settings)
        elif solver == "SCS":
            import scs
            from scipy import sparse

            opts = scs_settings(settings)
            opts.setdefault("verbose", False)
            scs.SCS({"A": sparse.csc_matrix(np.ones((1, 1))), "b": np.ones(1),
                     "c": np.ones(1)}, {"l": 1}, **opts)
        else:
            _probe_cvxpy(solver, settings)
    except Exception as exc:  # noqa: BLE001 - any complaint is reported as bad input
        return f"{type(exc).__name__}: {exc}"
    return ""


def _probe_cvxpy(solver: str, settings: dict[str, Any]) -> None:
    import warnings

    import cvxpy as cp

    x = cp.Variable()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp.Problem(cp.Minimize(x), [x >= 1]).solve(solver=solver, **settings)
