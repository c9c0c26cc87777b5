"""Turning user input into the real arrays and scalars the C core takes.

NumPy converts complex input to float by dropping the imaginary part (with
a ComplexWarning at most), and float64 values beyond float32's range to inf
(with a RuntimeWarning). Here complex input is refused naming the argument,
a masked array's masked entries become NaN (missing), and the float32 cast
is silent: the caller checks finiteness *after* it, so 1e39 counts as
non-finite exactly like inf.
"""

from __future__ import annotations

from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from ecompass import _core
from ecompass.errors import InputError

#: Largest static_window (half-window, samples): 10 s either side at 1 kHz.
MAX_STATIC_WINDOW = 10_000


def _is_complex(x: object) -> bool:
    return isinstance(x, (complex, np.complexfloating))


def _unmasked(value: np.ma.MaskedArray[Any, Any], name: str) -> NDArray[Any]:
    """A NumPy masked array as a plain one whose masked entries are NaN:
    missing, as NaN is everywhere (a row the eCompass marks nonfinite, a
    sample the fits drop). Without the mask np.asarray would use the hidden
    values as readings."""
    if not np.ma.is_masked(value):
        return np.ma.getdata(value)
    kind = value.dtype.kind
    if kind == "c":
        raise InputError(f"{name}: complex values are not accepted")
    if kind not in "iuf":
        raise InputError(
            f"{name}: a masked array of dtype {value.dtype} cannot mark "
            "entries missing (NaN); give numbers"
        )
    dtype = value.dtype if kind == "f" else np.float64
    return np.ma.filled(value.astype(dtype), np.nan)


@overload
def real_array(
    value: object, name: str, dtype: type[np.float64] = ..., kinds: str = ...
) -> NDArray[np.float64]: ...
@overload
def real_array(
    value: object, name: str, dtype: DTypeLike | None, kinds: str = ...
) -> NDArray[Any]: ...
def real_array(
    value: object, name: str, dtype: DTypeLike | None = np.float64, kinds: str = ""
) -> NDArray[Any]:
    """``value`` as an array of ``dtype``; InputError naming ``name`` for
    complex values, ragged nesting or anything that is not a number.
    ``kinds`` (e.g. "iuf"): only input of these dtype kinds is taken, so that
    strings, bools or objects are refused rather than converted."""
    if isinstance(value, np.ma.MaskedArray):
        value = _unmasked(value, name)
    try:
        arr = np.asarray(value)
        if arr.dtype.kind == "c" or (arr.dtype.kind == "O" and any(map(_is_complex, arr.flat))):
            raise InputError(f"{name}: complex values are not accepted")
        if kinds and arr.dtype.kind not in kinds:
            raise InputError(f"{name}: expected real numbers, got dtype {arr.dtype}")
        return np.asarray(arr, dtype=dtype)
    except (TypeError, ValueError, OverflowError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{name}: expected numbers") from None


def real_scalar(value: object, name: str) -> float:
    """``value`` as a Python float: a real number, not None, a bool, a
    string or an array (an integer beyond float range is refused, not an OverflowError)."""
    if value is None or isinstance(value, (bool, np.bool_, str, bytes)):
        raise InputError(f"{name}: expected a number, got {value!r:.40}")
    arr = real_array(value, name)
    if arr.ndim != 0:
        raise InputError(f"{name}: expected a number, got shape {arr.shape}")
    return float(arr)


def as_float32(arr: ArrayLike) -> NDArray[np.float32]:
    """C-contiguous float32 copy (or view) of ``arr``; values beyond
    float32's range become +-inf without a warning."""
    with np.errstate(over="ignore", invalid="ignore"):
        return np.ascontiguousarray(arr, dtype=np.float32)


def sensor_array(
    values: object, name: str, counts: object = None, counts_name: str = ""
) -> NDArray[np.float32]:
    """(n, 3) real readings of one sensor as float32, divided by ``counts``
    (per unit) when given; refusals name ``name`` / ``counts_name``. The
    magnetometer's reader, and the accelerometer calibration's."""
    b = real_array(values, name)
    if b.ndim != 2 or b.shape[1] != 3:
        raise InputError(f"{name}: expected shape (n, 3), got {b.shape}")
    if counts is not None:
        counts = real_scalar(counts, counts_name)
        if not (np.isfinite(counts) and counts > 0):
            raise InputError(f"{counts_name} must be finite and > 0, got {counts}")
        with np.errstate(over="ignore"):  # a tiny scale: inf, dropped below
            b = b / counts
    # The core works in float32: values beyond its range are inf, and are
    # dropped below like inf and NaN.
    return as_float32(b)


def static_window_arg(value: object) -> int | None:
    """The half-window as an int in [0, MAX_STATIC_WINDOW], or None (decide
    from the data); the core takes a uint32: a negative or huge value would wrap."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"static_window: expected an integer, got {value!r}")
    if not 0 <= value <= MAX_STATIC_WINDOW:
        raise InputError(f"static_window: must lie in [0, {MAX_STATIC_WINDOW}], got {value}")
    return int(value)


def static_flags(
    acc: NDArray[np.float32], static_window: int | None
) -> tuple[NDArray[np.uint8], _core.StaticInfo]:
    """Static flags (uint8) and the C core's StaticInfo of float32 (n, 3)
    accelerometer rows; static_window None decides from the data."""
    hw = static_window_arg(static_window)
    if hw is None:
        hw = _core.EC_AIDED_STATIC_WINDOW_AUTO
    static = np.zeros(acc.shape[0], np.uint8)
    info = _core.static_adapt(acc, static, hw)
    return static, info
