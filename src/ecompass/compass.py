"""Tilt-compensated eCompass in the NED, Android and Windows 8 frames.

From accelerometer and (calibrated) magnetometer readings recover R (earth ->
device, the frame's eq. 1-3), its quaternion, roll, pitch and yaw in the
frame's ranges, the compass heading, the inclination and the field strength.
The method, the ranges and the singular sets are documented in
``c/include/ecompass/compass.h`` and ``docs/ecompass.md``.

Example
-------
>>> import ecompass
>>> sim = ecompass.simulate("android", roll_deg=10, pitch_deg=-20, yaw_deg=135)
>>> att = ecompass.attitude("android", sim.accel_g, sim.mag_ut)
>>> [round(float(x), 3) for x in (att.roll_deg[0], att.pitch_deg[0], att.heading_deg[0])]
[10.0, -20.0, 135.0]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass._arrays import as_float32, real_array, real_scalar
from ecompass.accelcal import AccelCalibrationLike
from ecompass.calibration import CalibrationLike, as_calibration
from ecompass.errors import InputError
from ecompass.frames import frame_code

#: Per-sample status codes (ec_compass_status) and their names.
_STATUS_CODES = {
    "ok": _core.EC_COMPASS_OK,
    "free_fall": _core.EC_COMPASS_FREE_FALL,
    "no_field": _core.EC_COMPASS_NO_FIELD,
    "field_parallel": _core.EC_COMPASS_FIELD_PARALLEL,
    "nonfinite": _core.EC_COMPASS_NONFINITE,
}
#: Names indexed by the status code.
STATUS_NAMES = tuple(sorted(_STATUS_CODES, key=_STATUS_CODES.__getitem__))


#: One sample gives a float32 scalar, n samples an array.
Float32Out = np.float32 | NDArray[np.float32]
_S = TypeVar("_S", bound=np.generic)


@dataclass(frozen=True)
class Attitude:
    """Solved orientations. One sample in gives scalars (and a (3, 3)
    rotation, a (4,) quaternion); n samples give arrays with a leading n.

    ``quaternion`` is scalar-first (w, x, y, z), Hamilton convention, the
    unit quaternion whose rotation matrix is ``rotation``, with w >= 0.
    Samples whose ``status`` is not 0 ("ok") hold NaN in every output.
    """

    frame: str
    roll_deg: Float32Out
    pitch_deg: Float32Out
    yaw_deg: Float32Out
    heading_deg: Float32Out
    inclination_deg: Float32Out
    field_ut: Float32Out
    rotation: NDArray[np.float32]
    quaternion: NDArray[np.float32]
    status: np.uint8 | NDArray[np.uint8]
    true_heading_deg: Float32Out | None = None

    @property
    def ok(self) -> np.bool_ | NDArray[np.bool_]:
        """True where the sample was solved."""
        # a uint8 compared with an int is a bool (NumPy's stubs type == as Any)
        ok: np.bool_ | NDArray[np.bool_] = self.status == _core.EC_COMPASS_OK
        return ok

    @property
    def status_names(self) -> NDArray[np.object_]:
        """The status as words: ok, free_fall, no_field, field_parallel, nonfinite."""
        # indexed by an array or a scalar (NumPy's stubs type the latter as Any)
        names: NDArray[np.object_] = np.asarray(STATUS_NAMES, dtype=object)[self.status]
        return names


def _readings(value: ArrayLike, name: str, scale: float | None) -> NDArray[np.float32]:
    """(n, 3) C-contiguous float32 in the physical unit; float32 input is
    used as it is (no copy), counts are divided by their scale."""
    arr = real_array(value, name, dtype=None)
    if arr.dtype != np.float32 or scale is not None:
        arr = real_array(arr, name)
    if arr.ndim not in (1, 2) or arr.shape[-1] != 3:
        raise InputError(f"{name}: expected shape (3,) or (n, 3), got {arr.shape}")
    if scale is not None:
        scale = real_scalar(scale, f"{name}: counts per unit")
        if not (np.isfinite(scale) and scale > 0):
            raise InputError(f"{name}: counts per unit must be finite and > 0, got {scale}")
        with np.errstate(over="ignore"):  # a tiny scale: inf, marked nonfinite by the core
            arr = arr / scale
    # beyond float32's range is inf: the core marks the sample nonfinite
    return as_float32(arr.reshape(-1, 3))


def _wrap360(x: NDArray[np.float32]) -> NDArray[np.float32]:
    r = np.mod(x, np.float32(360.0)).astype(np.float32)
    # float32 either way (NumPy's stubs type np.where's result as Any)
    wrapped: NDArray[np.float32] = np.where(r >= 360.0, np.float32(0.0), r)
    return wrapped


def attitude(
    frame: str,
    accel: ArrayLike,
    mag: ArrayLike,
    *,
    calibration: CalibrationLike = None,
    declination_deg: float | None = None,
    counts_per_g: float | None = None,
    counts_per_ut: float | None = None,
    accel_calibration: AccelCalibrationLike | None = None,
) -> Attitude:
    """Solve the eCompass for (3,) or (n, 3) readings.

    Parameters
    ----------
    frame : {'ned', 'android', 'win8'}
    accel : array_like, (3,) or (n, 3)
        Accelerometer in the frame's convention, g (only its direction is used).
    mag : array_like, (3,) or (n, 3)
        Magnetometer, uT (raw when ``calibration`` is given).
    calibration : Calibration, mapping, or path to a calibration JSON, optional
        Applied first: Bc = W^-1 (Bp - V).
    declination_deg : float, optional
        Magnetic declination, east positive; adds ``true_heading_deg``.
    counts_per_g, counts_per_ut : float, optional
        Give these when ``accel`` / ``mag`` are int16 counts.
    accel_calibration : AccelCalibration, mapping or JSON path, optional
        Applied to the accelerometer first: K (r - b) (``calibrate_accel``).

    Returns
    -------
    Attitude
        With a per-sample ``status`` (0 = ok) and NaN outputs where not ok.
    """
    code = frame_code(frame)
    a = _readings(accel, "accel", counts_per_g)
    m = _readings(mag, "mag", counts_per_ut)
    if a.shape != m.shape:
        raise InputError(f"accel and mag differ in shape: {a.shape} vs {m.shape}")
    if accel_calibration is not None:
        from ecompass.accelcal import as_accel_calibration

        acal = as_accel_calibration(accel_calibration)
        a = np.ascontiguousarray(acal.apply(a), dtype=np.float32)
    cal = as_calibration(calibration)
    if declination_deg is not None:
        declination_deg = real_scalar(declination_deg, "declination_deg")
        if not (np.isfinite(declination_deg) and abs(declination_deg) <= 180):
            raise InputError(f"declination_deg must lie in [-180, 180], got {declination_deg}")
    n = a.shape[0]
    outs = [np.empty(n, np.float32) for _ in range(6)]
    rot = np.empty((n, 3, 3), np.float32)
    quat = np.empty((n, 4), np.float32)
    status = np.empty(n, np.uint8)
    st = _core.compass_batch(
        code, a, m, None if cal is None else cal.as_record(), *outs, rot, quat, status
    ).status
    if st:
        raise InputError(f"calibration: {_core.status_str(st)}")
    true_heading = None
    if declination_deg is not None:
        true_heading = _wrap360(outs[3] + np.float32(declination_deg))
    single = np.ndim(accel) == 1

    def pick(x: NDArray[_S]) -> _S | NDArray[_S]:
        """One sample in: its value; else all of them."""
        return x[0] if single else x

    return Attitude(
        frame=frame.lower(),
        roll_deg=pick(outs[0]),
        pitch_deg=pick(outs[1]),
        yaw_deg=pick(outs[2]),
        heading_deg=pick(outs[3]),
        inclination_deg=pick(outs[4]),
        field_ut=pick(outs[5]),
        rotation=rot[0] if single else rot,
        quaternion=quat[0] if single else quat,
        status=pick(status),
        true_heading_deg=None if true_heading is None else pick(true_heading),
    )


def heading(
    frame: str,
    accel: ArrayLike,
    mag: ArrayLike,
    *,
    calibration: CalibrationLike = None,
    counts_per_g: float | None = None,
    counts_per_ut: float | None = None,
) -> tuple[Float32Out, np.uint8 | NDArray[np.uint8]]:
    """The compass heading alone (``ec_compass_heading``), for (3,) or (n, 3)
    readings: ``attitude(...).heading_deg`` within 1e-4 deg, without R, the
    quaternion and the other angles.

    Returns ``(heading_deg, status)``: degrees in [0, 360), NaN and a nonzero
    status where ``attitude`` reports one.
    """
    code = frame_code(frame)
    a = _readings(accel, "accel", counts_per_g)
    m = _readings(mag, "mag", counts_per_ut)
    if a.shape != m.shape:
        raise InputError(f"accel and mag differ in shape: {a.shape} vs {m.shape}")
    cal = as_calibration(calibration)
    record = None if cal is None else cal.as_record()
    if record is not None and not all(np.isfinite(v).all() for v in record.values()):
        raise InputError("calibration: nonfinite")  # as attitude() reports it
    n = a.shape[0]
    out, status = np.empty(n, np.float32), np.empty(n, np.uint8)
    _core.compass_heading(code, a, m, record, out, status)
    if np.ndim(accel) == 1:
        return out[0], status[0]
    return out, status


def tilt(
    frame: str, accel: ArrayLike, *, counts_per_g: float | None = None
) -> tuple[Float32Out, Float32Out, np.uint8 | NDArray[np.uint8]]:
    """Accelerometer-only roll and pitch (heading unknown).

    Returns ``(roll_deg, pitch_deg, status)`` for (3,) or (n, 3) input; NaN
    and a nonzero status (free_fall, nonfinite) where it cannot be solved.
    """
    code = frame_code(frame)
    a = _readings(accel, "accel", counts_per_g)
    n = a.shape[0]
    roll, pitch, status = np.empty(n, np.float32), np.empty(n, np.float32), np.empty(n, np.uint8)
    _core.compass_tilt(code, a, roll, pitch, status)
    if np.ndim(accel) == 1:
        return roll[0], pitch[0], status[0]
    return roll, pitch, status
