"""Magnetic calibration parameters: V and W^-1, applied as
Bc = W^-1 (Bp - V) (the note's eq. 25 inverted).

The JSON form, shared by ``ecompass calibrate`` and ``ecompass heading``::

    {"hard_iron_ut": [Vx, Vy, Vz], "inv_soft_iron": [[...], [...], [...]], ...}

Other keys are kept but not needed here.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass._arrays import as_float32, real_array
from ecompass.errors import InputError


@dataclass(frozen=True)
class Calibration:
    """Hard iron V (uT, device frame) and inverse soft iron W^-1."""

    hard_iron_ut: NDArray[np.float64]
    inv_soft_iron: NDArray[np.float64]
    #: Q: rotation from the magnetometer's to the accelerometer's axes, or None
    accel_to_mag_rotation: NDArray[np.float64] | None = None
    #: the fit's verdict when its source carried one ("accepted" in the
    #: JSON), else None; ``ecompass heading`` refuses False without --force
    accepted: bool | None = None

    def as_record(self) -> dict[str, NDArray[np.float32]]:
        """The C core's calibration record (docs/python-c-contract.md):
        ``hard_iron_ut`` V and ``inv_soft_iron`` W^-1 row-major as float32,
        or Q W^-1 when a mounting rotation Q was fitted (the calibrated
        field in accelerometer axes is Q W^-1 (Bp - V))."""
        w = self.inv_soft_iron
        if self.accel_to_mag_rotation is not None:
            w = np.asarray(self.accel_to_mag_rotation) @ w
        return {
            "hard_iron_ut": as_float32(np.reshape(self.hard_iron_ut, 3)),
            "inv_soft_iron": as_float32(np.reshape(w, 9)),
        }

    def as_params(self) -> NDArray[np.float32]:
        """The record's 12 float32 values in one vector: V, then W^-1
        row-major (or Q W^-1), for callers that store them flat."""
        r = self.as_record()
        return np.concatenate([r["hard_iron_ut"], r["inv_soft_iron"]])

    def to_dict(self) -> dict[str, Any]:
        d = {
            "hard_iron_ut": self.hard_iron_ut.tolist(),
            "inv_soft_iron": self.inv_soft_iron.tolist(),
        }
        if self.accel_to_mag_rotation is not None:
            d["accel_to_mag_rotation"] = np.asarray(self.accel_to_mag_rotation).tolist()
        return d


def _from_mapping(data: Mapping[str, Any], where: str) -> Calibration:
    for key in ("hard_iron_ut", "inv_soft_iron"):
        if key not in data:
            raise InputError(f"{where}: missing key {key!r}")
    v = real_array(data["hard_iron_ut"], f"{where}: hard_iron_ut")
    w = real_array(data["inv_soft_iron"], f"{where}: inv_soft_iron")
    if v.shape != (3,):
        raise InputError(f"{where}: hard_iron_ut must have 3 numbers, got shape {v.shape}")
    if w.shape != (3, 3):
        raise InputError(f"{where}: inv_soft_iron must be 3x3, got shape {w.shape}")
    if not (np.all(np.isfinite(as_float32(v))) and np.all(np.isfinite(as_float32(w)))):
        raise InputError(f"{where}: calibration values must be finite (and within float32 range)")
    scale = np.prod(np.linalg.norm(w, axis=1))  # float32-range entries: no overflow
    if not (scale > 0 and abs(np.linalg.det(w)) >= 1e-9 * scale):
        raise InputError(f"{where}: inv_soft_iron is singular")
    q = data.get("accel_to_mag_rotation")
    if q is not None:
        q = real_array(q, f"{where}: accel_to_mag_rotation")
        with np.errstate(all="ignore"):  # huge entries: q q^T overflows, and is refused
            bad = (
                q.shape != (3, 3)
                or not np.all(np.isfinite(q))
                or not np.allclose(q @ q.T, np.eye(3), atol=1e-4)
                or np.linalg.det(q) < 0
            )
        if bad:
            raise InputError(f"{where}: accel_to_mag_rotation must be a 3x3 rotation")
    accepted = data.get("accepted")
    if accepted is not None and not isinstance(accepted, (bool, np.bool_)):
        raise InputError(f"{where}: accepted must be true or false, got {accepted!r:.40}")
    return Calibration(
        hard_iron_ut=v,
        inv_soft_iron=w,
        accel_to_mag_rotation=q,
        accepted=None if accepted is None else bool(accepted),
    )


class CalibrationFields(Protocol):
    """Any object with a calibration's attributes (a Fit record, say)."""

    @property
    def hard_iron_ut(self) -> ArrayLike: ...
    @property
    def inv_soft_iron(self) -> ArrayLike: ...


#: What the calibration= arguments accept.
CalibrationLike = None | Calibration | Mapping[str, Any] | str | Path | CalibrationFields


def as_calibration(obj: object, name: str = "calibration") -> Calibration | None:
    """A Calibration from a Calibration, a mapping with the JSON keys, an
    object with those attributes, or a path to a JSON file; None stays None."""
    if obj is None:
        return obj
    if isinstance(obj, Calibration):  # built by hand: its fields checked as a JSON's are
        return _from_mapping(vars(obj), name)
    if isinstance(obj, (str, Path)):
        return load_calibration(obj)
    if isinstance(obj, Mapping):
        return _from_mapping(obj, name)
    if hasattr(obj, "hard_iron_ut") and hasattr(obj, "inv_soft_iron"):
        return _from_mapping(
            {
                "hard_iron_ut": obj.hard_iron_ut,
                "inv_soft_iron": obj.inv_soft_iron,
                "accel_to_mag_rotation": getattr(obj, "accel_to_mag_rotation", None),
                "accepted": getattr(obj, "accepted", None),
            },
            name,
        )
    raise InputError(
        f"{name}: expected a Calibration, a mapping or a JSON path, got {type(obj).__name__}"
    )


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration JSON file (the format ``ecompass calibrate`` writes)."""
    return _from_mapping(read_json_object(path), str(path))


def read_json_object(path: str | Path) -> dict[str, Any]:
    """A JSON file holding one object: bad JSON, a nesting too deep for the
    parser and anything but an object are each one clear InputError."""
    from ecompass.csvio import read_text

    text = read_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise InputError(f"{path}: JSON nested too deeply") from None
    except ValueError as exc:  # an integer beyond Python's digit limit
        raise InputError(f"{path}: not usable JSON ({str(exc).split(';')[0]})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object")
    return data
