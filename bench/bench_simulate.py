"""Simulation throughput: ecompass (Python API and C batch loop) against a
NumPy+SciPy baseline, in one run, on the same machine.

The baseline is what a Python user would write without ecompass:
``scipy.spatial.transform.Rotation.random`` for Haar orientations, then the
matrix products of eq. 10-25 and the int16 quantisation with saturation. It
computes no Euler angles or headings (ours does), which favours it.

usage: python bench/bench_simulate.py [--n 1000000] [--repeats 5] [--c-bench PATH]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best_of, machine  # noqa: E402

import ecompass  # noqa: E402

W = np.array([[1.1, 0.05, 0.0], [0.05, 0.9, 0.0], [0.0, 0.0, 1.0]])
V = np.array([20.0, -10.0, 30.0])


def baseline(n: int, rng: np.random.Generator, noise: bool):
    """NED readings with SciPy: R_active = Rotation.random; R = R_active^T."""
    r = Rotation.random(n, random_state=rng).as_matrix().transpose(0, 2, 1)
    d = np.radians(50.0)
    b_r = 50.0 * np.array([np.cos(d), 0.0, np.sin(d)])
    accel = r[:, :, 2].copy()  # R (0, 0, 1)
    mag = (r @ b_r) @ W.T + V  # W R B_r + V
    if noise:
        accel += rng.normal(0.0, 0.01, accel.shape)
        mag += rng.normal(0.0, 0.5, mag.shape)
    counts = []
    for x, scale in ((accel, 4096.0), (mag, 10.0)):
        q = np.rint(x * scale)
        counts.append(np.clip(q, -32768, 32767).astype(np.int16))
    saturated = (np.abs(accel * 4096) > 32767).any(axis=1) | (np.abs(mag * 10) > 32767).any(axis=1)
    return accel, mag, counts, saturated


def ours(n: int, mode: str, noise: bool):
    return ecompass.simulate(
        "ned",
        n=n,
        seed=1,
        orientations=mode,
        hard_iron_ut=V,
        soft_iron=W,
        accel_noise_g=0.01 if noise else 0.0,
        mag_noise_ut=0.5 if noise else 0.0,
    )


def c_rates(exe: str, n: int, repeats: int) -> dict:
    out = subprocess.run(
        [exe, str(n), str(repeats)], check=True, capture_output=True, text=True
    ).stdout
    rates = {}
    for line in out.splitlines():
        frame, mode, noise, rate = line.split()
        rates[(frame, mode, noise == "noise")] = float(rate)
    return rates


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--c-bench", default="build/host/bench/c/bench_sim", help="the CMake-built bench_sim binary"
    )
    args = ap.parse_args()
    n = args.n
    print(f"machine: {machine()}")
    print(f"simulate {n} NED samples with counts, best of {args.repeats}\n")
    c = c_rates(args.c_bench, n, args.repeats) if Path(args.c_bench).exists() else {}
    rows = []
    worst_ratio = float("inf")
    for noise in (False, True):
        rng = np.random.default_rng(1)
        t_base = best_of(lambda rng=rng, noise=noise: baseline(n, rng, noise), args.repeats)
        base_rate = n / t_base
        label = "noise" if noise else "clean"
        rows.append((f"NumPy+SciPy baseline (Haar), {label}", base_rate, 1.0))
        for mode in ("uniform", "euler"):
            rate = n / best_of(lambda mode=mode, noise=noise: ours(n, mode, noise), args.repeats)
            rows.append((f"ecompass Python API, {mode}, {label}", rate, rate / base_rate))
            if mode == "uniform":
                worst_ratio = min(worst_ratio, rate / base_rate)
            if c:
                crate = c[("ned", mode, noise)]
                rows.append((f"ecompass C batch loop, {mode}, {label}", crate, crate / base_rate))
    print(f"{'implementation':<44} {'samples/s':>12} {'ns/sample':>10} {'vs baseline':>12}")
    for name, rate, ratio in rows:
        print(f"{name:<44} {rate:>12.3e} {1e9 / rate:>10.1f} {ratio:>11.2f}x")
    print(
        f"\nPython API (Haar, like the baseline) vs baseline, worst case: {worst_ratio:.2f}x "
        f"(target >= 5x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
