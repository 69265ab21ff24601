"""The docstrings of tsfuzzy: their examples run, and they document what they should.

* Every module's doctests pass (``doctest.testmod`` per module), and every module with
  public functions or classes has at least one example.
* Every public function and class (a module's ``__all__``; for a module without one,
  the functions and classes it defines whose names do not start with ``_``) has an
  ``Examples`` section, and a ``Parameters`` section naming every argument of its
  signature (``*args`` and ``**kwargs`` as such) when it takes any. Result dataclasses
  document their fields under ``Attributes`` instead (fields inherited from a documented
  dataclass base are documented there).

These doctests used to run in ``test_designs.py`` for three modules; they run here only.
"""

from __future__ import annotations

import dataclasses
import doctest
import importlib
import inspect
import pkgutil
import re

import matplotlib
import pytest

import tsfuzzy
import tsfuzzy.paper

matplotlib.use("Agg")

MODULES = sorted(
    ["tsfuzzy", "tsfuzzy.paper"]
    + [f"tsfuzzy.{info.name}" for info in pkgutil.iter_modules(tsfuzzy.__path__)
       if not info.ispkg]
    + [info.name for info in pkgutil.walk_packages(tsfuzzy.paper.__path__, "tsfuzzy.paper.")]
)
PUBLIC_MODULES = [m for m in MODULES if not m.rsplit(".", 1)[-1].startswith("_")]

_HEADER = re.compile(r"^(\S[^\n]*)\n(-{3,})\s*$", re.MULTILINE)


def _public(mod) -> list[tuple[str, object]]:
    """The public functions and classes of ``mod`` (constants are left out)."""
    names = getattr(mod, "__all__", None)
    if names is None:
        names = [n for n, o in vars(mod).items()
                 if not n.startswith("_") and getattr(o, "__module__", None) == mod.__name__]
    out = []
    for name in names:
        obj = getattr(mod, name)
        # re-exports (tsfuzzy.design_global, ...) are checked in their own module
        if ((inspect.isfunction(obj) or inspect.isclass(obj))
                and obj.__module__ == mod.__name__):
            out.append((name, obj))
    return out


def _sections(doc: str) -> dict[str, str]:
    """Numpydoc sections of a (cleaned) docstring, by header."""
    heads = [(m.group(1).strip(), m.start(), m.end()) for m in _HEADER.finditer(doc)
             if len(m.group(2)) >= len(m.group(1).strip())]
    out = {}
    for k, (title, _, end) in enumerate(heads):
        stop = heads[k + 1][1] if k + 1 < len(heads) else len(doc)
        out[title] = doc[end:stop]
    return out


def _documented_names(section: str) -> set[str]:
    """The names of a Parameters/Attributes section: the unindented ``a, b : type`` lines."""
    names: set[str] = set()
    for line in section.splitlines():
        if not line.strip() or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0].strip()
        for name in head.split(","):
            names.add(name.strip())
    return names


def _arguments(obj) -> list[str]:
    """The arguments of a function's or class's signature, ``*args``/``**kwargs`` marked."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    names = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            names.append(f"*{p.name}")
        elif p.kind is p.VAR_KEYWORD:
            names.append(f"**{p.name}")
        else:
            names.append(p.name)
    return names


PUBLIC = [(m, name) for m in PUBLIC_MODULES
          for name, _ in _public(importlib.import_module(m))]


@pytest.mark.parametrize("module", MODULES)
def test_doctests_pass(module):
    mod = importlib.import_module(module)
    failed, attempted = doctest.testmod(
        mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS, verbose=False,
        report=False)
    assert failed == 0, f"{failed} of {attempted} doctest examples of {module} failed"
    if module in PUBLIC_MODULES and _public(mod):
        assert attempted > 0, f"{module} has public functions but no doctest examples"


def test_every_public_module_is_checked():
    # the package's own list of modules, and the public names it re-exports
    assert {f"tsfuzzy.{m}" for m in ("models", "polytope", "gradients", "plants", "sector",
                                      "lmis", "methods", "specs", "results", "designs",
                                      "local", "certificates", "simulation",
                                      "plant_simulation", "doa", "checks", "ensemble",
                                      "regions", "search", "plots", "paper.examples",
                                      "paper.readings", "paper.study", "paper.verdicts",
                                      "paper.study.config", "paper.study.table",
                                      "paper.study.runner", "paper.study.stats")
            } <= set(PUBLIC_MODULES)
    assert len(PUBLIC) >= 50


@pytest.mark.parametrize("module,name", PUBLIC)
def test_public_docstring_sections(module, name):
    obj = getattr(importlib.import_module(module), name)
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{module}.{name} has no docstring"
    sections = _sections(doc)
    assert "Examples" in sections, f"{module}.{name} has no Examples section"
    assert ">>>" in sections["Examples"], f"the Examples of {module}.{name} run nothing"
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        inherited = {f.name for base in obj.__mro__[1:] if dataclasses.is_dataclass(base)
                     for f in dataclasses.fields(base)}
        fields = [f.name for f in dataclasses.fields(obj) if f.name not in inherited]
        assert "Attributes" in sections, f"{module}.{name} documents no Attributes"
        missing = set(fields) - _documented_names(sections["Attributes"])
        assert not missing, f"{module}.{name} does not document fields {sorted(missing)}"
        return
    args = _arguments(obj)
    if not args:
        return
    assert "Parameters" in sections, f"{module}.{name} takes {args} but has no Parameters"
    missing = set(args) - _documented_names(sections["Parameters"])
    assert not missing, f"{module}.{name} does not document arguments {sorted(missing)}"
