"""The benchmark record: its layout (benchmarks/results.py) and the committed run.

The committed ``benchmarks/results.json`` must come from a clean checkout of a commit,
with a book build that exited 0 with no warning, and name no path of the machine.
"""

from __future__ import annotations

import doctest
import importlib
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
bench = importlib.import_module("results")


def _committed() -> dict:
    return json.loads((ROOT / "benchmarks" / "results.json").read_text())


def test_the_committed_record_has_the_layout():
    results = bench.validate(_committed())
    assert re.fullmatch(r"[0-9a-f]{40}", results["run"]["commit"])
    for name, study in results["studies"].items():
        assert re.fullmatch(r"[0-9a-f]{40}", study["commit"]), name
        assert (ROOT / study["script"]).is_file(), study["script"]


def test_the_committed_record_is_of_a_clean_checkout_with_a_clean_build():
    results = _committed()
    assert results["run"]["checkout"] == "clean clone of the commit"
    bb = results["studies"]["book_build"]
    assert (bb["book_build_rc"], bb["book_warnings"]) == (0, 0), bb["warnings"]


def test_every_study_of_run_all_is_a_script_with_run_and_report():
    run_all = importlib.import_module("run_all")
    for _, script in run_all.STUDIES:
        module = importlib.import_module(script)
        assert callable(module.run) and callable(module.report), script


def test_absolute_paths_are_found():
    assert bench.absolute_paths({"x": [{"y": "kept in /tmp/tsfuzzy-clean-1/repo"}]})
    assert bench.absolute_paths("C:\\Users\\me")
    assert bench.absolute_paths("python at /usr/bin/python3")
    assert not bench.absolute_paths(["21 x 21", "556 passed in 126.67s (0:02:06)",
                                     "chapters/01-ts-models-and-pdc.ipynb", "a/b", 1.5])


def _minimal() -> dict:
    run = dict.fromkeys(bench.RUN_FIELDS, 0)
    study = dict.fromkeys(bench.STUDY_FIELDS, 0)
    return {"schema": bench.SCHEMA, "run": run, "studies": {"sweep": study}}


def test_validate_names_what_is_wrong():
    assert bench.validate(_minimal())
    bad = _minimal()
    del bad["studies"]["sweep"]["commit"]
    with pytest.raises(ValueError, match=r"\['sweep'\] lacks \['commit'\]"):
        bench.validate(bad)
    bad = _minimal()
    bad["run"]["venv"] = "/home/me/.venv"
    with pytest.raises(ValueError, match="absolute paths"):
        bench.validate(bad)
    with pytest.raises(ValueError, match="schema"):
        bench.validate({"machine": {}})


def test_markdown_table_checks_its_input():
    with pytest.raises(ValueError, match="align"):
        bench.markdown_table(["a"], [[1]], align="c")
    with pytest.raises(ValueError, match="rows"):
        bench.markdown_table(["a", "b"], [[1]])


def test_the_examples_run(monkeypatch):
    monkeypatch.chdir(ROOT)
    failures, tried = doctest.testmod(bench)
    assert tried >= 5 and failures == 0


@pytest.mark.parametrize("cwd", [".", "book", "chapters", "benchmarks", "tests/browser"])
def test_the_record_is_found_from_any_working_directory(monkeypatch, cwd, tmp_path):
    monkeypatch.chdir(ROOT / cwd)
    assert bench.record_path() == ROOT / "benchmarks" / "results.json"
    assert bench.load() == _committed()
    before = bench.record_path("results_before_issue13.json")
    assert before == ROOT / "benchmarks" / "results_before_issue13.json"
    # outside the repository too: the record is the one next to results.py
    monkeypatch.chdir(tmp_path)
    assert bench.record_path() == ROOT / "benchmarks" / "results.json"


def test_record_path_names_what_is_wrong():
    with pytest.raises(FileNotFoundError, match="benchmarks/no_such_record.json"):
        bench.record_path("no_such_record.json")
    for bad in ("", "benchmarks/results.json", "../README.md", None):
        with pytest.raises(ValueError, match="name: expected a file name"):
            bench.record_path(bad)


def test_the_book_pages_read_the_record_with_results_py():
    # one way to find the record: no page builds its own path to results.json
    for page in ("benchmarks", "distributed"):
        nb = json.loads((ROOT / "book" / f"{page}.ipynb").read_text(encoding="utf-8"))
        code = "\n".join("".join(c["source"]) for c in nb["cells"]
                         if c["cell_type"] == "code")
        assert "bench.load()" in code, page
        assert '"results.json"' not in code and "find_results" not in code, page
