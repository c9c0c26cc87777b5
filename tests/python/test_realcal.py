"""Calibration on real boards: static detection adapted to the log, the
verdict's fallback, and the two public logs of tests/data/real/ (read with
NumPy here; column recognition is test_logs.py's)."""

import json
from pathlib import Path

import numpy as np
import pytest
from calib_peers import heading_rms_deg, random_distortion
from scipy.spatial.transform import Rotation, Slerp

import ecompass
from ecompass import _core
from ecompass.cli import main

REAL = Path(__file__).resolve().parents[1] / "data" / "real"


def _ck_explorer():
    """(accel g, mag uT) of the full-sphere log: mag in gauss, x 100."""
    d = np.loadtxt(REAL / "ck-explorer_acc_mag_log.csv", delimiter=",", skiprows=1)
    return d[:, :3], 100.0 * d[:, 3:]


def _bazhin():
    return np.loadtxt(REAL / "bazhin_mag_out.txt")


def _stream(seed, n_poses=40, hold=30, move=30, accel_noise=0.01, linear_g=0.06, v_max=200.0):
    """A time-ordered hand-held log: the board rests at random poses
    (uniform over the sphere) and turns between them; while it turns it
    feels a smooth linear acceleration peaking at linear_g perpendicular to
    gravity (|a| stays near 1 g, its direction does not follow gravity)."""
    rng = np.random.default_rng(seed)
    poses = Rotation.random(n_poses, random_state=rng)
    rots, moving = [], []
    for k in range(n_poses - 1):
        slerp = Slerp([0.0, 1.0], Rotation.concatenate([poses[k], poses[k + 1]]))
        rots.append(slerp(np.zeros(hold)))
        rots.append(slerp(np.linspace(0.0, 1.0, move)))
        moving += [False] * hold + [True] * move
    rot = Rotation.concatenate(rots)
    r, p, y = (rot.as_euler("ZYX", degrees=True)[:, k] for k in (2, 1, 0))
    v, w = random_distortion(rng, v_max)
    sim = ecompass.simulate(
        "ned",
        roll_deg=r,
        pitch_deg=p,
        yaw_deg=y,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=0.3,
        accel_noise_g=accel_noise,
        seed=seed,
    )
    acc = sim.accel_g.astype(float)
    moving = np.array(moving)
    g_dir = acc[moving] / np.linalg.norm(acc[moving], axis=1, keepdims=True)
    # one direction per turn, with a sine profile over the turn
    kick = np.repeat(rng.normal(size=(n_poses - 1, 3)), move, axis=0)
    kick -= np.sum(kick * g_dir, axis=1, keepdims=True) * g_dir
    profile = np.tile(np.sin(np.linspace(0.0, np.pi, move)), n_poses - 1)
    kick *= (linear_g * profile / np.linalg.norm(kick, axis=1))[:, None]
    acc[moving] += kick
    return acc, sim.mag_ut.astype(float), moving, v, w


def _h(v, w, cal):
    return heading_rms_deg(
        "ned", v, w, cal.hard_iron_ut, cal.inv_soft_iron, np.random.default_rng(0)
    )


def test_noise_floor_and_order_are_measured_from_the_log():
    # a slow turn hides in 0.03 g of noise over 7 samples: more movers pass
    for noise, movers in ((0.003, 0.02), (0.01, 0.02), (0.03, 0.15)):
        acc, _, moving, _, _ = _stream(1, accel_noise=noise)
        st = np.zeros(len(acc), np.uint8)
        info = _core.static_adapt(acc.astype(np.float32), st, _core.EC_AIDED_STATIC_WINDOW_AUTO)
        assert info.half_window == _core.EC_AIDED_STATIC_HALF_WINDOW  # ordered: a window
        assert info.noise == pytest.approx(noise, rel=0.25)
        # moving samples are refused, most resting ones kept
        assert np.count_nonzero(st.astype(bool) & moving) <= movers * moving.sum()
        assert np.count_nonzero(st.astype(bool) & ~moving) >= 0.5 * (~moving).sum()
    # the same rows shuffled are a pose set: the magnitude test alone
    acc, _, _, _, _ = _stream(1)
    shuffled = acc[np.random.default_rng(0).permutation(len(acc))].astype(np.float32)
    st = np.zeros(len(acc), np.uint8)
    info = _core.static_adapt(shuffled, st, _core.EC_AIDED_STATIC_WINDOW_AUTO)
    assert info.half_window == 0 and info.order_ratio > 0.5
    # an uncalibrated board reading 1.035 g at rest: the 1 g level is its own
    info = _core.static_adapt(
        (1.035 * acc).astype(np.float32), st, _core.EC_AIDED_STATIC_WINDOW_AUTO
    )
    assert info.gravity == pytest.approx(1.035, abs=0.01) and info.n_static > 0.5 * len(acc) / 2


def test_nonfinite_rows_are_never_static():
    acc, _, _, _, _ = _stream(2)
    acc = acc.astype(np.float32)
    acc[100] = np.nan
    acc[500, 1] = np.inf
    for hw in (0, 3, _core.EC_AIDED_STATIC_WINDOW_AUTO):
        st = np.zeros(len(acc), np.uint8)
        _core.static_adapt(acc, st, hw)
        assert st[100] == 0 and st[500] == 0
        if hw:
            assert not st[97:104].any()


def test_moving_samples_no_longer_refuse_a_good_calibration():
    """A time-ordered full-sphere log: the default run is accepted whenever
    the magnetometer-only run is, with a heading no worse, and its dip
    spread comes from resting samples."""
    for seed in range(4):
        acc, mag, moving, v, w = _stream(10 + seed)
        plain = ecompass.calibrate(mag, accel=acc, aided=False)
        cal = ecompass.calibrate(mag, accel=acc)
        assert plain.accepted
        assert cal.accepted and cal.aided, (seed, cal.reasons, cal.dip_std_deg)
        assert _h(v, w, cal) <= _h(v, w, plain) + 0.05
        assert cal.dip_std_deg <= 1.0  # 0.01 g of noise: ~0.6 deg, not the movers' spread


def test_a_noisy_accelerometer_gets_a_dip_bound_it_can_meet():
    # 0.04 g per axis: the dip noise alone is 2.3 deg, a fixed 2 deg bound refuses
    acc, mag, _, v, w = _stream(20, accel_noise=0.04, n_poses=60)
    plain = ecompass.calibrate(mag, accel=acc, aided=False)
    cal = ecompass.calibrate(mag, accel=acc)
    assert plain.accepted and cal.accepted, cal.reasons
    assert cal.dip_bound_deg == pytest.approx(3 * np.degrees(0.04), rel=0.25)
    assert _h(v, w, cal) <= _h(v, w, plain) + 0.05


def test_too_few_static_samples_falls_back_to_the_magnetometer_rules(tmp_path, capsys):
    acc, mag, _, _, _ = _stream(30, n_poses=60, hold=2, move=15)  # never at rest for long
    plain = ecompass.calibrate(mag, accel=acc, aided=False)
    assert plain.accepted
    for window in (None, 3, 10):
        cal = ecompass.calibrate(mag, accel=acc, static_window=window)
        assert cal.fallback_reason == "too_few_static_samples"
        assert not cal.aided and cal.n_static < 30
        assert cal.accepted == plain.accepted and cal.model == plain.model
        np.testing.assert_array_equal(cal.hard_iron_ut, plain.hard_iron_ut)
    path = tmp_path / "log.csv"
    np.savetxt(
        path,
        np.column_stack([acc, mag]),
        delimiter=",",
        comments="",
        header="accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut",
    )
    code = main(["calibrate", "--static-window", "3", str(path)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0  # accepted by the magnetometer rules; never exit 2
    assert data["fallback_reason"] == "too_few_static_samples" and data["aided"] is False


def _ck_csv(tmp_path, with_accel=True):
    acc, mag = _ck_explorer()
    path = tmp_path / "ck.csv"
    cols = [mag] if not with_accel else [acc, mag]
    names = (["accel_x_g", "accel_y_g", "accel_z_g"] if with_accel else []) + [
        "mag_x_ut",
        "mag_y_ut",
        "mag_z_ut",
    ]
    np.savetxt(
        path, np.column_stack(cols), delimiter=",", comments="", header=",".join(names), fmt="%.9g"
    )
    return path


def test_full_sphere_real_log_is_accepted_with_and_without_its_accelerometer(tmp_path, capsys):
    acc, mag = _ck_explorer()
    plain = ecompass.calibrate(mag)
    assert plain.accepted and plain.model == 10
    for part in (slice(None), slice(0, 6000), slice(6000, None)):  # the verdict does not flip
        p = ecompass.calibrate(mag[part])
        cal = ecompass.calibrate(mag[part], accel=acc[part])
        assert p.accepted and cal.accepted and cal.aided, cal.reasons
        assert cal.dip_std_deg <= 1.5 and cal.dip_std_deg < cal.raw_dip_std_deg
        # figures no worse than the magnetometer-only fit
        assert cal.field_spread_pct <= p.field_spread_pct + 0.01
        assert cal.fit_error_pct <= p.fit_error_pct + 0.01
        assert cal.heading_sigma_deg <= p.heading_sigma_deg + 0.01
    # through the CLI, with and without the accelerometer columns
    assert main(["calibrate", str(_ck_csv(tmp_path))]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["accepted"] and data["aided"] and data["n_static"] >= 30
    assert main(["calibrate", str(_ck_csv(tmp_path, with_accel=False))]) == 0
    assert json.loads(capsys.readouterr().out)["accepted"]


@pytest.mark.parametrize("counts_per_ut", [3.3, 10.9])  # HMC5883L gains 6 and 1
def test_magnetometer_only_real_log_is_accepted(tmp_path, capsys, counts_per_ut):
    raw = _bazhin()
    assert raw.shape == (347, 3)
    cal = ecompass.calibrate(raw, counts_per_ut=counts_per_ut)
    assert cal.accepted and cal.model == 10, cal.reasons
    assert cal.fitted_field_ut == pytest.approx(174.0 / counts_per_ut, rel=0.01)
    path = tmp_path / "bazhin.csv"
    np.savetxt(
        path,
        raw,
        delimiter=",",
        comments="",
        header="mag_x_counts,mag_y_counts,mag_z_counts",
        fmt="%d",
    )
    assert main(["calibrate", "--counts-per-ut", str(counts_per_ut), str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["accepted"]


# ---- honest outputs (section 2) ----


def _flat(noise=0.3, seed=1):
    yaw = np.linspace(0, 360, 200, endpoint=False)
    return ecompass.simulate(
        "ned",
        roll_deg=np.zeros(200),
        pitch_deg=np.zeros(200),
        yaw_deg=yaw,
        hard_iron_ut=(20, -10, 5),
        mag_noise_ut=noise,
        accel_noise_g=0.005 if noise else 0.0,
        seed=seed,
    )


def _strict(text):
    """json.loads that refuses NaN and Infinity, as JavaScript's JSON.parse does."""

    def bad(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=bad)


def test_a_sphere_fallback_is_labelled_as_the_sphere_it_is():
    sim = _flat()  # a plane: no 7-element ellipsoid; the aided fit starts from the sphere
    cal = ecompass.calibrate(sim.mag_ut, accel=sim.accel_g, model=7)
    assert not cal.aided
    np.testing.assert_array_equal(cal.inv_soft_iron, np.eye(3))  # the sphere's W^-1
    assert cal.model == 4 and "fit_failed" in cal.reasons and not cal.accepted


def test_json_is_standard_and_a_failed_fit_writes_nothing(tmp_path, capsys):
    sim = _flat()
    cal = ecompass.calibrate(sim.mag_ut, accel=sim.accel_g)
    assert not np.isfinite(cal.heading_sigma_deg)  # the figure behind a null
    data = _strict(cal.to_json())
    assert data["heading_sigma_deg"] is None and data["accepted"] is False
    # the candidates tried, closest to acceptance first
    assert [c["model"] for c in data["candidates"]][0] == 4
    assert len(data["candidates"][0]["reasons"]) <= min(
        len(c["reasons"]) for c in data["candidates"]
    )
    # noise-free plane: no fit at all
    path = tmp_path / "flat.csv"
    _flat(noise=0.0).to_csv(path)
    out = tmp_path / "cal.json"
    out.write_text("previous calibration\n")
    assert main(["calibrate", str(path), "-o", str(out)]) == 1
    assert out.read_text() == "previous calibration\n"  # nothing replaced
    err = capsys.readouterr().err
    assert "no calibration written" in err and "fit_failed" in err
    assert main(["calibrate", str(path)]) == 1
    assert capsys.readouterr().out == ""  # no NaN calibration on stdout either
    failed = ecompass.calibrate(_flat(noise=0.0).mag_ut)
    with pytest.raises(ecompass.InputError):
        failed.save(tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


def test_exports_of_a_refused_fit_are_refused_or_marked(tmp_path, capsys):
    path = tmp_path / "flat.csv"
    _flat().to_csv(path)
    for fmt, mark in (
        ("c", "/* NOT ACCEPTED"),
        ("fusion", "/* NOT ACCEPTED"),
        ("matlab", "% NOT ACCEPTED"),
        ("ardupilot", "# NOT ACCEPTED"),
    ):
        out = tmp_path / f"cal.{fmt}"
        assert (
            main(
                [
                    "calibrate",
                    "--no-aided",
                    "--model",
                    "4",
                    "--format",
                    fmt,
                    str(path),
                    "-o",
                    str(out),
                ]
            )
            == 1
        )
        assert not out.exists() and "--force" in capsys.readouterr().err
        assert (
            main(
                [
                    "calibrate",
                    "--no-aided",
                    "--model",
                    "4",
                    "--format",
                    fmt,
                    "--force",
                    str(path),
                    "-o",
                    str(out),
                ]
            )
            == 1
        )
        first = out.read_text().splitlines()[0]
        assert first.startswith(mark) and "insufficient_coverage" in first
    # an accepted fit's export carries no mark
    good = tmp_path / "good.csv"
    ecompass.simulate(
        "ned", n=300, seed=1, orientations="uniform", hard_iron_ut=(40, -25, 60), mag_noise_ut=0.3
    ).to_csv(good)
    assert main(["calibrate", "--format", "c", str(good)]) == 0
    assert "NOT ACCEPTED" not in capsys.readouterr().out


def test_reasons_come_with_advice_a_user_can_act_on(capsys, tmp_path):
    sim = _flat()
    cal = ecompass.calibrate(sim.mag_ut, model=4)
    assert cal.reasons[0] == "insufficient_coverage"
    assert cal.advice[0] == (
        f"coverage {cal.coverage_pct:.0f} %: turn the board through more "
        "orientations, including upside down"
    )
    assert _strict(cal.to_json())["advice"] == cal.advice
    path = tmp_path / "flat.csv"
    sim.to_csv(path)
    assert main(["calibrate", "--no-aided", str(path)]) == 1
    err = capsys.readouterr().err
    assert "closest to acceptance: model" in err and "including upside down" in err


# ---- partial coverage (section 4) ----


def test_partial_coverage_fit_beats_the_companion_normalisation():
    """60 deg caps, N = 300, 0.3 uT, |V| <= 500 uT: the companion software's
    normalisation of the same eigen-problem gives a median heading RMS of
    1.6 deg; the fit must be at least as good, also on the part
    of the sphere it never saw, and no worse on the full sphere."""
    import calib_peers as cp

    cap, full = [], []
    for trial in range(10):
        rng = np.random.default_rng(500 + trial)
        sc = cp.scenario("cap60", 300, rng, v_max_ut=500.0, noise_ut=0.3)
        cal = ecompass.calibrate(sc.mag_ut, model=10)
        cap.append(_h(sc.hard_iron_ut, sc.soft_iron, cal))
        sf = cp.scenario("full", 300, rng, v_max_ut=500.0, noise_ut=0.3)
        full.append(_h(sf.hard_iron_ut, sf.soft_iron, ecompass.calibrate(sf.mag_ut, model=10)))
    assert np.median(cap) <= 1.6
    assert np.median(full) <= 0.1  # docs/references.md: ~0.11 deg at N = 300


@pytest.mark.parametrize(
    "cov, cov_index, n, noise, vmax, trial",
    [
        ("cap60", 2, 300, 1.0, 50.0, 5),
        ("cap60", 2, 300, 1.0, 50.0, 8),
        ("cap60", 2, 300, 1.0, 500.0, 6),
        ("vehicle", 5, 100, 0.3, 500.0, 4),
        ("vehicle", 5, 1000, 1.0, 50.0, 4),
    ],
)
def test_low_coverage_aided_fits_that_would_be_false_accepts_are_refused(
    cov, cov_index, n, noise, vmax, trial
):
    """bench/bench_calibrate.py's cells where the aided fit's predicted sigma
    (0.70-0.98 deg) hid 2.2-3.6 deg of heading error: refused, or (should a
    future fit get them right) accepted only within 2 deg."""
    import calib_peers as cp

    ss = np.random.SeedSequence([2027, int(noise * 1000), n, cov_index, int(vmax), trial])
    rng, eval_seed = np.random.default_rng(ss.spawn(1)[0]), int(ss.generate_state(1)[0])
    sc = cp.scenario(cov, n, rng, v_max_ut=vmax, noise_ut=noise)
    cal = ecompass.calibrate(sc.mag_ut.astype(np.float32), accel=sc.accel_g, model=10)
    h = cp.heading_rms_deg(
        "ned",
        sc.hard_iron_ut,
        sc.soft_iron,
        cal.hard_iron_ut,
        cal.inv_soft_iron,
        np.random.default_rng(eval_seed),
    )
    assert not cal.accepted or h <= 2.0, (cal.heading_sigma_deg, h)
