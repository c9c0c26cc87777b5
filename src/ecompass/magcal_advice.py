"""What to do about a refused magnetometer calibration: one sentence a
user can act on per reason word, with the figure behind it. The words
are those of ecompass.magcal (the C core's EC_MAGCAL_* and aided bits);
this module only writes text, it decides nothing."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ecompass import _core

# The C core's EC_MAGCAL_LIMITS_DEFAULT: the field range an accepted fit has.
_LIMITS = _core.magcal_default_limits()


def _num(x: float | None, unit: str, fmt: str = ".2f") -> str:
    return "unknown" if x is None or not np.isfinite(x) else f"{x:{fmt}}{unit}"


def _pct(x: float | None) -> str:
    return _num(x, " %", ".0f")


class AdviceFigures(Protocol):
    """The figures of a result the advice quotes (a CalibrationResult's)."""

    @property
    def coverage_pct(self) -> float | None: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def fitted_field_ut(self) -> float | None: ...
    @property
    def fit_error_pct(self) -> float | None: ...
    @property
    def heading_sigma_deg(self) -> float | None: ...
    @property
    def dip_std_deg(self) -> float | None: ...
    @property
    def dip_bound_deg(self) -> float | None: ...


def advice(reason: str, r: AdviceFigures) -> str:
    """One actionable sentence for a reason word of the result ``r`` (a
    CalibrationResult), with the figure behind it; an unknown word as it is."""
    words = {
        "insufficient_coverage": f"coverage {_pct(r.coverage_pct)}: turn the board through more "
        "orientations, including upside down",
        "too_few_samples": f"{r.n_samples} samples: record longer while turning the board",
        "field_out_of_range": f"fitted field {_num(r.fitted_field_ut, ' uT', '.4g')} outside "
        f"[{_LIMITS.min_field_ut:g}, {_LIMITS.max_field_ut:g}] uT: check the "
        "unit (--counts-per-ut) or move away from iron",
        "fit_error_too_high": f"fit error {_num(r.fit_error_pct, ' %')}: keep magnets and "
        "currents away while recording, or try a higher model",
        "implausible_soft_iron": "the fitted soft iron is implausibly strong: record again away "
        "from iron, turning through all orientations",
        "uncertain": f"predicted heading uncertainty {_num(r.heading_sigma_deg, ' deg')}: turn "
        "the board through more orientations",
        "saturated_samples": "too many saturated samples: lower the magnetometer gain or move "
        "away from the magnet",
        "model_too_simple": "this model cannot express the soft iron: use model 10",
        "fit_failed": "no ellipsoid fits the samples (all in one plane?): tilt the board, not "
        "only turn it flat",
        "dip_spread_increased": "the calibration makes the dip angle vary more than the raw "
        "data: check the accelerometer is mounted with the magnetometer",
        "dip_spread_too_high": f"dip spread {_num(r.dip_std_deg, ' deg')} (bound "
        f"{_num(r.dip_bound_deg, ' deg')}): hold the board still at each "
        "orientation, or calibrate the accelerometer",
    }
    return words.get(reason, reason)
