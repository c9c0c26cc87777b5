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
>>> cal.result.model, cal.state["state"]
(10, 'collecting')
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ecompass import _core
from ecompass.errors import InputError
from ecompass.magcal import _REASON_BITS, CalibrationResult

#: What a step decided (ec_online_event).
EVENTS = ("none", "accepted", "rejected", "reset")


class OnlineCalibrator:
    """The online calibration engine (C core) with its own buffers.

    Parameters mirror ``ec_online_config``: ``capacity`` stored samples,
    ``slice_samples`` sample visits per step, ``min_samples`` before trying
    4, 7 and 10 elements, ``fit_interval`` updates between fit rounds,
    ``min_distance_ut`` duplicate distance (L1), ``age_pct_per_day``
    fit-error aging, ``update_rate_hz`` clock without times,
    ``change_window`` and ``change_misfit_pct`` for detecting a changed
    magnetic environment. Memory: ``state_bytes + storage_bytes``.
    """

    def __init__(self, capacity: int = 256, *, slice_samples: int = 24,
                 min_samples=(40, 80, 100), fit_interval: int = 200,
                 min_distance_ut: float = 5.0, age_pct_per_day: float = 1.0,
                 update_rate_hz: float = 100.0, change_window: int = 50,
                 change_misfit_pct: float = 10.0):
        state_bytes, storage_bytes = _core.online_sizes(int(capacity))
        self.state_bytes, self.storage_bytes = state_bytes, storage_bytes
        self._state = np.zeros(state_bytes, np.uint8)
        self._storage = np.zeros(max(storage_bytes, 1), np.uint8)
        m4, m7, m10 = (int(v) for v in min_samples)
        st = _core.online_init(self._state, self._storage, int(capacity), int(slice_samples),
                               m4, m7, m10, int(change_window), int(fit_interval),
                               float(min_distance_ut), float(age_pct_per_day),
                               float(update_rate_hz), float(change_misfit_pct))
        if st:
            raise InputError(f"OnlineCalibrator: invalid configuration ({_core.status_str(st)})")
        self.events = np.zeros(0, np.uint8)

    def update(self, mag_ut, t_s=None) -> bool:
        """Feed one (3,) or several (n, 3) raw samples (uT), each followed by
        one step of fit work; ``t_s`` optional times (s). Returns True when a
        new calibration was accepted. ``self.events`` holds each sample's
        event (see EVENTS). Non-finite samples are skipped."""
        b = np.ascontiguousarray(np.asarray(mag_ut, dtype=np.float32).reshape(-1, 3))
        t = None
        if t_s is not None:
            t = np.ascontiguousarray(np.asarray(t_s, dtype=np.float32).reshape(-1))
            if t.shape[0] != b.shape[0]:
                raise InputError(f"t_s: expected {b.shape[0]} times, got {t.shape[0]}")
        self.events = np.zeros(b.shape[0], np.uint8)
        _core.online_feed(self._state, b, t, self.events)
        return bool(np.any(self.events == 1))

    def _info(self):
        return _core.online_info(self._state)

    @property
    def result(self) -> Optional[CalibrationResult]:
        """The current calibration (None before the first), with its figures."""
        info = self._info()
        if not info[0]:
            return None
        model, v, wi, b_ut, b_fit, fit_err, refined = info[11]
        coverage, spread, wobble, _, sig_v, sig_w, sig_h = info[12]
        return CalibrationResult(
            hard_iron_ut=np.array(v), inv_soft_iron=np.array(wi).reshape(3, 3), model=model,
            field_ut=b_ut, fitted_field_ut=b_fit, fit_error_pct=fit_err, coverage_pct=coverage,
            field_spread_pct=spread, wobble_pct=wobble, hard_iron_sigma_ut=sig_v,
            soft_iron_sigma=sig_w, heading_sigma_deg=sig_h, n_samples=int(info[3]),
            refined=bool(refined), accepted=True, reasons=[])

    @property
    def state(self) -> dict:
        """Where the engine is and what it last decided, with reasons."""
        (have, stale, fitting, count, clock, last_model, why, n_acc, n_rej, n_reset,
         aged, _, _) = self._info()
        return {
            "state": "fitting" if fitting else "collecting",
            "n_stored": int(count), "n_updates": int(clock),
            "calibrated": bool(have), "stale": bool(stale),
            "aged_error_pct": float(aged),
            "last_model": int(last_model),
            "last_reasons": [_core.magcal_reason_str(bit) for bit in _REASON_BITS + [1 << 7]
                             if why & bit] + (["not_better_than_current"] if why & (1 << 8) else []),
            "n_accepted": int(n_acc), "n_rejected": int(n_rej), "n_resets": int(n_reset),
        }

    def clear(self) -> None:
        """Empty the buffer (after a disturbance); the calibration stays."""
        _core.online_clear(self._state)

    def to_bytes(self) -> bytes:
        """The current calibration as the engine's 76-byte CRC-checked blob."""
        blob = _core.online_save(self._state)
        if blob is None:
            raise InputError("no calibration to save yet")
        return blob

    def restore(self, blob: bytes) -> None:
        """Make a saved blob the current calibration; a corrupted blob is
        refused (InputError) and nothing changes."""
        if not isinstance(blob, (bytes, bytearray)):
            raise InputError("blob: expected bytes")
        if _core.online_restore(self._state, bytes(blob)):
            raise InputError("blob: corrupted or not an ecompass calibration (refused)")
