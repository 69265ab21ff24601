"""The package's layers, checked on its import graph.

The library reads bottom to top as the data flows (``tsfuzzy/__init__.py`` lists the
modules by layer): a module imports only modules of its own layer or of the layers
below it. Every ``import`` statement of every module is read with ``ast``, those inside
functions included (an import deferred to a call still makes the module depend on its
target), and resolved to a module of the package. Checked:

* every module of the package is on exactly one layer (a new module must be placed);
* no import runs up a layer: the solve layer imports no design module, a plant imports
  no simulation, the model knows no LMI, the designs know no closed loop;
* no cycle among the modules, within a layer either;
* nothing in the library imports the companion ``tsfuzzy.paper``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import tsfuzzy

PACKAGE = Path(tsfuzzy.__file__).resolve().parent

#: The library's layers, bottom first. ``_solve`` stands for every module of the
#: private package ``tsfuzzy._solve``.
LAYERS: list[tuple[str, list[str]]] = [
    ("model", ["_validation", "_boxes", "models", "polytope", "gradients", "enclosures"]),
    ("plant", ["plants", "sector", "equations"]),
    ("conditions and specs", ["lmis", "methods", "specs"]),
    ("solve and certify", ["_outcomes", "_coefficients", "_bilinear", "_rational",
                           "_certify", "_solve"]),
    ("designs", ["results", "designs", "local", "certificates"]),
    ("closed loop and analysis", ["simulation", "plant_simulation", "doa", "checks",
                                  "ensemble", "_sweep", "regions", "search",
                                  "attraction"]),
    ("plots", ["plots"]),
]
#: The package's ``__init__`` (it re-exports the library) and the companion sit above.
TOP = "__init__"
COMPANION = "paper"


def _modules() -> dict[str, Path]:
    """Module name relative to the package ("designs", "_solve.cache", ...) -> file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _unit(module: str) -> str:
    """The layer entry a module belongs to: its top-level name ("_solve", "paper", ...)."""
    return module.split(".")[0]


def _imports(module: str, path: Path) -> set[str]:
    """The package modules that ``module`` imports (relative names), anywhere in it."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    here = module.split(".") if module != "__init__" else []
    base = here if is_package else here[:-1]
    found: set[str] = set()

    def add(name: str) -> None:
        # "a.b.c": the longest prefix that is a module of the package
        parts = name.split(".")
        for k in range(len(parts), 0, -1):
            candidate = ".".join(parts[:k])
            if candidate in MODULES:
                found.add(candidate)
                return

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "tsfuzzy" or alias.name.startswith("tsfuzzy."):
                    add(alias.name.removeprefix("tsfuzzy").lstrip(".") or "__init__")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                prefix = anchor + (node.module.split(".") if node.module else [])
            elif node.module and (node.module == "tsfuzzy"
                                  or node.module.startswith("tsfuzzy.")):
                prefix = node.module.split(".")[1:]
            else:
                continue
            for alias in node.names:
                target = ".".join(prefix + [alias.name])
                if target in MODULES:
                    found.add(target)
                elif prefix:
                    add(".".join(prefix))
    found.discard(module)
    return found


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}
LEVEL = {name: k for k, (_, names) in enumerate(LAYERS) for name in names}


def _level(module: str) -> int:
    unit = _unit(module)
    if unit == TOP:
        return len(LAYERS)
    if unit == COMPANION:
        return len(LAYERS) + 1
    return LEVEL[unit]


def _layer_name(module: str) -> str:
    k = _level(module)
    return LAYERS[k][0] if k < len(LAYERS) else _unit(module)


def test_every_module_is_on_one_layer():
    listed = [name for _, names in LAYERS for name in names]
    assert len(listed) == len(set(listed))
    units = {_unit(m) for m in MODULES} - {TOP, COMPANION}
    assert units == set(listed), (sorted(units - set(listed)), sorted(set(listed) - units))


def test_the_graph_is_read():
    # the reader finds the imports it must (a broken reader would pass every rule)
    assert "models" in GRAPH["designs"] and "_solve" in GRAPH["designs"]
    assert "_certify" in GRAPH["_solve"] and "_outcomes" in GRAPH["_solve"]
    assert "_solve.cache" in GRAPH["_solve"] and "simulation" in GRAPH["plant_simulation"]
    assert "paper.examples" in GRAPH["paper.study.runner"]
    assert "designs" in GRAPH["paper.study.runner"]
    assert "paper.study.config" in GRAPH["paper.study"]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_runs_up_a_layer(module):
    up = {t: _layer_name(t) for t in GRAPH[module] if _level(t) > _level(module)}
    assert not up, (f"tsfuzzy.{module} ({_layer_name(module)}) imports from a layer above "
                    f"it: {up}")


def test_the_library_never_imports_the_companion():
    for module, targets in GRAPH.items():
        if _unit(module) != COMPANION:
            assert not {t for t in targets if _unit(t) == COMPANION}, module


def test_no_cycle():
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(GRAPH[m]):
            if t == "__init__" or (m.startswith(t + ".") and t in MODULES):
                continue  # a module of a package imports its package's __init__: not a cycle
            if state.get(t) == 1:
                cycle = stack[stack.index(t):] + [t]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("module, target", [
    ("sector", "local"), ("_certify", "results"), ("_solve", "results"),
    ("plants", "simulation"), ("certificates", "simulation"), ("search", "paper.study"),
])
def test_the_breaks_of_0_1_0_would_be_found(module, target):
    """The four breaks of the flow before 0.2.0 (and a companion import) run up a layer."""
    assert _level(target) > _level(module)
