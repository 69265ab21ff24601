"""The public API: one home per name, and no old import path left.

* No public name is in the ``__all__`` of two public submodules (``tsfuzzy/__init__.py``
  re-exports, which is fine), and every name of an ``__all__`` exists.
* The names that moved before 0.2.0 are gone from their old modules (0.1.0, which
  served them with a warning, was never released): asking for one is an
  ``AttributeError``, and no public submodule has a module ``__getattr__``.
* The top level names the library only: the companion (``tsfuzzy.paper``) is neither
  among its names nor loaded by ``import tsfuzzy``.
* One result vocabulary: every result with a pass/fail says ``ok`` and ``message``;
  counts are ``n_*``, timings ``wall_time`` / ``solve_time``.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
import subprocess
import sys
import typing
from collections import defaultdict

import pytest

import tsfuzzy as tsf
import tsfuzzy.paper
from tsfuzzy.paper import examples

PUBLIC = sorted(m.name for m in pkgutil.iter_modules(tsf.__path__)
                if not m.name.startswith("_") and not m.ispkg)
COMPANION = sorted(m.name for m in pkgutil.iter_modules(tsf.paper.__path__))

#: (old module, name, its home now) of the names that moved before 0.2.0
MOVED = [
    ("designs", "DecreaseCheck", "results"),
    ("designs", "check_decrease", "checks"),
    ("designs", "evaluate_blocks", "certificates"),
    ("local", "evaluate_local_blocks", "certificates"),
    ("local", "gain_form_margins", "certificates"),
    ("local", "SOLVER_DEFAULTS", None),
    ("doa", "AuditResult", "results"),
    ("doa", "audit", "checks"),
    ("doa", "lyapunov_derivative", "checks"),
    ("certificates", "audit", "checks"),
    ("certificates", "check_decrease", "checks"),
    ("plants", "simulate_plant", "plant_simulation"),
    ("plants", "PlantSimulation", "plant_simulation"),
    ("regions", "METHODS", None),
    ("regions", "design_method", "designs"),
    ("results", "VERDICTS", None),
]


def test_no_public_name_has_two_homes():
    homes = defaultdict(list)
    for name in PUBLIC:
        mod = importlib.import_module(f"tsfuzzy.{name}")
        for public in getattr(mod, "__all__", ()):
            assert hasattr(mod, public), f"tsfuzzy.{name}.__all__ lists missing {public}"
            homes[public].append(name)
    twice = {k: v for k, v in homes.items() if len(v) > 1}
    assert twice == {}


def test_every_module_has_an_all():
    for name in PUBLIC:
        assert isinstance(importlib.import_module(f"tsfuzzy.{name}").__all__, list), name


def test_top_level_names_come_from_one_submodule_each():
    for public in tsf.__all__:
        obj = getattr(tsf, public)
        if isinstance(obj, type(tsf)):  # a submodule
            continue
        owners = [m for m in PUBLIC
                  if public in importlib.import_module(f"tsfuzzy.{m}").__all__]
        assert len(owners) == 1, (public, owners)
        assert getattr(importlib.import_module(f"tsfuzzy.{owners[0]}"), public) is obj


@pytest.mark.parametrize("old, name, new", MOVED)
def test_moved_names_are_gone_from_their_old_module(old, name, new):
    mod = importlib.import_module(f"tsfuzzy.{old}")
    with pytest.raises(AttributeError, match="no attribute"):
        getattr(mod, name)
    with pytest.raises(ImportError):
        exec(f"from tsfuzzy.{old} import {name}", {})  # noqa: S102 - a fixed statement
    if new is not None:
        assert name in importlib.import_module(f"tsfuzzy.{new}").__all__


def test_no_module_getattr():
    for name in PUBLIC + [f"paper.{m}" for m in COMPANION]:
        mod = importlib.import_module(f"tsfuzzy.{name}")
        assert "__getattr__" not in vars(mod), name


def test_the_top_level_names_the_library_only():
    assert "paper" not in tsf.__all__
    for name in COMPANION:
        assert name not in tsf.__all__, name
    code = ("import sys, tsfuzzy; "
            "print(sorted(m for m in sys.modules if m.startswith('tsfuzzy.paper')))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout.strip()
    assert out == "[]", out


def test_the_companion_modules_have_an_all():
    assert COMPANION == ["examples", "readings", "study", "verdicts"]
    for name in COMPANION:
        mod = importlib.import_module(f"tsfuzzy.paper.{name}")
        for public in mod.__all__:
            assert hasattr(mod, public), (name, public)


# -- one result vocabulary (book/api.md, "Results") -------------------------------------

def _result_classes():
    from tsfuzzy import (
        attraction,
        ensemble,
        plant_simulation,
        regions,
        results,
        search,
        sector,
        simulation,
    )
    from tsfuzzy.paper import readings
    return {
        "pass_fail": [results.Design, results.LocalDesign, results.FarkasCertificate,
                      results.AnswerCheck, results.LMIVerdict,
                      results.DecreaseCheck, results.AuditResult,
                      simulation.SimulationResult, plant_simulation.PlantSimulation,
                      search.AlphaSearch, search.PhiSearch, search.DoaSearch,
                      attraction.RegionOfAttraction],
        "measurement": [regions.FeasibilityGrid, regions.Frontier, tsf.doa.LevelSet,
                        tsf.doa.AreaStudy, ensemble.Basin, ensemble.EnsembleResult,
                        readings.ReadingResult, sector.SectorModel],
    }


def test_every_pass_fail_result_says_ok_and_why():
    for cls in _result_classes()["pass_fail"]:
        names = {f.name for f in dataclasses.fields(cls)}
        for word in ("ok", "message"):
            assert word in names or isinstance(getattr(cls, word, None), property), \
                (cls.__name__, word)


def test_counts_and_timings_are_named_alike():
    classes = [c for group in _result_classes().values() for c in group]
    for cls in classes:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if hints.get(f.name) is int and f.name != "resolution":  # a count
                assert f.name.startswith("n_") or isinstance(
                    getattr(cls, "n_" + f.name, None), property), (cls.__name__, f.name)
            assert not f.name.endswith(("_s", "_seconds", "elapsed")), (cls.__name__, f.name)
            if "time" in f.name and hints.get(f.name) is float and f.name not in (
                    "t_final", "settling_time"):
                assert f.name in ("wall_time", "solve_time"), (cls.__name__, f.name)


def test_the_vocabulary_agrees_with_the_old_names():
    d = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    assert d.ok is d.feasible is True and d.verdict == "feasible"
    bad = tsf.design_global(examples.stabilization_example(10.0, 2.0), alpha=0.04, phi=1.0)
    assert bad.ok is False and bad.infeasibility.ok is bad.infeasibility.certified is True
    check = tsf.check_decrease(d, n_samples=5)
    assert check.ok and check.message == ""


# -- imports: one direction, none inside functions ---------------------------------------

def _targets(node, package: str) -> list[str]:
    """The tsfuzzy modules (or module attributes) an import statement names."""
    import ast

    if isinstance(node, ast.ImportFrom) and node.level:
        base = package.split(".")
        base = base[:len(base) - node.level + 1]
        mod = ".".join(base + ([node.module] if node.module else []))
        return [mod + "." + a.name if not node.module else mod for a in node.names]
    if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("tsfuzzy"):
        return [node.module]
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.startswith("tsfuzzy")]
    return []


def _imports():
    """Module -> (package-level imports of tsfuzzy modules, imports inside functions)."""
    import ast
    from pathlib import Path

    root = Path(tsf.__file__).parent
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text())
        top = {t for node in tree.body for t in _targets(node, package)}
        nested = {t for node in ast.walk(tree)
                  if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                  for inner in ast.walk(node) for t in _targets(inner, package)}
        out[name] = (top, nested)
    return out


def test_no_tsfuzzy_import_inside_a_function():
    # optional or heavy dependencies (Dask, matplotlib, solvers) may be imported late;
    # a module of ours never is (that would hide a cycle)
    nested = {m: sorted(n) for m, (_, n) in _imports().items() if n}
    assert nested == {}


def test_the_imports_have_no_cycle():
    graph = _imports()
    modules = set(graph)

    def deps(m):
        for d in graph[m][0]:
            while d not in modules and "." in d:  # "tsfuzzy.lmis.VariableSpec" -> module
                d = d.rpartition(".")[0]
            if d in modules and d != m and not m.startswith(d + "."):
                yield d

    state: dict = {}

    def visit(m, stack):
        if state.get(m) == "done":
            return
        assert state.get(m) != "open", " -> ".join(stack + [m])
        state[m] = "open"
        for d in deps(m):
            visit(d, stack + [m])
        state[m] = "done"

    for m in sorted(modules):
        if m != "tsfuzzy":  # the package re-exports everything
            visit(m, [])


def test_no_module_imports_another_modules_private_names():
    # `from ._validation import real_array` is fine (a private module's public name);
    # `from .simulation import _solve_loop` is not: a name private to its module is used
    # elsewhere, and its module can no longer change it freely
    import ast
    from pathlib import Path

    root = Path(tsf.__file__).parent
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            # `from . import _solve` imports a (private) module, not a private name
            if isinstance(node, ast.ImportFrom) and node.module and (
                    node.level or node.module.startswith("tsfuzzy")):
                private = [a.name for a in node.names
                           if a.name.startswith("_") and not a.name.startswith("__")]
                if private:
                    found.append(f"{path.relative_to(root)}: from {'.' * node.level}"
                                 f"{node.module or ''} import {', '.join(private)}")
    assert found == []
