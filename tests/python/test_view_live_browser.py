"""The live view in a real browser (headless chromium, tests/python/browser.py):
``calibrate --live --serial --view`` fed by a simulated board on a
pseudo-terminal (live_board.py); the page follows the session (its sample
count rises, acceptance appears, the last state is the file's calibration),
and a page on another origin cannot read or drive the session's server."""

import http.server
import json
import os
import sys
import threading
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import browser  # noqa: E402
from live_view_session import ViewSession  # noqa: E402

pytest.importorskip("serial")
pytest.importorskip("plotly")
pytestmark = pytest.mark.browser
_MISSING = browser.browser_missing()
if _MISSING is not None:
    pytestmark = [pytestmark, pytest.mark.skip(reason=_MISSING)]

ARTIFACTS = Path(os.environ.get("ECOMPASS_ARTIFACTS", HERE.parent.parent / "build" / "artifacts"))
ACCEPTED = "accepted: you can stop now, or keep turning to refine"
#: The page's waits: polled on a timer (a busy page's animation frames can
#: be throttled), each bounded generously: a 3-D draw in software WebGL
#: takes 0.05-1 s, and seconds on a loaded machine.
_POLL = {"polling": 250, "timeout": 300_000}

#: Records what the stream brings: each state's live section, as the page's
#: own EventSource handler passes it to ecompassView.update.
_RECORD = """() => {
  const v = window.ecompassView, update = v.update.bind(v);
  window.liveSeen = [];
  v.update = (st) => { window.liveSeen.push(st.live); return update(st); };
}"""


@pytest.fixture
def session(tmp_path):
    started = []

    def start(n=800, rate=25.0, extra=()):
        s = ViewSession(tmp_path, n, rate, extra)
        started.append(s)
        return s

    yield start
    for s in started:
        s.kill()


def _samples(page):
    text = page.locator("#live-samples").text_content()
    return int(text) if text and text.strip().isdigit() else -1


def test_the_live_page_follows_the_board_to_acceptance(session, tmp_path):
    """A 25 Hz board (32 s: slow enough for a loaded machine's page to
    draw many states before acceptance) turned through a calibration dance: the page the
    session serves shows the sample count rising, then acceptance, and
    its last state is the calibration written to -o."""
    s = session()
    assert s.url.startswith("http://127.0.0.1:") and "token=" in s.url
    with browser.chromium() as context:
        loaded = browser.open_page(context, s.url)
        page = loaded.page
        page.wait_for_function("() => window.ecompassView && window.ecompassView.ready")
        page.evaluate(_RECORD)
        assert _samples(page) == 0  # nothing yet: the board has not started
        s.go()
        seen = []
        for _ in range(2):  # two rising counts, each waited for
            page.wait_for_function(
                "(prev) => Number(document.getElementById('live-samples').textContent) > prev",
                arg=max(seen, default=0),
                **_POLL,
            )
            seen.append(_samples(page))
        # acceptance drawn: the page has shown a state with the message
        # (it draws the newest state each time, so it may pass quickly)
        page.wait_for_function(
            "(want) => window.liveSeen.some((x) => x.message.includes(want))",
            arg=ACCEPTED,
            **_POLL,
        )
        code, _ = s.finish()
        assert code == 0, "".join(s.stderr)
        # the session's last state reaches the page before the server closes
        page.wait_for_function(
            "() => document.getElementById('live-message').textContent.startsWith('session ended')",
            **_POLL,
        )
        live = page.evaluate("() => window.liveSeen")
        received = page.evaluate("() => window.ecompassView.received")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        shot = ARTIFACTS / "view-live.png"
        page.screenshot(path=str(shot))
        print(f"screenshot: {shot}; {received} states received, {len(live)} drawn")
        fit_error = page.locator("#figures").get_attribute("data-fit-error")
        final_status = page.locator("#status").get_attribute("class")
        errors = loaded.console_errors()
    assert 0 < seen[0] < seen[1], seen
    cal = json.loads(s.out.read_text())
    # the page's last figures are the file's (the fit -o holds)
    assert float(fit_error) == pytest.approx(cal["fit_error_pct"], rel=1e-6)
    # the states drawn: samples never fall, acceptance once shown stays,
    # the session's clock only runs forward, and the last is the end
    counts = [x["samples"] for x in live]
    assert counts == sorted(counts) and counts[-1] == 800
    accepted = [x["accepted"] for x in live]
    assert accepted[-1] and accepted == sorted(accepted)
    first = accepted.index(True)
    assert ACCEPTED in live[first]["message"]
    # the count rose on the page before acceptance appeared
    rising = sorted({x["samples"] for x in live[:first] if x["samples"] > 0})
    assert len(rising) >= 2, rising
    assert final_status == "accepted", final_status
    elapsed = [x["elapsed_s"] for x in live]
    assert elapsed == sorted(elapsed)
    assert received >= len(live)
    # no console error: the page stops listening at the session's last
    # state (an EventSource would retry a closed server)
    assert live[-1]["ended"] and not any(x["ended"] for x in live[:-1])
    assert errors == [], errors


@pytest.fixture
def foreign_site(tmp_path):
    """Another web site on this machine (another origin): a page the user
    might have open beside the view."""
    root = tmp_path / "site"
    root.mkdir()
    (root / "index.html").write_text("<!doctype html><title>another site</title><p>hello")

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *a, **k):
            super().__init__(*a, directory=str(root), **k)

        def log_message(self, *a):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    t = threading.Thread(target=httpd.serve_forever, args=(0.05,), daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/index.html"
    httpd.shutdown()
    httpd.server_close()


def test_a_page_on_another_origin_is_refused_by_the_server(foreign_site):
    """What any page the user has open could try against the view's server
    (it can guess the port; it does not have the token, and if it had, its
    Origin would still be refused): every request the browser sends from
    it is refused by the server (403, recorded there), and the page reads
    nothing. The view's own page beside it works."""
    import numpy as np

    from ecompass.view_server import ViewServer
    from ecompass.view_state import build_view_state

    state = build_view_state(np.zeros((0, 3)), live={"samples": 0, "message": "waiting"})
    with ViewServer(state) as server, browser.chromium() as context:
        page = browser.open_page(context, foreign_site).page
        results = page.evaluate(
            """async ([base, token]) => {
              const out = {};
              const tries = {
                page_no_token: [base + "/", {}],
                page_token: [base + "/?token=" + token, {}],
                events_token: [base + "/events?token=" + token, {}],
                post_token: [base + "/?token=" + token, { method: "POST", body: "x" }],
                post_no_cors: [base + "/?token=" + token,
                               { method: "POST", mode: "no-cors", body: "x" }],
                get_no_cors: [base + "/?token=" + token, { mode: "no-cors" }],
              };
              for (const [name, [url, opts]] of Object.entries(tries)) {
                try {
                  const r = await fetch(url, opts);
                  out[name] = r.type === "opaque" ? "opaque" : r.status;
                }
                catch (e) { out[name] = "blocked"; }
              }
              return out;
            }""",
            [f"http://127.0.0.1:{server.port}", server.token],
        )
        refused = list(server.refused)
        own = browser.open_page(context, server.url)
        own.page.wait_for_function("() => window.ecompassView && window.ecompassView.ready")
        own_errors = own.console_errors()
    # the page read nothing (CORS: no response is shared with it)
    assert set(results.values()) <= {"blocked", "opaque"}, results
    # and the server refused every one of them itself: by the Origin the
    # browser sent, or, where it sends none (a no-cors GET), by its
    # Sec-Fetch-Site (another port of 127.0.0.1 is the same site)
    assert len(refused) >= len(results), refused
    whys = {why for _, _, why in refused}
    assert whys == {"Origin is not this server's", "Sec-Fetch-Site is same-site"}, refused
    assert ("POST", "/", "Origin is not this server's") in refused
    assert ("GET", "/", "Sec-Fetch-Site is same-site") in refused
    assert own_errors == [], own_errors
