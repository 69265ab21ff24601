"""Running many independent designs: one ``map`` over an optional executor (private).

The regions and searches split their work into picklable tasks (one per method and grid
row, or per grid point) and map them here, serially or over any
:class:`concurrent.futures.Executor`.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor


def map_tasks(executor: Executor | None, fn: Callable, tasks: list) -> list:
    """``[fn(t) for t in tasks]``, on ``executor`` if one is given (order kept)."""
    if executor is None:
        return [fn(t) for t in tasks]
    return list(executor.map(fn, tasks))
