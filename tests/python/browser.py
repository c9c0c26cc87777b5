"""Headless Chromium for the browser tests: Debian's chromium driven by
playwright through executable_path (playwright's own browser download is
never used), one fresh profile per browser, every request recorded.

``browser_missing()`` names what is missing (for a skip); ``open_page``
loads a URL and returns the page with the console messages, page errors
and requests seen.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

#: Debian's chromium (scripts/bootstrap.sh installs it for make test).
CHROMIUM = os.environ.get("ECOMPASS_CHROMIUM", "/usr/bin/chromium")
#: No GPU, no network of the browser's own (updates, sync, QUIC probes):
#: the only requests are the page's. WebGL (plotly's 3-D) then runs on
#: SwiftShader, the software renderer chromium ships.
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
#: Bound on any one wait: generous, for a machine at load 6.
TIMEOUT_MS = 120_000


def browser_missing() -> str | None:
    """What the browser tests need and this machine lacks, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "needs playwright (the test extra: pip install '.[test]')"
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        return f"needs chromium at {CHROMIUM} (apt-get install chromium; scripts/bootstrap.sh)"
    return None


@dataclass
class Loaded:
    page: Any
    console: list[Any] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)

    def console_errors(self) -> list[str]:
        return [m.text for m in self.console if m.type == "error"] + self.errors


@contextmanager
def chromium() -> Iterator[Any]:
    """A headless chromium with a fresh user-data-dir, removed afterwards."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="ecompass-chromium-")
    try:
        with sync_playwright() as pw:
            context = pw.chromium.launch_persistent_context(
                profile,
                executable_path=CHROMIUM,
                headless=True,
                args=ARGS,
                viewport={"width": 1280, "height": 800},
                timeout=TIMEOUT_MS,
            )
            context.set_default_timeout(TIMEOUT_MS)
            try:
                yield context
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def open_page(context: Any, url: str) -> Loaded:
    """Load ``url`` in a new page, recording console messages, uncaught
    errors and every request the page makes."""
    page = context.new_page()
    out = Loaded(page)
    page.on("console", out.console.append)
    page.on("pageerror", lambda exc: out.errors.append(str(exc)))
    page.on("request", lambda req: out.requests.append(req.url))
    page.goto(url, wait_until="load", timeout=TIMEOUT_MS)
    return out
