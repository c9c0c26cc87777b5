"""ecompass inspect: each check can pass and fail,
on simulated logs whose truth is known."""

import json

import numpy as np
import pytest
from real_logs import BAZHIN, CK, CK_FLAT_PAN, CK_REST, REAL, ck_rows

import ecompass
from ecompass import hal
from ecompass.cli import main

HEADER = "t_s,ax,ay,az,mx,my,mz"
UNITS = ["--accel-unit", "g", "--mag-unit", "uT"]


def log_file(tmp_path, sim, mag=None, name="log.csv", dt=0.02):
    mag = sim.mag_ut if mag is None else mag
    rows = np.column_stack([np.arange(len(mag)) * dt, sim.accel_g, mag])
    path = tmp_path / name
    path.write_text(HEADER + "\n" + "\n".join(",".join(f"{v:.7g}" for v in r) for r in rows) + "\n")
    return path


def inspect(path, capsys, extra=()):
    code = main(["inspect", "--json", *UNITS, *extra, str(path)])
    out, err = capsys.readouterr()
    return code, json.loads(out)


def check(rep, name):
    return [c for c in rep["checks"] if c["name"] == name][0]["ok"]


def sphere(**kw):
    return ecompass.simulate(
        "ned",
        n=600,
        seed=3,
        orientations="uniform",
        mag_noise_ut=0.2,
        accel_noise_g=0.002,
        inclination_deg=60.0,
        **kw,
    )


def test_a_good_log_is_usable(tmp_path, capsys):
    code, rep = inspect(
        log_file(tmp_path, sphere(hard_iron_ut=(40, -25, 60))),
        capsys,
        ["--frame", "ned", "--hemisphere", "north"],
    )
    assert code == 0 and rep["usable"] and rep["next_step"].startswith("ready")
    assert rep["rows"] == 600 and rep["time"]["sample_rate_hz"] == pytest.approx(50.0)
    f = rep["figures"]
    assert f["coverage_pct"] > 90 and f["static_pct"] > 90  # noise 0.002 g: every row static
    assert f["field_spread_pct"] < 1.0 < f["raw_field_spread_pct"]
    assert f["dip_spread_deg"] < 1.0 < f["raw_dip_spread_deg"]
    assert rep["already_calibrated"] is False  # 40-60 uT of hard iron
    assert rep["convention"]["agrees"] and rep["axes"]["mag"] == ["+x", "+y", "+z"]


def test_an_already_calibrated_magnetometer_is_named(tmp_path, capsys):
    code, rep = inspect(log_file(tmp_path, sphere()), capsys)
    assert rep["already_calibrated"] is True


def test_low_coverage_recommends_turning_the_board(tmp_path, capsys):
    yaw = np.linspace(0, 360, 300)
    sim = ecompass.simulate(
        "ned",
        roll_deg=np.full(300, 5.0),
        pitch_deg=np.zeros(300),
        yaw_deg=yaw,
        hard_iron_ut=(30, 10, -20),
        mag_noise_ut=0.2,
        seed=1,
    )
    code, rep = inspect(log_file(tmp_path, sim), capsys)
    assert code == 1 and not rep["usable"] and not check(rep, "calibration")
    assert rep["figures"]["coverage_pct"] < 50
    assert "coverage" in rep["next_step"] and "upside down" in rep["next_step"]


def test_a_magnetometer_on_other_axes_fails_the_axes_check(tmp_path, capsys):
    sim = sphere(hard_iron_ut=(20, 0, 0))
    mag = hal.apply(["-y", "+x", "+z"], sim.mag_ut, inverse=True)
    code, rep = inspect(log_file(tmp_path, sim, mag), capsys)
    assert code == 1 and not check(rep, "axes") and rep["axes"]["mag"] == ["-y", "+x", "+z"]
    assert "--mag-hal -y,+x,+z" in rep["next_step"]


def test_saturation_fails_its_check(tmp_path, capsys):
    sim = sphere()
    counts = np.round(sim.mag_ut * 10).astype(int)
    counts[:60, 0] = 32767  # 10 % of the rows clipped
    path = tmp_path / "c.csv"
    rows = np.column_stack([sim.accel_g, counts])
    path.write_text(
        "ax,ay,az,mx,my,mz\n" + "\n".join(",".join(f"{v:.7g}" for v in r) for r in rows)
    )
    code = main(["inspect", "--json", "--accel-unit", "g", "--mag-unit", "counts", str(path)])
    rep = json.loads(capsys.readouterr().out)
    assert code == 1 and not check(rep, "saturation") and rep["dropped"]["saturated"] == 60


def test_text_output_names_each_check(tmp_path, capsys):
    path = log_file(tmp_path, sphere(hard_iron_ut=(40, -25, 60)))
    assert main(["inspect", *UNITS, "--frame", "android", "--hemisphere", "north", str(path)]) == 1
    out = capsys.readouterr().out
    for fragment in (
        "600 rows",
        "coverage",
        "static dip spread",
        "check convention: FAILED",
        "--frame ned",
        "next step: run: ecompass heading --frame android",
    ):
        assert fragment in out, out


def test_inclination_gives_the_hemisphere_and_must_agree_with_it(tmp_path, capsys):
    path = log_file(tmp_path, sphere())
    code, rep = inspect(path, capsys, ["--frame", "ned", "--inclination-deg", "-50"])
    assert code == 1 and not rep["convention"]["agrees"]  # a northern log called southern
    assert (
        main(["inspect", *UNITS, "--hemisphere", "north", "--inclination-deg", "-50", str(path)])
        == 2
    )


def test_real_log_is_usable_with_the_aided_calibration(capsys):
    # The log's own README reports the aided run refused with
    # dip_spread_too_high under a fixed static test (it admits moving
    # samples). With the adaptive static test it is accepted, inspect says
    # usable, and its static share is the adaptive test's (a few percent of a
    # hand-turned log, not the 81 % the magnitude test alone admits).
    code = main(["inspect", "--json", "--accel-unit", "g", "--mag-unit", "gauss", str(CK)])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0 and rep["calibration"]["accepted"] and rep["calibration"]["aided"]
    assert rep["calibration"]["reasons"] == []
    assert 1.0 < rep["figures"]["static_pct"] < 20.0
    assert "--no-aided" not in rep["next_step"]


def _ck_segment(tmp_path, rows, name):
    acc, mag = ck_rows()
    path = tmp_path / name
    path.write_text(
        "ax,ay,az,mx,my,mz\n"
        + "\n".join(
            ",".join(f"{v:.9g}" for v in r) for r in np.column_stack([acc[rows], mag[rows]])
        )
        + "\n"
    )
    return path


@pytest.mark.parametrize("rows", [CK_FLAT_PAN, CK_REST], ids=["flat-pan", "rest"])
def test_already_calibrated_needs_an_accepted_fit(tmp_path, capsys, rows):
    acc, mag = ck_rows()
    full = ecompass.calibrate(mag, aided=False)
    assert full.accepted
    raw_hdg = ecompass.attitude("win8", acc[rows], mag[rows]).heading_deg
    cal_hdg = ecompass.attitude("win8", acc[rows], mag[rows], calibration=full).heading_deg
    moved = (np.asarray(cal_hdg) - np.asarray(raw_hdg) + 180.0) % 360.0 - 180.0
    assert np.sqrt(np.mean(moved**2)) > 10.0  # the stretch is not calibrated
    path = _ck_segment(tmp_path, rows, "seg.csv")
    units = ["--accel-unit", "g", "--mag-unit", "gauss"]
    assert main(["inspect", "--json", *units, str(path)]) == 1
    rep = json.loads(capsys.readouterr().out)
    assert not rep["calibration"]["accepted"]
    assert rep["already_calibrated"] is None
    assert "not accepted" in rep["already_calibrated_reason"]
    main(["inspect", *units, str(path)])
    out = capsys.readouterr().out
    assert "magnetometer already calibrated: cannot tell (the calibration was not accepted" in out
    assert "(about a refused fit's hard iron)" in out  # its coverage is counted about that


def _headerless_counts(tmp_path, counts):
    path = tmp_path / "counts.txt"
    path.write_text("\n".join(" ".join(str(int(v)) for v in r) for r in counts) + "\n")
    return ["--columns", "mag_x=1,mag_y=2,mag_z=3", str(path)]


def _median_spread(values):
    v = np.asarray(values, np.float64)
    return float(np.median(np.linalg.norm(v - v.mean(axis=0), axis=1)))


def test_headerless_counts_are_suggested_with_the_scales_that_fit(capsys):
    raw = np.loadtxt(BAZHIN)
    m = _median_spread(raw)
    assert m * 0.1 < 20.0  # read as mGauss the field would be under any Earth field
    code = main(["inspect", "--json", "--columns", "mag_x=1,mag_y=2,mag_z=3", str(BAZHIN)])
    rep = json.loads(capsys.readouterr().out)
    u = rep["columns"]["mag"]
    assert code == 1 and u["suggested"] == "counts"
    assert not any("mGauss" in s for s in u["suggestions"])
    assert len(u["suggestions"]) == 1 and "--counts-per-ut from" in u["suggestions"][0]
    lo, hi = (float(x) for x in u["suggestions"][0].split("from ")[1].split(" (")[0].split(" to "))
    assert m / hi == pytest.approx(20.0, rel=1e-2) and m / lo == pytest.approx(70.0, rel=1e-2)
    assert "--counts-per-ut" in rep["next_step"]


def test_counts_no_unit_fits_are_still_named_as_counts(tmp_path, capsys):
    # 25 counts per uT: |B| 50 uT is ~1250 counts, no physical unit's 20-70 uT
    sim = sphere(hard_iron_ut=(20, -10, 5))
    args = _headerless_counts(tmp_path, np.round(sim.mag_ut * 25.0))
    assert main(["inspect", "--json", *args]) == 1
    u = json.loads(capsys.readouterr().out)["columns"]["mag"]
    assert u["suggested"] == "counts" and "--counts-per-ut" in u["suggestions"][0]
    assert main(["inspect", *args]) == 1
    out = capsys.readouterr().out
    assert "suggested: None" not in out and "--mag-unit counts with --counts-per-ut" in out


def test_non_integer_readings_no_unit_fits_say_so(tmp_path, capsys):
    sim = sphere()
    path = tmp_path / "odd.txt"
    path.write_text("\n".join(" ".join(f"{v * 300.0:.3f}" for v in r) for r in sim.mag_ut) + "\n")
    args = ["--columns", "mag_x=1,mag_y=2,mag_z=3", str(path)]
    assert main(["inspect", *args]) == 1
    out = capsys.readouterr().out
    assert "suggested: None" not in out and "suggested: none in 20-70 uT" in out
    assert "give --mag-unit" in out


def test_counts_at_the_default_scale_name_the_scale_not_the_recording(capsys):
    base = ["inspect", "--json", "--columns", "mag_x=1,mag_y=2,mag_z=3", "--mag-unit", "counts"]
    assert main([*base, str(BAZHIN)]) == 1  # 10 counts/uT by default: |B| 17 uT
    rep = json.loads(capsys.readouterr().out)
    units = [c for c in rep["checks"] if c["name"] == "units"][0]
    assert not units["ok"] and "--counts-per-ut" in units["detail"]
    assert "--counts-per-ut" in rep["next_step"] and "iron" not in rep["next_step"]
    assert main([*base, "--counts-per-ut", "4", str(BAZHIN)]) == 0  # 43 uT
    rep = json.loads(capsys.readouterr().out)
    assert rep["usable"] and rep["next_step"].startswith("ready")


def _xio():
    return REAL / "xio-fusion_sensor_data.csv"


def test_a_refused_sphere_fit_names_its_coverage(capsys):
    # The documented coverage bound of the 4- and 7-element models is 70 %
    # (docs/calibration.md); a 10-element fit that fell back to a sphere is
    # judged as the sphere it is.
    code = main(["calibrate", str(_xio())])
    rep = json.loads(capsys.readouterr().out)
    assert code == 1 and not rep["accepted"]
    assert rep["model"] == 4 and "fit_failed" in rep["reasons"] and rep["coverage_pct"] < 70
    assert "insufficient_coverage" in rep["reasons"]
    assert all(
        "insufficient_coverage" in r["reasons"] for r in rep["candidates"] if r["model"] in (4, 7)
    )


def test_hal_detect_without_a_fit_gives_the_uncalibrated_candidate(capsys):
    # x-io's log comes from one IMU whose sensors share axes, calibrated by
    # its authors: the identity relative mapping.
    code = main(["hal", "detect", str(_xio())])
    rep = json.loads(capsys.readouterr().out)
    assert code == 1 and not rep["determined"] and rep["mag"] is None
    assert "degenerate" not in rep["reason"] and "calibrated already" in rep["reason"]
    assert rep["candidate"] == ["+x", "+y", "+z"] and rep["uncalibrated"]["margin"] > 2.0


def test_an_already_calibrated_log_without_an_accepted_fit_is_given_both_ways(capsys):
    code = main(["inspect", "--json", "--frame", "android", str(_xio())])
    rep = json.loads(capsys.readouterr().out)
    assert code == 1 and rep["already_calibrated"] is None
    step = rep["next_step"]
    assert "calibrated already" in step and "turn the board" in step
    assert f"ecompass heading --frame android {_xio()}" in step


def _few_usable_rows(tmp_path):
    """Logs with too few usable rows for any figure (path, extra options)."""
    sim = ecompass.simulate("ned", n=1, seed=1)
    one = tmp_path / "one.csv"
    sim.to_csv(one)
    header = tmp_path / "header.csv"
    header.write_text("ax,ay,az,mx,my,mz\n")
    rows = np.column_stack([sphere().accel_g[:20], np.full((20, 3), np.nan)])
    nan_mag = tmp_path / "nan_mag.csv"
    nan_mag.write_text(
        "ax,ay,az,mx,my,mz\n" + "\n".join(",".join(f"{v:.6g}" for v in r) for r in rows) + "\n"
    )
    s = sphere()
    zero = tmp_path / "zero_acc.csv"
    zero.write_text(
        "ax,ay,az,mx,my,mz\n"
        + "\n".join(",".join(f"{v:.6g}" for v in (0.0, 0.0, 0.0, *m)) for m in s.mag_ut[:50])
        + "\n"
    )
    limits = tmp_path / "limits.csv"
    limits.write_text(
        "ax,ay,az,mx,my,mz\n"
        + "\n".join(",".join(str(v) for v in ((32767, -32768, 32767) * 2)) for _ in range(30))
        + "\n"
    )
    raw = tmp_path / "raw.txt"
    raw.write_text(
        "".join(f"Raw:{10**30},{-(10**30)},{10**30},0,0,0,{10**30},1,2\r\n" for _ in range(30))
    )
    counts = ["--accel-unit", "counts", "--mag-unit", "counts"]
    return [
        (one, []),
        (header, UNITS),
        (nan_mag, UNITS),
        (zero, UNITS),
        (limits, counts),
        (raw, []),
    ]


@pytest.mark.parametrize(
    "where",
    [
        ["--hemisphere", "north"],
        ["--inclination-deg", "60"],
        ["--location", "52,0", "--date", "2026-06-01"],
    ],
    ids=["hemisphere", "inclination", "location"],
)
def test_a_frame_check_on_too_few_usable_rows_is_a_verdict_not_a_crash(tmp_path, capsys, where):
    from cli_run import assert_contract, run

    for path, extra in _few_usable_rows(tmp_path):
        code, out, err = run(["inspect", "--frame", "ned", *where, *extra, path], capsys)
        assert_contract(code, err)
        assert code in (1, 2), (path, code, out, err)
        if code == 1:
            assert "not usable as it is" in out and "next step: " in out, (path, out)


def test_the_next_step_uses_the_frame_given(tmp_path, capsys):
    path = log_file(tmp_path, sphere(hard_iron_ut=(40, -25, 60)))
    code, rep = inspect(path, capsys, ["--frame", "ned", "--hemisphere", "north"])
    assert code == 0 and "heading --frame ned " in rep["next_step"]
    assert "FRAME" not in rep["next_step"]
    code, rep = inspect(path, capsys)
    assert code == 0 and "heading --frame FRAME " in rep["next_step"]
