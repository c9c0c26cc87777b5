"""Validation scenarios: the default suite and TOML suites.

A suite file (read with the standard library's tomllib, or tomli on
Python 3.10) lists scenarios::

    [defaults]            # optional, applied to every scenario
    n = 2000

    [[scenario]]
    name = "ned-hard-soft-full"
    kind = "calibration"  # or "ecompass"
    frame = "ned"
    coverage = "full"     # calibration: full, cap90, cap60, cap30, flat
    hard_iron_ut = [120, -80, 60]
    soft_iron = [[1.2, 0.05, 0], [0.05, 0.9, 0], [0, 0, 1.05]]
    mag_noise_ut = 0.3
    expect = "accept"     # calibration: accept, reject or any

Fields and defaults are those of :class:`Scenario`.
"""

from __future__ import annotations

import datetime
import functools
import math
import sys
from collections.abc import Iterable, Mapping, Sequence, Sized
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, Literal, TypedDict, TypeGuard

import numpy as np

from ecompass import _core
from ecompass.errors import InputError
from ecompass.frames import FRAME_CODES
from ecompass.motion import Disturbance

if TYPE_CHECKING:
    from ecompass.csvio import PathLike
    from ecompass.geomag import GeoField
    from ecompass.presets import SensorModels

#: EC_SIM_CONFIG_DEFAULT, the one source of a scenario's simulation defaults.
_SIM = _core.SIM_CONFIG_DEFAULT

#: Largest n (and degenerate) of a scenario: a calibration scenario draws
#: 40 n candidate orientations, so 100 000 already simulates 4 million.
MAX_N = 100_000
#: Largest seed: the scenario's extra draws use seed + 7 ... seed + 2000.
MAX_SEED = 2**63 - 1
ORIENTATIONS = ("euler", "uniform", "gimbal_band", "upside_down", "tilt60")
COVERAGES = ("full", "cap90", "cap60", "cap30", "flat")


@dataclass(frozen=True)
class Scenario:
    """One validation scenario (units in the names)."""

    name: str
    kind: str = "ecompass"  # "ecompass" or "calibration"
    frame: str = "ned"
    orientations: str = "uniform"  # ecompass: one of ORIENTATIONS
    coverage: str = "full"  # calibration: one of COVERAGES
    n: int = 2000  # ecompass samples, or calibration samples
    seed: int = 1
    field_ut: float = _SIM["field_ut"]  # EC_SIM_CONFIG_DEFAULT's, read from C
    inclination_deg: float = _SIM["inclination_deg"]
    hard_iron_ut: tuple[float, float, float] = _SIM["hard_iron_ut"]
    soft_iron: tuple[tuple[float, ...], ...] | None = None
    accel_noise_g: float = _SIM["accel_noise_g"]
    mag_noise_ut: float = _SIM["mag_noise_ut"]
    counts_per_g: float = _SIM["counts_per_g"]
    counts_per_ut: float = _SIM["counts_per_ut"]
    degenerate: int = 0  # ecompass: rows of free fall / no field / NaN appended
    expect: str = "accept"  # calibration: accept, reject or any
    tags: tuple[str, ...] = field(default_factory=tuple)
    # Realistic sensors and world (docs/validation.md, realistic scenarios)
    preset: str | None = None  # NAME[:RANGE] of both sensors (ecompass presets)
    accel_preset: str | None = None  # NAME[:RANGE], accelerometer only
    mag_preset: str | None = None  # NAME[:RANGE], magnetometer only
    odr_hz: float = 100.0  # output data rate: the presets' noise, the motion
    motion: str | None = None  # a trajectory (ecompass.motion.KINDS) instead of
    duration_s: float = 60.0  # orientations / coverage; n is then its length
    hold_s: float = 3.0  # six-pose: seconds per pose
    disturbances: tuple[Disturbance, ...] = ()  # with motion
    location: tuple[float, ...] | None = None  # (lat, lon[, alt_km]): WMM2025's B and dip
    date: str | None = None  # YYYY-MM-DD of the location's field (None: today)
    thresholds: tuple[tuple[str, float], ...] = ()  # this scenario's bounds, over the run's

    def check(self) -> Scenario:
        """The scenario checked, its location and presets resolved: the
        returned copy holds WMM2025's field_ut and inclination_deg, and the
        presets' counts_per_g / counts_per_ut; InputError names the field."""
        if not isinstance(self.name, str):
            raise InputError(f"scenario name: expected a string, got {self.name!r:.40}")
        where = f"scenario {self.name!r}"
        for key in ("duration_s", "hold_s"):  # checked with or without a motion
            _positive(getattr(self, key), key, where)
        resolved = self._resolve(where)
        resolved._check_plain(where)
        return resolved

    def _resolve(self, where: str) -> Scenario:
        from dataclasses import replace

        from ecompass import motion, presets

        out: _Resolved = {}
        odr_hz = _positive(self.odr_hz, "odr_hz", where)  # names the scenario itself
        try:
            kw = presets.simulate_kwargs(
                self.preset,
                self.accel_preset,
                self.mag_preset,
                odr_hz,
                names=("preset", "accel_preset", "mag_preset"),
            )
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
        key: Literal["counts_per_g", "counts_per_ut"]
        for key in ("counts_per_g", "counts_per_ut"):
            default = _SIM[key]
            if key in kw:
                if getattr(self, key) not in (default, kw[key]):
                    raise InputError(f"{where}: give a preset or {key}, not both")
                out[key] = kw[key]
        if self.motion is not None:
            if self.motion not in motion.KINDS:
                raise InputError(
                    f"{where}: motion must be one of {motion.KINDS}, got {self.motion!r}"
                )
            duration_s = _positive(self.duration_s, "duration_s", where)
            hold_s = _positive(self.hold_s, "hold_s", where)
            try:
                n = motion.samples(self.motion, duration_s, odr_hz, hold_s, max_samples=MAX_N)
            except InputError as exc:
                raise InputError(f"{where}: {exc}") from None
            if n < 10:
                raise InputError(
                    f"{where}: motion of {n} samples: duration_s x odr_hz must give 10 to {MAX_N}"
                )
        for k, d in enumerate(self.disturbances):
            if not isinstance(d, Disturbance):
                raise InputError(
                    f"{where}: disturbances[{k}] must be an ecompass.motion.Disturbance"
                )
            try:
                d.check()
            except InputError as exc:
                raise InputError(f"{where}: disturbances[{k}]: {exc}") from None
        if self.disturbances and self.motion is None:
            raise InputError(f"{where}: disturbances need a motion (a time base)")
        if self.location is not None:
            if _length(self.location) not in (2, 3):
                raise InputError(f"{where}: location must be [lat, lon] or [lat, lon, alt_km]")
            loc = tuple(self.location)
            if len(loc) not in (2, 3):
                raise InputError(f"{where}: location must be [lat, lon] or [lat, lon, alt_km]")
            try:
                g = _field_at(loc, self.date)
            except InputError as exc:
                raise InputError(f"{where}: location: {exc}") from None
            place_key: Literal["field_ut", "inclination_deg"]
            for place_key, value in (
                ("field_ut", g.field_ut),
                ("inclination_deg", g.inclination_deg),
            ):
                default = _SIM[place_key]
                if getattr(self, place_key) not in (default, value):
                    raise InputError(f"{where}: give a location or {place_key}, not both")
                out[place_key] = value
        elif self.date is not None:
            raise InputError(f"{where}: date needs a location")
        check_thresholds(self.thresholds, where)
        return replace(self, **out) if out else self

    def _check_plain(self, where: str) -> None:
        if self.kind not in ("ecompass", "calibration"):
            raise InputError(f"scenario {self.name!r}: kind must be ecompass or calibration")
        if not isinstance(self.frame, str) or self.frame not in FRAME_CODES:
            raise InputError(f"scenario {self.name!r}: unknown frame {self.frame!r}")
        if self.orientations not in ORIENTATIONS:
            raise InputError(f"scenario {self.name!r}: orientations must be one of {ORIENTATIONS}")
        if self.coverage not in COVERAGES:
            raise InputError(f"scenario {self.name!r}: coverage must be one of {COVERAGES}")
        if self.expect not in ("accept", "reject", "any"):
            raise InputError(f"scenario {self.name!r}: expect must be accept, reject or any")
        for key, lo, hi in (("n", 10, MAX_N), ("degenerate", 0, MAX_N), ("seed", 0, MAX_SEED)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise InputError(
                    f"{where}: {key} must be an integer in [{lo}, {hi}], got {value!r}"
                )
        if (
            not isinstance(self.hard_iron_ut, (tuple, list, np.ndarray))
            or len(self.hard_iron_ut) != 3
        ):
            raise InputError(f"{where}: hard_iron_ut needs 3 numbers")
        # The simulation's own rules for the field, the irons, scales and noise.
        from ecompass.simulation import check_status, sim_params

        try:
            params = sim_params(
                field_ut=self.field_ut,
                inclination_deg=self.inclination_deg,
                hard_iron_ut=self.hard_iron_ut,
                soft_iron=self.soft_iron,
                counts_per_g=self.counts_per_g,
                counts_per_ut=self.counts_per_ut,
                accel_noise_g=self.accel_noise_g,
                mag_noise_ut=self.mag_noise_ut,
            )
            check_status(_core.check_config(FRAME_CODES[self.frame], params))
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None

    @property
    def all_tags(self) -> tuple[str, ...]:
        """The tags ``--tag`` selects by: the scenario's kind and frame, then
        its own ``tags``."""
        out = [self.kind, self.frame]
        out += [t for t in self.tags if t not in out]
        return tuple(out)

    def sensor_models(self) -> SensorModels:
        """accel_sensor / mag_sensor of the presets, for simulate() (empty without)."""
        from ecompass import presets

        kw = presets.simulate_kwargs(self.preset, self.accel_preset, self.mag_preset, self.odr_hz)
        out: SensorModels = {}
        key: Literal["accel_sensor", "mag_sensor"]
        for key in ("accel_sensor", "mag_sensor"):
            if key in kw:
                out[key] = kw[key]
        return out


class _Resolved(TypedDict, total=False):
    """The fields Scenario.check() resolves from presets and a location."""

    counts_per_g: float
    counts_per_ut: float
    field_ut: float
    inclination_deg: float


@functools.lru_cache(maxsize=64)
def _field_at(loc: tuple[float, ...], date: str | None) -> GeoField:
    """WMM2025 at a scenario's place, once per place and date (a suite is
    checked when loaded and again when run: one validity warning, not two)."""
    from ecompass.geomag import geomag

    return geomag(*loc[:2], alt_km=loc[2] if len(loc) == 3 else 0.0, date=date)


def _length(value: object) -> int | None:
    """len() of a sequence (a tuple, list or array), None for anything else."""
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, Sized):
        return None
    try:
        return len(value)
    except TypeError:
        return None


def _positive(value: object, key: str, where: str) -> float:
    if not _number(value) or not (math.isfinite(value) and value > 0):
        raise InputError(f"{where}: {key} must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass
class Thresholds:
    """Pass/fail bounds; the defaults suit the default suite."""

    max_heading_rms_deg: float = 0.5
    max_heading_p99_deg: float = 1.5
    max_heading_max_deg: float = 5.0
    max_tilt_rms_deg: float = 0.5  # roll and pitch, when reported
    max_inclination_rms_deg: float = 0.5  # when reported
    # valid samples reported degenerate: a count, an integer (2 or 2.0; the
    # default's type marks the bound a count, check_thresholds)
    max_false_flags: float = 0
    min_degenerate_flagged_pct: float = 100.0
    max_cal_heading_rms_deg: float = 1.0  # heading RMS an accepted calibration leaves
    max_hard_iron_error_ut: float = 1.0
    max_soft_iron_error: float = 0.02
    false_accept_heading_deg: float = 2.0  # accepted with more than this: a false accept
    max_heading_rms_ratio: float = float("inf")  # heading RMS / the noise-implied figure

    def __post_init__(self) -> None:
        # the suite's rule for each bound (a count an integer, *_pct in
        # [0, 100], inf no bound): refused here, by name, not in a comparison
        check_thresholds(vars(self).items(), "Thresholds")


def _pairs(value: object) -> TypeGuard[Iterable[Iterable[object]]]:
    """A sequence of pairs: a tuple of (name, value), a dict's items."""
    return (
        _length(value) is not None
        and isinstance(value, Iterable)
        and all(_length(kv) == 2 and isinstance(kv, Iterable) for kv in value)
    )


def check_thresholds(pairs: object, where: str) -> None:
    """Per-scenario thresholds: names of Thresholds, values >= 0
    (inf = no bound; *_pct within [0, 100]; counts integers)."""
    known = {f.name: f.default for f in fields(Thresholds)}
    if isinstance(pairs, dict):
        pairs = tuple(pairs.items())
    if not _pairs(pairs):
        raise InputError(f"{where}: thresholds must be (name, value) pairs, got {pairs!r:.80}")
    for key, value in pairs:
        if not isinstance(key, str) or key not in known:
            raise InputError(f"{where}: unknown threshold {key!r} (known: {', '.join(known)})")
        count = isinstance(known[key], int)
        ok = (
            _number(value)
            and not math.isnan(value)
            and value >= 0
            and (
                not count
                or (isinstance(value, int) or (math.isfinite(value) and value == int(value)))
            )
            and not (key.endswith("_pct") and value > 100)
        )
        if not ok:
            need = (
                "an integer >= 0"
                if count
                else "a number in [0, 100]"
                if key.endswith("_pct")
                else "a number >= 0 (inf: no bound)"
            )
            raise InputError(f"{where}: thresholds.{key} must be {need}, got {value!r}")


def _soft(
    scale: tuple[float, float, float] = (1.2, 0.9, 1.05),
    off: tuple[float, float, float] = (0.05, -0.03, 0.04),
) -> tuple[tuple[float, ...], ...]:
    """A symmetric soft-iron matrix W: the diagonal ``scale``, the
    off-diagonal ``off`` (xy, xz, yz)."""
    return ((scale[0], off[0], off[1]), (off[0], scale[1], off[2]), (off[1], off[2], scale[2]))


def default_suite() -> list[Scenario]:
    """Every frame; euler and uniform orientations; the near-gimbal-lock and
    upside-down bands; north and south; noise-free and noisy; degenerate
    rows; and calibrations with no distortion, hard iron, hard + soft iron
    (|V| up to 500 uT) on a full sphere, a 60 deg cap and a flat turn."""
    s: list[Scenario] = []
    for f in ("ned", "android", "win8"):
        s += [
            Scenario(f"{f}-euler", frame=f, orientations="euler", seed=11),
            Scenario(f"{f}-uniform", frame=f, orientations="uniform", seed=12),
            # noisy data in ordinary use (tilt up to 60 deg): near gimbal lock and the
            # Windows 8 branch cut noise makes the heading itself ill-defined
            Scenario(
                f"{f}-tilt60-noisy",
                frame=f,
                orientations="tilt60",
                accel_noise_g=0.002,
                mag_noise_ut=0.1,
                seed=13,
            ),
            Scenario(f"{f}-gimbal-band", frame=f, orientations="gimbal_band", n=500, seed=14),
            Scenario(f"{f}-upside-down", frame=f, orientations="upside_down", n=500, seed=15),
            Scenario(f"{f}-south", frame=f, inclination_deg=-65.0, field_ut=58.0, seed=16),
            Scenario(f"{f}-degenerate", frame=f, n=500, degenerate=30, seed=17),
        ]
    s += [
        Scenario("cal-none-full", kind="calibration", n=300, mag_noise_ut=0.3, seed=21),
        Scenario(
            "cal-hard-full",
            kind="calibration",
            n=300,
            hard_iron_ut=(120.0, -80.0, 60.0),
            mag_noise_ut=0.3,
            seed=22,
        ),
        Scenario(
            "cal-hard-soft-full",
            kind="calibration",
            n=300,
            hard_iron_ut=(-310.0, 420.0, 95.0),
            soft_iron=_soft(),
            mag_noise_ut=0.3,
            seed=23,
        ),
        Scenario(
            "cal-hard-soft-full-android",
            kind="calibration",
            frame="android",
            n=300,
            hard_iron_ut=(40.0, 55.0, -30.0),
            soft_iron=_soft((0.85, 1.1, 1.0)),
            mag_noise_ut=0.3,
            seed=24,
        ),
        Scenario(
            "cal-hard-soft-full-win8-south",
            kind="calibration",
            frame="win8",
            n=300,
            inclination_deg=-55.0,
            hard_iron_ut=(200.0, 0.0, -150.0),
            soft_iron=_soft(),
            mag_noise_ut=0.3,
            seed=25,
        ),
        Scenario(
            "cal-hard-soft-cap60",
            kind="calibration",
            coverage="cap60",
            n=300,
            hard_iron_ut=(150.0, -60.0, 20.0),
            soft_iron=_soft(),
            mag_noise_ut=0.3,
            expect="any",
            seed=26,
        ),
        Scenario(
            "cal-hard-soft-flat",
            kind="calibration",
            coverage="flat",
            n=300,
            hard_iron_ut=(150.0, -60.0, 20.0),
            soft_iron=_soft(),
            mag_noise_ut=0.3,
            expect="reject",
            seed=27,
        ),
    ]
    return [x.check() for x in s + realistic_band()]


#: The places of the realistic band, with WMM2025's field there on the date
#: (F uT, I deg; 2026-06-01, sea level), pinned so that the default suite
#: needs no optional package; tests/python/test_realistic_suite.py checks
#: them against ecompass.geomag. Cambridge UK: a strong, steep northern
#: field; Cape Town: the South Atlantic Anomaly's weak southern one.
PLACES = {
    "cambridge": ((52.2, 0.12), 49.321, 67.12),
    "boulder": ((40.01, -105.27), 51.159, 66.032),
    "capetown": ((-33.92, 18.42), 24.99, -64.651),
}
PLACES_DATE = "2026-06-01"

#: Bounds of the realistic band: relative to what the datasheet noise alone
#: implies (the issue's 1.5), and absolute ones loose enough for that noise
#: at up to 74 deg of tilt (the heading's sensitivity grows with tan tilt).
_REALISTIC_BOUNDS = (
    ("max_heading_rms_ratio", 1.5),
    ("max_heading_rms_deg", 3.0),
    ("max_heading_p99_deg", 10.0),
    ("max_heading_max_deg", 20.0),
    ("max_inclination_rms_deg", 2.0),
)


class _Place(TypedDict):
    """A realistic scenario's place: its field and its tags."""

    field_ut: float
    inclination_deg: float
    tags: tuple[str, ...]


def realistic_band() -> list[Scenario]:
    """Datasheet presets on handheld and vehicle motion in three places and
    every frame, one drive with disturbances, and a calibration on the dance."""

    def at(place: str) -> _Place:
        _, f, i = PLACES[place]
        return _Place(field_ut=f, inclination_deg=i, tags=("realistic", place))

    drive = (
        Disturbance("linear", 15.0, (-0.3, 0.0, 0.0), duration_s=3.0),  # braking
        Disturbance("linear", 40.0, (0.2, 0.05, 0.0), duration_s=5.0),  # pulling away
        Disturbance("transient", 60.0, (0.0, 15.0, 5.0), duration_s=4.0),  # a passing car
        Disturbance("hard-iron-step", 100.0, (3.0, -2.0, 1.0)),
    )  # a fan motor on
    return [
        Scenario(
            "real-handheld-fxos8700cq-cambridge",
            preset="fxos8700cq",
            motion="handheld",
            duration_s=60.0,
            odr_hz=50.0,
            seed=31,
            thresholds=_REALISTIC_BOUNDS,
            **at("cambridge"),
        ),
        Scenario(
            "real-handheld-mpu6050-ak8963-boulder",
            frame="win8",
            accel_preset="mpu6050:2g",
            mag_preset="ak8963:16bit",
            motion="handheld",
            duration_s=60.0,
            odr_hz=100.0,
            seed=32,
            thresholds=_REALISTIC_BOUNDS,
            **at("boulder"),
        ),
        Scenario(
            "real-handheld-mpu6050-lis3mdl-capetown",
            frame="android",
            accel_preset="mpu6050:2g",
            mag_preset="lis3mdl:4ga",
            motion="handheld",
            duration_s=60.0,
            odr_hz=100.0,
            seed=35,
            thresholds=_REALISTIC_BOUNDS,
            **at("capetown"),
        ),
        Scenario(
            "real-vehicle-fxos8700cq-capetown-disturbed",
            preset="fxos8700cq",
            motion="vehicle",
            duration_s=120.0,
            odr_hz=20.0,
            seed=33,
            disturbances=drive,
            thresholds=_REALISTIC_BOUNDS,
            **at("capetown"),
        ),
        Scenario(
            "real-cal-dance-fxos8700cq-cambridge",
            kind="calibration",
            preset="fxos8700cq",
            motion="calibration-dance",
            duration_s=60.0,
            odr_hz=20.0,
            seed=34,
            hard_iron_ut=(35.0, -60.0, 20.0),
            soft_iron=_soft((1.06, 0.95, 1.0)),
            **at("cambridge"),
        ),
    ]


_STRINGS = {"name", "kind", "frame", "orientations", "coverage", "expect"}
_OPTIONAL_STRINGS = {"preset", "accel_preset", "mag_preset", "motion"}
_INTEGERS = {"n", "seed", "degenerate"}
#: Fields of a disturbance table and their defaults (motion.Disturbance).
_DISTURBANCE_FIELDS = {"kind": None, "start_s": None, "vector": None, "duration_s": 1.0}


def _number(value: object) -> TypeGuard[int | float]:
    """A TOML int or float that a float holds (a 400-digit int does not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _field_value(key: str, value: object, where: str) -> object:
    """A TOML value as the Scenario field ``key`` holds it, or InputError
    naming the field and the type it needs."""

    def bad(need: str) -> InputError:
        return InputError(f"{where}: {key} must be {need}, got {value!r}")

    if key in _STRINGS:
        if not isinstance(value, str) or (key == "name" and not value):
            raise bad("a non-empty string" if key == "name" else "a string")
        return value
    if key in _INTEGERS:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        return value
    if key in _OPTIONAL_STRINGS:
        if not isinstance(value, str) or not value:
            raise bad("a non-empty string")
        return value
    if key == "date":  # a TOML date (2026-06-01) or a string
        if isinstance(value, datetime.date) and not isinstance(value, datetime.datetime):
            return value.isoformat()
        if not isinstance(value, str):
            raise bad("a date, YYYY-MM-DD")
        return value
    if key == "location":
        if not (isinstance(value, list) and len(value) in (2, 3) and all(map(_number, value))):
            raise bad("[lat_deg, lon_deg] or [lat_deg, lon_deg, alt_km]")
        return tuple(float(v) for v in value)
    if key == "thresholds":
        if not isinstance(value, dict):
            raise bad("a table of threshold = number")
        return tuple((str(k), v) for k, v in value.items())  # checked by Scenario.check
    if key == "disturbances":
        if not isinstance(value, list):
            raise bad("a list of tables {kind, start_s, vector, duration_s}")
        return tuple(_disturbance(d, f"{where}: disturbances[{k}]") for k, d in enumerate(value))
    if key == "tags":
        if not (isinstance(value, list) and all(isinstance(t, str) and t for t in value)):
            raise bad("a list of non-empty strings")
        return tuple(value)
    if key == "hard_iron_ut":
        if not (isinstance(value, list) and len(value) == 3 and all(map(_number, value))):
            raise bad("a list of 3 numbers")
        return tuple(float(v) for v in value)
    if key == "soft_iron":
        if not (
            isinstance(value, list)
            and len(value) == 3
            and all(isinstance(r, list) and len(r) == 3 and all(map(_number, r)) for r in value)
        ):
            raise bad("3 rows of 3 numbers")
        return tuple(tuple(float(v) for v in r) for r in value)
    if not _number(value):
        raise bad("a number")
    return float(value)


def _disturbance(table: object, where: str) -> Disturbance:
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a table {{kind, start_s, vector, duration_s}}")
    unknown = sorted(set(table) - set(_DISTURBANCE_FIELDS))
    if unknown:
        raise InputError(f"{where}: unknown field {unknown[0]!r}")
    data = {**{k: v for k, v in _DISTURBANCE_FIELDS.items() if v is not None}, **table}
    for key in ("kind", "start_s", "vector"):
        if key not in data:
            raise InputError(f"{where}: needs {key}")
    if not isinstance(data["kind"], str):
        raise InputError(f"{where}: kind must be a string, got {data['kind']!r}")
    for key in ("start_s", "duration_s"):
        if not _number(data[key]):
            raise InputError(f"{where}: {key} must be a number, got {data[key]!r}")
    if not (
        isinstance(data["vector"], list)
        and len(data["vector"]) == 3
        and all(map(_number, data["vector"]))
    ):
        raise InputError(f"{where}: vector must be a list of 3 numbers, got {data['vector']!r}")
    d = Disturbance(
        data["kind"],
        float(data["start_s"]),
        tuple(float(v) for v in data["vector"]),
        duration_s=float(data["duration_s"]),
    )
    try:
        d.check()
    except InputError as exc:
        raise InputError(f"{where}: {str(exc).split(': ', 1)[-1]}") from None
    return d


def _from_table(
    table: object,
    defaults: Mapping[str, object],
    path: PathLike,
    index: int,
    base: Scenario | None = None,
) -> Scenario:
    """A [[scenario]] table as a Scenario: built from the Scenario defaults
    and ``defaults``, or, with ``base`` (a built-in scenario of the same
    name, under ``extends``), ``base`` with the fields the table gives
    replaced, its thresholds merged key by key."""
    where = f"{path}: scenario {index}"
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a [[scenario]] table")
    names = {f.name for f in fields(Scenario)}
    # field name: value; once read (_field_value), each value of the type its
    # field holds, which depends on the name
    data: dict[str, Any] = {**defaults, **table} if base is None else dict(table)
    unknown = sorted(set(data) - names)
    if unknown:
        raise InputError(f"{where}: unknown field {unknown[0]!r}")
    if "name" not in data:
        raise InputError(f"{where}: every scenario needs a name")
    data = {key: _field_value(key, value, where) for key, value in data.items()}
    for given, replaced in (
        ("location", ("field_ut", "inclination_deg")),
        ("preset", ("counts_per_g", "counts_per_ut")),
        ("accel_preset", ("counts_per_g",)),
        ("mag_preset", ("counts_per_ut",)),
    ):
        both = [k for k in replaced if given in data and k in data]
        if both:
            raise InputError(f"{where}: give {given} or {both[0]}, not both")
    try:
        if base is None:
            return Scenario(**data).check()
        if "thresholds" in data:
            data["thresholds"] = tuple(
                {**dict(base.thresholds), **dict(data["thresholds"])}.items()
            )
        from dataclasses import replace

        return replace(base, **data).check()
    except InputError as exc:  # check() names the scenario; add the file
        raise InputError(f"{path}: {exc}") from None


#: The keys of a suite file's top level.
SUITE_KEYS = ("extends", "thresholds", "defaults", "scenario")
#: What ``extends`` can name: the built-in suite only (so no file can extend
#: itself, and a suite never depends on where another file lies).
EXTENDABLE = ("default",)


def load_suite(path: PathLike) -> list[Scenario]:
    """Scenarios from a TOML suite file (see the module docstring)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # the same reader, a dependency on 3.10 (pyproject.toml)
        try:
            import tomli as tomllib
        except ImportError:  # installed without its dependencies
            raise InputError("suite files need tomli on Python 3.10 (pip install tomli)") from None
    from ecompass.csvio import read_text

    text = read_text(path).removeprefix("\ufeff")  # a BOM, as the CSV reader allows
    try:
        doc = tomllib.loads(text)
    except RecursionError:  # arrays or tables nested about 1000 deep
        raise InputError(f"{path}: TOML nested too deeply") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    except ValueError:  # Python's bound on int(): more than 4300 digits
        raise InputError(f"{path}: not valid TOML (an integer of more than 4300 digits)") from None
    unknown = [k for k in doc if k not in SUITE_KEYS]
    if unknown:  # a misspelt "extends" must not run a suite of its own instead
        raise InputError(f"{path}: unknown key {unknown[0]!r} (known: {', '.join(SUITE_KEYS)})")
    extends = doc.get("extends")
    if extends is not None and extends not in EXTENDABLE:
        raise InputError(
            f'{path}: extends must be "default" (the built-in suite), got {extends!r:.80}'
        )
    base = default_suite() if extends is not None else []
    tables = doc.get("scenario", [])
    if not isinstance(tables, list) or not (tables or base):
        raise InputError(f"{path}: no [[scenario]] tables")
    defaults = doc.get("defaults", {})
    if not isinstance(defaults, dict):
        raise InputError(f"{path}: [defaults] must be a table, got {defaults!r}")
    suite_bounds = doc.get("thresholds", {})
    if not isinstance(suite_bounds, dict):
        raise InputError(f"{path}: [thresholds] must be a table, got {suite_bounds!r:.80}")
    check_thresholds(suite_bounds, f"{path}: [thresholds]")
    suite = list(base)
    position = {s.name: k for k, s in enumerate(base)}
    seen = set()
    for i, t in enumerate(tables):
        name = t.get("name") if isinstance(t, dict) else None
        if isinstance(name, str):  # any other name is refused by _from_table, by field
            if name in seen:
                raise InputError(f"{path}: scenario names must be unique ({name!r} twice)")
            seen.add(name)
        if isinstance(name, str) and name in position:  # a built-in scenario, changed
            suite[position[name]] = _from_table(t, defaults, path, i + 1, base[position[name]])
        else:
            suite.append(_from_table(t, defaults, path, i + 1))
    names = [x.name for x in suite]
    if len(set(names)) != len(names):
        raise InputError(f"{path}: scenario names must be unique")
    if suite_bounds:  # under each scenario's own bounds
        from dataclasses import replace

        suite = [
            replace(s, thresholds=tuple({**suite_bounds, **dict(s.thresholds)}.items()))
            for s in suite
        ]
    return suite


def select(
    suite: Sequence[Scenario], patterns: Sequence[str] = (), tags: Sequence[str] = ()
) -> list[Scenario]:
    """The scenarios whose name matches one of ``patterns`` (fnmatch globs,
    case-sensitive: ``*``, ``?``, ``[seq]``) and that carry one of ``tags``
    (Scenario.all_tags); an empty list selects everything. A pattern or a tag
    that matches no scenario of the suite is an InputError naming it and the
    names closest to it (a typo must not pass as an empty run)."""
    import difflib
    import fnmatch

    for kind, wanted in (("patterns", patterns), ("tags", tags)):
        if isinstance(wanted, (str, bytes)) or not all(isinstance(w, str) for w in wanted):
            raise InputError(f"select: {kind} must be a list of strings, got {wanted!r:.80}")
    names = [s.name for s in suite]
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
            close = difflib.get_close_matches(pattern, names, n=5, cutoff=0.4)
            raise InputError(
                f"--select {pattern!r}: matches no scenario"
                + (
                    f" (closest: {', '.join(close)})"
                    if close
                    else f" (the suite has {len(names)} scenarios, e.g. {', '.join(names[:3])})"
                )
            )
    known = sorted({t for s in suite for t in s.all_tags})
    for tag in tags:
        if tag not in known:
            close = difflib.get_close_matches(tag, known, n=5, cutoff=0.4)
            raise InputError(
                f"--tag {tag!r}: no scenario carries it "
                f"({'closest: ' + ', '.join(close) + '; ' if close else ''}"
                f"tags: {', '.join(known)})"
            )
    return [
        s
        for s in suite
        if (not patterns or any(fnmatch.fnmatchcase(s.name, p) for p in patterns))
        and (not tags or any(t in s.all_tags for t in tags))
    ]


def canonical(suite: Sequence[Scenario]) -> str:
    """A suite as canonical JSON: the scenarios in order, every field of
    each (as checked: presets and places resolved), floats as floats
    whichever way they were written, thresholds sorted by name and tags
    sorted; so two files that give the same suite give the same text."""
    import json

    float_fields = {f.name for f in fields(Scenario) if isinstance(f.default, float)}

    def value(key: str, v: Any) -> object:  # a field's value: its type depends on key
        if key == "thresholds":
            return {k: float(x) for k, x in sorted(dict(v).items())}
        if key == "tags":
            return sorted(set(v))
        if key == "disturbances":
            return [
                {
                    "kind": d.kind,
                    "start_s": float(d.start_s),
                    "vector": [float(x) for x in d.vector],
                    "duration_s": float(d.duration_s),
                }
                for d in v
            ]
        if key in float_fields:
            return float(v)
        if isinstance(v, (tuple, list, np.ndarray)):
            return [value("", x) for x in v]
        if isinstance(v, (np.floating, np.integer)):
            return v.item()
        if key == "" and _number(v):  # inside a vector or a matrix
            return float(v)
        return v

    doc = [{f.name: value(f.name, getattr(s, f.name)) for f in fields(Scenario)} for s in suite]
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)


def suite_sha256(suite: Sequence[Scenario]) -> str:
    """SHA-256 (hex) of the suite's canonical JSON (:func:`canonical`)."""
    import hashlib

    return hashlib.sha256(canonical(suite).encode("utf-8")).hexdigest()
