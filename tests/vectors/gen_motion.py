#!/usr/bin/env python3
"""Independent reference for the trajectories of c/include/ecompass/motion.h.

Like gen_vectors.py, it shares no code with the C library or the Python
package: the standard library, float64, and gen_vectors.py's own generator
(SplitMix64, xoshiro128+). The few float32 operations the specification
fixes (a wave's frequency and its per-sample phase step, the time of a
sample and its segment) are rounded to float32 here as well, so the
integer phases agree exactly; everything else is float64.

    gen_motion.py [--header tests/c/motion_golden.h]

writes the golden rotations test_motion.c checks (seed 3, 50 Hz, 3000
samples, hold 3 s).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import struct
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from gen_vectors import SplitMix64, Xoshiro128Plus, hi32, lo32  # noqa: E402

KINDS = ("static", "six-pose", "calibration-dance", "handheld", "vehicle")
M32 = 0xFFFFFFFF


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def rx(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return [[1, 0, 0], [0, c, s], [0, -s, c]]


def ry(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return [[c, 0, -s], [0, 1, 0], [s, 0, c]]


def rz(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return [[c, s, 0], [-s, c, 0], [0, 0, 1]]


def euler(r, p, y):
    return matmul(matmul(rx(r), ry(p)), rz(y))


def axis_angle(a, theta_deg):
    """Rodrigues, unit axis a."""
    s, c = math.sin(math.radians(theta_deg)), math.cos(math.radians(theta_deg))
    k = [[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]
    kk = matmul(k, k)
    return [
        [(1.0 if i == j else 0.0) + s * k[i][j] + (1 - c) * kk[i][j] for j in range(3)]
        for i in range(3)
    ]


def rotvec(m):
    """(unit axis, angle deg) of a rotation matrix, any angle in [0, 180]."""
    v = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]]
    s2 = math.sqrt(sum(x * x for x in v))
    c2 = m[0][0] + m[1][1] + m[2][2] - 1
    deg = math.degrees(math.atan2(s2, c2))
    if c2 >= 0:
        return ([x / s2 for x in v] if s2 > 0 else [0.0, 0.0, 0.0]), deg
    cs = c2 / 2
    aa = [(m[i][i] - cs) / (1 - cs) for i in range(3)]
    j = max(range(3), key=lambda i: aa[i])
    axis = [aa[j] if i == j else (m[i][j] + m[j][i]) / 2 / (1 - cs) for i in range(3)]
    n = math.sqrt(sum(x * x for x in axis))
    axis = [x / n for x in axis]
    if (sum(a * b for a, b in zip(axis, v, strict=True)) < 0) if s2 > 1e-4 else axis[j] < 0:
        axis = [-x for x in axis]  # at 180 deg: the largest component positive
    return axis, deg


class Motion:
    """The trajectory of one kind, seed and rate, as motion.h specifies it."""

    def __init__(self, kind, n, odr_hz, hold_s, seed, frame="ned"):
        self.kind, self.n, self.odr, self.hold = kind, n, f32(odr_hz), f32(hold_s)
        self.frame = frame
        sm = SplitMix64(seed)
        for _ in range(6):  # o1..o4: the simulation's, o5, o6: the sensor stream's
            sm.next()
        o7, o8 = sm.next(), sm.next()
        self.rng = Xoshiro128Plus(lo32(o7), hi32(o7), lo32(o8), hi32(o8))
        self.waves = []
        u = self.rng.uniform
        if kind == "static":
            self.r0, self.p0, self.y0 = -180 + 360 * u(), -90 + 180 * u(), -180 + 360 * u()
        elif kind == "calibration-dance":
            self.az0 = 360 * u()  # az = az0 + 2880 v (motion.h: the same, as an exact phase)
            self.wave(0.1, 0.1)
        elif kind == "handheld":
            for _ in range(2):  # roll, then pitch
                for lo, hi in ((0.02, 0.15),) * 3 + ((8.0, 12.0),) * 3:
                    self.wave(lo, hi)
            self.y0 = -180 + 360 * u()
            for lo, hi in ((0.005, 0.03),) * 3 + ((8.0, 12.0),) * 3:
                self.wave(lo, hi)
        elif kind == "vehicle":
            self.y0 = -180 + 360 * u()
            for _ in range(6):
                self.wave(0.05, 0.3)
            self.segment, self.quarter, self.sign = 0, 0, 1

    def wave(self, lo, hi):
        lo, hi = f32(lo), f32(hi)
        f = f32(lo + f32(f32(hi - lo) * f32(self.rng.uniform())))
        x = f32(f / self.odr)
        x = x - math.floor(x)
        phase = self.rng.next() & 0xFFFFFF00
        self.waves.append((phase, int(x * 2.0**32)))

    def wave_deg(self, i, k):
        phase, step = self.waves[i]
        return 360.0 * (((phase + k * step) & M32) >> 8) * 2.0**-24

    def wave_sum(self, i0, amp, k):
        return amp / 3 * sum(math.sin(math.radians(self.wave_deg(i0 + j, k))) for j in range(3))

    def rotation(self, k):
        t = f32(k / self.odr)
        if self.kind == "static":
            return euler(self.r0, self.p0, self.y0)
        if self.kind == "handheld":
            return euler(
                self.wave_sum(0, 58, k) + self.wave_sum(3, 0.2, k),
                self.wave_sum(6, 58, k) + self.wave_sum(9, 0.2, k),
                self.y0 + self.wave_sum(12, 170, k) + self.wave_sum(15, 0.2, k),
            )
        if self.kind == "vehicle":
            seg = int(f32(t * f32(0.1)))
            while self.segment < seg:
                if self.segment % 2:
                    self.quarter = (self.quarter + self.sign) % 4
                self.segment += 1
                if self.segment % 2:
                    self.sign = -1 if self.rng.uniform() < 0.5 else 1
            yaw = self.y0 + 90 * self.quarter
            if seg % 2:
                yaw += 90 * self.sign * (t - 10 * seg) / 10
            return euler(self.wave_sum(0, 4, k), self.wave_sum(3, 4, k), yaw)
        if self.kind == "calibration-dance":
            v = k / (self.n - 1)
            z = 0.99 - 1.98 * v
            az = 2880 * v + self.az0
            tilt = axis_angle(
                [-math.sin(math.radians(az)), math.cos(math.radians(az)), 0.0],
                math.degrees(math.acos(z)),
            )
            return matmul(tilt, rz(self.wave_deg(0, k)))
        period = f32(self.hold + 1)
        j = min(int(f32(t / period)), 5)
        a = self.six_pose(j)
        frac = t - j * period - self.hold
        if j == 5 or frac <= 0:
            return a
        axis, deg = rotvec(matmul(self.six_pose(j + 1), transpose(a)))
        return matmul(axis_angle(axis, min(frac, 1.0) * deg), a)

    #: The note's six poses (4.2-4.3) as the body axes x, y, z in north,
    #: east, down: x down then up with y north, y and z down then up with x
    #: north (a pose and its opposite: a 180 deg turn about north).
    SIX = [
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (1, 0, 0), (0, -1, 0)),
        ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    ]

    def six_pose(self, j):
        """R of pose j: rows are the body axes in the reference's coordinates
        (NED, or east, north, up for Android and Windows 8)."""
        rows = self.SIX[j]
        if self.frame != "ned":
            rows = [(e, n, -d) for n, e, d in rows]
        return [[float(v) for v in row] for row in rows]

    def rotations(self):
        """R_k for every k, in order (the vehicle's segments are sequential)."""
        return [self.rotation(k) for k in range(self.n)]


def rates_dps(rots, odr_hz):
    """The body rate of each step: R_{k+1} R_k^T = exp(-[w dt]x); the last repeats."""
    out = []
    for a, b in zip(rots[:-1], rots[1:], strict=True):
        axis, deg = rotvec(matmul(b, transpose(a)))
        out.append([-x * deg * odr_hz for x in axis])
    return out + [out[-1]]


GOLDEN = dict(seed=3, odr_hz=50.0, n=3000, hold_s=3.0)
GOLDEN_SAMPLES = (0, 1, 163, 777, 1234, 2001, 2999)


def header() -> str:
    lines = [
        "/* Golden rotations of the trajectories (motion.h), from the independent",
        " * float64 reference tests/vectors/gen_motion.py; do not edit. Seed "
        f"{GOLDEN['seed']}, {GOLDEN['odr_hz']:g} Hz,",
        f" * {GOLDEN['n']} samples, hold {GOLDEN['hold_s']:g} s; R_k row-major, by kind "
        "(ec_motion_kind order). */",
        "#ifndef ECOMPASS_TEST_MOTION_GOLDEN_H",
        "#define ECOMPASS_TEST_MOTION_GOLDEN_H",
        "",
        f"#define GOLDEN_SEED {GOLDEN['seed']}u",
        f"#define GOLDEN_ODR_HZ {GOLDEN['odr_hz']:.1f}f",
        f"#define GOLDEN_N {GOLDEN['n']}u",
        f"#define GOLDEN_HOLD_S {GOLDEN['hold_s']:.1f}f",
        f"#define GOLDEN_SAMPLES {len(GOLDEN_SAMPLES)}",
        "static const unsigned golden_k[GOLDEN_SAMPLES] = {"
        + ", ".join(map(str, GOLDEN_SAMPLES))
        + "};",
        "static const double golden_rotation[5][GOLDEN_SAMPLES][9] = {",
    ]
    for kind in KINDS:
        m = Motion(kind, GOLDEN["n"], GOLDEN["odr_hz"], GOLDEN["hold_s"], GOLDEN["seed"])
        rots = m.rotations()
        lines.append(f"    {{ /* {kind} */")
        for k in GOLDEN_SAMPLES:
            lines.append(
                "        {" + ", ".join(f"{v:.12g}" for row in rots[k] for v in row) + "},"
            )
        lines.append("    },")
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--header",
        default=str(pathlib.Path(__file__).resolve().parents[1] / "c" / "motion_golden.h"),
    )
    args = ap.parse_args()
    pathlib.Path(args.header).write_text(header())
    return 0


if __name__ == "__main__":
    sys.exit(main())
