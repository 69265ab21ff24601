"""Helpers of the browser tests: Debian's Chromium, kept offline.

``offline(page)`` installs, on a Playwright page, a route that lets through only requests
to 127.0.0.1 (and ``data:``/``blob:`` URLs) and records every other one, which it aborts.
"""

from __future__ import annotations

import os
import shutil
from urllib.parse import urlsplit

CHROMIUM = os.environ.get("CHROMIUM", shutil.which("chromium") or "/usr/bin/chromium")
# Debian's chromium in a container: no sandbox, no GPU, and none of its own traffic
# (component updates, sync, background requests) that would leave the machine.
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update",
               "--disable-sync"]


def offline(page) -> list[str]:
    """Abort and record every request of ``page`` that is not for 127.0.0.1."""
    external: list[str] = []

    def route(r):
        host = urlsplit(r.request.url).hostname
        if r.request.url.startswith(("data:", "blob:")) or host == "127.0.0.1":
            r.continue_()
        else:
            external.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    return external
