"""What a reviewer reads first, and markup that must not reach the reader.

Run after the book is built (``make book``), by ``make browser-test``. In headless
Chromium, at a 1280-pixel window:

* the report's "In short" comes before its tables and states, on the first screen, the
  verdict on the paper's general claim (the derivative term makes the conditions less
  conservative) and the two counts behind it (a certified gain of L in N of M random
  models and in N' of M' plant-like ones). The verdict and the four numbers are those
  of the report's row on that claim (the row whose *Where* links to chapter 9's
  ``ch9-claim``), and each is a value pasted by ``glue`` in both places, never typed;
  every refuted claim's verdict is on that first screen too;
* the landing page's table states the same verdict and counts, pasted the same way;
* the rendered prose of the report and of chapter 11 shows no raw markup: no ``$`` of
  unrendered math, no MyST role (``{ref}`` and the like), no ASCII stand-in for a
  formula (``|hdot|``), and no equation or figure label of the paper's LaTeX source
  (such as ``(closed_loop_old)`` or ``fig. stab_space``) where its number belongs.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import threading
from pathlib import Path

import pytest
from _browsing import offline

ROOT = Path(__file__).resolve().parents[2]
HTML = Path(os.environ.get("BOOK_HTML", ROOT / "_build" / "html"))
REPORT = "book/report.html"
LANDING = "book/intro.html"
CHAPTER_11 = "chapters/11-design-specifications.html"
WIDTH, HEIGHT = 1280, 900

# The labels of the paper's equations and figures (\label{eq:...}, \label{fig:...} in its
# LaTeX source). The book cites them by their numbers: (2.4), Fig. 1.
EQUATION_LABELS = (
    "TS-model", "tradPDC", "closed_loop_old", "lyap_fuzzy", "der_lyap_fuzzy",
    "prop_der_mf", "der_lyap_fuzzy_cl", "rectangle", "plane", "exact_poly", "newPDC",
    "closed_loop_new", "der_lyap_fuzzy_new_cl", "theo:linear", "theo_suff", "vertexH",
    "partial1", "partial2", "hyper_rect", "omega1", "qii", "qij", "Xiuq", "lyapQF",
    "initial_level1", "vector_single_one", "initial_level2", "bounded_lyap",
    "hdot_exploded", "bounded_lyap_exploded", "lyapQuad")
FIGURE_LABELS = ("stab_space", "compare_DOA", "quiver", "traj")
_LABEL = re.compile(r"\((?:eq:\s*)?(?:" + "|".join(map(re.escape, EQUATION_LABELS))
                    + r")\)|\bfig\.\s*(?:" + "|".join(FIGURE_LABELS) + r")\b")
# a MyST role or directive left as text: {ref}`...`, {doc}, {glue:text}, {prf:ref}, ...
_ROLE = re.compile(r"\{[a-z]+(?::[a-z-]+)*\}`?")
# an ASCII stand-in for a formula
_ASCII = re.compile(r"\|hdot\||\bhdot\b")

# The prose of the page as a reader sees it: the article without code, outputs and
# typeset math (MathJax's own output), pasted values marked [[...]].
_PROSE = """(selector) => {
    const root = document.querySelector(selector || 'article.bd-article');
    const copy = root.cloneNode(true);
    copy.querySelectorAll('pre, code, script, style, mjx-container, .cell_output, '
                          + '.cell_input, .headerlink, .MathJax').forEach(n => n.remove());
    copy.querySelectorAll('.pasted-text').forEach(
        n => n.replaceWith(document.createTextNode(`[[${n.textContent.trim()}]]`)));
    return copy.textContent.replace(/\\s+/g, ' ');
}"""

# The report: "In short" (where it is, its paragraphs with their top edges) and the row
# on the general claim, each as prose with the pasted values marked.
_REPORT = """() => {
    const prose = (el) => {
        const copy = el.cloneNode(true);
        copy.querySelectorAll('mjx-container, .MathJax, script').forEach(
            n => n.replaceWith(document.createTextNode('\u00b7')));
        copy.querySelectorAll('.pasted-text').forEach(
            n => n.replaceWith(document.createTextNode(`[[${n.textContent.trim()}]]`)));
        // a badge: {{word}}, or [[word]] if the verdict was pasted by glue
        copy.querySelectorAll('.tsf-badge').forEach(n => {
            const w = (n.querySelector('.tsf-badge-word') || n).textContent.trim();
            const pasted = n.classList.contains('tsf-badge-pasted');
            n.replaceWith(document.createTextNode(pasted ? `[[${w}]]` : `{{${w}}}`));
        });
        return copy.textContent.replace(/\\s+/g, ' ').trim();
    };
    const section = document.querySelector('section#in-short');
    const first = document.querySelector('article table');
    const rows = Array.from(document.querySelectorAll('table.tsf-report-table tbody tr'));
    const general = rows.filter(r => Array.from(r.querySelectorAll('.tsf-where-cell a'))
        .some(a => (a.getAttribute('href') || '').endsWith('#ch9-claim')));
    const refuted = rows.filter(r => Array.from(
        r.querySelectorAll('.tsf-verdict-cell .tsf-badge-refuted')).length);
    return {
        scrollY: window.scrollY,
        inShort: section ? {
            beforeTables: !!(first && (section.compareDocumentPosition(first)
                                       & Node.DOCUMENT_POSITION_FOLLOWING)),
            paragraphs: Array.from(section.querySelectorAll(':scope > p')).map(
                p => ({text: prose(p), top: p.getBoundingClientRect().top,
                       bottom: p.getBoundingClientRect().bottom}))} : null,
        general: general.map(r => ({
            id: r.id,
            evidence: prose(r.querySelector('.tsf-evidence-body')),
            verdict: prose(r.querySelector('.tsf-verdict-cell'))})),
        refuted: refuted.length,
    };
}"""

_LANDING = """() => {
    const prose = (el) => {
        const copy = el.cloneNode(true);
        copy.querySelectorAll('mjx-container, .MathJax, script').forEach(
            n => n.replaceWith(document.createTextNode('\u00b7')));
        copy.querySelectorAll('.pasted-text').forEach(
            n => n.replaceWith(document.createTextNode(`[[${n.textContent.trim()}]]`)));
        // a badge: {{word}}, or [[word]] if the verdict was pasted by glue
        copy.querySelectorAll('.tsf-badge').forEach(n => {
            const w = (n.querySelector('.tsf-badge-word') || n).textContent.trim();
            const pasted = n.classList.contains('tsf-badge-pasted');
            n.replaceWith(document.createTextNode(pasted ? `[[${w}]]` : `{{${w}}}`));
        });
        return copy.textContent.replace(/\\s+/g, ' ').trim();
    };
    return Array.from(document.querySelectorAll('table.tsf-verdict-table tbody tr')).map(
        r => ({cells: Array.from(r.children).map(prose),
               visible: r.getBoundingClientRect().width > 0}));
}"""

# "[[40]] of [[2,016]] random models": a count pasted by glue, "of", a pasted total
_PAIR = r"\[\[([^\]]+)\]\] of \[\[([^\]]+)\]\]"
# in the report's row: "... gain ... in [[40]] of [[2,016]] models", first the random
# population, then the plant-like one
_ROW_GAIN = re.compile(r"gain[^\[]*? in " + _PAIR + r" models")
_RANDOM = re.compile(_PAIR + r" random models")
_PLANTS = re.compile(_PAIR + r" (?:models built like plants|plant-like)")
_PASTED = re.compile(r"\[\[([^\]]+)\]\]")


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    if not (HTML / REPORT).is_file():
        pytest.fail(f"no built report in {HTML}: build the book first (make book)")
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


def _evaluate(browser, server: str, path: str, script: str, arg=None):
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page = context.new_page()
        offline(page)
        page.goto(f"{server}/{path}", wait_until="load")
        page.evaluate("""async () => {
            if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
                await MathJax.startup.promise;
            }
        }""")
        page.wait_for_load_state("networkidle")
        page.evaluate("() => document.fonts.ready")
        return page.evaluate(script, arg)
    finally:
        context.close()


@pytest.fixture(scope="module")
def report(server, browser) -> dict:
    seen = _evaluate(browser, server, REPORT, _REPORT)
    assert seen["general"], "no report row links to chapter 9's ch9-claim"
    assert len(seen["general"]) == 1, [r["id"] for r in seen["general"]]
    return seen


@pytest.fixture(scope="module")
def general(report) -> dict:
    """The report's row on the general claim: its verdict and its two counts."""
    row = report["general"][0]
    # the verdict is pasted ([[...]]), never typed ({{...}})
    verdicts = _PASTED.findall(row["verdict"])
    assert len(verdicts) == 1 and "{{" not in row["verdict"], (row["id"], row["verdict"])
    counts = _ROW_GAIN.findall(row["evidence"])
    assert len(counts) >= 2, (row["id"], row["evidence"])
    return {"id": row["id"], "verdict": verdicts[0], "random": counts[0],
            "plants": counts[1]}


def _states_the_general_verdict(text: str, general: dict, where: str) -> None:
    pasted = _PASTED.findall(text)
    assert general["verdict"] in pasted, (
        f"{where}: the verdict {general['verdict']!r} of row {general['id']} is not "
        f"pasted here: {text[:300]}")
    random, plants = _RANDOM.findall(text), _PLANTS.findall(text)
    assert general["random"] in random, (
        f"{where}: not the random models' count {general['random']} of row "
        f"{general['id']} (pasted): {random} in {text[:300]}")
    assert general["plants"] in plants, (
        f"{where}: not the plant-like models' count {general['plants']} of row "
        f"{general['id']} (pasted): {plants} in {text[:300]}")


def test_in_short_states_the_general_verdict_on_the_first_screen(report, general):
    short = report["inShort"]
    assert short, f"{REPORT}: no section 'In short'"
    assert short["beforeTables"], f"{REPORT}: 'In short' comes after the tables"
    assert report["scrollY"] == 0
    first = [p for p in short["paragraphs"] if "general claim" in p["text"]]
    assert first, f"{REPORT}: no paragraph of 'In short' on the general claim"
    para = first[0]
    assert para["bottom"] <= HEIGHT, (
        f"{REPORT}: the general claim's verdict ends {para['bottom']:.0f} px down, below "
        f"the first screen ({HEIGHT} px at {WIDTH} px)")
    _states_the_general_verdict(para["text"], general, f"{REPORT}, In short")


def test_in_short_names_the_refuted_claims_on_the_first_screen(report):
    short = report["inShort"]
    on_screen = " ".join(p["text"] for p in short["paragraphs"] if p["top"] < HEIGHT)
    if report["refuted"]:
        assert "[[refuted]]" in on_screen, (
            f"{REPORT}: {report['refuted']} refuted row(s), and no pasted 'refuted' on the "
            f"first screen of 'In short'")


def test_the_landing_page_states_the_general_verdict(server, browser, general):
    rows = _evaluate(browser, server, LANDING, _LANDING)
    assert rows, f"{LANDING}: no table with a Verdict column"
    found = [r for r in rows if r["visible"] and _RANDOM.search(" ".join(r["cells"]))]
    assert found, f"{LANDING}: no row states the counts of the general claim"
    cells = found[0]["cells"]
    _states_the_general_verdict(" ".join(cells), general, f"{LANDING}, headline table")
    # the verdict cell shows it as a badge of a pasted value
    assert _PASTED.findall(cells[-1]) == [general["verdict"]], (
        f"{LANDING}: the verdict cell does not show the pasted {general['verdict']!r}: "
        f"{cells[-1]}")


@pytest.mark.parametrize("path", [REPORT, CHAPTER_11])
def test_no_raw_markup_in_the_prose(server, browser, path):
    if not (HTML / path).is_file():
        pytest.fail(f"{path} is not built in {HTML}")
    text = _evaluate(browser, server, path, _PROSE)
    found = []
    for name, pattern in (("raw $", re.compile(r"\$")), ("MyST role", _ROLE),
                          ("ASCII formula", _ASCII), ("LaTeX label", _LABEL)):
        for m in pattern.finditer(text):
            found.append(f"{name}: ...{text[max(0, m.start() - 60):m.end() + 40]}...")
    assert not found, f"{path}: " + "\n".join(found)
