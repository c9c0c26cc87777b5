"""The validation harness: run a suite of scenarios against an eCompass and
a calibration (ours by default, or anyone's: a Python callable or an
external command), score them against the simulation's ground truth, and
decide pass or fail against thresholds.

eCompass scenarios feed the algorithm accelerometer readings (g) and
calibrated magnetometer readings (uT: any hard/soft iron of the scenario
removed with the truth), plus their int16 counts; the calibration scorecard
is where hard and soft iron are tested. Calibration scenarios feed raw
magnetometer readings and score the returned V and W^-1, and the heading RMS
they leave on 1000 independent orientations (noise-free, exact tilt, our
eCompass).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass.compass import Attitude, attitude
from ecompass.csvio import FLOAT32_FMT, read_columns, read_header, write_csv
from ecompass.errors import AlgorithmError, InputError
from ecompass.magcal import CalibrationResult, calibrate
from ecompass.scenarios import Scenario, Thresholds, default_suite
from ecompass.shell import CANNOT_RUN, CommandFailed, run_checked
from ecompass.simulation import Simulation, simulate

G_SIGN = {"ned": 1.0, "android": 1.0, "win8": -1.0}
TILT_BINS_DEG = (0, 30, 60, 90, 120, 150, 180)
HEADING_BINS_DEG = (0, 45, 90, 135, 180, 225, 270, 315, 360)


@dataclass
class ScenarioResult:
    name: str
    kind: str
    frame: str
    passed: bool
    failures: list[str]
    metrics: dict[str, object]
    plot: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    thresholds: dict[str, float] = field(default_factory=dict)  # the scenario's own
    time_s: float = 0.0  # wall time of its simulation, algorithm and scoring
    #: a calibration scenario's samples and what the algorithm returned, for
    #: its 3-D page (validate --report): {"mag_ut", "accel_g" or None, "calibration"}
    view: dict[str, Any] | None = field(default=None, repr=False)


@dataclass
class ValidationReport:
    results: list[ScenarioResult]
    thresholds: Thresholds
    algorithms: dict[str, str]
    suite_name: str = "default"
    suite_sha256: str = ""  # scenarios.suite_sha256 of the whole suite, before selection
    ecompass_version: str = ""
    selection: dict[str, object] = field(default_factory=dict)  # select, tags, frame, kinds given

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def n_failed(self) -> int:
        return sum(not r.passed for r in self.results)

    @property
    def failures(self) -> list[str]:
        return [f"{r.name}: {f}" for r in self.results for f in r.failures]

    def to_dict(self) -> dict:
        return {
            "passed": self.passed,
            "ecompass_version": self.ecompass_version,
            "suite": self.suite_name,
            "suite_sha256": self.suite_sha256,
            "selection": self.selection,
            "algorithms": self.algorithms,
            "thresholds": asdict(self.thresholds),
            "scenarios": [
                {
                    "name": r.name,
                    "kind": r.kind,
                    "frame": r.frame,
                    "passed": r.passed,
                    "failures": r.failures,
                    "time_s": r.time_s,
                    "metrics": r.metrics,
                    **({"thresholds": r.thresholds} if r.thresholds else {}),
                }
                for r in self.results
            ],
        }

    def to_json(self) -> str:
        return json.dumps(_jsonable(self.to_dict()), indent=2) + "\n"


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


# ---- the algorithms: ours, Python callables, external commands -------------------


def ours_ecompass(frame: str, accel_g: ArrayLike, mag_ut: ArrayLike) -> Attitude:
    return attitude(frame, accel_g, mag_ut)


def ours_calibration(mag_ut: ArrayLike, accel: ArrayLike | None = None) -> CalibrationResult:
    return calibrate(mag_ut, accel=accel)


ours_ecompass.__name__ = "ecompass.attitude (ours)"
ours_calibration.__name__ = "ecompass.calibrate (ours)"


#: Largest timeout of an external command, s (a day; beyond it the
#: operating system's timers may overflow).
MAX_TIMEOUT_S = 86400.0


def check_timeout(timeout_s) -> float:
    """The per-run timeout as a float in (0, MAX_TIMEOUT_S]."""
    if isinstance(timeout_s, bool) or not isinstance(
        timeout_s, (int, float, np.integer, np.floating)
    ):
        raise InputError(f"timeout_s: expected a number, got {timeout_s!r}")
    t = float(timeout_s)
    if not 0 < t <= MAX_TIMEOUT_S:  # NaN fails too
        raise InputError(f"timeout_s: must lie in (0, {MAX_TIMEOUT_S:g}] s, got {timeout_s!r}")
    return t


def _run_command(cmd: str, text: str, frame: str, timeout_s: float, state: dict) -> str:
    """The command's stdout for one scenario. ``state`` is the command's own:
    until one run has worked, the shell's 'not found' or 'not executable'
    (126, 127) is a misconfigured command line (InputError, exit 2), not an
    algorithm failing every scenario."""
    try:
        out = run_checked(
            cmd, "command", timeout_s, env={"ECOMPASS_FRAME": frame}, stdin=text.encode()
        )
    except CommandFailed as exc:
        if exc.status in CANNOT_RUN and not state.get("ran"):
            raise InputError(
                f"{state['option']}: {exc} (the command could not run at its first scenario)"
            ) from None
        raise
    state["ran"] = True
    try:
        return out.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise AlgorithmError(f"malformed output: not UTF-8 text (byte {exc.start})") from None


def _xyz_csv(blocks) -> str:
    """CSV text of (sensor, unit, (n, 3) array, format) blocks as the
    project's columns sensor_x_unit, sensor_y_unit, sensor_z_unit."""
    import io

    names, cols, fmts = [], [], []
    for sensor, unit, data, fmt in blocks:
        names += [f"{sensor}_{a}_{unit}" for a in "xyz"]
        cols += [data[:, k] for k in range(3)]
        fmts += [fmt] * 3
    buf = io.StringIO()
    write_csv(buf, names, cols, fmts)
    return buf.getvalue()


def command_ecompass(cmd: str, timeout_s: float = 30.0) -> Callable:
    """An eCompass given as a program: reads the project's CSV on stdin
    (accel_*_g, mag_*_ut and the *_counts), frame in ECOMPASS_FRAME, writes
    CSV with heading_deg and optionally roll_deg, pitch_deg and status."""
    timeout_s = check_timeout(timeout_s)
    state = {"option": "--ecompass-cmd"}

    def run(frame, accel_g, mag_ut, counts=None):
        import io

        blocks = [("accel", "g", accel_g, FLOAT32_FMT), ("mag", "ut", mag_ut, FLOAT32_FMT)]
        if counts is not None:
            blocks += [("accel", "counts", counts[0], "%d"), ("mag", "counts", counts[1], "%d")]
        out = _run_command(cmd, _xyz_csv(blocks), frame, timeout_s, state)
        try:
            got = read_columns("<output>", ["heading_deg"], ["roll_deg", "pitch_deg"], text=out)
        except InputError as exc:
            raise AlgorithmError(f"malformed output: {exc}") from None
        if len(got["heading_deg"]) != len(accel_g):
            raise AlgorithmError(
                f"malformed output: {len(got['heading_deg'])} rows for {len(accel_g)} inputs"
            )
        header = read_header("<output>", out)
        status = None
        if "status" in header:
            # the rows the numbers were read from: np.loadtxt's rules for both
            # (blank and '#' comment lines skipped, a '#' ends a row)
            import warnings

            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # "input contained no data", "line N"
                    words = np.loadtxt(
                        io.StringIO(out),
                        dtype=str,
                        delimiter=",",
                        skiprows=1,
                        usecols=[header.index("status")],
                        ndmin=1,
                    )
            except ValueError as exc:
                raise AlgorithmError(f"malformed output: status: {exc}") from None
            status = np.array([0 if w.strip() in ("ok", "") else 1 for w in words], np.int64)
        return dict(got, status=status)

    run.__name__ = f"command: {cmd}"
    return run


def command_calibration(cmd: str, timeout_s: float = 30.0) -> Callable:
    """A calibration given as a program: reads mag_*_ut (and mag_*_counts)
    CSV on stdin, writes JSON with hard_iron_ut, inv_soft_iron and
    optionally accepted and field_ut."""
    timeout_s = check_timeout(timeout_s)
    state = {"option": "--calibration-cmd"}

    def run(mag_ut, frame="ned", counts=None):
        blocks = [("mag", "ut", mag_ut, FLOAT32_FMT)]
        if counts is not None:
            blocks.append(("mag", "counts", counts, "%d"))
        out = _run_command(cmd, _xyz_csv(blocks), frame, timeout_s, state)
        try:
            data = json.loads(out)
            v = np.asarray(data["hard_iron_ut"], float).reshape(3)
            w = np.asarray(data["inv_soft_iron"], float).reshape(3, 3)
        except (ValueError, KeyError, TypeError) as exc:
            raise AlgorithmError(f"malformed output: {type(exc).__name__}: {exc}") from None
        except RecursionError:
            raise AlgorithmError("malformed output: JSON nested too deeply") from None
        accepted, field_ut = data.get("accepted"), data.get("field_ut")
        if not (accepted is None or isinstance(accepted, bool)):
            raise AlgorithmError(
                f"malformed output: accepted must be true or false, got {accepted!r}"
            )
        if not (
            field_ut is None
            or (isinstance(field_ut, (int, float)) and not isinstance(field_ut, bool))
        ):
            raise AlgorithmError(f"malformed output: field_ut must be a number, got {field_ut!r}")
        return {"hard_iron_ut": v, "inv_soft_iron": w, "accepted": accepted, "field_ut": field_ut}

    run.__name__ = f"command: {cmd}"
    return run


# ---- scenario data ------------------------------------------------------------------


def _band_angles(s: Scenario, rng: np.random.Generator):
    n = s.n
    if s.orientations == "tilt60":  # Haar orientations with tilt <= 60 deg
        pool = simulate(s.frame, n=4 * n, seed=s.seed + 2000, orientations="uniform")
        tilt = np.degrees(np.arccos(np.clip(G_SIGN[s.frame] * pool.accel_g[:, 2], -1, 1)))
        idx = np.flatnonzero(tilt <= 60.0)[:n]
        return pool.roll_deg[idx], pool.pitch_deg[idx], pool.yaw_deg[idx]
    u = rng.uniform
    sign = np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0)
    yaw = u(0, 360, n)
    if s.orientations == "gimbal_band":  # 0.5-3 deg from the middle angle's +-90
        middle = sign * (90.0 - u(0.5, 3.0, n))
        if s.frame == "android":
            return middle, u(-180, 180, n), yaw
        return (u(-180, 180, n) if s.frame == "ned" else u(-80, 80, n)), middle, yaw
    # upside down: NED |roll| > 90; Android and Windows 8 |pitch| > 90 (roll kept
    # away from the Windows 8 branch cut)
    flip = sign * u(100, 170, n)
    if s.frame == "ned":
        return flip, u(-80, 80, n), yaw
    return u(-80, 80, n), flip, yaw


def _simulate(s: Scenario, **angles):
    """The scenario's readings: its motion (with its disturbances), the given
    angles, or its orientations; with its presets' sensor models."""
    kw = dict(
        field_ut=s.field_ut,
        inclination_deg=s.inclination_deg,
        hard_iron_ut=s.hard_iron_ut,
        soft_iron=None if s.soft_iron is None else np.array(s.soft_iron),
        counts_per_g=s.counts_per_g,
        counts_per_ut=s.counts_per_ut,
        accel_noise_g=s.accel_noise_g,
        mag_noise_ut=s.mag_noise_ut,
        **s.sensor_models(),
    )
    if s.motion is not None:
        from ecompass import motion

        tr = motion.trajectory(
            s.motion,
            duration_s=s.duration_s,
            odr_hz=s.odr_hz,
            seed=s.seed,
            frame=s.frame,
            hold_s=s.hold_s,
        )
        return motion.simulate(tr, s.disturbances, seed=s.seed, **kw)
    if angles:
        return simulate(s.frame, seed=s.seed, **angles, **kw)
    return simulate(s.frame, n=s.n, seed=s.seed, orientations=s.orientations, **kw)


def _truth_calibration(s: Scenario):
    w = np.eye(3) if s.soft_iron is None else np.array(s.soft_iron, float)
    return np.array(s.hard_iron_ut, float), w


def _wrap(d):
    d = np.abs(np.asarray(d, np.float64)) % 360.0
    return np.minimum(d, 360.0 - d)


def _rms(x):
    x = np.asarray(x, np.float64)
    with np.errstate(over="ignore"):  # an algorithm's wild output: inf, which fails
        return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def _binned_rms(values, err, edges):
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (values >= lo) & (values < hi)
        out.append(_rms(err[sel]) if sel.any() else None)
    return out


# ---- scoring ------------------------------------------------------------------------


def ecompass_inputs(
    s: Scenario, n: int | None = None
) -> tuple[Simulation, NDArray[np.float32], NDArray[np.float32]]:
    """An eCompass scenario's simulation and what the algorithm sees: the
    accelerometer (g) and the magnetometer with the true calibration removed
    (uT), float32; with n, only the first n samples (the simulation itself is
    not cut)."""
    if s.motion is None and s.orientations in ("gimbal_band", "upside_down", "tilt60"):
        r, p, y = _band_angles(s, np.random.default_rng(s.seed))
        sim = _simulate(s, roll_deg=r[:n], pitch_deg=p[:n], yaw_deg=y[:n])
    else:
        sim = _simulate(s if n is None else replace(s, n=max(n, 10)))
    m = len(sim) if n is None else min(n, len(sim))
    v, w = _truth_calibration(s)
    accel = sim.accel_g[:m].astype(np.float32)
    mag = ((sim.mag_ut[:m].astype(np.float64) - v) @ np.linalg.inv(w).T).astype(np.float32)
    return sim, accel, mag


def to_counts(x: ArrayLike, counts_per_unit: float) -> NDArray[np.int16]:
    """int16 counts of a reading, saturating; NaN reads 0."""
    return np.clip(np.rint(np.nan_to_num(x) * counts_per_unit), -32768, 32767).astype(np.int16)


def _score_ecompass(s: Scenario, algo: Callable, th: Thresholds) -> ScenarioResult:
    sim, accel, mag = ecompass_inputs(s)
    n_bad = s.degenerate
    if n_bad:  # free fall, no field, NaN, in turn
        bad_a = np.tile(np.array([[0, 0, 0], [0, 0, 1], [np.nan, 0, 1]], np.float32), (n_bad, 1))[
            :n_bad
        ]
        bad_m = np.tile(np.array([[30, 0, 40], [0, 0, 0], [30, 0, 40]], np.float32), (n_bad, 1))[
            :n_bad
        ]
        accel, mag = np.vstack([accel, bad_a]), np.vstack([mag, bad_m])
    counts = (to_counts(accel, s.counts_per_g), to_counts(mag, s.counts_per_ut))
    try:
        out = (
            algo(s.frame, accel, mag, counts=counts)
            if _takes_counts(algo)
            else algo(s.frame, accel, mag)
        )
    except AlgorithmError as exc:
        return ScenarioResult(s.name, s.kind, s.frame, False, [str(exc)], {})
    heading = np.asarray(_get(out, "heading_deg"), np.float64).reshape(-1)
    if heading.shape[0] != accel.shape[0]:
        return ScenarioResult(
            s.name,
            s.kind,
            s.frame,
            False,
            [f"malformed output: {heading.shape[0]} headings for {accel.shape[0]} inputs"],
            {},
        )
    flagged = ~np.isfinite(heading)
    for name in ("status", "roll_deg", "pitch_deg", "inclination_deg"):
        val = _get(out, name)
        if val is not None and np.size(val) != accel.shape[0]:
            return ScenarioResult(
                s.name,
                s.kind,
                s.frame,
                False,
                [f"malformed output: {np.size(val)} {name} for {accel.shape[0]} inputs"],
                {},
            )
    status = _get(out, "status")
    if status is not None:
        flagged |= np.asarray(status).reshape(-1) != 0
    n = len(sim)
    reg, inj = flagged[:n], flagged[n:]
    # disturbed samples (motion's flags) are scored apart: their heading is
    # wrong by construction, and flagging them is no false flag
    dist = np.zeros(n, bool) if sim.disturbed is None else sim.disturbed != 0
    ok = ~reg & ~dist
    err_h = _wrap(heading[:n] - sim.heading_deg)[ok]
    m: dict[str, object] = {
        "n": n,
        "heading_rms_deg": _rms(err_h),
        "heading_p99_deg": float(np.percentile(err_h, 99)) if err_h.size else float("nan"),
        "heading_max_deg": float(err_h.max()) if err_h.size else float("nan"),
        "false_flags": int((reg & ~dist).sum()),
        "degenerate": int(n_bad),
        "degenerate_flagged": int(inj.sum()),
    }
    if sim.disturbed is not None:
        m["disturbed"] = int(dist.sum())
        m["disturbed_flagged"] = int((reg & dist).sum())
        m["disturbed_heading_rms_deg"] = _rms(_wrap(heading[:n] - sim.heading_deg)[dist & ~reg])
    if status is not None and n_bad and hasattr(out, "status_names"):
        names = out.status_names[n:]
        m["degenerate_reported_as"] = {k: int((names == k).sum()) for k in sorted(set(names))}
    for name, key in (("roll_deg", "roll_rms_deg"), ("pitch_deg", "pitch_rms_deg")):
        val = _get(out, name)
        if val is not None:
            m[key] = _rms(_wrap(np.asarray(val, np.float64)[:n] - getattr(sim, name))[ok])
    incl = _get(out, "inclination_deg")
    if incl is not None:
        m["inclination_rms_deg"] = _rms((np.asarray(incl, np.float64)[:n] - s.inclination_deg)[ok])
    tilt = np.degrees(
        np.arccos(np.clip(G_SIGN[s.frame] * sim.accel_g[:, 2].astype(np.float64), -1, 1))
    )
    m["heading_rms_by_tilt_deg"] = {
        "edges": list(TILT_BINS_DEG),
        "rms": _binned_rms(tilt[ok], err_h, TILT_BINS_DEG),
    }
    m["heading_rms_by_heading_deg"] = {
        "edges": list(HEADING_BINS_DEG),
        "rms": _binned_rms(sim.heading_deg[ok].astype(float), err_h, HEADING_BINS_DEG),
    }
    expected = _expected_from_noise(s, sim, ok)
    if expected is not None:
        m["expected_heading_rms_deg"] = expected
        m["heading_rms_ratio"] = m["heading_rms_deg"] / expected
    fails = []
    _bound(fails, m, "heading_rms_deg", th.max_heading_rms_deg)
    _bound(fails, m, "heading_rms_ratio", th.max_heading_rms_ratio)
    _bound(fails, m, "heading_p99_deg", th.max_heading_p99_deg)
    _bound(fails, m, "heading_max_deg", th.max_heading_max_deg)
    _bound(fails, m, "roll_rms_deg", th.max_tilt_rms_deg)
    _bound(fails, m, "pitch_rms_deg", th.max_tilt_rms_deg)
    _bound(fails, m, "inclination_rms_deg", th.max_inclination_rms_deg)
    _bound(fails, m, "false_flags", th.max_false_flags)
    if n_bad and 100.0 * m["degenerate_flagged"] / n_bad < th.min_degenerate_flagged_pct:
        fails.append(
            f"degenerate_flagged = {m['degenerate_flagged']} of {n_bad} "
            f"(min {th.min_degenerate_flagged_pct:g} %)"
        )
    plot = {
        "true_heading_deg": sim.heading_deg[ok],
        "tilt_deg": tilt[ok],
        "heading_error_deg": ((heading[:n] - sim.heading_deg + 180.0) % 360.0 - 180.0)[ok],
    }
    return ScenarioResult(s.name, s.kind, s.frame, not fails, fails, m, plot)


def _expected_from_noise(s: Scenario, sim, ok):
    """The heading RMS the scenario's white noise alone implies (ecompass.budget),
    over its valid samples; None without noise."""
    from ecompass.budget import expected_per_sample_deg

    sigma_a, sigma_m = white_noise(s)
    if not (sigma_a > 0 or sigma_m > 0) or not ok.any():
        return None
    per = expected_per_sample_deg(
        s.frame,
        sim.accel_g[ok],
        sim.heading_deg[ok],
        sigma_a,
        sigma_m,
        field_ut=s.field_ut,
        inclination_deg=s.inclination_deg,
    )
    return float(np.sqrt(np.mean(per**2)))


def white_noise(s: Scenario) -> tuple[float, float]:
    """The white noise per axis of the readings the eCompass sees (g, uT):
    the scenario's own sigmas, its presets' densities at odr_hz and their
    quantisation (LSB^2 / 12), independent, so their variances add."""
    out = []
    for own, model in (
        (s.accel_noise_g, s.sensor_models().get("accel_sensor")),
        (s.mag_noise_ut, s.sensor_models().get("mag_sensor")),
    ):
        var = own**2
        if model is not None:
            var += model.rms() ** 2 + model.lsb**2 / 12.0
        out.append(float(np.sqrt(var)))
    return out[0], out[1]


def _bound(fails, m, key, limit):
    value = m.get(key)
    if value is None:
        return
    if not (value <= limit):  # NaN fails too
        fails.append(f"{key} = {value:.4g} (max {limit:g})")


def _get(out, name):
    if out is None:
        return None
    if isinstance(out, dict):
        return out.get(name)
    return getattr(out, name, None)


def _takes(fn, name: str) -> bool:
    import inspect

    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _takes_counts(fn) -> bool:
    return _takes(fn, "counts")


def _coverage_angles(s: Scenario, rng: np.random.Generator):
    n = s.n
    if s.coverage == "flat":
        return np.zeros(n), np.zeros(n), rng.uniform(0, 360, n)
    pool = simulate(
        s.frame,
        n=max(40 * n, 4000),
        seed=s.seed + 1000,
        orientations="uniform",
        field_ut=1.0,
        inclination_deg=s.inclination_deg,
    )
    if s.coverage == "full":
        idx = np.arange(n)
    else:  # field directions within a cap of this half-angle about the device z axis
        half = {"cap90": 90.0, "cap60": 60.0, "cap30": 30.0}[s.coverage]
        u = pool.mag_ut / np.linalg.norm(pool.mag_ut, axis=1, keepdims=True)
        idx = np.flatnonzero(u[:, 2] >= np.cos(np.radians(half)))[:n]
    return pool.roll_deg[idx], pool.pitch_deg[idx], pool.yaw_deg[idx]


def heading_rms_with(s: Scenario, v_est: ArrayLike, winv_est: ArrayLike, n: int = 1000) -> float:
    """Heading RMS (deg) an estimated calibration leaves on n independent Haar
    orientations of the scenario's board, noise-free, exact tilt; samples
    the eCompass cannot solve count as 180 deg; 1 deg from gimbal lock excluded."""
    v, w = _truth_calibration(s)
    sim = simulate(
        s.frame,
        n=n,
        seed=s.seed + 7,
        orientations="uniform",
        field_ut=s.field_ut,
        inclination_deg=s.inclination_deg,
        hard_iron_ut=v,
        soft_iron=w,
    )
    v_est = np.asarray(v_est, float).reshape(3)
    winv_est = np.asarray(winv_est, float).reshape(3, 3)
    if not (np.all(np.isfinite(v_est)) and np.all(np.isfinite(winv_est))):
        return 180.0
    bc = ((sim.mag_ut.astype(np.float64) - v_est) @ winv_est.T).astype(np.float32)
    with np.errstate(all="ignore"):
        att = attitude(s.frame, sim.accel_g, bc)
    err = _wrap(att.heading_deg.astype(np.float64) - sim.heading_deg)
    err = np.where(att.ok & np.isfinite(err), err, 180.0)
    middle = np.abs(sim.roll_deg if s.frame == "android" else sim.pitch_deg).astype(float)
    middle = np.where(middle > 90, 180 - middle, middle)
    return _rms(err[np.abs(middle - 90) > 1.0])


def _score_calibration(s: Scenario, algo: Callable, th: Thresholds) -> ScenarioResult:
    rng = np.random.default_rng(s.seed)
    if s.motion is not None:  # the trajectory is the coverage
        sim = _simulate(s)
    else:
        r, p, y = _coverage_angles(s, rng)
        sim = _simulate(s, roll_deg=r, pitch_deg=p, yaw_deg=y)
    try:
        if _takes_counts(algo):
            out = algo(sim.mag_ut, frame=s.frame, counts=sim.mag_counts)
        elif _takes(algo, "accel"):  # accelerometer-aided algorithms get the readings too
            out = algo(sim.mag_ut, accel=sim.accel_g)
        else:
            out = algo(sim.mag_ut)
    except AlgorithmError as exc:
        return ScenarioResult(s.name, s.kind, s.frame, False, [str(exc)], {})
    # Whatever the algorithm returned: huge values give inf or NaN metrics,
    # which fail their bounds, without warnings.
    with np.errstate(all="ignore"):
        res = _calibration_scorecard(s, sim, out, th)
    res.view = {
        "mag_ut": sim.mag_ut,
        "accel_g": sim.accel_g if _takes(algo, "accel") and not _takes_counts(algo) else None,
        "calibration": out,
    }
    return res


def _calibration_scorecard(s: Scenario, sim, out, th: Thresholds) -> ScenarioResult:
    v_true, w_true = _truth_calibration(s)
    v_est = np.asarray(_get(out, "hard_iron_ut"), float).reshape(3)
    wi_est = np.asarray(_get(out, "inv_soft_iron"), float).reshape(3, 3)
    accepted = _get(out, "accepted")
    accepted = True if accepted is None else bool(accepted)
    p_mat = wi_est @ w_true
    with np.errstate(all="ignore"):
        det = np.linalg.det(p_mat) if np.all(np.isfinite(p_mat)) else float("nan")
    soft_err = (
        float(np.linalg.norm(p_mat / np.cbrt(det) - np.eye(3)))
        if np.isfinite(det) and det > 0
        else float("inf")
    )
    m: dict[str, object] = {
        "n": len(sim),
        "coverage": s.coverage,
        "expect": s.expect,
        "accepted": accepted,
        **({"motion": s.motion} if s.motion else {}),
        "hard_iron_error_ut": float(np.linalg.norm(v_est - v_true))
        if np.all(np.isfinite(v_est))
        else float("inf"),
        "soft_iron_error": soft_err,
        "heading_rms_deg": heading_rms_with(s, v_est, wi_est),
    }
    b_est = _get(out, "field_ut")
    if b_est is not None:
        m["field_error_ut"] = float(b_est) - s.field_ut * float(np.cbrt(np.linalg.det(w_true)))
    for key in ("fit_error_pct", "coverage_pct", "heading_sigma_deg"):
        val = _get(out, key)
        if val is not None:
            m[key] = float(val)
    m["false_accept"] = bool(accepted and m["heading_rms_deg"] > th.false_accept_heading_deg)
    # the truth-free figure beside the truth: the static dip spread, raw and
    # calibrated, against the heading RMS uncalibrated and calibrated
    from ecompass.magcal import dip_figures

    acc, mag, window = sim.accel_g, sim.mag_ut, None
    if sim.t_s is not None:  # a trajectory moves all the time, with no linear acceleration
        keep = np.ones(len(sim), bool) if sim.disturbed is None else sim.disturbed == 0
        acc, mag, window = acc[keep], mag[keep], 0  # but the flagged: the magnitude test
    try:
        raw = dip_figures(acc, mag, static_window=window)
        cald = (
            dip_figures(
                acc,
                mag,
                static_window=window,
                calibration={"hard_iron_ut": v_est, "inv_soft_iron": wi_est},
            )
            if np.all(np.isfinite(v_est)) and np.all(np.isfinite(wi_est))
            else None
        )
    except InputError:
        raw = cald = None
    if raw is not None and cald is not None:
        uncal = heading_rms_with(s, np.zeros(3), np.eye(3))
        m["raw_dip_std_deg"] = raw["dip_std_deg"]
        m["dip_std_deg"] = cald["dip_std_deg"]
        m["uncalibrated_heading_rms_deg"] = uncal
        # Opposite directions beyond the noise (0.05 deg of dip spread, 0.2 deg
        # of heading) would mean the truth-free figure misleads.
        d_dip = cald["dip_std_deg"] - raw["dip_std_deg"]
        d_hdg = m["heading_rms_deg"] - uncal
        m["dip_agrees_with_truth"] = not (
            (d_dip < -0.05 and d_hdg > 0.2) or (d_dip > 0.05 and d_hdg < -0.2)
        )
    fails = []
    if m["false_accept"]:
        fails.append(
            f"false accept: accepted with heading_rms_deg = {m['heading_rms_deg']:.3g} "
            f"(> {th.false_accept_heading_deg:g})"
        )
    if s.expect == "reject" and accepted:
        fails.append("accepted a calibration this coverage cannot support")
    if s.expect == "accept":
        if not accepted:
            reasons = _get(out, "reasons")
            fails.append("rejected" + (f" ({', '.join(reasons)})" if reasons else ""))
        else:
            _bound(fails, m, "heading_rms_deg", th.max_cal_heading_rms_deg)
            _bound(fails, m, "hard_iron_error_ut", th.max_hard_iron_error_ut)
            _bound(fails, m, "soft_iron_error", th.max_soft_iron_error)
    bc = (sim.mag_ut.astype(np.float64) - v_est) @ wi_est.T
    plot = {
        "raw_ut": sim.mag_ut.astype(np.float64),
        "calibrated_ut": bc,
        "hard_iron_ut": v_est,
        "inv_soft_iron": wi_est,
        "field_ut": np.array(
            [float(b_est) if b_est is not None else np.median(np.linalg.norm(bc, axis=1))]
        ),
    }
    return ScenarioResult(s.name, s.kind, s.frame, not fails, fails, m, plot)


def _check_arguments(ecompass, calibration, suite, frame, thresholds, progress, kinds) -> None:
    """validate()'s arguments of the wrong kind, each refused by name."""
    for name, fn in (("ecompass", ecompass), ("calibration", calibration), ("progress", progress)):
        if fn is not None and not callable(fn):
            raise InputError(f"{name}: expected a callable, got {type(fn).__name__}")
    if thresholds is not None and not isinstance(thresholds, Thresholds):
        raise InputError(f"thresholds: expected a Thresholds, got {type(thresholds).__name__}")
    from ecompass.frames import FRAME_CODES

    if frame is not None and (not isinstance(frame, str) or frame not in FRAME_CODES):
        raise InputError(f"frame: expected one of {', '.join(FRAME_CODES)}, got {frame!r:.40}")
    if (
        isinstance(kinds, str)
        or not isinstance(kinds, (list, tuple))
        or not all(k in ("ecompass", "calibration") for k in kinds)
    ):
        raise InputError(
            f"kinds: expected a list of 'ecompass' and 'calibration', got {kinds!r:.40}"
        )
    if suite is not None and (
        isinstance(suite, (str, bytes))
        or not isinstance(suite, Sequence)
        or not all(isinstance(s, Scenario) for s in suite)
    ):
        raise InputError("suite: expected a list of Scenario (load_suite reads a file)")


def validate(
    *,
    ecompass: Callable | None = None,
    calibration: Callable | None = None,
    suite: Sequence[Scenario] | None = None,
    frame: str | None = None,
    thresholds: Thresholds | None = None,
    progress: Callable[[int, int], None] | None = None,
    kinds: Sequence[str] = ("ecompass", "calibration"),
    select: Sequence[str] = (),
    tags: Sequence[str] = (),
    suite_name: str | None = None,
) -> ValidationReport:
    """Run a suite (the default suite unless given) and score it.

    ``ecompass(frame, accel_g, mag_ut) -> object or dict`` with
    ``heading_deg`` and optionally ``roll_deg``, ``pitch_deg``,
    ``inclination_deg`` and ``status`` (0 = ok); ``calibration(mag_ut) ->``
    object or dict with ``hard_iron_ut``, ``inv_soft_iron`` and optionally
    ``accepted``. Both default to ecompass's own algorithms.

    ``select`` (name globs) and ``tags`` run part of the suite
    (scenarios.select); ``frame`` and ``kinds`` narrow it further. The
    report names the suite (``suite_name``, default "default" for the
    built-in suite), its SHA-256 (of the whole suite, before any selection)
    and the ecompass version.
    """
    _check_arguments(ecompass, calibration, suite, frame, thresholds, progress, kinds)
    if suite_name is not None and (not isinstance(suite_name, str) or not suite_name):
        raise InputError(f"suite_name: expected a non-empty string, got {suite_name!r:.40}")
    th = thresholds or Thresholds()
    # every scenario checked before the filters: a bad kind or frame is named,
    # not dropped into "no scenarios to run"
    scen = [s.check() for s in (suite if suite is not None else default_suite())]
    from ecompass.scenarios import select as select_scenarios
    from ecompass.scenarios import suite_sha256

    sha = suite_sha256(scen)
    chosen = [
        s
        for s in select_scenarios(scen, select, tags)
        if (frame is None or s.frame == frame) and s.kind in kinds
    ]
    if not chosen:
        given = [f"frame {frame!r}"] if frame else []
        given += (
            [f"kinds {', '.join(kinds)}"] if tuple(kinds) != ("ecompass", "calibration") else []
        )
        given += [f"--select {' '.join(select)}"] if select else []
        given += [f"--tag {' '.join(tags)}"] if tags else []
        raise InputError("no scenarios to run" + (f" for {' and '.join(given)}" if given else ""))
    scen = chosen
    ec = ecompass or ours_ecompass
    cal = calibration or ours_calibration
    results = []
    for i, s in enumerate(scen):
        t0_s = time.perf_counter()
        th_s = replace(th, **dict(s.thresholds))  # the scenario's own bounds win
        r = (
            _score_ecompass(s, ec, th_s)
            if s.kind == "ecompass"
            else _score_calibration(s, cal, th_s)
        )
        r.thresholds = dict(s.thresholds)
        r.time_s = time.perf_counter() - t0_s
        results.append(r)
        if progress:
            progress(i + 1, len(scen))
    names = {
        "ecompass": getattr(ec, "__name__", str(ec)),
        "calibration": getattr(cal, "__name__", str(cal)),
    }
    import ecompass

    selection = {k: list(v) for k, v in (("select", select), ("tags", tags)) if v}
    if frame is not None:
        selection["frame"] = frame
    if tuple(kinds) != ("ecompass", "calibration"):
        selection["kinds"] = list(kinds)
    return ValidationReport(
        results,
        th,
        names,
        suite_name=suite_name or ("default" if suite is None else "suite"),
        suite_sha256=sha,
        ecompass_version=ecompass.__version__,
        selection=selection,
    )
