"""Updates to the online engine's first accepted calibration under full
random motion, beside the engine with no latency at all and the companion
software's own starting point.

The streams are the online tests' good motion (tests/python/online_streams.py:
each Euler rate an Ornstein-Uhlenbeck process of 150 deg/s RMS, 0.5 s
correlation, 50 Hz; |V| <= 300 uT, symmetric W, 0.5 uT noise), seeded
0..S-1 exactly as test_the_first_calibration_under_full_random_motion_comes_sooner
builds them. bench/c/bench_online_latency runs on each:
  engine  the default engine, one ec_online_step per update;
  oracle  the engine's 10-element fit and acceptance bounds on its buffer
          after every update (zero latency: what the buffer allows);
  fill    the update at which the same buffer first holds 250 samples, when
          the companion software's first 10-element fit could start.

usage: python bench/bench_online_latency.py [--build build/host] [--streams 200]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
from calib_peers import random_distortion  # noqa: E402
from common import machine  # noqa: E402
from online_streams import stream  # noqa: E402

SAMPLES = 3000
COLUMNS = ("engine", "oracle", "fill")


def streams(count: int) -> np.ndarray:
    """(count, SAMPLES, 3) float32, seed by seed as the test makes them."""
    out = np.empty((count, SAMPLES, 3), np.float32)
    for seed in range(count):
        rng = np.random.default_rng(seed)
        v, w = random_distortion(rng, 300.0)
        out[seed] = stream(rng, SAMPLES, v, w)
    return out


def firsts(exe: Path, mag: np.ndarray) -> np.ndarray:
    """(streams, 3) update counts of COLUMNS; 0 where never within SAMPLES."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "streams.f32"
        np.ascontiguousarray(mag, "<f4").tofile(path)
        run = subprocess.run(
            [str(exe), str(path), str(mag.shape[0]), str(mag.shape[1])],
            capture_output=True,
            text=True,
            check=True,
        )
    return np.array([[int(x) for x in line.split()] for line in run.stdout.splitlines()])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build/host")
    ap.add_argument("--streams", type=int, default=200)
    args = ap.parse_args()
    exe = Path(args.build) / "bench" / "c" / "bench_online_latency"
    if not exe.is_file():
        print(f"{exe} not found: build the C benchmarks first (cmake --build {args.build})")
        return 2
    print(f"machine: {machine()}")
    f = firsts(exe, streams(args.streams))
    print(f"updates to the first accepted calibration, {args.streams} streams of good motion\n")
    print(f"{'':8} {'median':>7} {'min':>5} {'max':>5} {'never':>6}")
    for k, name in enumerate(COLUMNS):
        got = f[:, k][f[:, k] > 0]
        print(
            f"{name:8} {np.median(got):7.1f} {got.min():5d} {got.max():5d} "
            f"{int(np.sum(f[:, k] == 0)):6d}"
        )
    for n in (40, args.streams):
        print(
            f"first {n} streams: engine median {np.median(f[:n, 0]):.1f}, "
            f"zero-latency median {np.median(f[:n, 1]):.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
