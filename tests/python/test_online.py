"""The online calibration engine (C) through ecompass.OnlineCalibrator,
against the issue's requirements, with heading errors measured by the
independent helpers of calib_peers.py."""
import numpy as np
import pytest

import ecompass
from calib_peers import heading_rms_deg, random_distortion
from ecompass import InputError


def random_walk(n, rng, rate_hz=50.0, sigma_dps=150.0, tau_s=0.5):
    """Smooth random motion at rate_hz: each Euler angle's rate is an
    Ornstein-Uhlenbeck process (RMS sigma_dps, correlation time tau_s), the
    sweeps of a user turning a device over by hand. NED ranges: roll wraps,
    pitch reflects at +-90."""
    dt = 1.0 / rate_hz
    a = np.exp(-dt / tau_s)
    rates = np.zeros((n, 3))
    w = rng.normal(0, sigma_dps, 3)
    for k in range(n):
        w = a * w + np.sqrt(1 - a * a) * rng.normal(0, sigma_dps, 3)
        rates[k] = w
    ang = np.cumsum(rates * dt, axis=0) + [rng.uniform(-180, 180), rng.uniform(-60, 60),
                                           rng.uniform(0, 360)]
    roll, pitch, yaw = ang.T
    pitch = np.abs((pitch + 90) % 360 - 180) - 90  # reflect into [-90, 90]
    return (roll + 180) % 360 - 180, np.clip(pitch, -89.9, 89.9), yaw % 360


def stream(rng, n, v, w, noise=0.5):
    roll, pitch, yaw = random_walk(n, rng)
    return ecompass.simulate("ned", roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw,
                             hard_iron_ut=v, soft_iron=w, mag_noise_ut=noise,
                             seed=int(rng.integers(1 << 31))).mag_ut


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_good_motion_reaches_an_accurate_calibration(seed):
    rng = np.random.default_rng(seed)
    v, w = random_distortion(rng, 300.0)
    engine = ecompass.OnlineCalibrator(capacity=256)
    assert engine.update(stream(rng, 3000, v, w))
    cal = engine.result
    assert cal is not None and cal.accepted
    assert heading_rms_deg("ned", v, w, cal.hard_iron_ut, cal.inv_soft_iron, rng) <= 1.0


def test_flat_turns_never_reach_a_10_element_calibration():
    rng = np.random.default_rng(4)
    v, w = random_distortion(rng, 300.0)
    engine = ecompass.OnlineCalibrator(capacity=256)
    yaw = np.cumsum(rng.normal(0, 2.0, 6000)) % 360
    mag = ecompass.simulate("ned", roll_deg=np.zeros(6000), pitch_deg=np.zeros(6000),
                            yaw_deg=yaw, hard_iron_ut=v, soft_iron=w, mag_noise_ut=0.5,
                            seed=4).mag_ut
    engine.update(mag)
    assert engine.state["n_stored"] > 20
    assert engine.result is None or engine.result.model != 10


@pytest.mark.parametrize("seed", [5, 6])
def test_changed_environment_is_noticed_and_recalibrated(seed):
    rng = np.random.default_rng(seed)
    v1, w = random_distortion(rng, 300.0)
    v2 = v1 + rng.normal(0, 1, 3) / np.sqrt(3) * 80.0  # the device moved to another mount
    engine = ecompass.OnlineCalibrator(capacity=256)
    assert engine.update(stream(rng, 3000, v1, w))
    first = engine.result
    engine.update(stream(rng, 3000, v2, w))
    events = engine.events
    assert engine.state["n_resets"] >= 1
    accepted_after = np.flatnonzero(events == 1)
    assert accepted_after.size, "no new calibration within 3000 samples"
    cal = engine.result
    assert not np.allclose(cal.hard_iron_ut, first.hard_iron_ut)
    assert heading_rms_deg("ned", v2, w, cal.hard_iron_ut, cal.inv_soft_iron, rng) <= 1.0


def test_still_device_cannot_fill_the_buffer():
    sim = ecompass.simulate("ned", roll_deg=np.full(2000, 10.0), pitch_deg=np.full(2000, 5.0),
                            yaw_deg=np.full(2000, 40.0), hard_iron_ut=(100, 0, 0),
                            mag_noise_ut=0.5, seed=1)
    engine = ecompass.OnlineCalibrator(capacity=256)
    engine.update(sim.mag_ut)
    assert engine.state["n_stored"] <= 3 and engine.result is None


def test_persistence_round_trip_and_every_flipped_bit_is_refused():
    rng = np.random.default_rng(7)
    v, w = random_distortion(rng, 200.0)
    engine = ecompass.OnlineCalibrator()
    assert engine.update(stream(rng, 3000, v, w))
    blob = engine.to_bytes()
    assert len(blob) == 76 and blob[:4] == b"ECMC"
    fresh = ecompass.OnlineCalibrator()
    fresh.restore(blob)
    a, b = engine.result, fresh.result
    np.testing.assert_array_equal(a.hard_iron_ut, b.hard_iron_ut)
    np.testing.assert_array_equal(a.inv_soft_iron, b.inv_soft_iron)
    assert a.field_ut == b.field_ut and a.fit_error_pct == b.fit_error_pct and a.model == b.model
    assert fresh.to_bytes() == blob  # bit for bit
    other = ecompass.OnlineCalibrator()
    for bit in range(8 * len(blob)):
        bad = bytearray(blob)
        bad[bit // 8] ^= 1 << (bit % 8)
        with pytest.raises(InputError):
            other.restore(bytes(bad))
    assert other.result is None  # nothing was used
    with pytest.raises(InputError):
        other.restore(blob[:40])


def test_bad_config_and_input():
    with pytest.raises(InputError):
        ecompass.OnlineCalibrator(capacity=4)
    with pytest.raises(InputError):
        ecompass.OnlineCalibrator(slice_samples=0)
    engine = ecompass.OnlineCalibrator()
    with pytest.raises(InputError):
        engine.to_bytes()
    engine.update([[np.nan, 0, 0], [30, 0, 40]])
    assert engine.state["n_updates"] == 1  # the NaN sample was refused
    with pytest.raises(InputError):
        engine.update([[1, 2, 3]], t_s=[0.0, 1.0])


@pytest.mark.skipif(not __import__("os").environ.get("ECOMPASS_C_BUILD")
                    or not __import__("shutil").which("valgrind"),
                    reason="needs the CMake build (make test) and valgrind")
def test_no_call_exceeds_the_documented_instruction_bound():
    """callgrind, one dump per call of ec_online_update / ec_online_step on
    the firmware example's stream (bench/bench_online.py)."""
    import os
    import pathlib
    import subprocess
    import sys
    root = pathlib.Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root / "bench"))
    from bench_online import STEP_BOUND, UPDATE_BOUND, per_call
    exe = root / os.environ["ECOMPASS_C_BUILD"] / "bench" / "c" / "bench_online"
    costs = per_call(exe, 256, 24)
    assert len(costs["update"]) == len(costs["step"]) == 3000
    assert max(costs["update"]) <= UPDATE_BOUND
    assert max(costs["step"]) <= STEP_BOUND
    assert subprocess.run([str(exe)], capture_output=True).returncode == 0
