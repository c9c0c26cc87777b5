"""Sensor error models (the C core's ecompass/sensor.h).

A :class:`SensorModel` describes one sensor's errors in its output units
(g for the accelerometer, uT for the magnetometer). Every term is optional
and zero by default; ``simulate(..., accel_sensor=..., mag_sensor=...)``
applies them, in this order, to the noise-free readings:

1. scale-factor error and misalignment, ``y = (1 + s) * (M @ x)``;
2. bias ``b`` plus a bias random walk (one step per sample);
3. white noise, from ``noise_rms`` or ``noise_density`` at the ODR;
4. quantisation to the LSB (ties to even);
5. saturation at +-``range``, flagged in ``saturated``.

Noise density d (units/sqrt(Hz), one-sided) at output data rate f has RMS
d * sqrt(f / 2) (white noise over the Nyquist band). A bias walk of
q units/sqrt(s) steps by q / sqrt(f) per sample.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass.errors import InputError

_ERRORS = {
    _core.EC_ERR_NOISE: "noise and bias walk must be finite and >= 0",
    _core.EC_ERR_CONFIG: (
        "bias, scale error (> -1), misalignment, lsb and range (>= 0) must be finite and within 1e6"
    ),
}

#: EC_SENSOR_IDEAL by field name: the one source of SensorModel's defaults.
_IDEAL = _core.SENSOR_IDEAL

#: The core's sensor record by field name: float32 scalars and flat vectors.
SensorRecord = dict[str, np.float32 | NDArray[np.float32]]


@dataclass(frozen=True)
class SensorModel:
    """One sensor's errors, output units (g or uT); all zero by default.

    bias, scale_error : 3 floats (scale_error is a fraction: gain 1 + s)
    misalignment : 3x3, cross-axis coupling near identity (None: identity)
    noise_rms : white noise RMS per axis
    noise_density : white noise density per sqrt(Hz); needs ``odr_hz``
        (give noise_rms or noise_density, not both)
    bias_walk : bias random walk per sqrt(s); needs ``odr_hz``
    lsb : quantisation step (0: none)
    range : full scale +-range (0: none)
    odr_hz : output data rate, Hz (for the density and walk)
    """

    bias: Sequence[float] = _IDEAL["bias"]
    scale_error: Sequence[float] = _IDEAL["scale_error"]
    misalignment: Sequence[Sequence[float]] | None = None
    noise_rms: float = _IDEAL["noise_rms"]
    noise_density: float | None = None
    bias_walk: float = _IDEAL["bias_walk"]
    lsb: float = _IDEAL["lsb"]
    range: float = _IDEAL["range"]
    odr_hz: float | None = None

    def __post_init__(self) -> None:
        """Each field a real number (or numbers) of the right kind, refused
        by name here rather than failing later inside a computation; values
        are range-checked where they are used (params())."""
        from ecompass._arrays import real_array, real_scalar

        for what in ("noise_rms", "bias_walk", "lsb", "range", "noise_density", "odr_hz"):
            v = getattr(self, what)
            if v is not None or what in ("noise_rms", "bias_walk", "lsb", "range"):
                real_scalar(v, f"SensorModel.{what}")
        for what in ("bias", "scale_error", "misalignment"):
            v = getattr(self, what)
            if v is not None or what != "misalignment":
                real_array(v, f"SensorModel.{what}", kinds="iuf")
        # given but unused is still checked: never a silent NaN
        if self.odr_hz is not None and not (math.isfinite(self.odr_hz) and self.odr_hz > 0):
            raise InputError(
                f"SensorModel.odr_hz: must be a finite rate > 0 Hz, got {self.odr_hz!r}"
            )

    def rms(self) -> float:
        """The white-noise RMS per axis, from the RMS or the density."""
        if self.noise_density is None:
            return float(self.noise_rms)
        return float(self.noise_density) * math.sqrt(self._odr("noise_density") / 2.0)

    def _odr(self, what: str) -> float:
        f = self.odr_hz
        if f is None or not (isinstance(f, (int, float)) and math.isfinite(f) and f > 0):
            raise InputError(f"{what} needs odr_hz, a finite rate > 0 Hz, got {f!r}")
        return float(f)

    def params(self, name: str, label: Callable[[str], str] | None = None) -> SensorRecord:
        """The core's sensor record (ec_sensor_model by field name, the shape
        of _core.SENSOR_IDEAL: float32 scalars and flat float32 vectors),
        checked; errors name ``name``.field, or ``label(field)`` when given
        (the CLI's option names)."""
        label = label or (lambda what: f"{name}.{what}")

        def num(v: object, what: str) -> float:
            try:
                # any value: float() refuses what is no number, named below
                x = float(v)  # type: ignore[arg-type]
            except (TypeError, ValueError, OverflowError):
                raise InputError(f"{label(what)}: expected a number, got {v!r:.40}") from None
            if not math.isfinite(x):
                raise InputError(f"{label(what)}: must be finite, got {v!r}")
            return x

        if self.noise_density is not None:
            d = num(self.noise_density, "noise_density")
            if d < 0:
                raise InputError(f"{label('noise_density')}: must be >= 0, got {d!r}")
            if self.noise_rms:
                raise InputError(f"{name}: give noise_rms or noise_density, not both")
        vec: list[float] = []
        for what, given in (("bias", self.bias), ("scale_error", self.scale_error)):
            v = list(np.reshape(np.asarray(given, dtype=object), -1))
            if len(v) != 3:
                raise InputError(f"{label(what)}: expected 3 numbers, got {len(v)}")
            vec += [num(x, what) for x in v]
        if min(vec[3:6]) <= -1:
            raise InputError(
                f"{label('scale_error')}: each must be > -1 (gain 1 + s > 0), got {vec[3:6]}"
            )
        mis = _IDEAL["misalignment"] if self.misalignment is None else self.misalignment
        m = list(np.reshape(np.asarray(mis, dtype=object), -1))
        if len(m) != 9:
            raise InputError(f"{label('misalignment')}: expected 9 numbers (3x3), got {len(m)}")
        vec += [num(x, "misalignment") for x in m]
        walk = num(self.bias_walk, "bias_walk")
        step = walk / math.sqrt(self._odr("bias_walk")) if walk > 0 else walk
        vec += [num(self.rms(), "noise"), step, num(self.lsb, "lsb"), num(self.range, "range")]
        with np.errstate(over="ignore"):
            p = np.asarray(vec, dtype=np.float64).astype(np.float32)
        record: SensorRecord = {
            "bias": p[0:3],
            "scale_error": p[3:6],
            "misalignment": p[6:15],
            "noise_rms": p[15],
            "bias_walk": p[16],
            "lsb": p[17],
            "range": p[18],
        }
        st = _core.sensor_check(record)
        if st:
            raise InputError(f"{name}: {_ERRORS.get(st, _core.status_str(st))}")
        return record


IDEAL = SensorModel()


def is_ideal(model: SensorModel | None, name: str) -> bool:
    """True when applying ``model`` changes nothing (checked: errors name ``name``)."""
    if model is None:
        return True
    mine, ideal = model.params(name), IDEAL.params(name)
    return all(np.array_equal(mine[k], ideal[k]) for k in ideal)


def apply(
    accel_model: SensorModel | None,
    mag_model: SensorModel | None,
    seed: int | None,
    accel: NDArray[np.float32],
    mag: NDArray[np.float32],
    clipped: NDArray[np.uint8],
) -> None:
    """Apply both models in place (C core); ``clipped`` gains 1 where a range was hit."""
    pa = (accel_model or IDEAL).params("accel_sensor")
    pm = (mag_model or IDEAL).params("mag_sensor")
    state = None
    if seed is not None:
        state = np.empty(4, np.uint32)
        _core.sensor_seed(seed, state)
    walk = np.zeros(6, np.float32)
    st = _core.sensor_apply(pa, pm, state, walk, accel, mag, clipped)
    if st:
        raise InputError(_core.status_str(st))


def stochastic(*models: SensorModel | None) -> bool:
    """True when any model draws from the generator (noise or walk)."""
    return any(m is not None and (m.rms() > 0 or m.bias_walk > 0) for m in models)


def counts(
    values: ArrayLike, counts_per_unit: float
) -> tuple[NDArray[np.int16], NDArray[np.bool_]]:
    """int16 counts by the simulation's rule (the core's ec_sensor_counts):
    round(float32(v * c)), ties to even, clamped to int16; returns (counts,
    clamped rows)."""
    v = np.ascontiguousarray(values, np.float32).reshape(-1, 3)
    out = np.empty(v.shape, np.int16)
    sat = np.zeros(v.shape[0], np.uint8)
    status = _core.sensor_counts(v, float(counts_per_unit), out, sat)
    if status:
        raise InputError(f"counts_per_unit: {_core.status_str(status)}")
    return out, sat.view(bool)
