"""The resend rule's measure, ec_magcal_direction_change_deg: the largest
angle between the calibrated directions of two calibrations over the same
samples, against NumPy in float64."""

import dataclasses

import numpy as np
import pytest

import ecompass
from ecompass import _core
from ecompass.live_calibrate import RESEND_DEG, direction_change_deg


def _numpy_change_deg(a, b, mag):
    u = (mag - np.asarray(a.hard_iron_ut)) @ np.asarray(a.inv_soft_iron).T
    v = (mag - np.asarray(b.hard_iron_ut)) @ np.asarray(b.inv_soft_iron).T
    cross = np.linalg.norm(np.cross(u, v), axis=1)
    return float(np.degrees(np.arctan2(cross, np.sum(u * v, axis=1))).max())


@pytest.fixture(scope="module")
def fitted():
    sim = ecompass.simulate(
        "ned", n=300, seed=5, orientations="uniform", hard_iron_ut=(20, 5, -3), mag_noise_ut=0.2
    )
    mag = sim.mag_ut.astype(np.float32).astype(np.float64)
    return mag, ecompass.calibrate(mag)


@pytest.mark.parametrize("shift_ut", [0.0, 0.02, 0.3, 3.0])
def test_the_change_of_a_moved_hard_iron_is_numpys(fitted, shift_ut):
    mag, cal = fitted
    moved = dataclasses.replace(cal, hard_iron_ut=np.asarray(cal.hard_iron_ut) + [shift_ut, 0, 0])
    want = _numpy_change_deg(cal, moved, mag)
    assert direction_change_deg(cal, moved, mag) == pytest.approx(want, abs=2e-4)


def test_a_changed_soft_iron_is_measured_too(fitted):
    mag, cal = fitted
    wi = np.asarray(cal.inv_soft_iron) @ np.array([[1.0, 0.01, 0], [0.01, 1.0, 0], [0, 0, 1.0]])
    other = dataclasses.replace(cal, inv_soft_iron=wi)
    want = _numpy_change_deg(cal, other, mag)
    assert want > RESEND_DEG  # a 1 % shear moves directions by ~0.6 deg
    assert direction_change_deg(cal, other, mag) == pytest.approx(want, abs=2e-4)


def test_samples_without_a_direction_are_skipped(fitted):
    mag, cal = fitted
    at_v = np.vstack([np.asarray(cal.hard_iron_ut), [np.nan, 0, 0], mag[:5]])
    moved = dataclasses.replace(cal, hard_iron_ut=np.asarray(cal.hard_iron_ut) + [0.3, 0, 0])
    want = _numpy_change_deg(cal, moved, mag[:5])
    assert direction_change_deg(cal, moved, at_v) == pytest.approx(want, abs=2e-4)
    # none left: no direction to compare, inf (resend)
    assert direction_change_deg(cal, moved, at_v[:2]) == float("inf")
    st, _ = _core.direction_change_deg(
        np.zeros((0, 3), np.float32),
        {"hard_iron_ut": (0, 0, 0), "inv_soft_iron": (1, 0, 0, 0, 1, 0, 0, 0, 1)},
        {"hard_iron_ut": (0, 0, 0), "inv_soft_iron": (1, 0, 0, 0, 1, 0, 0, 0, 1)},
    )
    assert st == _core.EC_ERR_ARGUMENT


def test_the_resend_bound_is_the_cores():
    assert RESEND_DEG == 0.25 == _core.EC_MAGCAL_RESEND_MIN_CHANGE_DEG
