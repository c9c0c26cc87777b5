"""Streaming reader throughput: lines per second through
``sources.LineParser`` (the reader of ``heading --follow``, ``calibrate
--live`` and ``hal solve --live``), for MotionCal's ``Raw:`` serial lines
and for a CSV stream, fed in the 64 KiB chunks a pipe delivers.

The Raw: stream is a board's output: mostly ``Raw:`` lines, with a share of
other output (``Uni:``, ``Cal1:``), lines cut by the port, garbled lines and
saturated rows, so the counters are exercised as in use. The counters and
the samples are printed with the rate, so a faster reader that changes what
it reads shows up here too.

usage: python bench/bench_stream.py [--lines 100000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best_of, machine  # noqa: E402

from ecompass.sources import LineParser  # noqa: E402

CHUNK = 65536  # os.read's size in sources.Source.chunks


def raw_stream(n: int, seed: int = 1) -> bytes:
    """n lines of a board's serial output, CRLF-terminated."""
    rng = np.random.default_rng(seed)
    counts = rng.integers(-9000, 9000, (n, 9))
    kind = rng.random(n)
    out = []
    for k in range(n):
        c = counts[k]
        if kind[k] < 0.02:
            out.append(f"Uni:{c[0] / 8192:.3f},{c[1] / 8192:.3f},{c[2] / 8192:.3f}")
        elif kind[k] < 0.03:  # cut by the port
            out.append("Raw:" + ",".join(str(v) for v in c[:5]))
        elif kind[k] < 0.035:  # garbled
            out.append(
                "Raw:" + ",".join(str(v) for v in c[:4]) + ",1x2," + ",".join(str(v) for v in c[5:])
            )
        elif kind[k] < 0.04:  # saturated
            out.append(
                "Raw:"
                + ",".join(str(v) for v in c[:6])
                + ",32767,"
                + ",".join(str(v) for v in c[7:])
            )
        else:
            out.append("Raw:" + ",".join(str(v) for v in c))
    return ("\r\n".join(out) + "\r\n").encode()


def csv_stream(n: int, seed: int = 1) -> bytes:
    rng = np.random.default_rng(seed)
    rows = np.column_stack([rng.normal(0, 0.5, (n, 3)), rng.normal(0, 30, (n, 3))])
    head = "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut"
    return (head + "\n" + "\n".join(",".join(f"{v:.5f}" for v in r) for r in rows) + "\n").encode()


def read(data: bytes, need):
    p = LineParser("<bench>", need=need)
    samples = []
    for i in range(0, len(data), CHUNK):
        samples += p.feed(data[i : i + CHUNK])
    samples += p.finish()
    return p, samples


def summary(p, samples) -> str:
    mag = np.array([s.mag for s in samples])
    acc = np.array([s.accel for s in samples])
    lines = np.array([s.line for s in samples])
    return (
        f"{p.counts()}; sum mag {np.nansum(mag):.6g}, sum accel {np.nansum(acc):.6g}, "
        f"NaN rows {int(np.isnan(mag[:, 0]).sum())}, sum line {int(lines.sum())}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"{args.lines} lines fed in {CHUNK}-byte chunks, best of {args.repeats}\n")
    print(f"{'stream':<10} {'lines/s':>10}  what was read")
    for name, data, need in (
        ("Raw:", raw_stream(args.lines), ("accel", "mag")),
        ("CSV", csv_stream(args.lines), ("accel", "mag")),
    ):
        t = best_of(lambda data=data, need=need: read(data, need), args.repeats)
        print(f"{name:<10} {args.lines / t:>10.4g}  {summary(*read(data, need))}")


if __name__ == "__main__":
    main()
