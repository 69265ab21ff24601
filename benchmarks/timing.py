"""A timer for one function of the package, shared by the studies (not a study itself)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


@contextmanager
def time_spent(owner: Any, name: str) -> Iterator[list[float]]:
    """Replace ``owner.name`` by a wrapper that adds the seconds each call takes to the
    yielded list's only entry (which the caller may reset), and restore it on exit."""
    spent = [0.0]
    real = getattr(owner, name)

    def timed(*args, **kwargs):
        t = time.perf_counter()
        try:
            return real(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t

    setattr(owner, name, timed)
    try:
        yield spent
    finally:
        setattr(owner, name, real)
