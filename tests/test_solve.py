"""Tests of tsfuzzy._solve: the one solve-and-certify path behind every design.

* The fast path (cvxpy's parameter-to-data map applied by hand, Clarabel called directly)
  gives the same answer as cvxpy's own ``problem.solve`` on random problems of every
  global method, and the cvxpy path (``path="cvxpy"``) is what a design gets, with the
  reason recorded, when the fast path cannot be set up.
* The cache of compiled problems is bounded and keyed by structure.
* The acceptance rule: strict families ``< -margin_tol``, the others ``<= tol``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _certify, _coefficients, _solve, methods
from tsfuzzy._solve.cache import LRUCache
from tsfuzzy._solve.fast_path import FastPath
from tsfuzzy._solve.formulation import duplication
from tsfuzzy.paper import examples
from tsfuzzy.polytope import derivative_vertices


def random_model(rng: np.random.Generator, r: int, n: int, m: int) -> tsf.TSModel:
    return tsf.TSModel(rng.normal(size=(r, n, n)), rng.normal(size=(r, n, m)))


def formulation(method: str, model: tsf.TSModel, alpha: float = 0.1,
                phi: float = 1.0) -> _solve.Formulation:
    data = methods.model_data(model, alpha)
    spec = methods.get(method)
    params: tuple[str, ...] = ("A", "B", "aA", "aB", "alpha")
    structure: tuple = ()
    if spec.bound == "none":
        params = ("A", "B")
    elif spec.bound == "nullsum":
        data["phi"] = np.full(model.r, phi)
        params += ("phi",)
    else:
        v = derivative_vertices(-np.full(model.r, phi), np.full(model.r, phi))
        data.update(vertices=v, weights=tsf.lmis.vertex_products(data["B"], data["aB"], v))
        params += ("weights",)
        structure = (v.shape, (v != 0).tobytes())
    return _solve.Formulation(spec, model.r, model.n, model.m, data, params, structure,
                              svec=True)


def opts(**kw) -> _solve.SolveOptions:
    """Clarabel's options with tsfuzzy's ``path`` / ``early_stop`` keys."""
    return _solve.SolveOptions.parse(None, kw)


CASES = [(method, seed, size) for method in methods.REGION_METHODS
         for seed, size in ((0, (2, 2, 1)), (1, (3, 2, 1)), (2, (2, 3, 2)))]


@pytest.mark.parametrize("method, seed, size", CASES)
def test_fast_path_matches_cvxpy_problem_solve(method, seed, size):
    rng = np.random.default_rng(seed)
    _solve.clear_cache()
    for _ in range(3):  # re-solves of one compiled problem with new data
        model = random_model(rng, *size)
        form = formulation(method, model, alpha=float(rng.uniform(0.01, 1.0)))
        prob = _solve.compiled(form)
        fast = prob.solve(form.data, opts(path="fast"))
        assert prob.fast is not None, prob.fast_error
        assert fast.path == "fast" and fast.fallback == ""
        slow = prob.solve(form.data, opts(path="cvxpy"))
        assert slow.path == "cvxpy"
        assert fast.status == slow.status
        if fast.values is None:
            assert slow.values is None
            continue
        # the same normalised problem: the fast path's rows divided by powers of two, the
        # cvxpy problem's F_k <= t W_k; the optimum t* is one, the points (not unique)
        # need not be
        assert fast.objective == pytest.approx(slow.objective, abs=1e-7)  # t*
        assert set(fast.values) == set(slow.values)
        # cvxpy's own problem object holds the answer of the slow path
        assert prob.problem.value == pytest.approx(slow.objective, abs=1e-9)


@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_forced_fallback_certifies_like_the_fast_path(method):
    model = examples.stabilization_example(8.0, 1.4)
    form = formulation(method, model, alpha=0.04)
    _solve.clear_cache()
    fast = _solve.solve_and_certify(form, opts(), margin_tol=1e-9)
    slow = _solve.solve_and_certify(form, opts(path="cvxpy"), margin_tol=1e-9)
    assert (fast.path, slow.path) == ("fast", "cvxpy")
    assert fast.feasible == slow.feasible
    assert fast.relative_margin == pytest.approx(slow.relative_margin, abs=1e-7)
    assert set(fast.block_margins) == set(slow.block_margins)
    assert fast.verdict == slow.verdict


def test_fast_path_failure_falls_back(monkeypatch):
    # a fast path that cannot be set up (cvxpy internals changed) must not change answers
    model = examples.stabilization_example(8.0, 1.4)
    form = formulation("global", model, alpha=0.04)
    _solve.clear_cache()
    ref = _solve.solve_and_certify(form, opts(), margin_tol=1e-9)
    _solve.clear_cache()

    def broken(self, prob):
        raise RuntimeError("no ParamConeProg here")

    monkeypatch.setattr(FastPath, "__init__", broken)
    out = _solve.solve_and_certify(form, opts(), margin_tol=1e-9)
    prob = _solve.compiled(form)
    assert prob.fast is None and "ParamConeProg" in prob.fast_error
    # the fallback is recorded on the answer
    assert out.path == "cvxpy" and "ParamConeProg" in out.fallback
    assert out.feasible == ref.feasible
    assert out.relative_margin == pytest.approx(ref.relative_margin, abs=1e-7)


def test_cache_is_bounded_and_keyed_by_structure(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(3))
    fam = examples.stabilization_example
    for kw in ({"phi": 1.0}, {"phi": 0.0}, {"lower": [-1.0, 0.0], "upper": [0.0, 1.0]},
               {"phi": 1.0, "derivative_gain": False}, {"phi": 0.0, "derivative_gain": False}):
        # five structures (methods, or patterns of zeros of the vertices)
        tsf.design_global(fam(0.0, 1.0), alpha=0.04, **kw)
    info = _solve.cache_info()
    assert info.size == 3 and info.misses == 5 and info.hits == 0
    for b in (1.0, 1.1, 1.2):  # same structure, new data: one compilation
        tsf.design_quadratic(fam(0.0, b))
    info = _solve.cache_info()
    assert info.misses == 6 and info.hits == 2 and info.size == 3
    assert tsf.designs.problem_cache_info() == info


def test_solver_exception_becomes_an_outcome(monkeypatch):
    model = examples.stabilization_example(0.0, 1.0)
    form = formulation("quadratic", model)

    def broken(*args, **kwargs):
        raise RuntimeError("the solver crashed")

    _solve.clear_cache()
    monkeypatch.setattr(_solve.fast_path, "run_clarabel", broken)
    out = _solve.solve_and_certify(form, opts(), margin_tol=1e-9)
    assert out.status == "solver_error" and not out.feasible and out.verdict == "undecided"
    assert "solver failed" in out.message and "crashed" in out.message
    assert np.isnan(out.K).all()
    _solve.clear_cache()


def test_no_solver_warning_escapes():
    model = examples.stabilization_example(10.0, 1.95)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tsf.design_global(model, alpha=0.04, phi=1.0, solver="SCS", solver_options={"max_iters": 20})
        tsf.design_quadratic(model, solver_options={"max_iter": 2})


def test_acceptance_rule_strict_and_non_strict():
    spec = methods.get("local")
    blocks = {tsf.lmis.BlockLabel("T", (0,), "T[0]>0", "theo_suff"): -1e-6}
    fams = {"theo_suff": -1e-6, "omega1": -1.0, "Q": 5e-8, "X": -1.0, "lyapQF": -1.0}
    ok, margin, message = _certify.accept(spec, blocks, fams, margin_tol=0.0, tol=1e-7,
                                          status="optimal")
    assert ok and margin == -1e-6 and message == ""
    ok, _, message = _certify.accept(spec, blocks, dict(fams, Q=2e-7), margin_tol=0.0,
                                     tol=1e-7, status="optimal")
    assert not ok and "Q margin" in message
    ok, _, message = _certify.accept(spec, blocks, {"theo_suff": -1e-10, "omega1": -1.0},
                                     margin_tol=1e-9, tol=1e-7, status="optimal")
    assert not ok and "needs < -1e-09" in message


def test_solver_name():
    assert _solve.solver_name(None) == "CLARABEL"
    assert _solve.solver_name("scs") == "SCS"
    with pytest.raises(ValueError, match="not installed"):
        _solve.solver_name("NOPE")
    with pytest.raises(TypeError, match="solver"):
        _solve.solver_name(3)


@pytest.mark.parametrize("method", ["global", "global-noL"])
def test_phi_sweep_reuses_one_compiled_problem_with_fresh_answers(method):
    """A sweep over phi (and over lower/upper) is re-solved through one compiled
    problem, and each answer is that of a problem compiled afresh for its bounds."""
    model = examples.stabilization_example(8.0, 1.4)
    noL = method == "global-noL"
    sweep = [{"phi": phi} for phi in (0.05, 0.5, 1.0, 2.0, 4.0, 8.0)]
    sweep += [{"lower": [-0.3, -1.5], "upper": [1.5, 0.3]},
              {"lower": [-2.0, -0.1], "upper": [0.1, 2.0]}]
    _solve.clear_cache()
    reused = [tsf.design_global(model, alpha=0.04, derivative_gain=not noL, **kw) for kw in sweep]
    info = _solve.cache_info()
    assert info.misses == 1 and info.hits == len(sweep) - 1  # one pattern of zeros
    feasible = set()
    for kw, d in zip(sweep, reused):
        _solve.clear_cache()
        fresh = tsf.design_global(model, alpha=0.04, derivative_gain=not noL, **kw)
        assert _solve.cache_info().misses == 1
        assert d.feasible == fresh.feasible
        feasible.add(d.feasible)
        assert d.margin == pytest.approx(fresh.margin, abs=1e-7)
        assert d.objective == pytest.approx(fresh.objective, abs=1e-7)
        for label, v in fresh.block_margins.items():
            assert d.block_margins[label] == pytest.approx(v, abs=1e-6)
    assert feasible == {True, False}  # the sweep crosses the frontier


def test_vertex_pattern_is_structure():
    """Polytopes with a different zero pattern get their own compiled problem."""
    model = examples.stabilization_example(0.0, 1.0)
    _solve.clear_cache()
    tsf.design_global(model, alpha=0.04, phi=1.0)
    tsf.design_global(model, alpha=0.04, lower=[-1.0, 0.0], upper=[0.0, 1.0])  # v = 0 possible
    tsf.design_global(model, alpha=0.04, phi=0.0)  # one vertex, at 0
    assert _solve.cache_info().misses == 3


def assert_same_decision(early, full):
    """An early-stopped answer decides like the full solve and keeps part of its margin."""
    assert early.feasible == full.feasible
    if early.status == _solve.STOPPED_EARLY:
        assert early.feasible  # a stop that is not certified is solved again
        assert full.relative_margin <= early.relative_margin < -1e-9
        assert early.objective < 0
    else:  # never stopped (t* >= 0, or a margin too thin), or solved again
        assert early.relative_margin == pytest.approx(full.relative_margin, abs=1e-6)


@pytest.mark.parametrize("method, seed, size", CASES)
def test_direct_assembly_is_the_posed_problem(method, seed, size):
    """At random numbers, ``b - A x`` of the direct assembly is the box and the svec of
    ``t I - G`` for every block ``G`` the method poses, evaluated with numpy and
    normalised by powers of two (:mod:`tsfuzzy._solve.normalise`)."""
    rng = np.random.default_rng(seed)
    form = formulation(method, random_model(rng, *size), alpha=float(rng.uniform(0.01, 1)))
    direct = _solve.Compiled(form).direct
    A, b, cones, coef = direct.assemble(form.data)
    shift = iter(_coefficients.shift_matrices(coef.shifts, coef.sizes))
    x = rng.normal(size=direct.nvar)
    slack = b - A @ x
    nx = direct.nx
    np.testing.assert_allclose(slack[:2 * nx], np.concatenate([1 - x[:nx], 1 + x[:nx]]))
    values = {}
    for k, spec in enumerate(direct.specs):
        val = direct.value(k, x)
        if spec.symmetric:
            val = (duplication(spec.shape[0]) @ val).reshape(spec.shape, order="F")
        values.setdefault(spec.name, []).append(val)
    values = {k: (np.stack(v) if len(v) > 1 or k in ("T", "S", "U", "M") else v[0])
              for k, v in values.items()}
    blocks = [G for fam in _certify.evaluate(form.method, values, form.data, *size).values()
              for _, G in fam]
    assert len(cones) == 1 + len(blocks)
    at, t = 2 * nx, x[nx]
    for G in blocks:
        s = G.shape[0]
        ii, jj, w = _coefficients.svec_index(s)
        # the block normalised by powers of two (entry (i, j) divided by 2^sh_ij)
        S = t * np.eye(s) - np.ldexp(0.5 * (G + G.T), -next(shift))
        np.testing.assert_allclose(slack[at:at + len(ii)], w * S[ii, jj], atol=1e-12)
        at += len(ii)
    assert at == len(b)


@pytest.mark.parametrize("method, seed, size", CASES)
def test_direct_assembly_matches_cvxpy_problem_solve(method, seed, size):
    """Clarabel on the direct assembly and cvxpy's ``problem.solve`` give the same
    optimum and the same certified answer."""
    rng = np.random.default_rng(100 + seed)
    _solve.clear_cache()
    for _ in range(3):
        model = random_model(rng, *size)
        form = formulation(method, model, alpha=float(rng.uniform(0.01, 1.0)))
        direct = _solve.solve_and_certify(form, opts(path="direct", early_stop=None), margin_tol=1e-9)
        ref = _solve.solve_and_certify(form, opts(path="cvxpy"), margin_tol=1e-9)
        assert direct.feasible == ref.feasible
        if any("second solve" in out.message for out in (direct, ref)):
            continue  # one path's first answer was undecided: its second solve decided
        # the verdicts, not the statuses: one path may end "optimal_inaccurate" where the
        # other ends "optimal" (the last bits of the BLAS), at the same t*
        assert direct.verdict == ref.verdict
        assert direct.objective == pytest.approx(ref.objective, abs=1e-7)  # t*
        assert direct.relative_margin == pytest.approx(ref.relative_margin, abs=1e-6)
        early = _solve.solve_and_certify(form, opts(path="direct"), margin_tol=1e-9)  # the direct path's default stop
        assert_same_decision(early, ref)



def test_large_problems_are_assembled_directly_and_small_ones_compiled(monkeypatch):
    model = examples.stabilization_example(8.0, 1.4)
    small = _solve.Compiled(formulation("global", model))
    assert not small.auto_direct and small._cvxpy is not None
    monkeypatch.setattr(_solve.problem, "DIRECT_MIN_ENTRIES", 1)
    large = _solve.Compiled(formulation("global", model))
    assert large.auto_direct and large._cvxpy is None  # cvxpy not compiled
    out = large.solve(large.form.data, opts(early_stop=None))
    ref = small.solve(small.form.data, opts(path="cvxpy"))
    assert (out.path, ref.path) == ("direct", "cvxpy")
    assert out.status == ref.status
    assert out.objective == pytest.approx(ref.objective, abs=1e-7)
    assert large._cvxpy is None


def test_direct_assembly_decides_like_cvxpy_across_the_frontier():
    """Along a line of the paper's (a, b) plane that crosses Theorem 2's frontier, the
    direct assembly and cvxpy's problem.solve certify the same designs."""
    seen = set()
    for b in (0.6, 1.0, 1.4, 1.8):
        model = examples.stabilization_example(10.0, b)
        form = formulation("global", model, alpha=0.04)
        direct = _solve.solve_and_certify(form, opts(path="direct", early_stop=None), margin_tol=1e-9)
        ref = _solve.solve_and_certify(form, opts(path="cvxpy"), margin_tol=1e-9)
        assert direct.feasible == ref.feasible
        assert direct.relative_margin == pytest.approx(ref.relative_margin, abs=1e-6)
        early = _solve.solve_and_certify(form, opts(path="direct"), margin_tol=1e-9)
        assert_same_decision(early, ref)
        seen.add(ref.feasible)
    assert seen == {True, False}


# -- the early stop of the direct path --------------------------------------------------

def info(t, d, res=1e-9):
    from types import SimpleNamespace
    return SimpleNamespace(cost_primal=t, cost_dual=d, res_primal=res)


def test_early_stop_rule():
    rule = _solve.early_stop_rule(0.1)
    assert rule(info(-1.0, -1.05))                    # t < 0, gap 5 % of |t|
    assert not rule(info(-1.0, -1.2))                 # gap 20 % of |t|
    assert not rule(info(1e-3, 0.0))                  # t >= 0: never stopped
    assert not rule(info(0.0, 0.0))
    assert not rule(info(-1.0, -1.05, res=1e-4))      # not yet primal feasible
    assert _solve.early_stop_rule(1.0)(info(-1.0, -1.9))
    # the bounds are inclusive
    assert rule(info(-1.0, -1.0 - 0.1 * 1.0 + 1e-15))
    assert rule(info(-1.0, -1.05, res=_solve.EARLY_STOP_RES))
    assert not rule(info(-1.0, -1.05, res=2 * _solve.EARLY_STOP_RES))


@pytest.mark.parametrize("bad", [0, 0.0, -0.1, 1.5, np.float64(2.0), np.nan, True, "0.1",
                                 [0.1]])
def test_early_stop_option_is_validated(bad):
    model = examples.stabilization_example(8.0, 1.4)
    with pytest.raises(ValueError, match="early_stop"):
        tsf.design_global(model, alpha=0.04, phi=1.0, solver_options={"early_stop": bad})


def test_early_stop_none_is_accepted_by_every_solver():
    o = _solve.SolveOptions.parse("SCS", {"early_stop": None, "eps_abs": 1e-5})
    assert o.early_stop is None and dict(o.settings)["eps_abs"] == 1e-5
    assert _solve.SolveOptions.parse("SCS").early_stop == "auto"


def test_sweeps_check_early_stop_before_any_task():
    calls = []

    def family(a, b):
        calls.append((a, b))
        return examples.stabilization_example(a, b)

    for bad in ({"early_stop": 2.0}, {"early_stop": 0.1, "solver": "SCS"}):
        opts = {"early_stop": bad["early_stop"]}
        solver = bad.get("solver")
        with pytest.raises(ValueError, match="early_stop"):
            tsf.regions.feasibility_grid(family, [1.0, 2.0], [1.0], ("global",),
                                         certify=False, solver=solver,
                                         solver_options=opts)
        with pytest.raises(ValueError, match="early_stop"):
            tsf.regions.frontier(family, [1.0, 2.0], ("global",), solver=solver,
                                 solver_options=opts)
    assert calls == []


@pytest.mark.parametrize("good", [1, np.float64(0.5), 0.1, None])
def test_early_stop_option_accepts_numbers_and_none(good):
    o = _solve.SolveOptions.parse(None, {"early_stop": good, "max_iter": 50})
    assert dict(o.settings) == {"max_iter": 50}
    assert o.early_stop is None if good is None else o.early_stop == float(good)


def test_early_stop_is_clarabel_and_bounded_form_only():
    model = examples.stabilization_example(8.0, 1.4)
    with pytest.raises(ValueError, match="early_stop.*SCS"):
        tsf.design_global(model, alpha=0.04, phi=1.0, solver="SCS",
                          solver_options={"early_stop": 0.1})
    with pytest.raises(ValueError, match="early_stop.*log det"):
        ex = examples.doa_example()
        tsf.design_local(ex.model, alpha=0.006, phi=28.5, mu=0.83, xbar=ex.xbar, zeta=ex.zeta,
                         solver_options={"early_stop": 0.1})


def test_early_stop_on_small_problems_only_when_asked():
    model = examples.stabilization_example(8.0, 1.4)
    default = tsf.design_global(model, alpha=0.04, phi=1.0)
    asked = tsf.design_global(model, alpha=0.04, phi=1.0, solver_options={"early_stop": 1.0})
    assert default.status == "optimal" and default.feasible
    assert asked.status == _solve.STOPPED_EARLY and asked.feasible
    assert default.relative_margin < asked.relative_margin < 0


def test_uncertified_early_stop_is_solved_again(monkeypatch):
    """With margin_tol between the early point's margin and the optimum's, the early
    point fails the certificate; the full solve decides (and its time is added)."""
    form = formulation("global", examples.stabilization_example(8.0, 1.4), alpha=0.04)
    full = _solve.solve_and_certify(form, opts(path="direct", early_stop=None), margin_tol=1e-9)
    early = _solve.solve_and_certify(form, opts(path="direct", early_stop=1.0), margin_tol=1e-9)
    assert full.feasible and early.feasible and early.status == _solve.STOPPED_EARLY
    assert full.relative_margin < early.relative_margin < 0
    tol = -0.5 * (full.relative_margin + early.relative_margin)
    runs = []
    run = _solve.run_clarabel

    def recorded(*args):
        out = run(*args)
        # (early_stop, status in cvxpy's words, solve_time)
        runs.append((args[-1], _solve.fast_path.cvxpy_status(out[0]), out[1]))
        return out

    monkeypatch.setattr(_solve.direct, "run_clarabel", recorded)
    again = _solve.solve_and_certify(form, opts(path="direct", early_stop=1.0), margin_tol=tol)
    assert [(r[0], r[1]) for r in runs] == [(1.0, _solve.STOPPED_EARLY),
                                            (None, full.status)]
    assert again.feasible and again.status == full.status
    assert again.relative_margin == pytest.approx(full.relative_margin, abs=1e-9)
    assert again.solve_time == pytest.approx(runs[0][2] + runs[1][2], rel=1e-12)


def test_early_stop_keeps_the_grid(monkeypatch):
    """On the direct path (forced for the paper's small example) the default early stop
    gives the same grid of verdicts as solving every point to Clarabel's tolerances."""
    _solve.clear_cache()
    a, b = np.linspace(-10, 10, 5), np.linspace(0.2, 2.0, 4)
    kw = {"methods": ("nullsum", "global-noL", "global"), "certify": False}
    early = tsf.regions.feasibility_grid(examples.stabilization_example, a, b, **kw,
                                         solver_options={"path": "direct"})
    full = tsf.regions.feasibility_grid(examples.stabilization_example, a, b, **kw,
                                        solver_options={"path": "direct",
                                                        "early_stop": None})
    stopped = 0
    for m in kw["methods"]:
        np.testing.assert_array_equal(early.feasible[m], full.feasible[m])
        stopped += int((early.status[m] == _solve.STOPPED_EARLY).sum())
    assert stopped > 0  # the stop was used
    _solve.clear_cache()
