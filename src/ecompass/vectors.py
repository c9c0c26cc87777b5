"""A scenario as a C header of const test vectors for firmware unit tests."""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ecompass.compass import attitude
from ecompass.errors import InputError
from ecompass.exports import c_float_literal
from ecompass.scenarios import Scenario
from ecompass.validate import ecompass_inputs, to_counts


def c_identifier(name: str) -> str:
    """The C prefix of a scenario's names: its ASCII letters and digits
    upper-cased, each run of anything else one underscore, none at the ends;
    V_ before a leading digit or when nothing is left. So always a valid
    identifier and never one C reserves by its underscores (_X, __x);
    "ned-euler" gives NED_EULER. Distinct names can share a prefix ("a-b",
    "A_B"): one header per test file, or names that differ in letters."""
    ident = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").upper()
    return ident if ident[:1].isalpha() else "V_" + ident if ident else "V"


def c_comment_text(text: str) -> str:
    """``text`` safe inside a C block comment: printable ASCII kept, any
    other character as \\uXXXX, and '*/' and '/*' broken by a backslash, so
    the comment can neither end early nor nest (-Wcomment)."""
    out = "".join(
        c if " " <= c <= "~" else f"\\u{ord(c):04x}" if ord(c) < 0x10000 else f"\\U{ord(c):08x}"
        for c in text
    )
    return out.replace("*/", "*\\/").replace("/*", "/\\*")


def _rows(a: ArrayLike, fmt: Callable[[float], str]) -> str:
    return ",\n".join("    {" + ", ".join(fmt(x) for x in row) + "}" for row in np.atleast_2d(a))


#: Largest n: every sample becomes C source (about 200 bytes); firmware
#: test vectors need tens, and 10^8 would run for minutes.
MAX_N = 10_000


def export_header(s: Scenario, n: int) -> str:
    """The first n samples (1 <= n <= MAX_N) of scenario ``s``: inputs
    (accel_g, calibrated mag_ut, counts) and the expected outputs of the
    truth (heading, roll, pitch) and of ecompass's eCompass (status), as C
    arrays."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_N:
        raise InputError(f"n: expected an integer in [1, {MAX_N}], got {n!r}")
    sim, accel, mag = ecompass_inputs(s, n)
    n = len(accel)
    att = attitude(s.frame, accel, mag)
    ident = c_identifier(s.name)
    frame = {"ned": "EC_FRAME_NED", "android": "EC_FRAME_ANDROID", "win8": "EC_FRAME_WIN8"}[s.frame]
    where = (
        f"orientations {s.orientations}"
        if s.motion is None
        else f"motion {s.motion} at {s.odr_hz:g} Hz"
    )
    parts = [p for p in (s.preset, s.accel_preset, s.mag_preset) if p]
    if parts:  # the datasheet noise, LSB and range act on top of the sigmas below
        where += f", preset {'+'.join(parts)}"
    heading = ", ".join(c_float_literal(x) for x in sim.heading_deg[:n])
    roll = ", ".join(c_float_literal(x) for x in sim.roll_deg[:n])
    pitch = ", ".join(c_float_literal(x) for x in sim.pitch_deg[:n])
    status = ", ".join(str(int(x)) for x in np.atleast_1d(att.status))
    return f"""/* Test vectors exported by `ecompass export-vectors` from scenario
 * "{c_comment_text(s.name)}" ({s.frame}, {where}, seed {s.seed}, B {s.field_ut:g} uT,
 * inclination {s.inclination_deg:g} deg, accel noise {s.accel_noise_g:g} g, mag noise
 * {s.mag_noise_ut:g} uT). Inputs: accelerometer (g) and calibrated magnetometer (uT) in
 * the frame's convention, and their counts ({s.counts_per_g:g}/g, {s.counts_per_ut:g}/uT).
 * Expected: the simulation's true heading, roll and pitch (deg), and the status
 * ecompass's eCompass reports (0 = ok). Compare angles modulo 360. */
#ifndef {ident}_VECTORS_H
#define {ident}_VECTORS_H

#include <stdint.h>

#include "ecompass/frame.h"

#define {ident}_N {n}
static const ec_frame {ident}_FRAME = {frame};
static const float {ident}_ACCEL_G[{n}][3] = {{
{_rows(accel, c_float_literal)}
}};
static const float {ident}_MAG_UT[{n}][3] = {{
{_rows(mag, c_float_literal)}
}};
static const int16_t {ident}_ACCEL_COUNTS[{n}][3] = {{
{_rows(to_counts(accel, s.counts_per_g), str)}
}};
static const int16_t {ident}_MAG_COUNTS[{n}][3] = {{
{_rows(to_counts(mag, s.counts_per_ut), str)}
}};
static const float {ident}_HEADING_DEG[{n}] = {{{heading}}};
static const float {ident}_ROLL_DEG[{n}] = {{{roll}}};
static const float {ident}_PITCH_DEG[{n}] = {{{pitch}}};
static const uint8_t {ident}_STATUS[{n}] = {{{status}}};

#endif
"""
