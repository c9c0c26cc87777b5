"""A calibration written in other tools' conventions (docs/references.md section 4).

Per format, the field it calibrates; what is printed:

- json: W^-1 (m - V); ecompass's JSON.
- c: W^-1 (m - V); a C header: an ec_calibration initialiser and arrays.
- fusion: S (m - h); x-io Fusion: softIronMatrix S = W^-1, hardIronOffset h = V.
- matlab: (D - b) A, row vectors; MATLAB magcal: A = (W^-1)^T, b = V^T.
- ardupilot: S (m + OFS), milligauss; COMPASS_OFS_* = -10 V, COMPASS_DIA_* /
  ODI_* from S = W^-1 (symmetric).

An accelerometer calibration (``AccelCalibration``: a = K (r - b), g) goes
where the tool has a place for it, in the axes and signs of the readings it
was fitted to (after any --accel-hal); per format, what is printed:

- json: ecompass's JSON.
- c: an ec_accelcal_result initialiser (ec_accelcal_apply) and
  EC_ACCEL_OFFSET_G / EC_ACCEL_GAIN arrays.
- fusion: FusionCalibrationInertial(r, M, s, o) = M (s o (r - o)): o = b,
  s = diag K, M = K diag(K)^-1.
- ardupilot: INS_ACCOFFS_* = 9.80665 b (m/s^2, subtracted), INS_ACCSCAL_* =
  diag K (multiplied): per-axis only, so a cross-axis fit is refused.
- matlab: refused: magcal is a magnetometer calibration; MATLAB has no
  accelerometer counterpart to fill.

MotionCal's packet (``ecompass.motioncal``) has three accelerometer slots,
an offset in units its firmware defines and no scale: no place for K, so
``--send`` keeps MotionCal's zeros there.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ecompass.errors import InputError

if TYPE_CHECKING:
    from ecompass.accelcal import AccelCalibration
    from ecompass.magcal import CalibrationResult


def _f(x: float) -> str:
    """Enough digits to read back the same float32."""
    return f"{float(x):.9g}"


def c_float_literal(x: float) -> str:
    """A C float literal: 40 -> 40.0f (a bare 40f is not C)."""
    text = _f(x)
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text + "f"


def _pct(x: float | None) -> str:
    """A quality figure in percent for a comment; None (not measured: a
    restored online calibration) as unknown."""
    return "unknown" if x is None else f"{_f(x)} %"


def _c_rows(m: Iterable[Iterable[float]]) -> str:
    """A 3x3 matrix as C initialiser rows, one a line."""
    return ",\n    ".join("{" + ", ".join(c_float_literal(x) for x in row) + "}" for row in m)


def _c_figure(x: float) -> str:
    """A figure for a C initialiser; a non-finite one (unknown) as 0."""
    return c_float_literal(x) if np.isfinite(x) else "0.0f /* unknown */"


def _c_header(title: str, guard: str, include: str, body: str) -> str:
    """A C header: its title comment, include guard and the core's header."""
    return (
        f"/* {title} */\n#ifndef {guard}\n#define {guard}\n\n"
        f'#include "ecompass/{include}"\n\n{body}\n#endif\n'
    )


def to_c(cal: CalibrationResult) -> str:
    v, w = cal.hard_iron_ut, cal.inv_soft_iron
    rows = _c_rows(w)
    return _c_header(
        "Magnetic calibration from ecompass calibrate: Bc = W^-1 (Bp - V).",
        "ECOMPASS_CALIBRATION_CONSTANTS_H",
        "compass.h",
        f"/* model {cal.model}, B = {_f(cal.field_ut)} uT, fit error {_pct(cal.fit_error_pct)}, "
        f"coverage {_pct(cal.coverage_pct)}, accepted {str(bool(cal.accepted)).lower()} */\n"
        f"#define EC_CAL_FIELD_UT {c_float_literal(cal.field_ut)}\n"
        "static const ec_calibration EC_CAL = {\n"
        f"    {{{', '.join(c_float_literal(x) for x in v)}}},\n"
        f"    {{{{\n    {rows}}}}}\n}};\n",
    )


def to_fusion(cal: CalibrationResult) -> str:
    v, w = cal.hard_iron_ut, cal.inv_soft_iron
    flat = ", ".join(c_float_literal(x) for x in w.reshape(9))
    return (
        "/* x-io Fusion: calibrated = FusionModelMagnetic(m, softIronMatrix, hardIronOffset)"
        " = S (m - h) */\n"
        f"const FusionMatrix softIronMatrix = {{{flat}}};\n"
        f"const FusionVector hardIronOffset = {{{', '.join(c_float_literal(x) for x in v)}}};\n"
    )


def to_matlab(cal: CalibrationResult) -> str:
    a = cal.inv_soft_iron.T
    rows = "; ".join(" ".join(_f(x) for x in row) for row in a)
    return (
        "% MATLAB magcal convention: C = (D - b) * A, D and b row vectors (uT)\n"
        f"A = [{rows}];\n"
        f"b = [{' '.join(_f(x) for x in cal.hard_iron_ut)}];\n"
    )


def to_ardupilot(cal: CalibrationResult) -> str:
    s = cal.inv_soft_iron
    if not np.allclose(s, s.T, atol=1e-6):
        raise InputError("ardupilot: its soft-iron matrix is symmetric; this W^-1 is not")
    ofs = -10.0 * cal.hard_iron_ut  # mGauss, added before S
    lines = [f"COMPASS_OFS_{a} {_f(o)}" for a, o in zip("XYZ", ofs, strict=True)]
    lines += [f"COMPASS_DIA_{a} {_f(s[k, k])}" for k, a in enumerate("XYZ")]
    lines += [
        f"COMPASS_ODI_X {_f(s[0, 1])}",
        f"COMPASS_ODI_Y {_f(s[0, 2])}",
        f"COMPASS_ODI_Z {_f(s[1, 2])}",
    ]
    return (
        "# ArduPilot AP_Compass: calibrated = S (m + OFS), milligauss (1 uT = 10 mGauss)\n"
        + "\n".join(lines)
        + "\n"
    )


#: ArduPilot's GRAVITY_MSS: its accelerometer offsets are in m/s^2.
GRAVITY_MSS = 9.80665


def _reason_bits(reasons: Iterable[str]) -> int:
    from ecompass import _core
    from ecompass.accelcal import REASON_BITS

    names = {_core.accelcal_reason_str(b): b for b in REASON_BITS}
    bits = 0
    for r in reasons:
        bits |= names.get(r, 0)
    return bits


def accel_to_c(cal: AccelCalibration) -> str:
    b, k = cal.offset_g, cal.gain
    rows = _c_rows(k)
    return _c_header(
        "Accelerometer calibration from ecompass calibrate --sensor accel: a = K (r - b), g.",
        "ECOMPASS_ACCEL_CALIBRATION_CONSTANTS_H",
        "accelcal.h",
        f"/* model {cal.model}, fit error {_f(cal.fit_error_pct)} %, coverage "
        f"{_f(cal.coverage_pct)} %, accepted {str(bool(cal.accepted)).lower()} */\n"
        "static const ec_accelcal_result EC_ACCEL_CAL = {\n"
        f"    {int(cal.model)},\n"
        f"    {{{', '.join(c_float_literal(x) for x in b)}}},\n"
        f"    {{{{\n    {rows}}}}},\n"
        f"    {_c_figure(cal.fit_error_pct)}, {_c_figure(cal.coverage_pct)}, "
        f"{int(cal.n_samples)}u, {_reason_bits(cal.reasons)}u\n}};\n\n"
        "/* The same numbers as plain arrays: b (g) and K (row by row). */\n"
        "static const float EC_ACCEL_OFFSET_G[3] = "
        f"{{{', '.join(c_float_literal(x) for x in b)}}};\n"
        f"static const float EC_ACCEL_GAIN[3][3] = {{\n    {rows}}};\n",
    )


def accel_to_fusion(cal: AccelCalibration) -> str:
    k = cal.gain
    s = np.diag(k).copy()
    m = k / s[None, :]  # K = M diag(s): Fusion scales first, then mixes
    flat = ", ".join(c_float_literal(x) for x in m.reshape(9))
    return (
        "/* x-io Fusion: calibrated accelerometer (g) = FusionCalibrationInertial(a, "
        "accelerometerMisalignment, accelerometerSensitivity, accelerometerOffset)"
        " = M (s o (a - o)), a in the axes and signs the calibration was fitted to */\n"
        f"const FusionMatrix accelerometerMisalignment = {{{flat}}};\n"
        "const FusionVector accelerometerSensitivity = "
        f"{{{', '.join(c_float_literal(x) for x in s)}}};\n"
        "const FusionVector accelerometerOffset = "
        f"{{{', '.join(c_float_literal(x) for x in cal.offset_g)}}};\n"
    )


def accel_to_ardupilot(cal: AccelCalibration) -> str:
    k = cal.gain
    off = k - np.diag(np.diag(k))
    cross = float(np.max(np.abs(off) / np.abs(np.diag(k))[:, None]))
    if cross > 1e-6:
        raise InputError(
            f"--format ardupilot: INS_ACCSCAL holds a per-axis scale only; this "
            f"model {cal.model} fit has cross-axis terms up to {100 * cross:.2g} % "
            "(fit --model 7, or use json, c or fusion)"
        )
    lines = [
        f"INS_ACCOFFS_{a} {_f(GRAVITY_MSS * o)}" for a, o in zip("XYZ", cal.offset_g, strict=True)
    ]
    lines += [f"INS_ACCSCAL_{a} {_f(k[i, i])}" for i, a in enumerate("XYZ")]
    return (
        "# ArduPilot AP_InertialSensor: calibrated = INS_ACCSCAL * (a - INS_ACCOFFS), m/s^2, "
        "a the sensor's specific force in its sensor frame (negate INS_ACCOFFS if the "
        "fitted readings were sign-flipped)\n" + "\n".join(lines) + "\n"
    )


ACCEL_FORMATS: dict[str, Callable[[AccelCalibration], str]] = {
    "json": lambda cal: cal.to_json(),
    "c": accel_to_c,
    "fusion": accel_to_fusion,
    "ardupilot": accel_to_ardupilot,
}
#: Formats whose tool has no place for an accelerometer calibration: why.
NO_ACCEL_PLACE = {
    "matlab": "MATLAB's magcal (A, b) is a magnetometer calibration and MATLAB has no "
    "accelerometer counterpart to fill (use json, c, fusion or ardupilot)",
}


FORMATS: dict[str, Callable[[CalibrationResult], str]] = {
    "json": lambda cal: cal.to_json(),
    "c": to_c,
    "fusion": to_fusion,
    "matlab": to_matlab,
    "ardupilot": to_ardupilot,
}


#: How each format starts a comment line (JSON carries "accepted" itself).
_COMMENT = {
    "c": ("/* ", " */"),
    "fusion": ("/* ", " */"),
    "matlab": ("% ", ""),
    "ardupilot": ("# ", ""),
}


def check_accel_format(fmt: str) -> None:
    """InputError naming ``fmt`` and why, when its tool has no place for an
    accelerometer calibration."""
    if fmt in NO_ACCEL_PLACE:
        raise InputError(
            f"--format {fmt}: no place for an accelerometer calibration: {NO_ACCEL_PLACE[fmt]}"
        )


def export(cal: object, fmt: str) -> str:
    """The calibration (magnetometer, or an AccelCalibration) as text in
    format ``fmt`` (a key of FORMATS). A fit that was not accepted says so
    in the file's first line; one with no numbers (a failed fit), or an
    accelerometer calibration in a format without a place for it, raises
    InputError."""
    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise InputError(f"format: unknown {fmt!r:.40} (expected {', '.join(FORMATS)})")
    from ecompass.accelcal import AccelCalibration
    from ecompass.magcal import CalibrationResult

    if not isinstance(cal, (AccelCalibration, CalibrationResult)):
        raise InputError(
            f"cal: expected a CalibrationResult or an AccelCalibration, got {type(cal).__name__}"
        )
    accel = isinstance(cal, AccelCalibration)
    numbers: tuple[ArrayLike, ArrayLike] = (
        (cal.offset_g, cal.gain)
        if isinstance(cal, AccelCalibration)
        else (cal.hard_iron_ut, cal.inv_soft_iron)
    )
    if not all(np.all(np.isfinite(x)) for x in numbers):
        raise InputError(f"no calibration to export ({', '.join(getattr(cal, 'reasons', []))})")
    if accel:
        check_accel_format(fmt)
    text = ACCEL_FORMATS[fmt](cal) if isinstance(cal, AccelCalibration) else FORMATS[fmt](cal)
    if fmt in _COMMENT and not getattr(cal, "accepted", True):
        start, end = _COMMENT[fmt]
        text = (
            f"{start}NOT ACCEPTED ({', '.join(cal.reasons)}): do not use without "
            f"checking{end}\n" + text
        )
    return text
