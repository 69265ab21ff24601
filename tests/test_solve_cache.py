"""The cache of compiled problems is bounded in bytes (tsfuzzy._solve.cache).

* :func:`~tsfuzzy._solve.cache.nbytes` (a walk of the object graph) counts an array's
  buffer once, whoever holds it or a view of it, and what the containers around it
  hold; :func:`~tsfuzzy._solve.cache.buffer_bytes` (what the parts of a compiled problem
  count when they are built) does the same for arrays, sparse matrices and containers;
* :class:`~tsfuzzy._solve.cache.LRUCache` drops the least recently used entries past
  its budget in bytes (never the most recently used), reads the size a value reports
  (``nbytes()``) at every access and never walks such a value, walks a value that does
  not report its size when it is stored and at its 1st, 2nd, 4th, ... hit (only with
  other entries held), and counts its evictions;
* a compiled problem reports a size within a stated factor of the walk, for the
  structures of the designs (Theorem 2 on its fast and direct paths, the quadratic PDC
  design, Theorem 3, a problem not yet compiled by cvxpy), and larger once it has built
  its parts; a sweep with another entry cached walks nothing;
* on real designs, a budget smaller than three structures keeps the cache within it,
  a dropped structure is compiled again and answers as before, and the budget is set
  by :func:`tsfuzzy.set_problem_cache_limits` or, at import, by the environment.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from scipy import sparse

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy._solve.cache import LRUCache, buffer_bytes, nbytes, reports_size
from tsfuzzy._solve.problem import Compiled
from tsfuzzy.paper import examples

MB = 2**20
#: The reported size of a compiled problem is within this factor of the walk (either
#: way); the estimates of cvxpy's problems were fitted within 0.86-1.21.
REPORTED_FACTOR = 1.5


def test_nbytes_counts_each_buffer_once():
    a = np.zeros(10_000)  # 80 kB
    alone = nbytes(a)
    assert 80_000 <= alone < 81_000
    # the same array twice, and a view of it: still one buffer
    assert nbytes([a, a, a[:10], {"again": a.T}]) < alone + 2_000
    b = np.ones(10_000)
    assert nbytes([a, b]) >= 160_000
    # an object's attributes and a dict's values are walked
    class Holder:
        def __init__(self):
            self.parts = {"x": a, "y": [b]}

    assert nbytes(Holder()) >= 160_000


def test_buffer_bytes_counts_each_buffer_once():
    a = np.zeros(10_000)  # 80 kB
    alone = buffer_bytes(a)
    assert 80_000 <= alone < 81_000
    assert buffer_bytes([a, a, a[:10], {"again": a.T}]) < alone + 1_000
    assert buffer_bytes(a, a[::2]) == alone  # several objects: shared buffers once
    M = sparse.random(200, 200, density=0.05, format="csr", random_state=0)
    parts = M.data.nbytes + M.indices.nbytes + M.indptr.nbytes
    assert parts <= buffer_bytes(M) < parts + 2_000
    assert buffer_bytes(M, M.data) == buffer_bytes(M)
    # a tsfuzzy object's attributes are followed down to ``depth``; others are not
    form = _solve.Formulation(tsf.methods.get("quadratic"), 1, 1, 1, {"big": a}, (), ())
    assert buffer_bytes(form) >= alone
    assert buffer_bytes(form, depth=0) < 1_000

    class Foreign:
        def __init__(self):
            self.big = a

    assert buffer_bytes(Foreign()) < 1_000


class Grows:
    """A value that holds ``k`` arrays of 1 MB and reports their size."""

    def __init__(self, k: int = 1) -> None:
        self.arrays = [np.zeros(MB // 8) for _ in range(k)]

    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.arrays)


class Plain:
    """A value that holds ``k`` arrays of 1 MB and does not report its size."""

    def __init__(self, k: int = 1) -> None:
        self.arrays = [np.zeros(MB // 8) for _ in range(k)]


def _no_walk(value):
    raise AssertionError(f"walked a {type(value).__name__}")


def test_the_least_recently_used_go_past_the_budget():
    cache = LRUCache(100, maxbytes=int(3.5 * MB), sizeof=_no_walk)
    for key in "abc":
        cache.get(key, Grows)
    assert cache.info().size == 3 and cache.info().evictions == 0
    cache.get("a", Grows)  # a hit: "a" is now the most recently used
    cache.get("d", Grows)  # a fourth MB: "b", the least recently used, goes
    assert list(cache._items) == ["c", "a", "d"]
    info = cache.info()
    assert info.evictions == 1 and info.hits == 1 and info.misses == 4
    assert info.nbytes == 3 * MB <= info.maxbytes


def test_an_entry_that_grows_is_counted_as_it_is_now_without_a_walk():
    cache = LRUCache(100, maxbytes=int(3.5 * MB), sizeof=_no_walk)
    first = cache.get("a", Grows)
    cache.get("b", Grows)
    assert cache.info().nbytes == 2 * MB
    first.arrays.append(np.zeros(MB // 8))  # "a" builds more after it was stored
    assert cache.info().nbytes == 3 * MB  # read again, not walked
    cache.get("b", Grows)  # a hit on another entry reads every size again
    first.arrays.append(np.zeros(MB // 8))
    cache.get("c", Grows)  # 3 + 1 + 1 MB > 3.5 MB: "a", least recently used, goes
    assert list(cache._items) == ["b", "c"] and cache.info().nbytes == 2 * MB
    # a value larger than the whole budget stays until the next one arrives
    cache.get("big", lambda: Grows(5))
    assert list(cache._items) == ["big"] and cache.info().nbytes > cache.maxbytes
    cache.get("e", Grows)
    assert list(cache._items) == ["e"]


def test_a_value_that_does_not_report_its_size_is_walked_at_powers_of_two():
    walked = []

    def walk(value):
        walked.append(value)
        return nbytes(value)

    cache = LRUCache(100, sizeof=walk)
    solo = cache.get("solo", Plain)
    assert walked == [solo] and not reports_size(solo) and reports_size(Grows())
    solo.arrays.append(np.zeros(MB // 8))
    for _ in range(4):
        cache.get("solo", Plain)  # alone: never dropped, so never walked again
    assert len(walked) == 1 and cache.info().nbytes < 2 * MB
    other = cache.get("other", Plain)  # stored: walked
    assert walked[-1] is other and len(walked) == 2
    hits = []
    for k in range(1, 10):
        before = len(walked)
        cache.get("solo", Plain)  # hits 5 to 13 of "solo": walked at the 8th
        hits.append(len(walked) - before)
    assert hits == [0, 0, 0, 1, 0, 0, 0, 0, 0]
    assert cache.info().nbytes >= 3 * MB  # "solo" grown to 2 MB, and "other"
    cache.get("other", Plain)  # the 1st hit of "other": walked
    assert walked[-1] is other and len(walked) == 4


def test_without_a_budget_nothing_is_dropped_by_size():
    cache = LRUCache(3)
    for key in "abcd":
        cache.get(key, lambda: Grows(2))
    info = cache.info()
    assert info.maxbytes is None and info.size == 3 and info.evictions == 1
    assert info.nbytes >= 6 * MB
    cache.resize(maxbytes=3 * MB)  # a budget set later drops the oldest at once
    assert list(cache._items) == ["d"] and cache.info().evictions == 3


def _designs():
    fam = examples.stabilization_example
    return [tsf.design_global(fam(0.0, 1.0), alpha=0.04, phi=1.0),
            tsf.design_flf_nullsum(fam(0.0, 1.0), alpha=0.04, phi=1.0),
            tsf.design_quadratic(fam(0.0, 1.0))]


def test_compiled_problems_stay_within_the_budget(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None, sizeof=_no_walk))
    first = _designs()
    info = _solve.cache_info()
    assert info.size == 3 and info.misses == 3 and info.evictions == 0
    sizes = [item[1] for item in _solve._cache._items.values()]
    assert min(sizes) > 0 and info.nbytes == sum(sizes)
    budget = sum(sorted(sizes)[1:]) - 1  # not room for all three
    tsf.set_problem_cache_limits(maxbytes=budget)
    info = _solve.cache_info()
    assert info.maxbytes == budget and info.size < 3 and info.nbytes <= budget
    again = _designs()  # the dropped ones are compiled again, and answer as before
    info = _solve.cache_info()
    assert info.misses > 3 and info.evictions >= 1 and info.nbytes <= budget
    for d, e in zip(first, again):
        assert d.verdict == e.verdict
        assert d.margin == pytest.approx(e.margin, abs=1e-7)


def test_a_compiled_problem_reports_what_it_built(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None, sizeof=_no_walk))
    model = examples.stabilization_example(0.0, 1.0)
    other = tsf.design_flf_nullsum(model, alpha=0.04, phi=1.0)  # a second entry
    tsf.design_quadratic(model)
    (first, _, _, reports), (compiled, stored, _, _) = _solve._cache._items.values()
    assert reports and compiled.fast is not None and compiled._coef_map is None
    # stored before its first solve (a cvxpy problem not compiled yet): it has grown
    assert compiled.nbytes() > stored
    for b in (1.1, 1.2, 1.3):  # the third request builds the coefficient map
        tsf.design_quadratic(examples.stabilization_example(0.0, b))
    (_, measured, hits, _) = list(_solve._cache._items.values())[-1]
    assert hits == 3 and compiled._coef_map is not None
    assert measured == compiled.nbytes() > stored
    assert first.nbytes() + measured == _solve.cache_info().nbytes and other.feasible
    walk = nbytes(compiled)
    assert walk / REPORTED_FACTOR <= measured <= REPORTED_FACTOR * walk


def _pdc(model):
    return tsf.design_quadratic(model)


def _theorem2(model):
    return tsf.design_global(model, alpha=0.04, phi=1.0)


def _theorem2_cvxpy(model):
    return tsf.design_global(model, alpha=0.04, phi=1.0, solver_options={"path": "cvxpy"})


def _theorem3(model):
    ex = examples.doa_example()
    return tsf.design_local(ex.model, xbar=ex.xbar, zeta=ex.zeta, alpha=0.006, phi=28.5,
                            mu=0.83)


@pytest.mark.parametrize("design, r, n, path", [
    (_theorem2, 2, 2, "fast"),
    (_theorem2, 4, 3, "direct"),
    (_theorem2_cvxpy, 3, 2, "cvxpy"),
    (_pdc, 2, 2, "fast"),
    (_pdc, 3, 3, "fast"),
    (_theorem3, 2, 2, "direct"),
])
def test_the_reported_size_is_within_a_factor_of_the_walk(monkeypatch, design, r, n,
                                                          path):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None, sizeof=_no_walk))
    model = examples.random_model(1, r, n, 1)
    designs = [design(model) for _ in range(3)]  # the parts a sweep builds
    assert {d.path for d in designs} == {path}
    (compiled,) = _solve.cached_problems()
    walk, reported = nbytes(compiled), compiled.nbytes()
    assert walk / REPORTED_FACTOR <= reported <= REPORTED_FACTOR * walk, (walk, reported)
    assert _solve.cache_info().nbytes == reported


def test_a_problem_not_yet_compiled_by_cvxpy_reports_its_expressions():
    model = examples.random_model(1, 3, 2, 1)
    _solve.clear_cache()  # whatever other tests of this process left
    _theorem2(model)  # the structure's formulation, read back from the cache
    (solved,) = _solve.cached_problems()
    fresh = Compiled(solved.form)  # built, never solved: cvxpy has compiled nothing
    assert fresh.cvxpy.compiled_for is None and fresh.fast is None
    walk, reported = nbytes(fresh), fresh.nbytes()
    assert walk / REPORTED_FACTOR <= reported <= REPORTED_FACTOR * walk, (walk, reported)
    assert reported < solved.nbytes() / 2  # compiled, it weighs several times more


def test_certify_lmis_holds_no_cache_entry(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None, sizeof=_no_walk))
    X = cp.Variable((2, 2), symmetric=True)
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    verdict = tsf.certify_lmis([A.T @ X + X @ A + np.eye(2), -X])
    assert verdict.verdict == "feasible"
    assert _solve.cache_info().size == 0 and _solve.cache_info().misses == 0


def test_a_sweep_after_another_entry_walks_nothing(monkeypatch):
    walks = []
    monkeypatch.setattr(_solve, "_cache",
                        LRUCache(64, maxbytes=256 * MB,
                                 sizeof=lambda value: walks.append(value) or 0))
    tsf.design_global(examples.random_model(1, 4, 3, 1), alpha=0.04, phi=1.0)
    model = examples.random_model(4, 3, 2, 1)  # the infeasible sweep of phi_sweep.py
    verdicts = [tsf.design_global(model, alpha=0.04, phi=phi).verdict
                for phi in np.geomspace(0.1, 3.0, 5)]
    assert verdicts == ["infeasible"] * 5
    info = _solve.cache_info()
    assert walks == [] and info.size == 2 and info.hits == 4
    assert info.nbytes == sum(p.nbytes() for p in _solve.cached_problems())


@pytest.mark.parametrize("kwargs, error, match", [
    ({"maxbytes": 0}, ValueError, "maxbytes"),
    ({"maxbytes": 1.5}, ValueError, "maxbytes"),
    ({"maxbytes": "all"}, TypeError, "maxbytes"),
    ({"maxsize": 0}, ValueError, "maxsize"),
])
def test_set_problem_cache_limits_bad_input(kwargs, error, match):
    before = tsf.problem_cache_info()
    with pytest.raises(error, match=match):
        tsf.set_problem_cache_limits(**kwargs)
    assert tsf.problem_cache_info()[3:6:2] == before[3:6:2]


def test_the_budget_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv(_solve.CACHE_BYTES_ENV, raising=False)
    assert _solve._budget_from_environment() == _solve.CACHE_BYTES == 256 * MB
    monkeypatch.setenv(_solve.CACHE_BYTES_ENV, "96")
    assert _solve._budget_from_environment() == 96 * MB
    for bad in ("-1", "lots", "inf"):
        monkeypatch.setenv(_solve.CACHE_BYTES_ENV, bad)
        with pytest.raises(ValueError, match=_solve.CACHE_BYTES_ENV):
            _solve._budget_from_environment()
