"""Accelerometer and magnetometer simulation (the note's sections 2 and 3).

For every orientation in the chosen frame the C core computes

    accel_g = R G_r                (eq. 10-15)
    mag_ut  = W R B_r + V          (eq. 16-25)

adds optional white Gaussian noise, and quantises both to int16 counts
(round to nearest, ties to even; saturated and flagged, never wrapped).
The random generator, the draw order and the Haar sampling of the
``uniform`` mode are specified in ``c/include/ecompass/sim.h`` and
``docs/simulation.md``; the same seed gives the same numbers from C and from
Python.

Example
-------
>>> import ecompass
>>> sim = ecompass.simulate("ned", n=3, seed=1)
>>> sim.accel_g.shape, sim.accel_counts.dtype
((3, 3), dtype('int16'))
>>> flat = ecompass.simulate("win8", roll_deg=0, pitch_deg=0, yaw_deg=90)
>>> float(flat.heading_deg[0]), flat.accel_g[0].tolist() == [0.0, 0.0, -1.0]
(270.0, True)
"""

from __future__ import annotations

import secrets
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TextIO

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core, hal, sensors
from ecompass._arrays import real_array, real_scalar
from ecompass.csvio import FLOAT32_FMT, SIM_COLUMNS, PathLike, write_csv
from ecompass.errors import InputError
from ecompass.frames import frame_code, orientation_code

#: Largest |angle| accepted, deg (EC_SIM_MAX_ABS_ANGLE_DEG in sim.h).
MAX_ABS_ANGLE_DEG = _core.EC_SIM_MAX_ABS_ANGLE_DEG
#: EC_SIM_CONFIG_DEFAULT by field name: the one source of simulate()'s defaults.
_DEFAULT = _core.SIM_CONFIG_DEFAULT

# ec_status values (status.h) that name a configuration argument.
_CONFIG_ERRORS = {
    _core.EC_ERR_FIELD: "field_ut must be finite, > 0 and at most 1e6 uT",
    _core.EC_ERR_INCLINATION: "inclination_deg must lie in [-90, 90]",
    _core.EC_ERR_SOFT_IRON: "soft_iron: W must be finite (|Wij| <= 1e6) and invertible",
    _core.EC_ERR_HARD_IRON: "hard_iron_ut must be finite, at most 1e6 uT per axis",
    _core.EC_ERR_SCALE: "counts_per_g and counts_per_ut must be finite and > 0",
    _core.EC_ERR_NOISE: "accel_noise_g and mag_noise_ut must be finite and >= 0",
}

#: Largest n of one call: its arrays take 53 bytes a sample (about 0.5 GB),
#: and larger requests fail on memory long before they finish.
MAX_N = 10_000_000

_CHUNK = 1 << 18  # samples per C call when reporting progress

#: The C core's simulation record by field name: float32 scalars and flat vectors.
SimRecord = dict[str, np.float32 | NDArray[np.float32]]
#: The core's nine outputs: roll, pitch, yaw, heading (deg), accel (g), mag
#: (uT), their counts and the saturation flags.
_Outputs = tuple[
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.int16],
    NDArray[np.int16],
    NDArray[np.uint8],
]


@dataclass(frozen=True)
class Simulation:
    """Simulated readings, one row per orientation, in ``frame``.

    Arrays are float32 (the core's precision) except the counts (int16) and
    ``saturated`` (bool, True where any of the six counts was clamped).
    """

    frame: str
    roll_deg: NDArray[np.float32]
    pitch_deg: NDArray[np.float32]
    yaw_deg: NDArray[np.float32]
    heading_deg: NDArray[np.float32]
    accel_g: NDArray[np.float32]
    mag_ut: NDArray[np.float32]
    accel_counts: NDArray[np.int16]
    mag_counts: NDArray[np.int16]
    saturated: NDArray[np.bool_]
    seed: int | None = None
    orientations: str | None = None
    params: dict[str, object] = field(default_factory=dict)
    t_s: NDArray[np.float64] | None = None  # time, s, when the orientations are a trajectory
    disturbed: NDArray[np.uint8] | None = None  # ecompass.motion disturbance bits per sample
    pose: NDArray[np.object_] | None = None  # six-pose motion: "x_down" ... or "" (turning)

    def __len__(self) -> int:
        return int(self.roll_deg.shape[0])

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """The CSV schema's columns as 1-D arrays, in schema order (``t_s``
        first when the simulation has time)."""
        cols: dict[str, NDArray[np.generic]] = {} if self.t_s is None else {"t_s": self.t_s}
        cols.update(
            {
                "roll_deg": self.roll_deg,
                "pitch_deg": self.pitch_deg,
                "yaw_deg": self.yaw_deg,
                "heading_deg": self.heading_deg,
            }
        )
        for k, axis in enumerate("xyz"):
            cols[f"accel_{axis}_g"] = self.accel_g[:, k]
        for k, axis in enumerate("xyz"):
            cols[f"mag_{axis}_ut"] = self.mag_ut[:, k]
        for k, axis in enumerate("xyz"):
            cols[f"accel_{axis}_counts"] = self.accel_counts[:, k]
        for k, axis in enumerate("xyz"):
            cols[f"mag_{axis}_counts"] = self.mag_counts[:, k]
        cols["saturated"] = self.saturated.astype(np.uint8)
        if self.disturbed is not None:
            cols["disturbed"] = self.disturbed
        if self.pose is not None:
            cols["pose"] = self.pose
        return cols

    def to_csv(
        self,
        dest: PathLike | TextIO | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> None:
        """Write the project's CSV schema to a path (atomically), a text
        stream, or standard output when ``dest`` is None."""
        cols = self.columns()
        timed = ("t_s",) if self.t_s is not None else ()
        flags = ("disturbed",) if self.disturbed is not None else ()
        labels = ("pose",) if self.pose is not None else ()
        names = timed + SIM_COLUMNS + flags + labels
        formats = (
            ["%.9g"] * len(timed)
            + [FLOAT32_FMT] * 10
            + ["%d"] * (7 + len(flags))
            + ["%s"] * len(labels)
        )
        write_csv(dest, names, [cols[name] for name in names], formats, progress)


def _vector(value: object, length: int, name: str) -> NDArray[np.float64]:
    arr = real_array(value, name).reshape(-1)
    if arr.size != length:
        raise InputError(f"{name}: expected {length} numbers, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: values must be finite")
    return arr


def sim_params(**values: object) -> SimRecord:
    """The C core's simulation record (ec_sim_config by field name, the
    shape of _core.SIM_CONFIG_DEFAULT): float32 scalars and flat float32
    vectors from the named values (soft_iron None: the default, identity)."""
    if values["soft_iron"] is None:
        values["soft_iron"] = _DEFAULT["soft_iron"]
    record: SimRecord = {}
    with np.errstate(over="ignore"):  # out-of-float32-range values become inf: refused
        for name, default in _DEFAULT.items():
            if isinstance(default, tuple):
                record[name] = _vector(values[name], len(default), name).astype(np.float32)
            else:
                record[name] = np.float32(real_scalar(values[name], name))
    return record


def _angles(value: object, name: str) -> NDArray[np.float32]:
    arr = real_array(value, name)
    if arr.ndim > 1:
        raise InputError(f"{name}: expected a scalar or a 1-D array, got shape {arr.shape}")
    arr = arr.reshape(-1)
    bad = np.flatnonzero(~(np.abs(arr) <= MAX_ABS_ANGLE_DEG))
    if bad.size:
        raise InputError(
            f"{name}[{bad[0]}] = {float(arr[bad[0]])!r}: angles must be finite "
            f"and within +-{MAX_ABS_ANGLE_DEG:g} deg"
        )
    return arr.astype(np.float32)


def _seed(seed: object) -> int:
    if seed is None:
        return secrets.randbits(64)
    if isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed: expected an integer, got {seed!r}")
    seed = int(seed)
    if not 0 <= seed < 1 << 64:
        raise InputError(f"seed: must lie in [0, 2**64), got {seed}")
    return seed


def _outputs(n: int) -> _Outputs:
    return (
        np.empty(n, np.float32),
        np.empty(n, np.float32),
        np.empty(n, np.float32),
        np.empty(n, np.float32),
        np.empty((n, 3), np.float32),
        np.empty((n, 3), np.float32),
        np.empty((n, 3), np.int16),
        np.empty((n, 3), np.int16),
        np.empty(n, np.uint8),
    )


def check_status(status: int) -> None:
    if status:
        raise InputError(_CONFIG_ERRORS.get(status, _core.status_str(status)))


def simulate(
    frame: str,
    *,
    n: int | None = None,
    seed: int | None = None,
    roll_deg: ArrayLike | None = None,
    pitch_deg: ArrayLike | None = None,
    yaw_deg: ArrayLike | None = None,
    orientations: str = "euler",
    field_ut: float = _DEFAULT["field_ut"],
    inclination_deg: float = _DEFAULT["inclination_deg"],
    hard_iron_ut: ArrayLike = _DEFAULT["hard_iron_ut"],
    soft_iron: ArrayLike | None = None,
    counts_per_g: float = _DEFAULT["counts_per_g"],
    counts_per_ut: float = _DEFAULT["counts_per_ut"],
    accel_noise_g: float = _DEFAULT["accel_noise_g"],
    mag_noise_ut: float = _DEFAULT["mag_noise_ut"],
    accel_hal: hal.MapLike | None = None,
    mag_hal: hal.MapLike | None = None,
    accel_sensor: sensors.SensorModel | None = None,
    mag_sensor: sensors.SensorModel | None = None,
    _disturb: Callable[[NDArray[np.float32], NDArray[np.float32]], NDArray[np.uint8]] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Simulation:
    """Simulate accelerometer and magnetometer readings in ``frame``.

    Parameters
    ----------
    frame : {'ned', 'android', 'win8'}
        Coordinate frame (note section 2.1, Table 1).
    n : int, optional
        Number of random orientations; give either ``n`` or all three angles.
    seed : int in [0, 2**64), optional
        Seed of the specified generator (xoshiro128+ seeded by SplitMix64).
        None draws a fresh seed, kept in ``result.seed`` for replay.
    roll_deg, pitch_deg, yaw_deg : float or 1-D array_like
        Given orientations, degrees, finite, within +-1e5. Echoed unchanged.
    orientations : {'euler', 'uniform'}
        ``euler``: uniform in each angle over the frame's half-open ranges (the
        note's sampling); ``uniform``: Haar-uniform over all rotations.
    field_ut, inclination_deg : float
        Geomagnetic field strength B (uT, > 0) and inclination delta (deg in
        [-90, 90], negative in the southern hemisphere).
    hard_iron_ut : 3 floats
        Hard iron V, uT, device frame.
    soft_iron : 3x3 array_like, optional
        Soft iron W (invertible); identity by default.
    counts_per_g, counts_per_ut : float
        Sensor scales (defaults 4096 counts/g and 10 counts/uT, as the note).
    accel_noise_g, mag_noise_ut : float
        White Gaussian noise sigmas, added before quantisation (default 0).
    accel_hal, mag_hal : mapping like ["+y", "-x", "+z"], optional
        Simulate a misaligned board: the sensor's readings (``accel_g`` or
        ``mag_ut`` and their counts) become its own channels, of a sensor
        mounted so that product axis i = sign * sensor channel (ecompass.hal);
        the angles and heading stay the device's. ``--accel-hal``/``--mag-hal``
        with the same mapping on the reading commands undo it.
    accel_sensor, mag_sensor : ecompass.sensors.SensorModel, optional
        Sensor error models (bias, scale, misalignment, noise, quantisation,
        range) applied to the readings after the above, in the product frame,
        drawing from a sensor stream of the same seed; the counts are then
        recomputed from the sensor outputs. None (the default) leaves the
        output bit-identical to a simulation without them.
    progress : callable(done, total), optional
        Called as the simulation advances (the result does not depend on it).

    Returns
    -------
    Simulation
        Arrays named like the CSV columns; ``accel_g`` and ``mag_ut`` (n, 3).

    Raises
    ------
    InputError
        Naming the argument at fault: unknown frame or mode, bad shape,
        non-finite value, singular W, n with angles, and so on.
    """
    code = frame_code(frame)
    maps = [
        None if m is None else hal.parse_map(m, name)
        for m, name in ((accel_hal, "accel_hal"), (mag_hal, "mag_hal"))
    ]
    params = sim_params(
        field_ut=field_ut,
        inclination_deg=inclination_deg,
        hard_iron_ut=hard_iron_ut,
        soft_iron=soft_iron,
        counts_per_g=counts_per_g,
        counts_per_ut=counts_per_ut,
        accel_noise_g=accel_noise_g,
        mag_noise_ut=mag_noise_ut,
    )
    check_status(_core.check_config(code, params))
    # checked before anything is drawn; ideal models skip the stage (bit-identical)
    real = not (
        sensors.is_ideal(accel_sensor, "accel_sensor") & sensors.is_ideal(mag_sensor, "mag_sensor")
    )
    accel_sensor = accel_sensor or sensors.IDEAL
    mag_sensor = mag_sensor or sensors.IDEAL
    given = [a is not None for a in (roll_deg, pitch_deg, yaw_deg)]
    if any(given) and n is not None:
        raise InputError("give either n or roll_deg/pitch_deg/yaw_deg, not both")
    noisy = bool(params["accel_noise_g"] > 0 or params["mag_noise_ut"] > 0)
    noisy = noisy or (real and sensors.stochastic(accel_sensor, mag_sensor))
    info = {name: (v.tolist() if v.ndim else float(v)) for name, v in params.items()}
    info["soft_iron"] = params["soft_iron"].reshape(3, 3).tolist()
    if any(given):
        if not all(given):
            raise InputError("roll_deg, pitch_deg and yaw_deg must be given together")
        roll, pitch, yaw = (
            _angles(a, name)
            for a, name in ((roll_deg, "roll_deg"), (pitch_deg, "pitch_deg"), (yaw_deg, "yaw_deg"))
        )
        if not roll.size == pitch.size == yaw.size:
            raise InputError(
                f"roll_deg, pitch_deg and yaw_deg differ in length "
                f"({roll.size}, {pitch.size}, {yaw.size})"
            )
        if roll.size > MAX_N:
            raise InputError(f"roll_deg: at most {MAX_N} samples per call, got {roll.size}")
        seed_used = _seed(seed) if noisy else (None if seed is None else _seed(seed))
        state = None
        if noisy:
            assert seed_used is not None  # drawn above when noisy
            state = np.empty(8, np.uint32)
            _core.rng_seed(seed_used, state)
        outs = _outputs(roll.size)
        _run_chunks(
            roll.size,
            progress,
            lambda a, b: _core.sim_angles(
                code, state, params, roll[a:b], pitch[a:b], yaw[a:b], *(o[a:b] for o in outs)
            ),
        )
        mode = None
    else:
        if n is None:
            raise InputError("give n (with an optional seed) or roll_deg/pitch_deg/yaw_deg")
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise InputError(f"n: expected a non-negative integer, got {n!r}")
        if n > MAX_N:
            raise InputError(f"n: at most {MAX_N} samples per call, got {n}")
        n = int(n)
        mode_code = orientation_code(orientations)
        seed_used = _seed(seed)
        state = np.empty(8, np.uint32)
        _core.rng_seed(seed_used, state)
        outs = _outputs(n)
        _run_chunks(
            n,
            progress,
            lambda a, b: _core.sim_random(
                code, mode_code, b - a, state, params, *(o[a:b] for o in outs)
            ),
        )
        mode = orientations.lower()
    roll_o, pitch_o, yaw_o, heading, accel, mag, acc_c, mag_c, sat = outs
    # ecompass.motion's disturbances: physical, so before the sensor errors
    disturbed = None if _disturb is None else _disturb(accel, mag)
    if real or disturbed is not None:
        clipped = np.zeros(len(sat), np.uint8)
        sensors.apply(accel_sensor, mag_sensor, seed_used, accel, mag, clipped)
        acc_c[:], acc_sat = sensors.counts(accel, float(params["counts_per_g"]))
        mag_c[:], mag_sat = sensors.counts(mag, float(params["counts_per_ut"]))
        sat[:] = (clipped != 0) | acc_sat | mag_sat
        info.update(accel_sensor=repr(accel_sensor), mag_sensor=repr(mag_sensor))
    # a misaligned board: every column of a sensor is its own channels, the
    # inverse mapping of the product axes (the angles stay the device's)
    # (hal.apply keeps float32 float32 and int16 int16: asarray copies nothing)
    if accel_hal is not None:  # so maps[0] is too
        accel = np.asarray(hal.apply(accel_hal, accel, inverse=True), np.float32)
        acc_c = np.asarray(hal.apply(accel_hal, acc_c, inverse=True), np.int16)
    if mag_hal is not None:
        mag = np.asarray(hal.apply(mag_hal, mag, inverse=True), np.float32)
        mag_c = np.asarray(hal.apply(mag_hal, mag_c, inverse=True), np.int16)
    info.update(
        accel_hal=None if maps[0] is None else hal.format_map(maps[0]),
        mag_hal=None if maps[1] is None else hal.format_map(maps[1]),
    )
    return Simulation(
        frame=frame.lower(),
        roll_deg=roll_o,
        pitch_deg=pitch_o,
        yaw_deg=yaw_o,
        heading_deg=heading,
        accel_g=accel,
        mag_ut=mag,
        accel_counts=acc_c,
        mag_counts=mag_c,
        saturated=sat.view(bool),
        seed=seed_used,
        orientations=mode,
        params=info,
        disturbed=disturbed,
    )


def _run_chunks(
    n: int, progress: Callable[[int, int], None] | None, call: Callable[[int, int], int]
) -> None:
    """One C call, or chunks of _CHUNK samples when progress is reported; the
    generator state carries over, so the result is the same either way."""
    step = _CHUNK if progress else max(n, 1)
    for start in range(0, n, step):
        stop = min(n, start + step)
        check_status(call(start, stop))
        if progress:
            progress(stop, n)
