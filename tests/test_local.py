"""Tests of tsfuzzy.local: Theorem 3 (the local conditions) on the paper's example."""

import inspect

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import certificates, checks, local
from tsfuzzy.paper import examples

EX = examples.doa_example()
WITH_L = {"alpha": 0.006, "phi": 28.5, "mu": 0.83}
WITHOUT_L = {"alpha": 0.016, "phi": 12.0, "mu": None, "derivative_gain": False}


# -- the paper's parameters give certified designs ---------------------------------------

def test_paper_parameters_with_L_feasible_and_certified(design_l):
    d = design_l
    assert isinstance(d, tsf.LocalDesign) and isinstance(d, tsf.Design)
    assert d.feasible, d.message
    assert d.method == "local"
    assert d.family_margins["theo_suff"] < 0
    for fam in ("omega1", "Q", "X", "lyapQF"):
        assert d.family_margins[fam] <= d.tol, fam
    assert d.margin == d.family_margins["theo_suff"]
    assert np.linalg.eigvalsh(d.H).min() > 0
    assert d.log_det_H == pytest.approx(np.log(np.linalg.det(d.H)))
    assert d.objective == d.log_det_H
    assert np.any(d.L != 0)
    # the certificate re-evaluated independently here agrees
    fams = certificates.evaluate_local_blocks(EX.model, d.variables, d.alpha, d.phi, d.mu,
                                       d.xbar, d.zeta)
    worst = {f: max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)
             for f, blocks in fams.items()}
    for f in local.FAMILIES:
        assert worst[f] == pytest.approx(d.family_margins[f], abs=1e-12)


def test_paper_parameters_without_L_feasible_and_certified(design_nol):
    d = design_nol
    assert d.feasible, d.message
    assert d.method == "local-noL"
    assert np.all(d.L == 0)
    assert "U" not in d.variables
    assert d.mu is None
    assert d.family_margins["X"] == -np.inf  # no X conditions without L


def test_recovered_matrices(design_l):
    d = design_l
    V = d.variables
    Rinv = np.linalg.inv(V["R"])
    for k in range(EX.model.r):
        np.testing.assert_allclose(d.K[k], V["S"][k] @ Rinv)
        np.testing.assert_allclose(d.L[k], V["U"][k] @ Rinv)
        np.testing.assert_allclose(d.P[k], Rinv.T @ V["T"][k] @ Rinv, atol=1e-12)


def test_derivative_gain_enlarges_the_ellipse(design_l, design_nol):
    assert design_l.log_det_H > design_nol.log_det_H


def test_block_counts(design_l):
    fams = certificates.evaluate_local_blocks(EX.model, design_l.variables, 0.006, 28.5, 0.83,
                                       EX.xbar, EX.zeta)
    r, n, p, s = 2, 2, 2, 2
    assert len(fams["omega1"]) == r * n
    assert len(fams["Q"]) == r * s * p * (r * (r + 1) // 2)
    assert len(fams["X"]) == r * r * s
    assert len(fams["lyapQF"]) == r
    assert len(fams["theo_suff"]) == r + p * r * (r + 1) // 2


def test_blocks_are_symmetric_on_random_variables():
    rng = np.random.default_rng(0)
    r, n, m = 2, 2, 1
    sym = lambda M: M + M.T
    V = {"T": np.stack([sym(rng.normal(size=(n, n))) for _ in range(r)]),
         "R": rng.normal(size=(n, n)), "S": rng.normal(size=(r, m, n)),
         "U": rng.normal(size=(r, m, n)), "H": sym(rng.normal(size=(n, n)))}
    fams = certificates.evaluate_local_blocks(EX.model, V, 0.1, 2.0, 0.5, EX.xbar, EX.zeta)
    for f, blocks in fams.items():
        for label, G in blocks:
            np.testing.assert_allclose(G, G.T, atol=1e-12, err_msg=f"{f} {label}")


def test_q_block_matches_formula():
    # Q_{1,2,v=0,q=0,l} + Q_{2,1,...} written out by hand for one vertex.
    rng = np.random.default_rng(1)
    r, n, m = 2, 2, 1
    T = [np.eye(n) * 2, np.eye(n) * 3]
    R, S, U = rng.normal(size=(n, n)), rng.normal(size=(r, m, n)), rng.normal(size=(r, m, n))
    A, B = EX.model.A, EX.model.B
    phi, mu = 2.0, 0.5
    verts = tsf.derivative_vertices(-phi, phi, r=2)
    blocks = tsf.lmis.local_blocks({"T": T, "R": R, "S": list(S), "U": list(U),
                                 "H": np.eye(n)}, list(A), list(B), 0.1,
                                np.full(r, phi), np.full(r, mu), EX.xbar, EX.zeta, verts,
                                np.block)["Q"]
    lab = dict(blocks)
    z = EX.zeta[0][0][None, :]
    v = verts[1]

    def q(i, j):
        row = z @ (A[i] @ R + B[i] @ S[j] + v[1] * B[i] @ U[1])  # w != v = 0
        return np.block([[-T[i], row.T], [row, np.array([[-(mu * phi) ** 2]])]])

    np.testing.assert_allclose(lab["Q[0,1,v0,q0,l1]+Q[1,0,...]"], q(0, 1) + q(1, 0))
    np.testing.assert_allclose(lab["Q[0,0,v0,q0,l1]"], q(0, 0))


def test_solver_failure_is_reported_not_raised(monkeypatch):
    d = tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta,
                         solver_options={"max_iter": 1}, **WITH_L)
    assert not d.feasible
    assert d.message
    with pytest.raises(ValueError, match="no_such_option"):
        tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta,
                         solver_options={"no_such_option": 1}, **WITH_L)

    def crash(*args, **kwargs):
        raise RuntimeError("the solver crashed")

    from tsfuzzy._solve import cvxpy_path, logdet
    monkeypatch.setattr(cvxpy_path.CvxpyProblem, "solve", crash)
    monkeypatch.setattr(logdet.LogDet, "solve", crash)
    for path in ("direct", "cvxpy"):
        d = tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta,
                             solver_options={"path": path}, **WITH_L)
        assert not d.feasible
        assert d.status == "solver_error" and d.path == path
        assert "solver failed" in d.message



# -- well-posedness of the law u = [K(h) + L(hdot)] x -----------------------------------

def test_two_rules_with_mu_above_half_prove_the_law_well_posed(design_l, design_nol):
    # mu_1 + mu_2 = 1.66 > 1: det of the loop matrix >= 2 mu - 1 on the estimate
    assert design_l.well_posed is True
    assert design_nol.well_posed is True  # no derivative gain: the loop matrix is I
    ls = tsf.doa.level_set(EX.model, design_l, EX.xbar, resolution=61)
    X1, X2 = np.meshgrid(ls.x1, ls.x2)
    inside = np.column_stack([X1[ls.mask], X2[ls.mask]])
    dets = [np.linalg.det(tsf.simulation.loop_matrix(EX.model, design_l, x))
            for x in inside]
    assert min(dets) >= 2 * 0.83 - 1


def test_two_rules_with_small_mu_say_the_law_may_be_ill_posed():
    d = tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta, **dict(WITH_L, mu=0.3))
    assert d.feasible and d.verdict == "feasible"  # the LMI certificate is unchanged
    assert d.well_posed is None  # mu_1 + mu_2 = 0.6 <= 1 proves nothing
    assert d.message == ""


def test_well_posedness_rule_by_sizes():
    from types import SimpleNamespace

    T = [np.eye(2), 2 * np.eye(2)]
    check = local._loop_well_posed
    two, three_1, three_2 = (SimpleNamespace(r=r, m=m) for r, m in ((2, 2), (3, 1), (3, 2)))
    assert check(two, np.array([0.6, 0.6]), "(1-mu)^2", {"T": T}, -1e-9, True) is True
    assert check(two, np.array([0.5, 0.5]), "(1-mu)^2", {"T": T}, -1e-9, True) is None
    # one input: det = 1 - sum z_v >= sum mu - (r - 1)
    assert check(three_1, np.full(3, 0.7), "(1-mu)^2", {"T": T}, 0.0, True) is True
    assert check(three_1, np.full(3, 0.6), "(1-mu)^2", {"T": T}, 0.0, True) is None
    # three rules and two inputs: the diagonal bounds prove nothing
    assert check(three_2, np.full(3, 0.99), "(1-mu)^2", {"T": T}, 0.0, True) is None
    # the certificate's slack on X counts, and so does the x_corner variant
    assert check(two, np.array([0.6, 0.6]), "(1-mu)^2", {"T": T}, 0.1, True) is None
    assert check(two, np.array([0.6, 0.6]), "1-mu^2", {"T": T}, 0.0, True) is None
    assert check(two, np.array([0.6, 0.6]), "(1-mu)^2", {"T": T}, 0.0, False) is None
    assert check(two, None, "(1-mu)^2", {"T": T}, float("nan"), True) is True


def test_three_rules_diagonal_bounds_do_not_make_the_loop_invertible():
    # gradients whose rows add up to zero and gains with every z_v = 0 (so
    # |1 - z_v| = 1 >= any mu_v), yet I - G B [L_1 x, L_2 x, L_3 x] is singular
    G = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    B, x = np.eye(2), np.array([1.0, 0.0])
    L = [np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [0.0, 0.0]]),
         np.zeros((2, 2))]
    M = np.eye(3) - G @ B @ np.column_stack([Lw @ x for Lw in L])
    np.testing.assert_allclose(np.diag(M), 1.0)
    assert abs(np.linalg.det(M)) < 1e-12

# -- bad input ---------------------------------------------------------------------------

@pytest.mark.parametrize("xbar", [[2.0, 0.0], [2.0, -1.0], [-2.0, 1.0]])
def test_xbar_must_be_positive(xbar):
    with pytest.raises(ValueError, match="xbar"):
        tsf.design_local(EX.model, xbar=xbar, zeta=EX.zeta, **WITH_L)


def test_xbar_shape():
    with pytest.raises(ValueError, match="xbar must have shape"):
        tsf.design_local(EX.model, xbar=[1.0, 2.0, 3.0], zeta=EX.zeta, **WITH_L)


@pytest.mark.parametrize("mu", [0.0, 1.0, 1.2, -0.3, [0.5, 1.0]])
def test_mu_in_open_unit_interval(mu):
    with pytest.raises(ValueError, match="mu"):
        tsf.design_local(EX.model, alpha=0.006, phi=28.5, mu=mu, xbar=EX.xbar, zeta=EX.zeta)


def test_mu_required_with_derivative_gain():
    with pytest.raises(ValueError, match="mu"):
        tsf.design_local(EX.model, alpha=0.006, phi=28.5, mu=None, xbar=EX.xbar, zeta=EX.zeta)


def test_zeta_rows_of_wrong_length():
    bad = [np.array([[0.5, 0.0, 0.0]]), np.array([[-0.5, 0.0, 0.0]])]
    with pytest.raises(ValueError, match=r"zeta\[0\]"):
        tsf.design_local(EX.model, xbar=EX.xbar, zeta=bad, **WITH_L)


def test_zeta_wrong_count_and_type():
    with pytest.raises(ValueError, match="zeta"):
        tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta[:1], **WITH_L)
    with pytest.raises(TypeError, match="zeta"):
        tsf.design_local(EX.model, xbar=EX.xbar, zeta="rows", **WITH_L)
    with pytest.raises(ValueError, match="zeta"):
        tsf.design_local(EX.model, xbar=EX.xbar, zeta=[np.zeros((0, 2)), EX.zeta[1]],
                         **WITH_L)


@pytest.mark.parametrize("alpha", [0.0, -1.0])
def test_alpha_positive(alpha):
    with pytest.raises(ValueError, match="alpha"):
        tsf.design_local(EX.model, alpha=alpha, phi=28.5, mu=0.83, xbar=EX.xbar, zeta=EX.zeta)


@pytest.mark.parametrize("phi", [0.0, -1.0, [1.0, 0.0]])
def test_phi_positive(phi):
    with pytest.raises(ValueError, match="phi"):
        tsf.design_local(EX.model, alpha=0.006, phi=phi, mu=0.83, xbar=EX.xbar, zeta=EX.zeta)


def test_type_errors():
    with pytest.raises(TypeError, match="model"):
        tsf.design_local("model", alpha=0.006, phi=28.5, mu=0.83, xbar=EX.xbar, zeta=EX.zeta)
    with pytest.raises(TypeError, match="derivative_gain"):
        tsf.design_local(EX.model, alpha=0.006, phi=28.5, mu=0.83, xbar=EX.xbar, zeta=EX.zeta,
                         derivative_gain="yes")


def test_public_docstrings_document_every_argument():
    from tsfuzzy import certificates, doa, lmis, simulation

    fns = [local.design_local, certificates.evaluate_local_blocks,
           certificates.gain_form_margins, local.check_local_inputs, lmis.local_blocks,
           simulation.solve_hdot, simulation.closed_loop, simulation.simulate,
           simulation.loop_matrix, doa.level_set, doa.area_convergence, checks.audit,
           doa.lyapunov_values, checks.lyapunov_derivative]
    for fn in fns:
        doc = inspect.getdoc(fn)
        assert doc and "Returns" in doc, fn.__name__
        for name in inspect.signature(fn).parameters:
            if name.startswith("**"):
                continue
            assert (f"{name} :" in doc or f", {name}" in doc or f"{name}," in doc
                    or f"**{name}" in doc), (fn.__name__, name)


def test_scaled_corners_let_clarabel_end_optimal(design_l, design_nol):
    # the congruence diag(I, 1/sqrt(|corner|)) on omega1/Q/X changes no condition (the
    # certificate re-evaluates the unscaled blocks) but lets Clarabel reach its default
    # accuracy on the paper's example
    assert design_l.status == "optimal" and design_nol.status == "optimal"
    assert design_l.options.settings == (("max_step_fraction", 0.95),)
