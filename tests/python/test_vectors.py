"""The shared golden vectors (independent float64 generator) through the
Python API: the same files the C tests read."""

import numpy as np
import pytest
from vectors import read, wrap_diff

import ecompass


def test_sim_vectors(vectors_dir):
    tol, rows = read(vectors_dir / "sim_vectors.txt")
    assert len(rows) >= 300
    n_flag_checked = 0
    for row in rows:
        frame, x = row[0], np.array(row[1:], dtype=np.float64)
        w = x[8:17].reshape(3, 3)
        sim = ecompass.simulate(
            frame,
            roll_deg=x[0],
            pitch_deg=x[1],
            yaw_deg=x[2],
            field_ut=x[3],
            inclination_deg=x[4],
            hard_iron_ut=x[5:8],
            soft_iron=w,
            counts_per_g=x[17],
            counts_per_ut=x[18],
        )
        mag_tol = tol["mag_rel"] * (x[3] * np.abs(w).sum(axis=1).max() + np.abs(x[5:8]).max())
        np.testing.assert_allclose(sim.accel_g[0], x[28:31], rtol=0, atol=tol["accel_g"])
        np.testing.assert_allclose(sim.mag_ut[0], x[31:34], rtol=0, atol=mag_tol)
        near_tie = x[42] != 0
        count_tol = tol["counts"] if near_tie else 0
        assert np.all(np.abs(sim.accel_counts[0] - x[34:37]) <= count_tol), row
        assert np.all(np.abs(sim.mag_counts[0] - x[37:40]) <= count_tol), row
        if not near_tie:
            assert bool(sim.saturated[0]) == bool(x[40]), row
            n_flag_checked += 1
        assert wrap_diff(sim.heading_deg[0], x[41]) <= tol["heading_deg"]
    assert n_flag_checked >= len(rows) // 2  # near ties are the exception


def _blocks(rows):
    blocks = {}
    for row in rows:
        key = (
            row[0],
            row[1],
            int(row[2]),
            float(row[14]),
            float(row[15]),
            tuple(float(v) for v in row[16:19]),
        )
        blocks.setdefault(key, []).append(np.array(row[3:14], dtype=np.float64))
    return blocks


def test_seeded_vectors(vectors_dir):
    """The generator, draw order and Haar mapping as specified in the docs."""
    tol, rows = read(vectors_dir / "seeded_vectors.txt")
    blocks = _blocks(rows)
    assert len(blocks) == 21
    for (frame, mode, seed, sa, sm, v), data in blocks.items():
        data = np.array(data)
        sim = ecompass.simulate(
            frame,
            n=len(data),
            seed=seed,
            orientations=mode,
            accel_noise_g=sa,
            mag_noise_ut=sm,
            hard_iron_ut=v,
        )
        assert np.all(data[:, 0] == np.arange(len(data)))
        for k, name in enumerate(["roll_deg", "pitch_deg", "yaw_deg"]):
            assert np.max(wrap_diff(getattr(sim, name), data[:, 1 + k])) <= tol["angle_deg"], (
                frame,
                mode,
                seed,
                name,
            )
        assert np.max(wrap_diff(sim.heading_deg, data[:, 4])) <= tol["heading_deg"]
        np.testing.assert_allclose(sim.accel_g, data[:, 5:8], rtol=0, atol=tol["accel_g"])
        np.testing.assert_allclose(sim.mag_ut, data[:, 8:11], rtol=0, atol=tol["mag_ut"])


@pytest.mark.parametrize("seed", [0, 1, 42, 2**64 - 1, 0x123456789ABCDEF0])
def test_first_uniforms_follow_the_raw_generator(vectors_dir, seed):
    """Euler-mode NED angles are lo + span * (u32 >> 8) / 2^24 of the raw
    orientation stream in rng_vectors.txt, three per sample."""
    _, rows = read(vectors_dir / "rng_vectors.txt")
    raw = [int(r[3]) for r in rows if int(r[0]) == seed and r[1] == "orient"]
    u = (np.array(raw[:18]) >> 8) / 2.0**24
    sim = ecompass.simulate("ned", n=6, seed=seed)
    expect = np.column_stack([-180 + 360 * u[0::3], -90 + 180 * u[1::3], 360 * u[2::3]])
    got = np.column_stack([sim.roll_deg, sim.pitch_deg, sim.yaw_deg])
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-4)
