"""Physical and statistical properties of the simulation, with expectations
from first principles (reference.py) and SciPy's statistics."""

import numpy as np
import pytest
from reference import readings, rotation
from scipy import stats

import ecompass

FRAMES = ["ned", "android", "win8"]
#: accel . mag = SIGN * B sin(delta) with W = I, V = 0:
#: NED (0,0,1).(c,0,s); Android (0,0,1).(0,c,-s); Windows 8 (0,0,-1).(0,c,-s).
DOT_SIGN = {"ned": 1.0, "android": -1.0, "win8": 1.0}


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("mode", ["euler", "uniform"])
def test_readings_match_independent_composition(frame, mode):
    sim = ecompass.simulate(
        frame,
        n=20000,
        seed=11,
        orientations=mode,
        field_ut=48.0,
        inclination_deg=-35.0,
        hard_iron_ut=(100, -250, 40),
        soft_iron=[[1.2, 0.05, 0], [0.05, 0.8, 0.02], [0, 0.02, 1.0]],
    )
    accel, mag = readings(
        frame,
        sim.roll_deg,
        sim.pitch_deg,
        sim.yaw_deg,
        48.0,
        -35.0,
        [[1.2, 0.05, 0], [0.05, 0.8, 0.02], [0, 0.02, 1.0]],
        (100, -250, 40),
    )
    np.testing.assert_allclose(sim.accel_g, accel, rtol=0, atol=2e-6)
    np.testing.assert_allclose(sim.mag_ut, mag, rtol=0, atol=4e-6 * (48 * 1.25 + 250))


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("incl", [50.0, -60.0, 0.0, 90.0])
def test_norms_and_dip_invariant(frame, incl):
    sim = ecompass.simulate(
        frame, n=5000, seed=2, orientations="uniform", field_ut=52.5, inclination_deg=incl
    )
    a = sim.accel_g.astype(np.float64)
    m = sim.mag_ut.astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(m, axis=1), 52.5, atol=52.5 * 1e-6)
    dot = np.einsum("ij,ij->i", a, m)
    np.testing.assert_allclose(
        dot, DOT_SIGN[frame] * 52.5 * np.sin(np.radians(incl)), atol=52.5 * 2e-6
    )


@pytest.mark.parametrize("frame", FRAMES)
def test_rotation_is_proper_orthonormal(frame):
    sim = ecompass.simulate(frame, n=2000, seed=5, orientations="uniform")
    r = rotation(frame, sim.roll_deg, sim.pitch_deg, sim.yaw_deg)
    np.testing.assert_allclose(
        r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)


@pytest.mark.parametrize("frame", FRAMES)
def test_euler_mode_half_open_ranges_and_uniform_per_angle(frame):
    sim = ecompass.simulate(frame, n=200000, seed=3, orientations="euler")
    for name, (lo, hi) in ecompass.EULER_RANGES_DEG[frame].items():
        a = getattr(sim, f"{name}_deg").astype(np.float64)
        assert a.min() >= lo and a.max() < hi, name
        p = stats.kstest((a - lo) / (hi - lo), "uniform").pvalue
        assert p > 1e-4, (name, p)
    assert np.all((sim.heading_deg >= 0) & (sim.heading_deg < 360))


def _rotation_angle(frame, sim):
    r = rotation(frame, sim.roll_deg, sim.pitch_deg, sim.yaw_deg)
    cos_w = np.clip((np.trace(r, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return np.arccos(cos_w)


def _haar_angle_cdf(w):
    # Haar measure on SO(3): the rotation angle has density (1 - cos w) / pi.
    return (w - np.sin(w)) / np.pi


@pytest.mark.parametrize("frame", FRAMES)
def test_uniform_mode_is_haar(frame):
    sim = ecompass.simulate(frame, n=50000, seed=8, orientations="uniform")
    for name, (lo, hi) in ecompass.EULER_RANGES_DEG[frame].items():
        a = getattr(sim, f"{name}_deg")
        assert a.min() >= lo and a.max() < hi, name
    # Body-frame field direction uniform on the sphere: each coordinate of a
    # uniform unit vector is uniform on [-1, 1] (Archimedes).
    b = sim.mag_ut / np.linalg.norm(sim.mag_ut, axis=1, keepdims=True)
    for k in range(3):
        assert stats.kstest((b[:, k] + 1) / 2, "uniform").pvalue > 1e-4, k
    g = sim.accel_g.astype(np.float64)
    for k in range(3):
        assert stats.kstest((g[:, k] + 1) / 2, "uniform").pvalue > 1e-4, k
    assert stats.kstest(_rotation_angle(frame, sim), _haar_angle_cdf).pvalue > 1e-4


@pytest.mark.parametrize("frame", FRAMES)
def test_euler_mode_is_not_haar(frame):
    """The same Haar test rejects the note's per-angle sampling: it can fail."""
    sim = ecompass.simulate(frame, n=50000, seed=8, orientations="euler")
    assert stats.kstest(_rotation_angle(frame, sim), _haar_angle_cdf).pvalue < 1e-6


def test_noise_is_white_gaussian_and_added_before_quantisation():
    kw = dict(n=100000, seed=4, orientations="uniform", hard_iron_ut=(10, 20, 30))
    clean = ecompass.simulate("android", **kw)
    noisy = ecompass.simulate("android", accel_noise_g=0.02, mag_noise_ut=0.6, **kw)
    np.testing.assert_array_equal(clean.yaw_deg, noisy.yaw_deg)  # separate streams
    da = (noisy.accel_g.astype(np.float64) - clean.accel_g).ravel()
    dm = (noisy.mag_ut.astype(np.float64) - clean.mag_ut).ravel()
    assert stats.kstest(da / 0.02, "norm").pvalue > 1e-4
    assert stats.kstest(dm / 0.6, "norm").pvalue > 1e-4
    # The six channels are uncorrelated.
    corr = np.corrcoef(np.hstack([noisy.accel_g - clean.accel_g, noisy.mag_ut - clean.mag_ut]).T)
    assert np.max(np.abs(corr - np.eye(6))) < 0.02
    # Counts quantise the noisy value: the float32 product, rounded half-even.
    np.testing.assert_array_equal(noisy.mag_counts, np.rint(noisy.mag_ut * np.float32(10)))
    np.testing.assert_array_equal(noisy.accel_counts, np.rint(noisy.accel_g * np.float32(4096)))
