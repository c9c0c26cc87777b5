"""``ecompass inspect``: a first look at a log before anything else.

Everything here is a report on figures the rest of the package computes
(calibrate, dip_figures, hal.detect, the core's static test); the only new
judgements are the checks below, each with its reason in docs/logs.md:

- units: stated (header or option); else the magnitudes suggest every
  unit (and counts scale) that puts them where an Earth-bound sensor reads,
  the first used for the figures, and the check fails; counts read at a
  default scale that puts them elsewhere fail it too, naming the option;
- saturation: at most 5 % of the rows (calibrate's own limit);
- calibration: the fit is accepted (coverage, fit error, dip spread...);
- convention (with a frame and a hemisphere): the sign of a.B over the
  static rows is the frame's (+ for gravity-positive ned and win8 in the
  north); if not, the remap and the command that make it agree;
- axes: hal detect finds the identity relative mapping, determined;
- expected field (with a place, WMM2025): the fitted |B| within
  EXPECTED_FIELD_PCT of the model's and the calibrated static dip within
  EXPECTED_DIP_DEG of its inclination (magnitudes: the sign is the
  convention check's).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol, SupportsFloat

import numpy as np
from numpy.typing import NDArray

from ecompass._arrays import as_float32
from ecompass.errors import InputError
from ecompass.hal import negate_mapping
from ecompass.logs import Log, Recognised
from ecompass.magcal import MAX_DIP_STD_DEG

if TYPE_CHECKING:
    from ecompass.magcal import CalibrationResult

#: calibrate()'s saturation limit (magcal.SATURATED_LIMIT), in percent.
MAX_SATURATED_PCT = 5.0
#: "already calibrated": the raw |B| spread within this factor and margin
#: of the calibrated one, and the raw static dip spread within DIP_MARGIN.
CALIBRATED_FACTOR, CALIBRATED_MARGIN_PCT, CALIBRATED_DIP_MARGIN_DEG = 1.5, 0.5, 0.5
_UNIT_OPTION = {"accel": "--accel-unit", "mag": "--mag-unit"}
_SHOWN = {"ut": "uT", "nt": "nT", "mgauss": "mGauss"}
#: Between NED axes (forward, right, down) and ENU ones (right, forward, up)
#: the remap is +y,+x,-z either way; a change of accelerometer convention
#: negates the accelerometer on top.
_NED_ENU = ["+y", "+x", "-z"]
#: How far the log's field may stray from the model's before the check
#: fails. Not a precision test (WMM2025's own error is ~0.15 uT and ~0.2 deg;
#: crustal anomalies and buildings move a few percent and a degree or two):
#: it catches a wrong unit or scale (factors of 10, 100, 1000) and a strong
#: local field (a steel desk, a magnet) that a calibration would absorb.
EXPECTED_FIELD_PCT, EXPECTED_DIP_DEG = 20.0, 5.0

#: One advice text with its priority (0 first: the step that fixes the others).
_Advice = list[tuple[int, str]]


class ExpectedField(Protocol):
    """The field a place should have (an ecompass.GeoField, or anything
    with these attributes; declination_deg is read when it is there)."""

    @property
    def field_ut(self) -> SupportsFloat: ...
    @property
    def inclination_deg(self) -> SupportsFloat: ...


def _remap(frame: str, az_median: float) -> tuple[list[str], list[str]]:
    """(accel_hal, mag_hal) that make a log of the other convention read in
    ``frame``: from an Android-like board (ENU, acceleration-positive) into
    NED or Windows 8, or from a NED-like (z down) or Windows 8-like (z up)
    board into Android. The board's axes are assumed to be that other
    frame's (a board turned in its mounting, NWU say, needs docs/logs.md's
    table: the readings cannot show a turn about the vertical)."""
    if frame == "ned":  # the log is acceleration-positive: an ENU board
        return negate_mapping(_NED_ENU), _NED_ENU
    if frame == "win8":  # same axes as Android, the other convention
        return ["-x", "-y", "-z"], ["+x", "+y", "+z"]
    # android: a gravity-positive log, z down when flat (+1 g) is NED-like
    if az_median > 0:
        return negate_mapping(_NED_ENU), _NED_ENU
    return ["-x", "-y", "-z"], ["+x", "+y", "+z"]


def inspect(
    log: Log,
    *,
    frame: str | None = None,
    hemisphere: str | None = None,
    command_input: str = "LOG",
    read_options: str = "",
    expected: ExpectedField | None = None,
) -> dict[str, Any]:
    """The report of ``ecompass inspect`` as a dict (JSON-ready). Figures
    that cannot be computed (a constant or empty log) are None, never a
    NumPy warning. ``expected``: the field the place should have (an
    ecompass.GeoField, or anything with field_ut and inclination_deg), to
    compare the log's with."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        report = _inspect(log, frame, hemisphere, command_input, read_options)
    if expected is not None:
        _compare_expected(report, expected)
    return report


def _compare_expected(report: dict[str, Any], expected: ExpectedField) -> None:
    """The 'expected field' check: the log's fitted |B| and calibrated
    static dip against the model's F and I."""
    f = report.get("figures", {})
    want_b, want_i = float(expected.field_ut), float(expected.inclination_deg)
    b, dip = f.get("field_ut"), f.get("dip_deg")
    out: dict[str, Any] = {
        "field_ut": want_b,
        "inclination_deg": want_i,
        "declination_deg": _f(getattr(expected, "declination_deg", None)),
        "log_field_ut": b,
        "log_dip_deg": dip,
    }
    parts, ok = [], True
    if b is not None:
        out["field_deviation_pct"] = 100.0 * (b - want_b) / want_b
        good = abs(out["field_deviation_pct"]) <= EXPECTED_FIELD_PCT
        ok &= good
        parts.append(
            f"|B| {b:.1f} uT against {want_b:.1f} uT ({out['field_deviation_pct']:+.0f} %)"
        )
    if dip is not None:
        out["dip_deviation_deg"] = abs(dip) - abs(want_i)
        good = abs(out["dip_deviation_deg"]) <= EXPECTED_DIP_DEG
        ok &= good
        parts.append(f"|dip| {abs(dip):.1f} deg against {abs(want_i):.1f} deg")
    if not parts:
        ok = False
        parts.append("no field or dip could be measured")
    report["expected"] = out
    report["checks"].append({"name": "expected_field", "ok": bool(ok), "detail": "; ".join(parts)})
    if not ok:
        report["usable"] = False
        if report["next_step"].startswith("ready"):
            report["next_step"] = (
                "the log's field is not the place's: check the magnetometer's "
                "unit and scale (--mag-unit, --counts-per-ut), and record "
                "away from iron and magnets"
            )


def _inspect(
    log: Log, frame: str | None, hemisphere: str | None, command_input: str, read_options: str
) -> dict[str, Any]:
    from ecompass.magcal import calibrate, dip_figures

    checks: list[dict[str, Any]] = []
    advice: _Advice = []
    units: dict[str, Any] = {}
    arrays: dict[str, np.ndarray | None] = {"accel": log.accel, "mag": log.mag}
    suggested_opts: list[str] = []
    for sensor in ("accel", "mag"):
        rec = log.recognised.get(sensor)
        if rec is None:
            continue
        if rec.get("unit") is None:
            options = _suggest_units(sensor, log.raw[sensor])
            units[sensor] = {
                "columns": rec["columns"],
                "unit": None,
                "suggested": options[0]["unit"] if options else None,
                "suggestions": [o["text"] for o in options],
            }
            if options:  # the figures below use the first; the check fails anyway
                arrays[sensor] = log.raw[sensor] * options[0]["factor"]
                suggested_opts.append(options[0]["option"])
        else:
            units[sensor] = {"columns": rec["columns"], "unit": rec["label"], "from": rec["from"]}
    missing_units = [s for s, u in units.items() if u["unit"] is None]
    if missing_units:
        detail = "; ".join(
            f"{s} ({','.join(units[s]['columns'])}): not stated, "
            + (
                ("the magnitudes suggest " + ", or ".join(units[s]["suggestions"]))
                if units[s]["suggestions"]
                else f"no unit puts the magnitudes in {_RANGE_TEXT[s]}: give {_UNIT_OPTION[s]}"
            )
            for s in missing_units
        )
        checks.append({"name": "units", "ok": False, "detail": detail})
        advice.append(
            (
                0,
                "state the units: "
                + "; ".join(
                    ", or ".join(units[s]["suggestions"]) or _UNIT_OPTION[s] for s in missing_units
                ),
            )
        )
    else:
        checks.append({"name": "units", "ok": True, "detail": "stated"})
    acc, mag = arrays["accel"], arrays["mag"]
    n = log.n_rows
    finite = np.ones(n, bool)
    for a in (acc, mag):
        if a is not None:
            finite &= np.all(np.isfinite(as_float32(a)), axis=1)
    sat = log.saturated if log.saturated is not None else np.zeros(n, bool)
    keep = finite & ~sat
    report: dict[str, Any] = {
        "file": log.source,
        "rows": n,
        "format": "Raw: lines"
        if log.raw_lines
        else f"{log.delimiter}-delimited, {'header' if log.header else 'no header'}",
        "dropped": {
            "empty_fields": log.n_empty,
            "nonfinite": int(np.count_nonzero(~finite)) - log.n_empty,
            "saturated": int(np.count_nonzero(sat & finite)),
        },
        "skipped_lines": {
            "comments": log.n_comments,
            "other_output": log.n_skipped,
            "malformed_raw": log.n_malformed,
        },
        "columns": units,
        "time": _time_figures(log),
    }
    sat_pct = 100.0 * float(np.count_nonzero(sat)) / n if n else 0.0
    report["saturated_pct"] = sat_pct
    checks.append(
        {
            "name": "saturation",
            "ok": sat_pct <= MAX_SATURATED_PCT,
            "detail": f"{sat_pct:.1f} % of the rows",
        }
    )
    if sat_pct > MAX_SATURATED_PCT:
        advice.append((3, "saturated readings: use a wider range or move away from magnets"))
    if mag is None:
        report.update(checks=checks, next_step=min(advice)[1] if advice else "", usable=False)
        return report
    b = mag[keep]
    a = acc[keep] if acc is not None else None
    figures: dict[str, Any] = {}
    if a is not None:
        static = _static_rows(a)
        figures["static_pct"] = 100.0 * float(static.mean()) if a.shape[0] else 0.0
    cal, refused_advice = None, None
    try:
        cal = calibrate(b, accel=a) if a is not None else calibrate(b)
    except InputError:
        try:
            cal = calibrate(b)
        except InputError as exc:
            figures["calibration_error"] = str(exc)
    norms = np.linalg.norm(b, axis=1)
    figures["raw_field_spread_pct"] = _spread_pct(norms)
    if cal is not None:
        figures.update(
            coverage_pct=_f(cal.coverage_pct),
            field_spread_pct=_f(cal.field_spread_pct),
            field_ut=_f(cal.fitted_field_ut),
        )
        report["calibration"] = {
            "model": cal.model,
            "accepted": bool(cal.accepted),
            "reasons": list(cal.reasons),
            "aided": bool(cal.aided),
            "hard_iron_ut": [_f(v) for v in cal.hard_iron_ut],
        }
        checks.append(
            {
                "name": "calibration",
                "ok": bool(cal.accepted),
                "detail": "accepted" if cal.accepted else "not accepted: " + ", ".join(cal.reasons),
            }
        )
        cov = figures["coverage_pct"]
        alone = None
        if not cal.accepted and cal.aided:  # would the magnetometer alone be accepted?
            try:
                alone = calibrate(b)
            except InputError:
                alone = None
            if alone is not None:
                report["calibration"]["magnetometer_only"] = {
                    "model": alone.model,
                    "accepted": bool(alone.accepted),
                    "reasons": list(alone.reasons),
                }
        if not cal.accepted:
            if alone is not None and alone.accepted:
                advice.append(
                    (
                        4,
                        "the aided calibration was not accepted ("
                        + ", ".join(cal.reasons)
                        + ") but the magnetometer-only fit is: the static test may "
                        "admit moving samples; calibrate --no-aided, or --static-window K on a "
                        "time-ordered log",
                    )
                )
            elif cov is not None and cov < 75:
                refused_advice = (
                    f"coverage {cov:.0f} %: turn the board through more "
                    "orientations, including upside down"
                )
            else:
                refused_advice = (
                    "calibration not accepted ("
                    + ", ".join(cal.reasons)
                    + "): record again away from iron, turning the board slowly"
                )
    if a is not None:
        for key, c in (("raw_dip_spread_deg", None), ("dip_spread_deg", cal)):
            dip: Mapping[str, float | None]
            try:
                dip = dip_figures(
                    a,
                    b,
                    calibration=c
                    if c is not None and np.all(np.isfinite(c.hard_iron_ut))
                    else None,
                )
            except InputError:
                dip = {"dip_std_deg": None, "dip_deg": None}
            figures[key] = _f(dip["dip_std_deg"])
        figures["dip_deg"] = _f(dip["dip_deg"])  # calibrated, gravity-positive sense
    if refused_advice is not None:
        raw_dip = figures.get("raw_dip_spread_deg")
        if raw_dip is not None and raw_dip <= MAX_DIP_STD_DEG:
            # No fit, but the raw dip is as steady as a calibrated
            # magnetometer's: the log cannot tell which, so both are named.
            refused_advice = (
                "no calibration from this log is accepted, and it cannot show whether the "
                f"magnetometer is calibrated already (raw static dip spread {raw_dip:.2f} deg, "
                f"within the {MAX_DIP_STD_DEG:g} deg a calibrated one shows; |B| spread "
                f"{figures['raw_field_spread_pct']:.2f} %). If it is, use it as it is: "
                + _heading_command(frame, None, read_options, command_input)
                + "; if not, "
                + refused_advice
            )
        advice.append((4, refused_advice))
    report["figures"] = figures
    _check_counts_scales(log, checks, advice, a, b, cal)
    report["already_calibrated"], report["already_calibrated_reason"] = _already_calibrated(
        figures, cal
    )
    if a is not None:
        report["convention"] = _convention(
            a,
            b,
            cal,
            frame,
            hemisphere,
            log,
            command_input,
            read_options + "".join(" " + o for o in suggested_opts),
        )
        conv = report["convention"]
        if conv.get("checked"):
            checks.append({"name": "convention", "ok": conv["agrees"], "detail": conv["detail"]})
            if not conv["agrees"] and "command" in conv:
                advice.append((1, "run: " + conv["command"]))
            elif not conv["agrees"]:  # nothing to measure the sign on: the recording
                advice.append(
                    (
                        4,
                        "the convention cannot be checked ("
                        + conv["detail"]
                        + "): record a log in which both sensors read, at rest "
                        "in several orientations",
                    )
                )
        report["axes"] = _axes(
            a,
            b,
            frame if conv.get("checked") else None,
            hemisphere if conv.get("checked") else None,
        )
        ax = report["axes"]
        ok = bool(ax.get("determined")) and ax.get("mag") == ["+x", "+y", "+z"]
        checks.append({"name": "axes", "ok": ok, "detail": ax.get("summary", "")})
        if not ok and ax.get("mag") and ax.get("determined"):
            advice.append(
                (
                    2,
                    "the magnetometer's axes do not line up with the accelerometer's: "
                    f"add --mag-hal {','.join(ax['mag'])}",
                )
            )
    report["checks"] = checks
    report["usable"] = all(c["ok"] for c in checks)
    # the first step that fixes the others: units, frame, axes, then the recording
    report["next_step"] = (
        min(advice)[1]
        if advice
        else (
            f"ready: ecompass calibrate{read_options} {command_input} -o cal.json, then "
            + _heading_command(frame, "cal.json", read_options, command_input)
        )
    )
    return report


def _heading_command(
    frame: str | None, calibration: str | None, read_options: str, command_input: str
) -> str:
    """The heading command for this log: the frame given, else FRAME to
    fill in."""
    return (
        f"ecompass heading --frame {frame or 'FRAME'}"
        + (f" --calibration {calibration}" if calibration else "")
        + f"{read_options} {command_input}"
    )


def _f(x: SupportsFloat | None) -> float | None:
    v = None if x is None else float(x)
    return v if v is not None and np.isfinite(v) else None


#: What a sensor reads on Earth, at rest: |a| within 30 % of 1 g (a log
#: that moves strays from it), and the field's |B| 20-70 uT (WMM2025's
#: range at the surface is about 22-67 uT).
ACCEL_RANGE_G, FIELD_RANGE_UT = (0.7, 1.4), (20.0, 70.0)
_RANGE_TEXT = {"accel": "0.7-1.4 g", "mag": "20-70 uT"}


def _magnitude(sensor: str, raw: np.ndarray) -> float | None:
    """The median |a|, or for the magnetometer the median |B - mean| (hard
    iron moves the centre: the spread about the mean stands for |B|)."""
    finite = raw[np.all(np.isfinite(raw), axis=1)] if raw is not None else np.zeros((0, 3))
    if not finite.size:
        return None
    if sensor == "mag":
        finite = finite - finite.mean(axis=0)
    m = float(np.median(np.linalg.norm(finite, axis=1)))
    return m if np.isfinite(m) and m > 0 else None


def _counts_range(m: float, sensor: str) -> tuple[float, float]:
    lo, hi = ACCEL_RANGE_G if sensor == "accel" else FIELD_RANGE_UT
    return m / hi, m / lo


def _suggest_units(sensor: str, raw: np.ndarray) -> list[dict[str, Any]]:
    """Every unit that puts the log's magnitude where an Earth-bound sensor
    reads (ACCEL_RANGE_G, FIELD_RANGE_UT), and counts when the readings are
    int16 integers, with the scales that would: the data cannot tell these
    apart, so all are listed. Each: unit, option, factor (to g or uT, the
    figures use the first) and text."""
    from ecompass.logs import ACCEL_UNITS, INT16_MAX, INT16_MIN, MAG_UNITS

    m = _magnitude(sensor, raw)
    if m is None:
        return []
    option = _UNIT_OPTION[sensor]
    table = ACCEL_UNITS if sensor == "accel" else MAG_UNITS
    lo, hi = ACCEL_RANGE_G if sensor == "accel" else FIELD_RANGE_UT
    out, seen = [], set()
    for unit, factor in table.items():
        if unit == "counts" or factor in seen or not lo <= m * factor <= hi:
            continue
        seen.add(factor)
        shown = _SHOWN.get(unit, unit)
        out.append(
            {
                "unit": shown,
                "option": f"{option} {shown}",
                "factor": factor,
                "text": f"{option} {shown}",
            }
        )
    finite = raw[np.all(np.isfinite(raw), axis=1)]
    integral = (
        bool(finite.size)
        and bool(np.all(finite == np.round(finite)))
        and bool(np.all((finite >= INT16_MIN) & (finite <= INT16_MAX)))
    )
    if integral:
        a, b = _counts_range(m, sensor)
        per = "g" if sensor == "accel" else "ut"
        mid = float(np.sqrt(a * b))  # the middle of the range, in ratio
        out.append(
            {
                "unit": "counts",
                "factor": 1.0 / mid,
                "option": f"{option} counts --counts-per-{per} {mid:.3g}",
                "text": f"{option} counts with --counts-per-{per} from {a:.3g} to {b:.3g} "
                f"(the sensor's datasheet gives it)",
            }
        )
    return out


def _check_counts_scales(
    log: Log,
    checks: list[dict[str, Any]],
    advice: _Advice,
    a: NDArray[np.float64] | None,
    b: NDArray[np.float64],
    cal: CalibrationResult | None,
) -> None:
    """Counts read at a default scale that puts |a| or |B| of the usable
    rows (a, b) where no Earth sensor reads fail the units check: the scale
    is the likely cause, not the recording (|B| from the fit when one is
    accepted)."""
    field = _f(cal.fitted_field_ut) if cal is not None and cal.accepted else None
    found = [
        m
        for m in (
            _counts_scale_check(log, "accel", _magnitude("accel", a) if a is not None else None),
            _counts_scale_check(log, "mag", field if field is not None else _magnitude("mag", b)),
        )
        if m
    ]
    if not found:
        return
    units = next(c for c in checks if c["name"] == "units")
    units["detail"] = "; ".join(([] if units["ok"] else [units["detail"]]) + found)
    units["ok"] = False
    advice.append((0, "state the scale: " + "; ".join(found)))


def _counts_scale_check(log: Log, sensor: str, magnitude: float | None) -> str | None:
    """When a sensor's counts were read at the default scale and put its
    magnitude (g or uT) outside where an Earth-bound sensor reads: what
    to say, naming the option and the scales that would fit."""
    rec: Recognised | dict[str, str] = log.recognised.get(sensor) or {}
    if (
        rec.get("unit") != "counts"
        or "default" not in str(rec.get("from", ""))
        or magnitude is None
    ):
        return None
    lo, hi = ACCEL_RANGE_G if sensor == "accel" else FIELD_RANGE_UT
    if lo <= magnitude <= hi:
        return None
    per, unit = ("g", "g") if sensor == "accel" else ("ut", "uT")
    from ecompass.logs import COUNTS_PER_G, COUNTS_PER_UT, RAW_COUNTS_PER_G, RAW_COUNTS_PER_UT

    default = (
        (RAW_COUNTS_PER_G if sensor == "accel" else RAW_COUNTS_PER_UT)
        if log.raw_lines
        else (COUNTS_PER_G if sensor == "accel" else COUNTS_PER_UT)
    )
    a, b = _counts_range(magnitude * default, sensor)
    what = "|a|" if sensor == "accel" else "|B|"
    return (
        f"{sensor} counts at the default {default:g} per {unit} give {what} "
        f"{magnitude:.3g} {unit}, outside {_RANGE_TEXT[sensor]}: give --counts-per-{per} "
        f"(from {a:.3g} to {b:.3g} puts it inside; the sensor's datasheet gives it)"
    )


def _spread_pct(norms: np.ndarray) -> float | None:
    norms = norms[np.isfinite(norms)]
    if norms.size < 2 or not norms.mean() > 0:
        return None
    return _f(100.0 * norms.std() / norms.mean())


def _time_figures(log: Log) -> dict[str, Any] | None:
    if log.time_name is None:
        return None
    out: dict[str, Any] = {"column": log.time_name, "sample_rate_hz": None}
    if log.time_s is not None:
        dt = np.diff(log.time_s[np.isfinite(log.time_s)])
        if dt.size and np.median(dt) > 0:
            out["sample_rate_hz"] = float(1.0 / np.median(dt))
    else:
        out["note"] = "the time column states no unit (s, ms, us): no rate"
    return out


def _already_calibrated(
    f: dict[str, Any], cal: CalibrationResult | None
) -> tuple[bool | None, str]:
    """(True, False or None, the reason). The raw figures mean something only
    beside an accepted fit's: a refused or failed fit's |B| and dip spreads
    can be anything (a rest or a flat turn fits a wrong ellipsoid as well
    as a right one), so without an accepted fit the answer is None."""
    if cal is None:
        return None, "cannot tell: no calibration could be fitted to compare with"
    if not cal.accepted:
        return None, (
            "cannot tell: the calibration was not accepted ("
            + ", ".join(cal.reasons)
            + "), so no fit shows what calibrated reads like"
        )
    raw, fitted = f.get("raw_field_spread_pct"), f.get("field_spread_pct")
    if raw is None or fitted is None:
        return None, "cannot tell: no |B| spread could be measured"
    ok = raw <= CALIBRATED_FACTOR * fitted + CALIBRATED_MARGIN_PCT
    why = f"|B| spread raw {raw:.2f} %, calibrated {fitted:.2f} %"
    rd, cd = f.get("raw_dip_spread_deg"), f.get("dip_spread_deg")
    if rd is not None and cd is not None:
        ok = ok and rd <= cd + CALIBRATED_DIP_MARGIN_DEG
        why += f"; static dip spread raw {rd:.2f} deg, calibrated {cd:.2f} deg"
    return bool(ok), (
        "the accepted fit improves on neither: "
        if ok
        else "the accepted fit improves on the raw figures: "
    ) + why


def _static_rows(a: NDArray[np.float64]) -> NDArray[np.uint8]:
    """The rows at rest by calibrate's own adaptive test (noise floor and
    steadiness from the log, docs/aided.md), as uint8 flags."""
    from ecompass._arrays import static_flags

    return static_flags(as_float32(a), None)[0]


def _convention(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    cal: CalibrationResult | None,
    frame: str | None,
    hemisphere: str | None,
    log: Log,
    command_input: str,
    read_options: str,
) -> dict[str, Any]:
    """The sign of a.B over the static rows against the frame's convention."""
    static = _static_rows(a)
    rows = static.astype(bool) if static.any() else np.ones(a.shape[0], bool)
    if cal is not None and np.all(np.isfinite(cal.hard_iron_ut)):
        bc = cal.apply(b)
    else:  # no calibration: the mean stands for the hard iron
        bc = b - b.mean(axis=0)
    with np.errstate(all="ignore"):
        cosines = np.sum(a * bc, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(bc, axis=1))
    picked = cosines[rows & np.isfinite(cosines)]
    cos = float(np.median(picked)) if picked.size else float("nan")
    out: dict[str, Any] = {"median_angle_deg": _f(np.degrees(np.arccos(np.clip(cos, -1, 1))))}
    if frame is not None and hemisphere is not None and not np.isfinite(cos):
        out.update(
            checked=True,
            agrees=False,
            frame=frame,
            hemisphere=hemisphere,
            detail="no angle between gravity and the field could be measured",
        )
        return out
    if frame is None or hemisphere is None:
        out.update(
            checked=False,
            detail="give --frame and --hemisphere (or --inclination-deg) "
            "to check the accelerometer's sign convention",
        )
        return out
    gp_frame = frame != "android"
    north = hemisphere == "north"
    # gravity-positive in the north: gravity and the field both point down
    log_gp = (cos > 0) == north
    out.update(
        checked=True,
        frame=frame,
        hemisphere=hemisphere,
        agrees=log_gp == gp_frame,
        log_convention="gravity-positive" if log_gp else "acceleration-positive",
    )
    if out["agrees"]:
        out["detail"] = f"{out['log_convention']}, as {frame} expects"
        _upside_down(out, a[rows], frame, command_input, read_options)
        if out["agrees"]:
            f = out["flat_rows"]
            out["detail"] += (
                f"; flat static rows: {f['face_up']} face up, {f['upside_down']} "
                f"upside down in {frame}"
            )
        return out
    acc_hal, mag_hal = _remap(frame, float(np.median(a[:, 2])))
    alt = "android" if not log_gp else ("ned" if np.median(a[:, 2]) > 0 else "win8")
    out.update(
        remap={"accel_hal": acc_hal, "mag_hal": mag_hal},
        frame_as_is=alt,
        command=f"ecompass heading --frame {frame} --accel-hal {','.join(acc_hal)} "
        f"--mag-hal {','.join(mag_hal)}{read_options} {command_input}",
    )
    out["detail"] = (
        f"the log is {out['log_convention']} but {frame} is "
        f"{'gravity' if gp_frame else 'acceleration'}-positive: read it with "
        f"--frame {alt}, or keep {frame} with --accel-hal {','.join(acc_hal)} "
        f"--mag-hal {','.join(mag_hal)}"
    )
    return out


#: Near-flat static rows (|a_z| > 0.9 |a|) count as face up or face down;
#: when at least this share of them is upside down in the frame, and they
#: are at least MIN_FLAT_SHARE of the static rows, the log's z points the
#: other way (a z-up board read as NED, or z-down as Windows 8).
UPSIDE_DOWN_SHARE, MIN_FLAT_SHARE = 0.8, 0.25


def _upside_down(
    out: dict[str, Any],
    a: NDArray[np.float64],
    frame: str,
    command_input: str,
    read_options: str,
) -> None:
    """Same sign convention, but is z up or down? NED and Android read +1 g
    on z when flat and face up (z down in NED, up in Android's
    acceleration-positive sense); Windows 8 reads -1 g."""
    with np.errstate(all="ignore"):
        cz = a[:, 2] / np.linalg.norm(a, axis=1)
    flat = np.abs(cz) > 0.9
    face_up_sign = -1.0 if frame == "win8" else 1.0
    down = int(np.count_nonzero(flat & (cz * face_up_sign < 0)))
    n_flat = int(np.count_nonzero(flat))
    out["flat_rows"] = {"face_up": n_flat - down, "upside_down": down}
    if n_flat < MIN_FLAT_SHARE * max(len(a), 1) or down < UPSIDE_DOWN_SHARE * n_flat:
        return
    alt = {"ned": "win8", "win8": "ned"}.get(frame)  # Android has no z-down twin
    out.update(
        agrees=False,
        remap={"accel_hal": _NED_ENU, "mag_hal": _NED_ENU},
        frame_as_is=alt,
        command=f"ecompass heading --frame {frame} --accel-hal {','.join(_NED_ENU)} "
        f"--mag-hal {','.join(_NED_ENU)}{read_options} {command_input}",
    )
    out["detail"] = (
        f"{down} of {n_flat} flat static rows read upside down in {frame} (its z "
        f"points the other way): "
        + (f"read it with --frame {alt}, or " if alt else "")
        + f"keep {frame} with "
        f"--accel-hal {','.join(_NED_ENU)} --mag-hal {','.join(_NED_ENU)}"
    )


def _axes(
    a: NDArray[np.float64], b: NDArray[np.float64], frame: str | None, hemisphere: str | None
) -> dict[str, Any]:
    from ecompass import hal

    try:
        d = hal.detect(a, b, frame=frame, hemisphere=hemisphere)
    except InputError as exc:
        return {"determined": False, "summary": f"not checked: {exc}"}
    out = {
        k: d.get(k)
        for k in (
            "mag",
            "proper",
            "determined",
            "margin",
            "spread_deg",
            "runner_up_deg",
            "reason",
            "candidate",
        )
    }
    if d["determined"]:
        m = ",".join(d["mag"])
        out["summary"] = (
            f"relative mapping {m}"
            + (" (a mirror)" if d["proper"] is False else "")
            + (f", margin {d['margin']:.1f}x" if d["margin"] else "")
        )
    else:
        out["summary"] = f"undetermined: {d.get('reason')}"
    return out


def to_text(r: dict[str, Any]) -> str:
    """The text form of the report."""
    lines = [f"{r['file']}: {r['rows']} rows ({r['format']})"]
    d, s = r["dropped"], r["skipped_lines"]
    lines.append(
        f"  dropped rows: {d['empty_fields']} with empty fields, {d['nonfinite']} "
        f"non-finite, {d['saturated']} saturated; skipped lines: {s['comments']} "
        f"comments, {s['other_output']} other output, {s['malformed_raw']} malformed Raw:"
    )
    for sensor, u in r["columns"].items():
        unit = u["unit"] or (
            "unit not stated (suggested: "
            + (", or ".join(u.get("suggestions") or []) or "none in " + _RANGE_TEXT[sensor])
            + ")"
        )
        lines.append(
            f"  {sensor}: {','.join(u['columns'])} in {unit}"
            + (f" ({u['from']})" if u.get("from") else "")
        )
    t = r.get("time")
    if t:
        rate = f"{t['sample_rate_hz']:.4g} Hz" if t["sample_rate_hz"] else t.get("note", "no rate")
        lines.append(f"  time: {t['column']}, sample rate {rate}")
    lines.append(f"  saturated: {r['saturated_pct']:.1f} %")
    f = r.get("figures", {})

    def fmt(key: str, unit: str, spec: str = ".2f") -> str:
        v = f.get(key)
        return "n/a" if v is None else f"{v:{spec}} {unit}"

    if f:
        # The field's directions are counted about the fit's hard iron: a
        # refused fit's centre may be anywhere, and so may its coverage.
        refused = (
            r.get("calibration")
            and not r["calibration"]["accepted"]
            and f.get("coverage_pct") is not None
        )
        lines.append(
            f"  static samples: {fmt('static_pct', '%', '.1f')}; coverage "
            f"{fmt('coverage_pct', '%', '.0f')}"
            + (" (about a refused fit's hard iron)" if refused else "")
            + "; |B| spread raw "
            f"{fmt('raw_field_spread_pct', '%')}, calibrated {fmt('field_spread_pct', '%')}"
            f"; static dip spread raw {fmt('raw_dip_spread_deg', 'deg')}, calibrated "
            f"{fmt('dip_spread_deg', 'deg')}"
        )
    cal = r.get("calibration")
    if cal:
        lines.append(
            f"  calibration: model {cal['model']}{' aided' if cal['aided'] else ''}, "
            + ("accepted" if cal["accepted"] else "not accepted: " + ", ".join(cal["reasons"]))
            + f", field {fmt('field_ut', 'uT', '.1f')}"
        )
    if r.get("already_calibrated_reason"):
        said = {True: "yes", False: "no", None: "cannot tell"}[r["already_calibrated"]]
        lines.append(
            f"  magnetometer already calibrated: {said} "
            f"({r['already_calibrated_reason'].replace('cannot tell: ', '')})"
        )
    conv = r.get("convention")
    if conv:
        lines.append(f"  convention: {conv['detail']}")
    ax = r.get("axes")
    if ax:
        lines.append(f"  axes (hal detect): {ax['summary']}")
    e = r.get("expected")
    if e:
        dec = (
            "" if e["declination_deg"] is None else f", declination {e['declination_deg']:.2f} deg"
        )
        lines.append(
            f"  expected field: {e['field_ut']:.2f} uT, inclination "
            f"{e['inclination_deg']:.2f} deg{dec}"
        )
    for c in r["checks"]:
        lines.append(f"  check {c['name']}: {'ok' if c['ok'] else 'FAILED'} ({c['detail']})")
    lines.append(f"next step: {r['next_step']}")
    lines.append(
        "usable as it is"
        if r["usable"]
        else "not usable as it is: " + ", ".join(c["name"] for c in r["checks"] if not c["ok"])
    )
    return "\n".join(lines) + "\n"
