"""The random-model study of chapter 9, in a clean checkout of HEAD; recorded in studies/.

``make study`` (or ``.venv/bin/python studies/run_study.py``) clones the repository's
last commit into a temporary directory, so that only committed files take part, and
runs there with the running Python environment (nothing is downloaded) and the clone's
own ``tsfuzzy`` first on ``PYTHONPATH``, as ``make benchmarks`` does:

1. **the speed-up**: a slice of the study (``--slice`` models of each size) serially in
   this process, then on a fresh one-worker Dask ``LocalCluster`` (a serial run in a
   worker's environment: Dask starts its workers with one BLAS thread, where this
   process lets OpenBLAS use every core), then on a fresh two-worker ``LocalCluster``;
   the three wall times, and whether every verdict of the serial and the two-worker runs
   agrees;
2. **the study**: every model of :class:`tsfuzzy.study.StudyConfig` (``--models-per-size``
   of each size) on a two-worker ``LocalCluster``, with a progress bar. Each finished
   model's rows are appended to ``studies/random_models.partial.csv`` in this working
   tree, so that an interrupted run, started again at the same commit, resumes there and
   redoes no finished model (``--fresh`` starts over);
3. **the record**: the table, sorted, as ``studies/random_models.csv.gz``
   (:data:`tsfuzzy.study.COLUMNS`), and ``studies/record.json``: commit, date, machine,
   versions and load, the configuration, the timings, the workers' resident sizes at two
   points of the run, and :func:`tsfuzzy.study.summarize` of the table. No path of the
   machine is recorded.

``--memory-only`` measures, in the same kind of clean clone, whether a worker's resident
size grows with the number of models at a fixed size: one fresh process runs
``--memory-models`` models of the largest size one after the other and reads its
resident size after each; the record's ``memory_growth`` (added to the existing
``studies/record.json``) gives it after the first quarter and after all of them. The
study's own ``memory`` figures mix that growth with the growth from larger problems
(the sizes run in order, the largest last) and from the cache of compiled problems
filling up (one entry per method and size).

Run:  .venv/bin/python studies/run_study.py [--models-per-size N] [--slice K] [--fresh]
      .venv/bin/python studies/run_study.py --memory-only [--memory-models N]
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
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "benchmarks"))

import book_build
import run_all

PARTIAL = "random_models.partial.csv"
PARTIAL_META = "random_models.partial.json"
TABLE = "random_models.csv.gz"
RECORD = "record.json"
SCHEMA = 1


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _verdicts(rows: list[dict]) -> dict:
    from tsfuzzy.study import row_key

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
    models (in completion order): flat if the two agree."""
    by_pid: dict = {}
    for p in sorted(processes, key=lambda p: p["order"]):
        by_pid.setdefault(p["pid"], []).append(p["rss_mb"])
    workers = []
    for i, rss in enumerate(by_pid.values()):
        q = max(1, len(rss) // 4)
        first, last = sorted(rss[:q]), sorted(rss[-q:])
        workers.append({"worker": i, "models": len(rss),
                        "rss_mb_first_quarter": first[len(first) // 2],
                        "rss_mb_last_quarter": last[len(last) // 2],
                        "rss_mb_max": max(rss)})
    return {"workers": workers}


def _sorted(rows: list[dict], methods: tuple) -> list[dict]:
    order = {k: i for i, k in enumerate(methods)}

    def key(r: dict) -> tuple:
        return (r["r"], r["n"], r["m"], r["seed"], order[r["method"]], r["kind"] != "grid",
                -1.0 if math.isnan(r["alpha"]) else r["alpha"],
                -1.0 if math.isnan(r["phi"]) or r["kind"] != "grid" else r["phi"])

    return sorted(rows, key=key)


def memory_growth(n_models: int) -> dict:
    """Resident size of this process along ``n_models`` models of the largest size."""
    import tsfuzzy
    from tsfuzzy import study

    cfg = study.StudyConfig(models_per_size=n_models)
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


def run_here(args: argparse.Namespace) -> None:
    """Run in this checkout (a clean clone); write the outputs to ``args.out``."""
    import tsfuzzy
    from tsfuzzy import study

    repo = HERE.parent
    if not Path(tsfuzzy.__file__).resolve().is_relative_to(repo):
        raise SystemExit("the checkout's tsfuzzy is not the one imported")
    out = Path(args.out)
    if args.memory_only:
        record = json.loads((out / RECORD).read_text())
        growth = memory_growth(args.memory_models)
        growth["commit"] = run_all._git("rev-parse", "HEAD", cwd=repo)
        growth["date"] = run_all._now()
        record["memory_growth"] = growth
        (out / RECORD).write_text(json.dumps(_json_safe(record), indent=1) + "\n")
        print(json.dumps(growth))
        return
    cfg = study.StudyConfig(models_per_size=args.models_per_size)
    run = run_all.machine()
    run["load_average_at_start"] = _load()
    commit = run["commit"]
    started = time.perf_counter()

    # 1. the speed-up, on a slice
    slice_tasks = [t for t in cfg.tasks() if t[0] < cfg.first_seed + args.slice]
    tmp = Path(tempfile.mkdtemp(prefix="tsfuzzy-slice-"))
    print(f"=== speed-up slice: {len(slice_tasks)} models, serially", flush=True)
    serial = study.run_study(cfg, tmp / "serial.csv", executor="serial", resume=False,
                             tasks=slice_tasks)
    print(f"    {serial.wall_s:.1f} s", flush=True)
    print("=== the same slice on a LocalCluster of 1 worker", flush=True)
    one = study.run_study(cfg, tmp / "one.csv", executor="local-cluster", n_workers=1,
                          resume=False, tasks=slice_tasks)
    print(f"    {one.wall_s:.1f} s", flush=True)
    print(f"=== the same slice on a LocalCluster of {args.workers} workers", flush=True)
    cluster = study.run_study(cfg, tmp / "cluster.csv", executor="local-cluster",
                              n_workers=args.workers, resume=False, tasks=slice_tasks)
    print(f"    {cluster.wall_s:.1f} s: speed-up {serial.wall_s / cluster.wall_s:.2f}",
          flush=True)
    vs, vc = _verdicts(serial.rows), _verdicts(cluster.rows)
    differ = sorted(str(k) for k in vs if vs[k] != vc.get(k))

    # 2. the study, resumable
    partial, meta = out / PARTIAL, out / PARTIAL_META
    if partial.exists() and not args.fresh:
        previous = json.loads(meta.read_text()) if meta.exists() else {}
        if previous.get("commit") != commit or previous.get("config") != cfg.as_dict():
            raise SystemExit(f"studies/{PARTIAL} is from another commit or configuration;"
                             f" run with --fresh to start over")
        print(f"=== resuming studies/{PARTIAL}", flush=True)
    else:
        partial.unlink(missing_ok=True)
    meta.write_text(json.dumps({"commit": commit, "config": cfg.as_dict()}) + "\n")
    load_before = _load()
    print(f"=== the study: {cfg.n_models} models on a LocalCluster of {args.workers} "
          f"workers", flush=True)
    full = study.run_study(cfg, partial, executor="local-cluster", n_workers=args.workers,
                           resume=True)
    print(f"    {full.wall_s:.0f} s for {cfg.n_models - full.n_resumed} models "
          f"({full.n_resumed} resumed)", flush=True)

    rows = _sorted(full.rows, cfg.methods)
    study.write_rows(out / TABLE, rows)
    summary = study.summarize(rows, cfg)
    run["load_average_at_end"] = _load()
    record = {
        "schema": SCHEMA, "run": run, "script": "studies/run_study.py",
        "config": cfg.as_dict(),
        "timing": {
            "total_s": time.perf_counter() - started,
            "study_s": full.wall_s, "study_models_run": cfg.n_models - full.n_resumed,
            "study_models_resumed": full.n_resumed, "workers": args.workers,
            "load_average_before_study": load_before,
            "slice_models": len(slice_tasks), "slice_serial_s": serial.wall_s,
            "slice_cluster_s": cluster.wall_s,
            "slice_speedup": serial.wall_s / cluster.wall_s,
            "slice_one_worker_s": one.wall_s,
            "slice_speedup_over_one_worker": one.wall_s / cluster.wall_s,
            "slice_verdicts_compared": len(vs), "slice_verdicts_differ": differ[:20],
        },
        "memory": _memory(full.processes),
        "summary": summary,
    }
    (out / RECORD).write_text(json.dumps(_json_safe(record), indent=1) + "\n")
    shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps({k: summary[k] for k in ("n_models", "n_rows", "n_undecided",
                                               "share_undecided", "closed_loop_failed")}))
    print(json.dumps(record["timing"]))
    print(json.dumps(record["memory"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models-per-size", type=int, default=112,
                        help="models of each (r, n, m); 18 sizes (default 112: 2016)")
    parser.add_argument("--slice", type=int, default=6,
                        help="models of each size in the speed-up slice (default 6)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fresh", action="store_true",
                        help="start over instead of resuming studies/" + PARTIAL)
    parser.add_argument("--memory-only", action="store_true",
                        help="measure a worker's resident size along many models of one "
                             "size and add it to studies/record.json")
    parser.add_argument("--memory-models", type=int, default=80)
    parser.add_argument("--in-checkout", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.in_checkout:
        run_here(args)
        return
    if run_all._git("status", "--porcelain", "--untracked-files=no"):
        print("note: the working tree has uncommitted changes; they are not measured "
              "(the study runs on a clean clone of HEAD)", flush=True)
    checkout, commit = book_build.clone("HEAD")
    print(f"clean clone of {commit[:10]}", flush=True)
    cmd = [sys.executable, "studies/run_study.py", "--in-checkout", "--out", str(HERE),
           "--models-per-size", str(args.models_per_size), "--slice", str(args.slice),
           "--workers", str(args.workers), "--memory-models", str(args.memory_models)]
    cmd += ["--fresh"] if args.fresh else []
    cmd += ["--memory-only"] if args.memory_only else []
    proc = subprocess.run(cmd, cwd=checkout, env=book_build.environment(checkout),
                          stdin=subprocess.DEVNULL, check=False)
    shutil.rmtree(checkout.parent, ignore_errors=True)
    if proc.returncode:
        raise SystemExit(f"the study failed (exit {proc.returncode}); finished models are "
                         f"kept in studies/{PARTIAL}: run again to resume")
    if args.memory_only:
        print(f"studies/{RECORD} updated")
        return
    (HERE / PARTIAL).unlink(missing_ok=True)
    (HERE / PARTIAL_META).unlink(missing_ok=True)
    print(f"studies/{TABLE} and studies/{RECORD} written")


if __name__ == "__main__":
    main()
