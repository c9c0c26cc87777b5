"""ecompass view and the view state (docs/view.md), without a browser: the
state's numbers against calibrate's JSON and against figures computed
here with NumPy from their definitions; bad input refused in one line,
outputs written atomically."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from cli_run import assert_refused, run

import ecompass

pytest.importorskip("plotly")

STATE = re.compile(r'<script type="application/json" id="view-state">(.*?)</script>', re.S)


def page_state(path):
    """The view state embedded in a page."""
    m = STATE.search(path.read_text(encoding="utf-8"))
    assert m, "no view state in the page"
    return json.loads(m.group(1))


def write_log(path, mag, accel=None, saturated=None, t_s=None):
    cols = ["mag_x_ut", "mag_y_ut", "mag_z_ut"]
    data = [np.asarray(mag, float)]
    if accel is not None:
        cols += ["accel_x_g", "accel_y_g", "accel_z_g"]
        data.append(np.asarray(accel, float))
    if saturated is not None:
        cols.append("saturated")
        data.append(np.asarray(saturated, float).reshape(-1, 1))
    if t_s is not None:
        cols = ["t_s"] + cols
        data.insert(0, np.asarray(t_s, float).reshape(-1, 1))
    rows = np.hstack(data)
    lines = [",".join(cols)]
    for row in rows:
        lines.append(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def sim_log(tmp_path):
    """A noisy, tilted soft-iron log (uniform orientations) with a few
    saturated and a few non-finite rows."""
    sim = ecompass.simulate(
        "ned",
        n=500,
        seed=11,
        orientations="uniform",
        hard_iron_ut=(30, -12, 45),
        soft_iron=[[1.1, 0.05, 0.02], [0.05, 0.95, -0.03], [0.02, -0.03, 1.02]],
        mag_noise_ut=0.4,
    )
    mag = np.array(sim.mag_ut, float)
    sat = np.zeros(len(mag))
    sat[[5, 77, 300]] = 1
    mag[[9, 123]] = np.nan
    return write_log(tmp_path / "log.csv", mag, saturated=sat), mag, sat


def test_the_page_shows_calibrates_figures_and_calibration(sim_log, tmp_path, capsys):
    log, mag, sat = sim_log
    cal, page = tmp_path / "cal.json", tmp_path / "page.html"
    code, _, err = run(["calibrate", log, "-o", cal], capsys)
    assert code == 0, err
    code, _, err = run(["view", log, "-o", page], capsys)
    assert code == 0, err
    want = json.loads(cal.read_text())
    st = page_state(page)
    f = st["figures"]
    assert f["coverage_pct"] == want["coverage_pct"]
    assert f["gaps_pct"] == 100.0 - want["coverage_pct"]
    assert f["variance_pct"] == want["field_spread_pct"]
    assert f["wobble_pct"] == want["wobble_pct"]
    assert f["fit_error_pct"] == want["fit_error_pct"]
    assert f["heading_sigma_deg"] == want["heading_sigma_deg"]
    assert st["fit"]["model"] == want["model"]
    assert st["fit"]["hard_iron_ut"] == want["hard_iron_ut"]
    assert st["fit"]["inv_soft_iron"] == want["inv_soft_iron"]
    assert st["field"]["field_ut"] == want["field_ut"]
    assert st["verdict"]["accepted"] == want["accepted"]
    assert st["verdict"]["reasons"] == want["reasons"]
    c = st["counts"]
    assert c["kept"] == want["n_samples"] == len(mag) - 5
    assert c["rows"] - c["kept"] == want["n_dropped"] == 5
    assert c["saturated"] == 3 and c["non_finite"] == 2


def test_each_sample_carries_its_flag_index_and_corrected_point(sim_log, tmp_path, capsys):
    log, mag, sat = sim_log
    page = tmp_path / "page.html"
    assert run(["view", log, "-o", page], capsys)[0] == 0
    st = page_state(page)
    p = st["points"]
    finite = np.flatnonzero(np.all(np.isfinite(mag), axis=1))
    assert p["index"] == finite.tolist()  # a non-finite row has nowhere to be drawn
    flags = dict(zip(p["index"], p["flag"], strict=True))
    assert [i for i, f in flags.items() if f == "saturated"] == [5, 77, 300]
    assert all(f == "kept" for i, f in flags.items() if i not in (5, 77, 300))
    # corrected = W^-1 (b - V) / B, from the JSON's numbers
    v = np.array(st["fit"]["hard_iron_ut"])
    w = np.array(st["fit"]["inv_soft_iron"])
    b = st["field"]["field_ut"]
    want = (mag[finite] - v) @ w.T / b
    np.testing.assert_allclose(np.array(p["corrected"]), want, atol=2e-5)
    np.testing.assert_allclose(np.array(p["raw"]), mag[finite], atol=1e-5)


def _regions_numpy(d):
    """The coverage regions from their definition: 10 bands of equal height
    in z, 10 sectors of azimuth from -180 deg; region = 10 band + sector."""
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    band = np.clip(np.floor((u[:, 2] + 1.0) / 0.2), 0, 9).astype(int)
    sector = np.clip(np.floor((np.degrees(np.arctan2(u[:, 1], u[:, 0])) + 180) / 36), 0, 9)
    return set((10 * band + sector.astype(int)).tolist())


def _figures_numpy(mag, v, w, b):
    """Variance, wobble and fit error from their definitions (docs/view.md)."""
    bc = (mag - v) @ w.T
    r = np.linalg.norm(bc, axis=1)
    variance = 100 * r.std() / r.mean()
    # the sphere best fitting Bc: |x|^2 = 2 x.c + k, linear least squares
    a = np.hstack([2 * bc, np.ones((len(bc), 1))])
    c = np.linalg.lstsq(a, (bc**2).sum(axis=1), rcond=None)[0][:3]
    wobble = 100 * np.linalg.norm(c) / b
    fit_error = 50 * np.sqrt(np.mean((r**2 - b**2) ** 2)) / b**2
    return variance, wobble, fit_error


def test_a_given_calibration_gets_the_figures_its_definitions_give(sim_log, tmp_path, capsys):
    log, mag, sat = sim_log
    # a calibration somewhat off, so that every figure is well above zero
    v = np.array([33.0, -10.0, 41.0])
    w = np.array([[0.93, -0.03, 0.0], [-0.03, 1.04, 0.02], [0.0, 0.02, 0.98]])
    b = 48.0
    cal = tmp_path / "off.json"
    cal.write_text(
        json.dumps(
            {
                "model": 10,
                "hard_iron_ut": v.tolist(),
                "inv_soft_iron": w.tolist(),
                "field_ut": b,
                "fitted_field_ut": b,
            }
        )
    )
    page = tmp_path / "page.html"
    code, _, err = run(["view", "--calibration", cal, log, "-o", page], capsys)
    assert code == 0, err
    st = page_state(page)
    keep = np.all(np.isfinite(mag), axis=1) & (sat == 0)
    m = mag[keep].astype(np.float32).astype(float)
    variance, wobble, fit_error = _figures_numpy(m, v, w, b)
    f = st["figures"]
    assert f["variance_pct"] == pytest.approx(variance, rel=1e-3)
    assert f["wobble_pct"] == pytest.approx(wobble, rel=1e-3)
    assert f["fit_error_pct"] == pytest.approx(fit_error, rel=1e-3)
    assert wobble > 1 and variance > 1  # the check means something
    filled = {r for r, on in enumerate(st["coverage"]["filled"]) if on}
    assert filled == _regions_numpy(m - v)
    assert f["coverage_pct"] == len(filled)
    assert f["gaps_pct"] == 100 - len(filled)
    assert st["verdict"]["accepted"] is False and "fit_error_too_high" in st["verdict"]["reasons"]
    assert st["calibration_source"] == str(cal)


def test_an_aided_fit_marks_the_moving_samples(tmp_path, capsys):
    sim = ecompass.simulate(
        "ned", n=400, seed=4, orientations="uniform", hard_iron_ut=(20, 5, -30), mag_noise_ut=0.3
    )
    accel = np.array(sim.accel_g, float)
    accel[50:60] *= 1.3  # |a| far from 1 g: not static
    log = write_log(tmp_path / "log.csv", sim.mag_ut, accel=accel)
    cal, page = tmp_path / "cal.json", tmp_path / "page.html"
    assert run(["calibrate", log, "--static-window", "0", "-o", cal], capsys)[0] == 0
    assert run(["view", log, "--static-window", "0", "-o", page], capsys)[0] == 0
    want, st = json.loads(cal.read_text()), page_state(page)
    assert want["aided"] is True
    static = st["points"]["static"]
    assert [i for i, s in zip(st["points"]["index"], static, strict=True) if not s] == list(
        range(50, 60)
    )
    assert st["counts"]["static"] == want["n_static"] == 390
    assert st["field"]["dip_deg"] == want["dip_deg"]
    assert st["field"]["dip_std_deg"] == want["dip_std_deg"]


def test_the_expected_field_and_dip_come_from_location_and_date(sim_log, tmp_path, capsys):
    pytest.importorskip("pygeomag")
    from ecompass.geomag import geomag

    log, *_ = sim_log
    page = tmp_path / "page.html"
    code, _, err = run(
        ["view", "--location", "52.2,0.12", "--date", "2026-06-01", log, "-o", page], capsys
    )
    assert code in (0,), err
    want = geomag(52.2, 0.12, date="2026-06-01")
    st = page_state(page)
    assert st["field"]["expected_field_ut"] == pytest.approx(want.field_ut, abs=1e-9)
    assert st["field"]["expected_dip_deg"] == pytest.approx(want.inclination_deg, abs=1e-9)
    assert st["field"]["field_ut"] == pytest.approx(want.field_ut, rel=1e-6)  # the reference


def test_an_accelerometer_log_shows_its_gravity_directions(tmp_path, capsys):
    sim = ecompass.simulate("ned", n=300, seed=5, orientations="uniform", accel_noise_g=0.002)
    raw = np.asarray(sim.accel_g) * [1.03, 0.98, 1.0] + [0.03, -0.02, 0.01]
    log = write_log(tmp_path / "imu.csv", sim.mag_ut, accel=raw)
    cal, page = tmp_path / "acc.json", tmp_path / "page.html"
    assert run(["calibrate", "--sensor", "accel", log, "-o", cal], capsys)[0] == 0
    assert run(["view", "--sensor", "accel", log, "-o", page], capsys)[0] == 0
    want, st = json.loads(cal.read_text()), page_state(page)
    assert st["sensor"] == "accel" and st["unit"] == "g"
    assert st["fit"]["offset_g"] == want["offset_g"] and st["fit"]["gain"] == want["gain"]
    assert st["figures"]["fit_error_pct"] == want["fit_error_pct"]
    assert st["figures"]["gaps_pct"] == 100 - want["coverage_pct"]
    assert st["counts"]["kept"] == want["n_samples"]
    filled = {r for r, on in enumerate(st["coverage"]["filled"]) if on}
    kept = [
        i for i, f in zip(st["points"]["index"], st["points"]["flag"], strict=True) if f == "kept"
    ]
    assert filled == _regions_numpy(raw[kept])  # the measured directions, as the core counts
    assert len(filled) == want["coverage_pct"]
    corrected = np.linalg.norm(np.array(st["points"]["corrected"]), axis=1)
    np.testing.assert_allclose(corrected[np.array(st["points"]["flag"]) == "kept"], 1, atol=0.02)


def test_calibrate_report_writes_the_page_of_the_same_fit(sim_log, tmp_path, capsys):
    log, *_ = sim_log
    cal, page = tmp_path / "cal.json", tmp_path / "page.html"
    code, _, err = run(["calibrate", log, "-o", cal, "--report", page], capsys)
    assert code == 0, err
    want, st = json.loads(cal.read_text()), page_state(page)
    assert st["fit"]["hard_iron_ut"] == want["hard_iron_ut"]
    assert st["figures"]["fit_error_pct"] == want["fit_error_pct"]
    assert st["figures"]["wobble_pct"] == want["wobble_pct"]
    assert st["verdict"]["accepted"] == want["accepted"]


def test_validate_report_links_a_page_per_calibration_scenario(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from fnmatch import fnmatchcase

    from ecompass.scenarios import default_suite

    report = tmp_path / "report.html"
    code, _, err = run(
        ["validate", "--select", "cal-hard-*", "--select", "ned-euler", "--report", report], capsys
    )
    assert code == 0, err
    links = re.findall(r"<li><a href='([^']+)'>([^<]+)</a></li>", report.read_text())
    want = {
        s.name
        for s in default_suite()
        if s.kind == "calibration" and fnmatchcase(s.name, "cal-hard-*")
    }
    assert len(want) >= 2 and {n for _, n in links} == want  # ned-euler has no calibration
    assert len(links) == len(want)
    for href, name in links:
        st = page_state(tmp_path / href)
        assert st["source"] == f"validate scenario {name}"
        assert st["fit"] is not None and st["counts"]["kept"] > 0


def test_validate_report_without_plotly_is_written_with_a_note(tmp_path):
    pytest.importorskip("matplotlib")
    report = tmp_path / "r.html"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "ecompass",
            "validate",
            "--select",
            "cal-hard-full",
            "--report",
            str(report),
        ],
        capture_output=True,
        text=True,
        env=_without("plotly", tmp_path),
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert report.exists() and "view-" not in report.read_text()
    assert "no 3-D pages" in done.stderr and "pip install 'ecompass[view]'" in done.stderr
    assert sorted(p.name for p in tmp_path.glob("*.html")) == ["r.html"]


def _without(module, tmp_path):
    import os

    fake = tmp_path / "without"
    (fake / module).mkdir(parents=True)
    (fake / module / "__init__.py").write_text(f"raise ImportError('no {module} here')\n")
    return dict(os.environ, PYTHONPATH=str(fake) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def test_view_without_plotly_names_the_extra_and_writes_nothing(sim_log, tmp_path):
    log, *_ = sim_log
    page = tmp_path / "page.html"
    done = subprocess.run(
        [sys.executable, "-m", "ecompass", "view", str(log), "-o", str(page)],
        capture_output=True,
        text=True,
        env=_without("plotly", tmp_path),
        timeout=300,
    )
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ecompass: error: "), done.stderr
    assert "pip install 'ecompass[view]'" in lines[0]
    assert not page.exists()


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["view", "missing.csv"], "missing.csv"),
        (["view", "--calibration", "nope.json", "LOG"], "nope.json"),
        (["view", "--calibration", "BADJSON", "LOG"], "not valid JSON"),
        (["view", "--calibration", "CAL", "--model", "7", "LOG"], "--model"),
        (["view", "--sensor", "accel", "--model", "4", "LOG"], "--model 4"),
        (["view", "EMPTY"], "0 usable samples"),
        (["view", "--calibration", "CAL", "EMPTY"], "no usable samples"),
        (["calibrate", "LOG", "--report", "-"], "--report"),
        (["calibrate", "LOG", "-o", "SAME", "--report", "SAME"], "same file"),
        (["calibrate", "--live", "LOG", "--report", "PAGE"], "--live"),
    ],
)
def test_bad_input_is_one_line_and_leaves_the_page_as_it_was(
    sim_log, tmp_path, capsys, args, fragment
):
    log, *_ = sim_log
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "empty.csv").write_text("mag_x_ut,mag_y_ut,mag_z_ut\n")
    good = tmp_path / "cal.json"
    assert run(["calibrate", log, "-o", good], capsys)[0] == 0
    page = tmp_path / "page.html"
    page.write_text("the old page\n")
    subst = {
        "LOG": str(log),
        "BADJSON": str(tmp_path / "bad.json"),
        "CAL": str(good),
        "EMPTY": str(tmp_path / "empty.csv"),
        "SAME": str(page),
        "PAGE": str(page),
        "missing.csv": str(tmp_path / "missing.csv"),
        "nope.json": str(tmp_path / "nope.json"),
    }
    argv = [subst.get(a, a) for a in args]
    if "-o" not in argv and args[0] == "view":
        argv += ["-o", str(page)]
    assert_refused(run(argv, capsys), subst.get(fragment, fragment))
    assert page.read_text() == "the old page\n"


def test_an_existing_page_is_replaced_whole(sim_log, tmp_path, capsys):
    log, *_ = sim_log
    page = tmp_path / "page.html"
    page.write_text("the old page\n")
    assert run(["view", log, "-o", page], capsys)[0] == 0
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp left


def test_state_text_cannot_close_the_script_element(tmp_path, capsys):
    from ecompass.view_page import render_page
    from ecompass.view_state import build_view_state

    st = build_view_state(np.eye(3) * 40, source="</script><script>alert(1)</script>")
    page = render_page(st)
    assert "</script><script>alert(1)" not in page
    m = STATE.search(page)
    assert json.loads(m.group(1))["source"] == st["source"]


def test_the_page_holds_no_address_to_fetch(sim_log, tmp_path, capsys):
    log, *_ = sim_log
    page = tmp_path / "page.html"
    assert run(["view", log, "-o", page], capsys)[0] == 0
    text = page.read_text()
    # every script is inline: no src=, and a link only to a data: URI (the
    # empty icon that keeps the browser from asking the server for one)
    assert not re.search(r"<script[^>]*\bsrc=", text)
    hrefs = re.findall(r"<link[^>]*\bhref=\"([^\"]*)\"", text)
    assert all(h.startswith("data:") for h in hrefs), hrefs
    assert not re.search(r"<link[^>]*\bhref=[^\"]", text)  # every href quoted, so all seen


def test_each_drawn_sample_keeps_its_time(tmp_path, capsys):
    sim = ecompass.simulate("ned", n=200, seed=8, orientations="uniform", hard_iron_ut=(5, 5, 5))
    t = np.arange(200) * 0.01
    mag = np.array(sim.mag_ut, float)
    mag[7] = np.nan
    log = write_log(tmp_path / "log.csv", mag, t_s=t)
    page = tmp_path / "page.html"
    assert run(["view", log, "-o", page], capsys)[0] == 0
    p = page_state(page)["points"]
    assert p["index"] == [i for i in range(200) if i != 7]
    np.testing.assert_allclose(p["time_s"], t[p["index"]], atol=1e-9)


def test_a_calibration_file_with_nan_figures_shows_them_as_not_known(sim_log, tmp_path, capsys):
    log, *_ = sim_log
    cal = tmp_path / "nan.json"
    cal.write_text(
        '{"hard_iron_ut": [30, -12, 45], "inv_soft_iron": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],'
        ' "model": 10, "field_ut": NaN, "fitted_field_ut": Infinity, "accepted": true}'
    )
    page = tmp_path / "page.html"
    code, _, err = run(["view", "--calibration", cal, log, "-o", page], capsys)
    assert code == 0, err
    st = page_state(page)
    assert st["file"]["field_ut"] is None and st["field"]["field_ut"] is None
    assert st["figures"]["wobble_pct"] is None  # it divides by B, which the file leaves unknown
    assert st["figures"]["variance_pct"] is not None and st["points"]["corrected"] is None
