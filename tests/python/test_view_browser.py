"""The offline calibration page (ecompass view) in a real browser: headless
Debian chromium driven by playwright (tests/python/browser.py). The page
loads from disk with no console error and no network request, draws as
many points as the fit kept, shows the figures of calibrate's JSON, and a
screenshot of its 3-D plot is not blank (saved under build/test-artifacts/).
Skipped, naming what is missing, without playwright, chromium or plotly."""

import json
import pathlib
import re

import numpy as np
import pytest
from browser import browser_missing, chromium, open_page

import ecompass
from ecompass.cli import main

_missing = browser_missing()
pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(_missing is not None, reason=_missing or ""),
]
pytest.importorskip("plotly")

ROOT = pathlib.Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "build" / "test-artifacts"
#: The colour the page gives static kept points (view_page.html).
KEPT_RGB = (0x1F, 0x5F, 0xBF)


def _log(path):
    """A tilted soft-iron log, accelerometer-aided, with saturated rows,
    a moving stretch and one non-finite row; the upper cap never visited
    so that the gaps show."""
    sim = ecompass.simulate(
        "ned",
        n=600,
        seed=21,
        orientations="uniform",
        hard_iron_ut=(25, -18, 40),
        soft_iron=[[1.08, 0.04, 0.0], [0.04, 0.96, 0.02], [0.0, 0.02, 1.0]],
        mag_noise_ut=0.4,
        accel_noise_g=0.002,
    )
    mag, acc = np.array(sim.mag_ut, float), np.array(sim.accel_g, float)
    keep = (mag - (25, -18, 40))[:, 2] < 35  # no directions near +z
    mag, acc = mag[keep], acc[keep]
    acc[100:112] *= 1.25  # moving: not static
    sat = np.zeros(len(mag))
    sat[[3, 40, 41]] = 1
    mag[200] = np.nan
    cols = "mag_x_ut,mag_y_ut,mag_z_ut,accel_x_g,accel_y_g,accel_z_g,saturated"
    rows = np.hstack([mag, acc, sat[:, None]])
    text = [cols] + [
        ",".join("" if not np.isfinite(v) else repr(float(v)) for v in r) for r in rows
    ]
    path.write_text("\n".join(text) + "\n")
    return path


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """(page path, calibrate's JSON) of one log: view and calibrate."""
    tmp = tmp_path_factory.mktemp("view")
    log = _log(tmp / "log.csv")
    page, cal = tmp / "page.html", tmp / "cal.json"
    # module scope: main() itself (cli_run.run needs a test's capsys)
    assert main(["calibrate", str(log), "--static-window", "0", "-o", str(cal)]) in (0, 1)
    assert main(["view", str(log), "--static-window", "0", "-o", str(page)]) == 0
    return page, json.loads(cal.read_text())


@pytest.fixture(scope="module")
def browser():
    with chromium() as context:
        yield context


@pytest.fixture(scope="module")
def loaded(made, browser):
    """The page loaded once (the tests below read it; the last two toggle
    and redraw it, each restoring or checking what it changed)."""
    page, _ = made
    out = open_page(browser, page.as_uri())
    out.page.wait_for_function("window.ecompassView && window.ecompassView.ready")
    yield out
    out.page.close()


def _traces(page):
    return page.evaluate(
        "Array.from(document.getElementById('plot').data, t => ({meta: t.meta, "
        "n: t.x ? t.x.length : 0, x: t.x, y: t.y, z: t.z, text: t.text}))"
    )


def test_the_page_loads_from_disk_with_no_console_error_and_no_network(loaded, made):
    page, _ = made
    assert loaded.console_errors() == []
    assert loaded.requests, "the page's own load was not recorded"
    assert all(u.startswith(("file:", "data:")) for u in loaded.requests), loaded.requests
    assert loaded.requests[0] == page.as_uri()


def test_the_points_drawn_are_the_samples_the_fit_kept(loaded, made):
    _, want = made
    traces = {t["meta"]: t for t in _traces(loaded.page)}
    assert (
        traces["kept"]["n"] == want["n_samples"] == int(loaded.page.text_content("#points-count"))
    )
    assert traces["saturated"]["n"] == 3
    assert "ellipsoid" in traces and "regions" in traces
    # hover: the sample's index in the log (and whether it was static)
    texts = traces["kept"]["text"]
    assert texts[0].startswith("sample 0<br>") and "sample 3<br>" not in " ".join(texts)
    assert sum("moving" in t for t in texts) == 12


def test_the_figures_on_the_page_are_the_jsons(loaded, made):
    _, want = made
    attr = lambda name: float(loaded.page.get_attribute("#figures", name))  # noqa: E731
    assert attr("data-gaps") == 100.0 - want["coverage_pct"]
    assert attr("data-variance") == want["field_spread_pct"]
    assert attr("data-wobble") == want["wobble_pct"]
    assert attr("data-fit-error") == want["fit_error_pct"]
    assert want["coverage_pct"] < 100  # the cap left out shows as gaps
    shown = loaded.page.text_content("#fig-gaps")
    assert shown == f"{100.0 - want['coverage_pct']:.1f} %"
    status = loaded.page.text_content("#status")
    assert status == (
        "accepted" if want["accepted"] else "not accepted: " + ", ".join(want["reasons"])
    )
    assert int(loaded.page.text_content("#samples")) == want["n_samples"] + want["n_dropped"]


def _pixels(png_path):
    from PIL import Image

    return np.asarray(Image.open(png_path).convert("RGB"), dtype=float)


def test_a_screenshot_of_the_plot_is_not_blank(loaded):
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "view-offline.png"
    loaded.page.screenshot(path=str(shot), full_page=False)
    plot = ARTIFACTS / "view-offline-plot.png"
    loaded.page.locator("#plot").screenshot(path=str(plot))
    print(f"screenshots: {shot} {plot}")
    px = _pixels(plot)
    assert px.std() > 12, px.std()  # a blank (white) plot has none
    # the kept points themselves are drawn: pixels of their colour
    near = np.all(np.abs(px - KEPT_RGB) < 40, axis=2)
    assert near.sum() > 200, near.sum()


def test_the_corrected_view_puts_the_kept_points_on_the_unit_sphere(loaded):
    loaded.page.click("#show-corrected")
    loaded.page.wait_for_function(
        "document.getElementById('plot').layout.title.text.indexOf('corrected') === 0"
    )
    kept = next(t for t in _traces(loaded.page) if t["meta"] == "kept")
    r = np.linalg.norm(np.array([kept["x"], kept["y"], kept["z"]], float), axis=0)
    assert abs(np.median(r) - 1) < 0.01 and np.percentile(np.abs(r - 1), 95) < 0.05
    loaded.page.click("#show-raw")
    loaded.page.wait_for_function(
        "document.getElementById('plot').layout.title.text.indexOf('raw') === 0"
    )


def test_update_redraws_from_a_new_state(loaded):
    """The call the live page makes for each pushed state."""
    n = loaded.page.evaluate(
        """() => {
        const st = JSON.parse(JSON.stringify(window.ecompassView.state));
        const keep = st.points.index.map((_, i) => i < 50);
        for (const k of ["index", "raw", "flag", "static", "corrected"])
          if (st.points[k]) st.points[k] = st.points[k].filter((_, i) => keep[i]);
        st.counts.kept = st.points.flag.filter(f => f === "kept").length;
        st.figures.gaps_pct = 42.5;
        return window.ecompassView.update(st).then(() => st.counts.kept);
    }"""
    )
    kept = next(t for t in _traces(loaded.page) if t["meta"] == "kept")
    assert kept["n"] == n and int(loaded.page.text_content("#points-count")) == n
    assert loaded.page.get_attribute("#figures", "data-gaps") == "42.5"
    assert loaded.console_errors() == []


def test_a_page_with_a_live_section_shows_it(made, browser, tmp_path):
    from ecompass.view_page import render_page

    page, _ = made
    text = page.read_text(encoding="utf-8")
    st = json.loads(re.search(r'id="view-state">(.*?)</script>', text, re.S).group(1))
    st["live"] = {
        "samples": 1234,
        "rate_hz": 99.5,
        "elapsed_s": 12.4,
        "heading_deg": 271.25,
        "roll_deg": -3.5,
        "pitch_deg": 10.0,
        "accepted": True,
        "message": "accepted: you can stop now, or keep turning to refine",
    }
    live_page = tmp_path / "live.html"
    live_page.write_text(render_page(st), encoding="utf-8")
    out = open_page(browser, live_page.as_uri())
    out.page.wait_for_function("window.ecompassView && window.ecompassView.ready")
    assert out.page.is_visible("#live")
    assert out.page.text_content("#live-samples") == "1234"
    assert out.page.text_content("#live-heading") == "271.3 deg"
    assert "you can stop now" in out.page.text_content("#live-message")
    assert out.console_errors() == []
    out.page.close()


def test_the_request_record_sees_a_page_that_reaches_out(browser, tmp_path):
    """The no-network check above can fail: a page loading an image from
    an address is recorded with that address (port 9, discard: refused)."""
    reaching = tmp_path / "reaching.html"
    reaching.write_text("<!DOCTYPE html><img src='http://127.0.0.1:9/x.png'>")
    out = open_page(browser, reaching.as_uri())
    out.page.wait_for_load_state("load")
    assert "http://127.0.0.1:9/x.png" in out.requests
    out.page.close()
