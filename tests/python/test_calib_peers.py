"""Self-test of the calibration peers and scenario helpers (calib_peers.py):
they must be right on easy data and able to fail, before they judge
``ecompass.calibrate``."""

import calib_peers as cp
import numpy as np
import pytest

# Fixed distortions: a moderate one, and one with |V| = 10 B.
CASES = [
    ((12.0, -30.0, 21.0), [[1.15, 0.06, -0.03], [0.06, 0.88, 0.08], [-0.03, 0.08, 1.02]]),
    ((320.0, -180.0, 310.0), [[0.8, -0.09, 0.05], [-0.09, 1.25, 0.02], [0.05, 0.02, 0.95]]),
]


def _data(v, w, n=400, seed=3, kind="full", noise=0.0):
    rng = np.random.default_rng(seed)
    roll, pitch, yaw = cp.orientations(kind, n, rng)
    import ecompass

    s = ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        seed=1,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=noise,
    )
    return s.mag_ut.astype(np.float64)


@pytest.mark.parametrize(
    "fit", [cp.textbook_ellipsoid_fit, cp.scipy_geometric_fit, cp.companion_fit10]
)
@pytest.mark.parametrize("v, w", CASES)
def test_peers_exact_on_noise_free_full_sphere(fit, v, w):
    v = np.array(v, np.float32).astype(np.float64)
    w = np.array(w, np.float32).astype(np.float64)
    mag = _data(v, w)
    v_est, winv, field = fit(mag)
    assert cp.hard_iron_error(v_est, v) < 1e-3
    assert cp.soft_iron_error(winv, w) < 1e-4
    assert abs(np.linalg.det(winv) - 1.0) < 1e-9
    np.testing.assert_allclose(winv, winv.T, atol=1e-12)
    # |W^-1 (Bp - V)| = B for every sample, and B = 50 det(W)^(1/3)
    np.testing.assert_allclose(np.linalg.norm((mag - v_est) @ winv.T, axis=1), field, rtol=1e-5)
    assert field == pytest.approx(50.0 * np.cbrt(np.linalg.det(w)), rel=1e-5)
    assert cp.heading_rms_deg("ned", v, w, v_est, winv, np.random.default_rng(9)) < 0.01


def test_geometric_fit_from_a_sphere_start():
    v, w = (np.array(c, np.float32).astype(np.float64) for c in CASES[1])
    mag = _data(v, w)
    v_est, winv, _ = cp.scipy_geometric_fit(mag, x0=cp.sphere_fit(mag))
    assert cp.hard_iron_error(v_est, v) < 1e-3
    assert cp.soft_iron_error(winv, w) < 1e-4


def test_magcal_adapter_mapping():
    """On a point set symmetric about V the data mean IS the centre, so the
    package's mean-centred fit is exact and any error is the adapter's."""
    pytest.importorskip("magcal")
    rng = np.random.default_rng(4)
    u = rng.standard_normal((300, 3))
    u = 47.0 * u / np.linalg.norm(u, axis=1, keepdims=True)
    w = np.array(CASES[0][1])
    v = np.array([40.0, -25.0, 90.0])
    mag = v + np.concatenate([u, -u]) @ w.T
    v_est, winv, field = cp.magcal_fit(mag)
    assert cp.hard_iron_error(v_est, v) < 1e-9
    assert cp.soft_iron_error(winv, w) < 1e-9
    assert field == pytest.approx(47.0 * np.cbrt(np.linalg.det(w)), rel=1e-9)


def test_heading_rms_can_fail():
    v, w = (np.array(c, np.float32).astype(np.float64) for c in CASES[0])
    rng = np.random.default_rng(2)
    winv = np.linalg.inv(w) / np.cbrt(np.linalg.det(np.linalg.inv(w)))
    assert cp.heading_rms_deg("ned", v, w, v, winv, rng) < 1e-3
    assert cp.heading_rms_deg("ned", v, w, v + [20.0, 0, 0], winv, rng) > 1.0
    # a rotational part in the estimate is a heading error, and the soft-iron
    # error sees it
    a = np.radians(5.0)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    assert cp.soft_iron_error(rz @ winv, w) > 0.08
    assert cp.heading_rms_deg("ned", v, w, v, rz @ winv, rng) > 1.0


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_heading_rms_exact_in_every_frame(frame):
    v, w = (np.array(c, np.float32).astype(np.float64) for c in CASES[1])
    winv = np.linalg.inv(w)
    assert cp.heading_rms_deg(frame, v, w, v, winv, np.random.default_rng(1)) < 1e-3


@pytest.mark.parametrize("kind", ["cap90", "cap60", "cap30"])
def test_caps_hold_field_directions_within_half_angle(kind):
    half = cp.CAP_HALF_ANGLE_DEG[kind]
    roll, pitch, yaw = cp.orientations(kind, 2000, np.random.default_rng(6))
    ang = cp.field_angle_deg("ned", roll, pitch, yaw)
    assert ang.max() <= half + 1e-3
    assert ang.max() > half - 3.0  # the cap is filled, not a smaller one
    # uniform over the cap: the area fraction below half/2 matches
    expected = (1 - np.cos(np.radians(half / 2))) / (1 - np.cos(np.radians(half)))
    assert abs(np.mean(ang <= half / 2) - expected) < 0.04


def test_full_flat_and_tilt_kinds():
    rng = np.random.default_rng(8)
    r, p, y = cp.orientations("full", 4000, rng)
    ang = cp.field_angle_deg("ned", r, p, y)
    assert abs(np.mean(ang <= 60) - 0.25) < 0.03  # Haar: field uniform on the sphere
    assert ang.max() > 170
    r, p, y = cp.orientations("flat", 500, rng)
    assert np.all(r == 0) and np.all(p == 0)
    assert y.min() >= 0 and y.max() < 360 and np.ptp(y) > 350
    r, p, y = cp.orientations("handheld", 2000, rng)
    t = cp.tilt_deg("ned", r, p, y)
    assert t.max() <= 75 + 1e-3 and t.max() > 72
    assert np.ptp(y) > 350
    r, p, y = cp.orientations("vehicle", 500, rng)
    t = cp.tilt_deg("ned", r, p, y)
    assert t.max() < 15 + 1e-3 and t.max() > 12
    with pytest.raises(ValueError):
        cp.orientations("sideways", 3, rng)


def test_random_distortion():
    rng = np.random.default_rng(5)
    for _ in range(50):
        v, w = cp.random_distortion(rng, 80.0)
        assert np.linalg.norm(v) <= 80.0 + 1e-4
        np.testing.assert_array_equal(w, w.T)
        assert np.linalg.eigvalsh(w)[0] > 0
        assert np.all(np.abs(np.diag(w) - 1) <= 0.3 + 1e-6)
        assert np.all(np.abs(w - np.diag(np.diag(w))) <= 0.1 + 1e-6)


def test_textbook_breaks_on_yaw_only_turn():
    """The peers are not oracles: a flat turn does not determine a 10-element
    fit (docs/references.md section 3)."""
    v, w = (np.array(c, np.float32).astype(np.float64) for c in CASES[0])
    mag = _data(v, w, n=300, kind="flat", noise=0.3)
    try:
        v_est, winv, _ = cp.textbook_ellipsoid_fit(mag)
    except ValueError:
        return
    assert cp.heading_rms_deg("ned", v, w, v_est, winv, np.random.default_rng(1)) > 5.0
