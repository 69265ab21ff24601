"""The cache of compiled problems is bounded in bytes (tsfuzzy._solve.cache).

* :func:`~tsfuzzy._solve.cache.nbytes` counts an array's buffer once, whoever holds it
  or a view of it, and what the containers around it hold;
* :class:`~tsfuzzy._solve.cache.LRUCache` drops the least recently used entries past
  its budget in bytes (never the most recently used), measures an entry again when its
  stamp changes (a compiled problem that built its parts after it was stored), and
  counts its evictions;
* on real designs, a budget smaller than three structures keeps the cache within it,
  a dropped structure is compiled again and answers as before, and the budget is set
  by :func:`tsfuzzy.set_problem_cache_limits` or, at import, by the environment.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy._solve import cache as cache_module
from tsfuzzy._solve.cache import LRUCache, nbytes

MB = 2**20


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


class Grows:
    """A value that holds ``k`` arrays of 1 MB and says so in its stamp."""

    def __init__(self, k: int = 1) -> None:
        self.arrays = [np.zeros(MB // 8) for _ in range(k)]

    def stamp(self) -> int:
        return len(self.arrays)


def test_the_least_recently_used_go_past_the_budget():
    cache = LRUCache(100, maxbytes=int(3.5 * MB))
    for key in "abc":
        cache.get(key, Grows)
    assert cache.info().size == 3 and cache.info().evictions == 0
    cache.get("a", Grows)  # a hit: "a" is now the most recently used
    cache.get("d", Grows)  # a fourth MB: "b", the least recently used, goes
    assert list(cache._items) == ["c", "a", "d"]
    info = cache.info()
    assert info.evictions == 1 and info.hits == 1 and info.misses == 4
    assert 3 * MB <= info.nbytes <= info.maxbytes


def test_an_entry_that_grows_is_measured_again():
    cache = LRUCache(100, maxbytes=int(3.5 * MB), measure_share=None)
    first = cache.get("a", Grows)
    cache.get("b", Grows)
    before = cache.info().nbytes
    first.arrays.append(np.zeros(MB // 8))  # "a" builds more after it was stored
    cache.get("a", Grows)  # a hit: its stamp changed, it is measured again
    assert cache.info().nbytes >= before + MB
    cache.get("c", Grows)  # 2 + 1 + 1 MB > 3.5 MB: "b", least recently used, goes
    assert list(cache._items) == ["a", "c"]
    # a value larger than the whole budget stays until the next one arrives
    cache.get("big", lambda: Grows(5))
    assert list(cache._items) == ["big"] and cache.info().nbytes > cache.maxbytes
    cache.get("e", Grows)
    assert list(cache._items) == ["e"]


class _Clock:
    """A stand-in for the time module of the cache: ``perf_counter`` returns ``now``."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now


def test_a_grown_entry_is_measured_again_at_a_hit_only_when_due(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(cache_module, "time", clock)

    def slow_sizeof(value):  # a walk that takes 0.1 s of the clock
        clock.now += 0.1
        return nbytes(value)

    cache = LRUCache(100, sizeof=slow_sizeof, measure_share=0.05)
    solo = cache.get("solo", Grows)
    solo.arrays.append(np.zeros(MB // 8))  # grown: its stamp changed
    clock.now += 10.0
    cache.get("solo", Grows)  # due, but alone: it is never dropped, not measured
    assert cache.info().nbytes < 2 * MB
    first = cache.get("a", Grows)  # "solo" is measured as "a" is stored
    before = cache.info().nbytes
    assert before >= 3 * MB
    first.arrays.append(np.zeros(MB // 8))
    clock.now += 1.0  # 1 s since the last walk of 0.1 s: not due (2 s at 5 %)
    cache.get("a", Grows)
    assert cache.info().nbytes == before
    clock.now += 1.5  # now due
    cache.get("a", Grows)
    assert cache.info().nbytes >= before + MB
    # another entry stored measures the grown ones at once, due or not
    first.arrays.append(np.zeros(MB // 8))
    cache.get("b", Grows)
    assert cache.info().nbytes >= before + 3 * MB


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
    fam = tsf.examples.stabilization_example
    return [tsf.design_global(fam(0.0, 1.0), alpha=0.04, phi=1.0),
            tsf.design_flf_nullsum(fam(0.0, 1.0), alpha=0.04, phi=1.0),
            tsf.design_quadratic(fam(0.0, 1.0))]


def test_compiled_problems_stay_within_the_budget(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None))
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


def test_a_compiled_problem_stamps_what_it_built(monkeypatch):
    monkeypatch.setattr(_solve, "_cache", LRUCache(64, maxbytes=None, measure_share=None))
    model = tsf.examples.stabilization_example(0.0, 1.0)
    other = tsf.design_flf_nullsum(model, alpha=0.04, phi=1.0)  # a second entry
    tsf.design_quadratic(model)
    (_, before, *_), (compiled, stored, _, stamp, *_) = _solve._cache._items.values()
    for b in (1.1, 1.2, 1.3):
        tsf.design_quadratic(tsf.examples.stabilization_example(0.0, b))
    (_, measured, hits, now, *_) = list(_solve._cache._items.values())[-1]
    assert hits == 3 and now == compiled.stamp() != stamp  # solved again: measured again
    assert before + measured == _solve.cache_info().nbytes and other.feasible
    assert measured == pytest.approx(nbytes(compiled), rel=0.05)
    assert measured >= stored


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
