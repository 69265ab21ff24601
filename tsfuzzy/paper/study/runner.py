"""Running the study: every row of one model (the unit of work), and every model through
an executor or a Dask ``LocalCluster`` whose workers each take whole sizes, appended to
the table and resumed from it."""

from __future__ import annotations

import math
import os
import sys
import time
from collections import defaultdict, deque
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ... import designs
from ..._validation import integer
from ...checks import check_decrease
from ...results import INFEASIBLE, NO_MARGIN
from ...search import largest_phi
from .. import examples
from .config import COLUMNS, StudyConfig
from .table import model_key, read_rows, write_rows

__all__ = [
    "StudyRun",
    "model_rows",
    "run_study",
    "study_model",
]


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
        The model, as :func:`~tsfuzzy.paper.study.runner.study_model` builds it for the configuration's population.

    Returns
    -------
    rows : list of dict
        :attr:`~tsfuzzy.paper.study.config.StudyConfig.rows_per_model` rows with the keys of :data:`~tsfuzzy.paper.study.config.COLUMNS`.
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
            # ruled out at the bracket's lower end: exactly, or with no margin
            verdict = ("undecided" if res.n_undecided else
                       NO_MARGIN if res.kind_hi == "bounded" else INFEASIBLE)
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



@dataclass
class StudyRun:
    """What :func:`~tsfuzzy.paper.study.runner.run_study` did.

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
        Per model run now: the facts of :func:`~tsfuzzy.paper.study.runner.model_rows` (``pid``, ``rss_mb``,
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


def _finished(rows: list[dict], per_model: int) -> tuple[list[dict], set]:
    """The rows of complete models, and those models as ``(seed, r, n, m)``."""
    by_model = defaultdict(list)
    for row in rows:
        by_model[row["seed"], row["r"], row["n"], row["m"]].append(row)
    done = {k for k, v in by_model.items() if len(v) == per_model}
    return [row for k in by_model if k in done for row in by_model[k]], done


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
        with fewer rows than :attr:`~tsfuzzy.paper.study.config.StudyConfig.rows_per_model`, cut short by an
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
        If ``config`` is not a :class:`~tsfuzzy.paper.study.config.StudyConfig` or ``executor`` is neither an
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
        processes.append({**proc, "model": model_key(new[0]), "order": len(processes)})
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
