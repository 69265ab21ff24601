"""Tests of tsfuzzy._backend: the one solve-and-certify path behind every design.

* The fast path (cvxpy's parameter-to-data map applied by hand, Clarabel called directly)
  gives the same answer as cvxpy's own ``problem.solve`` on random problems of every
  global method, and a forced fallback (``fast=False``) is what a design gets when the
  fast path cannot be set up.
* The cache of compiled problems is bounded and keyed by structure.
* The acceptance rule: strict families ``< -margin_tol``, the others ``<= tol``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _backend, _certify, methods
from tsfuzzy.polytope import derivative_vertices


def random_model(rng: np.random.Generator, r: int, n: int, m: int) -> tsf.TSModel:
    return tsf.TSModel(rng.normal(size=(r, n, n)), rng.normal(size=(r, n, m)))


def formulation(method: str, model: tsf.TSModel, alpha: float = 0.1,
                phi: float = 1.0) -> _backend.Formulation:
    data = _backend.model_data(model, alpha)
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
    return _backend.Formulation(spec, model.r, model.n, model.m, data, params, structure,
                                svec=True)


CASES = [(method, seed, size) for method in methods.REGION_METHODS
         for seed, size in ((0, (2, 2, 1)), (1, (3, 2, 1)), (2, (2, 3, 2)))]


@pytest.mark.parametrize("method, seed, size", CASES)
def test_fast_path_matches_cvxpy_problem_solve(method, seed, size):
    rng = np.random.default_rng(seed)
    _backend.clear_cache()
    for _ in range(3):  # re-solves of one compiled problem with new data
        model = random_model(rng, *size)
        form = formulation(method, model, alpha=float(rng.uniform(0.01, 1.0)))
        prob = _backend.compiled(form)
        fast = prob.solve(form.data, _backend.CLARABEL, {}, fast=True)
        assert prob.fast is not None, prob.fast_error
        slow = prob.solve(form.data, _backend.CLARABEL, {}, fast=False)
        assert fast[0] == slow[0]  # the status
        if fast[3] is None:
            assert slow[3] is None
            continue
        assert fast[2] == pytest.approx(slow[2], abs=1e-7)  # t*
        assert set(fast[3]) == set(slow[3])
        for name in fast[3]:
            np.testing.assert_allclose(fast[3][name], slow[3][name], atol=1e-6, rtol=1e-6)
        # cvxpy's own problem object holds the answer of the slow path
        assert prob.problem.value == pytest.approx(slow[2], abs=1e-9)


@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_forced_fallback_certifies_like_the_fast_path(method):
    model = tsf.examples.stabilization_example(8.0, 1.4)
    form = formulation(method, model, alpha=0.04)
    _backend.clear_cache()
    fast = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9)
    slow = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9,
                                      fast=False)
    assert fast.feasible == slow.feasible
    assert fast.margin == pytest.approx(slow.margin, abs=1e-7)
    assert set(fast.block_margins) == set(slow.block_margins)
    for name in ("K", "L", "P"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), atol=1e-4)


def test_fast_path_failure_falls_back(monkeypatch):
    # a fast path that cannot be set up (cvxpy internals changed) must not change answers
    model = tsf.examples.stabilization_example(8.0, 1.4)
    form = formulation("global", model, alpha=0.04)
    _backend.clear_cache()
    ref = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9)
    _backend.clear_cache()

    def broken(self, prob):
        raise RuntimeError("no ParamConeProg here")

    monkeypatch.setattr(_backend._FastPath, "__init__", broken)
    out = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9)
    prob = _backend.compiled(form)
    assert prob.fast is None and "ParamConeProg" in prob.fast_error
    assert out.feasible == ref.feasible
    assert out.margin == pytest.approx(ref.margin, abs=1e-7)


def test_cache_is_bounded_and_keyed_by_structure(monkeypatch):
    monkeypatch.setattr(_backend, "CACHE_SIZE", 3)
    _backend.clear_cache()
    fam = tsf.examples.stabilization_example
    for kw in ({"phi": 1.0}, {"phi": 0.0}, {"lower": [-1.0, 0.0], "upper": [0.0, 1.0]},
               {"phi": 1.0, "derivative_gain": False}, {"phi": 0.0, "derivative_gain": False}):
        # five structures (methods, or patterns of zeros of the vertices)
        tsf.design_global(fam(0.0, 1.0), 0.04, **kw)
    info = _backend.cache_info()
    assert info.size == 3 and info.misses == 5 and info.hits == 0
    for b in (1.0, 1.1, 1.2):  # same structure, new data: one compilation
        tsf.design_quadratic(fam(0.0, b))
    info = _backend.cache_info()
    assert info.misses == 6 and info.hits == 2 and info.size == 3
    assert tsf.designs.problem_cache_info() == info


def test_solver_exception_becomes_an_outcome():
    model = tsf.examples.stabilization_example(0.0, 1.0)
    form = formulation("quadratic", model)
    out = _backend.solve_and_certify(form, _backend.CLARABEL, {"no_such_option": 1},
                                     margin_tol=1e-9)
    assert out.status == "solver_error" and not out.feasible
    assert "solver failed" in out.message and np.isnan(out.K).all()


def test_no_solver_warning_escapes():
    model = tsf.examples.stabilization_example(10.0, 1.95)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tsf.design_global(model, 0.04, 1.0, solver="SCS", solver_options={"max_iters": 20})
        tsf.design_quadratic(model, solver_options={"max_iter": 2})


def test_acceptance_rule_strict_and_non_strict():
    spec = methods.get("local")
    out = _backend.Outcome("optimal", 0.0, 0.0, values={"x": 1}, family_margins={
        "theo_suff": -1e-6, "omega1": -1.0, "Q": 5e-8, "X": -1.0, "lyapQF": -1.0})
    out.block_margins = {tsf.lmis.BlockLabel("T", (0,), "T[0]>0", "theo_suff"): -1e-6}
    _backend._accept(out, spec, margin_tol=0.0, tol=1e-7)
    assert out.feasible and out.margin == -1e-6
    loose = _backend.Outcome("optimal", 0.0, 0.0, values={"x": 1}, family_margins={
        "theo_suff": -1e-6, "omega1": -1.0, "Q": 2e-7, "X": -1.0, "lyapQF": -1.0},
        block_margins=dict(out.block_margins))
    _backend._accept(loose, spec, margin_tol=0.0, tol=1e-7)
    assert not loose.feasible and "Q margin" in loose.message
    strict = _backend.Outcome("optimal", 0.0, 0.0, values={"x": 1}, family_margins={
        "theo_suff": -1e-10, "omega1": -1.0}, block_margins=dict(out.block_margins))
    _backend._accept(strict, spec, margin_tol=1e-9, tol=1e-7)
    assert not strict.feasible and "needs < -1e-09" in strict.message


def test_solver_name():
    assert _backend.solver_name(None) == "CLARABEL"
    assert _backend.solver_name("scs") == "SCS"
    with pytest.raises(ValueError, match="not installed"):
        _backend.solver_name("NOPE")
    with pytest.raises(TypeError, match="solver"):
        _backend.solver_name(3)


@pytest.mark.parametrize("method", ["global", "global-noL"])
def test_phi_sweep_reuses_one_compiled_problem_with_fresh_answers(method):
    """A sweep over phi (and over lower/upper) is re-solved through one compiled
    problem, and each answer is that of a problem compiled afresh for its bounds."""
    model = tsf.examples.stabilization_example(8.0, 1.4)
    noL = method == "global-noL"
    sweep = [{"phi": phi} for phi in (0.05, 0.5, 1.0, 2.0, 4.0, 8.0)]
    sweep += [{"lower": [-0.3, -1.5], "upper": [1.5, 0.3]},
              {"lower": [-2.0, -0.1], "upper": [0.1, 2.0]}]
    _backend.clear_cache()
    reused = [tsf.design_global(model, 0.04, derivative_gain=not noL, **kw) for kw in sweep]
    info = _backend.cache_info()
    assert info.misses == 1 and info.hits == len(sweep) - 1  # one pattern of zeros
    feasible = set()
    for kw, d in zip(sweep, reused):
        _backend.clear_cache()
        fresh = tsf.design_global(model, 0.04, derivative_gain=not noL, **kw)
        assert _backend.cache_info().misses == 1
        assert d.feasible == fresh.feasible
        feasible.add(d.feasible)
        assert d.margin == pytest.approx(fresh.margin, abs=1e-7)
        assert d.objective == pytest.approx(fresh.objective, abs=1e-7)
        for label, v in fresh.block_margins.items():
            assert d.block_margins[label] == pytest.approx(v, abs=1e-6)
    assert feasible == {True, False}  # the sweep crosses the frontier


def test_vertex_pattern_is_structure():
    """Polytopes with a different zero pattern get their own compiled problem."""
    model = tsf.examples.stabilization_example(0.0, 1.0)
    _backend.clear_cache()
    tsf.design_global(model, 0.04, 1.0)
    tsf.design_global(model, 0.04, lower=[-1.0, 0.0], upper=[0.0, 1.0])  # v = 0 possible
    tsf.design_global(model, 0.04, 0.0)  # one vertex, at 0
    assert _backend.cache_info().misses == 3


def assert_same_decision(early, full):
    """An early-stopped answer decides like the full solve and keeps part of its margin."""
    assert early.feasible == full.feasible
    if early.status == _backend.STOPPED_EARLY:
        assert early.feasible  # a stop that is not certified is solved again
        assert full.margin <= early.margin < -1e-9
        assert early.objective < 0
    else:  # never stopped (t* >= 0, or a margin too thin), or solved again
        assert early.margin == pytest.approx(full.margin, abs=1e-6)


@pytest.mark.parametrize("method, seed, size", CASES)
def test_direct_assembly_is_the_posed_problem(method, seed, size):
    """At random numbers, ``b - A x`` of the direct assembly is the box and the svec of
    ``t I - G`` for every block ``G`` the method poses, evaluated with numpy."""
    rng = np.random.default_rng(seed)
    form = formulation(method, random_model(rng, *size), alpha=float(rng.uniform(0.01, 1)))
    direct = _backend._Compiled(form).direct
    A, b, cones = direct.data(form.data)
    x = rng.normal(size=direct.nvar)
    slack = b - A @ x
    nx = direct.nx
    np.testing.assert_allclose(slack[:2 * nx], np.concatenate([1 - x[:nx], 1 + x[:nx]]))
    values = {}
    for k, spec in enumerate(direct.specs):
        val = direct.value(k, x)
        if spec.symmetric:
            val = (_backend._duplication(spec.shape[0]) @ val).reshape(spec.shape, order="F")
        values.setdefault(spec.name, []).append(val)
    values = {k: (np.stack(v) if len(v) > 1 or k in ("T", "S", "U", "M") else v[0])
              for k, v in values.items()}
    blocks = [G for fam in _certify.evaluate(form.method, values, form.data, *size).values()
              for _, G in fam]
    assert len(cones) == 1 + len(blocks)
    at, t = 2 * nx, x[nx]
    for G in blocks:
        s = G.shape[0]
        ii, jj, w = _certify.svec_index(s)
        S = t * np.eye(s) - 0.5 * (G + G.T)
        np.testing.assert_allclose(slack[at:at + len(ii)], w * S[ii, jj], atol=1e-12)
        at += len(ii)
    assert at == len(b)


@pytest.mark.parametrize("method, seed, size", CASES)
def test_direct_assembly_matches_cvxpy_problem_solve(method, seed, size):
    """Clarabel on the direct assembly and cvxpy's ``problem.solve`` give the same
    optimum and the same certified answer."""
    rng = np.random.default_rng(100 + seed)
    _backend.clear_cache()
    for _ in range(3):
        model = random_model(rng, *size)
        form = formulation(method, model, alpha=float(rng.uniform(0.01, 1.0)))
        direct = _backend.solve_and_certify(form, _backend.CLARABEL, {"early_stop": None},
                                            margin_tol=1e-9, direct=True)
        ref = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9,
                                         fast=False)
        assert direct.status == ref.status
        assert direct.objective == pytest.approx(ref.objective, abs=1e-7)  # t*
        assert direct.feasible == ref.feasible
        assert direct.margin == pytest.approx(ref.margin, abs=1e-6)
        early = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9,
                                           direct=True)  # the direct path's default stop
        assert_same_decision(early, ref)



def test_large_problems_are_assembled_directly_and_small_ones_compiled(monkeypatch):
    model = tsf.examples.stabilization_example(8.0, 1.4)
    small = _backend._Compiled(formulation("global", model))
    assert not small.auto_direct and small._problem is not None
    monkeypatch.setattr(_backend, "DIRECT_MIN_ENTRIES", 1)
    large = _backend._Compiled(formulation("global", model))
    assert large.auto_direct and large._problem is None  # cvxpy not compiled
    out = large.solve(large.form.data, _backend.CLARABEL, {}, early_stop=None)
    ref = small.solve(small.form.data, _backend.CLARABEL, {}, fast=False)
    assert out[0] == ref[0] and out[2] == pytest.approx(ref[2], abs=1e-7)
    assert large._problem is None


def test_direct_assembly_decides_like_cvxpy_across_the_frontier():
    """Along a line of the paper's (a, b) plane that crosses Theorem 2's frontier, the
    direct assembly and cvxpy's problem.solve certify the same designs."""
    seen = set()
    for b in (0.6, 1.0, 1.4, 1.8):
        model = tsf.examples.stabilization_example(10.0, b)
        form = formulation("global", model, alpha=0.04)
        direct = _backend.solve_and_certify(form, _backend.CLARABEL, {"early_stop": None},
                                            margin_tol=1e-9, direct=True)
        ref = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9,
                                         fast=False)
        assert direct.feasible == ref.feasible
        assert direct.margin == pytest.approx(ref.margin, abs=1e-6)
        early = _backend.solve_and_certify(form, _backend.CLARABEL, {}, margin_tol=1e-9,
                                           direct=True)
        assert_same_decision(early, ref)
        seen.add(ref.feasible)
    assert seen == {True, False}


# -- the early stop of the direct path --------------------------------------------------

def info(t, d, res=1e-9):
    from types import SimpleNamespace
    return SimpleNamespace(cost_primal=t, cost_dual=d, res_primal=res)


def test_early_stop_rule():
    rule = _backend.early_stop_rule(0.1)
    assert rule(info(-1.0, -1.05))                    # t < 0, gap 5 % of |t|
    assert not rule(info(-1.0, -1.2))                 # gap 20 % of |t|
    assert not rule(info(1e-3, 0.0))                  # t >= 0: never stopped
    assert not rule(info(0.0, 0.0))
    assert not rule(info(-1.0, -1.05, res=1e-4))      # not yet primal feasible
    assert _backend.early_stop_rule(1.0)(info(-1.0, -1.9))
    # the bounds are inclusive
    assert rule(info(-1.0, -1.0 - 0.1 * 1.0 + 1e-15))
    assert rule(info(-1.0, -1.05, res=_backend.EARLY_STOP_RES))
    assert not rule(info(-1.0, -1.05, res=2 * _backend.EARLY_STOP_RES))


@pytest.mark.parametrize("bad", [0, 0.0, -0.1, 1.5, np.float64(2.0), np.nan, True, "0.1",
                                 [0.1]])
def test_early_stop_option_is_validated(bad):
    model = tsf.examples.stabilization_example(8.0, 1.4)
    with pytest.raises(ValueError, match="early_stop"):
        tsf.design_global(model, 0.04, 1.0, solver_options={"early_stop": bad})


def test_early_stop_none_is_accepted_by_every_solver():
    assert _backend.early_stop_option({"early_stop": None, "eps_abs": 1e-5}, "SCS") == \
        (None, {"eps_abs": 1e-5})
    assert _backend.early_stop_option({}, "SCS") == ("default", {})


def test_sweeps_check_early_stop_before_any_task():
    calls = []

    def family(a, b):
        calls.append((a, b))
        return tsf.examples.stabilization_example(a, b)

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
    rho, rest = _backend.early_stop_option({"early_stop": good, "max_iter": 50},
                                           _backend.CLARABEL)
    assert rest == {"max_iter": 50}
    assert rho is None if good is None else rho == float(good)


def test_early_stop_is_clarabel_and_bounded_form_only():
    model = tsf.examples.stabilization_example(8.0, 1.4)
    with pytest.raises(ValueError, match="early_stop.*SCS"):
        tsf.design_global(model, 0.04, 1.0, solver="SCS",
                          solver_options={"early_stop": 0.1})
    with pytest.raises(ValueError, match="early_stop.*log det"):
        ex = tsf.examples.doa_example()
        tsf.design_local(ex.model, 0.006, 28.5, 0.83, ex.xbar, ex.zeta,
                         solver_options={"early_stop": 0.1})


def test_early_stop_on_small_problems_only_when_asked():
    model = tsf.examples.stabilization_example(8.0, 1.4)
    default = tsf.design_global(model, 0.04, 1.0)
    asked = tsf.design_global(model, 0.04, 1.0, solver_options={"early_stop": 1.0})
    assert default.status == "optimal" and default.feasible
    assert asked.status == _backend.STOPPED_EARLY and asked.feasible
    assert default.margin < asked.margin < 0


def test_uncertified_early_stop_is_solved_again(monkeypatch):
    """With margin_tol between the early point's margin and the optimum's, the early
    point fails the certificate; the full solve decides (and its time is added)."""
    form = formulation("global", tsf.examples.stabilization_example(8.0, 1.4), alpha=0.04)
    full = _backend.solve_and_certify(form, _backend.CLARABEL, {"early_stop": None},
                                      margin_tol=1e-9, direct=True)
    early = _backend.solve_and_certify(form, _backend.CLARABEL, {"early_stop": 1.0},
                                       margin_tol=1e-9, direct=True)
    assert full.feasible and early.feasible and early.status == _backend.STOPPED_EARLY
    assert full.margin < early.margin < 0
    tol = -0.5 * (full.margin + early.margin)
    runs = []
    run = _backend._run_clarabel

    def recorded(*args):
        out = run(*args)
        runs.append((args[-1], out[0], out[1]))  # (early_stop, status, solve_time)
        return out

    monkeypatch.setattr(_backend, "_run_clarabel", recorded)
    again = _backend.solve_and_certify(form, _backend.CLARABEL, {"early_stop": 1.0},
                                       margin_tol=tol, direct=True)
    assert [(r[0], r[1]) for r in runs] == [(1.0, _backend.STOPPED_EARLY),
                                            (None, full.status)]
    assert again.feasible and again.status == full.status
    assert again.margin == pytest.approx(full.margin, abs=1e-9)
    assert again.solve_time == pytest.approx(runs[0][2] + runs[1][2], rel=1e-12)


def test_early_stop_keeps_the_grid(monkeypatch):
    """On the direct path (forced for the paper's small example) the default early stop
    gives the same grid of verdicts as solving every point to Clarabel's tolerances."""
    monkeypatch.setattr(_backend, "DIRECT_MIN_ENTRIES", 1)
    _backend.clear_cache()
    a, b = np.linspace(-10, 10, 5), np.linspace(0.2, 2.0, 4)
    kw = {"methods": ("nullsum", "global-noL", "global"), "certify": False}
    early = tsf.regions.feasibility_grid(tsf.examples.stabilization_example, a, b, **kw)
    full = tsf.regions.feasibility_grid(tsf.examples.stabilization_example, a, b, **kw,
                                        solver_options={"early_stop": None})
    stopped = 0
    for m in kw["methods"]:
        np.testing.assert_array_equal(early.feasible[m], full.feasible[m])
        stopped += int((early.status[m] == _backend.STOPPED_EARLY).sum())
    assert stopped > 0  # the stop was used
    _backend.clear_cache()
