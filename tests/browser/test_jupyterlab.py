"""A reader's path through the notebooks: ``make lab``, open chapter 1, run all cells.

The test starts JupyterLab the way a reader does, with ``make lab`` (so with the Makefile's
options and the ``.venv`` kernel), on 127.0.0.1 with a random token, serving a copy of
``chapters/`` (running the cells must not touch the committed notebooks, and JupyterLab
autosaves). It drives JupyterLab in headless Chromium and checks:

* the file browser lists every chapter notebook;
* after Edit > Clear Outputs of All Cells and Run > Run All Cells every code cell has run, in order ([1], [2], ...), with no
  error and no stderr output that the committed notebook does not have;
* the last code cell whose output nbval compares shows the committed output (the same
  text), and every later cell shows output of the same kinds as the committed one;
* no request of the page left the machine, and every connection of the server and the
  kernel is to 127.0.0.1;

A second test opens chapter 1 the same way and checks that its markdown is rendered as
MyST by jupyterlab-myst (pinned in requirements.txt), not by JupyterLab's own renderer:
no raw role or directive text (``{eq}``, ``{ref}``, ``{prf:...}``, ``{footcite}``,
``{cite}``, ...) is visible, every ``{eq}`` reference is a numbered link to its
equation, every ``{prf:...}`` box is rendered, and the only unresolved reference and the
only error box are the ones the README lists as differences from the HTML book.

Both save screenshots under ``_build/screenshots/``. The server is stopped, and the
kernel with it, whether the test passes or not: the fixture starts ``make lab`` in a
process group of its own and ends it (SIGTERM, then SIGKILL for what is left, the
kernel included, which the server starts in a session of its own).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import psutil
import pytest
from _browsing import offline

ROOT = Path(__file__).resolve().parents[2]
CHAPTER = "01-ts-models-and-pdc.ipynb"
SHOTS = ROOT / "_build" / "screenshots"
START_TIMEOUT_S = 120
RUN_TIMEOUT_S = 600
SANITIZE = ROOT / "tests" / "nbval_sanitize.cfg"

# MyST source that must not be visible once jupyterlab-myst has rendered the markdown:
# roles ({eq}`...`, {prf:ref}, {footcite:p}, ...), directive names and options (JupyterLab's
# own renderer shows a directive's body as a code block, ":label: ..." included), the
# label after a display equation ("$$ ... $$ (eq-...)") and targets "(label)=".
RAW_MYST = re.compile(
    r"\{(eq|ref|numref|doc|download|term|prf:[a-z]+|footcite(:[a-z]+)?|cite(:[a-z]+)?"
    r"|glue(:[a-z]+)?|footbibliography|bibliography)\}"
    r"|^:(label|class|name):|\(eq-[\w-]+\)|^\([\w-]+\)=\s*$", re.MULTILINE)
# What jupyterlab-myst cannot do in chapter 1 (the README's JupyterLab section lists it):
# the figure is labelled in its code cell's metadata (myst-nb's mystnb.figure.name),
# which jupyterlab-myst does not read, so {numref}`fig-quadratic-decrease` stays its label
# text; and {footbibliography} (sphinxcontrib-bibtex) is not a MyST directive.
ACCEPTED_UNRESOLVED = {"fig-quadratic-decrease"}
ACCEPTED_ERROR_BOXES = {"footbibliography - Unknown Directive"}
UNRESOLVED = re.compile(r"Cross reference target was not found: (\S+)")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _settings(folder: Path) -> None:
    """JupyterLab user settings for the test: no news question, no update check."""
    notification = folder / "@jupyterlab" / "apputils-extension"
    notification.mkdir(parents=True)
    (notification / "notification.jupyterlab-settings").write_text(
        json.dumps({"fetchNews": "false", "checkForUpdates": False}))


def _stop(group: int, known: list[psutil.Process]) -> list[str]:
    """End the process group (the server), then whatever it started; what is left."""
    try:
        os.killpg(group, signal.SIGTERM)  # the server shuts its kernels down
    except ProcessLookupError:
        pass
    _, alive = psutil.wait_procs(known, timeout=20)
    for proc in alive:
        try:
            proc.kill()
        except psutil.NoSuchProcess:
            pass
    try:
        os.killpg(group, signal.SIGKILL)
    except ProcessLookupError:
        pass
    _, alive = psutil.wait_procs(known, timeout=10)
    return [f"{p.pid} {p.name()}" for p in alive if p.is_running()
            and p.status() != psutil.STATUS_ZOMBIE]


@pytest.fixture
def lab(tmp_path: Path):
    """JupyterLab started by ``make lab`` on a copy of chapters/; stopped at the end."""
    served = tmp_path / "served"
    shutil.copytree(ROOT / "chapters", served / "chapters")
    _settings(tmp_path / "settings")
    env = dict(os.environ)
    env.update({  # a fresh Jupyter environment: none of the user's configuration
        "JUPYTER_CONFIG_DIR": str(tmp_path / "config"),
        "JUPYTER_DATA_DIR": str(tmp_path / "data"),
        "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(tmp_path / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "workspaces"),
        "IPYTHONDIR": str(tmp_path / "ipython"),
    })
    token = secrets.token_hex(16)
    port = _free_port()
    args = f"--no-browser --ServerApp.ip=127.0.0.1 --ServerApp.port={port} " \
           f"--ServerApp.port_retries=0 --IdentityProvider.token={token}"
    log = (tmp_path / "lab.log").open("w")
    proc = subprocess.Popen(["make", "--no-print-directory", "lab", f"LAB_ROOT={served}",
                             f"LAB_ARGS={args}"], cwd=ROOT, env=env, stdout=log,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True)
    group = os.getpgid(proc.pid)
    base = f"http://127.0.0.1:{port}"
    known: list[psutil.Process] = [psutil.Process(proc.pid)]

    def descendants() -> list[psutil.Process]:
        try:
            known.extend(p for p in psutil.Process(proc.pid).children(recursive=True)
                         if p not in known)
        except psutil.NoSuchProcess:
            pass
        return known

    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # no proxy
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if proc.poll() is not None:
                pytest.fail(f"make lab exited with {proc.returncode}:\n"
                            + (tmp_path / "lab.log").read_text()[-3000:])
            try:
                req = urllib.request.Request(f"{base}/api/status",
                                             headers={"Authorization": f"token {token}"})
                with opener.open(req, timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"JupyterLab did not answer within {START_TIMEOUT_S} s")
            time.sleep(0.5)
        yield {"base": base, "token": token, "served": served, "descendants": descendants,
               "log": tmp_path / "lab.log"}
    finally:
        descendants()
        left = _stop(group, known)
        log.close()
        assert not left, f"processes left behind by make lab: {left}"


def _expected(nb: dict) -> tuple[int, str, list[list[str]], list[int]]:
    """From the committed notebook: the last compared cell's text, the output kinds."""
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    ignored = ("# NBVAL_IGNORE_OUTPUT", "# NBVAL_SKIP")
    compared = [i for i, c in enumerate(code)
                if not "".join(c["source"]).lstrip().startswith(ignored)
                and not set(c.get("metadata", {}).get("tags", [])) & {"nbval-ignore-output",
                                                                       "nbval-skip"}
                and any(o["output_type"] in ("stream", "execute_result") for o in c["outputs"])]
    assert compared, "the chapter has no compared text output"
    last = compared[-1]
    text = ""
    for o in code[last]["outputs"]:
        if o["output_type"] == "stream" and o["name"] == "stdout":
            text += "".join(o["text"])
        elif o["output_type"] == "execute_result":
            text += "".join(o["data"].get("text/plain", ""))
    kinds = [[_kind(o) for o in c["outputs"]] for c in code]
    stderr = [sum(k == "stderr" for k in ks) for ks in kinds]
    return last, text, kinds, stderr


def _kind(output: dict) -> str:
    if output["output_type"] == "stream":
        return output["name"]
    if output["output_type"] == "error":
        return "error"
    data = output.get("data", {})
    return "image" if "image/png" in data else "text"


def _dom_kind(mime: str | None) -> str:
    return {"application/vnd.jupyter.stdout": "stdout",
            "application/vnd.jupyter.stderr": "stderr",
            "image/png": "image"}.get(mime or "", "text")


def _sanitize(text: str) -> str:
    if SANITIZE.exists():  # nbval's file: pairs of lines "regex: ..." / "replace: ..."
        lines = [ln.strip() for ln in SANITIZE.read_text().splitlines()]
        pairs = [(a.split(":", 1)[1].strip(), b.split(":", 1)[1].strip())
                 for a, b in itertools.pairwise(lines)
                 if a.startswith("regex:") and b.startswith("replace:")]
        for regex, replace in pairs:
            text = re.sub(regex, replace, text)
    return text.strip()


def test_a_reader_runs_chapter_1_in_jupyterlab(lab, browser):
    committed = ROOT / "chapters" / CHAPTER
    digest = hashlib.sha256(committed.read_bytes()).hexdigest()
    nb = json.loads(committed.read_text(encoding="utf-8"))
    last, expected_text, kinds, stderr = _expected(nb)
    assert not any("error" in k for k in kinds), "the committed chapter stores an error output"

    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    external = offline(page)
    page_errors: list[str] = []
    page.on("pageerror", lambda e: page_errors.append(str(e)))
    SHOTS.mkdir(parents=True, exist_ok=True)
    try:
        # what `make lab` opens: the file browser on chapters/
        page.goto(f"{lab['base']}/?token={lab['token']}")
        page.wait_for_url("**/lab/tree/chapters**", timeout=60_000)
        page.locator(".jp-DirListing-item").first.wait_for(timeout=60_000)
        listed = page.locator(".jp-DirListing-itemText").all_inner_texts()
        chapters = sorted(p.name for p in (ROOT / "chapters").glob("*.ipynb"))
        page.screenshot(path=str(SHOTS / "jupyterlab__chapters.png"))
        assert set(chapters) <= set(listed), f"chapters not listed: {listed}"

        page.locator(".jp-DirListing-item", has_text=CHAPTER).dblclick()
        n_cells = len(nb["cells"])
        page.wait_for_function(
            f"document.querySelectorAll('.jp-Notebook .jp-Cell').length >= {n_cells}",
            timeout=60_000)
        page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=120_000)
        # JupyterLab shows the stored outputs and prompts: clear them first, so that
        # what is checked below is what the kernel computed
        page.get_by_role("menuitem", name="Edit", exact=True).click()
        page.get_by_role("menuitem", name="Clear Outputs of All Cells", exact=True).click()
        page.wait_for_function("""() => {
            const nb = document.querySelector('.jp-Notebook');
            const ps = Array.from(nb.querySelectorAll('.jp-CodeCell .jp-InputPrompt'));
            return !nb.querySelector('.jp-OutputArea-output')
                && ps.every(p => !/\\d/.test(p.textContent));
        }""", timeout=30_000)
        page.get_by_role("menuitem", name="Run", exact=True).click()
        page.get_by_role("menuitem", name="Run All Cells", exact=True).click()
        # done: every code cell numbered ([*] while queued or running), the kernel idle
        page.wait_for_function("""() => {
            const ps = Array.from(document.querySelectorAll(
                '.jp-Notebook .jp-CodeCell .jp-InputPrompt'));
            return ps.length > 0 && ps.every(p => /^\\[\\d+\\]/.test(p.textContent.trim()));
        }""", timeout=RUN_TIMEOUT_S * 1000)
        page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=60_000)
        cells = page.evaluate("""() => Array.from(
            document.querySelectorAll('.jp-Notebook .jp-CodeCell')).map(c => ({
                prompt: c.querySelector('.jp-InputPrompt').textContent.trim(),
                outputs: Array.from(c.querySelectorAll('.jp-OutputArea-output')).map(o => ({
                    mime: o.getAttribute('data-mime-type'),
                    text: o.textContent}))}))""")
        # the connections the server and the kernel hold once the chapter has run
        connections = []
        for proc in lab["descendants"]():
            try:
                connections += [(proc.name(), c.raddr.ip) for c in proc.net_connections("inet")
                                if c.raddr]
            except psutil.NoSuchProcess:
                pass
        page.locator(".jp-Notebook .jp-CodeCell").last.scroll_into_view_if_needed()
        page.screenshot(path=str(SHOTS / "jupyterlab__chapter-1-run.png"))
    finally:
        context.close()

    assert len(cells) == len(kinds), (len(cells), len(kinds))
    prompts = [c["prompt"] for c in cells]
    assert prompts == [f"[{i}]:" for i in range(1, len(cells) + 1)], prompts
    for i, (cell, want) in enumerate(zip(cells, kinds)):
        got = [_dom_kind(o["mime"]) for o in cell["outputs"]]
        errors = [o["text"][:500] for o in cell["outputs"] if _dom_kind(o["mime"]) == "stderr"]
        assert len(errors) <= stderr[i], f"code cell {i + 1} wrote to stderr: {errors}"
        assert not any("Traceback" in o["text"] for o in cell["outputs"]), \
            f"code cell {i + 1} raised: {cell['outputs']}"
        if i >= last:  # the cells whose output nbval compares last, and the ones after
            assert sorted(set(got)) == sorted(set(want)), (i + 1, got, want)
    shown = "".join(o["text"] for o in cells[last]["outputs"])
    assert _sanitize(shown) == _sanitize(expected_text), (
        f"code cell {last + 1}: expected {expected_text!r}, JupyterLab shows {shown!r}")
    assert not external, f"requests that left the machine: {external}"
    remote = [c for c in connections if not c[1].startswith("127.") and c[1] != "::1"]
    assert not remote, f"connections off the machine: {remote}"
    assert not page_errors, f"uncaught errors in JupyterLab: {page_errors}"
    assert hashlib.sha256(committed.read_bytes()).hexdigest() == digest, \
        "the committed notebook changed"


# Scrolls the open notebook from top to bottom twice and records, for each markdown cell
# (by its index in the notebook), what its rendered widget shows. JupyterLab renders the
# cells of a long notebook as they come into view; the second pass sees the references
# that jupyterlab-myst resolves across cells once every cell has been rendered.
_READ_MARKDOWN = """async () => {
    const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
    const scroller = panel.querySelector('.jp-WindowedPanel-outer');
    const sleep = ms => new Promise(r => setTimeout(r, ms));
    const seen = {};
    const read = () => {
        for (const cell of panel.querySelectorAll('.jp-MarkdownCell')) {
            const out = cell.querySelector('.jp-InputArea > :not(.jp-InputPrompt)'
                                           + ':not(.jp-InputArea-editor):not(.jp-Toolbar)');
            if (!out || !out.innerText.trim()) continue;
            seen[cell.dataset.windowedListIndex] = {
                myst: out.classList.contains('myst'),
                renderer: out.className,
                text: out.innerText,
                eqLinks: Array.from(out.querySelectorAll('a[href^="#eq-"]'))
                    .filter(a => !a.closest('[id^="eq-"]'))  // not an equation's own number
                    .map(a => [a.getAttribute('href').slice(1), a.textContent.trim()]),
                equations: Array.from(out.querySelectorAll('[id^="eq-"]')).map(e => e.id),
                proofs: Array.from(out.querySelectorAll('aside.myst-proof .myst-proof-title'))
                    .map(t => t.textContent.trim()),
                errorBoxes: Array.from(out.querySelectorAll('details > summary'))
                    .map(s => s.textContent.trim())
                    .filter(t => /unknown|error|invalid/i.test(t)),
            };
        }
    };
    for (let pass = 0; pass < 2; pass++) {
        scroller.scrollTop = 0;
        await sleep(300);
        for (let k = 0; k < 500; k++) {
            read();
            if (scroller.scrollTop + scroller.clientHeight >= scroller.scrollHeight - 1) break;
            scroller.scrollTop += scroller.clientHeight / 2;
            await sleep(150);
        }
        await sleep(300);
        read();
    }
    return seen;
}"""


def test_chapter_1_markdown_renders_as_myst_in_jupyterlab(lab, browser):
    """Chapter 1's markdown in JupyterLab: MyST rendered by jupyterlab-myst, no raw roles.

    The notebook is opened as in the test above (``make lab``, the file browser, a
    double click). It opens *untrusted*, as for any reader of a fresh clone (the Jupyter
    data directory holds no signature for it), and that does not matter here:
    jupyterlab-myst renders markdown, math, references and directives whether or not
    the notebook is trusted; trust only decides whether it shows the outputs of inline
    ``{eval}`` expressions, which the book does not use.
    """
    nb = json.loads((ROOT / "chapters" / CHAPTER).read_text(encoding="utf-8"))
    markdown = {i: "".join(c["source"]) for i, c in enumerate(nb["cells"])
                if c["cell_type"] == "markdown"}
    source = "\n".join(markdown.values())
    n_eq_refs = source.count("{eq}`")
    proof_kinds = re.findall(r"^```\{prf:(\w+)\}", source, re.MULTILINE)
    assert n_eq_refs and proof_kinds, "chapter 1 has no {eq} reference or {prf:...} box"

    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    external = offline(page)
    page_errors: list[str] = []
    console: list[str] = []
    page.on("pageerror", lambda e: page_errors.append(str(e)))
    page.on("console", lambda m: console.append(m.text) if m.type == "error" else None)
    SHOTS.mkdir(parents=True, exist_ok=True)
    try:
        page.goto(f"{lab['base']}/?token={lab['token']}")
        page.wait_for_url("**/lab/tree/chapters**", timeout=60_000)
        page.locator(".jp-DirListing-item", has_text=CHAPTER).dblclick(timeout=60_000)
        page.wait_for_function(
            f"document.querySelectorAll('.jp-Notebook .jp-Cell').length >= {len(nb['cells'])}",
            timeout=60_000)
        page.wait_for_function("""() => Array.from(document.querySelectorAll(
            '.jp-MarkdownCell .jp-InputArea > :not(.jp-InputPrompt)'
            + ':not(.jp-InputArea-editor):not(.jp-Toolbar)'))
            .some(e => e.innerText.trim())""", timeout=60_000)
        seen = {int(k): v for k, v in page.evaluate(_READ_MARKDOWN).items()}
        summary = page.locator(".jp-Notebook .jp-MarkdownCell",
                               has_text="What this chapter established")
        summary.scroll_into_view_if_needed()
        page.wait_for_timeout(500)
        summary.screenshot(path=str(SHOTS / "jupyterlab__chapter-1-summary.png"))
    finally:
        context.close()

    missing = sorted(set(markdown) - set(seen))
    assert not missing, f"markdown cells never rendered (notebook cell indices): {missing}"
    raw = [f"cell {i}: ...{seen[i]['text'][max(0, m.start() - 40):m.end() + 40]!r}..."
           for i in markdown for m in RAW_MYST.finditer(seen[i]["text"])]
    not_myst = {i: seen[i]["renderer"] for i in markdown if not seen[i]["myst"]}
    assert not not_myst, (
        f"{len(not_myst)} of {len(markdown)} markdown cells of {CHAPTER} are rendered by "
        f"JupyterLab's own markdown renderer ({sorted(set(not_myst.values()))}), not by "
        "jupyterlab-myst: install the pinned requirements (make venv) and check that "
        "`.venv/bin/jupyter labextension list` shows jupyterlab-myst enabled. "
        f"{len(raw)} pieces of raw MyST are visible, e.g. {raw[:3]}")
    assert not raw, f"raw MyST visible in {CHAPTER} in JupyterLab: {raw}"

    links = [link for i in markdown for link in seen[i]["eqLinks"]]
    equations = {e for i in markdown for e in seen[i]["equations"]}
    bad = [link for link in links
           if link[0] not in equations or not re.fullmatch(r"\(\d+\)", link[1])]
    assert len(links) == n_eq_refs and not bad, (
        f"{n_eq_refs} {{eq}} references in the source, {len(links)} equation links "
        f"rendered; not a numbered link to an equation of the notebook: {bad}")
    proofs = [t for i in markdown for t in seen[i]["proofs"]]
    assert len(proofs) == len(proof_kinds) and all(
        t.lower().startswith(k) for t, k in zip(proofs, proof_kinds)), (proofs, proof_kinds)

    boxes = {b for i in markdown for b in seen[i]["errorBoxes"]}
    assert boxes <= ACCEPTED_ERROR_BOXES, f"MyST error boxes: {boxes - ACCEPTED_ERROR_BOXES}"
    unresolved = {m for text in console for m in UNRESOLVED.findall(text)}
    assert unresolved <= ACCEPTED_UNRESOLVED, \
        f"unresolved references in {CHAPTER}: {sorted(unresolved - ACCEPTED_UNRESOLVED)}"
    assert not external, f"requests that left the machine: {external}"
    assert not page_errors, f"uncaught errors in JupyterLab: {page_errors}"
