"""The smoke set make test runs against the installed wheel on every
interpreter but the one that runs the whole suite (scripts/wheels.py):
import, simulate, heading, calibrate, validate and the CLI's exit statuses
0, 1 and 2. Needs only NumPy and pytest; each check takes seconds."""

import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np

import ecompass

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 300  # a bound for a loaded machine; each command takes ~1 s idle


def cli():
    """The console script pip installed beside this interpreter."""
    name = "ecompass.exe" if sys.platform == "win32" else "ecompass"
    script = Path(sysconfig.get_path("scripts")) / name
    return [str(script)] if script.exists() else [sys.executable, "-m", "ecompass"]


def run(*args, cwd):
    return subprocess.run(
        [*cli(), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=TIMEOUT_S
    )


def test_the_version_is_the_version_file():
    assert ecompass.__version__ == (ROOT / "VERSION").read_text().strip()


def test_level_readings_hold_the_field_and_give_the_yaw_as_heading():
    yaw_deg = np.array([10.0, 100.0, 200.0, 300.0])
    b_ut, dip_deg = 50.0, 60.0
    sim = ecompass.simulate(
        "ned",
        roll_deg=np.zeros(4),
        pitch_deg=np.zeros(4),
        yaw_deg=yaw_deg,
        field_ut=b_ut,
        inclination_deg=dip_deg,
    )
    # level in NED: the field's horizontal part turned by -yaw, z down
    h = b_ut * np.cos(np.radians(dip_deg))
    expected = np.column_stack(
        [
            h * np.cos(np.radians(yaw_deg)),
            -h * np.sin(np.radians(yaw_deg)),
            np.full(4, b_ut * np.sin(np.radians(dip_deg))),
        ]
    )
    np.testing.assert_allclose(sim.mag_ut, expected, atol=1e-4)
    heading_deg, status = ecompass.heading("ned", sim.accel_g, sim.mag_ut)
    assert (status == 0).all()
    err = (heading_deg - yaw_deg + 180.0) % 360.0 - 180.0
    assert np.abs(err).max() < 1e-3


def test_calibrate_recovers_the_hard_iron():
    v_ut = np.array([30.0, -20.0, 10.0])
    sim = ecompass.simulate(
        "ned", n=500, seed=3, orientations="uniform", hard_iron_ut=v_ut, mag_noise_ut=0.1
    )
    cal = ecompass.calibrate(sim.mag_ut)
    assert cal.accepted, cal.reasons
    assert np.abs(np.asarray(cal.hard_iron_ut) - v_ut).max() < 0.5


def test_the_default_suite_passes():
    report = ecompass.validate()
    assert report.passed, report.failures


def test_cli_exit_statuses(tmp_path):
    ok = run(
        "simulate",
        "--frame",
        "ned",
        "--n",
        "400",
        "--orientations",
        "uniform",
        "--hard-iron-ut",
        "30,-20,10",
        "-o",
        "full.csv",
        cwd=tmp_path,
    )
    assert ok.returncode == 0, ok.stderr
    accepted = run("calibrate", "full.csv", "-o", "cal.json", cwd=tmp_path)
    assert accepted.returncode == 0, accepted.stderr
    assert (tmp_path / "cal.json").stat().st_size > 0
    few = run("simulate", "--frame", "ned", "--n", "20", "-o", "few.csv", cwd=tmp_path)
    assert few.returncode == 0, few.stderr
    rejected = run("calibrate", "few.csv", "-o", "rejected.json", cwd=tmp_path)
    assert rejected.returncode == 1, rejected.stderr
    assert "not accepted" in rejected.stderr
    bad = run("simulate", "--frame", "up", "-o", "bad.csv", cwd=tmp_path)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and bad.stderr.startswith("ecompass: error: ")
    assert not (tmp_path / "bad.csv").exists()
