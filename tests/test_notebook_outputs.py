"""The output policy of the committed notebooks (README, "Stored outputs").

nbval compares every stored output of a code cell character by character, so a compared
output may show only digits that the computation determines on any machine. This test
scans the committed notebooks (``chapters/*.ipynb``, ``book/*.ipynb``) without running
them and fails where a compared output

* holds a float with more than :data:`MAX_DIGITS` significant digits,
* holds a glue record of an image (nbval would compare its base64 PNG), or
* holds any glue record: glue calls belong in glue-only cells that nbval ignores.

A cell is not compared when its source has an ``# NBVAL_IGNORE_OUTPUT`` or
``# NBVAL_SKIP`` comment line or the matching tag; such a cell that glues must hold only
glue records, so that ignoring it hides nothing a reader sees.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted(ROOT.glob("chapters/*.ipynb")) + sorted(ROOT.glob("book/*.ipynb"))
#: Most significant digits a float in a compared output may show.
MAX_DIGITS = 6
RECORD = "application/papermill.record/"
IGNORE_MARKERS = {"NBVAL_IGNORE_OUTPUT", "NBVAL_SKIP"}
IGNORE_TAGS = {"nbval-ignore-output", "nbval-skip"}
# a decimal number with a fraction or an exponent; digits glued to letters or to a
# dot on their left (hex ids, version strings' tails) are not numbers of the page
FLOAT = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+(?=[eE]))(?:[eE][-+]?\d+)?(?![\w.])")


def significant_digits(token: str) -> int:
    """Significant digits of a decimal literal: ``'14.9044'`` -> 6, ``'-1.0e-06'`` -> 2."""
    mantissa = re.split(r"[eE]", token.lstrip("+-"))[0].replace(".", "")
    return len(mantissa.lstrip("0")) or 1


def _source(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def is_ignored(cell: dict) -> bool:
    """Whether nbval leaves the outputs of this code cell unchecked (marker or tag)."""
    tags = set(cell.get("metadata", {}).get("tags", []))
    if tags & IGNORE_TAGS:
        return True
    for line in _source(cell).splitlines():
        line = line.strip()
        if line.startswith("#") and line.lstrip("#").strip() in IGNORE_MARKERS:
            return True
    return False


def _texts(output: dict):
    """(mime type, text) of every textual part of one stored output."""
    if output.get("output_type") == "stream":
        text = output.get("text", "")
        yield output.get("name", "stream"), "".join(text) if isinstance(text, list) else text
    for mime, value in output.get("data", {}).items():
        if "image/" in mime:
            continue
        if not isinstance(value, str):
            value = "".join(value) if isinstance(value, list) else json.dumps(value)
        yield mime, value


def violations(nb: dict) -> list[str]:
    """Every breach of the output policy in one notebook (a parsed ``.ipynb`` dict)."""
    found = []
    for index, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        outputs = cell.get("outputs", [])
        if is_ignored(cell):
            if "glue(" in _source(cell):
                for out in outputs:
                    if not all(m.startswith(RECORD) for m in out.get("data", {"": 0})):
                        found.append(f"cell {index}: a glue cell whose output is ignored "
                                     "shows more than glue records")
                        break
            continue
        mimes = {mime for out in outputs for mime in out.get("data", {})}
        if any(m.startswith(RECORD + "image/") for m in mimes):
            found.append(f"cell {index}: glued image in a compared output")
        if any(m.startswith(RECORD) for m in mimes):
            found.append(f"cell {index}: glue record in a compared output (glue in a "
                         "'# NBVAL_IGNORE_OUTPUT' cell)")
        for out in outputs:
            for mime, text in _texts(out):
                for token in FLOAT.findall(text):
                    if significant_digits(token) > MAX_DIGITS:
                        found.append(f"cell {index}: {token} ({mime}) has "
                                     f"{significant_digits(token)} significant digits")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.relative_to(ROOT).as_posix()
                                                 for p in NOTEBOOKS])
def test_compared_outputs_show_determined_digits_only(path):
    found = violations(json.loads(path.read_text(encoding="utf-8")))
    assert not found, f"{path.name}:\n" + "\n".join(found)


def test_there_are_notebooks_to_scan():
    assert len(NOTEBOOKS) >= 8


# -- the scanner itself -----------------------------------------------------------------

def _cell(source, outputs, tags=None):
    return {"cell_type": "code", "execution_count": 1, "source": source,
            "metadata": {"tags": tags} if tags else {}, "outputs": outputs}


def _stream(text):
    return {"output_type": "stream", "name": "stdout", "text": text}


def _record(mime, value):
    return {"output_type": "display_data", "metadata": {},
            "data": {RECORD + mime: value}}


@pytest.mark.parametrize("token, digits", [("14.9044", 6), ("14.90447019870362", 16),
                                           ("-1.0e-06", 2), ("0.000999999999999987", 15),
                                           ("1.4643814776472368e-10", 17), ("0.0", 1),
                                           ("2e-06", 1), ("+3.", 1)])
def test_significant_digits(token, digits):
    assert significant_digits(token) == digits


def test_scanner_flags_long_floats_in_compared_outputs():
    nb = {"cells": [_cell("print(x)", [_stream("area 14.90447019870362\n")]),
                    _cell("x", [{"output_type": "execute_result", "execution_count": 1,
                                 "metadata": {}, "data": {"text/plain": "[0.8221143 1.]"}}]),
                    _cell("print(y)", [_stream("area 14.904, margin below 1e-09, 2.5e-07\n")])]}
    found = violations(nb)
    assert len(found) == 2
    assert found[0].startswith("cell 0: 14.90447019870362")
    assert found[1].startswith("cell 1: 0.8221143")


def test_scanner_flags_glue_records_and_glued_images():
    nb = {"cells": [_cell("glue('a', 1.5, display=False)", [_record("text/plain", "1.5")]),
                    _cell("glue('fig', fig, display=False)",
                          [_record("image/png", "iVBORw0KGgo=")])]}
    found = violations(nb)
    assert any("cell 0: glue record" in f for f in found)
    assert any("cell 1: glued image" in f for f in found)


def test_scanner_respects_ignore_markers_and_tags():
    long_value = [_record("text/plain", "14.90447019870362")]
    nb = {"cells": [_cell("# NBVAL_IGNORE_OUTPUT\nglue('a', x, display=False)", long_value),
                    _cell("import time\n# NBVAL_SKIP\nprint(t)", [_stream("1.23456789 s")]),
                    _cell("print(t)", [_stream("1.23456789 s")], tags=["nbval-ignore-output"]),
                    {"cell_type": "markdown", "source": "pi = 3.14159265358979"}]}
    assert violations(nb) == []


def test_scanner_flags_ignored_glue_cell_that_prints():
    nb = {"cells": [_cell("# NBVAL_IGNORE_OUTPUT\nprint(x)\nglue('a', x, display=False)",
                          [_stream("x = 1.5\n"), _record("text/plain", "1.5")])]}
    assert violations(nb) == [("cell 0: a glue cell whose output is ignored shows more "
                              "than glue records")]


def test_scanner_ignores_digits_that_are_not_decimal_numbers():
    text = "id 0x7f3a2b1c9d8e, version 4.16.0, figure 500x700, count 1234567, v1.2.3.4\n"
    assert violations({"cells": [_cell("print(s)", [_stream(text)])]}) == []
