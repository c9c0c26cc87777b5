"""Accelerometer calibration: offset b and a symmetric gain K (per-axis
scale and cross-axis), a = K (r - b), so that |a| = 1 g at rest
(``c/include/ecompass/accelcal.h`` documents the method).

From a log, the static samples (``ec_aided_static_adapt``) are fitted with
an ellipsoid (model 7: per-axis scale; 10: plus cross-axis; ``auto``: 10
when accepted, else 7); from the six HAL poses, offset and per-axis scale
come out directly (model 6).

Example
-------
>>> import numpy as np, ecompass
>>> sim = ecompass.simulate("ned", n=400, seed=2, orientations="uniform", accel_noise_g=0.002)
>>> raw = sim.accel_g * [1.03, 0.98, 1.0] + [0.03, -0.02, 0.01]
>>> cal = ecompass.calibrate_accel(raw)
>>> cal.accepted, np.round(cal.offset_g, 2).tolist()
(True, [0.03, -0.02, 0.01])
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass.csvio import atomic_write
from ecompass.errors import InputError

REASON_BITS = [
    _core.EC_ACCELCAL_TOO_FEW_SAMPLES,
    _core.EC_ACCELCAL_LOW_COVERAGE,
    _core.EC_ACCELCAL_SCALE_RANGE,
    _core.EC_ACCELCAL_FIT_ERROR,
    _core.EC_ACCELCAL_CROSS_AXIS,
    _core.EC_ACCELCAL_FIT_FAILED,
]
#: The six HAL poses in the C core's order (ec_hal_pose).
POSES = _core.HAL_POSES


@dataclass(frozen=True)
class AccelCalibration:
    """Offset b (g) and gain K: the calibrated accelerometer is K (r - b)."""

    offset_g: NDArray[np.float64]
    gain: NDArray[np.float64]
    model: int = 10
    fit_error_pct: float = float("nan")
    coverage_pct: float = float("nan")
    n_samples: int = 0
    accepted: bool = False
    reasons: list[str] = field(default_factory=list)

    @property
    def usable(self) -> bool:
        return bool(np.all(np.isfinite(self.offset_g)) and np.all(np.isfinite(self.gain)))

    def apply(self, accel_g: ArrayLike) -> NDArray[np.float64]:
        """Calibrated K (r - b) of (3,) or (n, 3) readings, g."""
        # float64 @ float64 is float64; NumPy's stubs type .T of an array of
        # unknown shape as Any
        out: NDArray[np.float64] = (
            np.asarray(accel_g, dtype=np.float64) - self.offset_g
        ) @ self.gain.T
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "sensor": "accel",
            "model": int(self.model),
            "offset_g": [float(v) for v in self.offset_g],
            "gain": [[float(v) for v in row] for row in self.gain],
            "fit_error_pct": float(self.fit_error_pct),
            "coverage_pct": float(self.coverage_pct),
            "n_samples": int(self.n_samples),
            "accepted": bool(self.accepted),
            "reasons": list(self.reasons),
        }

    def to_json(self) -> str:
        """Standard JSON: a non-finite figure is null."""
        from ecompass.jsontext import json_text

        return json_text(self.to_dict())

    def save(self, path: str | Path) -> None:
        """Write the JSON atomically; raises InputError for a failed fit."""
        if not self.usable:
            raise InputError(
                f"{path}: no accelerometer calibration to save ({', '.join(self.reasons)})"
            )
        text = self.to_json()
        atomic_write(Path(path), lambda out: out.write(text))


def _from_record(rec: _core.AccelCal) -> AccelCalibration:
    reasons = [_core.accelcal_reason_str(b) for b in REASON_BITS if rec.reasons & b]
    return AccelCalibration(
        offset_g=np.array(rec.offset),
        gain=np.array(rec.gain).reshape(3, 3),
        model=rec.model,
        fit_error_pct=rec.fit_error_pct,
        coverage_pct=rec.coverage_pct,
        n_samples=int(rec.n_samples),
        accepted=not reasons,
        reasons=reasons,
    )


def calibrate_accel(
    accel: ArrayLike | None = None,
    *,
    poses: Mapping[str, ArrayLike] | None = None,
    model: str | int = "auto",
    static_window: int | None = None,
    counts_per_g: float | None = None,
) -> AccelCalibration:
    """Fit an accelerometer calibration.

    Parameters
    ----------
    accel : array_like, (n, 3), optional
        A log, g (or counts with ``counts_per_g``). Its static samples are
        fitted; rows with NaN are never static.
    poses : mapping, optional
        Instead of a log: the mean reading of each of the six HAL poses
        (``x_down``, ``x_up``, ..., ``z_up``; the file ``hal solve`` reads).
        Gives offset and per-axis scale (model 6).
    model : {'auto', 7, 10}
        7: offset and per-axis scale; 10: plus cross-axis; auto: 10 when
        accepted, else 7.
    static_window : int, optional
        As in ``calibrate``: None decides from the data.

    Returns
    -------
    AccelCalibration
    """
    from ecompass._arrays import sensor_array, static_flags

    if (accel is None) == (poses is None):
        raise InputError("calibrate_accel: give either accel or poses")
    if poses is not None:
        missing = [p for p in POSES if p not in poses]
        if missing:
            raise InputError(f"poses: missing {', '.join(missing)}")
        from ecompass._arrays import real_array

        rows = [real_array(poses[k], f"poses: {k}") for k in POSES]  # masks honoured
        if any(v.shape != (3,) for v in rows):
            raise InputError("poses: expected three numbers per pose")
        p64 = np.array(rows, dtype=np.float64)
        p = sensor_array(p64, "poses", counts_per_g, "counts_per_g")
        rec = _core.accelcal_six_pose(np.ascontiguousarray(p.reshape(18), dtype=np.float32))
        if rec.status:
            raise InputError(f"poses: {_core.status_str(rec.status)}")
        return _from_record(rec)
    a32 = np.ascontiguousarray(sensor_array(accel, "accel", counts_per_g, "counts_per_g"))
    static, _ = static_flags(a32, static_window)
    picked = np.ascontiguousarray(a32[static.astype(bool)])
    if model == "auto":
        models = [_core.EC_MAGCAL_MODEL_10, _core.EC_MAGCAL_MODEL_7]
    elif model in (7, 10, "7", "10") and not isinstance(model, bool):
        models = [int(model)]
    else:
        raise InputError(f"model: expected auto, 7 or 10, got {model!r}")
    results = []
    for m in models:
        if picked.shape[0] < m:
            results.append(
                AccelCalibration(
                    np.full(3, np.nan),
                    np.full((3, 3), np.nan),
                    model=m,
                    n_samples=int(picked.shape[0]),
                    reasons=["too_few_samples"],
                )
            )
            continue
        rec = _core.accelcal_fit(m, picked)
        if rec.status:
            raise InputError(f"accel: {_core.status_str(rec.status)}")
        res = _from_record(rec)
        if res.accepted:
            return res
        results.append(res)
    return results[0]


#: What the accel_calibration= arguments accept.
AccelCalibrationLike = AccelCalibration | Mapping[str, Any] | str | Path


@overload
def as_accel_calibration(obj: None, name: str = ...) -> None: ...
@overload
def as_accel_calibration(obj: AccelCalibrationLike, name: str = ...) -> AccelCalibration: ...
@overload
def as_accel_calibration(obj: object, name: str = ...) -> AccelCalibration | None: ...
def as_accel_calibration(obj: object, name: str = "accel_calibration") -> AccelCalibration | None:
    """An AccelCalibration from itself, a mapping with the JSON keys or a
    JSON path; None stays None."""
    if obj is None:
        return obj
    if isinstance(obj, AccelCalibration):  # built by hand: offset and gain checked as a JSON's
        as_accel_calibration({"offset_g": obj.offset_g, "gain": obj.gain}, name)
        return obj
    if isinstance(obj, (str, Path)):
        from ecompass.calibration import read_json_object

        doc: dict[str, object] = read_json_object(obj)
        return as_accel_calibration(doc, str(obj))
    if not isinstance(obj, Mapping):
        raise InputError(f"{name}: expected an AccelCalibration, a mapping or a JSON path")
    from ecompass._arrays import as_float32, real_array

    for key in ("offset_g", "gain"):
        if key not in obj:
            raise InputError(f"{name}: missing key {key!r}")
    b = real_array(obj["offset_g"], f"{name}: offset_g", kinds="iuf")
    k = real_array(obj["gain"], f"{name}: gain", kinds="iuf")
    # the core applies them in float32: beyond its range is as bad as inf
    if (
        b.shape != (3,)
        or k.shape != (3, 3)
        or not (np.all(np.isfinite(as_float32(b))) and np.all(np.isfinite(as_float32(k))))
    ):
        raise InputError(
            f"{name}: expected finite offset_g (3) and gain (3x3) within float32 range"
        )
    if not abs(np.linalg.det(k)) > 1e-6:
        raise InputError(f"{name}: gain is singular")
    model = obj.get("model", 10)
    if isinstance(model, bool) or not isinstance(model, (int, float)) or model not in (6, 7, 10):
        raise InputError(f"{name}: model must be 6, 7 or 10, got {model!r:.40}")
    accepted = obj.get("accepted", True)
    if not isinstance(accepted, (bool, np.bool_)):
        raise InputError(f"{name}: accepted must be true or false, got {accepted!r:.40}")
    reasons = obj.get("reasons", [])
    if not isinstance(reasons, (list, tuple)) or not all(isinstance(r, str) for r in reasons):
        raise InputError(f"{name}: reasons must be a list of names, got {reasons!r:.40}")
    return AccelCalibration(
        offset_g=b, gain=k, model=int(model), accepted=bool(accepted), reasons=list(reasons)
    )
