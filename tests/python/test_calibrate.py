"""Magnetic calibration through the Python API: accuracy against the
simulation's truth and against independent peers (calib_peers.py), the
acceptance verdicts, the documented limits, and bad input."""

import json

import numpy as np
import pytest
from calib_peers import (
    companion_fit10,
    eigen_fit10,
    heading_rms_deg,
    random_distortion,
    scenario,
    scipy_geometric_fit,
    textbook_ellipsoid_fit,
)

import ecompass
from ecompass import InputError


def _normalised_inverse(w):
    wi = np.linalg.inv(w)
    return wi / np.cbrt(np.linalg.det(wi))


@pytest.mark.parametrize("model", [4, 7, 10])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_noise_free_recovery(model, seed):
    """300 Haar orientations, |V| up to 500 uT, W within +-30 % scale and 0.1
    off-diagonal (diagonal for 7, identity for 4): V to 0.01 uT, W^-1 to 1e-4."""
    rng = np.random.default_rng(seed)
    v, w = random_distortion(
        rng, 500.0, w_scale=0.0 if model == 4 else 0.3, w_offdiag=0.1 if model == 10 else 0.0
    )
    sim = ecompass.simulate(
        "ned", n=300, seed=seed, orientations="uniform", hard_iron_ut=v, soft_iron=w
    )
    cal = ecompass.calibrate(sim.mag_ut, model=model)
    assert cal.model == model and cal.accepted, cal.reasons
    assert np.abs(cal.hard_iron_ut - v).max() <= 0.01
    assert np.abs(cal.inv_soft_iron - _normalised_inverse(w)).max() <= 1e-4
    np.testing.assert_allclose(cal.field_ut, 50 * np.cbrt(np.linalg.det(w)), rtol=1e-5)


def test_reference_field_scales_w_inverse():
    sim = ecompass.simulate(
        "android",
        n=300,
        seed=4,
        orientations="uniform",
        hard_iron_ut=(20, 30, -40),
        soft_iron=np.diag([1.2, 0.9, 1.0]),
    )
    cal = ecompass.calibrate(sim.mag_ut, field_ut=47.0)
    np.testing.assert_allclose(np.linalg.norm(cal.apply(sim.mag_ut), axis=1), 47.0, rtol=2e-5)
    assert cal.field_ut == 47.0 and abs(cal.fitted_field_ut - 50 * np.cbrt(1.08)) < 1e-3


def test_noisy_heading_no_worse_than_textbook_or_scipy():
    """0.5 uT noise, full sphere: heading RMS on independent orientations,
    summed over trials (the refined fit and SciPy's are the same estimator,
    so allow 2 % for float32 and convergence tolerance)."""
    rng = np.random.default_rng(11)
    ours = textbook = geometric = 0.0
    for _ in range(8):
        sc = scenario("full", 300, rng, v_max_ut=500.0, noise_ut=0.5)
        cal = ecompass.calibrate(sc.mag_ut, model=10)
        eval_rng = np.random.default_rng(int(rng.integers(1 << 31)))
        kw = dict(frame="ned", V_true=sc.hard_iron_ut, W_true=sc.soft_iron)
        ours += (
            heading_rms_deg(
                V_est=cal.hard_iron_ut,
                Winv_est=cal.inv_soft_iron,
                rng=np.random.default_rng(eval_rng.integers(1 << 31)),
                **kw,
            )
            ** 2
        )
        v, wi, _ = textbook_ellipsoid_fit(sc.mag_ut)
        textbook += (
            heading_rms_deg(
                V_est=v, Winv_est=wi, rng=np.random.default_rng(eval_rng.integers(1 << 31)), **kw
            )
            ** 2
        )
        v, wi, _ = scipy_geometric_fit(sc.mag_ut)
        geometric += (
            heading_rms_deg(
                V_est=v, Winv_est=wi, rng=np.random.default_rng(eval_rng.integers(1 << 31)), **kw
            )
            ** 2
        )
    ours, textbook, geometric = (np.sqrt(x / 8) for x in (ours, textbook, geometric))
    assert ours <= 1.02 * min(textbook, geometric), (ours, textbook, geometric)


def test_cap60_no_worse_than_textbook_and_never_collapses():
    """Field directions within a 60 deg cap, 0.3 uT noise: heading RMS no
    worse than the textbook fit (a failed textbook fit counts as 90 deg),
    and never the geometric collapse (huge V, tiny W^-1)."""
    rng = np.random.default_rng(5)
    ours, textbook = [], []
    for _ in range(10):
        sc = scenario("cap60", 300, rng, v_max_ut=500.0, noise_ut=0.3)
        cal = ecompass.calibrate(sc.mag_ut, model=10)
        assert np.linalg.norm(cal.hard_iron_ut - sc.hard_iron_ut) < 0.5 * 50
        eig = np.linalg.eigvalsh(cal.inv_soft_iron)
        assert eig.min() > 0.3 and eig.max() < 3.0
        assert (
            not cal.accepted
            or heading_rms_deg(
                "ned",
                sc.hard_iron_ut,
                sc.soft_iron,
                cal.hard_iron_ut,
                cal.inv_soft_iron,
                np.random.default_rng(1),
            )
            <= 2.0
        )
        ours.append(
            heading_rms_deg(
                "ned",
                sc.hard_iron_ut,
                sc.soft_iron,
                cal.hard_iron_ut,
                cal.inv_soft_iron,
                np.random.default_rng(2),
            )
        )
        try:
            v, wi, _ = textbook_ellipsoid_fit(sc.mag_ut)
            textbook.append(
                heading_rms_deg(
                    "ned", sc.hard_iron_ut, sc.soft_iron, v, wi, np.random.default_rng(2)
                )
            )
        except ValueError:
            textbook.append(90.0)
    assert np.sqrt(np.mean(np.square(ours))) <= np.sqrt(np.mean(np.square(textbook)))


@pytest.mark.parametrize("kind", ["flat", "cap30"])
@pytest.mark.parametrize("model", ["auto", 4, 7, 10])
def test_flat_turn_and_30_degree_cap_are_not_accepted(kind, model):
    rng = np.random.default_rng(7)
    for _ in range(4):
        sc = scenario(kind, 300, rng, v_max_ut=200.0, noise_ut=0.3)
        cal = ecompass.calibrate(sc.mag_ut, model=model)
        assert not cal.accepted
        assert cal.reasons


def test_rotational_soft_iron_is_unobservable():
    """W = R_z(5 deg) S: the fit recovers S's symmetric inverse and a heading
    error of about the rotation angle remains (the documented limit)."""
    a = np.radians(5.0)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    s_mat = np.diag([1.1, 0.95, 1.0])
    w = rz @ s_mat
    sim = ecompass.simulate(
        "ned", n=300, seed=3, orientations="uniform", hard_iron_ut=(30, 0, 0), soft_iron=w
    )
    cal = ecompass.calibrate(sim.mag_ut, model=10)
    assert cal.accepted  # it looks perfect ...
    assert cal.fit_error_pct < 0.01
    flat = ecompass.simulate(
        "ned",
        roll_deg=np.zeros(360),
        pitch_deg=np.zeros(360),
        yaw_deg=np.arange(360.0),
        hard_iron_ut=(30, 0, 0),
        soft_iron=w,
    )
    att = ecompass.attitude("ned", flat.accel_g, flat.mag_ut, calibration=cal)
    err = (att.heading_deg - flat.heading_deg + 180) % 360 - 180
    assert abs(np.sqrt(np.mean(err**2)) - 5.0) < 0.5  # ... and leaves the rotation


def test_nan_rows_dropped_saturated_rows_dropped_and_counted():
    sim = ecompass.simulate("ned", n=320, seed=2, orientations="uniform", hard_iron_ut=(10, 20, 30))
    mag = sim.mag_ut.astype(np.float64)
    mag[:5, 1] = np.nan
    sat = np.zeros(320, bool)
    sat[5:10] = True
    cal = ecompass.calibrate(mag, saturated=sat)
    assert cal.n_dropped == 10 and cal.n_samples == 310 and cal.accepted
    sat[:40] = True  # 12.5 % saturated: suspect data
    cal = ecompass.calibrate(mag, saturated=sat)
    assert "saturated_samples" in cal.reasons and not cal.accepted


def test_auto_prefers_the_highest_model_that_passes():
    sim = ecompass.simulate(
        "ned",
        n=300,
        seed=8,
        orientations="uniform",
        hard_iron_ut=(50, -60, 70),
        soft_iron=[[1.2, 0.08, 0], [0.08, 0.9, 0], [0, 0, 1]],
    )
    assert ecompass.calibrate(sim.mag_ut).model == 10
    few = ecompass.calibrate(sim.mag_ut[:25])  # 10 needs 30 samples, 7 needs 70 % coverage
    assert few.model in (10, 7, 4) and not few.accepted


def test_json_round_trip_and_heading_uses_it(tmp_path):
    sim = ecompass.simulate(
        "win8",
        n=300,
        seed=1,
        orientations="uniform",
        hard_iron_ut=(5, 6, 7),
        soft_iron=np.diag([1.1, 1.0, 0.9]),
    )
    cal = ecompass.calibrate(sim.mag_ut)
    path = tmp_path / "cal.json"
    cal.save(path)
    data = json.loads(path.read_text())
    for key in (
        "model",
        "hard_iron_ut",
        "inv_soft_iron",
        "field_ut",
        "fit_error_pct",
        "coverage_pct",
        "n_samples",
        "n_dropped",
        "accepted",
        "reasons",
    ):
        assert key in data
    loaded = ecompass.load_calibration(path)
    np.testing.assert_array_equal(loaded.inv_soft_iron, cal.inv_soft_iron)
    att = ecompass.attitude("win8", sim.accel_g, sim.mag_ut, calibration=path)
    err = (att.heading_deg - sim.heading_deg + 180) % 360 - 180
    assert np.abs(err).max() < 0.01


def test_json_of_a_hand_built_result_names_missing_dip_figures_null():
    # a result built by hand with a dip spread but not the other aided
    # figures: its JSON is written, the figures not given are null
    from ecompass.magcal import CalibrationResult

    res = CalibrationResult(
        hard_iron_ut=np.zeros(3), inv_soft_iron=np.eye(3), accepted=True, dip_std_deg=0.25
    )
    data = json.loads(res.to_json())
    assert data["dip_std_deg"] == 0.25
    assert data["dip_deg"] is None
    assert data["raw_dip_std_deg"] is None
    assert data["n_static"] is None


def _raw(seed=3):
    sim = ecompass.simulate(
        "ned",
        n=300,
        seed=seed,
        orientations="uniform",
        hard_iron_ut=(120, -40, 75),
        soft_iron=[[1.1, 0.05, 0.02], [0.05, 0.9, 0.0], [0.02, 0.0, 1.05]],
    )
    return sim.mag_ut.astype(np.float64), ecompass.calibrate(sim.mag_ut)


def test_export_fusion_formula():
    raw, cal = _raw()
    text = ecompass.export(cal, "fusion")
    nums = [float(x.rstrip("f")) for x in text.split("{")[1].split("}")[0].split(",")]
    s = np.array(nums).reshape(3, 3)
    h = np.array([float(x.rstrip("f")) for x in text.split("{")[2].split("}")[0].split(",")])
    np.testing.assert_allclose((raw - h) @ s.T, cal.apply(raw), atol=1e-4)  # S (m - h)


def test_export_matlab_formula():
    raw, cal = _raw()
    text = ecompass.export(cal, "matlab")
    a_txt = text.split("A = [")[1].split("]")[0]
    a = np.array([[float(x) for x in row.split()] for row in a_txt.split(";")])
    b = np.array([float(x) for x in text.split("b = [")[1].split("]")[0].split()])
    np.testing.assert_allclose((raw - b) @ a, cal.apply(raw), atol=1e-4)  # (D - b) A


def test_export_ardupilot_formula():
    raw, cal = _raw()
    params = dict(
        line.split()
        for line in ecompass.export(cal, "ardupilot").splitlines()
        if line and not line.startswith("#")
    )
    p = {k: float(v) for k, v in params.items()}
    ofs = np.array([p["COMPASS_OFS_X"], p["COMPASS_OFS_Y"], p["COMPASS_OFS_Z"]])
    s = np.array(
        [
            [p["COMPASS_DIA_X"], p["COMPASS_ODI_X"], p["COMPASS_ODI_Y"]],
            [p["COMPASS_ODI_X"], p["COMPASS_DIA_Y"], p["COMPASS_ODI_Z"]],
            [p["COMPASS_ODI_Y"], p["COMPASS_ODI_Z"], p["COMPASS_DIA_Z"]],
        ]
    )
    mgauss = raw * 10.0  # 1 uT = 10 mGauss; offsets are added before S
    np.testing.assert_allclose((mgauss + ofs) @ s.T / 10.0, cal.apply(raw), atol=1e-3)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(mag_ut=np.zeros((10, 2))), "shape"),
        (dict(mag_ut=np.full((10, 3), np.nan)), "no usable rows"),
        (dict(mag_ut=np.ones((8, 3)), model=10), "needs 10"),
        (dict(mag_ut=np.ones((3, 3))), "needs 4"),
        (dict(mag_ut=np.ones((30, 3)), model=5), "model"),
        (dict(mag_ut=np.ones((30, 3)), model="nine"), "model"),
        (dict(mag_ut=np.ones((30, 3)), field_ut=-1), "field_ut"),
        (dict(mag_ut=np.ones((30, 3)), field_ut="x"), "field_ut"),
        (dict(mag_ut=np.ones((30, 3)), saturated=np.zeros(3, bool)), "saturated"),
    ],
)
def test_bad_input(kwargs, fragment):
    with pytest.raises(InputError) as info:
        ecompass.calibrate(**kwargs)
    assert fragment in str(info.value)


def test_degenerate_data_is_a_failed_fit_not_a_number():
    line = np.column_stack([np.arange(40.0), 2 * np.arange(40.0), np.full(40, 5.0)])
    cal = ecompass.calibrate(line, model=10)
    assert not cal.accepted and cal.reasons == ["fit_failed"]


# ---- partial coverage: the 10-element fit against other normalisations ----


def _normalisations(b):
    """The companion software's (centre on the first sample, 1 / 50 uT,
    monomials 2xy 2xz 2yz) and the mean-centred ones at 1, 0.5, 0.25 and 0.1
    of the RMS radius."""
    centre = b.mean(axis=0)
    rms = np.sqrt(((b - centre) ** 2).sum(axis=1).mean())
    yield lambda: companion_fit10(b)
    for k in (1.0, 0.5, 0.25, 0.1):
        yield lambda k=k: eigen_fit10(b, centre, k * rms)


@pytest.mark.parametrize(
    "kind, n, noise",
    [
        (
            "cap60",
            50,
            0.3,
        ),  # the N = 50 cap: 3.04 deg, the best of them (0.25 of the RMS radius)
        ("vehicle", 300, 1.0),  # 14.8 deg before, now 10.5, the best (0.1 of the RMS radius)
        # the geometric refinement ran on these 70-76 % coverage sets and cost
        # them ~2x (0.50 deg against the companion's 0.33); it now stands only
        # where it shows a collapse (EC_MAGCAL_REFINE_MIN_COVERAGE_10_PCT)
        ("handheld", 1000, 1.0),
    ],
)
def test_ten_element_fit_as_good_as_the_best_normalisation(kind, n, noise):
    """Partial coverage, |V| <= 500 uT, 40 seeds: the median heading RMS of
    the 10-element fit is within 5 % of the best of the normalisations of the
    same eigen-problem, computed independently in float64
    (calib_peers.eigen_fit10). A fit at one scale alone, without the choice
    between two by the geometric residual, fails the vehicle cell (14.8
    against 10.5 deg)."""
    ours, peers = [], []
    for trial in range(40):
        rng = np.random.default_rng(900 + trial)
        sc = scenario(kind, n, rng, v_max_ut=500.0, noise_ut=noise)
        seed = int(rng.integers(0, 2**63))

        def h(v, winv, sc=sc, seed=seed):
            return heading_rms_deg(
                "ned", sc.hard_iron_ut, sc.soft_iron, v, winv, np.random.default_rng(seed)
            )

        cal = ecompass.calibrate(sc.mag_ut.astype(np.float32), model=10)
        ours.append(h(cal.hard_iron_ut, cal.inv_soft_iron))
        row = []
        for fit in _normalisations(sc.mag_ut):
            try:
                row.append(h(*fit()[:2]))
            except (ValueError, np.linalg.LinAlgError):
                row.append(np.nan)
        peers.append(row)
    best = np.nanmin(np.nanmedian(np.array(peers), axis=0))
    assert np.median(ours) <= 1.05 * best, (np.median(ours), np.nanmedian(np.array(peers), axis=0))


# ---- a forced lower model is checked against the 10-element fit ----


def _forced_trials(kind, trials, seed0, **w):
    """Seeded sets of N = 1000, noise U(0.3, 1) uT, |V| <= 500 uT, W from
    random_distortion(**w), with the seed of the independent heading check."""
    for trial in range(trials):
        rng = np.random.default_rng([seed0, trial])
        sc = scenario(kind, 1000, rng, v_max_ut=500.0, noise_ut=float(rng.uniform(0.3, 1.0)), **w)
        yield trial, sc, int(rng.integers(0, 2**63))


def _heading(sc, cal, seed):
    return heading_rms_deg(
        "ned",
        sc.hard_iron_ut,
        sc.soft_iron,
        cal.hard_iron_ut,
        cal.inv_soft_iron,
        np.random.default_rng(seed),
    )


@pytest.mark.parametrize("aided", [False, True])
@pytest.mark.parametrize("model", [4, 7])
def test_forced_lower_model_never_a_false_accept_on_handheld(model, aided):
    """Hand-held sets (tilt <= 75 deg: 70-76 % coverage, which the 4- and
    7-element coverage bound admits) with off-diagonals up to 0.05: before,
    the aided path skipped the 10-element comparison when the model was
    forced, and the ratio test alone (1.5 x + 0.3) let 1.5-2 % of model
    error through beside 1-2 % of noise. On these 40 seeds 4 / 7 had 1 / 7
    (magnetometer only) and 6 / 23 (aided) accepts with a heading RMS above
    2 deg on independent orientations; now none."""
    false_accepts = []
    for trial, sc, seed in _forced_trials("handheld", 40, 1313, w_scale=0.1, w_offdiag=0.05):
        cal = ecompass.calibrate(
            sc.mag_ut.astype(np.float32), model=model, accel=sc.accel_g if aided else None
        )
        assert cal.model == model  # the forced model's numbers, accepted or not
        if cal.accepted and _heading(sc, cal, seed) > 2.0:
            false_accepts.append(trial)
        if "model_too_simple" in cal.reasons:  # the model the data ask for, shown beside
            assert sorted(c["model"] for c in cal.candidates) == [model, 10]
    assert false_accepts == []


@pytest.mark.parametrize("aided", [False, True])
@pytest.mark.parametrize("kind", ["handheld", "full"])
@pytest.mark.parametrize("model", [4, 7])
def test_forced_right_lower_model_is_not_too_simple(model, kind, aided):
    """The counter-check: W = I for 4, a diagonal W (+-30 %) for 7. The
    10-element comparison never refuses the model the data were made with,
    and every such fit that is good (heading RMS <= 1 deg) and covers the
    model's 70 % is accepted (400 seeds per cell measured: at most 3 of 400
    hand-held ones refused, all for coverage under 70 %, before and after)."""
    for trial, sc, seed in _forced_trials(
        kind, 25, 1414, w_scale=0.0 if model == 4 else 0.3, w_offdiag=0.0
    ):
        cal = ecompass.calibrate(
            sc.mag_ut.astype(np.float32), model=model, accel=sc.accel_g if aided else None
        )
        assert "model_too_simple" not in cal.reasons, (trial, cal.fit_error_pct)
        if _heading(sc, cal, seed) <= 1.0 and cal.coverage_pct >= 70.0:
            assert cal.accepted, (trial, cal.reasons)
