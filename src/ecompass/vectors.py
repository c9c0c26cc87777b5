"""A scenario as a C header of const test vectors for firmware unit tests."""
from __future__ import annotations

import re

import numpy as np

from ecompass.compass import attitude
from ecompass.scenarios import Scenario
from ecompass.exports import _cf
from ecompass.validate import _band_angles, _simulate, _truth_calibration


def _rows(a, fmt):
    return ",\n".join("    {" + ", ".join(fmt(x) for x in row) + "}" for row in np.atleast_2d(a))


def export_header(s: Scenario, n: int) -> str:
    """The first n samples of scenario ``s``: inputs (accel_g, calibrated
    mag_ut, counts) and the expected outputs of the truth (heading, roll,
    pitch) and of ecompass's eCompass (status), as C arrays."""
    rng = np.random.default_rng(s.seed)
    if s.orientations in ("gimbal_band", "upside_down", "tilt60"):
        r, p, y = _band_angles(s, rng)
        sim = _simulate(s, roll_deg=r[:n], pitch_deg=p[:n], yaw_deg=y[:n])
    else:
        from dataclasses import replace
        sim = _simulate(replace(s, n=max(n, 10)))
    n = min(n, len(sim))
    v, w = _truth_calibration(s)
    mag = ((sim.mag_ut[:n].astype(np.float64) - v) @ np.linalg.inv(w).T).astype(np.float32)
    accel = sim.accel_g[:n]
    att = attitude(s.frame, accel, mag)
    ident = re.sub(r"[^A-Za-z0-9]", "_", s.name).upper()
    frame = {"ned": "EC_FRAME_NED", "android": "EC_FRAME_ANDROID", "win8": "EC_FRAME_WIN8"}[s.frame]
    return f"""/* Test vectors exported by `ecompass export-vectors` from scenario
 * "{s.name}" ({s.frame}, orientations {s.orientations}, seed {s.seed}, B {s.field_ut:g} uT,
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
{_rows(accel, _cf)}
}};
static const float {ident}_MAG_UT[{n}][3] = {{
{_rows(mag, _cf)}
}};
static const int16_t {ident}_ACCEL_COUNTS[{n}][3] = {{
{_rows(np.clip(np.rint(accel * s.counts_per_g), -32768, 32767).astype(int), str)}
}};
static const int16_t {ident}_MAG_COUNTS[{n}][3] = {{
{_rows(np.clip(np.rint(mag * s.counts_per_ut), -32768, 32767).astype(int), str)}
}};
static const float {ident}_HEADING_DEG[{n}] = {{{", ".join(_cf(x) for x in sim.heading_deg[:n])}}};
static const float {ident}_ROLL_DEG[{n}] = {{{", ".join(_cf(x) for x in sim.roll_deg[:n])}}};
static const float {ident}_PITCH_DEG[{n}] = {{{", ".join(_cf(x) for x in sim.pitch_deg[:n])}}};
static const uint8_t {ident}_STATUS[{n}] = {{{", ".join(str(int(x)) for x in att.status)}}};

#endif
"""
