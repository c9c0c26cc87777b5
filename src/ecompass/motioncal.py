"""MotionCal's calibration packet (68 bytes, CRC-16/MODBUS) and the check
of the board's ``Cal1:``/``Cal2:`` echo (docs/references.md section 8),
so firmware that already stores MotionCal's packet takes ours unchanged."""

from __future__ import annotations

import struct
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

PACKET_BYTES = 68
SIGNATURE = bytes((117, 84))
#: The echo is printed as decimals; float32 printed to a few digits.
ECHO_TOLERANCE = 2e-3


def crc16(data: bytes) -> int:
    """CRC-16/MODBUS: reflected 0x8005 (0xA001), initial 0xFFFF."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def packet(hard_iron_ut: ArrayLike, field_ut: float, inv_soft_iron: ArrayLike) -> bytes:
    """The 68-byte packet: signature, accel and gyro offsets (0), V, B and
    the six distinct entries of the symmetric W^-1, then the CRC."""
    w = np.asarray(inv_soft_iron, dtype=np.float64).reshape(3, 3)
    values = (
        [0.0] * 6
        + [float(v) for v in np.asarray(hard_iron_ut, dtype=np.float64).reshape(3)]
        + [float(field_ut)]
        + [w[0, 0], w[1, 1], w[2, 2], w[0, 1], w[0, 2], w[1, 2]]
    )
    body = SIGNATURE + struct.pack("<16f", *values)
    return body + struct.pack("<H", crc16(body))


def _f32(v: float) -> float:
    """v as the float32 the board holds."""
    return float(np.float32(v))


def expected_echo(
    hard_iron_ut: ArrayLike, field_ut: float, inv_soft_iron: ArrayLike
) -> tuple[list[float], list[float]]:
    """(Cal1 values, Cal2 values) the board should print after storing the
    packet, as the float32 it received."""
    w = np.asarray(inv_soft_iron, dtype=np.float64).reshape(3, 3)
    sym = [w[0, 0], w[0, 1], w[0, 2], w[0, 1], w[1, 1], w[1, 2], w[0, 2], w[1, 2], w[2, 2]]
    v = np.asarray(hard_iron_ut, dtype=np.float64).reshape(3)
    cal1 = [0.0] * 6 + [_f32(x) for x in v] + [_f32(field_ut)]
    return cal1, [_f32(x) for x in sym]


EchoTag = Literal["Cal1", "Cal2"]


def parse_echo(line: str) -> tuple[EchoTag, list[float]] | None:
    """('Cal1', values) or ('Cal2', values) of an echo line, else None."""
    text = line.strip()
    shapes: tuple[tuple[EchoTag, int], ...] = (("Cal1", 10), ("Cal2", 9))
    for tag, count in shapes:
        if text.startswith(tag + ":"):
            try:
                vals = [float(f) for f in text[len(tag) + 1 :].split(",")]
            except ValueError:
                return None
            return (tag, vals) if len(vals) == count else None
    return None


def echo_mismatch(tag: str, got: list[float], want: list[float]) -> str | None:
    """None when the echo matches, else which entries differ (a NaN or an
    infinity never matches: the test is "within", which NaN fails)."""
    if len(got) != len(want):
        return f"{tag}: {len(got)} values, expected {len(want)}"
    bad = [
        f"{tag}[{i}] {g:g} != {w:g}"
        for i, (g, w) in enumerate(zip(got, want, strict=True))
        if not abs(g - w) <= ECHO_TOLERANCE * max(1.0, abs(w))
    ]
    return ", ".join(bad) if bad else None
