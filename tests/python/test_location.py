"""--location/--date on calibrate and inspect: the
WMM2025 field is the reference field of calibrate and the field inspect
compares the log with. Expected figures come from NOAA's test values (the
row at 43 N 93 E, 65 km, 2025.0 of tests/python/test_sensors.py), not from
the code under test."""

import json

import numpy as np
import pytest
from cli_run import assert_refused, run

import ecompass

# NOAA WMM2025 test value: 2025.0, 65 km, 43 N 93 E: F 55626.621348 nT, I 64.1 deg
PLACE, DATE = "43,93,65", "2025-01-01"
F_UT, I_DEG = 55.626621348, 64.1


W = np.array([[1.05, 0.02, 0], [0.02, 0.97, 0], [0, 0, 1.01]])


def _log(path, field_ut=F_UT, inclination_deg=I_DEG, scale=1.0, frame="ned"):
    sim = ecompass.simulate(
        frame,
        n=500,
        seed=4,
        orientations="uniform",
        field_ut=field_ut,
        inclination_deg=inclination_deg,
        hard_iron_ut=(30, -20, 45),
        soft_iron=W,
        mag_noise_ut=0.1,
        accel_noise_g=0.001,
    )
    mag = sim.mag_ut * np.float32(scale)
    rows = np.column_stack([sim.accel_g, mag])
    path.write_text(
        "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n"
        + "\n".join(",".join(f"{v:.8g}" for v in r) for r in rows)
        + "\n"
    )
    return path, sim


def test_calibrate_scales_to_the_field_of_the_place(capsys, tmp_path):
    path, sim = _log(tmp_path / "log.csv", field_ut=40.0)  # the log's own field: 40 uT
    out = tmp_path / "cal.json"
    code, _, err = run(["calibrate", "--location", PLACE, "--date", DATE, path, "-o", out], capsys)
    assert code == 0, err
    cal = json.loads(out.read_text())
    assert cal["field_ut"] == pytest.approx(F_UT, abs=5e-4)
    bc = (sim.mag_ut - np.array(cal["hard_iron_ut"])) @ np.array(cal["inv_soft_iron"]).T
    assert np.median(np.linalg.norm(bc, axis=1)) == pytest.approx(F_UT, rel=2e-3)
    line = [x for x in err.splitlines() if "WMM2025" in x]
    assert len(line) == 1 and "inclination 64.1" in line[0] and "B 55.63 uT" in line[0]
    assert "measured dip 64.1" in line[0]  # the log's dip, beside the model's


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--location", PLACE, "--field-ut", "50"], "--field-ut or --location"),
        (["--location", "91,0"], "latitude"),
        (["--location", PLACE, "--date", "2025-02-30"], "--date"),
        (["--date", DATE], "--date needs --location"),
        (["--location", PLACE, "--live"], "--live"),
    ],
)
def test_calibrate_refuses_bad_locations(extra, fragment, capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv")
    out = tmp_path / "cal.json"
    assert_refused(run(["calibrate", *extra, path, "-o", out], capsys), fragment)
    assert not out.exists()


def _inspect(capsys, path, *extra):
    code, out, err = run(["inspect", "--json", "--frame", "ned", *extra, path], capsys)
    return code, json.loads(out)


def _check(rep, name):
    return [c for c in rep["checks"] if c["name"] == name][0]


def test_inspect_compares_the_log_with_the_place(capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv")
    code, rep = _inspect(capsys, path, "--location", PLACE, "--date", DATE)
    assert code == 0 and rep["usable"], rep
    e = rep["expected"]
    assert e["field_ut"] == pytest.approx(F_UT, abs=5e-4)
    assert e["inclination_deg"] == pytest.approx(I_DEG, abs=0.005)
    # without a reference the fit keeps det W^-1 = 1: |B| is F cbrt(det W)
    assert e["field_deviation_pct"] == pytest.approx(
        100 * (np.cbrt(np.linalg.det(W)) - 1), abs=0.05
    )
    assert abs(e["dip_deviation_deg"]) < 0.2
    assert _check(rep, "expected_field")["ok"]
    # the place's inclination gave the hemisphere: the convention was checked
    assert rep["convention"]["checked"] and rep["convention"]["hemisphere"] == "north"
    assert "--location 43,93,65 --date 2025-01-01" in rep["next_step"]


@pytest.mark.parametrize(
    "kw, why",
    [
        (dict(scale=10.0), "a magnetometer ten times off (a unit mix-up)"),
        (dict(field_ut=F_UT, inclination_deg=40.0), "a dip 24 deg off (another place)"),
        (dict(field_ut=30.0), "a field 46 % weak"),
    ],
)
def test_inspect_fails_a_log_that_is_not_the_places(kw, why, capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv", **kw)
    code, rep = _inspect(capsys, path, "--location", PLACE, "--date", DATE)
    assert code == 1 and not rep["usable"], why
    assert not _check(rep, "expected_field")["ok"], why
    assert "expected_field" not in [c["name"] for c in rep["checks"] if c["ok"]]


def test_inspect_without_a_place_has_no_expected_check(capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv", scale=10.0)
    code, rep = _inspect(capsys, path, "--hemisphere", "north")
    assert "expected" not in rep and all(c["name"] != "expected_field" for c in rep["checks"])


def test_inspect_text_names_the_expected_field(capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv")
    code, out, _ = run(
        ["inspect", "--frame", "ned", "--location", PLACE, "--date", DATE, path], capsys
    )
    assert code == 0
    assert "expected field: 55.63 uT, inclination 64.10 deg, declination 0.50 deg" in out
    assert "check expected_field: ok" in out


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--location", PLACE, "--inclination-deg", "60"], "--inclination-deg or --location"),
        (["--location", "0,400"], "longitude"),
        (["--location", "nan,0"], "latitude"),
    ],
)
def test_inspect_refuses_bad_locations(extra, fragment, capsys, tmp_path):
    path, _ = _log(tmp_path / "log.csv")
    assert_refused(run(["inspect", "--frame", "ned", *extra, path], capsys), fragment)


@pytest.mark.parametrize("option", [["--field-ut", "45"], ["--inclination-deg", "60"]])
def test_simulate_refuses_a_typed_field_beside_the_location(option, capsys, tmp_path):
    # the typed figure must not be replaced by the model's without a word
    out = tmp_path / "s.csv"
    assert_refused(
        run(
            [
                "simulate",
                "--frame",
                "ned",
                "--n",
                "5",
                "--location",
                PLACE,
                "--date",
                DATE,
                *option,
                "-o",
                out,
            ],
            capsys,
        ),
        f"give {option[0]} or --location",
    )
    assert not out.exists()
