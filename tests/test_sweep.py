"""Tests of tsfuzzy._sweep: the one map of independent tasks over an optional executor."""

from concurrent.futures import ThreadPoolExecutor

from tsfuzzy._sweep import map_tasks


def _square(x: int) -> int:
    return x * x


def test_map_keeps_order_serially_and_on_an_executor():
    tasks = list(range(7))
    assert map_tasks(None, _square, tasks) == [t * t for t in tasks]
    with ThreadPoolExecutor(3) as ex:
        assert map_tasks(ex, _square, tasks) == [t * t for t in tasks]
    assert map_tasks(None, _square, []) == []
