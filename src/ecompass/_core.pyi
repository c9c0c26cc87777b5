# Type stubs of the C extension ecompass._core (src/ecompass/_core.c and
# _online.c). Written from their method tables, argument formats and record
# descriptions; tests/python/test_stubs.py checks at run time that every name
# the extension exports is declared here and every name declared here exists.
#
# Arrays pass through the buffer protocol: an input is any C-contiguous buffer
# of the expected item type (float32 unless said), an output a writable one.
# Every function returns an ec_status code (int) or a record whose first field
# is one, unless noted.

from collections.abc import Mapping
from typing import Any, Final, final

from _typeshed import ReadableBuffer, WriteableBuffer, structseq
from numpy.typing import NDArray
from typing_extensions import Self

# NumPy's arrays declare the buffer protocol to type checkers on Python 3.12+
# only: they are named besides.
_In = ReadableBuffer | NDArray[Any]
_Out = WriteableBuffer | NDArray[Any]
# (c0, c1, c2, s0, s1, s2): channel of each body axis, then its sign
_HalMap = tuple[int, int, int, int, int, int]
_Vec3 = tuple[float, float, float]
_Mat3 = tuple[float, float, float, float, float, float, float, float, float]
# A configuration input: a mapping keyed by the C struct's field names (or
# any object with those attributes, such as a Fit record); a missing or an
# unknown field is a ValueError naming it (docs/python-c-contract.md).
_Record = Mapping[str, Any]

# ---- records (PyStructSequence types) ----

@final
class Fit(structseq[Any], tuple[int, _Vec3, _Mat3, float, float, float, int]):
    @property
    def model(self) -> int: ...
    @property
    def hard_iron_ut(self) -> _Vec3: ...
    @property
    def inv_soft_iron(self) -> _Mat3: ...
    @property
    def field_ut(self) -> float: ...
    @property
    def fitted_field_ut(self) -> float: ...
    @property
    def fit_error_pct(self) -> float: ...
    @property
    def refined(self) -> int: ...

@final
class Figures(structseq[float], tuple[float, float, float, float, float, float, float]):
    @property
    def coverage_pct(self) -> float: ...
    @property
    def field_spread_pct(self) -> float: ...
    @property
    def wobble_pct(self) -> float: ...
    @property
    def fit_error_pct(self) -> float: ...
    @property
    def hard_iron_sigma_ut(self) -> float: ...
    @property
    def soft_iron_sigma(self) -> float: ...
    @property
    def heading_sigma_deg(self) -> float: ...

@final
class Limits(
    structseq[Any],
    tuple[float, float, float, _Vec3, tuple[int, int, int], float, float],
):
    @property
    def min_field_ut(self) -> float: ...
    @property
    def max_field_ut(self) -> float: ...
    @property
    def max_fit_error_pct(self) -> float: ...
    @property
    def min_coverage_pct(self) -> _Vec3: ...
    @property
    def min_samples(self) -> tuple[int, int, int]: ...
    @property
    def max_soft_iron_ratio(self) -> float: ...
    @property
    def max_heading_sigma_deg(self) -> float: ...

@final
class Calibrate(structseq[Any], tuple[int, Fit | None, Figures | None, int]):
    @property
    def status(self) -> int: ...
    @property
    def fit(self) -> Fit | None: ...
    @property
    def figures(self) -> Figures | None: ...
    @property
    def reasons(self) -> int: ...

@final
class Quality(structseq[Any], tuple[int, Figures, int]):
    @property
    def status(self) -> int: ...
    @property
    def figures(self) -> Figures: ...
    @property
    def reasons(self) -> int: ...

@final
class CompassBatch(structseq[int], tuple[int, int]):
    @property
    def status(self) -> int: ...
    @property
    def n_ok(self) -> int: ...

@final
class HalCheck(structseq[int], tuple[int, int]):
    @property
    def status(self) -> int: ...
    @property
    def proper(self) -> int: ...

@final
class HalSolve(
    structseq[Any],
    tuple[
        int,
        _HalMap | None,
        int | None,
        int | None,
        int | None,
        int | None,
        _Vec3 | None,
        float | None,
    ],
):
    # every field but status is None unless status is EC_OK
    @property
    def status(self) -> int: ...
    @property
    def map(self) -> _HalMap | None: ...
    @property
    def proper(self) -> int | None: ...
    @property
    def ok(self) -> int | None: ...
    @property
    def bad_pose(self) -> int | None: ...
    @property
    def problem(self) -> int | None: ...
    @property
    def change(self) -> _Vec3 | None: ...
    @property
    def worst_cross_ratio(self) -> float | None: ...

@final
class HalDetect(structseq[Any], tuple[int, _HalMap | None, float | None, float | None]):
    @property
    def status(self) -> int: ...
    @property
    def map(self) -> _HalMap | None: ...
    @property
    def best_deg(self) -> float | None: ...
    @property
    def second_deg(self) -> float | None: ...

@final
class Dip(structseq[Any], tuple[float, float, int]):
    @property
    def dip_deg(self) -> float: ...
    @property
    def dip_std_deg(self) -> float: ...
    @property
    def n_static(self) -> int: ...

@final
class DipFigures(structseq[Any], tuple[int, float, float, int]):
    @property
    def status(self) -> int: ...
    @property
    def dip_deg(self) -> float: ...
    @property
    def dip_std_deg(self) -> float: ...
    @property
    def n_static(self) -> int: ...

@final
class Aided(
    structseq[Any],
    tuple[
        int,
        Fit | None,
        _Mat3 | None,
        float | None,
        Dip | None,
        float | None,
        int | None,
        Dip | None,
        Figures | None,
        int | None,
        float | None,
    ],
):
    # every field but status is None unless status is EC_OK
    @property
    def status(self) -> int: ...
    @property
    def fit(self) -> Fit | None: ...
    @property
    def accel_to_mag_rotation(self) -> _Mat3 | None: ...
    @property
    def rotation_deg(self) -> float | None: ...
    @property
    def dip(self) -> Dip | None: ...
    @property
    def heading_sigma_deg(self) -> float | None: ...
    @property
    def aided(self) -> int | None: ...
    @property
    def raw_dip(self) -> Dip | None: ...
    @property
    def figures(self) -> Figures | None: ...
    @property
    def reasons(self) -> int | None: ...
    @property
    def dip_bound_deg(self) -> float | None: ...

@final
class StaticInfo(structseq[Any], tuple[int, float, float, float, float, float, int, int]):
    @property
    def status(self) -> int: ...
    @property
    def gravity(self) -> float: ...
    @property
    def noise(self) -> float: ...
    @property
    def magnitude_tol(self) -> float: ...
    @property
    def max_std(self) -> float: ...
    @property
    def order_ratio(self) -> float: ...
    @property
    def half_window(self) -> int: ...
    @property
    def n_static(self) -> int: ...

@final
class AccelCal(structseq[Any], tuple[int, int, _Vec3, _Mat3, float, float, int, int]):
    @property
    def status(self) -> int: ...
    @property
    def model(self) -> int: ...
    @property
    def offset(self) -> _Vec3: ...
    @property
    def gain(self) -> _Mat3: ...
    @property
    def fit_error_pct(self) -> float: ...
    @property
    def coverage_pct(self) -> float: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def reasons(self) -> int: ...

@final
class OnlineInfo(structseq[Any], tuple[Any, ...]):
    @property
    def calibrated(self) -> int: ...
    @property
    def stale(self) -> int: ...
    @property
    def fitting(self) -> int: ...
    @property
    def n_stored(self) -> int: ...
    @property
    def n_updates(self) -> int: ...
    @property
    def last_model(self) -> int: ...
    @property
    def last_reasons(self) -> int: ...
    @property
    def n_accepted(self) -> int: ...
    @property
    def n_rejected(self) -> int: ...
    @property
    def n_resets(self) -> int: ...
    @property
    def aged_error_pct(self) -> float: ...
    @property
    def model(self) -> int: ...
    @property
    def hard_iron_ut(self) -> _Vec3: ...
    @property
    def inv_soft_iron(self) -> _Mat3: ...
    @property
    def field_ut(self) -> float: ...
    @property
    def fitted_field_ut(self) -> float: ...
    @property
    def fit_error_pct(self) -> float: ...
    @property
    def refined(self) -> int: ...
    @property
    def figures_known(self) -> int: ...
    @property
    def coverage_pct(self) -> float: ...
    @property
    def field_spread_pct(self) -> float: ...
    @property
    def wobble_pct(self) -> float: ...
    @property
    def hard_iron_sigma_ut(self) -> float: ...
    @property
    def soft_iron_sigma(self) -> float: ...
    @property
    def heading_sigma_deg(self) -> float: ...
    @property
    def aided(self) -> int: ...
    @property
    def last_aided(self) -> int: ...
    @property
    def n_static(self) -> int: ...
    @property
    def accel_noise_g(self) -> float: ...

# ---- the online engine ----

class OnlineEngine:
    # config: the fields of ec_online_config (ONLINE_CONFIG_DEFAULT names them)
    def __init__(self, config: _Record | Any) -> None: ...
    @property
    def state_bytes(self) -> int: ...
    @property
    def storage_bytes(self) -> int: ...
    # mag (n*3 float32), t (n float32) or None, events (n uint8, written),
    # accel (n*3 float32) or None -> (n_ok, n_refused)
    def _feed(
        self, mag: _In, t: _In | None, events: _Out, accel: _In | None = None, /
    ) -> tuple[int, int]: ...
    def _info(self) -> OnlineInfo: ...
    def clear(self) -> None: ...
    def _save(self) -> tuple[int, bytes | None]: ...
    def _restore(self, blob: bytes, /) -> int: ...
    # a copy is of the object's own type (a subclass's too)
    def __copy__(self) -> Self: ...
    def __deepcopy__(self, memo: dict[int, Any], /) -> Self: ...
    def __reduce__(self) -> Any: ...
    def __reduce_ex__(self, protocol: Any, /) -> Any: ...

# ---- functions (positional arguments only) ----

def check_config(frame: int, config: _Record | Any, /) -> int: ...
def rng_seed(seed: int, state: _Out, /) -> None: ...
def sim_random(
    frame: int,
    mode: int,
    n: int,
    state: _Out | None,
    config: _Record | Any,
    /,
    *outs: _Out,
) -> int: ...
def sim_angles(
    frame: int,
    state: _Out | None,
    config: _Record | Any,
    roll: _In,
    pitch: _In,
    yaw: _In,
    /,
    *outs: _Out,
) -> int: ...
def compass_batch(
    frame: int, accel: _In, mag: _In, cal: _Record | Any | None, /, *outs: _Out
) -> CompassBatch: ...
def compass_heading(
    frame: int, accel: _In, mag: _In, cal: _Record | Any | None, heading: _Out, status: _Out, /
) -> None: ...
def compass_tilt(frame: int, accel: _In, roll: _Out, pitch: _Out, status: _Out, /) -> int: ...
def magcal_calibrate(model: int, mag: _In, field_ut: float, refine: bool, /) -> Calibrate: ...
def magcal_default_limits() -> Limits: ...
def magcal_quality(mag: _In, fit: Fit | _Record, /) -> Quality: ...
def magcal_reason_str(bit: int, /) -> str: ...
def coverage_map(
    mag: _In, fit: Fit | _Record | None, /
) -> tuple[int, tuple[int, int, int, int]]: ...
def direction_change_deg(
    mag: _In, cal_a: Fit | _Record, cal_b: Fit | _Record, /
) -> tuple[int, float]: ...
def aided_reason_str(bit: int, /) -> str: ...
def accelcal_fit(model: int, accel: _In, /) -> AccelCal: ...
def accelcal_six_pose(poses: _In, /) -> AccelCal: ...
def accelcal_reason_str(bit: int, /) -> str: ...
def hal_check(map: _HalMap, /) -> HalCheck: ...
def hal_apply(map: _HalMap, inverse: bool, data: _In, out: _Out, /) -> int: ...
def hal_solve(readings: _In, sign: float, has_offset: bool, /) -> HalSolve: ...
def hal_detect(accel: _In, mag: _In, /) -> HalDetect: ...
def static_adapt(accel: _In, out: _Out, half_window: int, /) -> StaticInfo: ...

# static, cal (a calibration record) and q (9 floats) may each be None
def dip_figures(
    accel: _In, mag: _In, static: _In | None, cal: _Record | Any | None, q: _In | None, /
) -> DipFigures: ...
def magcal_aided(
    model: int,
    mag: _In,
    accel: _In,
    static: _In,
    field_ut: float,
    rotate: bool,
    noise: float = ...,
    gravity: float = ...,
    /,
) -> Aided: ...
def sensor_seed(seed: int, state: _Out, /) -> None: ...
def sensor_check(model: _Record | Any, /) -> int: ...
def sensor_apply(
    accel_model: _Record | Any,
    mag_model: _Record | Any,
    state: _Out | None,
    walk: _Out,
    accel_g: _Out,
    mag_ut: _Out,
    clipped: _Out,
    /,
) -> int: ...
def motion_trajectory(
    kind: int,
    frame: int,
    n: int,
    odr_hz: float,
    hold_s: float,
    seed: int,
    roll: _Out,
    pitch: _Out,
    yaw: _Out,
    rate: _Out,
    rotation: _Out,
    /,
) -> int: ...
def sensor_counts(values: _In, counts_per_unit: float, counts: _Out, saturated: _Out, /) -> int: ...
def status_str(code: int, /) -> str: ...

# ---- constants (the C names) ----

# The C initialisers as read-only mappings (EC_SIM_CONFIG_DEFAULT,
# EC_SENSOR_IDEAL, EC_ONLINE_CONFIG_DEFAULT), keyed by field name.
SIM_CONFIG_DEFAULT: Final[Mapping[str, Any]]
SENSOR_IDEAL: Final[Mapping[str, Any]]
ONLINE_CONFIG_DEFAULT: Final[Mapping[str, Any]]
# Enumerator names indexed by code (ec_motion_kind_str, ec_online_event_str,
# ec_hal_pose_str).
MOTION_KINDS: Final[tuple[str, ...]]
ONLINE_EVENTS: Final[tuple[str, ...]]
HAL_POSES: Final[tuple[str, ...]]

EC_OK: Final[int]
EC_ERR_NULL: Final[int]
EC_ERR_FRAME: Final[int]
EC_ERR_NONFINITE: Final[int]
EC_ERR_FIELD: Final[int]
EC_ERR_INCLINATION: Final[int]
EC_ERR_SOFT_IRON: Final[int]
EC_ERR_HARD_IRON: Final[int]
EC_ERR_SCALE: Final[int]
EC_ERR_NOISE: Final[int]
EC_ERR_MODE: Final[int]
EC_ERR_ANGLE: Final[int]
EC_ERR_TOO_FEW: Final[int]
EC_ERR_DEGENERATE: Final[int]
EC_ERR_MODEL: Final[int]
EC_ERR_CONFIG: Final[int]
EC_ERR_STORAGE: Final[int]
EC_ERR_NO_CALIBRATION: Final[int]
EC_ERR_BLOB: Final[int]
EC_ERR_HAL_MAP: Final[int]
EC_ERR_STATE: Final[int]
EC_ERR_ARGUMENT: Final[int]
EC_ERR_UNDETERMINED: Final[int]
EC_ERR_MOTION_KIND: Final[int]
EC_ERR_NUMERIC: Final[int]
EC_STATUS_COUNT: Final[int]

EC_FRAME_NED: Final[int]
EC_FRAME_ANDROID: Final[int]
EC_FRAME_WIN8: Final[int]
EC_ORIENT_EULER: Final[int]
EC_ORIENT_UNIFORM: Final[int]
EC_COMPASS_OK: Final[int]
EC_COMPASS_FREE_FALL: Final[int]
EC_COMPASS_NO_FIELD: Final[int]
EC_COMPASS_FIELD_PARALLEL: Final[int]
EC_COMPASS_NONFINITE: Final[int]

EC_MAGCAL_MODEL_4: Final[int]
EC_MAGCAL_MODEL_7: Final[int]
EC_MAGCAL_MODEL_10: Final[int]
EC_MAGCAL_TOO_FEW_SAMPLES: Final[int]
EC_MAGCAL_LOW_COVERAGE: Final[int]
EC_MAGCAL_FIELD_RANGE: Final[int]
EC_MAGCAL_FIT_ERROR: Final[int]
EC_MAGCAL_SOFT_IRON: Final[int]
EC_MAGCAL_FIT_FAILED: Final[int]
EC_MAGCAL_UNCERTAIN: Final[int]
EC_MAGCAL_MODEL_TOO_SIMPLE: Final[int]
EC_AIDED_DIP_SPREAD_TOO_HIGH: Final[int]
EC_AIDED_DIP_SPREAD_INCREASED: Final[int]
EC_MAGCAL_COVERAGE_BANDS: Final[int]
EC_MAGCAL_COVERAGE_SECTORS: Final[int]
EC_ACCELCAL_TOO_FEW_SAMPLES: Final[int]
EC_ACCELCAL_LOW_COVERAGE: Final[int]
EC_ACCELCAL_SCALE_RANGE: Final[int]
EC_ACCELCAL_FIT_ERROR: Final[int]
EC_ACCELCAL_CROSS_AXIS: Final[int]
EC_ACCELCAL_FIT_FAILED: Final[int]

EC_HAL_POSE_NONE: Final[int]
EC_HAL_X_DOWN: Final[int]
EC_HAL_X_UP: Final[int]
EC_HAL_Y_DOWN: Final[int]
EC_HAL_Y_UP: Final[int]
EC_HAL_Z_DOWN: Final[int]
EC_HAL_Z_UP: Final[int]
EC_HAL_PROBLEM_NONE: Final[int]
EC_HAL_PROBLEM_POSE_PAIR: Final[int]
EC_HAL_PROBLEM_CHANNEL_TWICE: Final[int]
EC_HAL_PROBLEM_CHANGE_SIZE: Final[int]
EC_HAL_PROBLEM_CROSS_TALK: Final[int]

EC_SIM_MAX_ABS_ANGLE_DEG: Final[float]
EC_MOTION_MAX_RATE_HZ: Final[float]
EC_MAGCAL_RESEND_MIN_CHANGE_DEG: Final[float]
EC_MOTION_MAX_HOLD_S: Final[float]
EC_MAGCAL_REFINE_MIN_COVERAGE_PCT: Final[float]
EC_COMPASS_MIN_ACCEL_G: Final[float]
EC_COMPASS_MIN_FIELD_UT: Final[float]
EC_COMPASS_MIN_HORIZONTAL: Final[float]
EC_COMPASS_MAX_NORM: Final[float]
EC_HAL_DETECT_MIN_TURN_DEG: Final[float]
EC_AIDED_STATIC_TOL_G: Final[float]
EC_AIDED_STATIC_MAX_STD_G: Final[float]
EC_AIDED_STATIC_NOISE_FACTOR: Final[float]
EC_AIDED_STATIC_HALF_WINDOW: Final[int]
EC_AIDED_STATIC_WINDOW_AUTO: Final[int]
AIDED_MAX_DIP_STD_DEG: Final[float]

ONLINE_NONE: Final[int]
ONLINE_ACCEPTED: Final[int]
ONLINE_REJECTED: Final[int]
ONLINE_RESET: Final[int]
ONLINE_NOT_BETTER: Final[int]
MAGCAL_MODEL_TOO_SIMPLE: Final[int]
ONLINE_BLOB_BYTES: Final[int]
ONLINE_MAX_ABS_UT: Final[float]

# motion kinds, online events and HAL poses by their C names
EC_HAL_POSE_COUNT: Final[int]
EC_MOTION_DANCE: Final[int]
EC_MOTION_HANDHELD: Final[int]
EC_MOTION_KIND_COUNT: Final[int]
EC_MOTION_SIX_POSE: Final[int]
EC_MOTION_STATIC: Final[int]
EC_MOTION_VEHICLE: Final[int]
EC_ONLINE_ACCEPTED: Final[int]
EC_ONLINE_BLOB_BYTES: Final[int]
EC_ONLINE_EVENT_COUNT: Final[int]
EC_ONLINE_NONE: Final[int]
EC_ONLINE_NOT_BETTER: Final[int]
EC_ONLINE_REJECTED: Final[int]
EC_ONLINE_RESET: Final[int]
