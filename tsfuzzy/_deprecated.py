"""Names that moved: the old import paths keep working, with a ``DeprecationWarning``.

Each public module that lost a name gets a module ``__getattr__`` (PEP 562) from
:func:`moved`; the new home is imported only when an old name is asked for, so no module
imports another one above it in the flow. ``tests/test_api.py`` lists every moved name.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any

#: Moved names by old module: name -> (new home as "module:attribute", or a text and a
#: function returning the value).
Target = str | tuple[str, Callable[[], Any]]


def moved(module: str, names: dict[str, Target]) -> Callable[[str], Any]:
    """A module ``__getattr__`` serving ``names`` from their new homes, with a warning.

    Parameters
    ----------
    module : str
        The old module (``__name__``).
    names : dict
        Old name -> ``"tsfuzzy.module:attribute"``, or ``(text, getter)`` for a value
        that is not an attribute of one module.
    """
    def __getattr__(name: str) -> Any:
        if name not in names:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        target = names[name]
        if isinstance(target, str):
            home, _, attr = target.partition(":")
            where, get = f"{home}.{attr}", (lambda: getattr(importlib.import_module(home),
                                                             attr))
        else:
            where, get = target
        warnings.warn(f"{module}.{name} is deprecated: use {where}", DeprecationWarning,
                      stacklevel=2)
        return get()

    return __getattr__
