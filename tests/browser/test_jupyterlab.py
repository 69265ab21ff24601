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

and saves screenshots under ``_build/screenshots/``. The server is stopped, and the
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
