#!/usr/bin/env python3
"""Write the small seed corpus of each libFuzzer target into fuzz/corpus/<target>/.

Each seed follows the byte layout its target reads (see the fuzz_*.c file):
plausible data (a turning device, a calibrated sphere, a valid blob) plus a
few edge cases, so the fuzzer starts inside the interesting code rather than
at the input checks. Deterministic: rerunning rewrites the same files.
Usage: python3 fuzz/make_corpus.py
"""

import math
import os
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def f32(*v):
    return struct.pack(f"<{len(v):d}f", *v)


def u8(*v):
    return bytes(v)


def u32(*v):
    return struct.pack(f"<{len(v):d}I", *v)


def rotation(i):
    """R = Rz Ry Rx of three angles stepping through the circle."""
    x, y, z = 0.37 * i, 0.23 * i + 0.5, 0.61 * i
    cx, sx, cy, sy, cz, sz = (
        math.cos(x),
        math.sin(x),
        math.cos(y),
        math.sin(y),
        math.cos(z),
        math.sin(z),
    )
    return [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ]


def body(r, v):
    """R^T v: an earth vector in device axes."""
    return [sum(r[k][c] * v[k] for k in range(3)) for c in range(3)]


G = [0.0, 0.0, 1.0]
B = [50.0 * math.cos(math.radians(60)), 0.0, 50.0 * math.sin(math.radians(60))]
V = [30.0, -12.0, 5.0]


def device_rows(n, offset=(0.0, 0.0, 0.0)):
    rows = []
    for i in range(n):
        r = rotation(i)
        a = body(r, G)
        m = [b + o for b, o in zip(body(r, B), offset, strict=True)]
        rows.append((a, m))
    return rows


def interleave(rows):
    out = b""
    for a, m in rows:
        for j in range(3):
            out += f32(a[j], m[j])
    return out


def seeds():
    s = {}
    rows = device_rows(12)
    s["compass"] = {
        "ned_rows": u8(0) + interleave(rows),
        "win8_rows": u8(2) + interleave(rows),
        "calibrated": u8(1 | 4)
        + f32(*V)
        + f32(0.8, 0.05, 0, 0.05, 1.25, 0, 0, 0, 1.0)
        + interleave(device_rows(6, V)),
        "edge_rows": u8(0)
        + interleave(
            [
                ([0, 0, 1], [1e20, 0, 1e20]),
                ([1, 0, 1e-40], [1, 0, 0]),
                ([0, 0, 0], [20, 0, 40]),
                ([math.nan, 0, 1], [20, 0, 40]),
            ]
        ),
    }
    poses = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            poses += [sign if c == axis else 0.01 * c for c in range(3)]
    s["hal"] = {
        "solve_accel": u8(1) + f32(*poses),
        "solve_mag_offset": u8(1 | 8) + f32(*[p * 40.0 + 100.0 for p in poses]),
        "detect_log": u8(0) + interleave(device_rows(20)),
        "detect_still": u8(0) + interleave([(G, B)] * 5),
    }
    noisy = f32(50.0, 50.0, *V, 1.2, 0.05, 0, 0.05, 0.9, 0, 0, 0, 1.05, 4096.0, 10.0, 0.005, 0.3)
    s["sim"] = {
        "default_euler": u8(0, 0) + u32(1, 2) + u8(5),
        "noisy_uniform_win8": u8(2 | 4, 20) + noisy + u32(7, 9) + u8(70),
        "angles_android": u8(1 | 0x40, 0)
        + u32(3, 4)
        + u8(3)
        + f32(10, 20, 30, -89.9, 179.9, 359.9, 1e5, -1e5, 0),
    }
    s["compat"] = {
        "ned_identity": u8(1, 0) + f32(*V) + u32(12345),
        "win8_soft_iron": u8(3, 1 | 4 | 8)
        + f32(1.2, 0.05, 0, 0.05, 0.9, 0, 0, 0, 1.05)
        + f32(*V)
        + f32(45.0, -30.0)
        + u32(99),
        "singular": u8(2, 1) + f32(1, 0, 0, 1, 0, 0, 0, 0, 1) + f32(0, 0, 0) + u32(1),
    }
    sphere = b"".join(f32(*m) for _, m in device_rows(30, V))
    s["magcal"] = {
        "ten_slices7": u8(2) + u8(7) + sphere,
        "four_field_refine": u8(0 | 4 | 8) + f32(50.0) + u8(1) + sphere,
        "seven_one_slice": u8(1) + u8(0) + sphere,
    }
    aided = b""
    for i, (a, m) in enumerate(device_rows(30, V)):
        for j in range(3):
            aided += f32(m[j], a[j])
        aided += u8(1 if i % 5 else 0)
    s["aided"] = {
        "ten_static": u8(2) + u8(3) + aided,
        "four_rotation": u8(0 | 4) + u8(0) + aided,
        "tolerances": u8(1 | 8) + f32(0.05, 0.01) + u8(2) + aided[: 25 * 12],
    }
    blob = bytearray(b"ECMC" + bytes([1, 0, 76, 0, 10, 1, 0, 0]))
    blob += f32(*V) + f32(0.8, 0.05, 0, 0.05, 1.25, 0, 0, 0, 1.0) + f32(50.0, 49.0, 1.5)
    blob += u32(zlib.crc32(bytes(blob)))
    stream = b"".join(f32(*m) for _, m in device_rows(40, V))
    s["online_restore"] = {
        "valid_blob": u8(0) + bytes(blob) + f32(20, 5, 40) + stream[:240],
        "patched_random": u8(3) + bytes(range(76)) + f32(1, 2, 3),
        "valid_huge_w": u8(2)
        + bytes(blob[:24])
        + f32(1e30, 0, 0, 0, 1e30, 0, 0, 0, 1e30)
        + bytes(blob[60:]),
    }
    s["online_update"] = {
        "turning_device": u8(0, 16, 24, 10, 20) + stream,
        "timed_huge": u8(2, 0, 8, 4, 4)
        + b"".join(f32(*m, 0.01 * i) for i, (_, m) in enumerate(device_rows(12, V)))
        + f32(0, 0, 3e38, 1.0, 0, 0, 3.3e38, 2.0, 0, 0, 1, 3.0),
        "float_settings": u8(1, 0, 4, 4, 8) + f32(5.0, 1.0, 100.0, 10.0) + stream[:360],
    }
    six = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            six += [1.02 * sign + 0.03 if c == axis else 0.01 * c - 0.02 for c in range(3)]
    still = b"".join(f32(*body(rotation(i), G)) for i in range(40))
    s["accelcal"] = {
        "six_poses": u8(1) + f32(*six),
        "six_poses_counts": u8(1) + f32(*[4096.0 * v + 100.0 for v in six]),
        "six_poses_huge": u8(1)
        + f32(
            *(
                [3.39615136e38] * 6
                + [-25443.248, -25443.387, -25443.387, 1.78e-4, 0.0268, 7.25e-41]
                + [0.0] * 6
            )
        ),
        "fit_ten_sphere": u8(0) + still,
        "fit_seven_sphere": u8(2) + still,
    }
    return s


def main():
    for target, files in seeds().items():
        d = os.path.join(ROOT, target)
        os.makedirs(d, exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(d, name), "wb") as fh:
                fh.write(data)


if __name__ == "__main__":
    main()
