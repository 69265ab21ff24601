"""Tests of tsfuzzy.search (parameter searches).

Small searches on the paper's two examples: the results must be certified, the refinement
may only improve on the grid, and bad arguments raise errors that name them.
"""

import inspect
import re
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import search
from tsfuzzy.paper import examples

FAMILY = examples.stabilization_example
EX = examples.doa_example()


# -- best_alpha -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def alpha_search():
    return search.best_alpha(FAMILY, 10.0, "global", alphas=np.logspace(-2, 0, 5),
                             tol=1e-2, maxiter=6)


def test_best_alpha_is_certified_and_not_worse_than_grid(alpha_search):
    s = alpha_search
    assert s.certified and s.design.feasible and s.decrease_ok
    assert s.best_b_max >= s.grid_b_max
    assert s.best_b_max == pytest.approx(np.nanmax(s.b_max)) or s.refined
    assert s.design.alpha == pytest.approx(s.alpha)
    assert s.alphas[0] / 10 ** 0.5 <= s.alpha <= s.alphas[-1]


def test_best_alpha_grid_matches_frontier(alpha_search):
    s = alpha_search
    k = 2
    f = tsf.regions.frontier(FAMILY, [10.0], ["global"], tol=1e-2, alpha=s.alphas[k],
                             certify=False)
    assert s.b_max[k] == pytest.approx(f.b_max["global"][0])


def test_best_alpha_executor_gives_same_grid(alpha_search):
    with ThreadPoolExecutor(2) as ex:
        s = search.best_alpha(FAMILY, 10.0, "global", alphas=np.logspace(-2, 0, 5),
                              tol=1e-2, refine=False, executor=ex)
    np.testing.assert_allclose(s.b_max, alpha_search.b_max)
    assert not s.refined and s.alpha == s.grid_alpha


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"method": "quadratic"}, ValueError, "method"),
    ({"alphas": [0.1, -1.0]}, ValueError, "alphas"),
    ({"alphas": [1.0, 0.1]}, ValueError, "alphas"),
    ({"tol": 0.0}, ValueError, "tol"),
    ({"maxiter": 0}, ValueError, "maxiter"),
    ({"refine": "yes"}, TypeError, "refine"),
    ({"executor": 2}, TypeError, "executor"),
])
def test_best_alpha_rejects_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        search.best_alpha(FAMILY, 0.0, **kwargs)


# -- doa_area_search --------------------------------------------------------------------

@pytest.fixture(scope="module")
def doa_search():
    return search.doa_area_search(EX.model, EX.xbar, EX.zeta, alphas=[0.01, 0.03],
                                  phis=[6.0, 12.0], derivative_gain=False,
                                  max_evaluations=4, resolution=101, final_resolution=201)


def test_doa_search_is_certified_and_audited(doa_search):
    s = doa_search
    assert s.certified and s.design.feasible and s.audit.ok
    assert s.areas.shape == (2, 2)
    assert s.area >= s.grid_area
    assert s.n_grid == 4 and s.n_refine <= 4
    assert s.design.alpha == pytest.approx(s.best["alpha"])
    assert s.mus is None and s.best["mu"] is None
    assert s.final_area > 0


def test_doa_search_grid_matches_direct_design(doa_search):
    d = tsf.design_local(EX.model, alpha=0.03, phi=12.0, mu=None, xbar=EX.xbar, zeta=EX.zeta,
                         derivative_gain=False)
    area = tsf.doa.level_set(EX.model, d, EX.xbar, 101).area_polygon
    assert doa_search.areas[1, 1] == pytest.approx(area)


def test_doa_search_with_derivative_gain_grid_only():
    s = search.doa_area_search(EX.model, EX.xbar, EX.zeta, alphas=[0.006], phis=[28.5],
                               mus=[0.83], refine=False, resolution=101,
                               final_resolution=101)
    assert s.areas.shape == (1, 1, 1)
    assert s.certified and s.best == {"alpha": 0.006, "phi": 28.5, "mu": 0.83}
    assert s.refine_message == "" and s.n_refine == 0


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"mus": None}, ValueError, "mus"),
    ({"mus": [0.5, 1.0]}, ValueError, "mus"),
    ({"alphas": []}, ValueError, "alphas"),
    ({"phis": [0.0, 1.0]}, ValueError, "phis"),
    ({"method": "BFGS"}, ValueError, "method"),
    ({"max_evaluations": 0}, ValueError, "max_evaluations"),
    ({"resolution": 100}, ValueError, "resolution"),
    ({"bounds": [(0, 1)]}, ValueError, "bounds"),
    ({"derivative_gain": 1}, TypeError, "derivative_gain"),
    ({"executor": "pool"}, TypeError, "executor"),
])
def test_doa_search_rejects_bad_input(kwargs, exc, match):
    args = {"alphas": [0.006], "phis": [28.5], "mus": [0.83]}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        search.doa_area_search(EX.model, EX.xbar, EX.zeta, **args)


def test_doa_search_rejects_bad_zeta():
    with pytest.raises(ValueError, match="zeta"):
        search.doa_area_search(EX.model, EX.xbar, EX.zeta[:1], alphas=[0.01], phis=[10.0],
                               derivative_gain=False)


# -- documentation -------------------------------------------------------------------------

@pytest.mark.parametrize("fn", [search.best_alpha, search.doa_area_search, search.largest_phi,
                                tsf.regions.feasibility_grid, tsf.designs.design_method])
def test_docstrings_document_every_argument(fn):
    doc = inspect.getdoc(fn)
    for name in inspect.signature(fn).parameters:
        assert name in doc, (fn.__name__, name)


# -- largest_phi ------------------------------------------------------------------------------

def test_largest_phi_brackets_and_certifies():
    model = FAMILY(10.0, 1.5)
    s = search.largest_phi(model, "global", alpha=0.04, bracket=(0.1, 100.0), rtol=1e-2)
    assert s.status == "bracketed" and s.certified and s.all_certified
    assert s.phi_hi / s.phi_max <= 1.01
    assert tsf.design_global(model, alpha=0.04, phi=s.phi_max).feasible
    at_hi = tsf.design_global(model, alpha=0.04, phi=s.phi_hi)
    assert at_hi.verdict == "infeasible"
    # the kind reported is the one of the certificate at phi_hi
    assert s.kind_hi == at_hi.infeasibility.kind and s.kind_hi in ("exact", "bounded")
    below = search.largest_phi(FAMILY(10.0, 1.9), "global", alpha=0.04, bracket=(0.1, 1.0))
    assert below.status == "below" and below.design is None
    assert (below.kind_hi != "") == (below.phi_hi == below.phi_hi)  # a kind iff certified


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"method": "quadratic"}, ValueError, "method"),
    ({"alpha": 0.0}, ValueError, "alpha"),
    ({"bracket": (1.0, 0.5)}, ValueError, "bracket"),
    ({"rtol": -1.0}, ValueError, "rtol"),
])
def test_largest_phi_rejects_bad_input(kwargs, exc, match):
    args = {"method": "global", "alpha": 0.04}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        search.largest_phi(FAMILY(0.0, 1.0), **args)


# -- brackets wider than asked (issue 38, item 6) --------------------------------------------
#
# A fake condition, feasible up to 1, undecided on (1, 1.1], certified infeasible above:
# a bisection to a tolerance finer than the undecided band ends with a certified bracket
# wider than asked, and every search says so (``wide``, ``note``) while its status stays
# "bracketed" (both ends certified).

def _fake_design(x, edge=1.0, band=0.1):
    verdict = ("feasible" if x <= edge else "undecided" if x <= edge + band
               else "infeasible")
    return SimpleNamespace(verdict=verdict, feasible=verdict == "feasible",
                           infeasibility=SimpleNamespace(kind="exact"), solve_time=0.0,
                           message="")


@pytest.fixture
def fake_conditions(monkeypatch):
    """``design_method`` answers the fake condition at the parameter the search moves:
    ``phi`` (largest_phi), ``gain_bound`` (feasible above 1 / 1.1 in ``1 / k``),
    ``decay_rate``, or the ``b`` of the family (frontier, best_alpha)."""
    last = {}

    def design_method(method, model, **kw):
        if "gain_bound" in kw:
            return _fake_design(1.0 / kw["gain_bound"])
        if "decay_rate" in kw:
            return _fake_design(kw["decay_rate"])
        return _fake_design(last["b"] if "b" in last else kw["phi"])

    def family(a, b):
        last["b"] = float(b)
        return FAMILY(0.0, 1.0)

    monkeypatch.setattr(tsf.designs, "design_method", design_method)
    monkeypatch.setattr(search, "check_decrease", lambda d, **kw: SimpleNamespace(ok=True))
    return family, last


def test_certified_bisection_says_when_its_bracket_is_wider_than_asked():
    from tsfuzzy._sweep import certified_bisection

    half = lambda a, b: 0.5 * (a + b)
    wide = certified_bisection(_fake_design, 0.0, 4.0, split=half,
                               narrow=lambda a, b: b - a <= 1e-3)
    assert wide.status == "bracketed" and wide.wide
    assert wide.hi - wide.lo > 1e-3 and wide.inside >= 1
    assert wide.inside <= wide.undecided
    tight = certified_bisection(_fake_design, 0.0, 4.0, split=half,
                                narrow=lambda a, b: b - a <= 0.5)
    assert tight.status == "bracketed" and not tight.wide and tight.inside == 0
    assert tight.hi - tight.lo <= 0.5
    for res in (certified_bisection(_fake_design, 0.0, 1.05, split=half,
                                    narrow=lambda a, b: b - a <= 1e-3),  # unbracketed
                certified_bisection(_fake_design, 0.0, 0.5, split=half,
                                    narrow=lambda a, b: b - a <= 1e-3)):  # above
        assert not res.wide and res.inside == 0


def test_largest_phi_says_when_undecided_designs_leave_its_bracket_wider(fake_conditions):
    res = search.largest_phi(FAMILY(0.0, 1.0), "global", alpha=0.04, bracket=(0.5, 4.0),
                             rtol=1e-2)
    assert res.status == "bracketed" and res.certified and res.n_undecided >= 1
    assert res.phi_hi / res.phi_max > 1.01 and res.wide
    assert "wider than asked" in res.note and "phi_hi / phi_max - 1 = 0.41" in res.note
    assert "> rtol = 0.01" in res.note
    assert "undecided design" in res.note and "wide=True" in repr(res)
    assert res.message == ""  # certified: the note is not a failure
    found = re.search(r"\[([-\d.e]+), ([-\d.e]+)\] of phi", res.note)
    assert found and float(found.group(1)) == pytest.approx(res.phi_max, rel=1e-2)
    assert float(found.group(2)) == pytest.approx(res.phi_hi, rel=1e-2)
    tight = search.largest_phi(FAMILY(0.0, 1.0), "global", alpha=0.04,
                               bracket=(0.5, 4.0), rtol=1.0)
    assert tight.status == "bracketed" and not tight.wide and tight.note == ""
    assert tight.phi_hi / tight.phi_max <= 2.0


def test_specification_searches_say_when_their_bracket_is_wider(fake_conditions):
    model = FAMILY(0.0, 1.0)
    rate = search.largest_decay_rate(model, "quadratic", bracket=(0.0, 4.0), rtol=1e-3)
    assert rate.status == "bracketed" and rate.wide and rate.limit - rate.best > 1e-3
    assert "of decay_rate" in rate.note and "max(atol, rtol * limit)" in rate.note
    gain = search.smallest_gain_bound(model, "quadratic", bracket=(0.1, 10.0), rtol=1e-3)
    assert gain.status == "bracketed" and gain.wide and gain.best / gain.limit > 1.001
    assert "best / limit - 1 = 0.155 > rtol = 0.001" in gain.note
    loose = search.largest_decay_rate(model, "quadratic", bracket=(0.0, 4.0), rtol=0.5)
    assert loose.status == "bracketed" and not loose.wide and loose.note == ""


def test_frontier_and_best_alpha_say_when_a_bracket_is_wider(fake_conditions):
    family, _ = fake_conditions
    f = tsf.regions.frontier(family, [0.0, 1.0], ["global"], bracket=(0.5, 2.0), tol=1e-3,
                             certify=False)
    assert list(f.status["global"]) == ["bracketed", "bracketed"]
    assert f.wide["global"].all() and (f.n_inside["global"] >= 1).all()
    assert np.all(f.b_hi["global"] - f.b_lo["global"] > f.tol)
    assert repr(f).startswith("Frontier(2 values of a")
    res = search.best_alpha(family, 0.0, "global", alphas=[0.01, 0.1], refine=False,
                            bracket=(0.5, 2.0), tol=1e-3)
    assert res.wide and res.n_wide == 2 and "tol = 0.001" in res.note
    assert "b_hi - b_lo" in res.note and "of b_max at alpha" in res.note
    tight = tsf.regions.frontier(family, [0.0], ["global"], bracket=(0.5, 2.0), tol=0.5,
                                 certify=False)
    assert not tight.wide["global"][0] and tight.n_inside["global"][0] == 0
