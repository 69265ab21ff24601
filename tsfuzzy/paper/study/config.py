"""The study's configuration: what is run (:class:`~tsfuzzy.paper.study.config.StudyConfig`), the table's columns and
the populations."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ... import methods
from ..._validation import integer, positive_scalar
from ...results import DESIGN_VERDICTS

#: The fuzzy-Lyapunov methods, whose largest ``phi`` is searched.
FLF_METHODS: tuple[str, ...] = ("nullsum", "global-noL", "global")

#: The columns of the study's table, in order, with their types. ``kind`` is ``"grid"``
#: (one design at ``alpha``, ``phi``; both empty for the quadratic PDC, which has
#: neither) or ``"phi_max"`` (the search of the largest certified ``phi`` at ``alpha``:
#: ``phi`` is that bound, empty when the lower end of the bracket is not certified
#: feasible, and ``phi_hi`` the smallest bound above it ruled out by a certificate).
#: ``margin`` is the largest eigenvalue of the blocks at the returned point (negative
#: when feasible), ``farkas_min_eig`` the certificate's smallest eigenvalue (positive
#: when it proves infeasibility; empty without one), ``certificate`` the kind of the
#: certificate that rules the design out (``"exact"``: verdict ``"infeasible"``;
#: ``"bounded"``: verdict ``"no_margin"``; :class:`tsfuzzy.results.FarkasCertificate`;
#: empty otherwise), ``farkas_eps`` a bounded certificate's proven bound.
#: ``closed_loop`` is ``"ok"`` or ``"failed"``
#: for feasible designs (:func:`tsfuzzy.check_decrease`), empty otherwise.
COLUMNS: dict[str, type] = {
    "seed": int, "r": int, "n": int, "m": int, "spread_a": float, "spread_b": float,
    "method": str, "kind": str, "alpha": float, "phi": float, "verdict": str,
    "margin": float, "farkas_min_eig": float, "certificate": str, "farkas_eps": float,
    "closed_loop": str, "phi_hi": float,
    "search_status": str, "n_designs": int, "n_undecided": int, "solve_time": float,
    "wall_time": float,
}

VERDICTS = DESIGN_VERDICTS  # the order of the counts

#: The populations of models the study can run (:attr:`~tsfuzzy.paper.study.config.StudyConfig.population`).
POPULATIONS: tuple[str, ...] = ("random", "plants")

__all__ = [
    "COLUMNS",
    "FLF_METHODS",
    "POPULATIONS",
    "VERDICTS",
    "StudyConfig",
]


def _positive_tuple(name: str, values: Any) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise TypeError(f"{name} must be a sequence of positive numbers, got {values!r}")
    out = tuple(positive_scalar(f"{name}[{i}]", v) for i, v in enumerate(values))
    if not out:
        raise ValueError(f"{name} must not be empty")
    return out


def _sizes(name: str, values: Any, minimum: int) -> tuple[int, ...]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise TypeError(f"{name} must be a sequence of integers, got {values!r}")
    out = tuple(integer(f"{name}[{i}]", v, minimum=minimum) for i, v in enumerate(values))
    if not out:
        raise ValueError(f"{name} must not be empty")
    return out


@dataclass(frozen=True)
class StudyConfig:
    """What the study runs; every field is checked when the configuration is made.

    Attributes
    ----------
    rules, states, inputs : sequence of int
        The sizes ``r`` (>= 2), ``n`` and ``m`` (>= 1); every combination is studied.
    models_per_size : int
        Models of each ``(r, n, m)``, seeds ``first_seed, first_seed + 1, ...``.
    methods : sequence of str
        Keys of :data:`tsfuzzy.methods.REGION_METHODS`.
    alphas, phis : sequence of float
        The grid (> 0) of the fuzzy-Lyapunov designs; by default ``alpha`` in
        {0.04 (the paper's), 0.1, 1} and ``phi`` in {0.1, 1, 10}.
    search_alpha : float
        The ``alpha`` of the searches of the largest ``phi``.
    search_bracket : (float, float)
        Their bracket ``0 < low < high``.
    search_rtol : float
        Their relative resolution (> 0).
    first_seed : int
    closed_loop_samples : int
        Samples of ``h`` of :func:`tsfuzzy.check_decrease` for feasible grid designs.
    population : {"random", "plants"}
        Which models: ``"random"`` (default), :func:`tsfuzzy.paper.examples.random_model`'s
        unstructured rules; ``"plants"``, the exact sector models of
        :func:`tsfuzzy.paper.examples.random_plant` (``p = log2 r`` premise variables, so
        every ``r`` must be a power of two), built like real plants.

    Raises
    ------
    ValueError
        An unknown method, an empty or out-of-range size list, a non-positive ``alpha``
        or ``phi``, a bad bracket.
    TypeError
        A list that is not a sequence.

    Examples
    --------
    >>> from tsfuzzy.paper.study import StudyConfig
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=3)
    >>> cfg.n_models, len(cfg.tasks()), cfg.rows_per_model
    (3, 3, 31)
    >>> StudyConfig(methods=("global", "cubic"))
    Traceback (most recent call last):
        ...
    ValueError: unknown method 'cubic'; choose from ('quadratic', 'nullsum', 'global-noL', 'global')
    >>> StudyConfig(alphas=(0.1, -1.0))
    Traceback (most recent call last):
        ...
    ValueError: alphas[1] must be a finite number > 0, got -1.0
    """

    rules: Sequence[int] = (2, 3, 4)
    states: Sequence[int] = (2, 3, 4)
    inputs: Sequence[int] = (1, 2)
    models_per_size: int = 112
    methods: Sequence[str] = methods.REGION_METHODS
    alphas: Sequence[float] = (0.04, 0.1, 1.0)
    phis: Sequence[float] = (0.1, 1.0, 10.0)
    search_alpha: float = 0.1
    search_bracket: tuple[float, float] = (0.01, 100.0)
    search_rtol: float = 0.1
    first_seed: int = 0
    closed_loop_samples: int = 50
    population: str = "random"

    def __post_init__(self) -> None:
        put = object.__setattr__
        if self.population not in POPULATIONS:
            raise ValueError(f"population must be one of {POPULATIONS}, got "
                             f"{self.population!r}")
        put(self, "rules", _sizes("rules", self.rules, 2))
        if self.population == "plants":
            for r in self.rules:
                if r & (r - 1):
                    raise ValueError(f"rules of the 'plants' population must be powers of "
                                     f"two (2^p rules for p premise variables), got {r}")
        put(self, "states", _sizes("states", self.states, 1))
        put(self, "inputs", _sizes("inputs", self.inputs, 1))
        put(self, "models_per_size", integer("models_per_size", self.models_per_size, 1))
        if isinstance(self.methods, str) or not isinstance(self.methods, Iterable):
            raise TypeError(f"methods must be a sequence of method names, got "
                            f"{self.methods!r}")
        names = tuple(self.methods)
        if not names:
            raise ValueError("methods must not be empty")
        for name in names:
            methods.get(name, methods.REGION_METHODS)
        put(self, "methods", names)
        put(self, "alphas", _positive_tuple("alphas", self.alphas))
        put(self, "phis", _positive_tuple("phis", self.phis))
        put(self, "search_alpha", positive_scalar("search_alpha", self.search_alpha))
        br = _positive_tuple("search_bracket", self.search_bracket)
        if len(br) != 2 or not br[0] < br[1]:
            raise ValueError(f"search_bracket must be (low, high) with 0 < low < high, "
                             f"got {self.search_bracket!r}")
        put(self, "search_bracket", br)
        put(self, "search_rtol", positive_scalar("search_rtol", self.search_rtol))
        put(self, "first_seed", integer("first_seed", self.first_seed, 0))
        put(self, "closed_loop_samples",
            integer("closed_loop_samples", self.closed_loop_samples, 1))

    @property
    def sizes(self) -> list[tuple[int, int, int]]:
        """Every ``(r, n, m)``, in the order they are run."""
        return [(r, n, m) for r in self.rules for n in self.states for m in self.inputs]

    @property
    def n_models(self) -> int:
        return len(self.sizes) * self.models_per_size

    @property
    def rows_per_model(self) -> int:
        """Rows of one model: one grid row per design, one row per search."""
        flf = [k for k in self.methods if k in FLF_METHODS]
        grid = len(flf) * len(self.alphas) * len(self.phis)
        return grid + ("quadratic" in self.methods) + len(flf)

    def tasks(self) -> list[tuple[int, int, int, int]]:
        """Every model as ``(seed, r, n, m)``, size by size.

        The models of one size are consecutive, so that a worker, taking tasks in this
        order, solves one compiled problem per method many times over instead of
        compiling again what its cache of compiled problems dropped.
        """
        seeds = range(self.first_seed, self.first_seed + self.models_per_size)
        return [(s, r, n, m) for (r, n, m) in self.sizes for s in seeds]

    def as_dict(self) -> dict:
        """The configuration as JSON values (for the study's record)."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in self.__dict__.items()}
