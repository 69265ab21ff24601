"""The Farkas certificate of infeasibility (tsfuzzy._certify.farkas) and the three verdicts.

* on small LMIs with a known multiplier, and on feasible LMIs (it must never certify,
  whatever multipliers it is given);
* on the paper's example across Theorem 2's frontier and on random problems of every
  method (every path: fast, cvxpy, direct; Clarabel and SCS);
* bad multipliers (none, NaN, wrong shapes) give "undecided" with a reason, never an
  exception;
* the verdicts through grids, frontiers and the phi search.
"""

import numpy as np
import pytest
from test_solve import formulation, opts, random_model

import tsfuzzy as tsf
from tsfuzzy import _certify, _coefficients, _solve, methods
from tsfuzzy.paper import examples
from tsfuzzy.results import DESIGN_VERDICTS, FEASIBLE, INFEASIBLE, NO_MARGIN, UNDECIDED

FAMILY = examples.stabilization_example


def coefficients(*blocks, strict=None):
    """Coefficients of blocks given as lists ``[F_0, F_1, ..., F_nx]`` of matrices."""
    tensors = [np.stack([np.asarray(F, dtype=float) for F in b]) for b in blocks]
    return _coefficients.Coefficients(tensors, [True] * len(blocks) if strict is None else strict)


# -- small LMIs with known answers ----------------------------------------------------------

def test_known_multiplier_certifies_an_infeasible_pair():
    """x I < 0 and -x diag(1, 2) < 0 have no solution; Z = (I, I/2)-like multipliers
    with tr Z1 = tr(diag(1, 2) Z2) prove it."""
    I, O = np.eye(2), np.zeros((2, 2))
    coef = coefficients([O, I], [O, -np.diag([1.0, 2.0])])
    cert = _certify.farkas(coef, [np.eye(2), np.diag([1.0, 0.5])])
    assert cert.certified, cert.message
    assert cert.min_eig > cert.delta >= 0 and cert.residual < 1e-15
    # a perturbed multiplier (as from a solver) is projected back onto the equations
    noisy = [np.eye(2) + 1e-7, np.diag([1.0, 0.5]) - 1e-7]
    assert _certify.farkas(coef, noisy).certified


def test_a_zero_multiplier_on_a_block_is_allowed():
    """Three blocks, the third irrelevant: its zero multiplier is dropped from the
    support and the certificate still holds."""
    I, O = np.eye(2), np.zeros((2, 2))
    coef = coefficients([O, I], [O, -I], [O, 3 * I])
    cert = _certify.farkas(coef, [I, I, np.zeros((2, 2))])
    assert cert.certified and cert.blocks == 2


@pytest.mark.parametrize("seed", range(20))
def test_never_certifies_a_feasible_lmi(seed):
    """Blocks that x = -1 satisfies strictly: no multiplier, however chosen (random PSD,
    random symmetric, the identity), may pass."""
    rng = np.random.default_rng(seed)
    nx, s = 3, 3
    blocks = []
    for _ in range(4):
        F = [np.zeros((s, s))] + [rng.normal(size=(s, s)) for _ in range(nx)]
        F = [0.5 * (G + G.T) for G in F]
        total = sum(F[1:])  # F(-1, -1, -1) = -total must be < 0
        shift = np.linalg.eigvalsh(total).min() - 1.0
        F[1] = F[1] - shift * np.eye(s)  # now total > 0, so x = -(1, 1, 1) is feasible
        blocks.append(F)
    coef = coefficients(*blocks)
    x = -np.ones(nx)
    assert all(np.linalg.eigvalsh(sum(x[j] * F[1 + j] for j in range(nx))).max() < 0
               for F in blocks)
    for _ in range(5):
        duals = []
        for _ in blocks:
            G = rng.normal(size=(s, s))
            duals.append(G @ G.T)
        assert not _certify.farkas(coef, duals).certified
    assert not _certify.farkas(coef, [np.eye(s)] * 4).certified


def test_constant_terms_are_bounded():
    """x <= -1 and x >= 1 (1-by-1 blocks x + 1 <= 0, 1 - x <= 0... posed strictly) have
    no solution; the certificate needs sum <Z, F0> >= 0, which Z = (1, 1) gives (2)."""
    coef = coefficients([[[1.0]], [[1.0]]], [[[1.0]], [[-1.0]]])
    cert = _certify.farkas(coef, [np.eye(1), np.eye(1)])
    assert cert.certified and cert.constant > 0
    # x <= 1 and x >= -1 are feasible: the same multipliers give sum <Z, F0> = -2 < 0
    feasible = coefficients([[[-1.0]], [[1.0]]], [[[-1.0]], [[-1.0]]])
    cert = _certify.farkas(feasible, [np.eye(1), np.eye(1)])
    assert not cert.certified and "constant" in cert.message


def test_non_strict_blocks_alone_do_not_certify():
    """x <= 0 and x >= 0 posed non-strictly are feasible (x = 0): multipliers on
    non-strict blocks only prove nothing."""
    coef = coefficients([[[0.0]], [[1.0]]], [[[0.0]], [[-1.0]]], strict=[False, False])
    cert = _certify.farkas(coef, [np.eye(1), np.eye(1)])
    assert not cert.certified and "non-strict" in cert.message
    mixed = coefficients([[[0.0]], [[1.0]]], [[[0.0]], [[-1.0]]], strict=[True, False])
    assert _certify.farkas(mixed, [np.eye(1), np.eye(1)]).certified


@pytest.mark.parametrize("duals, match", [
    (None, "no dual"),
    ([np.eye(2)], "1 dual multipliers for 2 blocks"),
    ([np.eye(2), None], "no dual multiplier for block"),
    ([np.eye(2), np.eye(3)], "shape"),
    ([np.eye(2), np.full((2, 2), np.nan)], "NaN"),
    ([np.zeros((2, 2)), np.zeros((2, 2))], "zero"),
    ([-np.eye(2), -np.eye(2)], "zero or not positive"),
])
def test_bad_multipliers_are_undecided_with_a_reason(duals, match):
    I, O = np.eye(2), np.zeros((2, 2))
    cert = _certify.farkas(coefficients([O, I], [O, -I]), duals)
    assert not cert.certified
    assert match in cert.message


def test_coefficients_reject_bad_tensors():
    with pytest.raises(ValueError, match="at least one block"):
        _coefficients.Coefficients([], [])
    with pytest.raises(ValueError, match="shape"):
        _coefficients.Coefficients([np.zeros((2, 2, 2)), np.zeros((3, 2, 2))], [True, True])
    with pytest.raises(ValueError, match="strict"):
        _coefficients.Coefficients([np.zeros((2, 2, 2))], [True, True])


@pytest.mark.parametrize("method, seed, size", [(m, s, z) for m in methods.REGION_METHODS
                                                for s, z in ((0, (2, 2, 1)), (1, (3, 2, 2)))])
def test_coefficients_are_the_blocks(method, seed, size):
    """At random decision coordinates, F0 + sum x_j F_j (the coefficient rows) is the
    svec of every block the method poses, evaluated with numpy."""
    rng = np.random.default_rng(seed)
    form = formulation(method, random_model(rng, *size), alpha=0.2)
    coef = _coefficients.Coefficients.of_method(form.method, form.data, *size)
    x = rng.normal(size=coef.nx)
    svecs = coef.b0 + coef.A @ x
    V = _coefficients.affine_variables(form.method.variables(*size))
    values = {k: (np.stack([e.c[0] + np.tensordot(x, e.c[1:], axes=1) for e in v])
                  if isinstance(v, list) else v.c[0] + np.tensordot(x, v.c[1:], axes=1))
              for k, v in V.items()}
    blocks = [G for fam in _certify.evaluate(form.method, values, form.data, *size).values()
              for _, G in fam]
    assert len(blocks) == len(coef.sizes)
    for k, G in enumerate(blocks):
        ii, jj, w = _coefficients.svec_index(G.shape[0])
        np.testing.assert_allclose(svecs[coef.offsets[k]:coef.offsets[k + 1]],
                                   w * (0.5 * (G + G.T))[ii, jj], atol=1e-12)


# -- designs of the paper's example ---------------------------------------------------------

@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_far_side_of_the_paper_frontier_is_certified_infeasible(method):
    """At a = 10: certified feasible 0.02 below each method's frontier, certified
    infeasible 0.02 above it, on the fast, cvxpy and direct paths."""
    f = tsf.regions.frontier(FAMILY, [10.0], [method], bracket=(0.3, 2.0), tol=0.005,
                             certify=False)
    assert f.status[method][0] == "bracketed"
    b_lo, b_hi = f.b_lo[method][0], f.b_hi[method][0]
    assert b_hi - b_lo <= 0.01
    below = tsf.designs.design_method(method, FAMILY(10.0, b_lo - 0.02), alpha=0.04, phi=1.0)
    assert below.verdict == FEASIBLE and below.infeasibility is None
    for path in ("fast", "cvxpy", "direct"):
        form = formulation(method, FAMILY(10.0, b_hi + 0.02), alpha=0.04)
        out = _solve.solve_and_certify(form, opts(path=path), margin_tol=1e-9)
        assert out.path == path
        assert out.verdict == INFEASIBLE, (path, out.message)
        assert out.infeasibility.certified and out.infeasibility.min_eig > 0
        assert out.message.startswith("certified infeasible")


@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_multipliers_of_a_feasible_design_never_certify(method):
    """The duals Clarabel returns at a feasible point, fed to the check, must fail."""
    form = formulation(method, FAMILY(0.0, 1.0), alpha=0.04)
    for path in ("fast", "direct"):
        prob = _solve.compiled(form)
        answer = prob.solve(form.data, opts(path=path, early_stop=None))
        duals = answer.duals
        assert duals is not None and answer.objective < 0  # t* < 0: feasible
        coef = _coefficients.Coefficients.of_method(form.method, form.data, form.r, form.n,
                                               form.m)
        assert not _certify.farkas(coef, duals).certified


@pytest.mark.parametrize("method", methods.REGION_METHODS)
def test_random_problems_are_decided_and_never_both(method):
    """Random r = 2..3, n = 2..3 models: every verdict is one of the three; a certified
    infeasible problem has t* >= 0 in Clarabel's bounded form and SCS never certifies it
    feasible (SCS, through cvxpy, on the first certified infeasible model of each size);
    most problems are decided."""
    rng = np.random.default_rng(7)
    counts = dict.fromkeys(DESIGN_VERDICTS, 0)
    scs_sizes = set()
    for k in range(12):
        size = ((2, 2, 1), (3, 2, 1), (2, 3, 1), (3, 3, 2))[k % 4]
        form = formulation(method, random_model(rng, *size), alpha=0.1)
        out = _solve.solve_and_certify(form, opts(), margin_tol=1e-9)
        counts[out.verdict] += 1
        if out.verdict == INFEASIBLE:
            assert out.objective > -1e-7
            if size in scs_sizes:
                continue
            scs_sizes.add(size)
            scs_form = _solve.Formulation(form.method, form.r, form.n, form.m, form.data,
                                          form.parameters, form.structure, svec=False)
            scs = _solve.solve_and_certify(scs_form, _solve.SolveOptions.parse("SCS"),
                                           margin_tol=1e-9)
            assert scs.verdict != FEASIBLE
        elif out.verdict == FEASIBLE:
            assert out.objective < 0
    assert counts[INFEASIBLE] >= 3 and counts[UNDECIDED] <= 2, counts


def test_scs_verdicts_are_certified_and_agree_with_clarabel():
    """SCS's answers go through the same two certificates: every verdict SCS's numbers
    certify is Clarabel's too (SCS's inaccurate duals may leave points undecided)."""
    seen = set()
    for method in methods.REGION_METHODS:
        for a, b in ((0.0, 1.0), (10.0, 2.0), (10.0, 0.6)):
            d = tsf.designs.design_method(method, FAMILY(a, b), alpha=0.04, phi=1.0, solver="SCS")
            ref = tsf.designs.design_method(method, FAMILY(a, b), alpha=0.04, phi=1.0)
            assert ref.verdict != UNDECIDED
            assert d.verdict in (ref.verdict, UNDECIDED), (method, a, b, d.message)
            seen.add(d.verdict)
    assert FEASIBLE in seen


def test_design_verdict_fields():
    d = tsf.design_global(FAMILY(10.0, 2.0), alpha=0.04, phi=1.0)
    assert d.verdict == INFEASIBLE and not d.feasible
    assert isinstance(d.infeasibility, tsf.results.FarkasCertificate)
    assert "certified infeasible" in d.message and "verdict='infeasible'" in repr(d)
    ok = tsf.design_global(FAMILY(10.0, 1.0), alpha=0.04, phi=1.0)
    assert ok.verdict == FEASIBLE and ok.feasible and ok.infeasibility is None


def test_solver_error_is_undecided():
    d = tsf.design_global(FAMILY(10.0, 2.0), alpha=0.04, phi=1.0, solver_options={"max_iter": 1})
    assert d.verdict in (UNDECIDED, INFEASIBLE)
    def broken(*args, **kwargs):
        raise RuntimeError("the solver crashed")

    _solve.clear_cache()
    real = _solve.fast_path.run_clarabel
    _solve.fast_path.run_clarabel = broken
    try:
        bad = _solve.solve_and_certify(formulation("global", FAMILY(10.0, 2.0)), opts(),
                                       margin_tol=1e-9)
    finally:
        _solve.fast_path.run_clarabel = real
        _solve.clear_cache()
    assert bad.status == "solver_error" and bad.verdict == UNDECIDED
    assert "no dual multipliers" in bad.message


def test_local_designs_are_feasible_or_undecided(design_l):
    assert design_l.verdict == FEASIBLE
    ex = examples.doa_example()
    d = tsf.design_local(ex.model, xbar=ex.xbar, zeta=ex.zeta, alpha=0.006, phi=500.0,
                         mu=0.83)
    assert not d.feasible and d.verdict == UNDECIDED and d.infeasibility is None


# -- verdicts through grids, frontiers and searches ------------------------------------------

def test_grid_records_the_verdict_of_every_point():
    g = tsf.regions.feasibility_grid(FAMILY, [0.0, 10.0], [1.0, 1.6, 2.0], certify=False)
    for m in g.methods:
        assert set(np.unique(g.verdict[m])) <= set(DESIGN_VERDICTS)
        np.testing.assert_array_equal(g.verdict[m] == FEASIBLE, g.feasible[m])
        assert sum(g.counts(m).values()) == 6
        np.testing.assert_array_equal(g.undecided(m), g.verdict[m] == UNDECIDED)
    assert g.verdict["quadratic"][1, 2] == INFEASIBLE
    assert g.verdict["global"].tolist() == [[FEASIBLE, INFEASIBLE, INFEASIBLE],
                                            [FEASIBLE, FEASIBLE, INFEASIBLE]]


def test_frontier_is_a_certified_bracket(monkeypatch):
    f = tsf.regions.frontier(FAMILY, [0.0, 10.0], ["quadratic", "global"], tol=0.01,
                             certify=False)
    for m in f.methods:
        for i, a in enumerate(f.a):
            assert f.status[m][i] == "bracketed"
            assert tsf.designs.design_method(m, FAMILY(a, f.b_lo[m][i]), alpha=0.04, phi=1.0).verdict \
                == FEASIBLE
            assert tsf.designs.design_method(m, FAMILY(a, f.b_hi[m][i]), alpha=0.04, phi=1.0).verdict == \
                INFEASIBLE
        assert f.n_undecided[m].shape == (2,)
    # undecided points are never taken as the upper end: with every non-feasible
    # verdict made undecided, no bracket is certified
    real = tsf.designs.design_method

    def undecided(*args, **kwargs):
        d = real(*args, **kwargs)
        if d.verdict == INFEASIBLE:
            import dataclasses
            d = dataclasses.replace(d, verdict=UNDECIDED)
        return d

    monkeypatch.setattr(tsf.designs, "design_method", undecided)
    g = tsf.regions.frontier(FAMILY, [10.0], ["global"], tol=0.05, certify=False)
    assert g.status["global"][0] == "unbracketed" and np.isnan(g.b_hi["global"][0])
    assert 1 <= g.n_undecided["global"][0] < g.n_designs
    below = tsf.regions.frontier(FAMILY, [10.0], ["global"], bracket=(3.0, 4.0),
                                 certify=False)
    assert below.status["global"][0] == "below" and below.verdict_low["global"][0] == \
        UNDECIDED and np.isnan(below.b_hi["global"][0])


def test_largest_phi_is_a_certified_bracket():
    model = FAMILY(8.0, 1.4)
    res = tsf.search.largest_phi(model, "global", alpha=0.04, bracket=(2.0, 8.0), rtol=0.05)
    assert res.status == "bracketed" and res.n_undecided >= 0
    assert tsf.design_global(model, alpha=0.04, phi=res.phi_hi).verdict == INFEASIBLE
    assert tsf.design_global(model, alpha=0.04, phi=res.phi_max).verdict == FEASIBLE


def test_singular_multipliers_are_certified_on_the_reduced_blocks():
    """On chapter 7's three-rule model the quadratic PDC's multipliers are singular (rank
    one on most blocks): no Z_k is proven positive definite, and the blocks restricted to
    the range of the multipliers have near-dependencies (no exact certificate), but they
    give a bounded one with eps below the acceptance margin."""
    A0, A1 = np.array([[-1.0, -3.0], [3.0, 1.0]]), np.array([[0.0, 2.0], [-2.0, 0.0]])
    B0, B1 = np.array([[2.0], [1.0]]), np.array([[-2.0], [-3.0]])
    model = tsf.TSModel([A0 + z * A1 for z in (-1.0, 0.0, 1.0)],
                        [B0 + z * B1 for z in (-1.0, 0.0, 1.0)])
    d = tsf.design_quadratic(model)
    cert = d.infeasibility
    assert d.verdict == NO_MARGIN and cert.reduced and cert.kind == "bounded"
    assert 0 < cert.eps <= 1e-9
    # the certificate, in the blocks' coordinates, satisfies the equations: re-checked
    # with numpy at every decision coordinate of the quadratic design
    Z = dict(cert.multipliers)
    r, n, m = model.r, model.n, model.m
    directions = []
    for i in range(n):
        for j in range(i, n):
            X = np.zeros((n, n))
            X[i, j] = X[j, i] = 1.0
            directions.append({"X": X, "M": np.zeros((r, m, n))})
    for idx in np.ndindex(r, m, n):
        M = np.zeros((r, m, n))
        M[idx] = 1.0
        directions.append({"X": np.zeros((n, n)), "M": M})
    # the multipliers are reported for the blocks as given, the proof was made on the
    # blocks normalised by powers of two: the pairing is the same, the scale is that of
    # the normalised multipliers at total trace 1
    coef = _solve.normalised(_coefficients.Coefficients.of_method(
        methods.get("quadratic"), methods.model_data(model, None), r, n, m))
    Zn = _solve.to_normalised([Z[label] for label in coef.labels], coef.shifts, coef.sizes)
    scale = 1.0 / sum(float(np.trace(W)) for W in Zn)
    for v in directions:
        total = sum(np.sum(Z[label] * G)
                    for label, G in tsf.evaluate_blocks("quadratic", model, v))
        assert abs(scale * total) < 1e-9
    assert all(np.linalg.eigvalsh(Zk).min() > -1e-12 for Zk in Z.values())
    assert sum(np.trace(Zk) for Zk in Z.values()) > 0.5


def test_coefficient_map_matches_direct_evaluation():
    """The map from the parameter data to the coefficients (sweeps of small problems)
    gives the coefficients a direct evaluation gives, and refuses other constants."""
    rng = np.random.default_rng(3)
    for method in methods.REGION_METHODS:
        # the quadratic design has no alpha (its data hold alpha A_i = 0 as constants)
        first, second = (None, None) if method == "quadratic" else (0.3, 0.7)
        form = formulation(method, random_model(rng, 2, 2, 1), alpha=first)
        cmap = _coefficients.CoefficientMap(form.method, form.data, form.parameters, 2, 2, 1)
        other = formulation(method, random_model(rng, 2, 2, 1), alpha=second)
        assert cmap.matches(other.data)
        got = cmap(other.data)
        ref = _coefficients.Coefficients.of_method(other.method, other.data, 2, 2, 1)
        np.testing.assert_allclose(np.asarray(got.A), np.asarray(ref.A), atol=1e-13)
        np.testing.assert_allclose(got.b0, ref.b0, atol=1e-13)
    g = formulation("global", random_model(rng, 2, 2, 1))
    cmap = _coefficients.CoefficientMap(g.method, g.data, g.parameters, 2, 2, 1)
    moved = dict(g.data, vertices=2 * g.data["vertices"])  # another constant
    assert not cmap.matches(moved)
    with pytest.raises(ValueError, match="constants"):
        cmap(moved)


def test_sweeps_use_the_coefficient_map_and_keep_their_verdicts(monkeypatch):
    """From the third design of one compiled problem on, the coefficients come from the
    map; the verdicts are those of direct evaluation."""
    tsf.clear_problem_cache()
    bs = (1.9, 1.95, 2.0, 1.92, 1.97)
    mapped = [tsf.design_global(FAMILY(10.0, b), alpha=0.04, phi=1.0).verdict for b in bs]
    monkeypatch.setattr(_solve.problem, "COEF_MAP_AFTER", 10 ** 9)
    tsf.clear_problem_cache()
    direct = [tsf.design_global(FAMILY(10.0, b), alpha=0.04, phi=1.0).verdict for b in bs]
    assert mapped == direct and set(direct) == {INFEASIBLE}


def test_certified_bisection_never_takes_undecided_for_infeasible():
    """A fake condition: feasible below 1, undecided in (1, 1.1], infeasible above."""
    from types import SimpleNamespace

    from tsfuzzy._sweep import certified_bisection

    def design(x):
        v = FEASIBLE if x <= 1.0 else (UNDECIDED if x <= 1.1 else INFEASIBLE)
        return SimpleNamespace(verdict=v, feasible=v == FEASIBLE)

    res = certified_bisection(design, 0.0, 4.0, split=lambda a, b: 0.5 * (a + b),
                              narrow=lambda a, b: b - a <= 1e-3)
    assert res.status == "bracketed" and res.verdict_low == FEASIBLE
    assert 1.0 - 1e-3 <= res.lo <= 1.0 and 1.1 < res.hi <= 1.25  # 1.125 here
    assert res.undecided >= 1 and res.design.feasible
    only_undecided = certified_bisection(design, 0.0, 1.05, split=lambda a, b: 0.5 * (a + b),
                                         narrow=lambda a, b: b - a <= 1e-3)
    assert only_undecided.status == "unbracketed" and np.isnan(only_undecided.hi)
    below = certified_bisection(design, 2.0, 3.0, split=lambda a, b: 0.5 * (a + b),
                                narrow=lambda a, b: b - a <= 1e-3)
    assert (below.status, below.hi, below.design, below.n) == ("below", 2.0, None, 1)
    above = certified_bisection(design, 0.0, 0.5, split=lambda a, b: 0.5 * (a + b),
                                narrow=lambda a, b: b - a <= 1e-3)
    assert (above.status, above.lo) == ("above", 0.5) and np.isnan(above.hi)
