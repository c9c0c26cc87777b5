"""Forced 4- and 7-element models: accepts, false accepts and refusals of
good fits, magnetometer-only and accelerometer-aided, in one run.

A forced lower model (``ecompass.calibrate(..., model=4 / 7)``, ``ecompass
calibrate --model 4 / 7``) is refused as ``model_too_simple`` when the
10-element fit of the same samples shows its model error
(ec_magcal_check_model). Each cell: seeded sets of N samples, noise
U(0.3, 1) uT per set, |V| uniform in [0, 500] uT, and W:

- ``mild``: diagonal 1 +- 0.1, off-diagonals +- 0.05 (the hard case: the
  model error is about the size of the noise);
- ``wide``: diagonal 1 +- 0.3, off-diagonals +- 0.1 (bench_calibrate.py's W);
- ``right``: the forced model's own W (I for 4, diagonal 1 +- 0.3 for 7).

Orientations: ``handheld`` (tilt <= 75 deg, any yaw: 70-76 % coverage),
``box55`` (roll and pitch uniform in +-55 deg, yaw free: 60-67 %),
``full`` (Haar) and ``cap60``. Heading RMS on 1000 independent Haar
orientations (tests/python/calib_peers.py); a false accept is an accepted
fit above 2 deg, a good fit one at or under 1 deg.

usage: python bench/bench_forced_model.py [--trials 400] [--n 1000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
import calib_peers as cp  # noqa: E402
from common import machine  # noqa: E402

import ecompass  # noqa: E402

KINDS = ("handheld", "box55", "full", "cap60")
W_KINDS = {"mild": (0.1, 0.05), "wide": (0.3, 0.1)}


def orientations(kind: str, n: int, rng):
    if kind == "box55":
        r, p = rng.uniform(-55.0, 55.0, n), rng.uniform(-55.0, 55.0, n)
        y = rng.uniform(0.0, 360.0, n)
        return [a.astype(np.float32).astype(np.float64) for a in (r, p, y)]
    return cp.orientations(kind, n, rng)


def one_set(kind, w_kind, model, n, rng):
    """(V, W, simulation) of one seeded set."""
    if w_kind == "right":
        v, w = cp.random_distortion(rng, 500.0, 0.0 if model == 4 else 0.3, 0.0)
    else:
        v, w = cp.random_distortion(rng, 500.0, *W_KINDS[w_kind])
    noise = float(rng.uniform(0.3, 1.0))
    roll, pitch, yaw = orientations(kind, n, rng)
    sim = ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        seed=int(rng.integers(0, 2**63)),
        field_ut=50.0,
        inclination_deg=50.0,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=noise,
        accel_noise_g=0.005,
    )
    return v, w, sim


def cell(kind, w_kind, model, n, trials, seed):
    """Counts per path: accepted, false accepts, good, good refused, and
    how many refusals named model_too_simple."""
    out = {p: [0, 0, 0, 0, 0] for p in ("mag", "aided")}
    for t in range(trials):
        rng = np.random.default_rng(
            [seed, KINDS.index(kind), model, n, t, ("mild", "wide", "right").index(w_kind)]
        )
        v, w, sim = one_set(kind, w_kind, model, n, rng)
        eval_seed = int(rng.integers(0, 2**63))
        for path in out:
            cal = ecompass.calibrate(
                sim.mag_ut, model=model, accel=sim.accel_g if path == "aided" else None
            )
            h = (
                cp.heading_rms_deg(
                    "ned",
                    v,
                    w,
                    cal.hard_iron_ut,
                    cal.inv_soft_iron,
                    np.random.default_rng(eval_seed),
                )
                if cal.usable
                else 180.0
            )
            c = out[path]
            c[0] += cal.accepted
            c[1] += cal.accepted and h > 2.0
            c[2] += h <= 1.0
            c[3] += h <= 1.0 and not cal.accepted
            c[4] += "model_too_simple" in cal.reasons
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=400, help="seeded sets per cell (default 400)")
    ap.add_argument("--n", type=int, default=1000, help="samples per set (default 1000)")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(
        f"N = {args.n}, {args.trials} sets per cell, seed {args.seed}; FA = accepted with "
        "heading RMS > 2 deg, good = heading RMS <= 1 deg, too simple = refusals naming "
        "model_too_simple"
    )
    cols = "accepted  FA good refused too-simple"
    print(
        f"{'orientations':12s} {'W':5s} model | {'magnetometer only':^{len(cols)}s} | "
        f"{'aided':^{len(cols)}s}"
    )
    print(f"{'':12s} {'':5s}       | {cols} | {cols}")
    t0 = time.perf_counter()
    for kind in KINDS:
        for w_kind in ("mild", "wide", "right"):
            for model in (4, 7):
                res = cell(kind, w_kind, model, args.n, args.trials, args.seed)
                print(
                    f"{kind:12s} {w_kind:5s} {model:5d} | "
                    + " | ".join(
                        f"{c[0]:8d} {c[1]:3d} {c[2]:4d} {c[3]:7d} {c[4]:10d}" for c in res.values()
                    ),
                    flush=True,
                )
    print(f"\n{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
