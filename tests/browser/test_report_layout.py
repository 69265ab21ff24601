"""The reproduction report and the landing page at a 1280-pixel window: the verdicts.

Run after the book is built (``make book``), by ``make browser-test``. On the report
(``book/report.html``) and the landing page (``book/intro.html``), in headless Chromium:

* no table is wider than the content column, none scrolls sideways, and no cell holds
  content (a formula) wider than itself;
* no formula (MathJax) reaches past the right edge of its cell (a cell that clips it
  does not scroll, so the check above does not see it);
* every verdict cell (``book/_ext/verdicts.py`` marks them) holds at least one badge,
  and every badge holds one of the six words, with its own colour, the same on both
  pages, its text readable on its background (contrast at least 4.5:1) in the light
  and in the dark theme; every *finding* badge of the report says, after its word, what
  it found;
* the summary is there on both pages, with one badge and count per verdict, and its
  counts are those of the report's rows (counted here again from the badges); after
  each count it lists exactly the rows of that verdict, each a link to its row;
* the report's evidence opens (``<details>``) and holds the *Computed here* text.

Screenshots of both pages at 1280 px, light and dark, go to ``_build/screenshots/``.
"""

from __future__ import annotations

import functools
import http.server
import os
import threading
from pathlib import Path

import pytest
from _browsing import offline

ROOT = Path(__file__).resolve().parents[2]
HTML = Path(os.environ.get("BOOK_HTML", ROOT / "_build" / "html"))
SHOTS = HTML.parent / "screenshots"
PAGES = ("book/report.html", "book/intro.html")
VERDICTS = ("reproduced", "reproduced with a difference", "not reproduced", "refuted",
            "not checked", "finding")
MIN_CONTRAST = 4.5


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    if not (HTML / "book" / "report.html").is_file():
        pytest.fail(f"no built report in {HTML}: build the book first (make book)")
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


# Tables of the article: their width against the content column, and their scrolling.
_TABLES = """() => {
    const article = document.querySelector('article.bd-article') || document.querySelector('main');
    const cs = getComputedStyle(article);
    const box = article.getBoundingClientRect();
    const left = box.left + parseFloat(cs.paddingLeft);
    const right = box.right - parseFloat(cs.paddingRight);
    return Array.from(article.querySelectorAll('table')).map((t, k) => {
        const r = t.getBoundingClientRect();
        const wrap = t.parentElement;
        const section = t.closest('section');
        return {k, where: section ? section.id : '?', classes: t.className,
                left: r.left, right: r.right, width: r.width, column: right - left,
                columnLeft: left, columnRight: right,
                scroll: Math.max(t.scrollWidth, wrap.scrollWidth),
                client: wrap.clientWidth,
                rows: t.tBodies.length ? t.tBodies[0].rows.length : 0,
                // cells whose content (a formula, say) is wider than the cell
                overflowing: Array.from(t.querySelectorAll('td, th'))
                    .filter(c => c.scrollWidth > c.clientWidth + 1)
                    .map(c => `${c.scrollWidth} px in ${c.clientWidth}: `
                              + c.textContent.trim().slice(0, 60)),
                // formulas that reach past the right edge of their cell (clipped)
                clipped: Array.from(t.querySelectorAll('td mjx-container, th mjx-container'))
                    .filter(m => m.getBoundingClientRect().right
                                 > m.closest('td, th').getBoundingClientRect().right + 1)
                    .map(m => `${m.closest('td, th').className}: `
                              + m.closest('td, th').textContent.trim().slice(0, 60))};
    });
}"""

# Every badge and every verdict cell, with the colours of each badge.
_BADGES = """() => {
    // the verdict word of a badge (a finding's badge adds, after it, what it found)
    const word = b => (b.querySelector('.tsf-badge-word') || b).textContent.trim();
    const badges = Array.from(document.querySelectorAll('main .tsf-badge')).map(b => {
        const cs = getComputedStyle(b);
        const gist = b.querySelector('.tsf-badge-gist');
        return {text: word(b), gist: gist ? gist.textContent.trim() : null,
                cls: b.className, color: cs.color,
                background: cs.backgroundColor, border: cs.borderTopColor,
                inCell: !!b.closest('.tsf-verdict-cell'),
                inSummary: !!b.closest('.tsf-verdict-summary')};
    });
    const cells = Array.from(document.querySelectorAll('main .tsf-verdict-cell')).map(c => ({
        text: c.textContent.trim().slice(0, 80),
        badges: Array.from(c.querySelectorAll('.tsf-badge')).map(word),
        row: (c.closest('tr') || {}).id || null,
        report: !!c.closest('table.tsf-report-table')}));
    const summary = Array.from(document.querySelectorAll('main .tsf-verdict-summary li')).map(
        li => ({badge: (li.querySelector('.tsf-badge') || {}).textContent,
                count: (li.querySelector('.tsf-count') || {}).textContent,
                rows: Array.from(li.querySelectorAll('a.tsf-row-link')).map(
                    a => ({text: a.textContent.trim(), href: a.getAttribute('href')}))}));
    const title = (document.querySelector('main .tsf-summary-title') || {}).textContent;
    return {badges, cells, summary, title};
}"""


def _rgb(css: str) -> tuple[float, ...]:
    inside = css[css.index("(") + 1:css.index(")")]
    return tuple(float(x) for x in inside.replace("/", ",").split(",")[:3])


def _contrast(a: str, b: str) -> float:
    def lum(rgb):
        c = [x / 255 for x in rgb]
        c = [x / 12.92 if x <= 0.03928 else ((x + 0.055) / 1.055) ** 2.4 for x in c]
        return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
    la, lb = sorted((lum(_rgb(a)), lum(_rgb(b))), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def _open(browser, server: str, path: str, theme: str):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    # pydata-sphinx-theme reads the mode from localStorage before it draws the page
    context.add_init_script(f"localStorage.setItem('mode', '{theme}');"
                            f"localStorage.setItem('theme', '{theme}');")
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
    return context, page


@pytest.fixture(scope="module")
def pages(server, browser) -> dict:
    """Per page and theme: the tables and the badges, measured at 1280 px."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    seen = {}
    for path in PAGES:
        for theme in ("light", "dark"):
            context, page = _open(browser, server, path, theme)
            try:
                actual = page.evaluate("() => document.documentElement.dataset.theme")
                seen[path, theme] = {"theme": actual, "tables": page.evaluate(_TABLES),
                                     **page.evaluate(_BADGES)}
                name = path.replace("/", "__").removesuffix(".html")
                page.screenshot(path=str(SHOTS / f"{name}__1280_{theme}.png"), full_page=True)
            finally:
                context.close()
    return seen


@pytest.mark.parametrize("path", PAGES)
def test_no_table_is_wider_than_the_column(pages, path):
    tables = pages[path, "light"]["tables"]
    assert tables, f"{path}: no table"
    wide = [t for t in tables
            if t["width"] > t["column"] + 1 or t["right"] > t["columnRight"] + 1
            or t["scroll"] > t["client"] + 1]
    assert not wide, (f"{path}: tables wider than the {tables[0]['column']:.0f}-px column "
                      f"at 1280 px: " + "; ".join(
                          f"#{t['where']} table {t['k']}: {t['width']:.0f} px, scrolls "
                          f"{t['scroll']} in {t['client']}" for t in wide))
    cut = [f"#{t['where']} table {t['k']}: {c}" for t in tables for c in t["overflowing"]]
    assert not cut, f"{path}: cells whose content is wider than the cell: {cut}"
    clipped = [f"#{t['where']} table {t['k']}: {c}" for t in tables for c in t["clipped"]]
    assert not clipped, f"{path}: formulas past the right edge of their cell: {clipped}"


@pytest.mark.parametrize("path", PAGES)
def test_every_verdict_cell_holds_verdict_badges(pages, path):
    seen = pages[path, "light"]
    assert seen["cells"], f"{path}: no verdict cell"
    empty = [c["text"] for c in seen["cells"] if not c["badges"]]
    assert not empty, f"{path}: verdict cells without a badge: {empty}"
    words = {b["text"] for b in seen["badges"]}
    assert words <= set(VERDICTS), f"{path}: badges that are not verdicts: {words - set(VERDICTS)}"
    if path == "book/report.html":
        # every table of the report is laid out in three columns with its verdicts
        assert all("tsf-report-table" in t["classes"] for t in seen["tables"]), seen["tables"]
        assert sum(t["rows"] for t in seen["tables"]) == sum(c["report"] for c in seen["cells"])
        # every finding says what it found, in a few words
        findings = [b for b in seen["badges"] if b["text"] == "finding" and b["inCell"]]
        assert findings, f"{path}: no finding"
        mute = [b["cls"] for b in findings if not b["gist"]]
        assert not mute, f"{path}: finding badges that do not say what was found: {mute}"
        long = [b["gist"] for b in findings if len(b["gist"].split()) > 12]
        assert not long, f"{path}: finding badges longer than a few words: {long}"


def test_each_verdict_has_its_own_colour_the_same_on_both_pages(pages):
    for theme in ("light", "dark"):
        colours: dict[str, set] = {}
        for path in PAGES:
            assert pages[path, theme]["theme"] == theme, (path, pages[path, theme]["theme"])
            for b in pages[path, theme]["badges"]:
                colours.setdefault(b["text"], set()).add((b["color"], b["background"],
                                                          b["border"]))
        assert set(colours) == set(VERDICTS), (theme, set(colours))
        assert all(len(c) == 1 for c in colours.values()), (theme, colours)
        backgrounds = [next(iter(c))[1] for c in colours.values()]
        assert len(set(backgrounds)) == len(VERDICTS), (theme, colours)
        low = {word: round(_contrast(fg, bg), 2) for word, c in colours.items()
               for fg, bg, _ in c if _contrast(fg, bg) < MIN_CONTRAST}
        assert not low, f"{theme} theme: badge text below {MIN_CONTRAST}:1 contrast: {low}"


def test_the_summary_counts_the_report_rows_on_both_pages(pages):
    report = pages["book/report.html", "light"]
    rows = [c["badges"] for c in report["cells"] if c["report"]]
    expected = {v: sum(v in set(r) for r in rows) for v in VERDICTS}
    for path in PAGES:
        seen = pages[path, "light"]
        summary = {s["badge"].strip(): int(s["count"]) for s in seen["summary"]}
        assert list(summary) == list(VERDICTS), (path, seen["summary"])
        assert summary == expected, (path, summary, expected)
        assert seen["title"].startswith(f"{len(rows)} rows of the"), (path, seen["title"])


def test_the_summary_lists_the_rows_of_each_count_on_both_pages(pages):
    report = pages["book/report.html", "light"]
    rows = [(c["row"], c["badges"]) for c in report["cells"] if c["report"]]
    assert all(row for row, _ in rows), "report rows without an id"
    assert len({row for row, _ in rows}) == len(rows), "two report rows with the same id"
    expected = {v: [row for row, verdicts in rows if v in verdicts] for v in VERDICTS}
    for path in PAGES:
        prefix = "" if path == "book/report.html" else "report.html"
        for item in pages[path, "light"]["summary"]:
            verdict = item["badge"].strip()
            hrefs = [link["href"] for link in item["rows"]]
            assert hrefs == [f"{prefix}#{row}" for row in expected[verdict]], (
                path, verdict, hrefs, expected[verdict])
            assert len(hrefs) == int(item["count"]), (path, verdict, hrefs, item["count"])
            # the number shown is the row's number
            assert [link["text"] for link in item["rows"]] == [
                row.rsplit("-", 1)[1] for row in expected[verdict]], (path, item)


def test_the_evidence_opens_and_holds_the_computed_values(server, browser):
    context, page = _open(browser, server, "book/report.html", "light")
    try:
        details = page.locator("table.tsf-report-table details.tsf-evidence")
        n = details.count()
        rows = page.locator("table.tsf-report-table tbody tr").count()
        assert n == rows, (n, rows)
        first = details.first
        assert not first.evaluate("d => d.open")
        first.locator("summary").click()
        assert first.evaluate("d => d.open")
        body = first.locator(".tsf-evidence-body")
        assert body.is_visible()
        assert "random gains" in body.inner_text()
    finally:
        context.close()
