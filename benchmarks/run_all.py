"""Run every benchmark study in a clean checkout of HEAD; record them in ``results.json``.

``make benchmarks`` (or ``.venv/bin/python benchmarks/run_all.py``) clones the
repository's last commit into a temporary directory, so that only committed files take
part, and runs there, with the running Python environment (nothing is downloaded) and
the clone's own ``tsfuzzy`` first on ``PYTHONPATH``, each study of ``STUDIES`` in turn:
``sweep.py`` (wall time against Clarabel time of one design), ``parallel_sweep.py`` (the
stabilization grid serially and on two processes), ``scaling.py`` (``design_global`` as
r and n grow, and ``derivative_vertices`` up to r = 12), ``phi_sweep.py`` (a sweep over
``phi`` through one compiled problem against fresh compilations), ``early_stop.py`` (the
early stop of the direct path against full solves), ``farkas.py`` (what the Farkas
certificate of infeasibility decides and costs), ``verdicts.py`` (the four outcomes over
random problems, planted systems under exact scalings), ``certificate_cost.py`` (both
certificates against Clarabel at r = 6, n = 6 and r = 8, n = 3), ``distributed_sweep.py`` (the
same grid on a Dask LocalCluster of two workers, recorded as "distributed" and shown on
the book's "Sweeps on a cluster" page), ``peer_yalmip.py`` (YALMIP + SeDuMi on GNU Octave
against tsfuzzy, recorded as "peer"; skipped, with the reason, where the peer is not
installed), ``decay_rate.py`` (the certified bisection of the largest decay rate
against Clarabel's time), ``local_scaling.py`` (Theorem 3 as r and n grow: the first
design and re-solves against Clarabel's time), ``plant_ensemble.py`` (24 trajectories
of 20 s of a 4-state plant, a ball and beam, through the ensemble, and one
``simulate_plant`` trajectory), ``plant_theorem.py`` (a plant from its equations to a
proven region of attraction: the proven model, one Theorem 3 design, the region, and the
tightness of the enclosures) and ``book_build.py`` (the
``-W -n`` book build and the nbval suite, in that same clone). Each prints its figures as
it finishes. Uncommitted changes of the working tree are not measured (the script says
so when there are some). Files a study writes besides its figures (its ``OUTPUTS``,
paths under ``benchmarks/``) are copied back from the clone.

The record (layout in ``results.py``) holds the commit, the date, the machine, the
versions of Python and of the main packages, the load average, and one record per
study: when it started, how long it took, the load average before and after it, and its
figures. It names no path of the machine. The book's Benchmarks page renders one section
per study from it.

These are measurements, not tests: they pass or fail nothing, and their figures depend on
the machine and on what else runs on it.

Run:  .venv/bin/python benchmarks/run_all.py [--skip-book] [--out FILE] [--only NAME ...]

``--only`` reruns some studies (say, after a run disturbed by other work on the machine)
and replaces their records in the existing file; each record names its own commit.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import book_build
import results as record

# (name in results.json, script in benchmarks/): run in this order
STUDIES = (("sweep", "sweep"),
           ("parallel_sweep", "parallel_sweep"),
           ("scaling", "scaling"),
           ("phi_sweep", "phi_sweep"),
           ("early_stop", "early_stop"),
           ("farkas", "farkas"),
           ("verdicts", "verdicts"),
           ("certificate_cost", "certificate_cost"),
           ("distributed", "distributed_sweep"),
           ("peer", "peer_yalmip"),
           ("decay_rate", "decay_rate"),
           ("local_scaling", "local_scaling"),
           ("plant_ensemble", "plant_ensemble"),
           ("plant_theorem", "plant_theorem"),
           ("book_build", "book_build"))
NAMES = tuple(name for name, _ in STUDIES)
PACKAGES = ("numpy", "scipy", "cvxpy", "clarabel", "jupyter-book", "nbval", "tsfuzzy")


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")


def _git(*args: str, cwd: Path = HERE.parent) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True,
                          text=True).stdout.strip()


def machine() -> dict:
    """The run's record: commit, date, machine, versions (no path of the machine)."""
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
    return {"date": _now(), "commit": _git("rev-parse", "HEAD"),
            "checkout": "clean clone of the commit", "platform": platform.platform(),
            "cpu": cpu, "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "packages": {p: version(p) for p in PACKAGES},
            "load_average_at_start": [round(x, 2) for x in os.getloadavg()]}


def run_here(names: list[str], skip_book: bool, previous: Path | None, out: Path) -> None:
    """Run the studies in this checkout, which must be clean; write the record to ``out``."""
    repo = HERE.parent
    if _git("status", "--porcelain", cwd=repo):
        raise SystemExit("run_all --in-checkout needs a clean checkout")
    import tsfuzzy

    if not Path(tsfuzzy.__file__).resolve().is_relative_to(repo):
        raise SystemExit("the checkout's tsfuzzy is not the one imported")
    run = machine()
    if previous is not None:
        results = record.validate(json.loads(previous.read_text()))
        results["run"]["updated"] = f"{run['date']} ({', '.join(names)} rerun)"
    else:
        results = {"schema": record.SCHEMA, "run": run, "studies": {}}
    start = time.perf_counter()
    for name, script in STUDIES:
        if name not in names or (skip_book and name == "book_build"):
            continue
        module = importlib.import_module(script)
        print(f"=== {name}", flush=True)
        head = {"script": f"benchmarks/{script}.py", "commit": run["commit"],
                "started": _now(),
                "load_average_before": [round(x, 2) for x in os.getloadavg()]}
        t0 = time.perf_counter()
        figures = module.run(repo) if module is book_build else module.run()
        head["benchmark_s"] = time.perf_counter() - t0
        head["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
        results["studies"][name] = {**head, **figures}
        module.report(results["studies"][name])
        print(flush=True)
    if previous is None:
        results["run"]["total_s"] = time.perf_counter() - start
        results["run"]["load_average_at_end"] = [round(x, 2) for x in os.getloadavg()]
    out.write_text(json.dumps(results, indent=1) + "\n")
    record.validate(results)  # after writing: an invalid record is kept for inspection


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-book", action="store_true",
                        help="leave out the book build and the nbval suite")
    parser.add_argument("--out", type=Path, default=HERE / "results.json")
    parser.add_argument("--only", nargs="+", choices=NAMES, metavar="NAME",
                        help=f"run only these ({', '.join(NAMES)}) and replace their records "
                             "in an existing results file")
    parser.add_argument("--in-checkout", action="store_true",
                        help="run in this checkout (used inside the clean clone)")
    parser.add_argument("--previous", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    names = list(args.only or NAMES)
    if args.in_checkout:
        run_here(names, args.skip_book, args.previous, args.out.resolve())
        return

    if _git("status", "--porcelain", "--untracked-files=no"):
        print("note: the working tree has uncommitted changes; they are not measured "
              "(the studies run on a clean clone of HEAD)", flush=True)
    start = time.perf_counter()
    checkout, commit = book_build.clone("HEAD")
    tmp = checkout.parent
    print(f"clean clone of {commit[:10]}", flush=True)
    cmd = [sys.executable, "benchmarks/run_all.py", "--in-checkout",
           "--out", str(tmp / "results.json"), "--only", *names]
    if args.skip_book:
        cmd.append("--skip-book")
    if args.only:
        shutil.copy(args.out, tmp / "previous.json")
        cmd += ["--previous", str(tmp / "previous.json")]
    proc = subprocess.run(cmd, cwd=checkout, env=book_build.environment(checkout),
                          stdin=subprocess.DEVNULL, check=False)
    if proc.returncode:
        raise SystemExit(f"the studies failed (exit {proc.returncode}); the clone is kept "
                         f"in {tmp}")
    shutil.copy(tmp / "results.json", args.out)
    for script in (script for name, script in STUDIES if name in names):
        for rel in getattr(importlib.import_module(script), "OUTPUTS", ()):
            if (checkout / "benchmarks" / rel).is_file():
                shutil.copy(checkout / "benchmarks" / rel, HERE / rel)
                print(f"copied benchmarks/{rel} from the clone", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"all benchmarks in {time.perf_counter() - start:.0f} s; record written to "
          f"{args.out}")


if __name__ == "__main__":
    main()
