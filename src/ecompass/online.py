"""Online magnetic calibration, the firmware engine of ``ecompass/online.h``
driven from Python: the same C code, for testing and simulation.

Example
-------
>>> import numpy as np, ecompass
>>> cal = ecompass.OnlineCalibrator(capacity=256)
>>> sim = ecompass.simulate("ned", n=3000, seed=1, orientations="uniform",
...                         hard_iron_ut=(40, -20, 30), mag_noise_ut=0.3)
>>> cal.update(sim.mag_ut)
True
>>> cal.result.hard_iron_ut.round(1), cal.state["state"]
(array([ 40., -20.,  30.]), 'collecting')
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any, Literal, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass._arrays import as_float32, real_array
from ecompass.errors import InputError
from ecompass.magcal import REASON_BITS, CalibrationResult

if TYPE_CHECKING:
    from typing_extensions import Self

#: What a step decided (ec_online_event), indexed by the event code: the C names.
EVENTS = _core.ONLINE_EVENTS


def _shortest(v: object) -> object:
    """A C default as the shortest decimal that is the same float32 (0.05,
    not 0.05000000074505806), so the signature shows what online.c writes."""
    if isinstance(v, tuple):
        return tuple(_shortest(x) for x in v)
    return float(str(np.float32(v))) if isinstance(v, float) else v


#: EC_ONLINE_CONFIG_DEFAULT, the one source of the defaults below (the C
#: initialiser's fields: ints, floats and a tuple of ints, Any in the stub).
_DEFAULT: dict[str, Any] = {k: _shortest(v) for k, v in _core.ONLINE_CONFIG_DEFAULT.items()}


def _integer(name: str, v: object) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise InputError(f"{name}: expected an integer, got {type(v).__name__}")
    return int(v)


def _real(name: str, v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise InputError(f"{name}: expected a real number, got {type(v).__name__}")
    try:
        return float(v)
    except OverflowError:  # an int beyond float range
        raise InputError(f"{name}: out of range, got {v!r:.40}") from None


def _samples(name: str, value: ArrayLike, width: int) -> NDArray[np.float32]:
    """value as a C-contiguous float32 array of shape (n, width), refusing
    other shapes, complex and non-numeric input (strings, bools, objects)
    by name."""
    a = real_array(value, name, dtype=None, kinds="iuf")
    shapes = f"({width},) or (n, {width})" if width > 1 else "() or (n,)"
    if width > 1 and not (a.shape == (width,) or (a.ndim == 2 and a.shape[1] == width)):
        raise InputError(f"{name}: expected shape {shapes}, got {a.shape}")
    if width == 1 and a.ndim > 1:
        raise InputError(f"{name}: expected shape {shapes}, got {a.shape}")
    return as_float32(a).reshape(-1, width)


class OnlineState(TypedDict):
    """``OnlineCalibrator.state``: where the engine is and what it last decided."""

    state: Literal["fitting", "collecting"]
    n_stored: int
    n_updates: int
    calibrated: bool
    stale: bool
    aged_error_pct: float
    last_model: int
    last_reasons: list[str]
    last_aided: bool
    n_static: int
    accel_noise_g: float
    n_accepted: int
    n_rejected: int
    n_resets: int


class OnlineCalibrator(_core.OnlineEngine):
    """The online calibration engine (C core, ``_core.OnlineEngine``) with its
    own storage.

    Parameters mirror ``ec_online_config``: ``capacity`` stored samples
    (16..4096), ``slice_samples`` sample visits per step (>= 1),
    ``min_samples`` stored samples before trying 4, 7 and 10 elements
    (>= 4, 7, 10 and <= capacity), ``fit_interval`` updates between fit
    rounds (>= 1), ``min_distance_ut`` duplicate distance (L1, >= 0),
    ``age_pct_per_day`` fit-error aging (>= 0), ``update_rate_hz`` clock
    without times (> 0), ``change_window`` (>= 1) and ``change_misfit_pct``
    (> 0) for detecting a changed magnetic environment; with the
    accelerometer (``update(..., accel_g=...)``), ``static_tol_g`` (|a|
    within this of 1 g, 0 < tol < 1), ``static_max_std_g`` (std of |a| over
    5 samples, > 0) for the static test and ``max_dip_std_deg`` (> 0) for
    the aided fit's acceptance. A value of the wrong
    type or out of range raises InputError naming it. Memory:
    ``state_bytes + storage_bytes``.

    Threads: every call holds the engine's own lock, so concurrent calls on
    one object run one after another (``update`` runs without the GIL).
    ``copy.copy`` and ``copy.deepcopy`` give an independent engine with its
    own storage; pickling is refused (TypeError): persist the calibration
    with ``to_bytes``/``restore``.
    """

    #: the event (EVENTS) of each sample of the last ``update``
    events: NDArray[np.uint8]

    def __init__(
        self,
        capacity: int = _DEFAULT["capacity"],
        *,
        slice_samples: int = _DEFAULT["slice_samples"],
        min_samples: Iterable[int] = _DEFAULT["min_samples"],
        fit_interval: int = _DEFAULT["fit_interval"],
        min_distance_ut: float = _DEFAULT["min_distance_ut"],
        age_pct_per_day: float = _DEFAULT["age_pct_per_day"],
        update_rate_hz: float = _DEFAULT["update_rate_hz"],
        change_window: int = _DEFAULT["change_window"],
        change_misfit_pct: float = _DEFAULT["change_misfit_pct"],
        static_tol_g: float = _DEFAULT["static_tol_g"],
        static_max_std_g: float = _DEFAULT["static_max_std_g"],
        max_dip_std_deg: float = _DEFAULT["max_dip_std_deg"],
    ) -> None:
        try:
            mins = tuple(min_samples)
        except TypeError:
            mins = ()
        if len(mins) != 3:
            raise InputError("min_samples: expected 3 integers (4, 7, 10 elements)")
        # the record of ONLINE_CONFIG_DEFAULT's fields, by name (range checks in C)
        super().__init__(
            {
                "capacity": _integer("capacity", capacity),
                "slice_samples": _integer("slice_samples", slice_samples),
                "min_samples": tuple(_integer(f"min_samples[{k}]", v) for k, v in enumerate(mins)),
                "change_window": _integer("change_window", change_window),
                "fit_interval": _integer("fit_interval", fit_interval),
                "min_distance_ut": _real("min_distance_ut", min_distance_ut),
                "age_pct_per_day": _real("age_pct_per_day", age_pct_per_day),
                "update_rate_hz": _real("update_rate_hz", update_rate_hz),
                "change_misfit_pct": _real("change_misfit_pct", change_misfit_pct),
                "static_tol_g": _real("static_tol_g", static_tol_g),
                "static_max_std_g": _real("static_max_std_g", static_max_std_g),
                "max_dip_std_deg": _real("max_dip_std_deg", max_dip_std_deg),
            }
        )
        self.events = np.zeros(0, np.uint8)

    def __copy__(self) -> Self:
        new = super().__copy__()  # the engine's state and storage, in C
        new.__dict__.update(self.__dict__)  # a subclass's attributes, shared as copy.copy does
        new.events = self.events.copy()
        return new

    def __deepcopy__(self, memo: dict[int, Any]) -> Self:
        import copy

        new = super().__deepcopy__(memo)
        memo[id(self)] = new
        for key, value in self.__dict__.items():  # a subclass's attributes too
            setattr(new, key, copy.deepcopy(value, memo))
        return new

    def update(
        self, mag_ut: ArrayLike, t_s: ArrayLike | None = None, accel_g: ArrayLike | None = None
    ) -> bool:
        """Feed one (3,) or several (n, 3) raw samples (uT), each followed by
        one step of fit work; ``t_s`` optional times (s), one per sample;
        ``accel_g`` optional accelerometer samples (g, the magnetometer's
        axes after the HAL), one per sample: static ones let a round whose
        10-element fit is refused try the accelerometer-aided fit, so a
        device never turned upside down gets a calibration
        (``ec_online_update_accel``). Returns True when a new calibration
        was accepted. ``self.events`` holds each sample's event (see
        EVENTS). Samples the engine refuses (non-finite, or a component
        beyond ``_core.ONLINE_MAX_ABS_UT``) are skipped: they change nothing
        and do not count in ``n_updates``; a non-finite accelerometer
        sample only makes its sample not static."""
        b = _samples("mag_ut", mag_ut, 3)
        t: NDArray[np.float32] | None = None
        a: NDArray[np.float32] | None = None
        if t_s is not None:
            t = _samples("t_s", t_s, 1).reshape(-1)
            if t.shape[0] != b.shape[0]:
                raise InputError(f"t_s: expected {b.shape[0]} times, got {t.shape[0]}")
        if accel_g is not None:
            a = _samples("accel_g", accel_g, 3)
            if a.shape[0] != b.shape[0]:
                raise InputError(f"accel_g: expected {b.shape[0]} samples, got {a.shape[0]}")
        events = np.zeros(b.shape[0], np.uint8)
        self._feed(b, t, events, a)
        self.events = events
        return bool(np.any(events == _core.EC_ONLINE_ACCEPTED))

    @property
    def result(self) -> CalibrationResult | None:
        """The current calibration (None before the first), with its figures.

        After ``restore`` the engine has not measured the figures of the
        restored calibration: ``coverage_pct``, ``field_spread_pct``,
        ``wobble_pct``, ``hard_iron_sigma_ut``, ``soft_iron_sigma`` and
        ``heading_sigma_deg`` are then None (unknown), never 0, and any new
        calibration that passes acceptance replaces it. For the few updates
        after an acceptance ``field_spread_pct`` and ``wobble_pct``, which
        acceptance does not read, are None while the engine measures them."""
        info = self._info()
        if not info.calibrated:
            return None
        known = info.figures_known

        def figure(
            v: float,
        ) -> float | None:  # NaN: not measured (an aided fit's centre and soft-iron sigmas)
            return float(v) if known and not np.isnan(v) else None

        return CalibrationResult(
            hard_iron_ut=np.array(info.hard_iron_ut),
            inv_soft_iron=np.array(info.inv_soft_iron).reshape(3, 3),
            model=info.model,
            field_ut=info.field_ut,
            fitted_field_ut=info.fitted_field_ut,
            fit_error_pct=info.fit_error_pct,
            coverage_pct=figure(info.coverage_pct),
            field_spread_pct=figure(info.field_spread_pct),
            wobble_pct=figure(info.wobble_pct),
            hard_iron_sigma_ut=figure(info.hard_iron_sigma_ut),
            soft_iron_sigma=figure(info.soft_iron_sigma),
            heading_sigma_deg=figure(info.heading_sigma_deg),
            n_samples=int(info.n_stored),
            refined=bool(info.refined),
            accepted=True,
            reasons=[],
            aided=bool(info.aided),
        )

    @property
    def state(self) -> OnlineState:
        """Where the engine is and what it last decided, with reasons."""
        info = self._info()
        why = info.last_reasons
        return {
            "state": "fitting" if info.fitting else "collecting",
            "n_stored": int(info.n_stored),
            "n_updates": int(info.n_updates),
            "calibrated": bool(info.calibrated),
            "stale": bool(info.stale),
            "aged_error_pct": float(info.aged_error_pct),
            "last_model": int(info.last_model),
            "last_reasons": [_core.magcal_reason_str(bit) for bit in REASON_BITS if why & bit]
            + (["not_better_than_current"] if why & _core.EC_ONLINE_NOT_BETTER else [])
            + [
                _core.aided_reason_str(bit)
                for bit in (_core.EC_AIDED_DIP_SPREAD_INCREASED, _core.EC_AIDED_DIP_SPREAD_TOO_HIGH)
                if why & bit
            ],
            "last_aided": bool(info.last_aided),
            "n_static": int(info.n_static),
            "accel_noise_g": float(info.accel_noise_g),
            "n_accepted": int(info.n_accepted),
            "n_rejected": int(info.n_rejected),
            "n_resets": int(info.n_resets),
        }

    def to_bytes(self) -> bytes:
        """The current calibration as the engine's 76-byte CRC-checked blob."""
        st, blob = self._save()
        if blob is None:
            raise InputError(f"no calibration to save yet ({_core.status_str(st)})")
        return blob

    def restore(self, blob: bytes) -> None:
        """Make a saved blob the current calibration. A corrupted blob, or
        one whose contents the engine could not have accepted (see
        ``ec_online_restore``), is refused (InputError) and nothing changes.
        The restored calibration's figures are unknown (see ``result``)."""
        if not isinstance(blob, (bytes, bytearray)):
            raise InputError(f"blob: expected bytes, got {type(blob).__name__}")
        if len(blob) != _core.ONLINE_BLOB_BYTES:
            raise InputError(f"blob: expected {_core.ONLINE_BLOB_BYTES} bytes, got {len(blob)}")
        st = self._restore(bytes(blob))
        if st:
            raise InputError(f"blob: refused ({_core.status_str(st)})")
