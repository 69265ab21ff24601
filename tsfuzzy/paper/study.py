"""The random-model study (beyond the paper): how often the derivative term helps.

The paper's general claim is that the new law "is less conservative than previous
approaches" (abstract, section 1). This module measures it over many seeded random TS
models (:func:`tsfuzzy.paper.examples.random_model`, or the sector models of random plants,
:func:`tsfuzzy.paper.examples.random_plant`: :attr:`StudyConfig.population`): for every
model, the four global
methods of :data:`tsfuzzy.methods.REGION_METHODS` (quadratic PDC, the null-sum bound,
Theorem 2 without and with ``L``) on a small grid of ``alpha`` and ``phi``, and the
largest certified ``phi`` of each fuzzy-Lyapunov method at one ``alpha``
(:func:`tsfuzzy.search.largest_phi`). Every verdict is the design's certified one
(``feasible``: the blocks re-evaluated by numpy; ``infeasible``: a Farkas certificate;
otherwise ``undecided``), and every feasible grid design is checked along the closed
loop with :func:`tsfuzzy.check_decrease`.

* :class:`StudyConfig` -- what is run; checked when it is made, before any worker
  starts.
* :func:`model_rows` -- every row of one model (the unit of work of a worker).
* :func:`run_study` -- every model, through any :class:`concurrent.futures.Executor`
  or, by default, a Dask ``LocalCluster`` whose workers each take every model of one
  size at a time (each structure is compiled by one worker), with a progress bar,
  appending each finished model's rows to a CSV file and resuming from it.
* :func:`read_rows`, :func:`write_rows` -- the tidy table (:data:`COLUMNS`).
* :func:`summarize` -- the shares, counts and distributions the chapter shows.
* :func:`strict_gains` -- model by model, where ``L`` certifies strictly more than
  Theorem 2 without it; :func:`wilson_interval` -- the 95 % interval of a share.

The study runs as ``make study`` (``studies/run_study.py``); chapter 9 re-runs a slice.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import os
import sys
import time
from collections import Counter, defaultdict, deque
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import designs, methods
from .._validation import integer, positive_scalar
from ..checks import check_decrease
from ..results import DESIGN_VERDICTS
from ..search import largest_phi
from . import examples

__all__ = [
    "COLUMNS",
    "FLF_METHODS",
    "POPULATIONS",
    "StudyConfig",
    "StudyRun",
    "claim_rules",
    "model_rows",
    "phi_gains",
    "read_rows",
    "row_key",
    "run_study",
    "strict_gains",
    "study_model",
    "summarize",
    "verdict_changes",
    "wilson_interval",
    "write_rows",
]

#: The fuzzy-Lyapunov methods, whose largest ``phi`` is searched.
FLF_METHODS: tuple[str, ...] = ("nullsum", "global-noL", "global")

#: The columns of the study's table, in order, with their types. ``kind`` is ``"grid"``
#: (one design at ``alpha``, ``phi``; both empty for the quadratic PDC, which has
#: neither) or ``"phi_max"`` (the search of the largest certified ``phi`` at ``alpha``:
#: ``phi`` is that bound, empty when the lower end of the bracket is not certified
#: feasible, and ``phi_hi`` the smallest certified infeasible bound above it). ``margin``
#: is the largest eigenvalue of the blocks at the returned point (negative when
#: feasible), ``farkas_min_eig`` the certificate's smallest eigenvalue (positive when it
#: proves infeasibility; empty without one), ``certificate`` the kind of a certified
#: infeasibility (``"exact"`` or ``"bounded"``, :class:`tsfuzzy.results.FarkasCertificate`;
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

#: The populations of models the study can run (:attr:`StudyConfig.population`).
POPULATIONS: tuple[str, ...] = ("random", "plants")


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


def _row(seed: int, r: int, n: int, m: int, spreads: tuple[float, float],
         **values: Any) -> dict:
    row = dict.fromkeys(COLUMNS, None)
    row.update(seed=seed, r=r, n=n, m=m, spread_a=spreads[0], spread_b=spreads[1])
    row.update(values)
    # the types of read_rows: a missing number is nan, a missing string None
    return {k: (math.nan if v is None and COLUMNS[k] is float else
                float(v) if COLUMNS[k] is float else v) for k, v in row.items()}


def _design_row(design: Any, samples: int) -> dict:
    cert = design.infeasibility
    loop = None
    if design.feasible:
        loop = "ok" if check_decrease(design, n_samples=samples).ok else "failed"
    return {"verdict": design.verdict, "margin": design.margin,
            "farkas_min_eig": cert.min_eig if cert is not None else None,
            "certificate": cert.kind if cert is not None and cert.certified else None,
            "farkas_eps": cert.eps if cert is not None and cert.kind == "bounded" else None,
            "closed_loop": loop, "n_designs": 1, "n_undecided":
            int(design.verdict == "undecided"), "solve_time": design.solve_time,
            "wall_time": design.wall_time}


def study_model(config: StudyConfig, seed: int, r: int, n: int,
                m: int) -> tuple[Any, tuple[float, float]]:
    """The model ``(seed, r, n, m)`` of the configuration's population, and its spreads.

    Parameters
    ----------
    config : StudyConfig
    seed, r, n, m : int
        The model.

    Returns
    -------
    model : TSModel
        :func:`tsfuzzy.paper.examples.random_model` (population ``"random"``) or the sector
        model of :func:`tsfuzzy.paper.examples.random_plant` with ``p = log2 r``
        (``"plants"``).
    spreads : (float, float)
        ``(spread_a, spread_b)`` of a random model; nan for a plant, which has none.

    Examples
    --------
    >>> from tsfuzzy.paper.study import StudyConfig, study_model
    >>> cfg = StudyConfig(rules=(4,), states=(2,), inputs=(1,), population="plants")
    >>> model, spreads = study_model(cfg, 0, 4, 2, 1)
    >>> model.r, spreads
    (4, (nan, nan))
    """
    if not isinstance(config, StudyConfig):
        raise TypeError(f"config must be a StudyConfig, got {type(config).__name__}")
    if config.population == "plants":
        r = integer("r", r, minimum=2)
        if r & (r - 1):
            raise ValueError(f"r must be a power of two for the 'plants' population, got {r}")
        plant = examples.random_plant(seed, r.bit_length() - 1, n, m)
        return plant.sector.model, (math.nan, math.nan)
    return (examples.random_model(seed, r, n, m), examples.random_spreads(seed, r, n, m))


def model_rows(config: StudyConfig, seed: int, r: int, n: int,
               m: int) -> tuple[list[dict], dict]:
    """Every row of the model ``(seed, r, n, m)``, and facts of the process that ran it.

    Parameters
    ----------
    config : StudyConfig
    seed, r, n, m : int
        The model, as :func:`study_model` builds it for the configuration's population.

    Returns
    -------
    rows : list of dict
        :attr:`StudyConfig.rows_per_model` rows with the keys of :data:`COLUMNS`.
    process : dict
        ``pid``, ``rss_mb`` (resident size after the model), ``rss_peak_mb`` (the
        process's largest resident size so far, nan where the system does not say),
        ``cache_mb`` and ``compiled`` (what the process's cache of compiled problems
        holds, and the problems it has compiled so far: :func:`tsfuzzy.problem_cache_info`)
        and ``wall_s``.

    Examples
    --------
    >>> from tsfuzzy.paper.study import StudyConfig, model_rows
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=1,
    ...                   alphas=(0.1,), phis=(1.0,), methods=("quadratic", "global"))
    >>> rows, process = model_rows(cfg, 0, 2, 2, 1)
    >>> [(row["method"], row["kind"]) for row in rows]
    [('quadratic', 'grid'), ('global', 'grid'), ('global', 'phi_max')]
    """
    t0 = time.perf_counter()
    model, spreads = study_model(config, seed, r, n, m)
    rows = []
    for method in config.methods:
        if method == "quadratic":
            d = designs.design_method(method, model)
            rows.append(_row(seed, r, n, m, spreads, method=method, kind="grid",
                             **_design_row(d, config.closed_loop_samples)))
            continue
        for alpha in config.alphas:
            for phi in config.phis:
                d = designs.design_method(method, model, alpha=alpha, phi=phi)
                rows.append(_row(seed, r, n, m, spreads, method=method, kind="grid",
                                 alpha=alpha, phi=phi,
                                 **_design_row(d, config.closed_loop_samples)))
        ts = time.perf_counter()
        res = largest_phi(model, method, alpha=config.search_alpha,
                          bracket=config.search_bracket, rtol=config.search_rtol)
        if res.design is not None:
            verdict = "feasible" if res.certified else "undecided"
            margin = res.design.margin
        else:
            verdict = "undecided" if res.n_undecided else "infeasible"
            margin = None
        rows.append(_row(seed, r, n, m, spreads, method=method, kind="phi_max",
                         alpha=config.search_alpha,
                         phi=res.phi_max, verdict=verdict, margin=margin,
                         phi_hi=res.phi_hi,
                         search_status=res.status, n_designs=res.n_designs,
                         n_undecided=res.n_undecided,
                         wall_time=time.perf_counter() - ts))
    cache = designs.problem_cache_info()
    return rows, {"pid": os.getpid(), "rss_mb": _rss_mb(), "rss_peak_mb": _rss_peak_mb(),
                  "cache_mb": cache.nbytes / 2**20, "compiled": cache.misses,
                  "wall_s": time.perf_counter() - t0}


def _rss_mb() -> float:
    """The resident size of this process in MiB (from /proc, or psutil, or nan)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        try:
            import psutil
        except ImportError:
            return math.nan
        return psutil.Process().memory_info().rss / 2**20


def _rss_peak_mb() -> float:
    """The largest resident size of this process so far in MiB (Linux's ``VmHWM``), or
    nan."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except (OSError, ValueError, IndexError):
        pass
    return math.nan


def _model_task(args: tuple) -> tuple[list[dict], dict]:
    config, task = args
    return model_rows(config, *task)


# ---------------------------------------------------------------------------- table

def _format(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else format(value, ".6g")
    return str(value)


def _parse(kind: type, text: str) -> Any:
    if text == "":
        return math.nan if kind is float else None
    return kind(text)


def _open(path: Path, mode: str) -> Any:
    if path.suffix == ".gz":
        return gzip.open(path, mode + "t", newline="", encoding="utf-8")
    return open(path, mode, newline="", encoding="utf-8")


def write_rows(path: str | os.PathLike, rows: Iterable[dict], *,
               append: bool = False) -> None:
    """Write rows to a CSV file (gzip-compressed if the name ends in ``.gz``).

    Parameters
    ----------
    path : path-like
    rows : iterable of dict
        With the keys of :data:`COLUMNS`.
    append : bool, optional
        Append to an existing file (its header is not written again). The rows are
        written in one call and flushed to the disk, so that an interrupted run leaves
        whole models or a last line cut short, which :func:`read_rows` drops.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import COLUMNS, read_rows, write_rows
    >>> row = dict.fromkeys(COLUMNS)
    >>> row.update(seed=0, r=2, n=2, m=1, method="quadratic", kind="grid",
    ...            verdict="feasible", margin=-0.25)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rows.csv.gz"
    >>> write_rows(path, [row])
    >>> back = read_rows(path)[0]
    >>> back["verdict"], back["margin"], back["alpha"]
    ('feasible', -0.25, nan)
    """
    path = Path(path)
    new = not (append and path.exists() and path.stat().st_size > 0)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if new:
        w.writerow(COLUMNS)
    for row in rows:
        w.writerow([_format(row.get(k)) for k in COLUMNS])
    with _open(path, "w" if new else "a") as f:
        f.write(buf.getvalue())
        f.flush()
        if hasattr(f, "fileno"):
            try:
                os.fsync(f.fileno())
            except (OSError, io.UnsupportedOperation):
                pass


def read_rows(path: str | os.PathLike, *, earlier: bool = False) -> list[dict]:
    r"""The rows of a study table, typed as :data:`COLUMNS` (empty numbers as nan).

    A last line without its newline (a write cut short) is dropped.

    Parameters
    ----------
    path : path-like
    earlier : bool, optional
        Also read a table of an earlier schema, whose columns are some of
        :data:`COLUMNS` in the same order (such as ``random_models_before_issue28``,
        written before ``certificate`` and ``farkas_eps`` existed); the missing columns
        are nan (numbers) or None (strings).

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        If the header is not :data:`COLUMNS` (nor, with ``earlier``, an ordered subset of
        it) or a value does not parse.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import read_rows
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "other.csv"
    >>> _ = path.write_text("a,b\n1,2\n")
    >>> read_rows(path)
    Traceback (most recent call last):
        ...
    ValueError: other.csv: the columns are ['a', 'b'], expected [...]
    """
    path = Path(path)
    with _open(path, "r") as f:
        text = f.read()
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return []
    subset = [k for k in COLUMNS if k in header]
    if tuple(header) != tuple(COLUMNS) and not (earlier and subset == list(header)):
        raise ValueError(f"{path.name}: the columns are {header}, expected {list(COLUMNS)}")
    types = [(k, COLUMNS[k]) for k in header]
    missing = {k: (math.nan if t is float else None) for k, t in COLUMNS.items()
               if k not in header}
    rows = []
    for i, values in enumerate(reader, start=2):
        if len(values) != len(header):
            raise ValueError(f"{path.name}, line {i}: {len(values)} values, expected "
                             f"{len(header)}")
        try:
            row = dict(missing)
            row.update({k: _parse(t, v) for (k, t), v in zip(types, values)})
            rows.append({k: row[k] for k in COLUMNS})
        except ValueError as err:
            raise ValueError(f"{path.name}, line {i}: {err}") from None
    return rows


def verdict_changes(before: Sequence[dict], after: Sequence[dict]) -> Counter:
    """How the verdicts of the same rows (by :func:`row_key`) of two runs differ.

    Parameters
    ----------
    before, after : sequences of dict
        Rows of two study tables; rows of only one of them are not counted.

    Returns
    -------
    collections.Counter
        ``(verdict before, verdict after)`` -> number of rows, every pair that occurs
        (equal verdicts included).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import verdict_changes
    >>> row = {"seed": 0, "r": 2, "n": 2, "m": 1, "method": "global", "kind": "grid",
    ...        "alpha": 0.1, "phi": 1.0}
    >>> dict(verdict_changes([dict(row, verdict="infeasible")],
    ...                      [dict(row, verdict="undecided")]))
    {('infeasible', 'undecided'): 1}
    """
    old = {row_key(row): row["verdict"] for row in before}
    return Counter((old[k], row["verdict"]) for row in after
                   if (k := row_key(row)) in old)


def _finished(rows: list[dict], per_model: int) -> tuple[list[dict], set]:
    """The rows of complete models, and those models as ``(seed, r, n, m)``."""
    by_model = defaultdict(list)
    for row in rows:
        by_model[row["seed"], row["r"], row["n"], row["m"]].append(row)
    done = {k for k, v in by_model.items() if len(v) == per_model}
    return [row for k in by_model if k in done for row in by_model[k]], done


# ------------------------------------------------------------------------------ run

@dataclass
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    rows : list of dict
        Every row of the table, resumed and new.
    n_models : int
        Models in the table.
    n_resumed : int
        Models found finished in the file and not run again.
    wall_s : float
        Wall time of this call.
    processes : list of dict
        Per model run now: the facts of :func:`model_rows` (``pid``, ``rss_mb``,
        ``rss_peak_mb``, ``cache_mb``, ``compiled``, ``wall_s``), ``model`` (its
        ``(seed, r, n, m)``) and ``order`` (completion order), for the memory and load
        figures.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import StudyConfig, run_study
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=1,
    ...                   alphas=(0.1,), phis=(1.0,), methods=("quadratic",))
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "rows.csv"
    >>> run = run_study(cfg, out, executor="serial", progress=False)
    >>> run.n_models, run.n_resumed, len(run.processes)
    (1, 0, 1)
    """

    rows: list[dict] = field(repr=False)
    n_models: int
    n_resumed: int
    wall_s: float
    processes: list[dict] = field(repr=False)


def _local_cluster(n_workers: int) -> tuple[Any, Callable[[], None]]:
    try:
        import dask
        from dask.distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - the extra is pinned in requirements
        raise ImportError("the default executor is a Dask LocalCluster: install this "
                          "checkout's extra, pip install -e \".[distributed]\", or pass "
                          "executor=") from err
    # no work stealing: a model stays on the worker it was pinned to (_run_pinned)
    with dask.config.set({"distributed.scheduler.work-stealing": False}):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    client = Client(cluster)
    client.wait_for_workers(n_workers)

    def close() -> None:
        client.close()
        cluster.close()

    return client, close


def _dask_client(executor: Any) -> Any:
    """``executor`` if it is a ``distributed.Client`` (then ``distributed`` is already
    imported), else None."""
    dist = sys.modules.get("distributed")
    return executor if dist is not None and isinstance(executor, dist.Client) else None


def _cost(r: int, n: int, m: int) -> float:
    """A rough relative cost of one model of size ``(r, n, m)`` (the order in which
    structures are handed out: the most expensive first)."""
    return float(r * r * n * n * m)


def _groups(tasks: Sequence[tuple[int, int, int, int]]) -> list[list[tuple]]:
    """The tasks grouped by size ``(r, n, m)`` (one group per structure of every
    method), the groups of the largest estimated cost first, each in its given order."""
    groups: dict = {}
    for t in tasks:
        groups.setdefault(tuple(t[1:]), []).append(tuple(t))
    order = sorted(groups, key=lambda size: -_cost(*size) * len(groups[size]))
    return [groups[size] for size in order]


def _run_pinned(client: Any, config: StudyConfig, pending: list,
                keep: Callable[[list[dict], dict], None], depth: int = 2) -> None:
    """Run ``pending`` on the Dask ``client``'s workers, one size to one worker.

    Each worker is handed a whole group of ``_groups`` (every model of one size,
    so every structure of that size is compiled by one worker only), its models
    submitted to that worker (``workers=``) at most ``depth`` at a time, so that the
    rows of each model arrive, and are written, as soon as it is finished. A worker that
    runs out of groups takes the second half of the not yet submitted models of the
    worker that has the most (compiling those structures a second time, only at the
    end). The restrictions are loose: a model pinned to a worker that has left runs on
    another; so can a model that the scheduler's work stealing moves, which the
    LocalCluster of ``executor="local-cluster"`` turns off.
    """
    from distributed import as_completed as completed

    workers = list(client.scheduler_info()["workers"])
    if not workers:
        client.wait_for_workers(1)
        workers = list(client.scheduler_info()["workers"])
    queue = deque(_groups(pending))
    assigned: dict = {w: deque() for w in workers}
    running = dict.fromkeys(workers, 0)
    where: dict = {}
    seq = completed()

    def feed(w: str) -> None:
        while running[w] < depth:
            if not assigned[w]:
                if queue:
                    assigned[w].extend(queue.popleft())
                else:
                    donor = max(workers, key=lambda v: len(assigned[v]))
                    moved = [assigned[donor].pop()
                             for _ in range(len(assigned[donor]) // 2)]
                    if not moved:
                        return
                    assigned[w].extend(reversed(moved))
            fut = client.submit(_model_task, (config, assigned[w].popleft()),
                                workers=[w], allow_other_workers=True, pure=False)
            where[fut.key] = (w, fut)
            running[w] += 1
            seq.add(fut)

    for w in workers:
        feed(w)
    try:
        for fut in seq:
            w, _ = where.pop(fut.key)
            running[w] -= 1
            if fut.status != "finished":
                raise fut.exception()
            keep(*fut.result())
            feed(w)
    finally:
        for _, fut in where.values():  # an error or an interruption: stop the rest
            fut.cancel()


def run_study(config: StudyConfig, path: str | os.PathLike, *,
              executor: Executor | str = "local-cluster", n_workers: int = 2,
              resume: bool = True, progress: bool = True,
              tasks: Sequence[tuple[int, int, int, int]] | None = None) -> StudyRun:
    """Run the study, appending each finished model's rows to ``path``.

    Parameters
    ----------
    config : StudyConfig
    path : path-like
        The CSV file (plain: it is appended to model by model).
    executor : Executor, distributed.Client or {"local-cluster", "serial"}, optional
        Any :class:`concurrent.futures.Executor` (a process pool, a Dask client's
        ``get_executor()``), which takes the models one by one in the order of
        ``tasks``; a Dask ``distributed.Client``, whose workers are each handed every
        model of one size at a time (so that each compiles each structure
        ``(method, r, n, m)`` once; the largest sizes first, and a worker that runs out
        takes half of what another has left); ``"local-cluster"`` (default), the same on
        a Dask ``LocalCluster`` of ``n_workers`` single-threaded processes started for
        the call and closed after; ``"serial"`` runs in this process.
    n_workers : int, optional
        Workers of the local cluster.
    resume : bool, optional
        Keep the finished models already in ``path`` and run only the others (a model
        with fewer rows than :attr:`StudyConfig.rows_per_model`, cut short by an
        interruption, is run again). False starts a new file.
    progress : bool, optional
        Show a tqdm progress bar (on standard error).
    tasks : sequence of (seed, r, n, m), optional
        Run these models only (a slice of the study); all of ``config.tasks()`` by
        default.

    Returns
    -------
    StudyRun

    Raises
    ------
    TypeError
        If ``config`` is not a :class:`StudyConfig` or ``executor`` is neither an
        Executor nor a known name.
    ValueError
        If ``path``'s table does not have the study's columns.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import StudyConfig, run_study
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=2,
    ...                   alphas=(0.1,), phis=(1.0,), methods=("quadratic", "global"))
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "rows.csv"
    >>> run = run_study(cfg, out, executor="serial", progress=False)
    >>> run.n_models, len(run.rows), run.n_resumed
    (2, 6, 0)
    >>> run_study(cfg, out, executor="serial", progress=False).n_resumed
    2
    """
    if not isinstance(config, StudyConfig):
        raise TypeError(f"config must be a StudyConfig, got {type(config).__name__}")
    client = _dask_client(executor)
    if not (isinstance(executor, Executor) or client is not None
            or (isinstance(executor, str) and executor in ("local-cluster", "serial"))):
        raise TypeError(f"executor must be a concurrent.futures.Executor, a "
                        f"distributed.Client, 'local-cluster' or 'serial', got {executor!r}")
    n_workers = integer("n_workers", n_workers, minimum=1)
    path = Path(path)
    todo = list(config.tasks() if tasks is None else tasks)
    kept, done = [], set()
    if resume and path.exists():
        kept, done = _finished(read_rows(path), config.rows_per_model)
    # rewrite the file with whole models only, then append
    write_rows(path, kept)
    pending = [t for t in todo if tuple(t) not in done]
    t0 = time.perf_counter()
    close = None
    if isinstance(executor, str) and executor == "local-cluster" and pending:
        client, close = _local_cluster(n_workers)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), initial=len(todo) - len(pending), unit="model",
                   desc="models")
    rows = list(kept)
    processes = []
    def keep(new: list[dict], proc: dict) -> None:
        write_rows(path, new, append=True)
        rows.extend(new)
        processes.append({**proc, "model": _key(new[0]), "order": len(processes)})
        if bar is not None:
            bar.update(1)

    futures = []
    try:
        if client is not None and pending:
            _run_pinned(client, config, pending, keep)
            pending = []
        elif not isinstance(executor, Executor):
            # "serial" (or nothing left to run): one model after the other, each written
            # as soon as it is finished
            for t in pending:
                keep(*_model_task((config, t)))
            pending = []
        futures = [executor.submit(_model_task, (config, t)) for t in pending]
        written = set()
        for fut in as_completed(futures):
            if fut.exception() is not None:
                # a task failed (not a design: their failures are rows): keep every
                # model already finished, stop the rest, and report the error
                for other in futures:
                    other.cancel()
                for other in futures:
                    if (other is not fut and other not in written and other.done()
                            and not other.cancelled() and other.exception() is None):
                        keep(*other.result())
                        written.add(other)
                raise fut.exception()
            keep(*fut.result())
            written.add(fut)
    finally:
        if bar is not None:
            bar.close()
        if close is not None:
            close()
    models = {(row["seed"], row["r"], row["n"], row["m"]) for row in rows}
    return StudyRun(rows, len(models), len(done & {tuple(t) for t in todo}),
                    time.perf_counter() - t0, processes)


# -------------------------------------------------------------------------- summary

def _key(row: dict) -> tuple[int, int, int, int]:
    return row["seed"], row["r"], row["n"], row["m"]


def row_key(row: dict) -> tuple:
    """What a row is about: ``(seed, r, n, m, method, kind, alpha, phi)``.

    ``alpha`` and ``phi`` are None where the row has none (the quadratic PDC), and
    ``phi`` is None for a search (its ``phi`` is the search's result, not its input), so
    that rows of two runs of the same model compare by key.

    Parameters
    ----------
    row : dict
        A row of the study table.

    Returns
    -------
    tuple

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import row_key
    >>> row_key({"seed": 3, "r": 2, "n": 2, "m": 1, "method": "global",
    ...          "kind": "phi_max", "alpha": 0.1, "phi": 4.2})
    (3, 2, 2, 1, 'global', 'phi_max', 0.1, None)
    >>> row_key({"seed": 3, "r": 2, "n": 2, "m": 1, "method": "quadratic",
    ...          "kind": "grid", "alpha": math.nan, "phi": math.nan})[6:]
    (None, None)
    """
    alpha = None if math.isnan(row["alpha"]) else row["alpha"]
    phi = None if row["kind"] != "grid" or math.isnan(row["phi"]) else row["phi"]
    return _key(row) + (row["method"], row["kind"], alpha, phi)


def _share(k: int, total: int) -> float | None:
    return k / total if total else None


def phi_gains(rows: Sequence[dict], with_l: str = "global",
              without_l: str = "global-noL") -> list[dict]:
    """The gain in the largest certified ``phi`` from ``L``, model by model.

    A search ends ``"bracketed"`` (``phi`` certified feasible, ``phi_hi`` certified
    infeasible), ``"above"`` (feasible at the bracket's upper end: the bound is at least
    that), ``"below"`` (not certified feasible at its lower end) or ``"unbracketed"``.

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table.
    with_l, without_l : str, optional
        The two methods compared.

    Returns
    -------
    list of dict
        One per model with both searches: ``seed``, ``r``, ``n``, ``m``, the two
        statuses ``status_l``, ``status_nol``, the bounds ``phi_l``, ``phi_nol`` (nan
        unless certified feasible), and ``gain = phi_l / phi_nol``, a number only when
        both searches are bracketed (else nan), and ``gain_at_least``, the lower bound
        ``phi_l / phi_nol`` when ``L``'s search ended above the bracket and the other's
        bracketed (else nan).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, phi_gains
    >>> def search(method, phi, status):
    ...     row = dict.fromkeys(COLUMNS, math.nan)
    ...     row.update(seed=0, r=2, n=2, m=1, method=method, kind="phi_max", phi=phi,
    ...                verdict="feasible", search_status=status)
    ...     return row
    >>> g = phi_gains([search("global", 3.0, "bracketed"),
    ...                search("global-noL", 1.5, "bracketed")])
    >>> g[0]["gain"], math.isnan(g[0]["gain_at_least"])
    (2.0, True)
    """
    search = {(_key(row), row["method"]): row for row in rows if row["kind"] == "phi_max"}
    out = []
    for (key, method), row in search.items():
        if method != with_l or (key, without_l) not in search:
            continue
        other = search[key, without_l]
        phi_l = row["phi"] if row["verdict"] == "feasible" else math.nan
        phi_nol = other["phi"] if other["verdict"] == "feasible" else math.nan
        sl, snol = row["search_status"], other["search_status"]
        both = sl == snol == "bracketed" and row["verdict"] == other["verdict"] == "feasible"
        above = (sl == "above" and snol == "bracketed"
                 and row["verdict"] == other["verdict"] == "feasible")
        out.append({"seed": key[0], "r": key[1], "n": key[2], "m": key[3],
                    "status_l": sl, "status_nol": snol, "phi_l": phi_l,
                    "phi_nol": phi_nol, "gain": phi_l / phi_nol if both else math.nan,
                    "gain_at_least": phi_l / phi_nol if above else math.nan})
    return out


#: The standard normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, *, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial share ``k / n``.

    The interval of the share ``p`` of a population from ``k`` successes in ``n``
    independent draws: the ``p`` at which ``|k / n - p| <= z sqrt(p (1 - p) / n)``
    (Wilson, 1927). Unlike the normal ("Wald") interval it stays inside [0, 1] and does
    not collapse to a point at ``k = 0`` or ``k = n``, which matters for the rare events
    the study counts. ``z = 1.96`` gives a 95 % interval.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Draws, ``n >= 1``.
    z : float, optional
        The normal quantile (> 0).

    Returns
    -------
    (float, float)
        The lower and upper end.

    Raises
    ------
    ValueError
        If ``n < 1``, ``k`` is outside ``[0, n]`` or ``z <= 0``.

    Examples
    --------
    >>> from tsfuzzy.paper.study import wilson_interval
    >>> [round(x, 2) for x in wilson_interval(27, 46)]
    [0.44, 0.72]
    >>> lo, hi = wilson_interval(0, 100)
    >>> lo, round(hi, 3)
    (0.0, 0.037)
    """
    n = integer("n", n, minimum=1)
    k = integer("k", k, minimum=0)
    if k > n:
        raise ValueError(f"k must be at most n = {n}, got {k}")
    z = positive_scalar("z", z)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # at k = 0 (k = n) the lower (upper) end is exactly 0 (1); the formula's rounding is not
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def strict_gains(rows: Sequence[dict], with_l: str = "global",
                 without_l: str = "global-noL") -> list[dict]:
    """Model by model: where ``with_l`` certifies what ``without_l`` certifies infeasible.

    A model shows a *certified strict gain* when, at one ``alpha``, some ``phi`` has
    ``with_l`` certified feasible and ``without_l`` certified infeasible: at a grid point,
    or in the searches, when the bound ``phi`` certified for ``with_l`` is at least the
    ``phi_hi`` certified infeasible for ``without_l``. (A solution at ``phi`` solves the
    conditions at every smaller bound too: the blocks are affine in the derivative vertex
    and the smaller polytope lies inside the larger, so ``with_l`` is feasible at
    ``phi_hi``.) Both searches bisect the same grid of ``log phi``, so a gain, when there
    is one, is a whole number of the grid's steps, and one step is a certified gain.

    A model is *informative* when its searches could show a gain: not both ended above
    the bracket (every ``phi`` tried is feasible for both) and not both below it (the
    lower end is feasible for neither).

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table (whole models).
    with_l, without_l : str, optional
        The two methods compared.

    Returns
    -------
    list of dict
        One per model that has both searches, in the order of ``(seed, r, n, m)``:
        ``seed``, ``r``, ``n``, ``m``; ``grid_points``, the number of grid points with
        a certified strict gain; ``search_gain`` (bool), a certified strict gain in the
        searches; ``gain`` (bool), either; ``informative`` (bool).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, strict_gains
    >>> def search(method, phi, phi_hi, status):
    ...     row = dict.fromkeys(COLUMNS, math.nan)
    ...     row.update(seed=0, r=2, n=2, m=1, method=method, kind="phi_max", alpha=0.1,
    ...                phi=phi, phi_hi=phi_hi, verdict="feasible", search_status=status)
    ...     return row
    >>> g = strict_gains([search("global", 2.0, 2.2, "bracketed"),
    ...                   search("global-noL", 1.8, 2.0, "bracketed")])
    >>> g[0]["search_gain"], g[0]["grid_points"], g[0]["informative"]
    (True, 0, True)
    """
    rows = list(rows)
    search = {(_key(row), row["method"]): row for row in rows if row["kind"] == "phi_max"}
    grid = {(_key(row), row["method"], row["alpha"], row["phi"]): row
            for row in rows if row["kind"] == "grid"}
    points: Counter = Counter()
    for (key, method, alpha, phi), row in grid.items():
        other = grid.get((key, without_l, alpha, phi))
        if (method == with_l and other is not None and row["verdict"] == "feasible"
                and other["verdict"] == "infeasible"):
            points[key] += 1
    out = []
    for key in sorted({k for k, method in search if method == with_l}):
        if (key, without_l) not in search:
            continue
        a, b = search[key, with_l], search[key, without_l]
        found = bool(a["verdict"] == "feasible" and np.isfinite(b["phi_hi"])
                     and a["alpha"] == b["alpha"] and a["phi"] >= b["phi_hi"])
        statuses = {a["search_status"], b["search_status"]}
        informative = statuses not in ({"above"}, {"below"})
        out.append({"seed": key[0], "r": key[1], "n": key[2], "m": key[3],
                    "grid_points": points[key], "search_gain": found,
                    "gain": found or points[key] > 0, "informative": informative})
    return out


def claim_rules(rows: Sequence[dict], *, threshold: float = 0.05) -> dict:
    """The three rules of chapter 9, stated before counting, applied to a study table.

    1. **Strictness**: the claim holds if at least one model shows a certified strict
       gain of Theorem 2 with ``L`` over Theorem 2 without it (:func:`strict_gains`).
    2. **Frequency**: the share of such models with its 95 % Wilson interval
       (:func:`wilson_interval`) against ``threshold``: ``"frequent"`` if the interval
       lies above it, ``"rare"`` if below, ``"unresolved"`` if it contains it.
    3. **Against the quadratic PDC**: the models that the quadratic PDC conditions
       certify while Theorem 2 with ``L`` is certified feasible at no grid point of the
       same model.

    Undecided rows never count for a rule.

    Parameters
    ----------
    rows : sequence of dict
        Rows of a study table (whole models), with the methods ``"quadratic"``,
        ``"global-noL"`` and ``"global"``.
    threshold : float, optional
        Rule 2's threshold, in (0, 1).

    Returns
    -------
    dict
        ``n_models``; ``strict`` (models with a certified strict gain), ``strict_grid``
        and ``strict_search`` (at a grid point, in the searches); ``share`` and
        ``interval`` of rule 2, ``rule2`` its word and ``threshold``; ``informative``
        (models whose searches could show a gain) and ``informative_gain`` (those with
        a certified gain); ``quadratic`` (models the quadratic PDC certifies),
        ``quadratic_only`` (the sorted ``(seed, r, n, m)`` of rule 3),
        ``quadratic_only_infeasible`` (those where Theorem 2 with ``L`` is certified
        infeasible at every grid point) and ``quadratic_only_interval`` (the share of
        ``quadratic_only`` among ``quadratic``, 95 %; None without such models);
        ``undecided`` and ``rows``.

    Raises
    ------
    ValueError
        If ``rows`` is empty or ``threshold`` is not in (0, 1).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import COLUMNS, claim_rules
    >>> def row(method, kind, verdict, **values):
    ...     out = dict.fromkeys(COLUMNS, math.nan)
    ...     out.update(seed=0, r=2, n=2, m=1, method=method, kind=kind, verdict=verdict,
    ...                **values)
    ...     return out
    >>> rows = [row("quadratic", "grid", "feasible"),
    ...         row("global", "grid", "infeasible", alpha=0.1, phi=1.0),
    ...         row("global-noL", "grid", "infeasible", alpha=0.1, phi=1.0),
    ...         row("global", "phi_max", "infeasible", alpha=0.1, search_status="below"),
    ...         row("global-noL", "phi_max", "infeasible", alpha=0.1,
    ...             search_status="below")]
    >>> rules = claim_rules(rows)
    >>> rules["strict"], rules["rule2"], rules["quadratic_only"]
    (0, 'unresolved', [(0, 2, 2, 1)])
    """
    rows = list(rows)
    if not rows:
        raise ValueError("rows must hold at least one model, got none")
    threshold = positive_scalar("threshold", threshold)
    if not threshold < 1:
        raise ValueError(f"threshold must be in (0, 1), got {threshold}")
    strict = strict_gains(rows)
    n_models = len({_key(row) for row in rows})
    n_strict = sum(g["gain"] for g in strict)
    lo, hi = wilson_interval(n_strict, n_models)
    rule2 = "frequent" if lo > threshold else "rare" if hi < threshold else "unresolved"
    informative = [g for g in strict if g["informative"]]
    quad_ok = {_key(row) for row in rows
               if row["method"] == "quadratic" and row["verdict"] == "feasible"}
    l_grid: dict = defaultdict(set)
    for row in rows:
        if row["method"] == "global" and row["kind"] == "grid":
            l_grid[_key(row)].add(row["verdict"])
    quad_only = sorted(k for k in quad_ok if "feasible" not in l_grid[k])
    return {"n_models": n_models, "strict": n_strict,
            "strict_grid": sum(g["grid_points"] > 0 for g in strict),
            "strict_search": sum(g["search_gain"] for g in strict),
            "share": n_strict / n_models, "interval": (lo, hi), "rule2": rule2,
            "threshold": threshold, "informative": len(informative),
            "informative_gain": sum(g["gain"] for g in informative),
            "quadratic": len(quad_ok), "quadratic_only": quad_only,
            "quadratic_only_infeasible": sum(l_grid[k] == {"infeasible"}
                                             for k in quad_only),
            "quadratic_only_interval": wilson_interval(len(quad_only), len(quad_ok))
            if quad_ok else None,
            "undecided": sum(row["verdict"] == "undecided" for row in rows),
            "rows": len(rows)}


def summarize(rows: Sequence[dict], config: StudyConfig) -> dict:
    """The study's figures: shares certified, the claim counted, the gain from ``L``.

    Parameters
    ----------
    rows : sequence of dict
        Rows of the study table (whole models).
    config : StudyConfig
        The configuration they were run with.

    Returns
    -------
    dict
        JSON values:

        * ``n_models``, ``n_rows``, ``n_undecided``, ``share_undecided``,
          ``closed_loop_failed`` (feasible grid designs whose sampled decrease check
          failed);
        * ``by_size``: per ``(r, n, m)``, method and grid point (``alpha``, ``phi``:
          None for the quadratic PDC), the counts ``feasible``, ``infeasible``,
          ``undecided`` and ``share_feasible``;
        * ``quadratic_share``: per ``"r,n,m"``, the share of models the quadratic PDC
          conditions certify;
        * ``only_l``: grid points ``(model, alpha, phi)`` at which Theorem 2 with ``L``
          is certified feasible and every other method certified infeasible (the claim,
          counted), in all and per point, with the models where it happens at least
          once;
        * ``l_over_nol``: grid points where ``L`` turns a certified infeasible Theorem 2
          into a certified feasible one;
        * ``against_l``: grid points where another method is certified feasible and
          Theorem 2 with ``L`` certified infeasible (evidence against "less
          conservative" in general), by method;
        * ``phi_gain``: the gain ``phi_max(L) / phi_max(no L)`` over the models where
          both searches are bracketed (:func:`phi_gains`): quantiles, the share above
          ``1 + search_rtol``, the bisection's stopping ratio (not a resolution: both
          searches bisect one grid, so a gain of one step is already certified, see
          :func:`strict_gains`), the same share by size, the models where ``L``'s bound is above
          the bracket and the other's inside it (a gain of at least the ratio), the
          models where only ``L`` is feasible at the bracket's lower end, and the models
          where both bounds are above the bracket (``phi`` does not limit either).

    Examples
    --------
    >>> from tsfuzzy.paper.study import StudyConfig, model_rows, summarize
    >>> cfg = StudyConfig(rules=(2,), states=(2,), inputs=(1,), models_per_size=1,
    ...                   alphas=(0.1,), phis=(1.0,))
    >>> rows, _ = model_rows(cfg, 0, 2, 2, 1)
    >>> s = summarize(rows, cfg)
    >>> s["n_models"], s["n_rows"], s["only_l"]["points"]
    (1, 7, 1)
    """
    if not isinstance(config, StudyConfig):
        raise TypeError(f"config must be a StudyConfig, got {type(config).__name__}")
    rows = list(rows)
    models = sorted({_key(row) for row in rows})
    undecided = int(sum(row["verdict"] == "undecided" for row in rows))
    grid = {(k[:4], k[4], k[6], k[7]): row
            for row in rows if row["kind"] == "grid" for k in [row_key(row)]}
    counts: dict = defaultdict(lambda: dict.fromkeys(VERDICTS, 0))
    for (key, method, alpha, phi), row in grid.items():
        counts[key[1:], method, alpha, phi][row["verdict"]] += 1
    by_size = []
    for (size, method, alpha, phi), c in sorted(
            counts.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2] or 0,
                                            kv[0][3] or 0)):
        total = sum(c.values())
        by_size.append({"r": size[0], "n": size[1], "m": size[2], "method": method,
                        "alpha": alpha, "phi": phi, **c,
                        "share_feasible": _share(c["feasible"], total)})
    quadratic_share = {f"{d['r']},{d['n']},{d['m']}": d["share_feasible"]
                       for d in by_size if d["method"] == "quadratic"}

    points = [(a, p) for a in config.alphas for p in config.phis]
    others = [k for k in config.methods if k != "global"]
    only_l = {f"{a:g},{p:g}": 0 for a, p in points}
    l_over_nol = dict(only_l)
    against: dict = {k: 0 for k in others}
    models_only_l = set()
    n_points = 0
    for key in models:
        for a, p in points:
            g = grid.get((key, "global", a, p))
            if g is None:
                continue
            n_points += 1
            v = {k: (grid.get((key, k, a, p)) or grid.get((key, k, None, None)) or {}
                     ).get("verdict") for k in others}
            if g["verdict"] == "feasible" and all(x == "infeasible" for x in v.values()):
                only_l[f"{a:g},{p:g}"] += 1
                models_only_l.add(key)
            if g["verdict"] == "feasible" and v.get("global-noL") == "infeasible":
                l_over_nol[f"{a:g},{p:g}"] += 1
            if g["verdict"] == "infeasible":
                for k, x in v.items():
                    against[k] += int(x == "feasible")

    gains = phi_gains(rows)
    both = np.array([g["gain"] for g in gains if np.isfinite(g["gain"])])
    resolution = 1.0 + config.search_rtol
    by_size_gain = defaultdict(lambda: [0, 0])
    for g in gains:
        if np.isfinite(g["gain"]):
            cell = by_size_gain[f"{g['r']},{g['n']},{g['m']}"]
            cell[0] += 1
            cell[1] += bool(g["gain"] > resolution)
    phi_gain = {
        "models_both_certified": int(both.size),
        "quantiles": ({q: float(np.quantile(both, float(q))) for q in
                       ("0", "0.1", "0.25", "0.5", "0.75", "0.9", "1")}
                      if both.size else {}),
        "share_above_resolution": _share(int((both > resolution).sum()), both.size),
        "resolution": resolution,
        "gain_at_least": [float(g["gain_at_least"]) for g in gains
                          if np.isfinite(g["gain_at_least"])],
        "both_above": int(sum(g["status_l"] == g["status_nol"] == "above"
                              for g in gains)),
        "only_l_at_lower_end": int(sum(bool(np.isfinite(g["phi_l"])
                                            and np.isnan(g["phi_nol"])) for g in gains)),
        "share_above_resolution_by_size": {k: _share(v[1], v[0])
                                           for k, v in sorted(by_size_gain.items())},
    }
    closed_loop_failed = sum(row["closed_loop"] == "failed" for row in rows)
    return {"n_models": len(models), "n_rows": len(rows), "n_undecided": undecided,
            "share_undecided": _share(undecided, len(rows)),
            "closed_loop_failed": closed_loop_failed, "by_size": by_size,
            "quadratic_share": quadratic_share,
            "only_l": {"points": n_points, "count": sum(only_l.values()),
                       "by_point": only_l, "models": len(models_only_l)},
            "l_over_nol": {"count": sum(l_over_nol.values()), "by_point": l_over_nol},
            "against_l": against, "phi_gain": phi_gain}
