"""A bounded, thread-safe LRU cache with hit and miss counters (of compiled problems)."""

from __future__ import annotations

import threading
from collections import OrderedDict, namedtuple
from collections.abc import Callable, Hashable
from typing import Any

CacheInfo = namedtuple("CacheInfo", ["hits", "misses", "size", "maxsize"])


class LRUCache:
    """At most ``maxsize`` values, the least recently used dropped first."""

    def __init__(self, maxsize: int) -> None:
        self.maxsize = maxsize
        self._items: OrderedDict[Hashable, Any] = OrderedDict()
        self._lock = threading.Lock()
        self._hits = self._misses = 0

    def get(self, key: Hashable | None, build: Callable[[], Any]) -> Any:
        """The value of ``key``, built (outside the lock) and stored if absent;
        ``key=None`` builds without storing (counted as a miss)."""
        with self._lock:
            if key is not None and key in self._items:
                self._items.move_to_end(key)
                self._hits += 1
                return self._items[key]
            self._misses += 1
        value = build()
        if key is not None:
            with self._lock:
                self._items[key] = value
                while len(self._items) > self.maxsize:
                    self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self._hits = self._misses = 0

    def info(self) -> CacheInfo:
        with self._lock:
            return CacheInfo(self._hits, self._misses, len(self._items), self.maxsize)
