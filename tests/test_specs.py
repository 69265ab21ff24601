"""Design specifications (tsfuzzy.specs): decay rate, input, output and gain bounds.

The guarantees are checked on what they promise, not on the solver's word: decay along
simulated TS closed loops, the input bound along simulations from the initial set and on
samples of the level set, the gain norms, and impossible specifications never feasible.
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _certify, search, specs
from tsfuzzy import methods as _methods
from tsfuzzy.paper import examples
from tsfuzzy.simulation import simulate

PEND = examples.inverted_pendulum()
MODEL = PEND.approximation
X85 = np.array([np.radians(85.0), 0.0])
STAB = examples.stabilization_example(0.0, 1.0)


def _V(design, x):
    h = design.model.memberships(x)
    return float(x @ np.einsum("k,kij->ij", h, design.P) @ x)


# -- validation ---------------------------------------------------------------------------

@pytest.mark.parametrize("kw, word", [
    ({"decay_rate": -0.1}, "decay_rate"),
    ({"decay_rate": float("nan")}, "decay_rate"),
    ({"input_bound": (0.0, np.eye(2))}, "u_max"),
    ({"input_bound": (-5.0, np.eye(2))}, "u_max"),
    ({"input_bound": (5.0, np.diag([1.0, -1.0]))}, "X0"),
    ({"input_bound": (5.0, np.zeros((2, 2)))}, "X0"),
    ({"input_bound": (5.0, np.eye(3))}, "X0"),
    ({"input_bound": (5.0, [[1.0, 0.5], [0.0, 1.0]])}, "X0"),
    ({"input_bound": 5.0}, "input_bound"),
    ({"output_bound": (np.ones((1, 3)), 1.0, np.eye(2))}, "C"),
    ({"output_bound": (np.ones((1, 2)), 0.0, np.eye(2))}, "y_max"),
    ({"output_bound": (np.ones((1, 2)), 1.0)}, "initial set"),
    ({"gain_bound": 0.0}, "gain_bound"),
    ({"gain_bound": (None, None)}, "gain_bound"),
    ({"gain_bound": (1.0, 2.0)}, "k_L"),  # the quadratic law has no L
])
def test_bad_specifications_raise_naming_the_argument(kw, word):
    with pytest.raises(ValueError, match=word):
        tsf.design_quadratic(STAB, **kw)


def test_hull_points_must_fit_the_model():
    with pytest.raises(ValueError, match="Hull"):
        tsf.design_quadratic(STAB, input_bound=(5.0, specs.Hull([[1.0, 0.0, 0.0]])))
    with pytest.raises(ValueError, match="Hull"):
        specs.Hull(np.zeros((1, 2)))


def test_no_specification_is_the_plain_design():
    assert specs.parse(STAB) is None
    d = tsf.design_quadratic(STAB)
    assert d.specs is None and set(d.variables) == {"X", "M"}


# -- the blocks are certified with the rest ---------------------------------------------

def test_spec_blocks_are_evaluated_and_negative():
    d = tsf.design_global(MODEL, alpha=0.04, phi=5.0, decay_rate=0.5,
                          input_bound=(5000.0, specs.Hull([X85])), gain_bound=(1e4, None))
    assert d.feasible
    labels = [str(k) for k in d.block_margins]
    for word in ("init[0,0]", "init[0,1]", "input[0,1,v0]", "gain:K[1]", "gain:R+R'>=2gI"):
        assert word in labels
    # the numpy re-evaluation of every block, spec blocks included, at the numbers
    method = specs.with_specs(_methods.get("global"), d.specs)
    data = {**_methods.model_data(MODEL, 0.04), "vertices": d.vertices,
            **d.specs.data()}
    data["weights"] = tsf.lmis.vertex_products(data["B"], data["aB"], d.vertices)
    fams = _certify.evaluate(method, d.variables, data, 2, 2, 1)
    tops = _certify.margins(fams["global"])
    assert max(tops.values()) < 0
    assert tops.keys() == d.block_margins.keys()


def test_decay_adds_to_the_stability_blocks_exactly():
    """At the same numbers, the decay blocks minus the plain blocks are 2 beta X (ii) and
    4 beta X (ij) for the quadratic PDC, 2 beta T_i in the upper-left of M_ii."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(2, 2))
    V = {"X": X + X.T, "M": [rng.normal(size=(1, 2)) for _ in range(2)]}
    data = _methods.model_data(STAB, None)
    spec = specs.parse(STAB, decay_rate=0.7)
    plain = _methods.get("quadratic").blocks(V, data, np.block)["quadratic"]
    fast = specs.with_specs(_methods.get("quadratic"), spec).blocks(
        V, {**data, **spec.data()}, np.block)["quadratic"]
    diffs = {str(a[0]): b[1] - a[1] for a, b in zip(plain, fast)}
    assert np.allclose(diffs["N[0,0]"], 1.4 * V["X"])
    assert np.allclose(diffs["N[0,1]+N[1,0]"], 2.8 * V["X"])
    assert np.allclose(diffs["X>0"], 0)


def test_impossible_input_bound_is_never_feasible():
    for method, kw in (("quadratic", {}), ("global", {"alpha": 0.04, "phi": 5.0}),
                       ("global-noL", {"alpha": 0.04, "phi": 5.0})):
        d = tsf.designs.design_method(method, MODEL, input_bound=(1.0, specs.Hull([X85])),
                                      **kw)
        assert not d.feasible
        assert d.verdict in ("infeasible", "undecided")


def test_a_decay_sweep_reuses_one_compiled_problem():
    tsf.clear_problem_cache()
    for beta in (0.0, 0.1, 0.2, 0.3):
        tsf.design_global(STAB, alpha=0.04, phi=1.0, decay_rate=beta)
    info = tsf.problem_cache_info()
    assert (info.misses, info.hits) == (1, 3)


def test_gain_bound_on_L_keeps_every_U_coordinate():
    spec = specs.parse(STAB, gain_bound=5.0, derivative_gain=True)
    method = specs.with_specs(_methods.get("global"), spec)
    vertices = tsf.derivative_vertices(-1.0, 1.0, r=2)
    data = {"vertices": vertices, **spec.data()}
    assert _certify.exact_dependencies(method, data, 2, 2, 1).size == 0
    assert _certify.exact_dependencies(_methods.get("global"), {"vertices": vertices},
                                       2, 2, 1).size == 2


# -- the guarantees ----------------------------------------------------------------------

@pytest.mark.parametrize("method, kw, beta", [
    ("quadratic", {}, 2.0),
    ("global", {"alpha": 0.04, "phi": 5.0}, 1.5),
])
def test_certified_decay_rate_holds_on_the_ts_closed_loop(method, kw, beta):
    d = tsf.designs.design_method(method, MODEL, decay_rate=beta, **kw)
    assert d.feasible
    t = np.linspace(0.0, 3.0, 301)
    for deg in (30.0, 60.0, 85.0):
        res = simulate(MODEL, d, [np.radians(deg), 0.0], (0.0, 3.0), t_eval=t)
        assert res.success
        if method != "quadratic":  # the guarantee assumes |hdot| <= phi
            assert np.abs(res.hdot).max() <= 5.0
        V = np.array([_V(d, x) for x in res.x])
        assert np.all(V <= V[0] * np.exp(-2 * beta * res.t) * (1 + 1e-5) + 1e-12)


def test_decay_rate_is_not_free():
    """Beyond the certified rate the guarantee really fails on some model: a design at
    the largest certified rate decays faster than the plain design."""
    plain = tsf.design_quadratic(MODEL)
    fast = tsf.design_quadratic(MODEL, decay_rate=5.0)
    t = np.linspace(0.0, 2.0, 201)
    x0 = [np.radians(60.0), 0.0]
    end = [np.linalg.norm(simulate(MODEL, d, x0, (0.0, 2.0), t_eval=t).x[-1])
           for d in (plain, fast)]
    assert end[1] < 0.1 * end[0]


def test_input_bound_holds_from_the_boundary_of_the_ellipsoid():
    X0 = np.diag([np.radians(60.0) ** 2, 0.5 ** 2])
    u_max = 2000.0  # the smallest certified is about 1911 N
    plain = tsf.design_quadratic(MODEL)
    bounded = tsf.design_quadratic(MODEL, input_bound=(u_max, X0))
    assert bounded.feasible
    F = np.linalg.cholesky(X0)
    t = np.linspace(0.0, 2.0, 401)
    peaks = {"plain": 0.0, "bounded": 0.0}
    for th in np.linspace(0.0, np.pi, 5):
        x0 = F @ np.array([np.cos(th), np.sin(th)])
        for name, d in (("plain", plain), ("bounded", bounded)):
            res = simulate(MODEL, d, x0, (0.0, 2.0), t_eval=t)
            peaks[name] = max(peaks[name], float(np.abs(res.u).max()))
    assert peaks["plain"] > u_max  # the bound is not vacuous here
    assert peaks["bounded"] <= u_max * (1 + 1e-6)


@pytest.mark.parametrize("method", ["global", "global-noL"])
def test_fuzzy_lyapunov_bounds_hold_on_the_level_set(method):
    """|u| <= u_max and |x1| <= y_max on samples of Omega = {x'P(h)x <= 1/s}, u at every
    derivative vertex, and the hull point inside Omega."""
    u_max, y_max = 4000.0, np.radians(100.0)
    d = tsf.design_global(MODEL, alpha=0.04, phi=5.0, derivative_gain=method == "global",
                          input_bound=(u_max, specs.Hull([X85])),
                          output_bound=([[1.0, 0.0]], y_max))
    assert d.feasible
    rho = specs.level(d)
    assert _V(d, X85) <= rho * (1 + 1e-9)
    P_max = max(np.linalg.eigvalsh(P)[-1] for P in d.P)
    P_min = min(np.linalg.eigvalsh(P)[0] for P in d.P)
    radius = np.sqrt(rho / P_min)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-radius, radius, size=(4000, 2))
    inside = [x for x in pts if _V(d, x) <= rho]
    assert len(inside) > 100 and radius > np.sqrt(rho / P_max)
    worst_u = worst_y = 0.0
    for x in inside:
        h = MODEL.memberships(x)
        K = np.einsum("j,jmn->mn", h, d.K)
        for v in d.vertices:
            L = np.einsum("k,kmn->mn", v, d.L)
            worst_u = max(worst_u, float(np.abs((K + L) @ x).max()))
        worst_y = max(worst_y, abs(x[0]))
    assert worst_u <= u_max * (1 + 1e-6)
    assert worst_y <= y_max * (1 + 1e-6)


def test_gain_bound_bounds_the_gains():
    d = tsf.design_global(MODEL, alpha=0.04, phi=5.0, gain_bound=5000.0)
    assert d.feasible
    assert max(np.linalg.norm(K, 2) for K in d.K) <= 5000.0
    assert max(np.linalg.norm(L, 2) for L in d.L) <= 5000.0
    assert not tsf.design_quadratic(MODEL, gain_bound=10.0).feasible


# -- the searches -----------------------------------------------------------------------

def test_largest_decay_rate_is_bracketed_by_certified_verdicts():
    # the best rate is bought with extreme gains, which the search says once
    with pytest.warns(UserWarning, match="extreme gains") as said:
        res = search.largest_decay_rate(STAB, "quadratic", bracket=(0.0, 4.0), rtol=1e-2)
    assert len([w for w in said if "extreme gains" in str(w.message)]) == 1
    assert res.design.gain_size.extreme
    assert res.status == "bracketed" and res.certified
    assert res.best < res.limit <= res.best * 1.02 + 1e-6
    with pytest.warns(UserWarning, match="extreme gains"):
        assert tsf.design_quadratic(STAB, decay_rate=res.best).feasible
    assert tsf.design_quadratic(STAB, decay_rate=res.limit).verdict == "infeasible"
    assert res.solve_time > 0 and res.wall_time >= res.solve_time


def test_smallest_input_bound_is_bracketed_by_certified_verdicts():
    hull = specs.Hull([X85])
    res = search.smallest_input_bound(MODEL, "quadratic", hull, bracket=(100.0, 1e4),
                                      rtol=1e-2)
    assert res.status == "bracketed" and res.certified
    assert res.limit < res.best <= res.limit * 1.0101
    assert tsf.design_quadratic(MODEL, input_bound=(res.best, hull)).feasible
    low = tsf.design_quadratic(MODEL, input_bound=(res.limit, hull))
    assert low.verdict == "infeasible"


def test_smallest_gain_bound_for_a_decay_rate():
    res = search.smallest_gain_bound(STAB, "quadratic", decay_rate=0.2,
                                     bracket=(0.1, 1e3), rtol=0.05)
    assert res.status == "bracketed"
    assert res.design.specs.decay_rate == 0.2
    assert max(np.linalg.norm(K, 2) for K in res.design.K) <= res.best


def test_search_arguments_are_checked():
    with pytest.raises(ValueError, match="bracket"):
        search.largest_decay_rate(STAB, "quadratic", bracket=(-1.0, 1.0))
    with pytest.raises(ValueError, match="bracket"):
        search.smallest_gain_bound(STAB, "quadratic", bracket=(0.0, 1.0))
    with pytest.raises(ValueError, match="phi"):
        search.largest_decay_rate(STAB, "global", alpha=0.04)
    with pytest.raises(TypeError, match="decay_rate"):
        search.largest_decay_rate(STAB, "quadratic", decay_rate=1.0)


def test_null_sum_baseline_takes_the_specifications():
    kw = {"alpha": 0.04, "phi": 1.0, "input_bound": (50.0, 0.01 * np.eye(2)),
          "gain_bound": 100.0}
    ok = tsf.design_flf_nullsum(STAB, decay_rate=0.3, **kw)
    assert ok.feasible and {"init[0,1]", "input[1,0]", "gain:K[0]"} <= {
        str(k) for k in ok.block_margins}
    assert max(np.linalg.norm(K, 2) for K in ok.K) <= 100.0
    assert tsf.design_flf_nullsum(STAB, decay_rate=1.2, **kw).verdict != "feasible"


# -- declared once: the keywords, a box of initial states, bounds per output, gains -----

def test_the_specification_keywords_are_declared_once():
    import inspect
    for design in (tsf.design_quadratic, tsf.design_flf_nullsum, tsf.design_global,
                   tsf.design_local, tsf.designs.design_condition):
        params = inspect.signature(design).parameters
        for name in specs.KEYWORDS:
            assert params[name].kind is inspect.Parameter.KEYWORD_ONLY, (design, name)
            assert params[name].default is None
        doc = inspect.getdoc(design)
        assert "specification keywords" not in doc  # the placeholder was filled in
        assert all(text.split("\n")[0] in doc for text in specs.KEYWORDS.values())
    with pytest.raises(TypeError, match="unexpected keyword"):
        tsf.design_quadratic(STAB, decay=0.3)


def test_a_box_of_initial_states():
    box = specs.Hull.box([1.0, 2.0, 0.5])
    assert box.points.shape == (4, 3) and np.all(box.points[:, 0] > 0)
    # with their mirror images, the points are the 8 corners of the box
    corners = {tuple(p) for p in np.vstack([box.points, -box.points])}
    assert corners == {(a, b, c) for a in (1.0, -1.0) for b in (2.0, -2.0)
                       for c in (0.5, -0.5)}
    full = specs.Hull.box([0.0, -1.0], [1.0, 2.0])
    assert {tuple(p) for p in full.points} == {(0.0, -1.0), (0.0, 2.0), (1.0, -1.0),
                                               (1.0, 2.0)}
    with pytest.raises(ValueError, match="half-widths"):
        specs.Hull.box([1.0, 0.0])
    with pytest.raises(ValueError, match="lo < hi"):
        specs.Hull.box([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="shape"):
        specs.Hull.box([1.0, 1.0], [2.0])
    # every corner of the box lies in the design's invariant level set
    d = tsf.design_quadratic(STAB, input_bound=(1e3, specs.Hull.box([0.5, 0.5])))
    assert d.feasible
    level = specs.level(d)
    for x0 in np.vstack([box_pts := specs.Hull.box([0.5, 0.5]).points, -box_pts]):
        assert x0 @ d.P[0] @ x0 <= level * (1 + 1e-9)


def test_output_bounds_per_coordinate_hold_on_the_level_set():
    y = np.array([20.0, 30.0])
    d = tsf.design_quadratic(STAB, input_bound=(1e4, specs.Hull.box([0.5, 0.5])),
                             output_bound=(np.eye(2), y))
    assert d.feasible and {"output[0]", "output[1]"} <= {str(k) for k in d.block_margins}
    # max of |x_i| on {x' P x <= level} is sqrt(level (P^-1)_ii): within each bound
    reach = np.sqrt(specs.level(d) * np.diag(np.linalg.inv(d.P[0])))
    assert np.all(reach <= y * (1 + 1e-9)), reach
    # a number is the Euclidean bound: ||x|| <= 20 on its own design's level set
    e = tsf.design_quadratic(STAB, input_bound=(1e4, specs.Hull.box([0.5, 0.5])),
                             output_bound=(np.eye(2), 20.0))
    assert e.feasible and {"output"} <= {str(k) for k in e.block_margins}
    assert np.sqrt(specs.level(e) * np.linalg.eigvalsh(np.linalg.inv(e.P[0])).max()) \
        <= 20.0 * (1 + 1e-9)
    with pytest.raises(ValueError, match="y_max"):
        specs.parse(STAB, input_bound=(1.0, np.eye(2)), output_bound=(np.eye(2), [1.0]))
    with pytest.raises(ValueError, match="y_max"):
        specs.parse(STAB, input_bound=(1.0, np.eye(2)), output_bound=(np.eye(2), [1.0, 0.0]))


def test_the_size_of_the_gains_and_its_warning():
    import dataclasses
    import warnings

    d = tsf.design_quadratic(STAB, decay_rate=0.3)
    size = d.gain_size
    # from the definition, independently
    K = max(np.linalg.norm(Kj, 2) for Kj in d.K)
    ratio = max(np.linalg.norm(Bi @ Kj, 2) for Bi in STAB.B for Kj in d.K) / max(
        1.0, max(np.linalg.norm(Ai, 2) for Ai in STAB.A))
    assert size.K == pytest.approx(K) and size.ratio == pytest.approx(ratio)
    assert not size.extreme and "||K_j||" in str(size)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tsf.results.warn_if_extreme_gains(d)  # moderate: silent
    loud = dataclasses.replace(d, K=d.K * 1e4)
    assert loud.gain_size.extreme
    with pytest.warns(UserWarning, match="extreme gains"):
        tsf.results.warn_if_extreme_gains(loud)
    # without specifications nothing is said, and a design without gains has none
    plain = dataclasses.replace(loud, specs=None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tsf.results.warn_if_extreme_gains(plain)
    bad = tsf.design_quadratic(examples.stabilization_example(10.0, 2.0))
    assert np.isnan(bad.gain_size.K) and not bad.gain_size.extreme
