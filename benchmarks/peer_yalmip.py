"""The paper's own toolchain side by side: YALMIP + SeDuMi on GNU Octave against tsfuzzy.

The paper's designs were computed with MATLAB, YALMIP and SeDuMi. This study poses the
same LMIs in YALMIP (``benchmarks/peer/tsfuzzy_peer.m``, which follows
``tsfuzzy/lmis.py`` block by block, in the bounded form tsfuzzy solves), solves them with
SeDuMi, and measures in one run:

* **the paper's grid** (the 20 x 20 (a, b) grid of ``sweep.py``, alpha = 0.04,
  |hdot| <= 1) with the four global methods: per design, YALMIP's build time (posing the
  constraints and YALMIP's own work inside ``optimize``), SeDuMi's solve time, and our
  wall time and Clarabel's (re-solves through the compiled problem; the first design
  of each method, which compiles it, is timed apart);
* **r = 6, n = 6**: Theorem 2 with L on the six seeded random models ``scaling.py``
  designs at that size (seed 12345, m = 1; ``scaling.replayed_models``): the same four
  times; ours for the first design (which assembles the problem) and for the re-solves
  of the other five;
* **the verdicts**: the peer's answers (decision variables and the dual multiplier of
  every block) are certified by tsfuzzy's numpy checks
  (:func:`tsfuzzy.certificates.check_answer`), never by YALMIP's status, and compared
  with ours, point by point; YALMIP's problem codes are only counted.

The frontier points of the verdict test (``tests/test_peer.py``: a = 0 and 10,
b = b_max -/+ 0.02 for each method) are solved too, and the peer's answers there are
written to ``benchmarks/peer/frontier_answers.npz``, so that the test certifies them
and compares them with our verdicts on any machine, peer installed or not.

The peer. Octave comes from Debian's packages (``apt-get install octave octave-dev
libopenblas-dev``); YALMIP and SeDuMi are public source repositories
(``yalmip/YALMIP``, ``sqlp/sedumi``), not part of this repository, with SeDuMi's MEX
files built for Octave against OpenBLAS. The study finds them through three environment
variables: ``TSFUZZY_OCTAVE`` (the Octave command, ``octave-cli`` by default),
``TSFUZZY_YALMIP`` and ``TSFUZZY_SEDUMI`` (their directories). When any is missing it
prints why and records the study as skipped. Two stand-ins of ours go first on Octave's
path, and YALMIP and SeDuMi run unchanged: ``peer/compat/version.m`` (YALMIP reads
``version('-release')``, which is empty on Octave, and fails without it) and
``peer/speed/ismembc.m`` (MATLAB's internal ``ismembc``, which YALMIP tries before a
slow fallback; YALMIP's own comment advises Octave users to call ``ismember``). A few
designs are solved without the second too, so that what it changes is on record.

Run:  .venv/bin/python benchmarks/peer_yalmip.py [--points N] [--big-resolves K] [--check]

``--check`` only says whether the peer is found (and why not), with its versions.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import io as sio

import tsfuzzy as tsf
from tsfuzzy.paper import examples

HERE = Path(__file__).resolve().parent
PEER = HERE / "peer"
sys.path.insert(0, str(HERE))
import scaling

METHODS = tsf.methods.REGION_METHODS
UNDECIDED = tsf.results.UNDECIDED
ALPHA, PHI = 0.04, 1.0
FAMILY = examples.stabilization_example
#: a of the frontier test points, and the step from the certified frontier in b
FRONTIER_A = (0.0, 10.0)
FRONTIER_STEP = 0.02
FRONTIER_FILE = PEER / "frontier_answers.npz"
#: files the study writes besides its figures (run_all.py copies them from the clone)
OUTPUTS = ("peer/frontier_answers.npz",)
#: designs of Theorem 2 with L solved again without peer/speed/ismembc.m
SLOW_DESIGNS = 5
#: the r = 6, n = 6 model: scaling.py's generator and seed
BIG = {"r": 6, "n": 6, "m": 1, "seed": 12345}


# -- the peer ---------------------------------------------------------------------------

def find_peer() -> dict | str:
    """The peer's command and directories, or the reason it is not available."""
    octave = shutil.which(os.environ.get("TSFUZZY_OCTAVE", "octave-cli"))
    if octave is None:
        return ("GNU Octave not found (set TSFUZZY_OCTAVE or install Debian's octave: "
                "apt-get install octave octave-dev libopenblas-dev)")
    dirs = {}
    for name, var, marker in (("yalmip", "TSFUZZY_YALMIP", "yalmiptest.m"),
                              ("sedumi", "TSFUZZY_SEDUMI", "sedumi.m")):
        value = os.environ.get(var)
        if not value:
            return f"{var} is not set (the directory of a {name} checkout)"
        path = Path(value)
        if not (path / marker).is_file():
            return f"{var} does not name a {name} checkout (it holds no {marker})"
        dirs[name] = path
    if not any(dirs["sedumi"].glob("*.mex")):
        return ("TSFUZZY_SEDUMI names a SeDuMi checkout without built MEX files "
                "(SeDuMi's install_sedumi -rebuild, on Octave)")
    return {"octave": octave, **dirs}


def _octave_paths(peer: dict, ismembc: bool = True) -> str:
    """Octave's path: YALMIP, SeDuMi, this folder, then the stand-ins (first)."""
    sedumi = peer["sedumi"]
    return ("warning('off', 'all'); "
            f"addpath(genpath('{peer['yalmip']}')); "
            f"addpath('{sedumi}'); addpath('{sedumi / 'conversion'}'); "
            f"addpath('{PEER}'); addpath('{PEER / 'compat'}'); "
            + (f"addpath('{PEER / 'speed'}'); " if ismembc else ""))


def _octave(peer: dict, code: str, timeout: float = 3600,
            ismembc: bool = True) -> subprocess.CompletedProcess:
    cmd = [peer["octave"], "--no-gui", "--norc", "--quiet", "--eval",
           _octave_paths(peer, ismembc) + code]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, check=False)


def _git_commit(path: Path) -> str:
    out = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"],
                         capture_output=True, text=True, check=False)
    return out.stdout.strip() if out.returncode == 0 else "unknown (not a git checkout)"


def peer_versions(peer: dict) -> dict:
    """Versions of Octave, YALMIP and SeDuMi, and the commits of the two checkouts."""
    out = _octave(peer, "printf('%s\\n%s\\n%s\\n', OCTAVE_VERSION, yalmip('version'), "
                        "sedumi_version());", timeout=120)
    lines = out.stdout.strip().splitlines()[-3:]
    if out.returncode != 0 or len(lines) != 3:
        raise RuntimeError(f"the peer does not start: {out.stderr.strip()[-400:]}")
    return {"octave": lines[0], "yalmip": lines[1], "sedumi": lines[2],
            "yalmip_commit": _git_commit(peer["yalmip"]),
            "sedumi_commit": _git_commit(peer["sedumi"])}


# -- the problems -----------------------------------------------------------------------

def problem(method: str, model: tsf.TSModel, alpha: float = ALPHA,
            phi: float = PHI) -> dict:
    """One design as data for both sides: the method, the model and its parameters."""
    r = model.r
    return {"method": method, "model": model, "alpha": alpha, "phi": np.full(r, phi),
            "vertices": tsf.derivative_vertices(-phi, phi, r=r)}


def _export(problems: list[dict], path: Path) -> None:
    cells = np.empty(len(problems), dtype=object)
    for k, p in enumerate(problems):
        A = np.moveaxis(np.asarray(p["model"].A, dtype=float), 0, -1)  # n x n x r
        B = np.moveaxis(np.asarray(p["model"].B, dtype=float), 0, -1)  # n x m x r
        cells[k] = {"method": p["method"], "A": A, "B": B, "alpha": float(p["alpha"]),
                    "vertices": np.asarray(p["vertices"], dtype=float),
                    "phi": np.asarray(p["phi"], dtype=float).reshape(-1, 1)}
    sio.savemat(path, {"problems": cells}, do_compression=False)


def _answer(raw: np.ndarray, p: dict) -> dict:
    """One peer answer from the MAT file: times, t, YALMIP's code, variables, duals."""
    r, n, m = p["model"].r, p["model"].n, p["model"].m
    vars_raw = raw["vars"][0, 0]
    variables = {}
    for name in vars_raw.dtype.names:
        value = np.asarray(vars_raw[name][0, 0], dtype=float)
        if name in ("T", "S", "U", "M"):  # rows x cols x r -> r x rows x cols
            rows = n if name == "T" else m
            value = np.moveaxis(value.reshape(rows, n, r, order="F"), -1, 0)
        variables[name] = value
    duals = [np.atleast_2d(np.asarray(Z, dtype=float)) for Z in raw["duals"][0, 0][0]]
    scalar = lambda key: float(np.asarray(raw[key][0, 0]).ravel()[0])
    return {"pose_s": scalar("pose_s"), "yalmip_s": scalar("yalmip_s"),
            "sedumi_s": scalar("sedumi_s"), "total_s": scalar("total_s"),
            "t": scalar("t"), "problem": int(scalar("problem")),
            "info": str(np.asarray(raw["info"][0, 0]).ravel()[0]),
            "variables": variables, "duals": duals}


def solve_peer(peer: dict, problems: list[dict],
               ismembc: bool = True) -> tuple[list[dict], dict]:
    """Solve every problem with YALMIP + SeDuMi in one Octave process.

    ``ismembc=False`` leaves out ``peer/speed/ismembc.m``, the stand-in for MATLAB's
    ``ismembc`` that YALMIP's own comment advises on Octave (without it, every call of
    ``ismembcYALMIP`` fails once, slowly, before its fallback).

    Returns the answers (in the order of ``problems``) and the process's times:
    ``octave_s`` (the whole process) and ``warmup_s`` (YALMIP's first, untimed solve).
    """
    with tempfile.TemporaryDirectory() as tmp:
        inp, outp = Path(tmp) / "problems.mat", Path(tmp) / "answers.mat"
        _export(problems, inp)
        t0 = time.perf_counter()
        out = _octave(peer, f"tsfuzzy_peer('{inp}', '{outp}');", ismembc=ismembc)
        octave_s = time.perf_counter() - t0
        if not outp.exists():
            raise RuntimeError(f"the peer failed (exit {out.returncode}): "
                               f"{out.stderr.strip()[-800:]}")
        mat = sio.loadmat(outp, squeeze_me=False)
    answers = [_answer(mat["results"][0, k], p) for k, p in enumerate(problems)]
    return answers, {"octave_s": octave_s,
                     "warmup_s": float(np.asarray(mat["warmup_s"]).ravel()[0])}


def certify(p: dict, answer: dict) -> tsf.results.AnswerCheck:
    """The peer's answer decided by tsfuzzy's numpy certificates (not by its status)."""
    return tsf.certificates.check_answer(
        p["method"], p["model"], answer["variables"], answer["duals"], alpha=p["alpha"],
        vertices=p["vertices"], phi=p["phi"])


def ours(p: dict) -> tsf.Design:
    """Our design of the same problem (the package's default solve path)."""
    return tsf.designs.design_method(p["method"], p["model"], alpha=p["alpha"], phi=p["phi"])


# -- the frontier points of the verdict test ---------------------------------------------

def frontier_problems() -> tuple[list[dict], list[dict]]:
    """The test points: a = 0 and 10, b = b_max -/+ 0.02 of each method (our frontier)."""
    f = tsf.regions.frontier(FAMILY, list(FRONTIER_A), METHODS, alpha=ALPHA, phi=PHI,
                             tol=1e-3)
    points, problems = [], []
    for method in METHODS:
        for k, a in enumerate(FRONTIER_A):
            if f.status[method][k] != "bracketed":
                raise RuntimeError(f"the frontier of {method} at a = {a} is not "
                                   f"bracketed in [1, 2]: {f.status[method][k]}")
            for side, b in (("inside", f.b_lo[method][k] - FRONTIER_STEP),
                            ("outside", f.b_hi[method][k] + FRONTIER_STEP)):
                b = round(float(b), 4)
                points.append({"method": method, "a": a, "b": b, "side": side})
                problems.append(problem(method, FAMILY(a, b)))
    return points, problems


def save_frontier(points: list[dict], answers: list[dict], path: Path) -> None:
    """The peer's answers at the frontier points, as data the test certifies."""
    arrays: dict[str, np.ndarray] = {
        "method": np.array([q["method"] for q in points]),
        "a": np.array([q["a"] for q in points]), "b": np.array([q["b"] for q in points]),
        "side": np.array([q["side"] for q in points]),
        "yalmip_problem": np.array([ans["problem"] for ans in answers]),
        "t": np.array([ans["t"] for ans in answers])}
    for k, ans in enumerate(answers):
        for name, value in ans["variables"].items():
            arrays[f"p{k}_var_{name}"] = value
        for j, Z in enumerate(ans["duals"]):
            arrays[f"p{k}_dual_{j}"] = Z
        arrays[f"p{k}_blocks"] = np.array(len(ans["duals"]))
    np.savez_compressed(path, **arrays)


def load_frontier(path: Path = FRONTIER_FILE) -> list[dict]:
    """The saved frontier answers: points with the peer's variables and duals."""
    with np.load(path) as z:
        out = []
        for k in range(len(z["method"])):
            prefix = f"p{k}_var_"
            variables = {key[len(prefix):]: z[key] for key in z.files
                         if key.startswith(prefix)}
            duals = [z[f"p{k}_dual_{j}"] for j in range(int(z[f"p{k}_blocks"]))]
            out.append({"method": str(z["method"][k]), "a": float(z["a"][k]),
                        "b": float(z["b"][k]), "side": str(z["side"][k]),
                        "yalmip_problem": int(z["yalmip_problem"][k]),
                        "t": float(z["t"][k]), "variables": variables, "duals": duals})
    return out


# -- the study --------------------------------------------------------------------------

def _peer_verdicts(problems: list[dict], answers: list[dict]) -> list[str]:
    """The certified verdict of every peer answer (:func:`certify`), once."""
    return [certify(p, ans).verdict for p, ans in zip(problems, answers, strict=True)]


def _compare(peer_verdicts: list[str], answers: list[dict], designs: list) -> dict:
    """Verdict counts on both sides and how many points agree."""
    pairs = [(v, d.verdict) for v, d in zip(peer_verdicts, designs, strict=True)]
    verdicts = tsf.results.DESIGN_VERDICTS
    return {"peer": {v: sum(a == v for a, _ in pairs) for v in verdicts},
            "ours": {v: sum(b == v for _, b in pairs) for v in verdicts},
            "agree": sum(a == b for a, b in pairs),
            "disagree_certified": sum(a != b and UNDECIDED not in (a, b)
                                      for a, b in pairs),
            "points": len(pairs),
            "yalmip_codes": {str(c): sum(ans["problem"] == c for ans in answers)
                             for c in sorted({ans["problem"] for ans in answers})}}


def _timed_ours(problems: list[dict]) -> tuple[list, dict]:
    """Our designs of ``problems`` (one method): the first compiles, the rest re-solve."""
    tsf.clear_problem_cache()
    designs = [ours(p) for p in problems]
    wall = [d.wall_time for d in designs[1:]]
    clar = [d.solve_time for d in designs[1:]]
    return designs, {"first_design_ms": 1e3 * designs[0].wall_time,
                     "wall_ms": 1e3 * float(np.mean(wall)),
                     "clarabel_ms": 1e3 * float(np.mean(clar))}


def _peer_times(answers: list[dict]) -> dict:
    build = [a["pose_s"] + a["yalmip_s"] for a in answers]
    return {"yalmip_build_ms": 1e3 * float(np.mean(build)),
            "sedumi_ms": 1e3 * float(np.mean([a["sedumi_s"] for a in answers])),
            "peer_total_ms": 1e3 * float(np.mean([a["total_s"] for a in answers])),
            "pose_ms": 1e3 * float(np.mean([a["pose_s"] for a in answers]))}


def run(points: int = 400, big_resolves: int = 5) -> dict:
    """Run the study; a record with ``"skipped"`` and the reason if the peer is absent."""
    if points < 4 or big_resolves < 1:
        raise ValueError(f"points must be >= 4 and big_resolves >= 1 (the first design "
                         f"is timed apart), got {points} and {big_resolves}")
    peer = find_peer()
    if isinstance(peer, str):
        return {"skipped": True, "reason": peer}
    versions = peer_versions(peer)
    side = int(np.ceil(np.sqrt(points)))
    grid = [(float(a), float(b)) for a in np.linspace(0, 10, side)
            for b in np.linspace(1, 2, side)]

    # the paper's grid, per method
    methods = {}
    for method in METHODS:
        problems = [problem(method, FAMILY(a, b)) for a, b in grid]
        answers, proc = solve_peer(peer, problems)
        designs, mine = _timed_ours(problems)
        peer_t = _peer_times(answers[1:])  # the same designs as ours (first apart)
        row = {**mine, **peer_t, **proc,
               "ratio_peer_over_ours": peer_t["peer_total_ms"] / mine["wall_ms"],
               "ratio_sedumi_over_clarabel": peer_t["sedumi_ms"] / mine["clarabel_ms"],
               "verdicts": _compare(_peer_verdicts(problems, answers), answers,
                                    designs)}
        methods[method] = row
        if method == "global":  # a few designs without the ismembc stand-in
            slow, _ = solve_peer(peer, problems[1:1 + SLOW_DESIGNS], ismembc=False)
            row["without_ismembc"] = {"designs": len(slow), **_peer_times(slow)}

    # r = 6, n = 6: Theorem 2 with L on the very models scaling.py designs
    models = scaling.replayed_models(BIG["r"], BIG["n"], resolves=big_resolves,
                                     seed=BIG["seed"], m=BIG["m"])
    big_problems = [problem("global", mdl) for mdl in models]
    big_answers, big_proc = solve_peer(peer, big_problems)
    big_designs, big_mine = _timed_ours(big_problems)
    big_peer = _peer_times(big_answers[1:])  # the same designs as our re-solves
    blocks = scaling.lmi_size(BIG["r"], BIG["n"], BIG["m"])
    big_verdicts = _peer_verdicts(big_problems, big_answers)
    big = {**BIG, **blocks, **big_mine, **big_peer, **big_proc,
           "designs": len(big_problems),
           "ratio_sedumi_over_ours": big_peer["sedumi_ms"] / big_mine["wall_ms"],
           "ratio_sedumi_over_ours_first": 1e3 * big_answers[0]["sedumi_s"]
           / big_mine["first_design_ms"],
           "verdicts": _compare(big_verdicts, big_answers, big_designs),
           "models": [{"peer": v, "ours": d.verdict,
                       "yalmip_build_s": ans["pose_s"] + ans["yalmip_s"],
                       "sedumi_s": ans["sedumi_s"], "wall_s": d.wall_time,
                       "clarabel_s": d.solve_time, "yalmip_problem": ans["problem"]}
                      for v, ans, d in zip(big_verdicts, big_answers, big_designs,
                                           strict=True)]}

    # the frontier points of the verdict test
    fpoints, fproblems = frontier_problems()
    fanswers, _ = solve_peer(peer, fproblems)
    save_frontier(fpoints, fanswers, FRONTIER_FILE)
    fdesigns = [ours(p) for p in fproblems]
    fverdicts = _peer_verdicts(fproblems, fanswers)
    frontier = {**_compare(fverdicts, fanswers, fdesigns),
                "points_list": [{**q, "peer": v, "ours": d.verdict}
                                for q, v, d in zip(fpoints, fverdicts, fdesigns,
                                                   strict=True)]}
    return {"skipped": False, "versions": versions, "alpha": ALPHA, "phi": PHI,
            "grid_points": len(grid), "methods": methods, "big": big,
            "frontier": frontier,
            "settings": "sdpsettings('solver', 'sedumi', 'verbose', 0, "
                        "'cachesolvers', 1); SeDuMi's defaults otherwise"}


def report(res: dict) -> None:
    if res.get("skipped"):
        print(f"peer_yalmip skipped: {res['reason']}")
        return
    v = res["versions"]
    print(f"peer: Octave {v['octave']}, YALMIP {v['yalmip']} ({v['yalmip_commit'][:10]}), "
          f"SeDuMi {v['sedumi']} ({v['sedumi_commit'][:10]})")
    print(f"paper's grid: {res['grid_points']} (a, b) points, alpha = {res['alpha']}, "
          f"|hdot| <= {res['phi']}; per design (the first one of each method apart)")
    print(f"{'method':>11} {'YALMIP build':>13} {'SeDuMi':>8} {'peer total':>11} "
          f"{'ours':>7} {'Clarabel':>9} {'peer/ours':>10} {'agree':>9}")
    for method, row in res["methods"].items():
        print(f"{method:>11} {row['yalmip_build_ms']:>10.1f} ms {row['sedumi_ms']:>5.1f} ms "
              f"{row['peer_total_ms']:>8.1f} ms {row['wall_ms']:>4.2f} ms "
              f"{row['clarabel_ms']:>6.2f} ms {row['ratio_peer_over_ours']:>9.0f}x "
              f"{row['verdicts']['agree']:>4}/{row['verdicts']['points']}")
    slow = res["methods"]["global"].get("without_ismembc")
    if slow:
        print(f"      global without peer/speed/ismembc.m ({slow['designs']} designs): "
              f"YALMIP build {slow['yalmip_build_ms']:.1f} ms, SeDuMi "
              f"{slow['sedumi_ms']:.1f} ms")
    worst = min(row["ratio_peer_over_ours"] for row in res["methods"].values())
    print(f"target: ours >= 300x faster per design than YALMIP + SeDuMi: smallest ratio "
          f"{worst:.0f}x ({'met' if worst >= 300 else 'not met'})")
    b = res["big"]
    print(f"r = {b['r']}, n = {b['n']}, m = {b['m']} (Theorem 2 with L, {b['lmis']} blocks): "
          f"YALMIP build {b['yalmip_build_ms'] / 1e3:.2f} s, SeDuMi "
          f"{b['sedumi_ms'] / 1e3:.2f} s; ours first design "
          f"{b['first_design_ms'] / 1e3:.2f} s, re-solve {b['wall_ms'] / 1e3:.3f} s "
          f"(Clarabel {b['clarabel_ms'] / 1e3:.3f} s)")
    print(f"target: ours faster than SeDuMi alone: re-solve {b['ratio_sedumi_over_ours']:.1f}x, "
          f"first design {b['ratio_sedumi_over_ours_first']:.1f}x "
          f"({'met' if b['ratio_sedumi_over_ours'] > 1 else 'not met'})")
    f = res["frontier"]
    print(f"frontier points: {f['agree']}/{f['points']} verdicts agree "
          f"({f['disagree_certified']} certified disagreements)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400, help="(a, b) grid points")
    parser.add_argument("--big-resolves", type=int, default=5,
                        help="further r = 6, n = 6 models after the first")
    parser.add_argument("--check", action="store_true",
                        help="only say whether the peer is found, and its versions")
    args = parser.parse_args()
    if args.check:
        peer = find_peer()
        if isinstance(peer, str):
            raise SystemExit(f"peer not available: {peer}")
        v = peer_versions(peer)
        print(f"peer found: Octave {v['octave']}, YALMIP {v['yalmip']} "
              f"({v['yalmip_commit'][:10]}), SeDuMi {v['sedumi']} "
              f"({v['sedumi_commit'][:10]})")
        return
    report(run(args.points, args.big_resolves))


if __name__ == "__main__":
    main()
