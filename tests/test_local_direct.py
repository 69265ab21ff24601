"""Theorem 3 assembled directly for Clarabel (tsfuzzy._solve.logdet): one compiled
problem per structure, the same answers as cvxpy's compilation, the four-rule models."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _coefficients, _solve, certificates, methods
from tsfuzzy._coefficients import Coefficients
from tsfuzzy._solve.logdet import LogDet
from tsfuzzy.paper import examples
from tsfuzzy.polytope import derivative_vertices

EX = examples.doa_example()
WITH_L = {"alpha": 0.006, "phi": 28.5, "mu": 0.83}


def _data(model, alpha, phi, mu, xbar, zeta, q_form="statement", x_corner="(1-mu)^2"):
    phi = np.broadcast_to(np.asarray(phi, dtype=float), (model.r,)).copy()
    mu = None if mu is None else np.broadcast_to(np.asarray(mu, dtype=float),
                                                 (model.r,)).copy()
    return dict(methods.model_data(model, alpha), phi=phi, mu=mu, xbar=np.asarray(xbar),
                zeta=[np.asarray(z, dtype=float) for z in zeta],
                vertices=derivative_vertices(-phi, phi), q_form=q_form, x_corner=x_corner)


def _logdet(method, model, data):
    form = _solve.Formulation(methods.get(method), model.r, model.n, model.m, data, (),
                              (), objective="logdet", eps=1e-6,
                              scale_corners=("omega1", "Q", "X"))
    return LogDet(form, form.method.variables(model.r, model.n, model.m))


def _random_model(rng, r, n, m):
    A = rng.normal(size=(r, n, n))
    B = rng.normal(size=(r, n, m))
    return tsf.TSModel(A, B)


# -- the assembly is the blocks of tsfuzzy.lmis ------------------------------------------

@pytest.mark.parametrize("method", ["local", "local-noL"])
@pytest.mark.parametrize("q_form,x_corner", [("statement", "(1-mu)^2"),
                                             ("no-mu", "1-mu^2"), ("pdc", "(1-mu)^2")])
@pytest.mark.parametrize("r,n,m", [(2, 2, 1), (3, 3, 2), (4, 2, 1)])
def test_assembly_equals_the_block_functions(method, q_form, x_corner, r, n, m):
    rng = np.random.default_rng(r * 100 + n * 10 + m)
    model = _random_model(rng, r, n, m)
    zeta = [rng.normal(size=(1 + v % 3, n)) for v in range(r)]  # unequal row counts
    mu = None if method == "local-noL" else rng.uniform(0.2, 0.9, r)
    data = _data(model, 0.3, rng.uniform(0.5, 2.0, r), mu, rng.uniform(0.5, 2.0, n),
                 zeta, q_form, x_corner)
    ld = _logdet(method, model, data)
    H, h0, sizes, families = ld.rows(data)
    exact = Coefficients.of_method(ld.form.method, data, r, n, m)
    assert sizes == exact.sizes
    np.testing.assert_allclose(H.toarray(), np.asarray(exact.H), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(h0, exact.h0, rtol=1e-13, atol=1e-13)
    expected = [fam for fam, blocks in ld.form.method.blocks(
        _coefficients.affine_variables(ld.specs), data,
        _coefficients.affine_bmat).items() for _ in blocks]
    assert families == expected
    ld.check(data, H, h0, sizes)  # the check at a random point passes
    with pytest.raises(RuntimeError, match="differs"):
        ld.check(data, H, h0 + 1e-3, sizes)


def test_corner_scaling_is_the_congruence_of_the_cvxpy_path():
    data = _data(EX.model, xbar=EX.xbar, zeta=EX.zeta, **WITH_L)
    ld = _logdet("local", EX.model, data)
    _, b, _ = ld.assemble(data)
    D = _solve.formulation.congruences(ld.form, ld.specs)
    _, _, sizes, families = ld.rows(data)
    # the corners of omega1, Q and X are -1 after scaling (b = -svec(D G0 D))
    ends = np.cumsum([s * (s + 1) // 2 for s in sizes]) - 1
    scaled = np.array([f in ("omega1", "Q", "X") for f in families])
    np.testing.assert_allclose(b[ends[scaled]], 1.0, rtol=1e-14)
    assert sum(len(v) for v in D.values()) == int(scaled.sum())


# -- one compiled problem per structure --------------------------------------------------

def test_a_second_design_of_the_same_structure_does_not_recompile():
    tsf.clear_problem_cache()
    first = tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta, **WITH_L)
    info = tsf.problem_cache_info()
    assert (info.hits, info.misses, info.size) == (0, 1, 1)
    other = tsf.design_local(EX.model, alpha=0.004, phi=20.0, mu=0.7, xbar=0.9 * EX.xbar,
                             zeta=[1.1 * z for z in EX.zeta])
    info = tsf.problem_cache_info()
    assert (info.hits, info.misses, info.size) == (1, 1, 1)
    assert first.path == other.path == "direct"
    assert first.feasible and other.feasible
    assert other.log_det_H != first.log_det_H  # solved at the new data
    # another structure (one row more in zeta[0], or another q_form) is compiled anew
    more = [np.vstack([EX.zeta[0], EX.zeta[0][:1]]), EX.zeta[1]]
    tsf.design_local(EX.model, xbar=EX.xbar, zeta=more, **WITH_L)
    tsf.design_local(EX.model, xbar=EX.xbar, zeta=EX.zeta, q_form="no-mu", **WITH_L)
    info = tsf.problem_cache_info()
    assert (info.hits, info.misses, info.size) == (1, 3, 3)


# -- the same answers as the uncached cvxpy path -----------------------------------------

@pytest.mark.parametrize("params", [
    dict(WITH_L),
    {"alpha": 0.016, "phi": 12.0, "mu": None, "derivative_gain": False},
    dict(WITH_L, q_form="no-mu"),
    dict(WITH_L, x_corner="1-mu^2"),
    {"alpha": 0.01, "phi": 20.0, "mu": 0.6},
])
def test_direct_and_cvxpy_paths_agree(params):
    # the cvxpy path at tight tolerances: at the flat optimum of q_form="no-mu" its H moves
    # by 4e-6 (relative) between Clarabel's default and tight tolerances, while the
    # direct path ends "optimal_inaccurate" at its own accuracy either way
    kw = dict(xbar=EX.xbar, zeta=EX.zeta, **params)
    direct = tsf.design_local(EX.model, **kw)
    cvx = tsf.design_local(EX.model, solver_options={
        "path": "cvxpy", "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
        **kw)
    assert (direct.path, cvx.path) == ("direct", "cvxpy")
    assert direct.verdict == cvx.verdict
    assert direct.log_det_H == pytest.approx(cvx.log_det_H, rel=1e-6, abs=1e-7)
    np.testing.assert_allclose(direct.H, cvx.H, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(direct.K, cvx.K, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(direct.L, cvx.L, rtol=1e-4, atol=1e-6)
    for fam in tsf.local.FAMILIES:
        assert (direct.family_margins[fam] <= direct.tol) == \
            (cvx.family_margins[fam] <= cvx.tol), fam


# -- four rules: the double well's sector model ------------------------------------------

@pytest.fixture(scope="module")
def well():
    return examples.double_well().sector


def test_four_rule_design_is_certified_and_re_solved(well):
    model = well.model
    data = _data(model, 0.1, 1.0, 0.6, well.xbar, well.zeta)
    ld = _logdet("local", model, data)
    H, h0, sizes, _ = ld.rows(data)
    exact = Coefficients.of_method(ld.form.method, data, model.r, model.n, model.m)
    assert len(sizes) == 1100 and sizes == exact.sizes
    np.testing.assert_allclose(H.toarray(), exact.H, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(h0, exact.h0, rtol=1e-13, atol=1e-13)

    tsf.clear_problem_cache()
    d = tsf.design_local(model, alpha=0.1, phi=1.0, mu=0.6, **well.local_inputs)
    assert d.feasible and d.path == "direct", d.message
    fams = certificates.evaluate_local_blocks(model, d.variables, d.alpha, d.phi, d.mu,
                                              d.xbar, d.zeta)
    assert sum(len(b) for b in fams.values()) == 1100
    for fam, blocks in fams.items():
        worst = max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)
        assert worst == pytest.approx(d.family_margins[fam], abs=1e-12)
    again = tsf.design_local(model, alpha=0.2, phi=1.5, mu=0.7, **well.local_inputs)
    assert tsf.problem_cache_info().hits == 1
    assert again.feasible and again.log_det_H > d.log_det_H


# -- why Clarabel stops with InsufficientProgress on the pendulum -------------------------

def test_pendulum_insufficient_progress_is_a_thin_infeasibility():
    sector = examples.inverted_pendulum().sector
    model, kw = sector.model, {"alpha": 0.1, "phi": 0.5}
    local = tsf.design_local(model, mu=0.6, **kw, **sector.local_inputs)
    assert local.verdict == "undecided" and local.status == "solver_error"
    # Theorem 2 at the same alpha and phi (Theorem 3's eq-theo-suff) has no solution
    glob = tsf.design_global(model, **kw)
    assert glob.verdict == "infeasible" and glob.infeasibility.certified
    # with a margin eps of 1e-4 Clarabel resolves the infeasibility; still undecided
    wide = tsf.design_local(model, mu=0.6, eps=1e-4, **kw, **sector.local_inputs)
    assert wide.status == "infeasible" and wide.verdict == "undecided"
    # on a smaller region (|x1| <= 60 degrees, where the input acts) it is feasible
    narrow = examples.inverted_pendulum(angle=np.radians(60.0)).sector
    d = tsf.design_local(narrow.model, mu=0.6, **kw, **narrow.local_inputs)
    assert d.feasible, d.message


@pytest.mark.parametrize("plant", ["inverted_pendulum", "double_well", "ball_and_beam"])
@pytest.mark.parametrize("derivative_gain", [True, False])
def test_the_non_strict_families_hold_as_stated(plant, derivative_gain):
    """Posed with the margin NONSTRICT_MARGIN, the non-strict families of Theorem 3
    (eq-omega1, eq-qii / eq-qij, eq-xiuq, eq-lyapqf) are certified <= 0 as the theorem
    states them, not only within the tolerance tol (issue 39)."""
    from tsfuzzy._solve.formulation import NONSTRICT_MARGIN

    assert 0 < NONSTRICT_MARGIN <= tsf.results.FAMILY_TOL
    sm = getattr(examples, plant)().sector
    kw = {"alpha": 0.05, "phi": 2.0, "mu": 0.8} if derivative_gain else \
        {"alpha": 0.05, "phi": 2.0}
    d = tsf.design_local(sm.model, derivative_gain=derivative_gain, **kw,
                         **sm.local_inputs)
    assert d.verdict == "feasible"
    assert all(m <= 0 for f, m in d.family_margins.items() if f != "theo_suff"), \
        d.family_margins
