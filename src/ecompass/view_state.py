"""The view state: what the calibration page (ecompass.view_page) draws,
as one JSON-able dict (docs/view.md lists its keys).

It holds the samples (raw, and corrected when a calibration exists), each
sample's flags, the fitted ellipsoid, the core's 100 coverage regions, the
four figures MotionCal users read, the field and the verdict. Every figure
is the C core's (the CalibrationResult of ``ecompass.calibrate``, or
``_core.magcal_quality`` / ``_core.coverage_map`` / ``_core.dip_figures`` for
a calibration given from a file); this module only arranges them. The
drawing geometry (the ellipsoid's wireframe, points scaled onto the unit
sphere) is display, not a figure.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass._arrays import as_float32, real_array, sensor_array, static_flags
from ecompass.errors import InputError
from ecompass.jsontext import json_safe

#: The state's format name; a reader checks it before drawing.
SCHEMA = "ecompass-view/1"
#: The coverage regions (ec_magcal_coverage_map): 10 bands of equal height
#: in z (equal area) x 10 sectors in azimuth; region = 10 band + sector.
BANDS, SECTORS = _core.EC_MAGCAL_COVERAGE_BANDS, _core.EC_MAGCAL_COVERAGE_SECTORS
#: Meridians and parallels of the fitted ellipsoid's wireframe.
_WIRE_MERIDIANS, _WIRE_PARALLELS, _WIRE_STEPS = 12, 7, 36
#: The point flags (docs/view.md): what a sample was to the fit.
FLAGS = ("kept", "saturated", "accel_non_finite", "non_static")

State = dict[str, Any]


def _number(x: object) -> float | None:
    """A finite float, else None (JSON has no NaN; null reads "not known")."""
    if x is None:
        return None
    v = float(x)  # type: ignore[arg-type]
    return v if math.isfinite(v) else None


def _rows(a: NDArray[Any] | None, digits: int = 5) -> list[list[float]] | None:
    if a is None:
        return None
    # one NumPy call, not a Python round per value: the live view makes a
    # state of up to 4000 samples ten times a second
    rows: list[list[float]] = np.round(np.asarray(a, dtype=np.float64), digits).tolist()
    return rows


def _matrix(a: ArrayLike) -> list[list[float | None]]:
    return [[_number(v) for v in row] for row in np.asarray(a, dtype=np.float64).reshape(3, 3)]


def _vector(a: ArrayLike) -> list[float | None]:
    return [_number(v) for v in np.asarray(a, dtype=np.float64).reshape(3)]


def region_bits(words: Sequence[int]) -> list[bool]:
    """The core's coverage bitmap (4 words, bit r % 32 of word r / 32) as
    100 booleans, region r = 10 band + sector."""
    return [bool((int(words[r // 32]) >> (r % 32)) & 1) for r in range(BANDS * SECTORS)]


def _wireframe(
    centre: NDArray[Any], shape: NDArray[Any], radius: float
) -> dict[str, list[float | None]] | None:
    """Lines of the surface centre + radius * shape u over unit u (meridians
    and parallels, separated by null for plotly): the fitted ellipsoid
    b = V + B W u for the magnetometer, r = b + K^-1 u for the accelerometer."""
    if not (np.all(np.isfinite(shape)) and np.all(np.isfinite(centre)) and math.isfinite(radius)):
        return None
    t = np.linspace(0.0, 2.0 * np.pi, _WIRE_STEPS + 1)
    lines = []
    for lon in np.linspace(0.0, 2.0 * np.pi, _WIRE_MERIDIANS, endpoint=False):
        p = np.linspace(0.0, np.pi, _WIRE_STEPS // 2 + 1)
        lines.append(np.stack([np.sin(p) * np.cos(lon), np.sin(p) * np.sin(lon), np.cos(p)]))
    for lat in np.linspace(-np.pi / 2, np.pi / 2, _WIRE_PARALLELS + 2)[1:-1]:
        lines.append(
            np.stack(
                [np.cos(lat) * np.cos(t), np.cos(lat) * np.sin(t), np.full_like(t, np.sin(lat))]
            )
        )
    out: dict[str, list[float | None]] = {"x": [], "y": [], "z": []}
    for u in lines:
        e = centre[:, None] + radius * (shape @ u)
        for k, name in enumerate("xyz"):
            out[name] += [round(float(v), 4) for v in e[k]] + [None]
    return out


def _given(values: Mapping[str, Any], key: str, default: float) -> float:
    v = values.get(key)
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
        return default
    return float(v) if math.isfinite(v) else default  # JSON's NaN/Infinity: not known


def _mag_fit_record(cal: Any, values: Mapping[str, Any] | None) -> dict[str, Any]:
    """The core's Fit record of a calibration: its own when it is a fit
    (CalibrationResult), else from a file's keys (``values``); a file
    without model, field_ut or fitted_field_ut gets model 10 and B unknown
    (NaN: the figures that divide by B come out unknown)."""
    rec = cal.as_record()
    if values is None:
        model = int(cal.model)
        field = float(cal.field_ut)
        fitted = float(cal.fitted_field_ut)
    else:
        m = values.get("model")
        model = int(m) if m in (4, 7, 10) and not isinstance(m, bool) else 10
        field = _given(values, "field_ut", math.nan)
        fitted = _given(values, "fitted_field_ut", field)
    return {
        "model": model,
        "hard_iron_ut": rec["hard_iron_ut"],
        "inv_soft_iron": rec["inv_soft_iron"],
        "field_ut": field,
        "fitted_field_ut": fitted,
    }


def build_view_state(
    samples: ArrayLike,
    *,
    sensor: str = "mag",
    calibration: Any = None,
    fitted: bool = True,
    accel: ArrayLike | None = None,
    saturated: ArrayLike | None = None,
    time_s: ArrayLike | None = None,
    static_window: int | None = None,
    expected: Mapping[str, Any] | None = None,
    source: str | None = None,
    calibration_source: str | None = None,
    file_values: Mapping[str, Any] | None = None,
    live: Mapping[str, Any] | None = None,
) -> State:
    """The view state of ``samples`` ((n, 3): mag uT, or accel g with
    ``sensor="accel"``) under ``calibration``.

    ``calibration``: for the magnetometer a CalibrationResult of
    ``ecompass.calibrate`` on these samples (``fitted``: its figures and
    verdict are shown as the fit reported them), or a Calibration given
    from elsewhere (``fitted=False``: the core's figures and
    magnetometer-only verdict of it on these samples); for the
    accelerometer an AccelCalibration of ``calibrate_accel``. None: the raw
    samples alone. ``accel`` (the magnetometer's aided fit) and
    ``saturated`` decide each sample's flag as ``calibrate`` does;
    ``expected``: {"field_ut", "inclination_deg", "model"} of
    --location/--date; ``file_values``: the calibration file's own
    figures (e.g. "accepted"), shown beside; ``live``: the live section
    (docs/view.md), passed through."""
    if sensor not in ("mag", "accel"):
        raise InputError(f"sensor: expected mag or accel, got {sensor!r}")
    b = sensor_array(samples, "samples")
    n_rows = int(b.shape[0])
    finite = np.all(np.isfinite(b), axis=1)
    flags = np.where(finite, "kept", "non_finite").astype(object)
    if saturated is not None:
        sat = real_array(saturated, "saturated", dtype=bool).reshape(-1)
        if sat.shape[0] != n_rows:
            raise InputError(f"saturated: expected {n_rows} flags, got {sat.shape[0]}")
        flags[finite & sat] = "saturated"
    static: NDArray[np.bool_] | None = None
    acc: NDArray[np.float32] | None = None
    if sensor == "accel":
        s, _ = static_flags(np.ascontiguousarray(b), static_window)  # NaN rows: never static
        static = s.astype(bool)
        flags[(flags == "kept") & ~static] = "non_static"
    elif accel is not None:
        acc = as_float32(real_array(accel, "accel"))
        if acc.shape != b.shape:
            raise InputError(f"accel: expected shape {b.shape}, got {acc.shape}")
        flags[(flags == "kept") & ~np.all(np.isfinite(acc), axis=1)] = "accel_non_finite"
    kept = flags == "kept"
    if sensor == "mag" and acc is not None:
        s, info = static_flags(np.ascontiguousarray(acc[kept]), static_window)
        static = np.zeros(n_rows, bool)
        static[np.flatnonzero(kept)] = s.astype(bool)
    drawn = finite  # a non-finite row has no place to be drawn
    idx = np.flatnonzero(drawn)
    times = None
    if time_s is not None:
        t = np.asarray(time_s, dtype=np.float64).reshape(-1)
        if t.shape[0] != n_rows:
            raise InputError(f"time_s: expected {n_rows} values, got {t.shape[0]}")
        times = [_number(round(float(v), 6)) for v in t[idx]]
    point_static = None
    if static is not None:
        point_static = [bool(static[i]) for i in idx]
    state: State = {
        "schema": SCHEMA,
        "sensor": sensor,
        "unit": "uT" if sensor == "mag" else "g",
        "source": source,
        "calibration_source": calibration_source,
        "counts": {
            "rows": n_rows,
            "kept": int(np.count_nonzero(kept)),
            **{f: int(np.count_nonzero(flags == f)) for f in FLAGS[1:] + ("non_finite",)},
            "static": None if static is None else int(np.count_nonzero(static & kept)),
            "fit_samples": None,
        },
        "points": {
            "index": [int(i) for i in idx],
            "time_s": times,
            "raw": _rows(b[idx]),
            "flag": [str(flags[i]) for i in idx],
            "static": point_static,
            "corrected": None,
        },
        "fit": None,
        "coverage": {"bands": BANDS, "sectors": SECTORS, "filled": None, "about": None},
        "figures": {
            "gaps_pct": None,
            "variance_pct": None,
            "wobble_pct": None,
            "fit_error_pct": None,
            "coverage_pct": None,
            "heading_sigma_deg": None,
        },
        "field": {
            "field_ut": None,
            "fitted_field_ut": None,
            "dip_deg": None,
            "dip_std_deg": None,
            "raw_dip_std_deg": None,
            "n_static": None,
            "expected_field_ut": None,
            "expected_dip_deg": None,
            "expected_model": None,
        },
        "verdict": {"accepted": None, "reasons": [], "advice": [], "rules": None},
        # a file's or a caller's values may hold NaN (Python's JSON reads it): null
        "file": None if file_values is None else json_safe(dict(file_values)),
        "live": None if live is None else json_safe(dict(live)),
    }
    if expected is not None:
        state["field"]["expected_field_ut"] = _number(expected.get("field_ut"))
        state["field"]["expected_dip_deg"] = _number(expected.get("inclination_deg"))
        state["field"]["expected_model"] = expected.get("model")
    b_kept = np.ascontiguousarray(b[kept])
    if sensor == "mag":
        values = None if fitted else dict(file_values or {})
        _mag_state(state, b, b_kept, idx, kept, calibration, values, acc, static_window)
    else:
        _accel_state(state, b, b_kept, idx, calibration, fitted)
    return state


def _mag_state(
    state: State,
    b: NDArray[np.float32],
    b_kept: NDArray[np.float32],
    idx: NDArray[np.intp],
    kept: NDArray[np.bool_],
    cal: Any,
    values: Mapping[str, Any] | None,
    acc: NDArray[np.float32] | None,
    static_window: int | None,
) -> None:
    cover = state["coverage"]
    if cal is None or not getattr(cal, "usable", True):
        if len(b_kept):
            _, words = _core.coverage_map(b_kept, None)
            cover["filled"], cover["about"] = region_bits(words), "mean"
        if cal is not None:  # a fit that failed: its verdict, no numbers
            _verdict(state, cal, "calibrate")
        return
    rec = _mag_fit_record(cal, values)
    if len(b_kept):
        _, words = _core.coverage_map(b_kept, cal.as_record())
        cover["filled"], cover["about"] = region_bits(words), "V"
    v = np.asarray(cal.hard_iron_ut, dtype=np.float64)
    w_inv = np.asarray(cal.inv_soft_iron, dtype=np.float64)
    q = getattr(cal, "accel_to_mag_rotation", None)
    field_ut = float(rec["field_ut"])
    fig = state["figures"]
    if values is None:  # the fit of these samples: its own figures and verdict
        # the aided fit takes at most AIDED_MAX_SAMPLES of them, evenly spaced
        state["counts"]["fit_samples"] = int(cal.n_samples)
        fig["coverage_pct"] = _number(cal.coverage_pct)
        fig["variance_pct"] = _number(cal.field_spread_pct)
        fig["wobble_pct"] = _number(cal.wobble_pct)
        fig["fit_error_pct"] = _number(cal.fit_error_pct)
        fig["heading_sigma_deg"] = _number(cal.heading_sigma_deg)
        _verdict(state, cal, "calibrate")
        fld = state["field"]
        for k in ("dip_deg", "dip_std_deg", "raw_dip_std_deg", "n_static"):
            fld[k] = _number(getattr(cal, k, None))
    elif len(b_kept):  # no samples (a live session's start): no figures yet
        out = _core.magcal_quality(b_kept, rec)
        if out.status:
            raise InputError(f"calibration on these samples: {_core.status_str(out.status)}")
        f = out.figures
        fig["coverage_pct"] = _number(f.coverage_pct)
        fig["variance_pct"] = _number(f.field_spread_pct)
        fig["wobble_pct"] = _number(f.wobble_pct)
        fig["fit_error_pct"] = _number(f.fit_error_pct)
        fig["heading_sigma_deg"] = _number(f.heading_sigma_deg)
        from ecompass.magcal import REASON_BITS

        reasons = [_core.magcal_reason_str(bit) for bit in REASON_BITS if out.reasons & bit]
        state["verdict"] = {
            "accepted": not reasons,
            "reasons": reasons,
            "advice": [],
            "rules": "magnetometer-only (the core's ec_magcal_reasons on this log)",
        }
        if acc is not None and np.any(kept):
            static, _ = static_flags(np.ascontiguousarray(acc[kept]), static_window)
            if np.any(static):
                dip = _core.dip_figures(
                    np.ascontiguousarray(acc[kept]), b_kept, static, cal.as_record(), None
                )
                if not dip.status:
                    state["field"].update(
                        dip_deg=_number(dip.dip_deg),
                        dip_std_deg=_number(dip.dip_std_deg),
                        n_static=int(dip.n_static),
                    )
    cov = fig["coverage_pct"]
    fig["gaps_pct"] = None if cov is None else 100.0 - cov
    state["field"]["field_ut"] = _number(field_ut)
    state["field"]["fitted_field_ut"] = _number(rec["fitted_field_ut"])
    state["fit"] = {
        "model": int(rec["model"]),
        "hard_iron_ut": _vector(v),
        "inv_soft_iron": _matrix(w_inv),
        "accel_to_mag_rotation": None if q is None else _matrix(q),
        "field_ut": _number(field_ut),
        "centre": _vector(v),
        "ellipsoid": None,
    }
    if math.isfinite(field_ut) and field_ut > 0:
        try:
            w = np.linalg.inv(w_inv)
        except np.linalg.LinAlgError:
            w = None
        if w is not None:
            state["fit"]["ellipsoid"] = _wireframe(v, w, field_ut)
        # the calibrated field W^-1 (b - V) in units of B: on the unit sphere
        # when the calibration is right
        rec32 = cal.as_record()  # what the core applies: W^-1, or Q W^-1 with a rotation
        m = np.asarray(rec32["inv_soft_iron"], np.float64).reshape(3, 3)
        v32 = np.asarray(rec32["hard_iron_ut"], np.float64)
        state["points"]["corrected"] = _rows((b[idx].astype(np.float64) - v32) @ m.T / field_ut)


def _accel_state(
    state: State,
    b: NDArray[np.float32],
    b_kept: NDArray[np.float32],
    idx: NDArray[np.intp],
    cal: Any,
    fitted: bool,
) -> None:
    cover = state["coverage"]
    if cal is None or not cal.usable:
        if len(b_kept):
            _, words = _core.coverage_map(b_kept, None)
            cover["filled"], cover["about"] = region_bits(words), "mean"
        if cal is not None:
            _verdict(state, cal, "calibrate --sensor accel")
        return
    offset = np.asarray(cal.offset_g, dtype=np.float64)
    gain = np.asarray(cal.gain, dtype=np.float64)
    # the regions of the gravity directions as measured (about the origin,
    # uncalibrated): what calibrate_accel's coverage_pct counts
    rec = {
        "hard_iron_ut": np.zeros(3, np.float32),
        "inv_soft_iron": np.eye(3, dtype=np.float32).reshape(9),
    }
    if len(b_kept):
        _, words = _core.coverage_map(b_kept, rec)
        cover["filled"], cover["about"] = region_bits(words), "origin"
    fig = state["figures"]
    if fitted:
        fig["coverage_pct"] = _number(cal.coverage_pct)
        fig["gaps_pct"] = None if fig["coverage_pct"] is None else 100.0 - fig["coverage_pct"]
        fig["fit_error_pct"] = _number(cal.fit_error_pct)
        _verdict(state, cal, "calibrate --sensor accel")
    else:  # the core judges an accelerometer calibration only as it fits one
        state["verdict"] = {
            "accepted": bool(cal.accepted),
            "reasons": list(cal.reasons),
            "advice": [],
            "rules": "the file's own verdict, not judged again on this log",
        }
    state["field"]["field_ut"] = None
    state["fit"] = {
        "model": int(cal.model),
        "offset_g": _vector(offset),
        "gain": _matrix(gain),
        "centre": _vector(offset),
        "ellipsoid": _wireframe(offset, np.linalg.inv(gain), 1.0),
    }
    state["points"]["corrected"] = _rows(cal.apply(b[idx].astype(np.float64)))


def _verdict(state: State, cal: Any, command: str) -> None:
    advice = getattr(cal, "advice", [])
    if getattr(cal, "aided", False):
        rules = "accelerometer-aided rules (the static dip spread)"
    elif getattr(cal, "fallback_reason", None):
        rules = f"magnetometer-only rules ({cal.fallback_reason})"
    else:
        rules = "its own rules"
    state["verdict"] = {
        "accepted": bool(cal.accepted),
        "reasons": [str(r) for r in cal.reasons],
        "advice": [str(a) for a in advice] if not cal.accepted else [],
        "rules": f"{command}'s verdict of this fit, {rules}",
    }
