"""Tests of :mod:`tsfuzzy.designs`: the LMI designs and their certificates.

* The paper's numerical example (section 3.1.1, alpha = 0.04, |hdot_i| <= 1): the
  quadratic PDC is feasible at (a, b) = (0, 1) and not at (0, 1.5); on a small grid the
  regions nest, quadratic => null-sum => Theorem 2 without L => Theorem 2 (eq. theo_suff).
* Every feasible design is certified twice, by :func:`tsfuzzy.check_decrease` and by an
  independent check written here: ``A_cl' P(h) + P(h) A_cl + P(hdot) < 0`` and
  ``P(h) > 0`` with ``A_cl = A(h) + B(h) [K(h) + L(hdot)]`` (eqs. lyap_fuzzy and
  der_lyap_fuzzy_new_cl), and ``Design.margin`` is recomputed from the LMI blocks.
* The fields of :class:`tsfuzzy.Design`, the control law ``u = [K(h) + L(hdot)] x``
  (eq. newPDC), asymmetric derivative bounds, a larger (r=3, n=3, m=2) model, re-solving
  a cached problem, and solver failures (which must come back as a Design, not raise).
"""

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

import tsfuzzy as tsf
from tsfuzzy.paper import examples

ALPHA = 0.04
PHI = 1.0
A_GRID = (0.0, 5.0, 10.0)
B_GRID = (1.0, 1.25, 1.5, 1.75, 2.0)
GRID = list(itertools.product(A_GRID, B_GRID))
METHODS = ("quadratic", "nullsum", "global-noL", "global")

EXPECTED_VARIABLES = {
    "quadratic": {"X", "M"},
    "nullsum": {"T", "R", "S", "Y"},
    "global-noL": {"T", "R", "S"},
    "global": {"T", "R", "S", "U"},
}


def design(method: str, model: tsf.TSModel, **kw) -> tsf.Design:
    if method == "quadratic":
        return tsf.design_quadratic(model, **kw)
    if method == "nullsum":
        return tsf.design_flf_nullsum(model, alpha=ALPHA, phi=PHI, **kw)
    return tsf.design_global(model, alpha=ALPHA, phi=PHI, derivative_gain=(method == "global"), **kw)


@pytest.fixture(scope="module")
def grid_designs():
    """Every method at every grid point of the paper's example."""
    out = {}
    for a, b in GRID:
        model = examples.stabilization_example(a, b)
        for method in METHODS:
            out[(a, b, method)] = design(method, model)
    return out


def feasible_designs(grid_designs, method):
    found = [d for (a, b, m), d in grid_designs.items() if m == method and d.feasible]
    assert found, f"no feasible {method} design on the grid"
    return found


# -- an independent decrease check ---------------------------------------------------------

def recomputed_margin(d: tsf.Design, phi=None) -> float:
    blocks = tsf.evaluate_blocks(d.method, d.model, d.variables, alpha=d.alpha,
                                 vertices=d.vertices, phi=phi)
    return max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)


# -- the paper's example ----------------------------------------------------------------------

def test_quadratic_feasible_at_a0_b1():
    d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    assert d.feasible, d.message


def test_quadratic_infeasible_at_a0_b1_5():
    d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.5))
    assert not d.feasible


# The documented examples of every module (design_quadratic: "(a, b) = (0, 1) is
# feasible", ...) are claims about the package's results: tests/test_docstrings.py runs them.


@pytest.mark.parametrize("a,b", GRID)
def test_feasibility_regions_nest(grid_designs, a, b):
    # quadratic => null-sum => Theorem 2 without L => Theorem 2.
    for m1, m2 in itertools.pairwise(METHODS):
        if grid_designs[(a, b, m1)].feasible:
            assert grid_designs[(a, b, m2)].feasible, \
                f"{m1} feasible but {m2} not at (a, b) = ({a}, {b})"


@pytest.mark.parametrize("a,b", GRID)
def test_bounded_objectives_are_ordered(grid_designs, a, b):
    # Same normalisation (|entries| <= 1, minimise t): a null-sum solution satisfies the
    # Theorem-2 blocks without L (T(hdot) <= sum_k phi_k (T_k + Y) on D_p), and U = 0 is
    # admissible for Theorem 2, so t*(global) <= t*(global-noL) <= t*(nullsum).
    t = {m: grid_designs[(a, b, m)].objective for m in ("nullsum", "global-noL", "global")}
    assert t["global"] <= t["global-noL"] + 1e-7
    assert t["global-noL"] <= t["nullsum"] + 1e-7


@pytest.mark.parametrize("a,b", [(0.0, 1.25), (5.0, 1.5), (10.0, 1.5)])
def test_smaller_derivative_bounds_are_easier(a, b):
    # D_p(phi) grows with phi and M_ijl is affine in the vertex, so t* is monotone in phi.
    model = examples.stabilization_example(a, b)
    t = [tsf.design_global(model, alpha=ALPHA, phi=phi).objective for phi in (0.0, 0.5, 1.0, 2.0)]
    assert all(t1 <= t2 + 1e-7 for t1, t2 in itertools.pairwise(t)), t


def test_zero_derivative_bound():
    # phi = 0: the polytope is the single point hdot = 0 (the all-zero vertex).
    model = examples.stabilization_example(0.0, 1.0)
    for d in (tsf.design_global(model, alpha=ALPHA, phi=0.0),
              tsf.design_global(model, alpha=ALPHA, phi=0.0, derivative_gain=False),
              tsf.design_flf_nullsum(model, alpha=ALPHA, phi=0.0)):
        assert_allclose(d.vertices, [[0.0, 0.0]])
        assert d.feasible, d.message
        assert tsf.check_decrease(d).ok


def test_new_law_enlarges_the_region_on_the_grid(grid_designs):
    # The paper: the proposed method includes, and here strictly surpasses, the others.
    region = {m: {(a, b) for (a, b) in GRID if grid_designs[(a, b, m)].feasible}
              for m in METHODS}
    assert region["nullsum"] <= region["global"]
    assert region["global"] - region["nullsum"], "Theorem 2 should add points to the region"
    assert region["quadratic"] < region["nullsum"]


# -- certificates -------------------------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_margin_matches_recomputed_blocks(grid_designs, method):
    phi = np.full(2, PHI) if method == "nullsum" else None
    for d in feasible_designs(grid_designs, method):
        margin = recomputed_margin(d, phi=phi)
        assert d.margin < 0
        assert_allclose(d.margin, margin, rtol=1e-9, atol=1e-12)
        assert_allclose(max(d.block_margins.values()), d.margin, rtol=0, atol=0)


@pytest.mark.parametrize("method", METHODS)
def test_block_margins_cover_every_block(grid_designs, method):
    d = grid_designs[(0.0, 1.0, method)]
    phi = np.full(2, PHI) if method == "nullsum" else None
    blocks = tsf.evaluate_blocks(d.method, d.model, d.variables, alpha=d.alpha,
                                 vertices=d.vertices, phi=phi)
    assert set(d.block_margins) == {label for label, _ in blocks}
    for label, G in blocks:
        assert_allclose(d.block_margins[label], np.linalg.eigvalsh(G).max(), atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_design_reports_without_raising(method):
    d = design(method, examples.stabilization_example(0.0, 2.0))
    assert isinstance(d, tsf.Design)
    assert d.feasible is False
    assert isinstance(d.message, str) and d.message
    assert not (d.margin < -1e-9)  # nan or not negative enough


# -- the fields of a design ---------------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_design_fields(grid_designs, method):
    d = grid_designs[(0.0, 1.0, method)]
    r, n, m = 2, 2, 1
    assert d.method == method
    assert d.feasible is True
    assert d.K.shape == (r, m, n) and d.L.shape == (r, m, n) and d.P.shape == (r, n, n)
    if method != "global":
        assert np.all(d.L == 0)
    else:
        assert np.any(d.L != 0)
    assert_allclose(d.P, np.transpose(d.P, (0, 2, 1)), atol=1e-12)
    assert isinstance(d.status, str) and d.status
    assert isinstance(d.solve_time, float) and isinstance(d.wall_time, float)
    assert d.wall_time >= 0 and np.isfinite(d.wall_time)
    assert isinstance(d.objective, float) and d.objective < 0
    assert isinstance(d.variables, dict)
    assert set(d.variables) == EXPECTED_VARIABLES[method]
    assert d.message == ""
    assert d.model.r == r
    if method == "quadratic":
        assert d.alpha is None
        assert_allclose(d.P[0], d.P[1])
    else:
        assert d.alpha == ALPHA
        assert_allclose(d.vertices, tsf.derivative_vertices(-PHI, PHI, r=2))


@pytest.mark.parametrize("method", METHODS)
def test_gains_are_recovered_from_variables(grid_designs, method):
    # Theorem 1's change of variables: T = R' P R, S = K R, U = L R (or X = P^-1, M = K X).
    d = grid_designs[(0.0, 1.0, method)]
    V = d.variables
    if method == "quadratic":
        assert V["X"].shape == (2, 2) and V["M"].shape == (2, 1, 2)
        for j in range(2):
            assert_allclose(d.K[j] @ V["X"], V["M"][j], atol=1e-10)
            assert_allclose(d.P[j] @ V["X"], np.eye(2), atol=1e-8)
        return
    R = V["R"]
    assert R.shape == (2, 2) and V["T"].shape == (2, 2, 2) and V["S"].shape == (2, 1, 2)
    for k in range(2):
        assert_allclose(d.K[k] @ R, V["S"][k], atol=1e-10)
        assert_allclose(R.T @ d.P[k] @ R, V["T"][k], atol=1e-10)
        if method == "global":
            assert_allclose(d.L[k] @ R, V["U"][k], atol=1e-10)


@pytest.mark.parametrize("method", METHODS)
def test_control_law(grid_designs, method):
    d = grid_designs[(0.0, 1.0, method)]
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = rng.standard_normal(2)
        h = rng.dirichlet(np.ones(2))
        hdot = d.vertices[0] if d.vertices is not None else np.array([0.3, -0.3])
        K_h = h[0] * d.K[0] + h[1] * d.K[1]
        L_hd = hdot[0] * d.L[0] + hdot[1] * d.L[1]
        u = d.control(x, hdot, h=h)
        assert u.shape == (1,)
        assert_allclose(u, (K_h + L_hd) @ x, atol=1e-12)
        assert_allclose(u, (d.K_of(h) + d.L_of(hdot)) @ x, atol=1e-12)


def test_control_without_membership_and_without_h_raises(grid_designs):
    d = grid_designs[(0.0, 1.0, "global")]
    with pytest.raises(ValueError, match="membership"):
        d.control(np.array([0.1, 0.2]), np.array([0.5, -0.5]))


def test_control_checks_shapes(grid_designs):
    d = grid_designs[(0.0, 1.0, "global")]
    with pytest.raises(ValueError, match="hdot"):
        d.control(np.array([0.1, 0.2]), np.array([0.5, -0.5, 0.0]), h=[0.5, 0.5])
    with pytest.raises(ValueError, match=r"\bx\b"):
        d.control(np.array([0.1, 0.2, 0.3]), np.array([0.5, -0.5]), h=[0.5, 0.5])


def test_control_uses_model_memberships():
    base = examples.stabilization_example(0.0, 1.0)

    def membership(x):
        s = np.tanh(x[0])
        return np.array([(1 + s) / 2, (1 - s) / 2])

    model = tsf.TSModel(base.A, base.B, membership=membership)
    d = tsf.design_global(model, alpha=ALPHA, phi=PHI)
    assert d.feasible
    x, hdot = np.array([0.4, -1.2]), np.array([-0.7, 0.7])
    assert_allclose(d.control(x, hdot), d.control(x, hdot, h=membership(x)), atol=1e-12)


def test_derivative_gain_changes_the_control(grid_designs):
    # With L != 0 the control depends on hdot (eq. newPDC); without it, it does not.
    x, h = np.array([1.0, -0.5]), np.array([0.3, 0.7])
    g = grid_designs[(0.0, 1.0, "global")]
    assert not np.allclose(g.control(x, [1.0, -1.0], h=h), g.control(x, [-1.0, 1.0], h=h))
    q = grid_designs[(0.0, 1.0, "global-noL")]
    assert_allclose(q.control(x, [1.0, -1.0], h=h), q.control(x, [-1.0, 1.0], h=h))


# -- asymmetric bounds ---------------------------------------------------------------------------

def test_asymmetric_bounds(own_decrease_check):
    model = examples.stabilization_example(5.0, 1.25)
    lower, upper = [-1.0, -0.5], [0.5, 1.0]
    d = tsf.design_global(model, alpha=ALPHA, lower=lower, upper=upper)
    assert isinstance(d, tsf.Design) and d.method == "global"
    assert_allclose(d.vertices, tsf.derivative_vertices(lower, upper))
    assert_allclose(d.vertices, [[-1.0, 1.0], [0.5, -0.5]])
    if d.feasible:
        assert tsf.check_decrease(d).ok
        worst, min_p = own_decrease_check(d)
        assert worst < 0 and min_p > 0


def test_symmetric_bounds_equal_lower_upper_form():
    model = examples.stabilization_example(5.0, 1.25)
    d1 = tsf.design_global(model, alpha=ALPHA, phi=0.8)
    d2 = tsf.design_global(model, alpha=ALPHA, lower=-0.8, upper=0.8)
    assert_allclose(d1.vertices, d2.vertices)
    assert d1.feasible == d2.feasible
    assert_allclose(d1.objective, d2.objective, rtol=1e-6, atol=1e-9)


# -- a larger model ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def model_r3():
    rng = np.random.default_rng(42)
    n, m, r = 3, 2, 3
    A = np.stack([-np.eye(n) + 0.5 * rng.standard_normal((n, n)) for _ in range(r)])
    B = rng.standard_normal((r, n, m))
    return tsf.TSModel(A, B)


@pytest.mark.parametrize("method", METHODS)
def test_three_rule_model_runs_through_every_design(model_r3, method, own_decrease_check):
    r, n, m = 3, 3, 2
    d = design(method, model_r3)
    assert isinstance(d, tsf.Design) and d.method == method
    assert d.K.shape == (r, m, n) and d.L.shape == (r, m, n) and d.P.shape == (r, n, n)
    p = tsf.symmetric_vertex_count(r)
    expected_blocks = {
        "quadratic": 1 + r * (r + 1) // 2,
        "nullsum": 2 * r + r * (r + 1) // 2,
        "global-noL": r + p * r * (r + 1) // 2,
        "global": r + p * r * (r + 1) // 2,
    }[method]
    assert len(d.block_margins) == expected_blocks
    assert set(d.variables) == EXPECTED_VARIABLES[method]
    if d.feasible:
        assert tsf.check_decrease(d, n_samples=50).ok
        worst, min_p = own_decrease_check(d, n_samples=30)
        assert worst < 0 and min_p > 0
    else:
        assert d.message


# -- re-solving a compiled problem ---------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_resolve_matches_fresh_build(method):
    p1 = examples.stabilization_example(0.0, 1.0)
    p2 = examples.stabilization_example(5.0, 1.25)
    tsf.clear_problem_cache()
    design(method, p1)
    reused = design(method, p2)  # same structure: the compiled problem is re-solved
    tsf.clear_problem_cache()
    fresh = design(method, p2)
    assert reused.feasible == fresh.feasible
    assert_allclose(reused.objective, fresh.objective, rtol=1e-6, atol=1e-6)
    if fresh.feasible:
        assert_allclose(reused.K, fresh.K, rtol=1e-4, atol=1e-4 * np.abs(fresh.K).max())
        assert_allclose(reused.margin, fresh.margin, rtol=1e-4, atol=1e-9)


def test_resolve_with_new_alpha_and_phi_uses_new_values():
    # alpha and phi are parameters of the compiled problem: a second call with other
    # values must not return the first call's answer.
    model = examples.stabilization_example(10.0, 1.5)
    tsf.clear_problem_cache()
    first = tsf.design_flf_nullsum(model, alpha=ALPHA, phi=1.0)
    second = tsf.design_flf_nullsum(model, alpha=ALPHA, phi=0.05)
    tsf.clear_problem_cache()
    fresh = tsf.design_flf_nullsum(model, alpha=ALPHA, phi=0.05)
    assert second.feasible == fresh.feasible
    assert_allclose(second.objective, fresh.objective, rtol=1e-6, atol=1e-6)
    assert not np.isclose(first.objective, second.objective, rtol=1e-3)


def test_problem_cache_info_counts_compilations_and_reuses():
    p1 = examples.stabilization_example(0.0, 1.0)
    p2 = examples.stabilization_example(5.0, 1.25)
    tsf.clear_problem_cache()
    assert tsf.problem_cache_info()[:3] == (0, 0, 0)
    tsf.design_global(p1, alpha=ALPHA, phi=PHI)
    tsf.design_global(p2, alpha=ALPHA, phi=PHI)  # same structure
    tsf.design_global(p2, alpha=ALPHA, phi=0.5)  # other vertex values, same zeros: same structure
    tsf.design_global(p2, alpha=ALPHA, phi=0.0)  # a vertex at 0: another structure
    tsf.design_quadratic(p1)
    info = tsf.problem_cache_info()
    assert (info.hits, info.misses, info.size) == (2, 3, 3)
    tsf.clear_problem_cache()
    assert tsf.problem_cache_info()[:3] == (0, 0, 0)


# -- solver failures ---------------------------------------------------------------------------

@pytest.mark.parametrize("max_iter", [0, 1])
@pytest.mark.parametrize("method", ["quadratic", "global"])
def test_iteration_limit_returns_infeasible_design(method, max_iter):
    d = design(method, examples.stabilization_example(0.0, 1.0),
               solver_options={"max_iter": max_iter})
    assert isinstance(d, tsf.Design)
    assert d.feasible is False
    assert d.message


@pytest.mark.parametrize("method", METHODS)
def test_solver_exception_becomes_solver_error(method, broken_solver):
    # a solver that raises: the design must not let the exception through
    d = design(method, examples.stabilization_example(0.0, 1.0))
    assert isinstance(d, tsf.Design)
    assert d.feasible is False
    assert d.status == "solver_error"
    assert "solver" in d.message
    assert np.isnan(d.margin) and np.isnan(d.objective) and np.isnan(d.solve_time)
    assert np.isnan(d.K).all()
    with pytest.raises(ValueError):
        tsf.check_decrease(d)


def test_solver_error_does_not_poison_the_cache(monkeypatch):
    from tsfuzzy._solve import fast_path

    def crash(*args, **kwargs):
        raise RuntimeError("the solver crashed")

    model = examples.stabilization_example(0.0, 1.0)
    with monkeypatch.context() as m:
        m.setattr(fast_path, "run_clarabel", crash)
        bad = tsf.design_global(model, alpha=ALPHA, phi=PHI)
    assert bad.status == "solver_error" and bad.verdict == "undecided"
    good = tsf.design_global(model, alpha=ALPHA, phi=PHI)
    assert good.feasible, good.message


@pytest.mark.parametrize("options, match", [
    ({"max_itr": 50}, r"\['max_itr'\] unknown to CLARABEL; it accepts \[.*'max_iter'"),
    ({"warm_start": True}, "warm_start"),
    ({"max_iter": "many"}, "refused by CLARABEL"),
    ({"path": "fastest"}, "path"),
    ({"path": "direct", "early_stop": 0.5, "tol_gap_abs": 1e-9, "typo": 1}, "typo"),
    ({"early_stop": 0.1, "path": "cvxpy"}, "early_stop"),
])
def test_bad_solver_options_raise_before_any_solve(options, match, broken_solver):
    # a typo is bad input, never a "solver_error" point drawn as infeasible
    model = examples.stabilization_example(0.0, 1.0)
    for call in (lambda: tsf.design_global(model, alpha=ALPHA, phi=PHI, solver_options=options),
                 lambda: tsf.design_quadratic(model, solver_options=options)):
        with pytest.raises(ValueError, match=match):
            call()


@pytest.mark.parametrize("options, match", [
    ({"max_itr": 50}, r"unknown to SCS; it accepts \[.*'max_iters'"),
    ({"linear_solver": "bogus"}, "refused by SCS"),
    ({"path": "fast"}, "calls Clarabel"),
    ({"early_stop": 0.1}, "early_stop"),
])
def test_bad_scs_options_raise(options, match):
    with pytest.raises(ValueError, match=match):
        tsf.design_quadratic(FAMILY(0.0, 1.0), solver="SCS", solver_options=options)


def test_every_design_records_its_options_and_path():
    model = examples.stabilization_example(0.0, 1.0)
    d = tsf.design_global(model, alpha=ALPHA, phi=PHI)
    assert (d.path, d.fallback) == ("fast", "")
    assert d.options.solver == "CLARABEL" and d.options.path == "auto"
    for path in ("cvxpy", "fast", "direct"):
        d = tsf.design_global(model, alpha=ALPHA, phi=PHI, solver_options={"path": path})
        assert d.path == path and d.options.path == path and d.verdict == "feasible"
    d = tsf.design_quadratic(model, solver="SCS")
    assert d.path == "cvxpy" and dict(d.options.settings)["linear_solver"] == "qdldl"
    ex = examples.doa_example()
    loc = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar, zeta=ex.zeta)
    assert loc.path == "direct" and loc.options.objective == "logdet"
    loc = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar,
                           zeta=ex.zeta, solver_options={"path": "cvxpy"})
    assert loc.path == "cvxpy" and loc.feasible
    loc = tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar,
                           zeta=ex.zeta, solver="SCS")
    assert loc.path == "cvxpy"


FAMILY = examples.stabilization_example


# -- solver=: a second solver through the same pipeline ------------------------------------------------------------------------------

@pytest.mark.parametrize("method", tsf.methods.REGION_METHODS)
def test_scs_agrees_with_clarabel_far_from_frontier(method):
    """Clarabel certifies both points; whatever SCS's numbers certify (SCS's inaccurate
    answers may also stay undecided) is Clarabel's verdict. SCS runs QDLDL by default,
    so its answer is the same on every CPU."""
    for a, b, expected in ((0.0, 1.0, "feasible"), (10.0, 2.0, "infeasible")):
        model = FAMILY(a, b)
        d = tsf.designs.design_method(method, model, alpha=0.04, phi=1.0, solver="SCS")
        ref = tsf.designs.design_method(method, model, alpha=0.04, phi=1.0)
        assert ref.verdict == expected, (method, a, b, ref.message)
        assert d.verdict in (expected, "undecided"), (method, a, b, d.message)
        assert d.method == method
        if d.feasible:
            assert tsf.check_decrease(d).ok
            blocks = tsf.evaluate_blocks(method, model, d.variables, alpha=0.04,
                                         vertices=d.vertices, phi=np.ones(2))
            np.testing.assert_allclose(
                max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks), d.margin)


def test_solver_clarabel_by_name_matches_the_default():
    model = FAMILY(5.0, 1.3)
    d = tsf.design_global(model, alpha=0.04, phi=1.0, solver="clarabel", solver_options={})
    ref = tsf.design_global(model, alpha=0.04, phi=1.0)
    assert d.feasible and ref.feasible
    assert d.objective == pytest.approx(ref.objective, abs=1e-6)


@pytest.mark.parametrize("args, kwargs, exc, match", [
    (("bogus",), {}, ValueError, "method"),
    (("global",), {"alpha": None}, ValueError, "alpha"),
    (("global",), {"phi": None}, ValueError, "phi"),
    (("global",), {"alpha": -1.0}, ValueError, "alpha"),
    (("global",), {"solver": "NOPE"}, ValueError, "solver"),
    (("global",), {"solver": 3}, TypeError, "solver"),
    (("global",), {"solver_options": 3}, TypeError, "solver_options"),
])
def test_design_method_rejects_bad_input(args, kwargs, exc, match):
    full = {"alpha": 0.04, "phi": 1.0}
    full.update(kwargs)
    with pytest.raises(exc, match=match):
        tsf.designs.design_method(*args, FAMILY(0.0, 1.0), **full)


def test_design_method_needs_alpha_and_phi_as_design_global_does():
    with pytest.raises(ValueError, match="alpha is required"):
        tsf.designs.design_method("global", FAMILY(0.0, 1.0), phi=1.0)
    with pytest.raises(ValueError, match="phi is required"):
        tsf.designs.design_method("nullsum", FAMILY(0.0, 1.0), alpha=0.04)
    assert tsf.designs.design_method("quadratic", FAMILY(0.0, 1.0)).feasible


def test_design_method_rejects_non_models():
    with pytest.raises(TypeError, match="model"):
        tsf.designs.design_method("quadratic", "model", solver="SCS")


def test_other_solver_does_not_depend_on_earlier_calls():
    # cvxpy warm-starts SCS from the last "optimal" solve of the same compiled problem
    # unless told not to; the answer must not depend on the order of the calls
    model, opts = FAMILY(10.0, 1.5), {"max_iters": 40}
    first = tsf.design_quadratic(model, solver="SCS", solver_options=dict(opts))
    other = tsf.design_quadratic(FAMILY(0.0, 1.0), solver="SCS")
    assert other.status == "optimal"
    again = tsf.design_quadratic(model, solver="SCS", solver_options=dict(opts))
    # the solver's answer, bit for bit (a warm start would change it); the margins are
    # computed from it by the blocks at the first designs and by the coefficient map of
    # the structure from the third, which differ in the last bit
    assert first.objective == again.objective
    for name, value in first.variables.items():
        np.testing.assert_array_equal(value, again.variables[name])


# -- Theorem 2 at the corners of the box (derivative_set="box") --------------------------------

@pytest.mark.parametrize("gain", [True, False])
def test_box_design_poses_theorem_2_at_the_corners(gain, own_decrease_check):
    model = examples.stabilization_example(8.0, 1.2)
    d = tsf.design_global(model, alpha=ALPHA, phi=PHI, derivative_gain=gain, derivative_set="box")
    assert d.method == ("global" if gain else "global-noL")
    assert_allclose(d.vertices, tsf.polytope.box_vertices(-PHI, PHI, r=2))
    assert len(d.block_margins) == 2 + 4 * 3  # r + 2^r r (r + 1) / 2
    assert d.verdict == "feasible", d.message
    assert recomputed_margin(d) == pytest.approx(d.margin, abs=1e-9)
    assert tsf.check_decrease(d).ok  # at the corners too
    worst, min_p = own_decrease_check(d)
    assert worst < 0 and min_p > 0


@pytest.mark.parametrize("a,b", [(0.0, 1.1), (4.0, 1.3), (10.0, 1.5)])
def test_box_is_more_conservative_than_the_polytope(a, b):
    # chapter 4: on the paper's example the box frontier is 0.2-0.4 below the polytope's;
    # at these points Theorem 2 on D_p is feasible and on the box certified infeasible
    model = examples.stabilization_example(a, b)
    for gain in (True, False):
        poly = tsf.design_global(model, alpha=ALPHA, phi=PHI, derivative_gain=gain)
        box = tsf.design_global(model, alpha=ALPHA, phi=PHI, derivative_gain=gain,
                                derivative_set="box")
        assert poly.verdict == "feasible", (a, b, gain)
        assert box.verdict == "infeasible", (a, b, gain)


@pytest.mark.parametrize("phi", [0.1, 0.5])
def test_a_box_solution_solves_theorem_2(model_r3, phi):
    # D_p lies in the box: each polytope block is a convex combination of corner blocks,
    # so the corners' solution satisfies Theorem 2 on D_p with at least its margin (for
    # r = 3 no vertex of D_p is a corner)
    box = tsf.design_global(model_r3, alpha=ALPHA, phi=phi, derivative_set="box")
    assert box.verdict == "feasible", box.message
    vertices = tsf.derivative_vertices(-phi, phi, r=3)
    assert not (np.abs(vertices) == phi).all(axis=1).any()
    blocks = tsf.evaluate_blocks("global", model_r3, box.variables, alpha=ALPHA,
                                 vertices=vertices)
    margin = max(np.linalg.eigvalsh(0.5 * (G + G.T)).max() for _, G in blocks)
    assert margin <= box.margin + 1e-12
    assert tsf.design_global(model_r3, alpha=ALPHA, phi=phi).verdict == "feasible"


def test_box_design_default_is_the_polytope():
    model = examples.stabilization_example(5.0, 1.25)
    d0 = tsf.design_global(model, alpha=ALPHA, phi=PHI)
    d1 = tsf.design_global(model, alpha=ALPHA, phi=PHI, derivative_set="polytope")
    assert_allclose(d0.vertices, tsf.derivative_vertices(-PHI, PHI, r=2))
    assert_allclose(d1.vertices, d0.vertices)
    assert d0.verdict == d1.verdict and d0.margin == pytest.approx(d1.margin, abs=1e-9)


def test_box_design_with_asymmetric_bounds():
    model = examples.stabilization_example(5.0, 1.1)
    d = tsf.design_global(model, alpha=ALPHA, lower=[-1.0, -0.5], upper=[0.5, 1.0],
                          derivative_set="box")
    assert_allclose(d.vertices, [[-1.0, -0.5], [-1.0, 1.0], [0.5, -0.5], [0.5, 1.0]])
    assert d.verdict in ("feasible", "infeasible")


@pytest.mark.parametrize("value", ["Box", "corners", None, 1, ("box",)])
def test_box_design_rejects_an_unknown_derivative_set(value):
    with pytest.raises(ValueError, match="derivative_set must be one of"):
        tsf.design_global(FAMILY(0.0, 1.0), alpha=ALPHA, phi=PHI, derivative_set=value)


def test_box_design_still_refuses_an_empty_polytope():
    with pytest.raises(ValueError, match="empty"):
        tsf.design_global(FAMILY(0.0, 1.0), alpha=ALPHA, lower=[0.5, 0.5], upper=[1.0, 1.0],
                          derivative_set="box")
