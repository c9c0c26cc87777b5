"""docs/view.png: the page of `ecompass view` on the public real-board log
of tests/data/real, as headless chromium draws it (make docs).

Usage: python scripts/view_screenshot.py [OUT.png]

Needs the test extra (plotly, playwright) and Debian's chromium; the
browser is driven as the browser tests drive it (tests/python/browser.py).
"""

from __future__ import annotations

import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

LOG = ROOT / "tests" / "data" / "real" / "ck-explorer_acc_mag_log.csv"
ARGS = ["--accel-unit", "g", "--mag-unit", "gauss"]


def main(argv: list[str]) -> int:
    from browser import browser_missing, chromium, open_page

    from ecompass.cli import main as ecompass

    out = pathlib.Path(argv[0] if argv else ROOT / "docs" / "view.png")
    missing = browser_missing()
    if missing:
        print(f"view_screenshot: {missing}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        page = pathlib.Path(tmp) / "view.html"
        status = ecompass(["view", *ARGS, str(LOG.relative_to(ROOT)), "-o", str(page)])
        if status:
            return status
        with chromium() as context:
            loaded = open_page(context, page.as_uri())
            loaded.page.wait_for_function("window.ecompassView && window.ecompassView.ready")
            errors = loaded.console_errors()
            if errors:
                print(f"view_screenshot: console errors: {errors}", file=sys.stderr)
                return 1
            loaded.page.screenshot(path=str(out), full_page=True)
    print(f"view_screenshot: {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
