"""Run every benchmark and record the figures in ``benchmarks/results.json``.

Runs, in this order: ``sweep.py`` (wall time against Clarabel time of one design),
``parallel_sweep.py`` (the stabilization grid serially and on two processes),
``scaling.py`` (``design_global`` as r and n grow, and ``derivative_vertices`` up to
r = 12), ``phi_sweep.py`` (a sweep over ``phi`` through one compiled problem against
fresh compilations), ``distributed_sweep.py`` (the same grid on a Dask LocalCluster of two workers,
recorded as "distributed") and ``book_build.py`` (the book build and the nbval suite
from a clean checkout).
Each prints its figures as it finishes. The JSON file also records the machine, the
versions of Python, numpy, cvxpy and Clarabel, and the date; the book's "Benchmarks" page
shows it.

These are measurements, not tests: they pass or fail nothing, and their figures depend on
the machine and on what else runs on it.

Run:  .venv/bin/python benchmarks/run_all.py [--skip-book] [--out FILE] [--only NAME ...]

``--only`` reruns some of the benchmarks (say, after a run disturbed by other work on the
machine) and replaces their figures in the existing file; every benchmark records when it
started and the load average before and after it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import book_build
import distributed_sweep
import parallel_sweep
import phi_sweep
import scaling
import sweep

NAMES = ("sweep", "parallel_sweep", "scaling", "phi_sweep", "distributed", "book_build")


def package_state(folder: Path) -> str:
    """Whether the imported tsfuzzy is the one committed at HEAD."""
    listed = subprocess.run(["git", "ls-tree", "--name-only", "HEAD", "tsfuzzy/"],
                            cwd=HERE.parent, capture_output=True, text=True,
                            check=False).stdout.split()
    here = sorted(p.name for p in folder.glob("*.py"))
    if sorted(Path(f).name for f in listed if f.endswith(".py")) != here:
        return "differs from HEAD (other modules)"
    for name in here:
        head = subprocess.run(["git", "show", f"HEAD:tsfuzzy/{name}"], cwd=HERE.parent,
                              capture_output=True, check=False).stdout
        if head != (folder / name).read_bytes():
            return f"differs from HEAD ({name})"
    return "as committed at HEAD"


def machine() -> dict:
    def version(pkg: str) -> str:
        try:
            return metadata.version(pkg)
        except metadata.PackageNotFoundError:
            return "not installed"

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=HERE.parent,
                            capture_output=True, text=True, check=False).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain"], cwd=HERE.parent,
                                capture_output=True, text=True, check=False).stdout.strip())
    import tsfuzzy

    return {
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "packages": {p: version(p) for p in ("numpy", "scipy", "cvxpy", "clarabel",
                                             "jupyter-book", "nbval", "tsfuzzy")},
        "commit": commit,
        "working_tree_modified": dirty,
        "tsfuzzy_imported_from": str(Path(tsfuzzy.__file__).resolve().parent),
        "tsfuzzy_state": package_state(Path(tsfuzzy.__file__).resolve().parent),
        "load_average_at_start": list(os.getloadavg()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-book", action="store_true",
                        help="leave out the clean-checkout book build and nbval suite")
    parser.add_argument("--out", type=Path, default=HERE / "results.json")
    parser.add_argument("--only", nargs="+", choices=NAMES, metavar="NAME",
                        help=f"run only these ({', '.join(NAMES)}) and replace their figures "
                             "in an existing results file")
    args = parser.parse_args()

    steps = [("sweep", sweep.run, sweep.report),
             ("parallel_sweep", parallel_sweep.run, parallel_sweep.report),
             ("scaling", scaling.run, scaling.report),
             ("phi_sweep", phi_sweep.run, phi_sweep.report),
             ("distributed", distributed_sweep.run, distributed_sweep.report),
             ("book_build", book_build.run, book_build.report)]
    if args.skip_book:
        steps = steps[:-1]
    if args.only:
        results = json.loads(args.out.read_text())
        now = machine()
        for key in ("date", "load_average_at_start"):  # those of the full run
            now.pop(key)
        now["updated"] = datetime.datetime.now(datetime.UTC).strftime(
            "%Y-%m-%d %H:%M UTC") + f" ({', '.join(args.only)} rerun)"
        results["machine"].update(now)
        steps = [step for step in steps if step[0] in args.only]
    else:
        results = {"machine": machine()}
    start = time.perf_counter()
    for name, run, report in steps:
        print(f"=== {name}", flush=True)
        t0 = time.perf_counter()
        started = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
        load_before = list(os.getloadavg())
        results[name] = run()
        results[name]["benchmark_s"] = time.perf_counter() - t0
        results[name]["started"] = started
        results[name]["load_average_before"] = load_before
        results[name]["load_average_after"] = list(os.getloadavg())
        report(results[name])
        print(flush=True)
    if not args.only:
        results["total_s"] = time.perf_counter() - start
        results["machine"]["load_average_at_end"] = list(os.getloadavg())
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(f"all benchmarks in {results['total_s']:.0f} s; figures written to {args.out}")


if __name__ == "__main__":
    main()
