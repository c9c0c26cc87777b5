#!/usr/bin/env python3
"""Independent golden-vector generator for the eCompass sensor simulation.

This script is the *reference* path.  It shares no code with the C library
(c/) or the Python package (src/) and must never import them.  It uses only
the Python 3.11 standard library and computes everything in float64.

Source model
------------
The physics is the application note "Accelerometer and Magnetometer Sensor
Simulation for Tilt-Compensated eCompass" (M. Pedley, Freescale, 2013),
sections 2 and 3; equation numbers below refer to that note.

* Rotation matrices (eq. 1-3) are built here by explicit 3x3 products of
  passive elementary rotations, NOT by typing in the note's expanded
  entries.  The expanded entries of eq. 1-3 (and the expanded readings of
  eq. 11, 13, 15, 18, 21, 24) are typed in only inside self_check_note(),
  as a cross-check of both the note and the composition.
* Reference vectors: eq. 4-9.  Accelerometer: eq. 10, 12, 14.
  Geomagnetic field: eq. 16, 19, 22.  Hard/soft iron: eq. 25.
* Heading: section 2.6 and Table 1 (rho = psi, or 360 - psi for Windows 8).
* Integer counts: the note truncates with an (int16) cast (section 3.3);
  this project instead specifies round-half-to-even plus int16 saturation,
  see quantise().

The pseudo-random generator (splitmix64 seeding two xoshiro128+ streams) and
the orientation / noise draws follow the project specification restated in
README.md next to this file.

Outputs (written next to this script unless --outdir is given)
---------------------------------------------------------------
sim_vectors.txt     fixed-input cases: R, readings, counts, heading
rng_vectors.txt     raw xoshiro128+ outputs of both streams for a few seeds
seeded_vectors.txt  seeded orientation draws (euler / uniform) and noise

Run:  python3 tests/vectors/gen_vectors.py [--outdir DIR]
The outputs are deterministic: running twice gives byte-identical files.
"""

import argparse
import math
import os
import random
import struct
import sys

GENERATOR_NAME = "tests/vectors/gen_vectors.py"
GENERATOR_VERSION = 1

FRAMES = ("ned", "android", "win8")

# Fixed seed for the random *case picks* of sim_vectors.txt (Mersenne
# Twister via random.Random; only .random() is used, which is stable across
# Python versions for an integer seed).
CASE_SEED = 20130101

INT16_MIN = -32768
INT16_MAX = 32767

# A count is flagged near_tie when value*scale (float64) lies within this
# many counts of a .5 rounding boundary or of a saturation threshold.
NEAR_TIE_MARGIN = 0.01

# Tolerances written into the headers (see README.md for their derivation).
SIM_TOLERANCES = (
    ("accel_g", "2e-6"),
    ("rotation", "2e-6"),
    ("mag_rel", "4e-6"),
    ("heading_deg", "1e-3"),
    ("counts", "1"),
)
SEEDED_TOLERANCES = (
    ("angle_deg", "1e-4"),
    ("heading_deg", "1e-4"),
    ("accel_g", "1e-5"),
    ("mag_ut", "1e-3"),
)

M32 = 0xFFFFFFFF
M64 = 0xFFFFFFFFFFFFFFFF


# ---------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------


def f32(x):
    """Round a float64 to the nearest float32 and return it as float64."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def fmt(x):
    """Format one output field: ints as %d, floats as %.17g (no '-0')."""
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        return "1" if x else "0"
    if isinstance(x, int):
        return f"{x:d}"
    if x == 0.0:
        x = 0.0  # print -0.0 as 0
    return f"{x:.17g}"


def wrap360(x):
    """Wrap an angle in degrees to [0, 360).  360 (or -tiny) maps to 0."""
    r = math.fmod(x, 360.0)  # exact
    if r < 0.0:
        r += 360.0
    if r >= 360.0:  # -tiny + 360 rounds to 360
        r -= 360.0
    return r


def angle_diff(a, b):
    """Smallest signed difference a - b in degrees, in [-180, 180)."""
    return wrap360(a - b + 180.0) - 180.0


# ---------------------------------------------------------------------------
# 3x3 linear algebra (tuples of rows)
# ---------------------------------------------------------------------------


def matmul(a, b):
    return tuple(
        tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3)
    )


def transpose(a):
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))


def matvec(a, v):
    return tuple(sum(a[i][k] * v[k] for k in range(3)) for i in range(3))


def dot(u, v):
    return sum(u[i] * v[i] for i in range(3))


def norm(v):
    return math.sqrt(dot(v, v))


def det3(a):
    return (
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    )


IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


# ---------------------------------------------------------------------------
# Physics: elementary rotations and frame rotation matrices (eq. 1-3)
# ---------------------------------------------------------------------------
# Passive elementary rotations: they map an earth-frame vector into the
# frame rotated by angle a (radians) about x, y or z ("clockwise sense" of
# the note).  The transpose is the anticlockwise rotation used by Android.


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return ((1.0, 0.0, 0.0), (0.0, c, s), (0.0, -s, c))


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return ((c, 0.0, -s), (0.0, 1.0, 0.0), (s, 0.0, c))


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))


def frame_rotation(frame, roll_deg, pitch_deg, yaw_deg):
    """Earth -> device rotation matrix R for roll phi, pitch theta, yaw psi.

    ned     (eq. 1, Table 1): R = Rx(phi) Ry(theta) Rz(psi)
    android (eq. 2, Table 1): R = Rx(theta)^T Ry(phi)^T Rz(psi)^T
            (anticlockwise sense: roll phi is about y, pitch theta about x)
    win8    (eq. 3, Table 1): R = Ry(phi) Rx(theta) Rz(psi)
    """
    phi = math.radians(roll_deg)
    the = math.radians(pitch_deg)
    psi = math.radians(yaw_deg)
    if frame == "ned":
        return matmul(matmul(rot_x(phi), rot_y(the)), rot_z(psi))
    if frame == "android":
        return matmul(matmul(transpose(rot_x(the)), transpose(rot_y(phi))), transpose(rot_z(psi)))
    if frame == "win8":
        return matmul(matmul(rot_y(phi), rot_x(the)), rot_z(psi))
    raise ValueError(f"unknown frame {frame!r}")


def reference_vectors(frame, field_ut, inclination_deg):
    """Gravity G_r (g) and geomagnetic B_r (uT) with the device flat,
    face up, pointing to magnetic north (eq. 4-9)."""
    d = math.radians(inclination_deg)
    cd, sd = math.cos(d), math.sin(d)
    if frame == "ned":  # eq. 4, 5 (eq. 5 says "g": it means uT)
        return (0.0, 0.0, 1.0), (field_ut * cd, 0.0, field_ut * sd)
    if frame == "android":  # eq. 6, 7
        return (0.0, 0.0, 1.0), (0.0, field_ut * cd, -field_ut * sd)
    if frame == "win8":  # eq. 8, 9
        return (0.0, 0.0, -1.0), (0.0, field_ut * cd, -field_ut * sd)
    raise ValueError(f"unknown frame {frame!r}")


def heading_deg(frame, yaw_deg):
    """Compass heading rho (section 2.6, Table 1), wrapped to [0, 360)."""
    if frame == "win8":
        return wrap360(360.0 - yaw_deg)
    return wrap360(yaw_deg)


def simulate(frame, roll_deg, pitch_deg, yaw_deg, field_ut, inclination_deg, W, V):
    """Noise-free readings.  Returns (R, accel_g, Bc_ut, mag_ut)."""
    R = frame_rotation(frame, roll_deg, pitch_deg, yaw_deg)
    G_r, B_r = reference_vectors(frame, field_ut, inclination_deg)
    accel = matvec(R, G_r)  # eq. 10, 12, 14
    Bc = matvec(R, B_r)  # eq. 16, 19, 22
    WBc = matvec(W, Bc)
    mag = tuple(WBc[i] + V[i] for i in range(3))  # eq. 25
    return R, accel, Bc, mag


def quantise(x):
    """Round half to even, then clamp to int16.

    Returns (count, saturated) where saturated is True when the rounded
    value was outside [-32768, 32767] before clamping."""
    r = round(x)  # Python rounds floats half to even
    if r > INT16_MAX:
        return INT16_MAX, True
    if r < INT16_MIN:
        return INT16_MIN, True
    return r, False


def near_tie(x):
    """True if x is within NEAR_TIE_MARGIN of a .5 rounding boundary or of
    a saturation threshold (32767.5 and -32768.5, which are themselves .5
    boundaries; tested explicitly for clarity)."""
    frac = x - math.floor(x)
    if abs(frac - 0.5) < NEAR_TIE_MARGIN:
        return True
    if abs(x - (INT16_MAX + 0.5)) < NEAR_TIE_MARGIN:
        return True
    if abs(x - (INT16_MIN - 0.5)) < NEAR_TIE_MARGIN:
        return True
    return False


# ---------------------------------------------------------------------------
# Random generators (project specification; see README.md)
# ---------------------------------------------------------------------------


class SplitMix64:
    """splitmix64: 64-bit state, used only to seed the xoshiro streams."""

    def __init__(self, seed):
        self.s = seed & M64

    def next(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & M64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
        return z ^ (z >> 31)


def rotl32(x, k):
    return ((x << k) | (x >> (32 - k))) & M32


class Xoshiro128Plus:
    """xoshiro128+ with 4 x 32-bit state words, all arithmetic mod 2^32."""

    def __init__(self, s0, s1, s2, s3):
        s = [s0 & M32, s1 & M32, s2 & M32, s3 & M32]
        if s == [0, 0, 0, 0]:
            s[0] = 1
        self.s = s

    def next(self):
        s = self.s
        result = (s[0] + s[3]) & M32
        t = (s[1] << 9) & M32
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl32(s[3], 11)
        return result

    def uniform(self):
        """u = (next >> 8) * 2^-24, in [0, 1)."""
        return (self.next() >> 8) * 2.0**-24


def lo32(x):
    return x & M32


def hi32(x):
    return (x >> 32) & M32


def seed_streams(seed):
    """Return (orient, noise) xoshiro128+ streams for a 64-bit seed."""
    sm = SplitMix64(seed)
    o1, o2, o3, o4 = sm.next(), sm.next(), sm.next(), sm.next()
    orient = Xoshiro128Plus(lo32(o1), hi32(o1), lo32(o2), hi32(o2))
    noise = Xoshiro128Plus(lo32(o3), hi32(o3), lo32(o4), hi32(o4))
    return orient, noise


def gaussian6(noise):
    """Six standard normals from 3 Box-Muller pairs of the noise stream."""
    out = []
    for _ in range(3):
        a = noise.next()
        b = noise.next()
        u1 = ((a >> 8) + 1) * 2.0**-24  # (0, 1]: log is finite
        u2 = (b >> 8) * 2.0**-24  # [0, 1)
        r = math.sqrt(-2.0 * math.log(u1))
        out.append(r * math.cos(2.0 * math.pi * u2))
        out.append(r * math.sin(2.0 * math.pi * u2))
    return out


# Euler-angle ranges (Table 1): (lo, span) so the range is [lo, lo + span).
RANGES = {
    "ned": {"roll": (-180.0, 360.0), "pitch": (-90.0, 180.0), "yaw": (0.0, 360.0)},
    "android": {"roll": (-90.0, 180.0), "pitch": (-180.0, 360.0), "yaw": (0.0, 360.0)},
    "win8": {"roll": (-90.0, 180.0), "pitch": (-180.0, 360.0), "yaw": (0.0, 360.0)},
}

# Which angle is range-restricted (section 2.6).
RESTRICTED = {"ned": "pitch", "android": "roll", "win8": "roll"}


def orientation_from_uniforms(frame, mode, u_roll, u_pitch, u_yaw):
    """Map three uniforms to (roll, pitch, yaw) in degrees (float64).

    euler:   angle = lo + span*u with the frame's ranges.
    uniform: Haar measure on SO(3).  The middle rotation of the
             composition gets density proportional to |cos|; the outer two
             stay uniform.  Middle rotation: ned pitch (Ry), android roll
             (Ry), win8 pitch (Rx, spanning [-180, 180))."""
    rg = RANGES[frame]
    roll = rg["roll"][0] + rg["roll"][1] * u_roll
    pitch = rg["pitch"][0] + rg["pitch"][1] * u_pitch
    yaw = rg["yaw"][0] + rg["yaw"][1] * u_yaw
    if mode == "euler":
        return roll, pitch, yaw
    if mode != "uniform":
        raise ValueError(f"unknown mode {mode!r}")
    if frame == "ned":
        pitch = math.degrees(math.asin(2.0 * u_pitch - 1.0))
    elif frame == "android":
        roll = math.degrees(math.asin(2.0 * u_roll - 1.0))
    else:  # win8: |cos| density on the full circle [-180, 180)
        v = 4.0 * u_pitch
        k = 1 if v >= 2.0 else 0
        w = v - 2.0 * k - 1.0
        p0 = math.degrees(math.asin(w))
        pitch = p0 if k == 0 else 180.0 - p0
        if pitch >= 180.0:
            pitch -= 360.0
    return roll, pitch, yaw


# ---------------------------------------------------------------------------
# Self-checks
# ---------------------------------------------------------------------------


def note_expanded(frame, phi_deg, the_deg, psi_deg, delta_deg):
    """The note's expanded eq. 1-3 (R), eq. 11/13/15 (accel, g) and
    eq. 18/21/24 (Bc per unit B), typed in ONLY for cross-checking."""
    cf, sf = math.cos(math.radians(phi_deg)), math.sin(math.radians(phi_deg))
    ct, st = math.cos(math.radians(the_deg)), math.sin(math.radians(the_deg))
    cp, sp = math.cos(math.radians(psi_deg)), math.sin(math.radians(psi_deg))
    cd = math.cos(math.radians(delta_deg))
    sd = math.sin(math.radians(delta_deg))
    if frame == "ned":
        R = (
            (ct * cp, ct * sp, -st),  # eq. 1
            (cp * st * sf - cf * sp, cf * cp + st * sf * sp, ct * sf),
            (cf * cp * st + sf * sp, cf * st * sp - cp * sf, ct * cf),
        )
        g = (-st, ct * sf, ct * cf)  # eq. 11
        b = (
            ct * cp * cd - st * sd,  # eq. 18
            (cp * st * sf - cf * sp) * cd + ct * sf * sd,
            (cp * st * cf + sf * sp) * cd + ct * cf * sd,
        )
    elif frame == "android":
        R = (
            (cf * cp, -cf * sp, sf),  # eq. 2
            (ct * sp + cp * sf * st, cp * ct - sf * sp * st, -cf * st),
            (-cp * ct * sf + sp * st, ct * sf * sp + cp * st, cf * ct),
        )
        g = (sf, -cf * st, cf * ct)  # eq. 13
        b = (
            -sd * sf - cd * cf * sp,  # eq. 21
            sd * cf * st + cd * (cp * ct - sf * sp * st),
            -sd * cf * ct + cd * (ct * sf * sp + cp * st),
        )
    else:
        R = (
            (cf * cp - sf * st * sp, cf * sp + cp * sf * st, -sf * ct),  # 3
            (-ct * sp, ct * cp, st),
            (cp * sf + cf * sp * st, sf * sp - cf * cp * st, cf * ct),
        )
        g = (ct * sf, -st, -ct * cf)  # eq. 15
        b = (
            ct * sf * sd + (cp * sf * st + cf * sp) * cd,  # eq. 24
            ct * cp * cd - sd * st,
            -cf * ct * sd + (sf * sp - cf * cp * st) * cd,
        )
    return R, g, b


def self_check_note():
    """Composed R and readings must match the note's expanded equations."""
    angles = [
        (0.0, 0.0, 0.0),
        (10.0, 20.0, 30.0),
        (-123.4, 56.7, 289.0),
        (75.0, -170.0, 12.5),
        (-89.0, 179.0, 359.0),
        (33.0, 89.9, 200.0),
    ]
    deltas = [50.0, -60.0, 0.0, 89.0]
    worst = 0.0
    for frame in FRAMES:
        for r, p, y in angles:
            for d in deltas:
                R = frame_rotation(frame, r, p, y)
                G_r, B_r = reference_vectors(frame, 1.0, d)
                Rn, gn, bn = note_expanded(frame, r, p, y, d)
                acc = matvec(R, G_r)
                bc = matvec(R, B_r)
                for i in range(3):
                    worst = max(worst, abs(acc[i] - gn[i]), abs(bc[i] - bn[i]))
                    for j in range(3):
                        worst = max(worst, abs(R[i][j] - Rn[i][j]))
    assert worst < 1e-12, f"composition disagrees with note eq. 1-24: {worst:g}"
    return worst


def self_check_rng():
    """Known answers from the published reference generators."""
    # splitmix64.c (Vigna): seed 0 -> first output; seed 1234567 -> first 5
    # (the widely published Rosetta Code sequence).
    sm = SplitMix64(0)
    assert sm.next() == 0xE220A8397B1DCDAF
    assert sm.next() == 0x6E789E6AA1B965F4
    sm = SplitMix64(1234567)
    assert [sm.next() for _ in range(5)] == [
        6457827717110365317,
        3203168211198807973,
        9817491932198370423,
        4593380528125082431,
        16408922859458223821,
    ]
    # xoshiro128plus.c (Blackman & Vigna) with state {1, 2, 3, 4}.
    x = Xoshiro128Plus(1, 2, 3, 4)
    assert [x.next() for _ in range(10)] == [
        5,
        12295,
        25178119,
        27286542,
        39879690,
        1140358681,
        3276312097,
        4110231701,
        399823256,
        2144435200,
    ]


def self_check_haar(n=20000):
    """Statistical check of the 'uniform' mode: for Haar-distributed R every
    entry has mean 0 and mean square 1/3.  Euler mode is NOT Haar: e.g. the
    middle angle's sine has mean square 1/2 instead of 1/3."""
    report = {}
    for frame in FRAMES:
        orient, _ = seed_streams(99)
        acc_m = [[0.0] * 3 for _ in range(3)]
        acc_s = [[0.0] * 3 for _ in range(3)]
        for _ in range(n):
            u = (orient.uniform(), orient.uniform(), orient.uniform())
            angles = orientation_from_uniforms(frame, "uniform", *u)
            R = frame_rotation(frame, *angles)
            for i in range(3):
                for j in range(3):
                    acc_m[i][j] += R[i][j]
                    acc_s[i][j] += R[i][j] ** 2
        worst_m = max(abs(acc_m[i][j] / n) for i in range(3) for j in range(3))
        worst_s = max(abs(acc_s[i][j] / n - 1.0 / 3.0) for i in range(3) for j in range(3))
        # 5 sigma: sd of mean ~ sqrt(1/3/n) = 0.004; of mean square ~ 0.002
        assert worst_m < 0.02 and worst_s < 0.012, (frame, worst_m, worst_s)
        report[frame] = (worst_m, worst_s)
    return report


def forward_axis_heading(frame, R):
    """Heading (deg) of the device's forward direction projected on the
    horizontal plane, computed from R alone (R^T maps device -> earth).
    Used to check the heading convention of Table 1 physically:
      ned:     forward = device x (North-East-Down earth axes)
      android: device x points 90 deg right of forward (ENU earth axes)
      win8:    forward = device y (ENU earth axes)"""
    Rt = transpose(R)
    if frame == "ned":
        ex = (Rt[0][0], Rt[1][0], Rt[2][0])  # earth coords of device x
        return wrap360(math.degrees(math.atan2(ex[1], ex[0])))  # atan2(E, N)
    if frame == "android":
        ex = (Rt[0][0], Rt[1][0], Rt[2][0])
        return wrap360(math.degrees(math.atan2(ex[0], ex[1])) - 90.0)
    ey = (Rt[0][1], Rt[1][1], Rt[2][1])
    return wrap360(math.degrees(math.atan2(ey[0], ey[1])))


# Float32 model of a plausible implementation (each operation rounded to
# float32).  Used only to confirm that the header tolerances and the
# near_tie margin leave room for a float32 implementation.


def f32_model(frame, roll, pitch, yaw, B, d, W, V, cpg, cput):
    k = f32(math.pi / 180.0)

    def ang(a):
        x = f32(a * k)
        return f32(math.cos(x)), f32(math.sin(x))

    def mm(a, b):
        out = []
        for i in range(3):
            row = []
            for j in range(3):
                s = f32(a[i][0] * b[0][j])
                s = f32(s + f32(a[i][1] * b[1][j]))
                s = f32(s + f32(a[i][2] * b[2][j]))
                row.append(s)
            out.append(row)
        return out

    def mv(a, v):
        out = []
        for i in range(3):
            s = f32(a[i][0] * v[0])
            s = f32(s + f32(a[i][1] * v[1]))
            s = f32(s + f32(a[i][2] * v[2]))
            out.append(s)
        return out

    def ex(c, s):
        return [[1, 0, 0], [0, c, s], [0, -s, c]]

    def ey(c, s):
        return [[c, 0, -s], [0, 1, 0], [s, 0, c]]

    def ez(c, s):
        return [[c, s, 0], [-s, c, 0], [0, 0, 1]]

    (cf, sf), (ct, st), (cp, sp) = ang(roll), ang(pitch), ang(yaw)
    if frame == "ned":
        R = mm(mm(ex(cf, sf), ey(ct, st)), ez(cp, sp))
    elif frame == "android":
        R = mm(mm(ex(ct, -st), ey(cf, -sf)), ez(cp, -sp))
    else:
        R = mm(mm(ey(cf, sf), ex(ct, st)), ez(cp, sp))
    cd, sd = ang(d)
    Bc, Bs = f32(B * cd), f32(B * sd)
    G_r, B_r = {
        "ned": ((0, 0, 1), (Bc, 0, Bs)),
        "android": ((0, 0, 1), (0, Bc, -Bs)),
        "win8": ((0, 0, -1), (0, Bc, -Bs)),
    }[frame]
    acc = mv(R, G_r)
    wb = mv(W, mv(R, B_r))
    mag = [f32(wb[i] + V[i]) for i in range(3)]
    xa = [f32(acc[i] * cpg) for i in range(3)]
    xm = [f32(mag[i] * cput) for i in range(3)]
    return R, acc, mag, xa + xm


# ---------------------------------------------------------------------------
# sim_vectors.txt
# ---------------------------------------------------------------------------

SIM_COLUMNS = (
    "frame roll_deg pitch_deg yaw_deg field_ut inclination_deg V0 V1 V2 "
    "W00 W01 W02 W10 W11 W12 W20 W21 W22 counts_per_g counts_per_ut "
    "R00 R01 R02 R10 R11 R12 R20 R21 R22 accel_x_g accel_y_g accel_z_g "
    "mag_x_ut mag_y_ut mag_z_ut accel_x_counts accel_y_counts accel_z_counts "
    "mag_x_counts mag_y_counts mag_z_counts saturated heading_deg near_tie"
).split()

W_SYM = ((1.05, 0.02, -0.03), (0.02, 0.97, 0.01), (-0.03, 0.01, 1.02))
W_NONSYM = ((1.10, 0.05, -0.02), (-0.04, 0.92, 0.06), (0.03, -0.07, 1.03))


def make_params(B, d, V, W, cpg, cput, kind):
    """Parameter set with every value rounded to float32, so a float32
    implementation sees exactly the same inputs."""
    return {
        "kind": kind,
        "B": f32(B),
        "d": f32(d),
        "V": tuple(f32(v) for v in V),
        "W": tuple(tuple(f32(w) for w in row) for row in W),
        "cpg": f32(cpg),
        "cput": f32(cput),
    }


# Fixed parameter sets.
P_BASE = make_params(50, 50, (0, 0, 0), IDENTITY, 4096, 10, "base")
FIXED_SETS = [
    make_params(45, -60, (0, 0, 0), IDENTITY, 4096, 10, "south"),
    make_params(52.5, 65, (120, -80, 45.5), W_SYM, 1024, 10, "sym_w"),
    make_params(38, -35, (-350, 410, -75), W_NONSYM, 4096, 3.3, "nonsym_w"),
    make_params(65, 72, (500, -500, 500), IDENTITY, 4096, 10, "big_v"),
    make_params(25, 30, (0, 0, 0), IDENTITY, 1024, 3.3, "low_res"),
    make_params(50, 50, (3300, -3300, 3000), IDENTITY, 4096, 10, "mag_sat"),
    make_params(50, 50, (0, 0, 0), IDENTITY, 40000, 10, "accel_sat"),
    P_BASE,
]


class CasePicker:
    """Random parameter / angle picks from a fixed-seed random.Random."""

    def __init__(self, seed):
        self.rng = random.Random(seed)

    def u(self, lo, hi):
        return lo + (hi - lo) * self.rng.random()

    def pick(self, seq):
        return seq[min(int(self.rng.random() * len(seq)), len(seq) - 1)]

    def angle(self, lo, span):
        """float32 angle in [lo, lo + span)."""
        while True:
            a = f32(lo + span * self.rng.random())
            if a < lo + span:
                return a

    def sym_w(self):
        diag = [self.u(0.9, 1.1) for _ in range(3)]
        off = [self.u(-0.05, 0.05) for _ in range(3)]  # 01, 02, 12
        return ((diag[0], off[0], off[1]), (off[0], diag[1], off[2]), (off[1], off[2], diag[2]))

    def nonsym_w(self):
        return tuple(
            tuple(W_NONSYM[i][j] + self.u(-0.02, 0.02) for j in range(3)) for i in range(3)
        )

    def vec(self, a):
        return tuple(self.u(-a, a) for _ in range(3))

    def params(self, kind):
        if kind == "base":
            return P_BASE
        if kind == "south":
            return make_params(self.u(25, 65), -60, (0, 0, 0), IDENTITY, 4096, 10, kind)
        if kind == "field":
            return make_params(
                self.u(25, 65),
                self.u(-80, 80),
                self.vec(500),
                self.sym_w(),
                self.pick((4096, 1024)),
                self.pick((10, 3.3)),
                kind,
            )
        if kind == "nonsym_w":
            return make_params(
                self.u(25, 65), self.u(-75, 75), self.vec(500), self.nonsym_w(), 4096, 10, kind
            )
        if kind == "low_res":
            return make_params(
                self.u(25, 65), self.u(-80, 80), self.vec(200), IDENTITY, 1024, 3.3, kind
            )
        if kind == "mag_sat":
            V = tuple(self.pick((-1, 1)) * self.u(3000, 3400) for _ in range(3))
            return make_params(50, 50, V, IDENTITY, 4096, 10, kind)
        if kind == "accel_sat":
            return make_params(
                self.u(25, 65), self.u(-80, 80), (0, 0, 0), IDENTITY, 40000, 10, kind
            )
        raise ValueError(kind)


# Parameter kinds cycled over the random-angle rows (10 rows per cycle).
RANDOM_KINDS = (
    "base",
    "field",
    "south",
    "base",
    "nonsym_w",
    "low_res",
    "mag_sat",
    "base",
    "field",
    "accel_sat",
)


def special_angle_cases(frame):
    """All tilt combinations at yaw 0, and a smaller grid at yaw 90 and
    359.99.  The restricted angle uses 89.999 and -90 as its bounds."""
    unres = (0.0, 45.0, -45.0, 90.0, -90.0, 179.99, -180.0)
    res = (0.0, 45.0, -45.0, 89.999, -90.0)
    cases = []

    def triple(u, r, y):
        if RESTRICTED[frame] == "pitch":  # ned: roll free, pitch restricted
            return (u, r, y)
        return (r, u, y)  # android/win8: roll restricted

    for u in unres:
        for r in res:
            cases.append(("grid", triple(u, r, 0.0)))
    for y in (90.0, 359.99):
        for u in (0.0, 90.0, 179.99, -180.0):
            for r in (0.0, 89.999, -90.0):
                cases.append(("yaw", triple(u, r, y)))
    return cases


def out_of_range_cases(frame):
    """Angles outside the Table 1 ranges: still valid physics."""
    if frame == "ned":
        return [
            (0, 0, -30),
            (200, 10, 45),
            (-200, -20, 100),
            (30, 120, 10),
            (15, -135, 250),
            (45, 30, 360),
            (10, 20, 400),
            (-10, 50, -0.5),
        ]
    return [
        (0, 0, -30),
        (100, 20, 45),
        (-135, 10, 200),
        (30, 200, 10),
        (-20, -190, 300),
        (45, 60, 360),
        (10, 20, 400),
        (-10, 50, -0.5),
    ]


def build_sim_cases():
    """List of (frame, roll, pitch, yaw, params) with float32 inputs."""
    picker = CasePicker(CASE_SEED)
    cases = []
    for frame in FRAMES:
        n_yaw = 0
        for tag, (r, p, y) in special_angle_cases(frame):
            if tag == "grid":
                params = P_BASE
            else:
                params = FIXED_SETS[n_yaw % len(FIXED_SETS)]
                n_yaw += 1
            cases.append((frame, f32(r), f32(p), f32(y), params))
        rg = RANGES[frame]
        for i in range(100):
            r = picker.angle(*rg["roll"])
            p = picker.angle(*rg["pitch"])
            y = picker.angle(*rg["yaw"])
            cases.append((frame, r, p, y, picker.params(RANDOM_KINDS[i % len(RANDOM_KINDS)])))
        for i, (r, p, y) in enumerate(out_of_range_cases(frame)):
            params = P_BASE if i % 2 == 0 else FIXED_SETS[i % len(FIXED_SETS)]
            cases.append((frame, f32(r), f32(p), f32(y), params))
    return cases


def sim_row(frame, roll, pitch, yaw, P):
    R, accel, Bc, mag = simulate(frame, roll, pitch, yaw, P["B"], P["d"], P["W"], P["V"])
    xs = [a * P["cpg"] for a in accel] + [m * P["cput"] for m in mag]
    counts, sat = [], False
    for x in xs:
        c, s = quantise(x)
        counts.append(c)
        sat = sat or s
    tie = any(near_tie(x) for x in xs)
    rho = heading_deg(frame, yaw)
    fields = (
        [frame, roll, pitch, yaw, P["B"], P["d"]]
        + list(P["V"])
        + [w for row in P["W"] for w in row]
        + [P["cpg"], P["cput"]]
        + [e for row in R for e in row]
        + list(accel)
        + list(mag)
        + counts
        + [1 if sat else 0, rho, 1 if tie else 0]
    )
    assert len(fields) == len(SIM_COLUMNS)
    info = {
        "R": R,
        "accel": accel,
        "Bc": Bc,
        "mag": mag,
        "xs": xs,
        "counts": counts,
        "sat": sat,
        "tie": tie,
        "rho": rho,
    }
    return fields, info


def check_sim(cases, rows):
    """Physics sanity checks on every generated row; returns a summary."""
    summary = {
        "sign": {f: set() for f in FRAMES},
        "mag_sat": 0,
        "accel_sat": 0,
        "near_tie": 0,
        "saturated": 0,
        "max_orth": 0.0,
        "max_det": 0.0,
        "max_unit": 0.0,
        "max_field": 0.0,
        "max_dot": 0.0,
        "max_fwd": 0.0,
        "fwd_rows": 0,
        "f32": {
            "rotation": 0.0,
            "accel_g": 0.0,
            "mag_rel": 0.0,
            "count_dev": 0.0,
            "count_mismatch_untied": 0,
        },
    }
    for (frame, roll, pitch, yaw, P), (_, info) in zip(cases, rows, strict=True):
        R, accel, mag = info["R"], info["accel"], info["mag"]
        RRt = matmul(R, transpose(R))
        summary["max_orth"] = max(
            summary["max_orth"],
            max(abs(RRt[i][j] - IDENTITY[i][j]) for i in range(3) for j in range(3)),
        )
        summary["max_det"] = max(summary["max_det"], abs(det3(R) - 1.0))
        summary["max_unit"] = max(summary["max_unit"], abs(norm(accel) - 1.0))
        # |Bc| = B always; with W = I and V = 0 also |mag| = B and
        # accel . mag = G_r . B_r (rotations preserve dot products).
        summary["max_field"] = max(summary["max_field"], abs(norm(info["Bc"]) - P["B"]) / P["B"])
        if P["W"] == IDENTITY and P["V"] == (0.0, 0.0, 0.0):
            summary["max_field"] = max(summary["max_field"], abs(norm(mag) - P["B"]) / P["B"])
            G_r, B_r = reference_vectors(frame, P["B"], P["d"])
            expect = dot(G_r, B_r)
            summary["max_dot"] = max(summary["max_dot"], abs(dot(accel, mag) - expect))
            bsd = P["B"] * math.sin(math.radians(P["d"]))
            if abs(bsd) > 1e-9:
                summary["sign"][frame].add(round(dot(accel, mag) / bsd, 9))
        # Heading convention check from the forward axis (section 2.6).
        # The axis used by forward_axis_heading() stays in the vertical
        # plane of the yaw direction; it points along rho when the cosine
        # of the angle tilting it is positive and along rho + 180 when that
        # cosine is negative (ned pitch or win8 pitch beyond +-90, android
        # roll beyond +-90).  Rows where the axis is near vertical are
        # skipped.  Note: win8 rows with |pitch| > 90 are IN range, so for
        # them rho is the heading of the device's -y axis.
        tilt = {"ned": pitch, "android": roll, "win8": pitch}[frame]
        c_tilt = math.cos(math.radians(tilt))
        if abs(c_tilt) > 0.05:
            fwd = forward_axis_heading(frame, R)
            expect = info["rho"] if c_tilt > 0 else wrap360(info["rho"] + 180)
            summary["max_fwd"] = max(summary["max_fwd"], abs(angle_diff(fwd, expect)))
            summary["fwd_rows"] += 1
        # Saturation bookkeeping.
        asat = any(quantise(x)[1] for x in info["xs"][:3])
        msat = any(quantise(x)[1] for x in info["xs"][3:])
        summary["accel_sat"] += asat
        summary["mag_sat"] += msat
        summary["saturated"] += info["sat"]
        summary["near_tie"] += info["tie"]
        # Float32 model: tolerances and the near_tie flag must cover it.
        R32, a32, m32, x32 = f32_model(
            frame, roll, pitch, yaw, P["B"], P["d"], P["W"], P["V"], P["cpg"], P["cput"]
        )
        s = summary["f32"]
        s["rotation"] = max(
            s["rotation"], max(abs(R32[i][j] - R[i][j]) for i in range(3) for j in range(3))
        )
        s["accel_g"] = max(s["accel_g"], max(abs(a32[i] - accel[i]) for i in range(3)))
        wsum = max(sum(abs(w) for w in row) for row in P["W"])
        scale = P["B"] * wsum + max(abs(v) for v in P["V"])
        s["mag_rel"] = max(s["mag_rel"], max(abs(m32[i] - mag[i]) for i in range(3)) / scale)
        s["count_dev"] = max(s["count_dev"], max(abs(x32[i] - info["xs"][i]) for i in range(6)))
        if not info["tie"] and [quantise(x)[0] for x in x32] != info["counts"]:
            s["count_mismatch_untied"] += 1
    tol = dict((k, float(v)) for k, v in SIM_TOLERANCES)
    assert summary["max_orth"] < 1e-14 and summary["max_det"] < 1e-14
    assert summary["max_unit"] < 1e-14 and summary["max_field"] < 1e-14
    assert summary["max_dot"] < 1e-12 and summary["max_fwd"] < 1e-9
    assert summary["mag_sat"] >= 10 and summary["accel_sat"] >= 5
    s = summary["f32"]
    assert s["rotation"] < tol["rotation"] / 2
    assert s["accel_g"] < tol["accel_g"] / 2
    assert s["mag_rel"] < tol["mag_rel"] / 2
    assert s["count_dev"] < NEAR_TIE_MARGIN
    assert s["count_mismatch_untied"] == 0
    for f in FRAMES:
        assert len(summary["sign"][f]) == 1, summary["sign"][f]
    return summary


def write_sim(path, cases):
    rows = [sim_row(*c) for c in cases]
    summary = check_sim(cases, rows)
    signs = dict((f, int(next(iter(summary["sign"][f])))) for f in FRAMES)
    H = [
        "sim_vectors.txt: golden vectors for the eCompass sensor simulation",
        f"provenance: generated by {GENERATOR_NAME} (version {GENERATOR_VERSION:d}), "
        "pure Python 3 standard library,",
        "  float64, R composed from explicit products of passive elementary "
        "rotations (note eq. 1-3",
        "  cross-checked against the note's expanded entries to 1e-12); "
        "independent of the C/Python implementation.",
        "source: M. Pedley, 'Accelerometer and Magnetometer Sensor Simulation "
        "for Tilt-Compensated eCompass', sections 2-3.",
        "frames: ned R=Rx(roll)Ry(pitch)Rz(yaw); android "
        "R=Rx(pitch)^T Ry(roll)^T Rz(yaw)^T; win8 R=Ry(roll)Rx(pitch)Rz(yaw)",
        "reference vectors: ned G_r=(0,0,1) B_r=B(cos d,0,sin d); android "
        "G_r=(0,0,1) B_r=B(0,cos d,-sin d); win8 G_r=(0,0,-1) "
        "B_r=B(0,cos d,-sin d)",
        "readings: accel_g = R G_r (eq. 10-15); mag_ut = W R B_r + V "
        "(eq. 16-25); W row-major W[i][j] = Wij",
        "heading_deg: ned/android wrap360(yaw); win8 wrap360(360 - yaw); "
        "range [0, 360): compare with wrap-around",
        "counts: q(accel_g*counts_per_g), q(mag_ut*counts_per_ut), "
        "q = round half to even, clamp to [-32768, 32767]",
        "saturated = 1 if any of the 6 rounded values was outside [-32768, 32767] before clamping",
        "near_tie = 1 if any of the 6 float64 value*scale lies within "
        f"{NEAR_TIE_MARGIN:g} of a .5 boundary or of 32767.5/-32768.5",
        "inputs (angles, B, d, V, W, counts_per_*) are exactly representable "
        "as float32; floats printed with %.17g",
        "units: angles deg, field_ut and V and mag uT, accel g, counts int16 "
        "LSB, counts_per_g LSB/g, counts_per_ut LSB/uT",
        "angles outside the Table 1 ranges (yaw -30, roll 200, ...) are "
        "deliberate: valid physics, heading still from yaw",
        f"observed accel.mag with W=I, V=0: ned {signs['ned']:+d}*B*sin(d), android "
        f"{signs['android']:+d}*B*sin(d), win8 {signs['win8']:+d}*B*sin(d)",
        "tolerances (compare |impl - golden| <= tol):",
        "  rotation: per R entry; accel_g: per axis (g); heading_deg: wrapped difference (deg)",
        "  mag_rel: absolute mag tolerance per axis (uT) = mag_rel * "
        "(field_ut * max_abs_row_sum(W) + max|V|)",
        "  counts: exact unless near_tie = 1, then +-1 (and the saturated "
        "flag may differ when the tie is at 32767.5/-32768.5)",
    ]
    lines = ["# " + h for h in H]
    lines += [f"# tolerance {name} {tol}" for name, tol in SIM_TOLERANCES]
    lines.append(f"# near_tie_margin_counts {NEAR_TIE_MARGIN:g}")
    lines.append(f"# rows {len(rows):d}")
    lines.append("# columns " + " ".join(SIM_COLUMNS))
    for fields, _ in rows:
        lines.append(" ".join(fmt(x) for x in fields))
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
    return len(lines), len(rows), summary, signs


# ---------------------------------------------------------------------------
# rng_vectors.txt
# ---------------------------------------------------------------------------

RNG_SEEDS = (0, 1, 42, 2**64 - 1, 0x123456789ABCDEF0)
RNG_COUNT = 20


def write_rng(path):
    lines = [
        "# rng_vectors.txt: raw xoshiro128+ outputs of the two seeded streams",
        f"# provenance: generated by {GENERATOR_NAME} (version {GENERATOR_VERSION:d}), "
        "pure Python, explicit 32/64-bit masking",
        "# seeding: splitmix64 state = seed; outputs o1..o4; orient stream "
        "state = (lo32(o1), hi32(o1), lo32(o2), hi32(o2));",
        "#   noise stream state = (lo32(o3), hi32(o3), lo32(o4), hi32(o4)); "
        "an all-zero state gets s[0] = 1",
        "# self-checked against splitmix64 (seed 0, seed 1234567) and "
        "xoshiro128+ (state 1,2,3,4) reference outputs",
        "# columns: seed stream index u32   (seed: unsigned 64-bit decimal; "
        "index 0-based; u32: unsigned decimal)",
        "# exact match required (no tolerance)",
    ]
    for seed in RNG_SEEDS:
        sm = SplitMix64(seed)
        o = [sm.next() for _ in range(4)]
        lines.append(
            f"# seed {seed:d} (0x{seed:016X}) splitmix64 o1..o4 = "
            + " ".join(f"0x{v:016X}" for v in o)
        )
    lines.append("# columns seed stream index u32")
    n = 0
    for seed in RNG_SEEDS:
        orient, noise = seed_streams(seed)
        for name, stream in (("orient", orient), ("noise", noise)):
            for i in range(RNG_COUNT):
                lines.append(f"{seed:d} {name} {i:d} {stream.next():d}")
                n += 1
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
    return len(lines), n


# ---------------------------------------------------------------------------
# seeded_vectors.txt
# ---------------------------------------------------------------------------

SEEDED_COLUMNS = (
    "frame mode seed index roll_deg pitch_deg yaw_deg heading_deg "
    "accel_x_g accel_y_g accel_z_g mag_x_ut mag_y_ut mag_z_ut "
    "accel_noise_g mag_noise_ut V0 V1 V2"
).split()
SEEDED_B = 50.0
SEEDED_D = 50.0
SEEDED_N = 50


def seeded_block(frame, mode, seed, n, sigma_a, sigma_m, V):
    """n samples: 3 orientation uniforms per sample (roll, pitch, yaw order)
    and, when any sigma > 0, 6 normals per sample from the noise stream."""
    orient, noise = seed_streams(seed)
    rows = []
    for i in range(n):
        u_roll = orient.uniform()
        u_pitch = orient.uniform()
        u_yaw = orient.uniform()
        roll, pitch, yaw = orientation_from_uniforms(frame, mode, u_roll, u_pitch, u_yaw)
        _, accel, _, mag = simulate(frame, roll, pitch, yaw, SEEDED_B, SEEDED_D, IDENTITY, V)
        accel, mag = list(accel), list(mag)
        if sigma_a > 0.0 or sigma_m > 0.0:
            nz = gaussian6(noise)
            for k in range(3):
                accel[k] += sigma_a * nz[k]
                mag[k] += sigma_m * nz[3 + k]
        rows.append(
            [frame, mode, seed, i, roll, pitch, yaw, heading_deg(frame, yaw)]
            + accel
            + mag
            + [sigma_a, sigma_m]
            + list(V)
        )
    return rows


def check_seeded_row(row, noisy):
    frame = row[0]
    roll, pitch, yaw = row[4], row[5], row[6]
    rg = RANGES[frame]
    for name, val in (("roll", roll), ("pitch", pitch), ("yaw", yaw)):
        lo, span = rg[name]
        assert lo <= val < lo + span, (row, name)
    if not noisy:
        accel, mag = row[8:11], row[11:14]
        assert abs(norm(accel) - 1.0) < 1e-14
        assert abs(norm(mag) - SEEDED_B) < 1e-12


def write_seeded(path):
    blocks = []
    for frame in FRAMES:
        for mode in ("euler", "uniform"):
            for seed in (1, 7, 123456789):
                blocks.append(
                    (
                        (frame, mode, seed, 0.0, 0.0),
                        seeded_block(frame, mode, seed, SEEDED_N, 0.0, 0.0, (0.0, 0.0, 0.0)),
                    )
                )
    noise_v = (10.0, -20.0, 30.0)
    for frame in FRAMES:
        blocks.append(
            (
                (frame, "euler", 5, 0.01, 0.5),
                seeded_block(frame, "euler", 5, SEEDED_N, 0.01, 0.5, noise_v),
            )
        )
    lines = [
        "# seeded_vectors.txt: seeded orientation draws and readings",
        f"# provenance: generated by {GENERATOR_NAME} (version {GENERATOR_VERSION:d}), "
        "float64, pure Python; independent of the implementation",
        f"# model: field_ut {SEEDED_B:g}, inclination_deg {SEEDED_D:g}, W = identity, "
        "V as in the V0 V1 V2 columns (uT)",
        "# streams: see rng_vectors.txt; per sample 3 orient uniforms "
        "u = (next>>8)*2^-24 in order u_roll, u_pitch, u_yaw",
        "# mode euler: angle = lo + span*u (ned roll -180/360, pitch -90/180;"
        " android/win8 roll -90/180, pitch -180/360; yaw 0/360)",
        "# mode uniform (Haar): ned pitch = asin(2u_pitch-1); android roll = "
        "asin(2u_roll-1); win8 pitch from v = 4u_pitch:",
        "#   k = (v >= 2), p0 = asin(v - 2k - 1), pitch = p0 or 180 - p0, "
        "minus 360 if >= 180; other angles as euler",
        "# noise (rows with accel_noise_g or mag_noise_ut > 0): per sample 3 "
        "Box-Muller pairs from the noise stream,",
        "#   u1 = ((a>>8)+1)*2^-24, u2 = (b>>8)*2^-24, r = sqrt(-2 ln u1), "
        "(r cos 2pi u2, r sin 2pi u2);",
        "#   accel_g += accel_noise_g*(n0,n1,n2), mag_ut += "
        "mag_noise_ut*(n3,n4,n5); readings include the noise",
        "# angles are float64 from the uniforms (an implementation in float32 "
        "differs by ~1e-5 deg); readings from the float64 angles",
        "# heading_deg: ned/android wrap360(yaw); win8 wrap360(360 - yaw)",
        "# compare angles and heading modulo 360 (wrapped difference)",
        "# units: angles deg, accel g, mag uT, noise sigmas g and uT",
    ]
    lines += [f"# tolerance {name} {tol}" for name, tol in SEEDED_TOLERANCES]
    nrows = sum(len(b) for _, b in blocks)
    lines.append(f"# rows {nrows:d}")
    lines.append("# columns " + " ".join(SEEDED_COLUMNS))
    for (frame, mode, seed, sa, sm), rows in blocks:
        lines.append(
            f"# block frame={frame} mode={mode} seed={seed:d} accel_noise_g={sa:g} "
            f"mag_noise_ut={sm:g}"
        )
        for row in rows:
            check_seeded_row(row, sa > 0 or sm > 0)
            assert len(row) == len(SEEDED_COLUMNS)
            lines.append(" ".join(fmt(x) for x in row))
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
    return len(lines), nrows


# ---------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--outdir",
        default=os.path.dirname(os.path.abspath(__file__)),
        help="directory for the three vector files",
    )
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    note_err = self_check_note()
    self_check_rng()
    haar = self_check_haar()

    os.makedirs(args.outdir, exist_ok=True)
    sim_lines, sim_rows, summary, signs = write_sim(
        os.path.join(args.outdir, "sim_vectors.txt"), build_sim_cases()
    )
    rng_lines, rng_rows = write_rng(os.path.join(args.outdir, "rng_vectors.txt"))
    sd_lines, sd_rows = write_seeded(os.path.join(args.outdir, "seeded_vectors.txt"))
    if not args.quiet:
        p = sys.stdout.write
        p(f"self-check note eq. 1-24: max deviation {note_err:.3g}\n")
        p("self-check rng known answers: ok\n")
        for f in FRAMES:
            p(
                f"self-check Haar {f:<7s}: max |mean R| {haar[f][0]:.4f}, "
                f"max |mean R^2 - 1/3| {haar[f][1]:.4f}\n"
            )
        p(
            f"sim_vectors.txt: {sim_lines:d} lines, {sim_rows:d} rows; "
            f"saturated {summary['saturated']:d} (mag {summary['mag_sat']:d}, "
            f"accel {summary['accel_sat']:d}); near_tie {summary['near_tie']:d}\n"
        )
        p(
            f"  max |RR^T-I| {summary['max_orth']:.2g}, |det-1| {summary['max_det']:.2g}, "
            f"||a|-1| {summary['max_unit']:.2g}, rel ||B|-B| {summary['max_field']:.2g}, "
            f"dot {summary['max_dot']:.2g}, fwd-axis heading {summary['max_fwd']:.2g} deg "
            f"({summary['fwd_rows']:d} rows)\n"
        )
        s = summary["f32"]
        p(
            f"  float32 model: rotation {s['rotation']:.2g}, accel {s['accel_g']:.2g} g, "
            f"mag_rel {s['mag_rel']:.2g}, count deviation {s['count_dev']:.3g}, "
            f"untied count mismatches {s['count_mismatch_untied']:d}\n"
        )
        p("  accel.mag / (B sin d): " + ", ".join(f"{f} {signs[f]:+d}" for f in FRAMES) + "\n")
        p(f"rng_vectors.txt: {rng_lines:d} lines, {rng_rows:d} rows\n")
        p(f"seeded_vectors.txt: {sd_lines:d} lines, {sd_rows:d} rows\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
