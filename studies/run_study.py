"""The model study of chapter 9, in a clean checkout of HEAD; recorded in studies/.

``make study`` (or ``.venv/bin/python studies/run_study.py``) clones the repository's
last commit into a temporary directory, so that only committed files take part, and
runs there with the running Python environment (nothing is downloaded) and the clone's
own ``tsfuzzy`` first on ``PYTHONPATH``, as ``make benchmarks`` does:

1. **the speed-up**: a slice of the study (``--slice`` models of each size, 18 by
   default) serially in this process, then on a fresh one-worker Dask ``LocalCluster``
   (a serial run in a worker's environment: Dask starts its workers with one BLAS
   thread, where this process lets OpenBLAS use every core), then on a fresh two-worker
   ``LocalCluster``; the three wall times, the load average along each run, every
   worker's resident size through the run, and whether every verdict of the serial and
   the two-worker runs agrees. On a cluster, :func:`tsfuzzy.paper.study.run_study` hands each
   worker every model of one size at a time, so that each structure is compiled by one
   worker;
2. **the study**: every model of :class:`tsfuzzy.paper.study.StudyConfig` (``--models-per-size``
   of each size) on a two-worker ``LocalCluster``, with a progress bar. Each finished
   model's rows are appended to ``studies/<table>.partial.csv`` in this working tree, so
   that an interrupted run, started again at the same commit, resumes there and redoes
   no finished model (``--fresh`` starts over);
3. **the record**: the table, sorted, as ``studies/<table>.csv.gz``
   (:data:`tsfuzzy.paper.study.COLUMNS`), and the population's record: commit, date, machine,
   versions and load, the population and the configuration, the timings, the workers'
   resident sizes along the run, and :func:`tsfuzzy.paper.study.summarize` of the table. No
   path of the machine is recorded.

Two populations (``--population``), each with its own table and record side by side:

* ``random`` (default): :func:`tsfuzzy.paper.examples.random_model`, r = 2, 3, 4, 112 models
  of each size (2016); ``studies/random_models.csv.gz`` and ``studies/record.json``
  (what chapter 9 reads);
* ``plants``: the sector models of :func:`tsfuzzy.paper.examples.random_plant`, r = 2, 4, 8
  (p = 1, 2, 3 premise variables), 56 models of each size (1008);
  ``studies/plant_models.csv.gz`` and ``studies/plant_record.json``.

Both have n = 2, 3, 4 and m = 1, 2, and the grid and searches of
:class:`tsfuzzy.paper.study.StudyConfig` (``alpha`` in {0.04, 0.1, 1}, ``phi`` in {0.1, 1,
10}); each record names its ``population`` and holds its whole configuration.

``--rules`` replaces the population's numbers of rules (the record holds the
configuration run), and ``--skip-slice`` leaves step 1 out of a study run.

``--slice-only`` runs step 1 alone and adds it to the population's record as its
``speedup`` section (with its own commit, date, machine and load), leaving the table,
the summary and the rest of the record as they are (a population without a record gets
one that holds only this section); ``--skip-one-worker`` leaves out the one-worker run.

``--cost-only`` projects the whole study's wall time from a slice (``--cost-models``
models of each size, 6 by default) run on the cluster as the study runs, and the part of
it that is Clarabel's own time, and adds them to the population's record as its
``cost`` section (:func:`cost`).

``--memory-only`` measures, in the same kind of clean clone, whether a worker's resident
size grows with the number of models at a fixed size: one fresh process runs
``--memory-models`` models of the largest size one after the other and reads its
resident size after each; the record's ``memory_growth`` (added to the population's
existing record) gives it after the first quarter and after all of them. The study's
own ``memory`` figures mix that growth with the growth from larger problems and from
the cache of compiled problems filling up, which is bounded in bytes (256 MiB by
default, ``TSFUZZY_PROBLEM_CACHE_MB`` in the environment, which the workers inherit:
:func:`tsfuzzy.set_problem_cache_limits`).

Run:  .venv/bin/python studies/run_study.py [--population P] [--models-per-size N]
          [--slice K] [--fresh]
      .venv/bin/python studies/run_study.py --slice-only [--population P] [--slice K]
      .venv/bin/python studies/run_study.py --memory-only [--memory-models N]
      .venv/bin/python studies/run_study.py --cost-only [--population P] [--cost-models K]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Self

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "benchmarks"))

import book_build
import run_all

#: population -> (the stem of its table's files, its record)
FILES = {"random": ("random_models", "record.json"),
         "plants": ("plant_models", "plant_record.json")}
#: population -> the sizes of its configuration and its models of each size
POPULATIONS = {"random": {"rules": (2, 3, 4), "models_per_size": 112},
               "plants": {"rules": (2, 4, 8), "models_per_size": 56}}
SCHEMA = 1


def files(population: str) -> tuple[str, str, str, str]:
    """``(partial table, its metadata, table, record)``: file names in studies/."""
    stem, record = FILES[population]
    return f"{stem}.partial.csv", f"{stem}.partial.json", f"{stem}.csv.gz", record


def config(population: str, models_per_size: int | None = None,
           rules: tuple[int, ...] | None = None):
    """The population's study configuration (its own models per size and rule counts by
    default)."""
    from tsfuzzy.paper import study

    spec = dict(POPULATIONS[population])
    if models_per_size is not None:
        spec["models_per_size"] = models_per_size
    if rules:
        spec["rules"] = tuple(rules)
    return study.StudyConfig(population=population, **spec)


class LoadSampler:
    """The 1-minute load average every ``every`` seconds while in a ``with`` block."""

    def __init__(self, every: float = 10.0) -> None:
        self.every, self.samples = every, []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while True:
            self.samples.append(os.getloadavg()[0])
            if self._stop.wait(self.every):
                return

    def __enter__(self) -> Self:
        self.start = _load()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.end = _load()

    def summary(self) -> dict:
        return {"at_start": self.start, "at_end": self.end,
                "one_minute_mean": round(sum(self.samples) / len(self.samples), 2),
                "one_minute_max": round(max(self.samples), 2),
                "samples": len(self.samples)}


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _verdicts(rows: list[dict]) -> dict:
    from tsfuzzy.paper.study import row_key

    return {row_key(r): r["verdict"] for r in rows}


def _json_safe(value):
    """``value`` with every nan or infinity replaced by None (strict JSON)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _memory(processes: list[dict]) -> dict:
    """Per worker, the median resident size over its first and its last quarter of
    models (in completion order): flat if the two agree; the largest after a model, the
    process's peak (``VmHWM``) and the cache of compiled problems at the end."""
    by_pid: dict = {}
    for p in sorted(processes, key=lambda p: p["order"]):
        by_pid.setdefault(p["pid"], []).append(p)
    workers = []
    for i, procs in enumerate(by_pid.values()):
        rss = [p["rss_mb"] for p in procs]
        peak = [p.get("rss_peak_mb", math.nan) for p in procs]
        q = max(1, len(rss) // 4)
        first, last = sorted(rss[:q]), sorted(rss[-q:])
        workers.append({"worker": i, "models": len(rss),
                        "rss_mb_first_quarter": first[len(first) // 2],
                        "rss_mb_last_quarter": last[len(last) // 2],
                        "rss_mb_max": max(rss),
                        "rss_peak_mb": max(peak) if all(map(math.isfinite, peak))
                        else None,
                        "cache_mb_max": max(p.get("cache_mb", math.nan) for p in procs),
                        "cache_mb_last": procs[-1].get("cache_mb")})
    return {"workers": workers}


def _sorted(rows: list[dict], methods: tuple) -> list[dict]:
    order = {k: i for i, k in enumerate(methods)}

    def key(r: dict) -> tuple:
        return (r["r"], r["n"], r["m"], r["seed"], order[r["method"]], r["kind"] != "grid",
                -1.0 if math.isnan(r["alpha"]) else r["alpha"],
                -1.0 if math.isnan(r["phi"]) or r["kind"] != "grid" else r["phi"])

    return sorted(rows, key=key)


def memory_growth(cfg, n_models: int) -> dict:
    """Resident size of this process along ``n_models`` models of the largest size."""
    import tsfuzzy
    from tsfuzzy.paper import study

    size = cfg.sizes[-1]
    rss = []
    t0 = time.perf_counter()
    for seed in range(n_models):
        _, proc = study.model_rows(cfg, seed, *size)
        rss.append(proc["rss_mb"])
    q = max(1, n_models // 4)
    cache = tsfuzzy.problem_cache_info()
    return {"size": list(size), "models": n_models, "wall_s": time.perf_counter() - t0,
            "rss_mb_after_first_quarter": rss[q - 1], "rss_mb_after_all": rss[-1],
            "rss_mb_max": max(rss), "growth_mb_per_100_models":
            100.0 * (rss[-1] - rss[q - 1]) / max(1, n_models - q),
            "compiled_problems_cached": cache.size, "load_average_after": _load()}


def speedup(cfg, k: int, workers: int, one_worker: bool = True) -> dict:
    """The slice of ``k`` models of each size serially, on one worker and on
    ``workers``: wall times, load, memory, and whether the verdicts agree."""
    from tsfuzzy.paper import study

    tasks = [t for t in cfg.tasks() if t[0] < cfg.first_seed + k]
    tmp = Path(tempfile.mkdtemp(prefix="tsfuzzy-slice-"))
    runs, loads = {}, {}
    plan = [("serial", "serial", 1)]
    plan += [("one_worker", "local-cluster", 1)] if one_worker else []
    plan += [("cluster", "local-cluster", workers)]
    for name, executor, n in plan:
        where = "in this process" if executor == "serial" else \
            f"on a LocalCluster of {n} worker{'s' * (n > 1)}"
        print(f"=== speed-up slice: {len(tasks)} models {where}", flush=True)
        with LoadSampler() as load:
            runs[name] = study.run_study(cfg, tmp / f"{name}.csv", executor=executor,
                                         n_workers=n, resume=False, tasks=tasks)
        loads[name] = load.summary()
        print(f"    {runs[name].wall_s:.1f} s, load {loads[name]}", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    serial, cluster = runs["serial"], runs["cluster"]
    vs, vc = _verdicts(serial.rows), _verdicts(cluster.rows)
    differ = sorted(str(k) for k in vs if vs[k] != vc.get(k))
    out = {"slice_models_per_size": k, "slice_models": len(tasks), "workers": workers,
           "slice_serial_s": serial.wall_s, "slice_cluster_s": cluster.wall_s,
           "slice_speedup": serial.wall_s / cluster.wall_s}
    if one_worker:
        out["slice_one_worker_s"] = runs["one_worker"].wall_s
        out["slice_speedup_over_one_worker"] = runs["one_worker"].wall_s / cluster.wall_s
    out.update({"slice_verdicts_compared": len(vs), "slice_verdicts_differ": differ[:20],
                "slice_models_run": {name: len(run.processes)
                                     for name, run in runs.items()},
                "load_average": loads,
                "memory": {name: _memory(run.processes) for name, run in runs.items()}})
    print(f"    speed-up {out['slice_speedup']:.2f}", flush=True)
    return out


def cost(cfg, k: int, workers: int) -> dict:
    """The whole study's wall time on ``workers``, projected from a slice.

    The slice (the first ``k`` models of each size) runs on a ``LocalCluster`` of
    ``workers`` as the study does. Per size, the first model a worker runs compiles the
    problems of that size; the projection charges it once per size and every other model
    of the size at the mean of the slice's others:
    ``sum over sizes (first + (N - 1) mean) / workers`` with ``N`` the configuration's
    models per size (a lower bound of the wall time when the workers' loads are not
    even). Clarabel's own share of the grid designs' wall time (the searches record no
    solve time) gives what is left when every line of Python costs nothing: the floor.
    """
    from tsfuzzy.paper import study

    tasks = [t for t in cfg.tasks() if t[0] < cfg.first_seed + k]
    tmp = Path(tempfile.mkdtemp(prefix="tsfuzzy-cost-"))
    print(f"=== cost slice: {len(tasks)} models on a LocalCluster of {workers} workers",
          flush=True)
    with LoadSampler() as load:
        run = study.run_study(cfg, tmp / "cost.csv", executor="local-cluster",
                              n_workers=workers, resume=False, tasks=tasks)
    shutil.rmtree(tmp, ignore_errors=True)
    by_size: dict = {}
    for p in sorted(run.processes, key=lambda p: p["order"]):
        by_size.setdefault(tuple(p["model"][1:]), []).append(p["wall_s"])
    grid = [row for row in run.rows if row["kind"] == "grid"]
    clarabel = sum(row["solve_time"] for row in grid if math.isfinite(row["solve_time"]))
    grid_wall = sum(row["wall_time"] for row in grid if math.isfinite(row["wall_time"]))
    sizes, projected = [], 0.0
    for size, walls in sorted(by_size.items()):
        rest = walls[1:] or walls
        mean = sum(rest) / len(rest)
        whole = walls[0] + (cfg.models_per_size - 1) * mean
        projected += whole
        sizes.append({"size": list(size), "models": len(walls), "first_s": walls[0],
                      "mean_s": mean, "projected_s": whole})
    share = clarabel / grid_wall if grid_wall > 0 else math.nan
    undecided = sum(row["verdict"] == "undecided" for row in run.rows)
    out = {"slice_models_per_size": k, "slice_models": len(tasks), "workers": workers,
           "slice_wall_s": run.wall_s, "load_average": load.summary(),
           "models_per_size": cfg.models_per_size, "models": cfg.n_models,
           "projected_wall_s": projected / workers,
           "clarabel_share_of_grid_wall": share,
           "projected_clarabel_floor_s": projected * share / workers,
           "slice_rows": len(run.rows), "slice_undecided_rows": undecided,
           "slice_share_undecided": undecided / len(run.rows) if run.rows else math.nan,
           "sizes": sizes}
    print(f"    slice {run.wall_s:.0f} s; the whole study ({cfg.n_models} models) "
          f"projected at {out['projected_wall_s'] / 60:.0f} min on {workers} workers, "
          f"Clarabel's own time {out['projected_clarabel_floor_s'] / 60:.0f} min of it "
          f"({share:.0%} of the grid designs' wall time); {undecided} of "
          f"{len(run.rows)} rows undecided", flush=True)
    return out


def run_here(args: argparse.Namespace) -> None:
    """Run in this checkout (a clean clone); write the outputs to ``args.out``."""
    import tsfuzzy
    from tsfuzzy.paper import study

    repo = HERE.parent
    if not Path(tsfuzzy.__file__).resolve().is_relative_to(repo):
        raise SystemExit("the checkout's tsfuzzy is not the one imported")
    out = Path(args.out)
    partial_name, meta_name, table_name, record_name = files(args.population)
    cfg = config(args.population, args.models_per_size, args.rules)
    if args.memory_only or args.slice_only or args.cost_only:
        path = out / record_name
        record = json.loads(path.read_text()) if path.exists() else \
            {"schema": SCHEMA, "population": args.population}
        if args.memory_only:
            section = "memory_growth"
            found = memory_growth(cfg, args.memory_models)
        elif args.cost_only:
            section = "cost"
            found = {"run": run_all.machine(), "config": cfg.as_dict(),
                     **cost(cfg, args.cost_models, args.workers)}
        else:
            section = "speedup"
            run = run_all.machine()
            found = {"run": run, "config": cfg.as_dict(),
                     **speedup(cfg, args.slice, args.workers, not args.skip_one_worker)}
        found["commit"] = run_all._git("rev-parse", "HEAD", cwd=repo)
        found["date"] = run_all._now()
        record.setdefault("population", args.population)
        record[section] = found
        path.write_text(json.dumps(_json_safe(record), indent=1) + "\n")
        print(json.dumps(_json_safe(found)))
        return
    run = run_all.machine()
    run["load_average_at_start"] = _load()
    commit = run["commit"]
    started = time.perf_counter()

    # 1. the speed-up, on a slice (unless --skip-slice)
    fast = {} if args.skip_slice else \
        speedup(cfg, args.slice, args.workers, not args.skip_one_worker)

    # 2. the study, resumable
    partial, meta = out / partial_name, out / meta_name
    if partial.exists() and not args.fresh:
        previous = json.loads(meta.read_text()) if meta.exists() else {}
        if previous.get("commit") != commit or previous.get("config") != cfg.as_dict():
            raise SystemExit(f"studies/{partial_name} is from another commit or "
                             f"configuration; run with --fresh to start over")
        print(f"=== resuming studies/{partial_name}", flush=True)
    else:
        partial.unlink(missing_ok=True)
    meta.write_text(json.dumps({"commit": commit, "config": cfg.as_dict()}) + "\n")
    load_before = _load()
    print(f"=== the study ({args.population}): {cfg.n_models} models on a LocalCluster "
          f"of {args.workers} workers", flush=True)
    with LoadSampler(60.0) as load:
        full = study.run_study(cfg, partial, executor="local-cluster",
                               n_workers=args.workers, resume=True)
    print(f"    {full.wall_s:.0f} s for {cfg.n_models - full.n_resumed} models "
          f"({full.n_resumed} resumed)", flush=True)

    rows = _sorted(full.rows, cfg.methods)
    study.write_rows(out / table_name, rows)
    summary = study.summarize(rows, cfg)
    run["load_average_at_end"] = _load()
    record = {
        "schema": SCHEMA, "run": run, "script": "studies/run_study.py",
        "population": args.population, "config": cfg.as_dict(),
        "timing": {
            "total_s": time.perf_counter() - started,
            "study_s": full.wall_s, "study_models_run": cfg.n_models - full.n_resumed,
            "study_models_resumed": full.n_resumed, "workers": args.workers,
            "load_average_before_study": load_before,
            "load_average_along_study": load.summary(),
            **{k: v for k, v in fast.items() if k not in ("memory", "load_average")},
            **({"slice_load_average": fast["load_average"]} if fast else {}),
        },
        **({"slice_memory": fast["memory"]} if fast else {}),
        "memory": _memory(full.processes),
        "summary": summary,
    }
    (out / record_name).write_text(json.dumps(_json_safe(record), indent=1) + "\n")
    print(json.dumps({k: summary[k] for k in ("n_models", "n_rows", "n_undecided",
                                               "share_undecided", "closed_loop_failed")}))
    print(json.dumps(_json_safe(record["timing"])))
    print(json.dumps(_json_safe(record["memory"])))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", choices=tuple(FILES), default="random",
                        help="which models (default random); each population has its "
                             "own table and record in studies/")
    parser.add_argument("--models-per-size", type=int, default=None,
                        help="models of each (r, n, m); 18 sizes (default: 112 for "
                             "random, 2016 models; 56 for plants, 1008)")
    parser.add_argument("--slice", type=int, default=18,
                        help="models of each size in the speed-up slice (default 18)")
    parser.add_argument("--rules", type=int, nargs="+", default=None,
                        help="the numbers of rules studied (default: 2 3 4 for random, "
                             "2 4 8 for plants)")
    parser.add_argument("--skip-slice", action="store_true",
                        help="leave the speed-up slice out of a study run (its record "
                             "then has no slice figures)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fresh", action="store_true",
                        help="start over instead of resuming the partial table")
    parser.add_argument("--slice-only", action="store_true",
                        help="run only the speed-up slice and add it to the population's "
                             "record as its speedup section (the table is not touched)")
    parser.add_argument("--skip-one-worker", action="store_true",
                        help="leave the one-worker run out of the speed-up slice")
    parser.add_argument("--memory-only", action="store_true",
                        help="measure a worker's resident size along many models of one "
                             "size and add it to the population's record")
    parser.add_argument("--memory-models", type=int, default=80)
    parser.add_argument("--cost-only", action="store_true",
                        help="project the whole study's wall time from a slice on the "
                             "cluster and add it to the population's record as its cost "
                             "section (the table is not touched)")
    parser.add_argument("--cost-models", type=int, default=6,
                        help="models of each size in the cost slice (default 6)")
    parser.add_argument("--in-checkout", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if sum((args.slice_only, args.memory_only, args.cost_only)) > 1:
        parser.error("--slice-only, --memory-only and --cost-only are separate runs: "
                     "pass one")
    if args.in_checkout:
        run_here(args)
        return
    partial_name, meta_name, table_name, record_name = files(args.population)
    if run_all._git("status", "--porcelain", "--untracked-files=no"):
        print("note: the working tree has uncommitted changes; they are not measured "
              "(the study runs on a clean clone of HEAD)", flush=True)
    checkout, commit = book_build.clone("HEAD")
    print(f"clean clone of {commit[:10]}", flush=True)
    cmd = [sys.executable, "studies/run_study.py", "--in-checkout", "--out", str(HERE),
           "--population", args.population, "--slice", str(args.slice),
           "--workers", str(args.workers), "--memory-models", str(args.memory_models),
           "--cost-models", str(args.cost_models)]
    cmd += ["--models-per-size", str(args.models_per_size)] if args.models_per_size else []
    cmd += ["--rules", *map(str, args.rules)] if args.rules else []
    for flag in ("fresh", "slice_only", "skip_one_worker", "memory_only", "cost_only",
                 "skip_slice"):
        cmd += ["--" + flag.replace("_", "-")] if getattr(args, flag) else []
    proc = subprocess.run(cmd, cwd=checkout, env=book_build.environment(checkout),
                          stdin=subprocess.DEVNULL, check=False)
    shutil.rmtree(checkout.parent, ignore_errors=True)
    if proc.returncode:
        raise SystemExit(f"the run failed (exit {proc.returncode}); finished models of a "
                         f"study are kept in studies/{partial_name}: run again to resume")
    if args.memory_only or args.slice_only or args.cost_only:
        print(f"studies/{record_name} updated")
        return
    (HERE / partial_name).unlink(missing_ok=True)
    (HERE / meta_name).unlink(missing_ok=True)
    print(f"studies/{table_name} and studies/{record_name} written")


if __name__ == "__main__":
    main()
