"""The ``browser`` fixture of the browser tests: headless Chromium, one per test module."""

from __future__ import annotations

from pathlib import Path

import pytest
from _browsing import CHROMIUM, LAUNCH_ARGS


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: install Debian's chromium "
                    "(.ci/run does) or set CHROMIUM=/path/to/chromium")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
        yield b
        b.close()
