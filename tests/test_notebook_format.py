"""The notebooks' code fits the book's column.

The HTML book shows a code cell in a column of about 88 characters and cuts longer lines
off. Every code line of the notebooks in ``chapters/`` and ``book/`` is at most
``MAX_LINE`` characters, and the cells are as ``ruff format`` writes them with the
configuration in ``chapters/ruff.toml`` (``make format`` applies it; ``ruff format``
cannot split a long string, so such lines are split by hand).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted([*ROOT.glob("chapters/*.ipynb"), *ROOT.glob("book/*.ipynb")])
MAX_LINE = 88


def _long_lines(path: Path) -> list[str]:
    nb = json.loads(path.read_text(encoding="utf-8"))
    found = []
    for index, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        for lineno, line in enumerate(source.splitlines(), start=1):
            if len(line) > MAX_LINE:
                found.append(f"cell {index} line {lineno} ({len(line)} chars): {line[:60]}...")
    return found


def test_the_formatter_config_says_88():
    for folder in ("chapters", "book"):
        assert (ROOT / folder / "ruff.toml").is_file(), f"{folder}/ruff.toml is missing"
    config = tomllib.loads((ROOT / "chapters" / "ruff.toml").read_text())
    assert config["line-length"] == MAX_LINE
    book = tomllib.loads((ROOT / "book" / "ruff.toml").read_text())
    assert book["extend"] == "../chapters/ruff.toml"


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 2, NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: str(p.relative_to(ROOT)))
def test_code_lines_fit_the_column(path: Path):
    long = _long_lines(path)
    assert not long, (f"{path.relative_to(ROOT)}: {len(long)} code lines over {MAX_LINE} "
                      "characters (run `make format`, then split long strings by hand):\n"
                      + "\n".join(long))


def _ruff() -> list[str]:
    exe = Path(sys.executable).parent / "ruff"
    if exe.exists():
        return [str(exe)]
    if shutil.which("ruff"):
        return ["ruff"]
    return [sys.executable, "-m", "ruff"]


def test_notebooks_are_formatted():
    proc = subprocess.run([*_ruff(), "format", "--check", "--diff",
                           *(str(p.relative_to(ROOT)) for p in NOTEBOOKS)],
                          cwd=ROOT, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, ("`ruff format --check` finds notebooks to reformat "
                                  "(run `make format`):\n" + proc.stdout[-4000:]
                                  + proc.stderr[-2000:])


def test_the_check_catches_a_long_line(tmp_path: Path):
    cell = {"cell_type": "code", "metadata": {}, "outputs": [], "execution_count": None,
            "source": ["x = 1\n", "y = " + "1 + " * 30 + "1\n"]}
    nb = {"cells": [cell], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    path = tmp_path / "long.ipynb"
    path.write_text(json.dumps(nb))
    assert len(_long_lines(path)) == 1
