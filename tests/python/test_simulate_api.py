"""The Python API: shapes, dtypes, reproducibility, and bad input."""

import numpy as np
import pytest

import ecompass
from ecompass import InputError


def test_shapes_dtypes_and_schema():
    sim = ecompass.simulate("ned", n=7, seed=1)
    assert len(sim) == 7
    assert sim.roll_deg.shape == sim.heading_deg.shape == sim.saturated.shape == (7,)
    assert sim.accel_g.shape == sim.mag_ut.shape == (7, 3)
    assert sim.accel_g.dtype == np.float32 and sim.accel_counts.dtype == np.int16
    assert sim.saturated.dtype == bool
    assert tuple(sim.columns()) == ecompass.SIM_COLUMNS


def test_same_seed_same_output_and_none_records_its_seed():
    a = ecompass.simulate("win8", n=1000, seed=123, orientations="uniform", mag_noise_ut=0.2)
    b = ecompass.simulate("win8", n=1000, seed=123, orientations="uniform", mag_noise_ut=0.2)
    np.testing.assert_array_equal(a.mag_ut, b.mag_ut)
    c = ecompass.simulate("win8", n=1000, seed=124, orientations="uniform")
    assert not np.array_equal(a.yaw_deg, c.yaw_deg)
    d = ecompass.simulate("win8", n=10)
    assert isinstance(d.seed, int)
    e = ecompass.simulate("win8", n=10, seed=d.seed)
    np.testing.assert_array_equal(d.mag_counts, e.mag_counts)


def test_progress_chunks_give_the_same_result():
    calls = []
    kw = dict(n=600000, seed=9, orientations="uniform", accel_noise_g=0.01)
    a = ecompass.simulate("android", **kw)
    b = ecompass.simulate("android", progress=lambda done, total: calls.append((done, total)), **kw)
    assert len(calls) >= 3 and calls[-1] == (600000, 600000)
    np.testing.assert_array_equal(a.accel_g, b.accel_g)
    np.testing.assert_array_equal(a.pitch_deg, b.pitch_deg)


def test_given_angles_are_echoed_and_scalar_gives_one_row():
    sim = ecompass.simulate("ned", roll_deg=[10, 200], pitch_deg=[-5, 0], yaw_deg=[-30, 725])
    np.testing.assert_array_equal(sim.yaw_deg, np.float32([-30, 725]))
    np.testing.assert_array_equal(sim.heading_deg, np.float32([330, 5]))
    one = ecompass.simulate("win8", roll_deg=0, pitch_deg=0, yaw_deg=90)
    assert len(one) == 1 and one.heading_deg[0] == 270.0
    np.testing.assert_array_equal(one.accel_g[0], [0, 0, -1])


def test_saturation_is_flagged_not_wrapped():
    sim = ecompass.simulate(
        "ned", roll_deg=[0, 0], pitch_deg=[0, 0], yaw_deg=[0, 0], hard_iron_ut=(4000, -4000, 0)
    )
    assert sim.saturated.all()
    assert (sim.mag_counts[:, 0] == 32767).all() and (sim.mag_counts[:, 1] == -32768).all()
    ok = ecompass.simulate("ned", n=100, seed=1)
    assert not ok.saturated.any()


def test_empty_batch():
    sim = ecompass.simulate("ned", n=0, seed=1)
    assert len(sim) == 0 and sim.mag_ut.shape == (0, 3)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(frame="enu", n=1), "unknown frame"),
        (dict(frame="ned", n=1, orientations="haar"), "unknown mode"),
        (dict(frame="ned"), "give n"),
        (dict(frame="ned", n=-1), "n:"),
        (dict(frame="ned", n=2.5), "n:"),
        (dict(frame="ned", n=1, seed=-1), "seed"),
        (dict(frame="ned", n=1, seed=2**64), "seed"),
        (dict(frame="ned", n=1, seed=1.5), "seed"),
        (dict(frame="ned", n=1, roll_deg=1, pitch_deg=1, yaw_deg=1), "not both"),
        (dict(frame="ned", roll_deg=1, pitch_deg=1), "together"),
        (dict(frame="ned", roll_deg=[1, 2], pitch_deg=[1], yaw_deg=[1, 2]), "differ in length"),
        (dict(frame="ned", roll_deg=np.nan, pitch_deg=0, yaw_deg=0), "roll_deg[0]"),
        (dict(frame="ned", roll_deg=0, pitch_deg=np.inf, yaw_deg=0), "pitch_deg[0]"),
        (dict(frame="ned", roll_deg=0, pitch_deg=0, yaw_deg=[[1]]), "1-D"),
        (dict(frame="ned", roll_deg=0, pitch_deg=0, yaw_deg="north"), "yaw_deg"),
        (dict(frame="ned", n=1, field_ut=0), "field_ut"),
        (dict(frame="ned", n=1, field_ut=np.nan), "field_ut"),
        (dict(frame="ned", n=1, field_ut="x"), "field_ut"),
        (dict(frame="ned", n=1, inclination_deg=90.5), "inclination_deg"),
        (dict(frame="ned", n=1, hard_iron_ut=(1, 2)), "hard_iron_ut"),
        (dict(frame="ned", n=1, hard_iron_ut=(1, 2, np.inf)), "hard_iron_ut"),
        (dict(frame="ned", n=1, soft_iron=np.zeros((3, 3))), "soft_iron"),
        (dict(frame="ned", n=1, soft_iron=[[1, 0, 0], [2, 0, 0], [0, 0, 1]]), "soft_iron"),
        (dict(frame="ned", n=1, soft_iron=np.eye(2)), "soft_iron"),
        (dict(frame="ned", n=1, counts_per_g=0), "counts_per_g"),
        (dict(frame="ned", n=1, counts_per_ut=-10), "counts_per_ut"),
        (dict(frame="ned", n=1, accel_noise_g=-1), "noise"),
        (dict(frame="ned", n=1, mag_noise_ut=np.inf), "noise"),
        (dict(frame="ned", n=1, field_ut=1e40), "field_ut"),
    ],
)
def test_bad_input_names_the_argument(kwargs, fragment):
    frame = kwargs.pop("frame")
    with pytest.raises(InputError, match=None) as info:
        ecompass.simulate(frame, **kwargs)
    assert fragment in str(info.value)
