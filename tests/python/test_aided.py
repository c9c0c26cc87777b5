"""Accelerometer-aided calibration against the issue's requirements, with
heading errors from the independent helpers of calib_peers.py."""

import json

import numpy as np
import pytest
from calib_peers import heading_rms_deg, orientations, random_distortion
from scipy.spatial.transform import Rotation

import ecompass
from ecompass.cli import main


def _scene(kind, seed, n=300, noise=0.3, accel_noise=0.005, v_max=300.0):
    rng = np.random.default_rng(seed)
    v, w = random_distortion(rng, v_max)
    r, p, y = orientations(kind, n, rng, "ned")
    sim = ecompass.simulate(
        "ned",
        roll_deg=r,
        pitch_deg=p,
        yaw_deg=y,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=noise,
        accel_noise_g=accel_noise,
        seed=seed,
    )
    return sim, v, w


def _h(v, w, cal):
    return heading_rms_deg(
        "ned", v, w, cal.hard_iron_ut, cal.inv_soft_iron, np.random.default_rng(0)
    )


def test_cap60_halves_the_heading_error_and_handheld_is_within_half_a_degree():
    aided, mag_only = [], []
    for seed in range(6):
        sim, v, w = _scene("cap60", seed)
        a = ecompass.calibrate(sim.mag_ut, accel=sim.accel_g, model=10)
        m = ecompass.calibrate(sim.mag_ut, model=10)
        assert a.aided
        aided.append(_h(v, w, a))
        mag_only.append(_h(v, w, m))
    assert np.sqrt(np.mean(np.square(aided))) <= 0.5 * np.sqrt(np.mean(np.square(mag_only)))
    for seed in range(4):
        sim, v, w = _scene("handheld", 10 + seed)
        a = ecompass.calibrate(sim.mag_ut, accel=sim.accel_g, model=10)
        assert a.accepted and _h(v, w, a) <= 0.5


def test_flat_turn_is_still_refused():
    for seed in range(4):
        sim, v, w = _scene("flat", 20 + seed)
        for model in ("auto", 10):
            assert not ecompass.calibrate(sim.mag_ut, accel=sim.accel_g, model=model).accepted


def test_already_calibrated_data_with_real_imperfections_come_back_unharmed():
    """V ~ 0, W ~ I, partial coverage, accelerometer bias 0.01 g and 1 % scale
    errors, bursts of linear acceleration up to 0.3 g, a field magnitude that
    drifts by 3 % over the log: not accepted, or no worse in dip spread and
    heading than leaving the data uncalibrated."""
    identity = ecompass.Calibration(np.zeros(3), np.eye(3))
    n_accepted = 0
    for seed in range(5):
        rng = np.random.default_rng(40 + seed)
        v = rng.normal(0, 0.3, 3)
        w = np.eye(3) + np.diag(rng.uniform(-0.005, 0.005, 3))
        r, p, y = orientations("handheld", 400, rng, "ned")
        sim = ecompass.simulate(
            "ned",
            roll_deg=r,
            pitch_deg=p,
            yaw_deg=y,
            hard_iron_ut=v,
            soft_iron=w,
            mag_noise_ut=0.3,
            accel_noise_g=0.005,
            seed=seed,
        )
        acc = sim.accel_g.astype(float) * (1 + rng.uniform(-0.01, 0.01, 3)) + rng.uniform(
            -0.01, 0.01, 3
        )
        burst = rng.uniform(size=400) < 0.15
        acc[burst] += (
            rng.normal(size=(burst.sum(), 3)) / np.sqrt(3) * rng.uniform(0, 0.3, (burst.sum(), 1))
        )
        mag = sim.mag_ut.astype(float) * (1 + 0.015 * np.sin(np.linspace(0, np.pi, 400)))[:, None]
        cal = ecompass.calibrate(mag, accel=acc, model="auto")
        if not cal.accepted:
            continue
        n_accepted += 1
        assert cal.dip_std_deg <= cal.raw_dip_std_deg + 0.01
        assert _h(v, w, cal) <= _h(v, w, identity) + 0.05, (seed, cal.reasons)
    # Refusing every log would pass the loop unchecked: the harm check must run.
    assert n_accepted >= 1


def test_mounting_rotation_is_recovered_and_its_heading_error_disappears():
    rng = np.random.default_rng(7)
    for seed in range(3):
        v, w = random_distortion(rng, 200.0)
        m = Rotation.from_rotvec(rng.normal(size=3) / np.sqrt(3) * np.radians(3.0)).as_matrix()
        sim = ecompass.simulate(
            "ned", n=300, seed=seed, orientations="uniform", mag_noise_ut=0.3, accel_noise_g=0.005
        )
        raw = (sim.mag_ut.astype(float) @ m) @ w.T + v  # the magnetometer mounted turned by m^T
        cal = ecompass.calibrate(raw, accel=sim.accel_g, model=10, fit_rotation=True)
        err = np.degrees(
            np.linalg.norm(Rotation.from_matrix(cal.accel_to_mag_rotation @ m.T).as_rotvec())
        )
        assert err <= 0.3
        test = ecompass.simulate("ned", n=500, seed=99, orientations="uniform")
        raw_t = (test.mag_ut.astype(float) @ m) @ w.T + v
        keep = np.abs(test.pitch_deg) < 85

        def rms(c, test=test, raw_t=raw_t, keep=keep):
            att = ecompass.attitude("ned", test.accel_g, raw_t, calibration=c)
            d = (att.heading_deg - test.heading_deg + 180) % 360 - 180
            return np.sqrt(np.mean(d[keep] ** 2))

        without = ecompass.Calibration(cal.hard_iron_ut, cal.inv_soft_iron)
        assert rms(cal) < 0.3 and rms(without) > 3 * rms(cal)


def test_full_coverage_aided_is_never_worse():
    aided, mag_only = [], []
    for seed in range(8):
        sim, v, w = _scene("full", 60 + seed)
        aided.append(_h(v, w, ecompass.calibrate(sim.mag_ut, accel=sim.accel_g, model=10)))
        mag_only.append(_h(v, w, ecompass.calibrate(sim.mag_ut, model=10)))
    # the same noise in both: allow 5 % of the RMS for that noise, not a trend
    assert np.sqrt(np.mean(np.square(aided))) <= 1.05 * np.sqrt(np.mean(np.square(mag_only)))


def test_truth_free_dip_figures_agree_with_the_truth_in_direction():
    sim, v, w = _scene("handheld", 5)
    good = ecompass.calibrate(sim.mag_ut, accel=sim.accel_g)
    bad = ecompass.Calibration(good.hard_iron_ut + [15, 0, 0], good.inv_soft_iron)
    raw = ecompass.dip_figures(sim.accel_g, sim.mag_ut)
    fig_good = ecompass.dip_figures(sim.accel_g, sim.mag_ut, calibration=good)
    fig_bad = ecompass.dip_figures(sim.accel_g, sim.mag_ut, calibration=bad)
    assert fig_good["dip_std_deg"] < fig_bad["dip_std_deg"] < raw["dip_std_deg"]
    assert _h(v, w, good) < _h(v, w, bad)
    assert fig_good["dip_deg"] == pytest.approx(50.0, abs=0.3)


def test_cli_uses_the_accelerometer_columns(tmp_path, capsys):
    sim, v, w = _scene("cap60", 3)
    path = tmp_path / "log.csv"
    sim.to_csv(path)
    assert main(["calibrate", "--fit-rotation", str(path)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("dip_deg", "dip_std_deg", "raw_dip_std_deg", "n_static", "accel_to_mag_rotation"):
        assert key in data
    assert data["aided"] and data["dip_std_deg"] < data["raw_dip_std_deg"]
    code = main(["calibrate", "--no-aided", str(path)])
    plain = json.loads(capsys.readouterr().out)
    assert "dip_std_deg" not in plain and code in (0, 1)
    cal = tmp_path / "cal.json"
    assert main(["calibrate", "--fit-rotation", str(path), "-o", str(cal)]) == 0
    capsys.readouterr()
    assert main(["heading", "--frame", "ned", "--calibration", str(cal), str(path)]) == 0
    rows = [line.split(",") for line in capsys.readouterr().out.splitlines()[1:]]
    heading = np.array([float(r[3]) for r in rows])
    d = np.abs(heading - sim.heading_deg) % 360
    assert np.sqrt(np.mean(np.minimum(d, 360 - d) ** 2)) < 1.0
