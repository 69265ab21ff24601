"""The built HTML book, as a reader gets it: every page in headless Chromium.

Run after the book is built (``make book``), by ``make browser-test``. The test serves
``_build/html`` on 127.0.0.1, opens every page in Debian's Chromium through
Playwright, and checks, for each page:

* no request leaves the machine (everything, MathJax included, is served by the book);
* no console error, except the exact messages listed in ``ACCEPTED_CONSOLE_ERRORS``;
* every image is loaded (non-zero natural size);
* every equation is typeset by MathJax (no raw ``\\(``, ``\\[`` or ``$$`` left in the text);
* every display equation, number included, fits the width of its box in a 1280-pixel
  window (no sideways scrolling to see its right end);
* every internal link resolves to a file of the build, and its ``#anchor`` to an id;
* every chapter page offers its ``.ipynb`` for download;

and writes a screenshot of the page's first screen under ``_build/screenshots/``.
On every page built from a notebook it also measures the code blocks, and a second test
checks them: no code block (input cell, output, code in the text) is wider than its box
in the 1280-pixel window, and an input box holds the 88 columns the code cells are
formatted to (book/_static/tsfuzzy.css).
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import threading
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from _browsing import offline

ROOT = Path(__file__).resolve().parents[2]
# BOOK_HTML points the test at a build elsewhere (e.g. jupyter-book --path-output DIR).
HTML = Path(os.environ.get("BOOK_HTML", ROOT / "_build" / "html"))
SHOTS = HTML.parent / "screenshots"

# Messages that a bare Jupyter Book 1 page logs in Chromium, accepted by exact text:
# sphinx-book-theme logs this when the browser has no stored theme mode yet (every
# fresh profile, as here) and falls back to "auto", which is the intended default.
ACCEPTED_CONSOLE_ERRORS = {
    "Got invalid theme mode: . Resetting to auto.",
}

RAW_MATH = re.compile(r"\\\(|\\\)|\\\[|\\\]|\$\$")


def _pages() -> list[str]:
    if not HTML.is_dir():
        return []
    skip = ("_static", "_sources", "_images")
    return sorted(str(p.relative_to(HTML)) for p in HTML.rglob("*.html")
                  if not p.relative_to(HTML).parts[0] in skip)


PAGES = _pages()
# Pages built from a notebook (chapters/ and the notebooks of book/): their code cells are
# formatted to CODE_COLUMNS columns (chapters/ruff.toml).
NOTEBOOK_PAGES = [p for p in PAGES if (HTML / "_sources" / p).with_suffix(".ipynb").is_file()]
#: The code blocks of each notebook page, as test_page measured them (_CODE_BLOCKS).
CODE_BLOCKS: dict[str, list[dict]] = {}
CODE_COLUMNS = 88
MIN_CODE_FONT_PX = 12


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


@functools.cache
def _ids(path: Path) -> frozenset[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    return frozenset(re.findall(r'\sid="([^"]+)"', text))


def test_the_book_was_built():
    assert (HTML / "index.html").is_file(), "build the book first: make book"
    assert len(PAGES) >= 3, f"too few pages in {HTML}: {PAGES}"


@pytest.mark.parametrize("page_path", PAGES)
def test_page(page_path: str, server: str, browser) -> None:
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    external = offline(page)
    console_errors: list[str] = []
    failed: list[str] = []

    page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: console_errors.append(f"uncaught: {e}"))
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.on("response", lambda r: failed.append(f"{r.status} {r.url}") if r.status >= 400
            else None)

    page.goto(f"{server}/{page_path}", wait_until="load")
    if page_path == "index.html":  # Jupyter Book's redirect to the landing page
        page.wait_for_url("**/book/intro.html")
        page.wait_for_load_state("load")
    page.evaluate("""async () => {
        if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
            await MathJax.startup.promise;
        }
    }""")
    page.wait_for_load_state("networkidle")

    # MathJax: every math element typeset, and no raw TeX delimiters in the text.
    math = page.evaluate("""() => {
        const els = Array.from(document.querySelectorAll('.math'));
        return {
            total: els.length,
            untypeset: els.filter(e => !e.querySelector('mjx-container')
                                       && e.tagName !== 'MJX-CONTAINER')
                          .map(e => e.textContent.slice(0, 80)),
            hasMathJax: !!window.MathJax,
        };
    }""")
    # Every typeset display equation fits its box at this window width (1280 px): the
    # width of the typeset math, plus that of the equation number floated beside it.
    wide = page.evaluate("""() => Array.from(
        document.querySelectorAll('mjx-container[display="true"]')).map(c => {
            const box = c.closest('div.math') || c.parentElement;
            const math = c.querySelector('mjx-math') || c;
            const eqno = box.querySelector('.eqno');
            const width = math.getBoundingClientRect().width
                + (eqno ? eqno.getBoundingClientRect().width : 0);
            let where = box.id, e = box;
            while (!where && e) {  // else the section it is in
                e = e.parentElement;
                where = e && e.tagName === 'SECTION' ? e.id : '';
            }
            return {where: where || '?', width: Math.round(width), box: box.clientWidth};
        }).filter(m => m.width > m.box + 1)""")
    n_display = page.locator('mjx-container[display="true"]').count()
    text = page.evaluate("""() => {
        const main = document.querySelector('main') || document.body;
        const clone = main.cloneNode(true);
        clone.querySelectorAll('pre, code, .highlight, script, style, mjx-container, '
                               + 'mjx-assistive-mml').forEach(e => e.remove());
        return clone.innerText;
    }""")
    raw = [m.group(0) + text[max(0, m.start() - 30):m.end() + 30].replace("\n", " ")
           for m in RAW_MATH.finditer(text)]

    images = page.evaluate("""() => Array.from(document.images)
        .filter(i => !(i.complete && i.naturalWidth > 0 && i.naturalHeight > 0))
        .map(i => i.currentSrc || i.src)""")

    hrefs = page.evaluate("() => Array.from(document.querySelectorAll('a[href]'))"
                          ".map(a => a.href)")
    broken = []
    for href in hrefs:
        parts = urlsplit(href)
        if parts.scheme not in ("http", "https") or parts.hostname != "127.0.0.1":
            continue
        target = HTML / unquote(parts.path).lstrip("/")
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file() or parts.fragment and target.suffix == ".html" \
                and unquote(parts.fragment) not in _ids(target):
            broken.append(href)

    # Notebook pages offer their .ipynb for download (sphinx-book-theme's button).
    downloads = [h for h in hrefs if urlsplit(h).path.endswith(".ipynb")]

    # The code blocks of a notebook page, measured here rather than by loading every
    # page a second time (test_code_blocks_fit_their_box_at_1280_px reads the result).
    if page_path in NOTEBOOK_PAGES:
        page.evaluate("() => document.fonts.ready")
        CODE_BLOCKS[page_path] = page.evaluate(_CODE_BLOCKS)

    # The screenshot is the page's first screen, as a reader opens it. A full-page shot
    # (Chromium lays out and paints the whole page as one image) took 2-6 s a page, and
    # the API reference's (221,125 px tall) timed out at 30 s on a busy machine.
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / (page_path.replace("/", "__") + ".png")))
    context.close()

    assert not external, f"{page_path} fetches from outside: {external}"
    assert not failed, f"{page_path}: failed requests {failed}"
    errors = [e for e in console_errors if e not in ACCEPTED_CONSOLE_ERRORS]
    assert not errors, f"{page_path}: console errors {errors}"
    assert not images, f"{page_path}: images not loaded {images}"
    assert not math["untypeset"], f"{page_path}: math not typeset {math['untypeset']}"
    if math["total"]:
        assert math["hasMathJax"], f"{page_path} has math but MathJax did not load"
    assert not raw, f"{page_path}: raw TeX left in the text: {raw[:5]}"
    assert not wide, (f"{page_path}: {len(wide)} of {n_display} display equations wider "
                      f"than their box (break them with aligned/gathered): {wide}")
    assert not broken, f"{page_path}: broken internal links {broken}"
    if page_path.startswith("chapters/"):
        assert downloads, f"{page_path} offers no .ipynb download"


# Every <pre> of the article: its size, font, padding, and its longest line.
_CODE_BLOCKS = """() => {
    const canvas = document.createElement('canvas').getContext('2d');
    return Array.from(document.querySelectorAll('main pre')).map((pre, k) => {
        const cs = getComputedStyle(pre);
        canvas.font = `${cs.fontStyle} ${cs.fontWeight} ${cs.fontSize} ${cs.fontFamily}`;
        const lines = pre.textContent.replace(/\\n$/, '').split('\\n');
        const longest = lines.reduce((a, b) => (b.length > a.length ? b : a), '');
        const section = pre.closest('section');
        return {
            k,
            kind: pre.closest('div.cell_output') ? 'output'
                : pre.closest('div.cell_input') ? 'input' : 'text',
            where: section ? section.id : '?',
            scroll: pre.scrollWidth,
            client: pre.clientWidth,
            text: pre.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight),
            charWidth: canvas.measureText('0'.repeat(100)).width / 100,
            fontPx: parseFloat(cs.fontSize),
            longest: longest.length,
            start: longest.slice(0, 50),
        };
    });
}"""


def test_code_blocks_fit_their_box_at_1280_px() -> None:
    """No code block of a notebook page scrolls sideways in a 1280-pixel window.

    The blocks are measured by :func:`test_page` (which runs first, in this module's
    order) on every notebook page it opens."""
    assert NOTEBOOK_PAGES, f"no page built from a notebook in {HTML}: build the book first"
    missing = [p for p in NOTEBOOK_PAGES if p not in CODE_BLOCKS]
    assert not missing, f"test_page did not measure the code blocks of {missing}"
    wide, narrow, small = [], [], []
    n_blocks = 0
    for page_path in NOTEBOOK_PAGES:
        blocks = CODE_BLOCKS[page_path]
        n_blocks += len(blocks)
        for b in blocks:
            where = f"{page_path} #{b['where']} ({b['kind']} block {b['k']})"
            if b["scroll"] > b["client"] + 1:
                wide.append(f"{where}: {b['scroll']} px of content in {b['client']} px, "
                            f"longest line {b['longest']} columns: {b['start']!r}")
            columns = b["text"] / b["charWidth"]
            if b["kind"] == "input" and columns < CODE_COLUMNS:
                narrow.append(f"{where}: {columns:.1f} columns")
            if b["fontPx"] < MIN_CODE_FONT_PX:
                small.append(f"{where}: {b['fontPx']} px")
    assert n_blocks, f"no code block in {NOTEBOOK_PAGES}"
    assert not wide, (f"{len(wide)} of {n_blocks} code blocks wider than their box at "
                      "1280 px (they scroll sideways):\n" + "\n".join(wide))
    assert not narrow, (f"{len(narrow)} input boxes hold fewer than {CODE_COLUMNS} columns "
                        "at 1280 px:\n" + "\n".join(sorted(set(narrow))[:20]))
    assert not small, (f"code set below {MIN_CODE_FONT_PX} px:\n"
                       + "\n".join(sorted(set(small))[:20]))
