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

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Union

import numpy as np

from ecompass import _core
from ecompass.calibration import Calibration
from ecompass.csvio import atomic_write
from ecompass.errors import InputError

#: Reason words, one per EC_MAGCAL_* bit of the C core, plus the Python-side
#: "saturated_samples" (more than SATURATED_LIMIT of the rows were clamped).
_REASON_BITS = [1 << k for k in range(7)]  # EC_MAGCAL_* bits 0-6 (7 is model_too_simple)
SATURATED_LIMIT = 0.05
MODELS = (4, 7, 10)
# A 4- or 7-element fit is "too simple" when the 10-element fit of the same
# samples fits much better: ec_magcal_model_too_simple() in the C core.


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
    coverage_pct: float = float("nan")
    field_spread_pct: float = float("nan")
    wobble_pct: float = float("nan")
    hard_iron_sigma_ut: float = float("nan")
    soft_iron_sigma: float = float("nan")
    heading_sigma_deg: float = float("nan")
    n_samples: int = 0
    n_dropped: int = 0
    refined: bool = False
    accepted: bool = False
    reasons: List[str] = field(default_factory=list)

    def apply(self, mag_ut) -> np.ndarray:
        """Calibrated field W^-1 (b - V) of (3,) or (n, 3) readings, uT."""
        b = np.asarray(mag_ut, dtype=np.float64)
        return (b - self.hard_iron_ut) @ self.inv_soft_iron.T

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "hard_iron_ut": [float(v) for v in self.hard_iron_ut],
            "inv_soft_iron": [[float(v) for v in row] for row in self.inv_soft_iron],
            "field_ut": float(self.field_ut),
            "fitted_field_ut": float(self.fitted_field_ut),
            "fit_error_pct": float(self.fit_error_pct),
            "coverage_pct": float(self.coverage_pct),
            "field_spread_pct": float(self.field_spread_pct),
            "wobble_pct": float(self.wobble_pct),
            "hard_iron_sigma_ut": float(self.hard_iron_sigma_ut),
            "soft_iron_sigma": float(self.soft_iron_sigma),
            "heading_sigma_deg": float(self.heading_sigma_deg),
            "n_samples": int(self.n_samples),
            "n_dropped": int(self.n_dropped),
            "refined": bool(self.refined),
            "accepted": bool(self.accepted),
            "reasons": list(self.reasons),
        }

    def to_json(self) -> str:
        """Indented JSON with each vector (and matrix row) on one line."""
        text = json.dumps(self.to_dict(), indent=2)
        flat = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]",
                      lambda m: "[" + ", ".join(p.strip() for p in m.group(1).split(",")) + "]", text)
        return flat + "\n"

    def save(self, path: Union[str, Path]) -> None:
        """Write the JSON atomically (what ``load_calibration`` reads)."""
        text = self.to_json()
        atomic_write(Path(path), lambda out: out.write(text))


def _mag_array(mag_ut, counts_per_ut) -> np.ndarray:
    try:
        b = np.asarray(mag_ut, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("mag_ut: expected numbers") from None
    if b.ndim != 2 or b.shape[1] != 3:
        raise InputError(f"mag_ut: expected shape (n, 3), got {b.shape}")
    if counts_per_ut is not None:
        if not (np.isfinite(counts_per_ut) and counts_per_ut > 0):
            raise InputError(f"counts_per_ut must be finite and > 0, got {counts_per_ut}")
        b = b / counts_per_ut
    return b


def _fit_one(model: int, b: np.ndarray, field_ut: float, refine: bool):
    st, fit, figures, why = _core.magcal_calibrate(model, b, field_ut, refine)
    return st, fit, figures, why


def calibrate(mag_ut, *, model: Union[str, int] = "auto", field_ut: Optional[float] = None,
              refine: bool = True, counts_per_ut: Optional[float] = None,
              saturated=None) -> CalibrationResult:
    """Fit a hard/soft-iron calibration to magnetometer samples.

    Parameters
    ----------
    mag_ut : array_like, (n, 3)
        Raw magnetometer readings, uT (or counts with ``counts_per_ut``).
        Rows with NaN or infinity are dropped and counted in ``n_dropped``.
    model : {'auto', 4, 7, 10}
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

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Wrong shape, all rows non-finite, fewer samples than the model has
        unknowns, an unknown model, a bad field_ut.
    """
    b = _mag_array(mag_ut, counts_per_ut)
    keep = np.all(np.isfinite(b), axis=1)
    n_sat = 0
    if saturated is not None:
        sat = np.asarray(saturated, dtype=bool).reshape(-1)
        if sat.shape[0] != b.shape[0]:
            raise InputError(f"saturated: expected {b.shape[0]} flags, got {sat.shape[0]}")
        n_sat = int(np.count_nonzero(sat & keep))
        keep &= ~sat
    if b.shape[0] and not keep.any():
        raise InputError("mag_ut: no usable rows (all non-finite or saturated)")
    b_used = np.ascontiguousarray(b[keep], dtype=np.float32)
    n_dropped = int(b.shape[0] - b_used.shape[0])
    if field_ut is None:
        ref = 0.0
    else:
        try:
            ref = float(field_ut)
        except (TypeError, ValueError):
            raise InputError(f"field_ut: expected a number, got {field_ut!r}") from None
        if not (np.isfinite(ref) and ref > 0):
            raise InputError(f"field_ut must be finite and > 0, got {field_ut}")
    if isinstance(model, str) and model.lower() == "auto":
        candidates = [m for m in (10, 7, 4) if b_used.shape[0] >= m]
        if not candidates:
            raise InputError(f"mag_ut: {b_used.shape[0]} usable samples; a 4-element fit needs 4")
    else:
        try:
            m = int(model)
        except (TypeError, ValueError):
            m = -1
        if m not in MODELS or isinstance(model, bool):
            raise InputError(f"model: expected auto, 4, 7 or 10, got {model!r}")
        if b_used.shape[0] < m:
            raise InputError(f"mag_ut: {b_used.shape[0]} usable samples; a {m}-element fit needs {m}")
        candidates = [m]
    results = []
    ten = None
    for m in candidates:
        st, fit, figures, why = _fit_one(m, b_used, ref, bool(refine))
        if st == 13:  # EC_ERR_DEGENERATE: no ellipsoid
            results.append(_failed(m, b_used.shape[0], n_dropped))
            continue
        if st:
            raise InputError(f"mag_ut: {_core.status_str(st)}")
        reasons = [_core.magcal_reason_str(bit) for bit in _REASON_BITS if why & bit]
        if b.shape[0] and n_sat > SATURATED_LIMIT * b.shape[0]:
            reasons.append("saturated_samples")
        if m < 10 and b_used.shape[0] >= 10:
            if ten is None:
                ten = _fit_one(10, b_used, ref, False)
            if ten[0] == 0 and _core.magcal_model_too_simple(fit[5], ten[1][5]):
                reasons.append("model_too_simple")
        res = _result(fit, figures, reasons, b_used.shape[0], n_dropped)
        if m == 10:
            ten = (st, fit)
        if res.accepted:
            return res
        results.append(res)
    return results[0]


def _result(fit, figures, reasons, n_samples, n_dropped) -> CalibrationResult:
    model_out, v, wi, b_ut, b_fit, fit_err, refined = fit
    coverage, spread, wobble, _, sig_v, sig_w, sig_h = figures
    return CalibrationResult(
        hard_iron_ut=np.array(v), inv_soft_iron=np.array(wi).reshape(3, 3),
        model=model_out, field_ut=b_ut, fitted_field_ut=b_fit, fit_error_pct=fit_err,
        coverage_pct=coverage, field_spread_pct=spread, wobble_pct=wobble,
        hard_iron_sigma_ut=sig_v, soft_iron_sigma=sig_w, heading_sigma_deg=sig_h,
        n_samples=int(n_samples), n_dropped=n_dropped, refined=bool(refined),
        accepted=not reasons, reasons=reasons)


def _failed(model: int, n: int, n_dropped: int) -> CalibrationResult:
    return CalibrationResult(hard_iron_ut=np.full(3, np.nan), inv_soft_iron=np.full((3, 3), np.nan),
                             model=model, n_samples=n, n_dropped=n_dropped, accepted=False,
                             reasons=["fit_failed"])
