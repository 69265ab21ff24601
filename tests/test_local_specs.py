"""Theorem 3 with the design specifications (tsfuzzy.specs on tsfuzzy.design_local).

The decay rate is checked on what it promises (``Vdot + 2 beta V <= 0`` on the estimate
``Omega*(1)`` with the returned ``P``, and along closed-loop trajectories on the TS
model); both paths to the solver pose the same blocks; impossible specifications are
never feasible; malformed ones raise naming the argument.
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _certify, _coefficients, _solve, search, specs
from tsfuzzy import methods as _methods
from tsfuzzy._coefficients import Coefficients
from tsfuzzy._solve.logdet import LogDet
from tsfuzzy.paper import examples
from tsfuzzy.polytope import derivative_vertices
from tsfuzzy.simulation import closed_loop_field, simulate

EX = examples.doa_example()
KW = {"alpha": 0.006, "phi": 28.5, "mu": 0.83, "xbar": EX.xbar, "zeta": EX.zeta}
BETA = 0.1


@pytest.fixture(scope="module")
def plain():
    return tsf.design_local(EX.model, **KW)


@pytest.fixture(scope="module")
def fast():
    return tsf.design_local(EX.model, decay_rate=BETA, **KW)


def _omega_states(design, resolution=61):
    """The grid nodes of Omega*(1) (the component of {V <= 1} that holds the origin)."""
    level = tsf.doa.level_set(EX.model, design.P, EX.xbar, resolution=resolution)
    X1, X2 = np.meshgrid(level.x1, level.x2)
    return np.column_stack([X1[level.mask], X2[level.mask]])


def _vdot_ratio(design, beta, X):
    """``(Vdot + 2 beta V) / V`` at states ``X`` on the TS closed loop (the algebraic
    loop solved), and the largest ``|hdot| / phi``."""
    worst, hmax = -np.inf, 0.0
    for x in X:
        if not np.any(x):
            continue
        xdot, hdot, _ = closed_loop_field(EX.model, design, x)
        h = EX.model.memberships(x)
        Ph = np.einsum("k,kij->ij", h, design.P)
        Pd = np.einsum("k,kij->ij", hdot, design.P)
        V = x @ Ph @ x
        worst = max(worst, (x @ Pd @ x + 2 * x @ Ph @ xdot + 2 * beta * V) / V)
        hmax = max(hmax, float(np.max(np.abs(hdot) / design.phi)))
    return worst, hmax


# -- the blocks -------------------------------------------------------------------------

def test_decay_rate_is_posed_in_theo_suff_and_certified(fast, plain):
    assert fast.feasible and fast.verdict == "feasible" and fast.specs.decay_rate == BETA
    assert fast.block_margins.keys() == plain.block_margins.keys()
    assert fast.family_margins["theo_suff"] < 0
    # the numpy re-evaluation of the wrapped method at the numbers: 2 beta T_i added
    method = specs.with_specs(_methods.get("local"), fast.specs)
    data = dict(_methods.model_data(EX.model, KW["alpha"]), phi=fast.phi, mu=fast.mu,
                xbar=EX.xbar, zeta=EX.zeta, vertices=fast.vertices, **fast.specs.data())
    wrapped = dict(method.blocks(fast.variables, data, np.block)["theo_suff"])
    base = dict(_methods.get("local").blocks(fast.variables, data, np.block)["theo_suff"])
    T = fast.variables["T"]
    Z = np.zeros((2, 2))
    np.testing.assert_allclose(wrapped["M[0,0,v0]"] - base["M[0,0,v0]"],
                               np.block([[2 * BETA * T[0], Z], [Z, Z]]), atol=1e-12)
    np.testing.assert_allclose(wrapped["M[0,1,v1]+M[1,0,v1]"] - base["M[0,1,v1]+M[1,0,v1]"],
                               np.block([[2 * BETA * (T[0] + T[1]), Z], [Z, Z]]),
                               atol=1e-12)
    tops = _certify.margins(_certify.evaluate(method, fast.variables, data, 2, 2, 1)
                            ["theo_suff"])
    assert max(tops.values()) < 0


@pytest.mark.parametrize("method", ["local", "local-noL"])
def test_assembly_with_specs_equals_the_block_functions(method):
    """The direct log det assembly of the wrapped method is its blocks, spec blocks
    included (the comparison of tests/test_local_direct.py)."""
    dg = method == "local"
    spec = specs.parse(EX.model, decay_rate=0.7, input_bound=(40.0, 0.01 * np.eye(2)),
                       output_bound=([[1.0, 0.0]], 1.5), gain_bound=30.0,
                       derivative_gain=dg)
    phi = np.full(2, 28.5)
    data = dict(_methods.model_data(EX.model, 0.006), phi=phi,
                mu=np.full(2, 0.83) if dg else None, xbar=EX.xbar, zeta=EX.zeta,
                vertices=derivative_vertices(-phi, phi), **spec.data())
    wrapped = specs.with_specs(_methods.get(method), spec)
    form = _solve.Formulation(wrapped, 2, 2, 1, data, (), (), objective="logdet",
                              eps=1e-6, scale_corners=("omega1", "Q", "X"))
    ld = LogDet(form, wrapped.variables(2, 2, 1))
    H, h0, sizes, families = ld.rows(data)
    assert set(families) <= set(tsf.local.FAMILIES)  # the spec blocks join theo_suff
    exact = Coefficients.of_method(wrapped, data, 2, 2, 1)
    np.testing.assert_allclose(H.toarray(), np.asarray(exact.H), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(h0, exact.h0, rtol=1e-13, atol=1e-13)
    labels = [str(lab) for lab, _ in wrapped.blocks(
        _coefficients.affine_variables(ld.specs), data,
        _coefficients.affine_bmat)["theo_suff"]]
    for word in ("init[0,1]", "input[1,0", "output[1]", "gain:R+R'>=2gI", "gain:K[1]",
                 "level:s>=1"):
        assert any(lab.startswith(word) for lab in labels), word
    assert ("input[1,0,v1]" in labels) == dg  # u at every derivative vertex with L
    assert ("gain:L[0]" in labels) == dg
    ld.check(data, H, h0, sizes)


@pytest.mark.parametrize("extra", [
    {"decay_rate": BETA},
    {"decay_rate": 0.05, "gain_bound": 60.0},
    {"decay_rate": 0.05, "input_bound": (30.0, specs.Hull([[0.5, 0.0]]))},
])
def test_direct_and_cvxpy_paths_agree(extra):
    direct = tsf.design_local(EX.model, **extra, **KW)
    cvx = tsf.design_local(EX.model, solver_options={"path": "cvxpy"}, **extra, **KW)
    assert (direct.path, cvx.path) == ("direct", "cvxpy")
    assert direct.verdict == cvx.verdict == "feasible"
    assert direct.block_margins.keys() == cvx.block_margins.keys()
    assert direct.log_det_H == pytest.approx(cvx.log_det_H, rel=1e-5, abs=1e-6)
    np.testing.assert_allclose(direct.H, cvx.H, rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(direct.K, cvx.K, rtol=1e-3, atol=1e-5)


def test_a_decay_sweep_reuses_one_compiled_problem():
    tsf.clear_problem_cache()
    for beta in (0.02, 0.05, 0.1):
        assert tsf.design_local(EX.model, decay_rate=beta, **KW).feasible
    info = tsf.problem_cache_info()
    assert (info.misses, info.hits) == (1, 2)


# -- the guarantees ----------------------------------------------------------------------

def test_certified_decay_rate_holds_on_the_estimate(fast, plain):
    """Vdot + 2 beta V < 0 on Omega*(1) of the returned P (grid nodes), with
    |hdot| <= phi there; the specification changes the design: its sampled decay on
    the estimate is faster than the plain design's."""
    X = _omega_states(fast)
    assert len(X) > 200
    worst, hmax = _vdot_ratio(fast, BETA, X)
    assert worst < 0 and hmax <= 1.0
    worst_plain, _ = _vdot_ratio(plain, BETA, _omega_states(plain))
    assert worst < worst_plain


def test_decay_rate_holds_along_closed_loop_trajectories(fast):
    level = tsf.doa.level_set(EX.model, fast.P, EX.xbar, resolution=101)
    edge = level.boundary[:: max(1, len(level.boundary) // 6)]
    t = np.linspace(0.0, 4.0, 401)
    for x_edge in edge:
        x0 = 0.95 * x_edge
        res = simulate(EX.model, fast, x0, (0.0, 4.0), t_eval=t, box=EX.xbar)
        assert res.success and not res.left_box
        assert np.abs(res.hdot).max() <= KW["phi"]
        V = tsf.doa.lyapunov_values(EX.model, fast.P, res.x)
        assert V[0] <= 1.0
        assert np.all(V <= V[0] * np.exp(-2 * BETA * res.t) * (1 + 1e-6) + 1e-12)


def test_input_bound_holds_on_the_level_set_inside_the_estimate():
    u_max, x0 = 20.0, np.array([0.5, 0.0])
    d = tsf.design_local(EX.model, input_bound=(u_max, specs.Hull([x0])), **KW)
    assert d.feasible
    rho = specs.level(d)
    assert rho <= 1.0  # the level set lies in Omega*(1), hence in the box
    assert tsf.doa.lyapunov_values(EX.model, d.P, x0[None])[0] <= rho * (1 + 1e-9)
    level = tsf.doa.level_set(EX.model, d.P, EX.xbar, resolution=121)
    X1, X2 = np.meshgrid(level.x1, level.x2)
    inside = (level.V <= rho) & level.mask
    X = np.column_stack([X1[inside], X2[inside]])
    assert len(X) > 50
    worst = max(float(np.abs(closed_loop_field(EX.model, d, x)[2]).max()) for x in X)
    assert worst <= u_max
    # the bound binds: half of it is not certified
    assert not tsf.design_local(EX.model, input_bound=(u_max / 2, specs.Hull([x0])),
                                **KW).feasible


def test_gain_bound_bounds_both_gains():
    d = tsf.design_local(EX.model, gain_bound=50.0, **KW)
    assert d.feasible
    assert max(np.linalg.norm(K, 2) for K in d.K) <= 50.0
    assert max(np.linalg.norm(L, 2) for L in d.L) <= 50.0
    g = float(d.variables["g"][0, 0])
    assert np.linalg.svd(d.variables["R"], compute_uv=False)[-1] >= g
    assert not tsf.design_local(EX.model, gain_bound=20.0, **KW).feasible


def test_an_impossible_decay_rate_is_not_feasible():
    for dg in (True, False):
        d = tsf.design_local(EX.model, decay_rate=1e3, derivative_gain=dg, **KW)
        assert not d.feasible and d.verdict == "undecided"  # no Farkas check here


def test_an_impossible_input_bound_is_not_feasible():
    d = tsf.design_local(EX.model, input_bound=(1e-3, specs.Hull([[1.0, 0.0]])), **KW)
    assert not d.feasible and d.verdict == "undecided"


@pytest.mark.parametrize("kw, word", [
    ({"decay_rate": -0.1}, "decay_rate"),
    ({"decay_rate": float("inf")}, "decay_rate"),
    ({"input_bound": (0.0, np.eye(2))}, "u_max"),
    ({"input_bound": (5.0, np.eye(3))}, "X0"),
    ({"output_bound": (np.ones((1, 3)), 1.0, np.eye(2))}, "C"),
    ({"gain_bound": -1.0}, "gain_bound"),
    ({"gain_bound": (1.0, 2.0), "derivative_gain": False}, "k_L"),
])
def test_bad_specifications_raise_naming_the_argument(kw, word):
    with pytest.raises(ValueError, match=word):
        tsf.design_local(EX.model, **{**KW, **kw})


# -- the search -------------------------------------------------------------------------

def test_largest_decay_rate_of_theorem_3():
    res = search.largest_decay_rate(EX.model, "local", bracket=(0.0, 50.0), rtol=0.05,
                                    **KW)
    assert res.method == "local" and res.spec == "decay_rate"
    assert res.status == "unbracketed" and np.isnan(res.limit)  # never Farkas here
    assert res.certified and res.best > BETA
    assert res.design.feasible and res.design.specs.decay_rate == res.best
    assert res.n_undecided >= 1
    above = tsf.design_local(EX.model, decay_rate=1.1 * res.best, **KW)
    assert not above.feasible


def test_local_search_arguments_are_checked():
    with pytest.raises(ValueError, match="xbar"):
        search.largest_decay_rate(EX.model, "local", alpha=0.006, phi=28.5, mu=0.83,
                                  zeta=EX.zeta)
    with pytest.raises(ValueError, match="unknown method"):
        search.largest_decay_rate(EX.model, "theorem3", **KW)
