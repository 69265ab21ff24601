"""tsfuzzy.certify_lmis: any system of LMIs, certified by the designs' own code.

* A user's own LMIs (Lyapunov, a decay rate, constant terms, scalars, non-strict
  blocks): feasible with values that solve them, certified infeasible, or undecided;
  homogeneous systems and systems with constants both.
* The quadratic PDC blocks of the paper's example written by hand in cvxpy give the
  verdict (and the bounded optimum) of :func:`tsfuzzy.design_quadratic`, and an input
  bound added to them is honoured.
* The coefficients read from the expressions reproduce them; the variables keep their
  values; a solver failure is an undecided result; every bad input raises, naming it.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy._solve.expressions import lmi_system
from tsfuzzy.paper import examples

STABLE = np.array([[0.0, 1.0], [-2.0, -3.0]])     # eigenvalues -1, -2
UNSTABLE = np.array([[1.0, 1.0], [0.0, -1.0]])    # eigenvalue 1


def sym(name="P", n=2):
    return cp.Variable((n, n), symmetric=True, name=name)


def lyapunov(A, P):
    return [A.T @ P + P @ A, -P]


def top(M):
    return float(np.linalg.eigvalsh(0.5 * (M + M.T)).max())


# -- a user's own LMIs ---------------------------------------------------------------

def test_lyapunov_of_a_stable_matrix_is_feasible_with_a_solution():
    P = sym()
    v = tsf.certify_lmis(lyapunov(STABLE, P))
    assert v.verdict == "feasible" and v.ok and v.feasible, v.message
    assert v.message == "" and v.infeasibility is None
    Pv = v.values["P"]
    assert Pv.shape == (2, 2) and np.array_equal(Pv, Pv.T)
    assert top(STABLE.T @ Pv + Pv @ STABLE) < -1e-9 and top(-Pv) < -1e-9
    assert v.margin < -1e-9
    assert v.margin == pytest.approx(max(v.block_margins.values()))
    assert set(v.block_margins) == {"lmis[0]", "lmis[1]"}
    assert v.n_blocks == 2 and v.n_coordinates == 3 and v.strict == (True, True)
    assert v.wall_time >= v.solve_time > 0


def test_lyapunov_of_an_unstable_matrix_is_ruled_out_by_a_bounded_certificate():
    """Every Farkas multiplier of A'P + PA < 0, P > 0 with A unstable is rank one along an
    irrational eigenvector: no exact certificate exists in floats, and the bounded one
    proves that no point has the acceptance margin (the verdict no_margin, never
    infeasible)."""
    v = tsf.certify_lmis(lyapunov(UNSTABLE, sym()))
    assert v.verdict == "no_margin" and not v.ok
    assert v.infeasibility.certified and v.infeasibility.kind == "bounded"
    assert 0 <= v.infeasibility.eps <= tsf.results.MARGIN_TOL
    assert "certified no margin" in v.message
    labels = [lab for lab, _ in v.infeasibility.multipliers]
    assert labels == ["lmis[0]", "lmis[1]"]


def test_decay_rate_feasible_below_the_slowest_mode_and_infeasible_above():
    P = sym()
    lmis = lambda lam: [STABLE.T @ P + P @ STABLE + 2 * lam * P, -P]
    assert tsf.certify_lmis(lmis(0.5)).verdict == "feasible"
    assert tsf.certify_lmis(lmis(1.5)).verdict in tsf.results.RULED_OUT


def test_constant_terms_feasible_and_infeasible():
    P, Q, I = sym("P"), sym("Q"), np.eye(2)
    bad = tsf.certify_lmis([I - P, P - 0.9 * I])
    assert bad.verdict == "infeasible", bad.message
    ok = tsf.certify_lmis([I - 2 * Q, 2 * Q - 2 * I])  # I < 2Q < 2I
    assert ok.verdict == "feasible", ok.message
    ev = np.linalg.eigvalsh(2 * ok.values["Q"])
    assert ev.min() > 1 and ev.max() < 2


def test_solutions_outside_the_box_are_not_found():
    # I < P < 2I: every solution has P_11 > 1, outside |P_ij| <= 1, where the best
    # is P = I with t* = 0 (a certificate can cover the box only: see FarkasCertificate)
    P, I = sym(), np.eye(2)
    v = tsf.certify_lmis([I - P, P - 2 * I])
    assert v.verdict != "feasible"
    assert v.objective > -1e-7


def test_scalar_and_vector_variables():
    x = cp.Variable(name="x")
    y = cp.Variable(2, name="y")
    v = tsf.certify_lmis([x - 0.5, cp.reshape(y[0] - x, (1, 1), order="F"),
                          cp.diag(y) + 0.25 * np.eye(2)])
    assert v.verdict == "feasible", v.message
    assert v.values["x"].shape == () and v.values["y"].shape == (2,)
    assert v.values["x"] < 0.5 and v.values["y"][0] < v.values["x"]
    assert np.all(v.values["y"] < -0.25)
    w = tsf.certify_lmis([x, -x])  # x < 0 and x > 0
    assert w.verdict == "infeasible"


def test_non_strict_lmis():
    P = sym()
    # P >= 0 alone with A'P + PA < 0: as strict, the same verdict
    v = tsf.certify_lmis(lyapunov(STABLE, P), strict=[True, False])
    assert v.verdict == "feasible" and v.strict == (True, False)
    # only non-strict blocks, with constants: P <= I/2 and I/4 <= P
    I = np.eye(2)
    w = tsf.certify_lmis([P - I / 2, I / 4 - P], strict=False)
    assert w.verdict == "feasible", w.message
    assert np.all(np.linalg.eigvalsh(w.values["P"]) >= 0.25)
    # a non-strict system is never certified infeasible (a strict block is needed)
    u = tsf.certify_lmis([P - I / 4, I / 2 - P], strict=False)
    assert u.verdict == "undecided"


def test_labels_name_the_blocks():
    P = sym()
    v = tsf.certify_lmis(lyapunov(UNSTABLE, P), labels=["decrease", "P>0"])
    assert set(v.block_margins) == {"decrease", "P>0"}
    assert [lab for lab, _ in v.infeasibility.multipliers] == ["decrease", "P>0"]


def test_the_variables_keep_their_values():
    P = sym()
    before = np.array([[3.0, 1.0], [1.0, 2.0]])
    P.value = before
    fresh = sym("R")
    tsf.certify_lmis(lyapunov(STABLE, P) + [fresh - np.eye(2)])
    assert np.array_equal(P.value, before) and fresh.value is None


def test_parameters_with_values_are_constants():
    P = sym()
    A = cp.Parameter((2, 2), name="A")
    A.value = STABLE
    assert tsf.certify_lmis([A.T @ P + P @ A, -P]).verdict == "feasible"
    A.value = UNSTABLE
    assert tsf.certify_lmis([A.T @ P + P @ A, -P]).verdict == "no_margin"


# -- the coefficients --------------------------------------------------------------

def test_coefficients_reproduce_the_expressions():
    rng = np.random.default_rng(3)
    P, x = sym("P", 3), cp.Variable(name="x")
    Y = cp.Variable((2, 3), name="Y")
    A, B, C = rng.normal(size=(3, 3)), rng.normal(size=(3, 2)), rng.normal(size=(3, 3))
    lmis = [A.T @ P + P @ A + B @ Y + Y.T @ B.T + C + C.T,
            cp.bmat([[-P, Y.T], [Y, -x * np.eye(2)]]) + np.eye(5),
            cp.reshape(cp.trace(P) + 2 * x - 1, (1, 1), order="F")]
    system = lmi_system(lmis, [True, False, True], ["a", "b", "c"])
    coef = system.coefficients
    assert coef.nx == 6 + 1 + 6 and coef.sizes == [3, 5, 1]
    assert list(coef.strict) == [True, False, True] and coef.labels == ["a", "b", "c"]
    for _ in range(3):
        xs = rng.normal(size=coef.nx)
        vals = system.values(xs)
        P.value, x.value, Y.value = vals["P"], vals["x"], vals["Y"]
        want = [np.linalg.eigvalsh(np.asarray(F.value).reshape(F.shape or (1, 1))).max()
                for F in lmis]
        assert np.allclose(coef.top_eigenvalues(xs), want, rtol=1e-12, atol=1e-12)
    # homogeneous blocks have no constant term
    assert np.all(lmi_system(lyapunov(STABLE, sym())).coefficients.b0 == 0)


def test_symmetric_coordinates_are_the_upper_triangle():
    P = sym("P", 3)
    system = lmi_system([-P])
    x = np.arange(1.0, 7.0)  # (0,0), (0,1), (1,1), (0,2), (1,2), (2,2)
    assert np.array_equal(system.values(x)["P"],
                          [[1.0, 2.0, 4.0], [2.0, 3.0, 5.0], [4.0, 5.0, 6.0]])


# -- the designs' verdicts on the same blocks --------------------------------------

def quadratic_pdc(model):
    """The quadratic PDC blocks of tsfuzzy.lmis.quadratic_blocks, written in cvxpy."""
    r, n, m = model.r, model.n, model.m
    X = cp.Variable((n, n), symmetric=True, name="X")
    M = [cp.Variable((m, n), name=f"M{j}") for j in range(r)]
    he = lambda Z: Z + Z.T
    N = [[he(model.A[i] @ X + model.B[i] @ M[j]) for j in range(r)] for i in range(r)]
    blocks = [-X]
    for i in range(r):
        blocks.append(N[i][i])
        blocks += [N[i][j] + N[j][i] for j in range(i + 1, r)]
    return X, M, blocks


@pytest.mark.parametrize("a,b", [(0.0, 1.0), (8.0, 1.2), (0.0, 1.5), (10.0, 2.0)])
def test_hand_written_quadratic_pdc_gives_the_designs_verdict(a, b):
    model = examples.stabilization_example(a, b)
    d = tsf.design_quadratic(model)
    _, _, blocks = quadratic_pdc(model)
    v = tsf.certify_lmis(blocks)
    assert v.verdict == d.verdict
    if (a, b) == (0.0, 1.0):
        assert v.verdict == "feasible"
    if (a, b) == (10.0, 2.0):
        assert v.verdict == "infeasible"
    if v.status != "stopped_early" and d.status != "stopped_early":
        assert v.objective == pytest.approx(d.objective, abs=1e-8)
    assert v.n_blocks == len(d.block_margins)


def test_quadratic_pdc_with_a_users_input_bound():
    # |u| = |K x| <= mu on the ellipsoid {x' X^-1 x <= 1}, which holds x0:
    # [[X, M_j'], [M_j, mu^2]] >= 0 and [[1, x0'], [x0, X]] >= 0 (non-strict, constants)
    model = examples.stabilization_example(0.0, 1.0)
    X, M, blocks = quadratic_pdc(model)
    x0 = np.array([0.05, 0.0])

    def system(mu):
        bound = [-cp.bmat([[X, Mj.T], [Mj, np.array([[mu ** 2]])]]) for Mj in M]
        ellipsoid = -cp.bmat([[np.ones((1, 1)), x0[None, :]], [x0[:, None], X]])
        return blocks + bound + [ellipsoid], [True] * len(blocks) + [False] * 3

    lmis, strict = system(10.0)
    v = tsf.certify_lmis(lmis, strict=strict)
    assert v.verdict == "feasible", v.message
    Xv = v.values["X"]
    K = [v.values[f"M{j}"] @ np.linalg.inv(Xv) for j in range(2)]
    # the input bound holds on the ellipsoid: max |K x| = sqrt(K X K') <= mu
    assert max(float(np.sqrt((Kj @ Xv @ Kj.T)[0, 0])) for Kj in K) <= 10.0
    assert x0 @ np.linalg.solve(Xv, x0) <= 1.0
    # a tight bound cannot be met (checked without the box by cvxpy on the same LMIs)
    lmis, strict = system(1.0)
    w = tsf.certify_lmis(lmis, strict=strict)
    assert w.verdict != "feasible"
    cons = [F << -1e-7 * np.eye(F.shape[0]) for F, s in zip(lmis, strict) if s] + \
        [F << 0 for F, s in zip(lmis, strict) if not s]
    prob = cp.Problem(cp.Minimize(0), cons)
    prob.solve(solver="CLARABEL")
    assert prob.status == "infeasible"


# -- solver failures and options ----------------------------------------------------

def test_a_solver_failure_is_an_undecided_result(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(_solve, "solve_bounded", broken)
    v = tsf.certify_lmis(lyapunov(STABLE, sym()))
    assert v.verdict == "undecided" and v.status == "solver_error"
    assert "boom" in v.message and v.values == {} and np.isnan(v.margin)
    assert v.infeasibility is not None and not v.infeasibility.certified


def test_a_short_run_is_not_a_verdict():
    v = tsf.certify_lmis(lyapunov(UNSTABLE, sym()), solver_options={"max_iter": 1})
    assert v.verdict == "undecided"


def test_solver_options_reach_clarabel():
    P = sym()
    full = tsf.certify_lmis(lyapunov(STABLE, P), solver_options={"early_stop": None})
    assert full.verdict == "feasible" and full.status == "optimal"
    assert tsf.certify_lmis(lyapunov(STABLE, P),
                            solver_options={"path": "direct"}).verdict == "feasible"


def test_margin_tol_decides_feasibility():
    P = sym()
    v = tsf.certify_lmis(lyapunov(STABLE, P), margin_tol=10.0)
    # the blocks cannot reach -10 I in the box: not feasible (a bounded certificate may
    # even prove that no point of the box reaches the margin)
    assert v.verdict != "feasible" and -10.0 < v.margin < 0


# -- bad input ----------------------------------------------------------------------

@pytest.mark.parametrize("lmis, match", [
    (lambda P: -P, "lmis must be a list"),
    (lambda P: -P << 0, "lmis must be a list"),
    (lambda P: np.eye(2), "lmis must be a list"),
    (lambda P: "P", "lmis must be a list"),
    (lambda P: {"a": -P}, "lmis must be a list"),
    (lambda P: [-P << 0], r"lmis\[0\] is a cvxpy constraint"),
    (lambda P: [-P, np.eye(2)], r"lmis\[1\] must be a cvxpy expression"),
])
def test_lmis_of_the_wrong_type(lmis, match):
    with pytest.raises(TypeError, match=match):
        tsf.certify_lmis(lmis(sym()))


def test_lmis_with_bad_values():
    P, x = sym(), cp.Variable(name="x")
    Y = cp.Variable((2, 3), name="Y")
    cases = [
        ([], "at least one LMI"),
        ([-P, cp.square(x)], r"lmis\[1\] is not affine"),
        ([cp.reshape(cp.square(x), (1, 1), order="F")], r"lmis\[0\] is not affine"),
        ([Y], r"lmis\[0\] must be a square matrix.*\(2, 3\)"),
        ([cp.Variable(3, name="v")], r"lmis\[0\] must be a square matrix.*\(3,\)"),
        ([STABLE.T @ P], r"lmis\[0\] is not symmetric"),
        ([cp.Constant(-np.eye(2))], "no cvxpy Variable"),
        ([-P, -cp.Variable((2, 2), symmetric=True, name="P")], "share the name"),
        ([-cp.Variable((2, 2), PSD=True, name="S")], r"'S' has the attribute.*PSD"),
        ([cp.Variable(nonneg=True, name="z")], r"'z' has the attribute.*nonneg"),
        ([cp.Variable((2, 2), name="Z", complex=True)], "complex"),
    ]
    for lmis, match in cases:
        with pytest.raises(ValueError, match=match):
            tsf.certify_lmis(lmis)
    p = cp.Parameter((2, 2), name="A")
    with pytest.raises(ValueError, match="parameter 'A' has no value"):
        tsf.certify_lmis([p @ P + P @ p.T])


def test_strict_and_labels_are_checked():
    lmis = lyapunov(STABLE, sym())
    with pytest.raises(TypeError, match="strict must be True, False or a list"):
        tsf.certify_lmis(lmis, strict="yes")
    with pytest.raises(ValueError, match=r"strict must have one entry per LMI \(2\)"):
        tsf.certify_lmis(lmis, strict=[True])
    with pytest.raises(TypeError, match=r"strict\[1\] must be True or False"):
        tsf.certify_lmis(lmis, strict=[True, 1])
    with pytest.raises(TypeError, match="labels must be a list"):
        tsf.certify_lmis(lmis, labels="ab")
    with pytest.raises(ValueError, match=r"labels must have one entry per LMI \(2\)"):
        tsf.certify_lmis(lmis, labels=["a"])
    with pytest.raises(TypeError, match=r"labels\[0\] must be a string"):
        tsf.certify_lmis(lmis, labels=[0, 1])
    with pytest.raises(ValueError, match="labels must be distinct"):
        tsf.certify_lmis(lmis, labels=["a", "a"])


def test_tolerances_and_options_are_checked():
    lmis = lyapunov(STABLE, sym())
    with pytest.raises(ValueError, match="margin_tol"):
        tsf.certify_lmis(lmis, margin_tol=0.0)
    with pytest.raises(ValueError, match="tol must be a finite number >= 0"):
        tsf.certify_lmis(lmis, tol=-1e-9)
    with pytest.raises(ValueError, match="tol must have 0 dimensions"):
        tsf.certify_lmis(lmis, tol=[0.0])
    with pytest.raises(ValueError, match="unknown to CLARABEL"):
        tsf.certify_lmis(lmis, solver_options={"no_such_setting": 1})
    with pytest.raises(ValueError, match="'path' must be 'auto' or 'direct'"):
        tsf.certify_lmis(lmis, solver_options={"path": "cvxpy"})
    with pytest.raises(TypeError, match="solver_options must be a dict"):
        tsf.certify_lmis(lmis, solver_options=["max_iter"])
