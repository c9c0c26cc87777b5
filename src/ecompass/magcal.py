"""Hard- and soft-iron magnetic calibration: 4-, 7- and 10-element fits,
geometric refinement, quality figures and acceptance.

The fits run in the C core (``c/include/ecompass/magcal.h`` documents the
method). ``model="auto"`` tries 10, 7 and 4 elements and returns the highest
that passes acceptance; coverage is what usually decides.

Example
-------
>>> import ecompass
>>> sim = ecompass.simulate("ned", n=300, seed=1, orientations="uniform",
...                         hard_iron_ut=(40, -25, 60), mag_noise_ut=0.3)
>>> cal = ecompass.calibrate(sim.mag_ut)
>>> cal.model, cal.accepted, [round(float(v)) for v in cal.hard_iron_ut]
(10, True, [40, -25, 60])
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Literal, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core, magcal_advice
from ecompass._arrays import (
    as_float32,
    real_array,
    real_scalar,
    sensor_array,
    static_flags,
    static_window_arg,
)
from ecompass.accelcal import AccelCalibrationLike
from ecompass.calibration import Calibration, CalibrationLike
from ecompass.csvio import write_output
from ecompass.errors import InputError
from ecompass.jsontext import json_text

if TYPE_CHECKING:
    from typing_extensions import Unpack

#: Reason words, one per EC_MAGCAL_* bit of the C core, plus the Python-side
#: "saturated_samples" (more than SATURATED_LIMIT of the rows were clamped).
#: The core adds EC_MAGCAL_MODEL_TOO_SIMPLE to every 4- or 7-element fit,
#: forced or chosen, from the 10-element fit of the same samples
#: (ec_magcal_check_model).
REASON_BITS = [
    _core.EC_MAGCAL_TOO_FEW_SAMPLES,
    _core.EC_MAGCAL_LOW_COVERAGE,
    _core.EC_MAGCAL_FIELD_RANGE,
    _core.EC_MAGCAL_FIT_ERROR,
    _core.EC_MAGCAL_SOFT_IRON,
    _core.EC_MAGCAL_FIT_FAILED,
    _core.EC_MAGCAL_UNCERTAIN,
    _core.EC_MAGCAL_MODEL_TOO_SIMPLE,
]
SATURATED_LIMIT = 0.05
MODELS = (_core.EC_MAGCAL_MODEL_4, _core.EC_MAGCAL_MODEL_7, _core.EC_MAGCAL_MODEL_10)
#: MATLAB magcal's fitkind names for the models.
MODEL_ALIASES = {
    "eye": _core.EC_MAGCAL_MODEL_4,
    "diag": _core.EC_MAGCAL_MODEL_7,
    "sym": _core.EC_MAGCAL_MODEL_10,
}
# The C core's EC_MAGCAL_LIMITS_DEFAULT: the reference field's range, and
# the static samples the aided path needs (MIN_STATIC).
_LIMITS = _core.magcal_default_limits()
#: A reference field_ut is taken within the acceptance's field bounds, uT.
REFERENCE_FIELD_RANGE_UT = (float(_LIMITS.min_field_ut), float(_LIMITS.max_field_ut))
_MIN_SAMPLES = dict(zip(MODELS, _LIMITS.min_samples, strict=True))


class Candidate(TypedDict):
    """A model calibrate() tried, with why it was refused and what to do."""

    model: int
    reasons: list[str]
    advice: list[str]


@dataclass(frozen=True)
class CalibrationResult(Calibration):
    """A fitted calibration with its quality figures and verdict.

    ``hard_iron_ut`` (V, uT) and ``inv_soft_iron`` (W^-1) are what
    ``ecompass.attitude(..., calibration=result)`` applies:
    Bc = W^-1 (Bp - V).
    """

    model: int = 10
    field_ut: float = float("nan")
    fitted_field_ut: float = float("nan")
    fit_error_pct: float = float("nan")
    coverage_pct: float | None = float("nan")
    field_spread_pct: float | None = float("nan")
    wobble_pct: float | None = float("nan")
    hard_iron_sigma_ut: float | None = float("nan")
    soft_iron_sigma: float | None = float("nan")
    heading_sigma_deg: float | None = float("nan")
    n_samples: int = 0
    n_dropped: int = 0
    refined: bool = False
    accepted: bool = False
    reasons: list[str] = field(default_factory=list)
    #: accelerometer-aided figures (None without accelerometer data)
    aided: bool = False
    dip_deg: float | None = None
    dip_std_deg: float | None = None
    raw_dip_std_deg: float | None = None
    n_static: int | None = None
    #: the dip spread this log's noise allows (the aided verdict's bound), deg
    dip_bound_deg: float | None = None
    #: why the verdict used the magnetometer-only rules although accelerometer
    #: data were given ("too_few_static_samples"), else None
    fallback_reason: str | None = None
    #: with model "auto" and nothing accepted: every model tried, closest to
    #: acceptance first, as {"model": m, "reasons": [...], "advice": [...]}
    candidates: list[Candidate] | None = None

    @property
    def usable(self) -> bool:
        """True when V and W^-1 are finite numbers (a failed fit's are NaN)."""
        return bool(
            np.all(np.isfinite(self.hard_iron_ut)) and np.all(np.isfinite(self.inv_soft_iron))
        )

    @property
    def advice(self) -> list[str]:
        """What to do about each reason, in words a user can act on."""
        return [magcal_advice.advice(r, self) for r in self.reasons]

    def apply(self, mag_ut: ArrayLike) -> NDArray[np.float64]:
        """Calibrated field W^-1 (b - V) of (3,) or (n, 3) readings, uT."""
        b = np.asarray(mag_ut, dtype=np.float64)
        # float64 @ float64 is float64; NumPy's stubs type .T of an array of
        # unknown shape as Any
        out: NDArray[np.float64] = (b - self.hard_iron_ut) @ self.inv_soft_iron.T
        return out

    def to_dict(self) -> dict[str, object]:
        return (
            {
                "model": self.model,
                "hard_iron_ut": [float(v) for v in self.hard_iron_ut],
                "inv_soft_iron": [[float(v) for v in row] for row in self.inv_soft_iron],
                "field_ut": float(self.field_ut),
                "fitted_field_ut": float(self.fitted_field_ut),
                "fit_error_pct": float(self.fit_error_pct),
                # None: a figure nobody measured (a restored online calibration)
                **{
                    k: None if getattr(self, k) is None else float(getattr(self, k))
                    for k in (
                        "coverage_pct",
                        "field_spread_pct",
                        "wobble_pct",
                        "hard_iron_sigma_ut",
                        "soft_iron_sigma",
                        "heading_sigma_deg",
                    )
                },
                "n_samples": int(self.n_samples),
                "n_dropped": int(self.n_dropped),
                "refined": bool(self.refined),
                "accepted": bool(self.accepted),
                "reasons": list(self.reasons),
            }
            | (
                {}
                if self.dip_std_deg is None
                else {
                    "aided": bool(self.aided),
                    # None: a figure not given (a result built by hand)
                    "dip_deg": None if self.dip_deg is None else float(self.dip_deg),
                    "dip_std_deg": float(self.dip_std_deg),
                    "raw_dip_std_deg": None
                    if self.raw_dip_std_deg is None
                    else float(self.raw_dip_std_deg),
                    "n_static": None if self.n_static is None else int(self.n_static),
                }
            )
            | ({} if self.dip_bound_deg is None else {"dip_bound_deg": float(self.dip_bound_deg)})
            | (
                {}
                if self.fallback_reason is None
                else {
                    "aided": False,
                    "fallback_reason": self.fallback_reason,
                    "n_static": int(self.n_static or 0),
                }
            )
            | (
                {}
                if self.accel_to_mag_rotation is None
                else {"accel_to_mag_rotation": np.asarray(self.accel_to_mag_rotation).tolist()}
            )
            | ({} if self.accepted else {"advice": self.advice})
            | ({} if self.candidates is None else {"candidates": self.candidates})
        )

    def to_json(self) -> str:
        """Indented standard JSON (a figure that is NaN or infinite is
        ``null``: strict parsers reject NaN) with each vector (and matrix
        row) on one line."""
        return json_text(self.to_dict())

    def save(self, path: str | Path) -> None:
        """Write the JSON atomically (what ``load_calibration`` reads).
        Raises InputError, writing nothing, for a fit with no numbers."""
        if not self.usable:
            raise InputError(f"{path}: no calibration to save ({', '.join(self.reasons)})")
        text = self.to_json()
        write_output(path, lambda out: out.write(text))


def _closest(results: list[CalibrationResult]) -> list[Candidate]:
    """The candidates, closest to acceptance first: a usable fit before a
    failed one, then fewest reasons, then the higher model."""
    order = sorted(results, key=lambda r: (not r.usable, len(r.reasons), -r.model))
    return [{"model": int(r.model), "reasons": list(r.reasons), "advice": r.advice} for r in order]


def parse_model(model: object) -> Literal["auto"] | int:
    """ "auto", or the model 4, 7 or 10 from a number or MATLAB's fitkind name
    ("eye", "diag", "sym").

    >>> parse_model("diag"), parse_model(10), parse_model("AUTO")
    (7, 10, 'auto')
    """
    if isinstance(model, str):
        name = model.strip().lower()
        if name == "auto":
            return "auto"
        if name in MODEL_ALIASES:
            return MODEL_ALIASES[name]
    try:  # a number names a model only when it is a whole one: never 7.5 or 7+0j
        m = (
            int(model)
            if isinstance(model, (str, numbers.Integral))
            or (isinstance(model, float) and model.is_integer())
            else -1
        )
    except (TypeError, ValueError, OverflowError):
        m = -1
    if m not in MODELS or isinstance(model, bool):
        raise InputError(f"model: expected auto, 4, 7, 10, eye, diag or sym, got {model!r}")
    return m


def _reason_names(why: int) -> list[str]:
    return [_core.magcal_reason_str(bit) for bit in REASON_BITS if why & bit]


def calibrate(
    mag_ut: ArrayLike,
    *,
    accel: ArrayLike | None = None,
    model: str | int = "auto",
    field_ut: float | None = None,
    refine: bool = True,
    counts_per_ut: float | None = None,
    saturated: ArrayLike | None = None,
    fit_rotation: bool = False,
    aided: bool = True,
    frame: str = "ned",
    static_window: int | None = None,
    accel_calibration: AccelCalibrationLike | None = None,
) -> CalibrationResult:
    """Fit a hard/soft-iron calibration to magnetometer samples.

    Parameters
    ----------
    mag_ut : array_like, (n, 3)
        Raw magnetometer readings, uT (or counts with ``counts_per_ut``).
        Rows with NaN or infinity are dropped and counted in ``n_dropped``.
    model : {'auto', 4, 7, 10, 'eye', 'diag', 'sym'}
        4: V and B; 7: plus a diagonal W^-1; 10: plus a symmetric W^-1.
        'auto' takes the highest model that passes acceptance.
    field_ut : float, optional
        Reference field strength (e.g. from a geomagnetic model): W^-1 is
        scaled so that |Bc| equals it. By default det W^-1 = 1.
    refine : bool
        Levenberg-Marquardt refinement of the algebraic fit, kept only when
        it helps and stays plausible.
    saturated : array_like of bool, (n,), optional
        Rows to drop as saturated; more than 5 % of them is a reason to
        reject.
    accel : array_like, (n, 3), optional
        Accelerometer readings taken with the magnetometer (any unit). With
        them (and ``aided``) the fit is accelerometer-aided (ecompass/aided.h):
        the dip angle between gravity and the field at rest constrains what
        partial coverage leaves open, and the verdict uses the static dip
        spread (raw vs calibrated) instead of the coverage.
    accel_calibration : AccelCalibration, mapping or JSON path, optional
        Applied to ``accel`` first (``calibrate_accel``): an accelerometer
        a few percent off biases the dip and the fitted rotation.
    fit_rotation : bool
        With ``accel``: also fit the rotation Q between the accelerometer and
        magnetometer frames (``accel_to_mag_rotation``).
    frame : str
        Only the sign of ``dip_deg``: the inclination in gravity-positive
        frames (ned, win8), its negative in android.
    static_window : int, optional
        Static samples have |a| within 5 % of the log's median |a|; in a
        time-ordered log the accelerometer must also be steady over
        2 static_window + 1 samples (window std within 1.5x of what the
        noise floor estimated from the log gives). None (the default)
        decides from the data: a half-window of 3 when consecutive rows are
        much closer than distant ones, else 0 (the magnitude test alone,
        for sets of separate poses). With fewer than MIN_STATIC static
        samples the verdict uses the magnetometer-only rules
        (``fallback_reason`` says so).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Wrong shape, all rows non-finite, fewer samples than the model has
        unknowns, an unknown model, a bad field_ut.
    """
    b = sensor_array(mag_ut, "mag_ut", counts_per_ut, "counts_per_ut")
    static_window = static_window_arg(static_window)
    keep = np.all(np.isfinite(b), axis=1)
    n_sat = 0
    if saturated is not None:
        sat = real_array(saturated, "saturated", dtype=bool).reshape(-1)
        if sat.shape[0] != b.shape[0]:
            raise InputError(f"saturated: expected {b.shape[0]} flags, got {sat.shape[0]}")
        n_sat = int(np.count_nonzero(sat & keep))
        keep &= ~sat
    if b.shape[0] and not keep.any():
        raise InputError("mag_ut: no usable rows (all non-finite or saturated)")
    acc_used = None
    if accel is not None and aided:
        acc = as_float32(real_array(accel, "accel"))
        if acc.shape != b.shape:
            raise InputError(f"accel: expected shape {b.shape}, got {acc.shape}")
        if accel_calibration is not None:
            from ecompass.accelcal import as_accel_calibration

            acc = as_float32(as_accel_calibration(accel_calibration).apply(acc))
        keep &= np.all(np.isfinite(acc), axis=1)
        if b.shape[0] and not keep.any():
            raise InputError("mag_ut: no usable rows (all non-finite or saturated)")
        acc_used = np.ascontiguousarray(acc[keep])
    b_used = np.ascontiguousarray(b[keep])
    n_dropped = int(b.shape[0] - b_used.shape[0])
    if field_ut is None:
        ref = 0.0
    else:
        ref = real_scalar(field_ut, "field_ut")
        # the field an accepted fit may have (field_out_of_range): below it
        # |Bc| approaches the eCompass's no_field bound, and 1e-320 is 0
        # (no reference) in float32
        lo, hi = REFERENCE_FIELD_RANGE_UT
        if not (lo <= ref <= hi):
            raise InputError(f"field_ut must be in [{lo:g}, {hi:g}] uT, got {field_ut}")
    m = parse_model(model)
    if m == "auto":
        candidates = [m for m in reversed(MODELS) if b_used.shape[0] >= m]
        if not candidates:
            raise InputError(f"mag_ut: {b_used.shape[0]} usable samples; a 4-element fit needs 4")
    else:
        if b_used.shape[0] < m:
            raise InputError(
                f"mag_ut: {b_used.shape[0]} usable samples; a {m}-element fit needs {m}"
            )
        candidates = [m]
    saturated_reason = ["saturated_samples"] if n_sat > SATURATED_LIMIT * b.shape[0] else []
    fit: Callable[[list[int]], CalibrationResult]
    fit = lambda models: _calibrate_mag(  # noqa: E731
        b_used, models, ref, refine, n_dropped, saturated_reason
    )
    if acc_used is not None:
        static, info = static_flags(acc_used, static_window)
        if info.n_static >= MIN_STATIC:
            fit = lambda models: _calibrate_aided(  # noqa: E731
                b_used,
                acc_used,
                static,
                info,
                models,
                ref,
                n_dropped,
                saturated_reason,
                bool(fit_rotation),
                -1.0 if frame == "android" else 1.0,
            )
        else:
            # Too few static samples for a dip figure to mean anything: judge
            # by the magnetometer-only rules, and say so.
            mag_fit = fit
            fit = lambda models: replace(  # noqa: E731
                mag_fit(models),
                fallback_reason="too_few_static_samples",
                n_static=int(info.n_static),
            )
    res = fit(candidates)
    if m != "auto" and "model_too_simple" in res.reasons:
        # A forced model the data show too simple: the forced numbers stay
        # the result, and the 10-element fit is shown beside them.
        res = replace(res, candidates=_closest([res, fit([_core.EC_MAGCAL_MODEL_10])]))
    return res


def _calibrate_mag(
    b_used: NDArray[np.float32],
    candidates: list[int],
    ref: float,
    refine: bool,
    n_dropped: int,
    saturated_reason: list[str],
) -> CalibrationResult:
    """The magnetometer-only path of calibrate()."""
    results = []
    for m in candidates:
        out = _core.magcal_calibrate(m, b_used, ref, bool(refine))
        if out.status == _core.EC_ERR_DEGENERATE:  # no ellipsoid fits the samples
            results.append(_failed(m, b_used.shape[0], n_dropped))
            continue
        if out.status:
            raise InputError(f"mag_ut: {_core.status_str(out.status)}")
        assert out.fit is not None and out.figures is not None  # EC_OK: the glue sets both
        reasons = _reason_names(out.reasons) + saturated_reason
        res = _result(out.fit, out.figures, reasons, b_used.shape[0], n_dropped)
        if res.accepted:
            return res
        results.append(res)
    return _refused(results)


def _refused(results: list[CalibrationResult]) -> CalibrationResult:
    """The highest model's result when none was accepted; with several
    candidates it lists them all, closest to acceptance first."""
    if len(results) < 2:
        return results[0]
    return replace(results[0], candidates=_closest(results))


class _AidedFields(TypedDict, total=False):
    """The fields the aided path adds to a result or overrides in it."""

    heading_sigma_deg: float | None
    refined: bool
    accel_to_mag_rotation: NDArray[np.float64] | None
    aided: bool
    dip_deg: float
    dip_std_deg: float
    raw_dip_std_deg: float
    n_static: int
    dip_bound_deg: float | None


def _result(
    fit: _core.Fit,
    figures: _core.Figures,
    reasons: list[str],
    n_samples: int,
    n_dropped: int,
    **aided: Unpack[_AidedFields],
) -> CalibrationResult:
    """A result from the core's Fit and Figures records; ``aided`` adds or
    overrides fields (the aided path's sigma, dip figures, rotation)."""
    res = CalibrationResult(
        hard_iron_ut=np.array(fit.hard_iron_ut),
        inv_soft_iron=np.array(fit.inv_soft_iron).reshape(3, 3),
        model=fit.model,
        field_ut=fit.field_ut,
        fitted_field_ut=fit.fitted_field_ut,
        fit_error_pct=fit.fit_error_pct,
        coverage_pct=figures.coverage_pct,
        field_spread_pct=figures.field_spread_pct,
        wobble_pct=figures.wobble_pct,
        hard_iron_sigma_ut=figures.hard_iron_sigma_ut,
        soft_iron_sigma=figures.soft_iron_sigma,
        heading_sigma_deg=figures.heading_sigma_deg,
        n_samples=int(n_samples),
        n_dropped=n_dropped,
        refined=bool(fit.refined),
        accepted=not reasons,
        reasons=reasons,
    )
    return replace(res, **aided)


def _failed(model: int, n: int, n_dropped: int) -> CalibrationResult:
    return CalibrationResult(
        hard_iron_ut=np.full(3, np.nan),
        inv_soft_iron=np.full((3, 3), np.nan),
        model=model,
        n_samples=n,
        n_dropped=n_dropped,
        accepted=False,
        reasons=["fit_failed"],
    )


#: The static dip spread a calibration may reach, deg (the C core's
#: EC_AIDED_BOUNDS_DEFAULT, whose ec_aided_reasons gives the aided verdict).
MAX_DIP_STD_DEG = float(_core.AIDED_MAX_DIP_STD_DEG)
#: The aided verdict's reason bits in the order they are reported; the
#: Python-side "saturated_samples" goes before fit_failed.
_AIDED_REASON_BITS = [
    _core.EC_MAGCAL_TOO_FEW_SAMPLES,
    _core.EC_MAGCAL_LOW_COVERAGE,
    _core.EC_MAGCAL_FIELD_RANGE,
    _core.EC_MAGCAL_FIT_ERROR,
    _core.EC_MAGCAL_SOFT_IRON,
    _core.EC_MAGCAL_MODEL_TOO_SIMPLE,
    _core.EC_MAGCAL_UNCERTAIN,
    _core.EC_AIDED_DIP_SPREAD_INCREASED,
    _core.EC_AIDED_DIP_SPREAD_TOO_HIGH,
]
#: Fewer static samples than this and the dip figure is not trusted: the
#: verdict falls back to the magnetometer-only rules (the 10-element
#: model's minimum sample count).
MIN_STATIC = int(_MIN_SAMPLES[_core.EC_MAGCAL_MODEL_10])
#: The aided fit uses at most this many samples, evenly spaced through the
#: log: its cost grows with n (a numerical Jacobian), while the information
#: it counts is capped at 300 independent samples anyway.
AIDED_MAX_SAMPLES = 3000


def _calibrate_aided(
    b: NDArray[np.float32],
    acc: NDArray[np.float32],
    static: NDArray[np.uint8],
    info: _core.StaticInfo,
    candidates: list[int],
    ref: float,
    n_dropped: int,
    saturated_reason: list[str],
    fit_rotation: bool,
    dip_sign: float,
) -> CalibrationResult:
    """The accelerometer-aided path of calibrate(): each candidate model is
    fitted with the dip constraint and judged by the core's aided verdict
    (ec_aided_reasons: the aided sigma, the static dip spread against the
    raw field's and its bound); among the accepted ones the lowest spread
    wins."""
    if b.shape[0] > AIDED_MAX_SAMPLES:
        pick = np.linspace(0, b.shape[0] - 1, AIDED_MAX_SAMPLES).round().astype(int)
        b, acc, static = (np.ascontiguousarray(x[pick]) for x in (b, acc, static))
    results = []
    for m in candidates:
        # the verdict is the core's (ec_aided_reasons): the dip bound widens
        # with the log's accelerometer noise (0 for unordered pose sets)
        out = _core.magcal_aided(m, b, acc, static, ref, fit_rotation, info.noise, info.gravity)
        if out.status == _core.EC_ERR_DEGENERATE:
            results.append(_failed(m, b.shape[0], n_dropped))
            continue
        if out.status:
            raise InputError(f"mag_ut: {_core.status_str(out.status)}")
        fit, dip, raw_dip, figures, why = out.fit, out.dip, out.raw_dip, out.figures, out.reasons
        # EC_OK: the glue sets every field
        assert fit is not None and dip is not None and raw_dip is not None
        assert figures is not None and why is not None
        reasons = [_core.aided_reason_str(bit) for bit in _AIDED_REASON_BITS if why & bit]
        reasons += saturated_reason
        if why & _core.EC_MAGCAL_FIT_FAILED:
            reasons.append("fit_failed")
        results.append(
            _result(
                fit,
                figures,
                reasons,
                b.shape[0],
                n_dropped,
                heading_sigma_deg=out.heading_sigma_deg,
                refined=bool(out.aided),  # the aided fit reports whether it was kept
                accel_to_mag_rotation=np.array(out.accel_to_mag_rotation).reshape(3, 3)
                if fit_rotation
                else None,
                aided=bool(out.aided),
                dip_deg=dip_sign * dip.dip_deg,
                dip_std_deg=dip.dip_std_deg,
                raw_dip_std_deg=raw_dip.dip_std_deg,
                n_static=int(dip.n_static),
                dip_bound_deg=out.dip_bound_deg,
            )
        )
    accepted = [r for r in results if r.accepted]
    if accepted:
        # every aided result has a dip spread but a failed fit's, never accepted
        return min(accepted, key=lambda r: math.inf if r.dip_std_deg is None else r.dip_std_deg)
    return _refused(results)


def dip_figures(
    accel: ArrayLike,
    mag_ut: ArrayLike,
    *,
    calibration: CalibrationLike = None,
    static_window: int | None = None,
) -> dict[str, float]:
    """The truth-free quality figure of a log with accelerometer columns:
    the dip angle between gravity and the (calibrated) field over the static
    samples, and its spread. A correct calibration makes the spread small;
    the field magnitude spread alone can fall to zero while the heading gets
    worse, this cannot. ``dip_deg`` is in the gravity-positive sense."""
    from ecompass.calibration import as_calibration

    a = as_float32(real_array(accel, "accel"))
    b = as_float32(real_array(mag_ut, "mag_ut"))
    if a.ndim != 2 or a.shape[1] != 3 or b.shape != a.shape:
        raise InputError(f"accel and mag_ut must be (n, 3) of one length, got {a.shape}, {b.shape}")
    keep = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
    a, b = np.ascontiguousarray(a[keep]), np.ascontiguousarray(b[keep])
    static, _ = static_flags(a, static_window)
    cal = as_calibration(calibration)
    out = _core.dip_figures(a, b, static, None if cal is None else cal.as_record(), None)
    if out.status:
        raise InputError("accel: no static samples (|a| near its median and steady)")
    return {
        "dip_deg": float(out.dip_deg),
        "dip_std_deg": float(out.dip_std_deg),
        "n_static": int(out.n_static),
    }
