"""A bounded, thread-safe LRU cache with hit and miss counters (of compiled problems).

The cache is bounded twice: by the number of entries (``maxsize``) and by their size in
bytes (``maxbytes``, None for no bound). An entry's size is the one it reports: a value
with an ``nbytes()`` method (a compiled problem,
:meth:`tsfuzzy._solve.problem.Compiled.nbytes`: the sum of the sizes its parts computed
when they were built) is asked again at every :meth:`LRUCache.get`, :meth:`~LRUCache.info`
and :meth:`~LRUCache.resize`, which costs a few additions per entry. A compiled problem
grows after it is stored (its cvxpy compilation, its fast path and its coefficient map
are built when first needed), and the cache counts it as it is now without walking it.

A value that does not report its size is measured by the ``sizeof`` of the cache,
:func:`nbytes` by default: a walk of its whole object graph (for a compiled problem,
50 ms for Theorem 2 at r = 3, n = 2 on the fast path and 1.1 s at r = 6, which the
reported sizes spare every sweep), when it is stored and again at its 1st, 2nd, 4th,
8th, ... hit, only when the cache holds other entries (the one served is never
dropped, so its size matters only to drop others). Past either bound the least recently
used entries are dropped, never the most recently stored or served one (an entry larger
than the whole budget stays until the next one arrives).

:func:`buffer_bytes` is what the reported sizes are computed from: the buffers of the
arrays and sparse matrices a part holds, read once when the part is built (a cvxpy
problem, whose weight is in its Python objects, reports an estimate instead:
:meth:`tsfuzzy._solve.cvxpy_path.CvxpyProblem.nbytes`).
"""

from __future__ import annotations

import gc
import sys
import threading
import types
from collections import OrderedDict, namedtuple
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np
from scipy import sparse

CacheInfo = namedtuple("CacheInfo", ["hits", "misses", "size", "maxsize", "nbytes",
                                     "maxbytes", "evictions"])

#: What :func:`nbytes` neither counts nor walks into: code and types, shared by every
#: entry rather than held by one.
_OPAQUE = (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType,
           types.MethodType, types.CodeType, types.FrameType)

#: The arrays of a scipy sparse matrix (of its formats), counted by :func:`buffer_bytes`.
_SPARSE_PARTS = ("data", "indices", "indptr", "row", "col", "offsets")


def nbytes(obj: Any) -> int:
    """The bytes held by ``obj``: every object it reaches, each counted once.

    The walk follows the garbage collector's references (``gc.get_referents``: items of
    containers, attributes of objects) and adds ``sys.getsizeof`` of each object, which
    for a numpy array that owns its data includes the buffer (a view adds its base).
    Modules, classes, functions and methods are neither counted nor walked. The cache
    walks only values that do not report their size; the tests compare the sizes the
    compiled problems report with this walk.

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


def buffer_bytes(*objs: Any, depth: int = 2) -> int:
    """The bytes of the arrays, sparse matrices and plain values inside ``objs``.

    Counted: a numpy array's ``sys.getsizeof`` (header and, if it owns them, its data;
    a view counts its base array instead), each array once; the arrays of a scipy sparse
    matrix (``data``, ``indices``, ``indptr``, or ``row`` and ``col``) and its header;
    ``sys.getsizeof`` of strings, bytes, numbers and of every container. Dicts, lists,
    tuples and sets are followed at any depth; the attributes of tsfuzzy's own objects
    down to ``depth`` levels; other objects (cvxpy's, Clarabel's, locks) count their
    ``sys.getsizeof`` only, and code is not counted. This is a scan of what a part
    built, not of everything it reaches: it is meant for parts whose bytes are in their
    arrays, read once when the part is built.

    Parameters
    ----------
    *objs : object
        What to count (shared arrays counted once over all of them).
    depth : int, optional
        How many levels of attributes of tsfuzzy's objects are followed.

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> from scipy import sparse
    >>> from tsfuzzy._solve.cache import buffer_bytes
    >>> a = np.zeros(1000)
    >>> 8000 <= buffer_bytes({"a": a, "view": a[:10], "again": [a]}) < 9000
    True
    >>> M = sparse.random(100, 100, density=0.1, format="csr", random_state=0)
    >>> buffer_bytes(M) >= M.data.nbytes + M.indices.nbytes + M.indptr.nbytes
    True
    """
    seen: set[int] = set()
    size = sys.getsizeof
    total = 0
    stack = [(x, depth) for x in objs]
    while stack:
        x, level = stack.pop()
        if isinstance(x, np.ndarray):
            while isinstance(x.base, np.ndarray):
                x = x.base
        if id(x) in seen or isinstance(x, _OPAQUE):
            continue
        seen.add(id(x))
        if isinstance(x, np.ndarray):
            total += size(x) if x.base is None else size(x) + x.nbytes
        elif sparse.issparse(x):
            total += size(x) + size(vars(x))
            stack.extend((getattr(x, name), level) for name in _SPARSE_PARTS
                         if isinstance(getattr(x, name, None), np.ndarray))
        elif isinstance(x, dict):
            total += size(x)
            stack.extend((v, level) for kv in x.items() for v in kv)
        elif isinstance(x, (list, tuple, set, frozenset)):
            total += size(x)
            stack.extend((v, level) for v in x)
        else:
            total += size(x)
            if level > 0 and type(x).__module__.startswith("tsfuzzy") \
                    and hasattr(x, "__dict__"):
                stack.append((vars(x), level - 1))
    return total


def reports_size(value: Any) -> bool:
    """Whether ``value`` reports its size (has an ``nbytes()`` method)."""
    return callable(getattr(value, "nbytes", None))


class LRUCache:
    """At most ``maxsize`` values and ``maxbytes`` bytes, the least recently used
    dropped first (``maxbytes=None``: no bound in bytes).

    Parameters
    ----------
    maxsize : int
        The most entries held.
    maxbytes : int or None, optional
        The most bytes held (None: no bound in bytes).
    sizeof : callable, optional
        The measure of a value that does not report its size (:func:`reports_size`):
        :func:`nbytes` by default.
    """

    def __init__(self, maxsize: int, maxbytes: int | None = None,
                 sizeof: Callable[[Any], int] = nbytes) -> None:
        self.maxsize = maxsize
        self.maxbytes = maxbytes
        self._sizeof = sizeof
        #: key -> [value, bytes, hits since stored, whether the value reports its size]
        self._items: OrderedDict[Hashable, list] = OrderedDict()
        self._lock = threading.Lock()
        self._hits = self._misses = self._evictions = 0
        self._nbytes = 0

    def _refresh(self) -> None:
        """Read again the sizes the entries report (the lock is held)."""
        for item in self._items.values():
            if item[3]:
                size = int(item[0].nbytes())
                self._nbytes += size - item[1]
                item[1] = size

    def _measure(self, key: Hashable) -> None:
        """Measure ``key``'s entry again with ``sizeof`` (outside the lock: the walk may
        take a while); for values that do not report their size."""
        with self._lock:
            item = self._items.get(key)
        if item is None:
            return
        try:
            size = self._sizeof(item[0])
        except RuntimeError:  # the entry changed while walked (another thread solves)
            return
        with self._lock:
            if self._items.get(key) is item:
                self._nbytes += size - item[1]
                item[1] = size
                self._shrink()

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
                self._refresh()
                self._shrink()
                hits = item[2]
                walk = (not item[3] and len(self._items) > 1
                        and hits & (hits - 1) == 0)
                if not walk:
                    return item[0]
            else:
                self._misses += 1
                item = None
        if item is not None:  # a hit on a value that does not report its size
            self._measure(key)
            return item[0]
        value = build()
        if key is not None:
            reports = reports_size(value)
            size = int(value.nbytes()) if reports else self._sizeof(value)
            with self._lock:
                old = self._items.pop(key, None)
                if old is not None:  # built twice by two threads: keep the last
                    self._nbytes -= old[1]
                self._items[key] = [value, size, 0, reports]
                self._nbytes += size
                self._refresh()
                self._shrink()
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
            self._refresh()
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
            self._refresh()
            return CacheInfo(self._hits, self._misses, len(self._items), self.maxsize,
                             self._nbytes, self.maxbytes, self._evictions)
