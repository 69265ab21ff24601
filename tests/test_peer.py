"""The verdicts of YALMIP + SeDuMi (the paper's toolchain) against ours, at the frontier.

The test points are those of issue 21: a = 0 and 10, and b = b_max -/+ 0.02 for each of
the four global methods (b_max from our certified frontier), at alpha = 0.04 and
|hdot| <= 1.

* ``benchmarks/peer/frontier_answers.npz`` holds the peer's answers at those points (its
  decision variables and the dual multiplier of every block), written by
  ``benchmarks/peer_yalmip.py`` where the peer is installed. Here they are certified
  with tsfuzzy's numpy checks (:func:`tsfuzzy.certificates.check_answer`; YALMIP's
  status is not read) and compared with our verdicts, designed afresh: on any machine,
  with or without Octave.
* The saved points are where the issue puts them, for the frontier computed now.
* The peer poses the same blocks as we do: its objective ``t`` (the largest block
  eigenvalue it minimised) is the largest eigenvalue of our blocks at its variables.
* Where the peer is installed (``TSFUZZY_YALMIP``, ``TSFUZZY_SEDUMI``, Octave), it is run
  at the same points now, and its fresh verdicts must agree too; elsewhere that test is
  skipped and says what is missing.
"""

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

import tsfuzzy as tsf

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
peer_yalmip = importlib.import_module("peer_yalmip")

SAVED = peer_yalmip.load_frontier()


def _problem(q):
    return peer_yalmip.problem(q["method"], peer_yalmip.FAMILY(q["a"], q["b"]))


@pytest.fixture(scope="module")
def frontier():
    return tsf.regions.frontier(peer_yalmip.FAMILY, list(peer_yalmip.FRONTIER_A),
                                peer_yalmip.METHODS, alpha=peer_yalmip.ALPHA,
                                phi=peer_yalmip.PHI, tol=1e-3)


def test_the_saved_points_are_the_issues_points(frontier):
    expected = []
    for method in peer_yalmip.METHODS:
        for k, a in enumerate(peer_yalmip.FRONTIER_A):
            expected.append((method, a, "inside", frontier.b_lo[method][k] - 0.02))
            expected.append((method, a, "outside", frontier.b_hi[method][k] + 0.02))
    assert len(SAVED) == len(expected) == 16
    for q, (method, a, side, b) in zip(SAVED, expected, strict=True):
        assert (q["method"], q["a"], q["side"]) == (method, a, side)
        assert q["b"] == pytest.approx(b, abs=1e-4)


@pytest.mark.parametrize("k", range(len(SAVED)))
def test_the_peers_certified_verdict_is_ours(k):
    q = SAVED[k]
    p = _problem(q)
    peer = peer_yalmip.certify(p, q)
    mine = peer_yalmip.ours(p)
    expected = "feasible" if q["side"] == "inside" else "infeasible"
    assert (peer.verdict, mine.verdict) == (expected, expected), (q, peer.message)


@pytest.mark.parametrize("k", range(len(SAVED)))
def test_the_peer_poses_our_blocks(k):
    q = SAVED[k]
    p = _problem(q)
    c = peer_yalmip.certify(p, q)
    # t* is the largest eigenvalue of the blocks at the peer's variables (an active
    # block); our blocks at those variables give the same number
    assert c.margin == pytest.approx(q["t"], abs=1e-7 + 1e-4 * abs(q["t"]))


def test_the_peer_now():
    peer = peer_yalmip.find_peer()
    if isinstance(peer, str):
        pytest.skip(f"YALMIP + SeDuMi on Octave not installed here: {peer}")
    problems = [_problem(q) for q in SAVED]
    answers, _ = peer_yalmip.solve_peer(peer, problems)
    for q, p, ans in zip(SAVED, problems, answers, strict=True):
        expected = "feasible" if q["side"] == "inside" else "infeasible"
        assert peer_yalmip.certify(p, ans).verdict == expected, q


def test_find_peer_says_what_is_missing(monkeypatch):
    monkeypatch.setenv("TSFUZZY_OCTAVE", "no-such-octave-here")
    assert "GNU Octave not found" in peer_yalmip.find_peer()
    monkeypatch.setenv("TSFUZZY_OCTAVE", sys.executable)  # any command will do here
    monkeypatch.delenv("TSFUZZY_YALMIP", raising=False)
    assert "TSFUZZY_YALMIP is not set" in peer_yalmip.find_peer()
    monkeypatch.setenv("TSFUZZY_YALMIP", str(ROOT))
    assert "does not name a yalmip checkout" in peer_yalmip.find_peer()


def test_the_skipped_study_says_why(monkeypatch):
    monkeypatch.setenv("TSFUZZY_OCTAVE", "no-such-octave-here")
    res = peer_yalmip.run(points=4)
    assert res["skipped"] and "GNU Octave not found" in res["reason"]
    with pytest.raises(ValueError, match="big_resolves >= 1"):
        peer_yalmip.run(points=4, big_resolves=0)


def test_the_export_round_trips_the_model(tmp_path):
    from scipy import io as sio

    model = tsf.TSModel([np.arange(9.0).reshape(3, 3), np.eye(3)],
                        [np.arange(6.0).reshape(3, 2), np.ones((3, 2))])
    p = peer_yalmip.problem("global", model)
    peer_yalmip._export([p], tmp_path / "p.mat")
    got = sio.loadmat(tmp_path / "p.mat")["problems"][0, 0][0, 0]
    assert np.array_equal(got["A"][:, :, 0], model.A[0])  # Octave's A(:, :, 1)
    assert np.array_equal(got["B"][:, :, 1], model.B[1])
    assert np.array_equal(got["vertices"], p["vertices"])


def test_the_replayed_models_are_scaling_pys_draws():
    scaling = importlib.import_module("scaling")
    rng = np.random.default_rng(12345)
    first = scaling.random_model(2, 2, 1, rng)  # run() starts with the smallest size
    replayed = scaling.replayed_models(2, 2)
    assert len(replayed) == 6
    assert np.array_equal(replayed[0].A, first.A)
    assert np.array_equal(replayed[0].B, first.B)
    with pytest.raises(ValueError, match="not a size of scaling.py"):
        scaling.replayed_models(7, 2)


def test_check_says_what_is_missing():
    import os
    import subprocess

    env = {**os.environ, "TSFUZZY_OCTAVE": "no-such-octave-here"}
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "peer_yalmip.py"),
                          "--check"], env=env, capture_output=True, text=True,
                         check=False)
    assert out.returncode != 0
    assert "peer not available: GNU Octave not found" in out.stderr
