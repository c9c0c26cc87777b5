"""One aided verdict: the same samples into the offline calibration's aided
path and into the online engine give the same acceptance and the same
reasons (both call the core's ec_aided_reasons).

The samples: separate poses (each static, no order in time) whose field
lies within a 60 deg cap, so that the 10-element magnetometer-only fit is
refused on coverage and the engine's round runs the aided fit, on every
sample (a buffer larger than the set, a duplicate distance far below the
noise, the first round only once all are stored). The engine's static
test needs 5 accelerometer samples, so its first 4 are not static: 196 of
200 against the offline 200."""

import numpy as np
import pytest

import ecompass
from ecompass import _core

N = 200


def _cap_log(pool_seed, seed, n_poses, hold, noise_g):
    """n_poses poses with the body field within 60 deg of +z, each held for
    hold samples: (mag_ut, accel_g) as float32."""
    pool = ecompass.simulate("ned", n=20000, seed=pool_seed, orientations="uniform", field_ut=1.0)
    keep = np.flatnonzero(pool.mag_ut[:, 2] >= 0.5)[:n_poses]
    assert keep.size == n_poses
    keep = np.repeat(keep, hold)
    sim = ecompass.simulate(
        "ned",
        roll_deg=pool.roll_deg[keep],
        pitch_deg=pool.pitch_deg[keep],
        yaw_deg=pool.yaw_deg[keep],
        hard_iron_ut=(150, -60, 20),
        soft_iron=[[1.1, 0.05, 0], [0.05, 0.95, 0], [0, 0, 1.0]],
        mag_noise_ut=0.2,
        accel_noise_g=noise_g,
        seed=seed,
    )
    return sim.mag_ut.astype(np.float32), sim.accel_g.astype(np.float32)


def _cap_poses(seed, tilt_deg):
    """N separate poses; the accelerometer turned tilt_deg about x against
    the magnetometer (a misaligned mount)."""
    mag, acc = _cap_log(seed, seed + 1, N, 1, 0.002)
    t = np.radians(tilt_deg)
    q = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    return mag, (acc.astype(np.float64) @ q.T).astype(np.float32)


def _online_verdict(mag, acc):
    """The engine's decision on its first round (all N samples stored):
    (accepted, reasons, aided, n_stored)."""
    engine = ecompass.OnlineCalibrator(capacity=256, min_samples=(N, N, N), min_distance_ut=1e-3)
    engine.update(mag, accel_g=acc)
    for _ in range(5000):  # repeats of the last sample: duplicates, one step each
        engine.update(mag[-1], accel_g=acc[-1])
        event = int(engine.events[0])
        if event in (_core.ONLINE_ACCEPTED, _core.ONLINE_REJECTED):
            st = engine.state
            return (
                event == _core.ONLINE_ACCEPTED,
                st["last_reasons"],
                st["last_aided"],
                st["n_stored"],
            )
    pytest.fail("the engine decided nothing")


@pytest.mark.parametrize("tilt_deg, accepted", [(0.0, True), (8.0, False)])
@pytest.mark.parametrize("seed", [0, 1])
def test_offline_and_online_aided_verdicts_agree(seed, tilt_deg, accepted):
    mag, acc = _cap_poses(seed, tilt_deg)
    offline = ecompass.calibrate(mag, accel=acc, model=10)
    assert offline.n_static == N and offline.coverage_pct < 40.0  # aided, coverage freed
    on_accepted, on_reasons, on_aided, n_stored = _online_verdict(mag, acc)
    assert n_stored == N and on_aided
    assert offline.accepted is accepted and on_accepted is accepted
    assert on_reasons == offline.reasons
    if not accepted:  # 8 deg of misalignment: the dip spreads beyond its bound
        assert "dip_spread_too_high" in offline.reasons
        assert offline.dip_std_deg > offline.dip_bound_deg == 2.0


HOLD_POSES, HOLD_SAMPLES = 160, 25


def _held_cap_poses(noise_g):
    """An ordered log: HOLD_POSES poses held still for HOLD_SAMPLES samples
    each, accelerometer noise noise_g per axis."""
    return _cap_log(3, 4, HOLD_POSES, HOLD_SAMPLES, noise_g)


def _hold_noise_g(acc):
    """The noise of |a| within the holds (numpy, float64): the figure the
    engine's static windows estimate."""
    m = np.linalg.norm(acc.astype(np.float64).reshape(HOLD_POSES, HOLD_SAMPLES, 3), axis=2)
    return float(np.sqrt(m.var(axis=1, ddof=1).mean()))


def test_online_engine_measures_the_accelerometer_noise():
    """Within 5 % of the noise in the data, at a noise the static test
    (std of |a| at most 0.015 g) does not truncate."""
    mag, acc = _held_cap_poses(0.008)
    engine = ecompass.OnlineCalibrator(capacity=4096, min_samples=(4096,) * 3)
    engine.update(mag[:10])
    assert engine.state["accel_noise_g"] == 0.0  # no accelerometer yet
    engine.update(mag, accel_g=acc)
    assert engine.state["accel_noise_g"] == pytest.approx(_hold_noise_g(acc), rel=0.05)


def test_online_dip_bound_widens_with_the_measured_noise():
    """A noisy accelerometer (0.012 g) spreads the dip of a correct
    calibration beyond a 0.5 deg bound; the engine widens the bound to
    dip_noise_factor (3) x the measured noise, as the offline verdict
    does, and accepts."""
    mag, acc = _held_cap_poses(0.012)
    n = len(mag)
    offline = ecompass.calibrate(mag, accel=acc, model=10)
    assert offline.accepted
    widened_deg = 3.0 * np.degrees(_hold_noise_g(acc))
    assert 0.5 < offline.dip_std_deg < 0.8 * widened_deg
    engine = ecompass.OnlineCalibrator(
        capacity=4096, min_samples=(n, n, n), min_distance_ut=1e-3, max_dip_std_deg=0.5
    )
    engine.update(mag, accel_g=acc)
    for k in range(20000):  # the last hold again: duplicates, one step each
        i = n - HOLD_SAMPLES + k % HOLD_SAMPLES
        engine.update(mag[i], accel_g=acc[i])
        if int(engine.events[0]) in (_core.ONLINE_ACCEPTED, _core.ONLINE_REJECTED):
            break
    st = engine.state
    assert st["n_stored"] == n and st["last_aided"]
    assert int(engine.events[0]) == _core.ONLINE_ACCEPTED, st["last_reasons"]
    assert st["last_reasons"] == []


def test_aided_reason_names_come_from_the_core():
    assert _core.aided_reason_str(_core.EC_AIDED_DIP_SPREAD_TOO_HIGH) == "dip_spread_too_high"
    assert _core.aided_reason_str(_core.EC_AIDED_DIP_SPREAD_INCREASED) == "dip_spread_increased"
    assert _core.aided_reason_str(_core.EC_MAGCAL_UNCERTAIN) == "uncertain"
