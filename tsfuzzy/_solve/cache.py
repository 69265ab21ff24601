"""A bounded, thread-safe LRU cache with hit and miss counters (of compiled problems).

The cache is bounded twice: by the number of entries (``maxsize``) and by their size in
bytes (``maxbytes``, None for no bound). The size of an entry is :func:`nbytes`: every
object it reaches (the buffers of its numpy arrays included), each counted once. A
compiled problem grows after it is stored (its cvxpy compilation, its fast path and its
coefficient map are built when first needed), so an entry is measured when it is stored
and again once its ``stamp()`` (a cheap summary of what it has built) has changed: when
another entry is stored, and at a hit if the cache holds other entries (the one served
is never dropped, so its size matters only to drop others) and the time since its last
measurement is at least ``1 / measure_share`` times what that measurement took (a walk
of a compiled problem takes 0.05-0.3 s, and a sweep of one structure should not pay it
at every change of its first designs: measuring then takes at most that share of the
time the entry is used). A value without ``stamp`` is measured again at its 1st, 2nd,
4th, 8th, ... hit, also only when the cache holds other entries. Past either bound the
least recently used entries are dropped, never the most recently stored or served one
(an entry larger than the whole budget stays until the next one arrives).
"""

from __future__ import annotations

import gc
import sys
import threading
import time
import types
from collections import OrderedDict, namedtuple
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

CacheInfo = namedtuple("CacheInfo", ["hits", "misses", "size", "maxsize", "nbytes",
                                     "maxbytes", "evictions"])

#: What :func:`nbytes` neither counts nor walks into: code and types, shared by every
#: entry rather than held by one.
_OPAQUE = (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType,
           types.MethodType, types.CodeType, types.FrameType)


def nbytes(obj: Any) -> int:
    """The bytes held by ``obj``: every object it reaches, each counted once.

    The walk follows the garbage collector's references (``gc.get_referents``: items of
    containers, attributes of objects) and adds ``sys.getsizeof`` of each object, which
    for a numpy array that owns its data includes the buffer (a view adds its base).
    Modules, classes, functions and methods are neither counted nor walked.

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy._solve.cache import nbytes
    >>> a = np.zeros(1000)
    >>> 8000 <= nbytes({"a": a, "view": a[:10]}) < 9000
    True
    """
    seen: set[int] = set()
    stack = [obj]
    total = 0
    referents, size = gc.get_referents, sys.getsizeof
    while stack:
        x = stack.pop()
        if id(x) in seen or isinstance(x, _OPAQUE):
            continue
        seen.add(id(x))
        total += size(x)
        if isinstance(x, np.ndarray):
            if x.base is not None:
                stack.append(x.base)
            continue
        stack.extend(referents(x))
    return total


class LRUCache:
    """At most ``maxsize`` values and ``maxbytes`` bytes, the least recently used
    dropped first (``maxbytes=None``: no bound in bytes)."""

    def __init__(self, maxsize: int, maxbytes: int | None = None,
                 sizeof: Callable[[Any], int] = nbytes,
                 measure_share: float | None = 0.05) -> None:
        self.maxsize = maxsize
        self.maxbytes = maxbytes
        self._sizeof = sizeof
        #: at a hit, a grown entry is measured again only if the time since its last
        #: measurement is at least that measurement's time over this share (None: always)
        self.measure_share = measure_share
        #: key -> [value, bytes when last measured, hits since stored, stamp then,
        #: when it was measured (perf_counter), how long that took (s)]
        self._items: OrderedDict[Hashable, list] = OrderedDict()
        self._lock = threading.Lock()
        self._hits = self._misses = self._evictions = 0
        self._nbytes = 0

    @staticmethod
    def _stamp(value: Any) -> Any:
        stamp = getattr(value, "stamp", None)
        return stamp() if callable(stamp) else None

    def _measure(self, key: Hashable) -> None:
        """Measure ``key``'s entry again (outside the lock: the walk may take a while)."""
        with self._lock:
            item = self._items.get(key)
        if item is None:
            return
        stamp = self._stamp(item[0])
        start = time.perf_counter()
        try:
            size = self._sizeof(item[0])
        except RuntimeError:  # the entry changed while walked (another thread solves)
            return
        end = time.perf_counter()
        with self._lock:
            if self._items.get(key) is item:
                self._nbytes += size - item[1]
                item[1], item[3], item[4], item[5] = size, stamp, end, end - start
                self._shrink()

    def _due(self, item: list) -> bool:
        """Whether a grown entry is measured again at a hit (:attr:`measure_share`)."""
        if self.measure_share is None or not hasattr(item[0], "stamp"):
            return True
        return time.perf_counter() - item[4] >= item[5] / self.measure_share

    def _stale(self, item: list) -> bool:
        """Whether an entry is to be measured again (its stamp changed; or, without a
        stamp, its hits are a power of two)."""
        if hasattr(item[0], "stamp"):
            return self._stamp(item[0]) != item[3]
        return item[2] & (item[2] - 1) == 0

    def _shrink(self) -> None:
        """Drop the least recently used entries past either bound, never the most
        recently used one (the lock is held)."""
        while len(self._items) > 1 and (
                len(self._items) > self.maxsize
                or (self.maxbytes is not None and self._nbytes > self.maxbytes)):
            self._nbytes -= self._items.popitem(last=False)[1][1]
            self._evictions += 1

    def get(self, key: Hashable | None, build: Callable[[], Any]) -> Any:
        """The value of ``key``, built (outside the lock) and stored if absent;
        ``key=None`` builds without storing (counted as a miss)."""
        with self._lock:
            if key is not None and key in self._items:
                self._items.move_to_end(key)
                self._hits += 1
                item = self._items[key]
                item[2] += 1
                hit = True
            else:
                hit = False
                self._misses += 1
        if hit:
            if len(self._items) > 1 and self._stale(item) and self._due(item):
                self._measure(key)
            return item[0]
        value = build()
        if key is not None:
            with self._lock:
                old = self._items.pop(key, None)
                if old is not None:  # built twice by two threads: keep the last
                    self._nbytes -= old[1]
                self._items[key] = [value, 0, 0, None, 0.0, 0.0]
                others = [k for k, it in self._items.items()
                          if k != key and hasattr(it[0], "stamp") and self._stale(it)]
            for k in others:  # entries that grew since they were last measured
                self._measure(k)
            self._measure(key)
        return value

    def resize(self, maxsize: int | None = None, maxbytes: int | None | str = "keep"
               ) -> None:
        """Set the bounds (``maxbytes="keep"`` keeps the bound in bytes) and drop the
        least recently used entries past them."""
        with self._lock:
            if maxsize is not None:
                self.maxsize = maxsize
            if maxbytes != "keep":
                self.maxbytes = maxbytes
            self._shrink()

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self._hits = self._misses = self._evictions = 0
            self._nbytes = 0

    def values(self) -> list:
        """The cached values, least recently used first."""
        with self._lock:
            return [item[0] for item in self._items.values()]

    def info(self) -> CacheInfo:
        with self._lock:
            return CacheInfo(self._hits, self._misses, len(self._items), self.maxsize,
                             self._nbytes, self.maxbytes, self._evictions)
