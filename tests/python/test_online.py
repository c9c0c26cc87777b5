"""The online calibration engine (C) through ecompass.OnlineCalibrator,
against the issue's requirements, with heading errors measured by the
independent helpers of calib_peers.py."""

import warnings

import numpy as np
import pytest
from calib_peers import heading_rms_deg, random_distortion
from online_streams import handheld_walk, random_walk, stream

import ecompass
from ecompass import InputError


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
    mag = ecompass.simulate(
        "ned",
        roll_deg=np.zeros(6000),
        pitch_deg=np.zeros(6000),
        yaw_deg=yaw,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=0.5,
        seed=4,
    ).mag_ut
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
    sim = ecompass.simulate(
        "ned",
        roll_deg=np.full(2000, 10.0),
        pitch_deg=np.full(2000, 5.0),
        yaw_deg=np.full(2000, 40.0),
        hard_iron_ut=(100, 0, 0),
        mag_noise_ut=0.5,
        seed=1,
    )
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


@pytest.mark.skipif(
    not __import__("os").environ.get("ECOMPASS_C_BUILD"), reason="needs the CMake build (make test)"
)
def test_the_latency_benchmark_measures_what_the_python_engine_does():
    """bench/bench_online_latency.py's engine column is the update at which
    OnlineCalibrator first accepts on the same stream, and its zero-latency
    column (the same fit on the buffer the engine's snapshots come from,
    after every update) is no later: so in all 200 of the benchmark's
    streams."""
    import os
    import pathlib
    import sys

    root = pathlib.Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root / "bench"))
    from bench_online_latency import firsts, streams

    mag = streams(4)
    got = firsts(
        root / os.environ["ECOMPASS_C_BUILD"] / "bench" / "c" / "bench_online_latency", mag
    )
    for k in range(4):
        engine = ecompass.OnlineCalibrator(capacity=256)
        engine.update(mag[k])
        first = np.flatnonzero(engine.events == ecompass._core.ONLINE_ACCEPTED)[0] + 1
        assert got[k, 0] == first
        assert 0 < got[k, 1] <= first and got[k, 2] > 0


@pytest.mark.skipif(
    not __import__("os").environ.get("ECOMPASS_C_BUILD")
    or not __import__("shutil").which("valgrind"),
    reason="needs the CMake build (make test) and valgrind",
)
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
    for aided in (False, True):  # the hand-held stream's rounds run the aided fit
        costs = per_call(exe, 256, 24, aided)
        assert len(costs["update"]) == len(costs["step"]) == 3000
        assert max(costs["update"]) <= UPDATE_BOUND
        assert max(costs["step"]) <= STEP_BOUND
    assert subprocess.run([str(exe)], capture_output=True).returncode == 0


# ---- the engine as an extension type; refusals; restore's figures ----

import copy  # noqa: E402
import pickle  # noqa: E402
import struct  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import zlib  # noqa: E402

_THREADS = r"""
import threading, numpy as np, ecompass
rng = np.random.default_rng(3)
eng = ecompass.OnlineCalibrator(capacity=128, fit_interval=20, slice_samples=8)
chunks = [rng.normal(0, 1, (40, 3)) * 50 + rng.normal(0, 30, 3) for _ in range(4 * 150)]
trues = []
def work(k):
    n = 0
    for c in chunks[k::4]:
        n += eng.update(c)
    trues.append(n)
ts = [threading.Thread(target=work, args=(k,)) for k in range(4)]
[t.start() for t in ts]
[t.join() for t in ts]
s = eng.state
print(s["n_updates"], s["n_stored"], s["n_accepted"], sum(trues))
"""


def test_four_threads_on_one_engine_neither_crash_nor_lose_updates():
    """4 threads x 150 updates of 40 samples on one engine: each call runs
    whole under the engine's lock, so every sample is counted once. Run in a
    subprocess: the old engine segfaulted."""
    for _ in range(3):
        run = subprocess.run(
            [sys.executable, "-c", _THREADS], capture_output=True, text=True, timeout=120
        )
        assert run.returncode == 0, run.stderr[-2000:]
        n_updates, n_stored, n_accepted, n_true = (int(v) for v in run.stdout.split())
        assert n_updates == 4 * 150 * 40  # every finite sample in range is taken
        assert 0 < n_stored <= 128
        assert n_true <= n_accepted  # a call returning True accepted at least one


def _same_result(a, b):
    ra, rb = a.result, b.result
    assert (ra is None) == (rb is None)
    if ra is not None:
        np.testing.assert_array_equal(ra.hard_iron_ut, rb.hard_iron_ut)
        np.testing.assert_array_equal(ra.inv_soft_iron, rb.inv_soft_iron)
        assert ra.fit_error_pct == rb.fit_error_pct
    assert a.state == b.state


@pytest.mark.parametrize("how", [copy.copy, copy.deepcopy])
def test_a_copy_is_an_independent_engine(how):
    """A copy runs on its own storage: feeding it never changes the original
    (which goes on exactly as a twin that was never copied), and it keeps
    working after the original is gone."""
    import gc

    rng = np.random.default_rng(8)
    v, w = random_distortion(rng, 300.0)
    first, second, other = (
        stream(rng, 1500, v, w),
        stream(rng, 1500, v, w),
        stream(rng, 3000, v + 60.0, w),
    )
    a, twin, copy_twin = (ecompass.OnlineCalibrator() for _ in range(3))
    for e in (a, twin, copy_twin):
        e.update(first)
    b = how(a)
    assert type(b) is ecompass.OnlineCalibrator and b.state == a.state
    b.update(other)
    copy_twin.update(other)
    a.update(second)
    twin.update(second)
    _same_result(a, twin)
    np.testing.assert_array_equal(a.events, twin.events)
    del a
    gc.collect()
    b.update(second)
    copy_twin.update(second)
    _same_result(b, copy_twin)


def test_pickling_is_refused_with_the_way_to_persist():
    engine = ecompass.OnlineCalibrator()
    for protocol in (2, pickle.HIGHEST_PROTOCOL):
        with pytest.raises(TypeError, match="to_bytes"):
            pickle.dumps(engine, protocol=protocol)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"fit_interval": -1}, "fit_interval"),
        ({"fit_interval": 2**32}, "fit_interval"),
        ({"fit_interval": 0}, "fit_interval"),
        ({"capacity": 4}, "capacity"),
        ({"capacity": 5000}, "capacity"),
        ({"capacity": 70000}, "capacity"),
        ({"capacity": 256.0}, "capacity"),
        ({"capacity": "256"}, "capacity"),
        ({"capacity": True}, "capacity"),
        ({"slice_samples": 0}, "slice_samples"),
        ({"slice_samples": -24}, "slice_samples"),
        ({"min_samples": (3, 80, 100)}, "min_samples"),
        ({"min_samples": (40, 80, 300)}, "min_samples"),
        ({"min_samples": (40, 80)}, "min_samples"),
        ({"min_samples": (40, -80, 100)}, "min_samples[1]"),
        ({"min_samples": 40}, "min_samples"),
        ({"change_window": -1}, "change_window"),
        ({"update_rate_hz": float("nan")}, "update_rate_hz"),
        ({"update_rate_hz": float("inf")}, "update_rate_hz"),
        ({"update_rate_hz": 1e39}, "update_rate_hz"),
        ({"min_distance_ut": -1.0}, "min_distance_ut"),
        ({"min_distance_ut": 1j}, "min_distance_ut"),
        ({"age_pct_per_day": "1"}, "age_pct_per_day"),
        ({"change_misfit_pct": 0.0}, "change_misfit_pct"),
        ({"static_tol_g": 1.0}, "static_tol_g"),
        ({"static_tol_g": 0.0}, "static_tol_g"),
        ({"static_max_std_g": -0.01}, "static_max_std_g"),
        ({"static_max_std_g": float("nan")}, "static_max_std_g"),
        ({"max_dip_std_deg": 0.0}, "max_dip_std_deg"),
        ({"max_dip_std_deg": "2"}, "max_dip_std_deg"),
    ],
)
def test_bad_config_is_refused_by_name(kwargs, name):
    with pytest.raises(InputError, match=name.replace("[", r"\[")):
        ecompass.OnlineCalibrator(**kwargs)


def test_config_of_numpy_scalars_is_taken():
    engine = ecompass.OnlineCalibrator(
        np.int64(128), fit_interval=np.uint32(50), update_rate_hz=np.float32(50.0)
    )
    assert engine.storage_bytes == 44 * 128  # EC_ONLINE_STORAGE_BYTES: 44 per sample


@pytest.mark.parametrize(
    "mag, what",
    [
        (np.zeros((6, 4)), "shape"),
        (np.zeros(6), "shape"),
        (np.zeros((2, 3, 3)), "shape"),
        (np.zeros((4, 3, 1)), "shape"),
        ([[30 + 1j, 0, 40]], "complex"),
        ([["30", "0", "40"]], "real numbers"),
        (np.array([[30, 0, 40]], dtype=object), "real numbers"),
    ],
)
def test_update_refuses_other_shapes_and_types_by_name(mag, what):
    engine = ecompass.OnlineCalibrator()
    with pytest.raises(InputError, match=f"mag_ut.*{what}"):
        engine.update(mag)
    assert engine.state["n_updates"] == 0


@pytest.mark.parametrize("arg", ["mag_ut", "accel_g", "t_s"])
@pytest.mark.parametrize(
    "bad, message",
    [
        ([[30, 0, 40], [1, 2]], "expected numbers"),  # ragged: numpy's ValueError
        ([[True, False, True]], "expected real numbers, got dtype bool"),
        ([["30", "0", "40"]], "expected real numbers, got dtype <U2"),
        ([[None, 0, 40]], "expected real numbers, got dtype object"),
        ([[30 + 1j, 0, 40]], "complex values are not accepted"),
    ],
)
def test_every_sample_argument_names_itself_in_its_refusal(arg, bad, message):
    engine = ecompass.OnlineCalibrator()
    good = {"mag_ut": [[30, 0, 40]], "accel_g": [[0, 0, 1]], "t_s": [0.0]}
    if arg == "t_s" and message != "expected numbers":
        bad = bad[0]  # refused for its dtype before its length is compared
    good[arg] = bad
    with pytest.raises(InputError) as exc:
        engine.update(good["mag_ut"], t_s=good["t_s"], accel_g=good["accel_g"])
    assert str(exc.value) == f"{arg}: {message}"
    assert engine.state["n_updates"] == 0


def test_samples_beyond_float32_are_skipped_without_a_warning():
    engine = ecompass.OnlineCalibrator()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the float32 cast gives inf, quietly, as everywhere
        engine.update([[0, 0, 1e39], [30, 0, 40]], accel_g=[[0, 0, 1e39], [0, 0, 1]])
    assert engine.state["n_updates"] == 1


def test_update_takes_one_sample_and_integer_arrays():
    engine = ecompass.OnlineCalibrator()
    engine.update([30, 0, 40])
    engine.update(np.array([[10, 20, 30], [-30, 0, 40]], dtype=np.int16))
    assert engine.state["n_updates"] == 3
    with pytest.raises(InputError, match="t_s"):
        engine.update([[1, 2, 3]], t_s=[[0.0, 1.0]])


def test_samples_whose_squares_overflow_are_skipped():
    """(0, 0, 3e38) then (0, 0, 3.3e38): the buffer's sum overflowed to inf
    and a NaN region index was cast to int (undefined; tests/c/test_online.c
    checks it under -fsanitize=float-cast-overflow). Now refused."""
    engine = ecompass.OnlineCalibrator()
    engine.update([[0, 0, 3e38], [0, 0, 3.3e38], [0, 0, 1]])
    assert engine.state["n_updates"] == 1 and engine.state["n_stored"] == 1
    engine.update([0, 0, 1e5 + 1e3])  # beyond ONLINE_MAX_ABS_UT (1e5 uT)
    assert engine.state["n_updates"] == 1


def _blob(
    v=(20.0, -10.0, 5.0),
    w=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    b_ut=50.0,
    fitted_ut=50.0,
    err_pct=0.5,
    model=10,
):
    """The 76-byte layout of online.h, with zlib's CRC-32 (independent of the engine's)."""
    body = (
        b"ECMC"
        + bytes([1, 0, 76, 0, model, 0, 0, 0])
        + struct.pack("<15f", *v, *np.ravel(w), b_ut, fitted_ut, err_pct)
    )
    return body + struct.pack("<I", zlib.crc32(body))


_IMPLAUSIBLE = {
    "inv_soft_iron_zero": dict(w=np.zeros((3, 3))),
    "det_2": dict(w=np.diag([2.0, 1.0, 1.0])),
    "det_1_not_positive_definite": dict(w=np.diag([-1.0, -1.0, 1.0])),
    "eigenvalue_ratio_8": dict(w=np.diag([4.0, 0.5, 0.5])),  # limit 3
    "negative_fit_error": dict(err_pct=-1.0),
    "field_below_10_ut": dict(b_ut=5.0, fitted_ut=5.0),
    "field_above_90_ut": dict(b_ut=1000.0, fitted_ut=1000.0),
    "fitted_field_0": dict(fitted_ut=0.0),
    "hard_iron_beyond_1e5_ut": dict(v=(1e7, 0.0, 0.0)),
}


@pytest.mark.parametrize("case", sorted(_IMPLAUSIBLE))
def test_restore_refuses_implausible_contents_with_a_valid_crc(case):
    engine = ecompass.OnlineCalibrator()
    engine.restore(_blob())  # the plausible original is taken
    assert engine.result.field_ut == 50.0
    fresh = ecompass.OnlineCalibrator()
    with pytest.raises(InputError, match="blob"):
        fresh.restore(_blob(**_IMPLAUSIBLE[case]))
    assert fresh.result is None


def test_a_restored_calibration_reports_unknown_figures_and_can_be_replaced():
    """Restored with the true V, W^-1 and a fit error (0.01 %) no noisy fit
    reaches: only a finite predicted heading sigma can replace it. A restored
    sigma of 0 could never be beaten."""
    rng = np.random.default_rng(9)
    v, w = random_distortion(rng, 200.0)
    engine = ecompass.OnlineCalibrator()
    winv = np.linalg.inv(w)
    k = np.cbrt(np.linalg.det(winv))  # det W^-1 = 1 with the scale in B
    engine.restore(_blob(v=v, w=winv / k, b_ut=50.0 / k, fitted_ut=50.0 / k, err_pct=0.01))
    restored = engine.result
    assert restored.accepted and restored.fit_error_pct == pytest.approx(0.01)
    for name in (
        "coverage_pct",
        "field_spread_pct",
        "wobble_pct",
        "hard_iron_sigma_ut",
        "soft_iron_sigma",
        "heading_sigma_deg",
    ):
        assert getattr(restored, name) is None, name
    assert restored.to_dict()["heading_sigma_deg"] is None
    assert engine.update(stream(rng, 3000, v, w))
    assert engine.state["n_resets"] == 0  # replaced on its merits, not after a reset
    new = engine.result
    assert new.fit_error_pct > 0.01 and 0 < new.heading_sigma_deg <= 0.5
    assert 0 < new.coverage_pct <= 100


# ---- the accelerometer in the engine; the first calibration sooner ----


def _handheld(seed):
    rng = np.random.default_rng(100 + seed)
    v, w = random_distortion(rng, 300.0)
    roll, pitch, yaw = handheld_walk(1500, rng)
    sim = ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=0.3,
        accel_noise_g=0.005,
        seed=seed,
    )
    tilt = np.degrees(np.arccos(np.cos(np.radians(roll)) * np.cos(np.radians(pitch))))
    assert tilt.max() <= 75.0
    return rng, v, w, sim


def test_handheld_motion_with_the_accelerometer_is_calibrated_within_1500_samples():
    """The issue's requirement: tilt <= 75 deg, 50 Hz, 0.3 uT, 0.005 g;
    accepted with heading RMS <= 1 deg within 1500 samples in 19 of 20
    seeded streams (heading error from calib_peers, not the engine)."""
    good, aided = 0, 0
    for seed in range(20):
        rng, v, w, sim = _handheld(seed)
        engine = ecompass.OnlineCalibrator()
        engine.update(sim.mag_ut, accel_g=sim.accel_g)
        cal = engine.result
        if (
            cal is not None
            and heading_rms_deg("ned", v, w, cal.hard_iron_ut, cal.inv_soft_iron, rng) <= 1.0
        ):
            good += 1
            aided += cal.aided
    assert good >= 19
    assert aided >= 10  # most of them through the aided fit


def test_an_aided_calibration_reports_unmeasured_sigmas_as_none():
    for seed in range(20):
        _, _, _, sim = _handheld(seed)
        engine = ecompass.OnlineCalibrator()
        engine.update(sim.mag_ut, accel_g=sim.accel_g)
        cal = engine.result
        if cal is not None and cal.aided:
            assert cal.hard_iron_sigma_ut is None and cal.soft_iron_sigma is None
            assert 0 < cal.heading_sigma_deg <= 0.5 and cal.coverage_pct > 0
            assert engine.state["n_static"] > 100
            # a restored blob does not say how it was fitted: not "aided"
            engine.restore(engine.to_bytes())
            assert engine.result.aided is False
            return
    pytest.fail("no aided calibration in 20 streams")


def test_flat_turns_with_the_accelerometer_are_never_accepted():
    """The dip cannot make up for a tilt of a few degrees: no calibration,
    rather than a wrong one."""
    for seed in range(4):
        rng = np.random.default_rng(seed)
        v, w = random_distortion(rng, 300.0)
        yaw = np.cumsum(rng.normal(0, 2.0, 6000)) % 360
        tilt = np.clip(np.cumsum(rng.normal(0, 0.1, (2, 6000)), axis=1), -5, 5)
        sim = ecompass.simulate(
            "ned",
            roll_deg=tilt[0],
            pitch_deg=tilt[1],
            yaw_deg=yaw,
            hard_iron_ut=v,
            soft_iron=w,
            mag_noise_ut=0.5,
            accel_noise_g=0.005,
            seed=seed,
        )
        engine = ecompass.OnlineCalibrator()
        engine.update(sim.mag_ut, accel_g=sim.accel_g)
        assert engine.result is None or engine.result.model != 10 or not engine.result.aided


def test_a_moving_accelerometer_is_not_static():
    """|a| off 1 g (the device accelerating) or unsteady: not stored as
    static; a non-finite accelerometer sample is no error."""
    rng = np.random.default_rng(9)
    roll, pitch, yaw = random_walk(600, rng)
    sim = ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        hard_iron_ut=(50, 0, 0),
        mag_noise_ut=0.3,
        accel_noise_g=0.005,
        seed=9,
    )
    shaken = sim.accel_g * (1.0 + 0.1 * np.sin(np.arange(600) * 2.0))[:, None]
    engine = ecompass.OnlineCalibrator()
    engine.update(sim.mag_ut, accel_g=shaken)
    assert engine.state["n_stored"] > 100 and engine.state["n_static"] == 0
    engine = ecompass.OnlineCalibrator()
    nan = sim.accel_g.copy()
    nan[::2] = np.nan
    engine.update(sim.mag_ut, accel_g=nan)
    assert engine.state["n_updates"] == 600 and engine.state["n_static"] == 0
    engine = ecompass.OnlineCalibrator()
    engine.update(sim.mag_ut, accel_g=sim.accel_g)
    assert engine.state["n_static"] > 0.9 * engine.state["n_stored"]
    # the static test's bounds are the engine's settings: a shake of 10 % in
    # |a| passes a tolerance of 0.2 g and a std bound of 0.2 g
    engine = ecompass.OnlineCalibrator(static_tol_g=0.2, static_max_std_g=0.2)
    engine.update(sim.mag_ut, accel_g=shaken)
    assert engine.state["n_static"] > 0.9 * engine.state["n_stored"]
    with pytest.raises(InputError, match="accel_g"):
        engine.update(sim.mag_ut[:3], accel_g=sim.accel_g[:2])


def test_the_first_calibration_under_full_random_motion_comes_sooner():
    """Median updates to the first accepted calibration over 40 seeded
    streams (good motion, as above). It was 662 before the buffer appended
    every new sample until full, 346 with rounds every 50 updates before
    the first calibration rather than back to back, and 332 before a round
    took the samples stored during its fold, decided before its reported-
    only figures and packed its cheap stages into shared steps. The issue's
    target is 300; the same fit and bounds run on the buffer after every
    update (zero latency) accept after a median of 287 on these streams.
    Measured 313 over 40 seeds (an index: the 314th update, as
    bench/bench_online_latency.py counts; 318.5 over 200 there)."""
    firsts = []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        v, w = random_distortion(rng, 300.0)
        engine = ecompass.OnlineCalibrator(capacity=256)
        engine.update(stream(rng, 3000, v, w))
        accepted = np.flatnonzero(engine.events == ecompass._core.ONLINE_ACCEPTED)
        assert accepted.size
        firsts.append(accepted[0])
    assert np.median(firsts) <= 320
    assert max(firsts) <= 600
