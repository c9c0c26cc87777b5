"""HAL axis mapping (the note's section 4) from Python: parse and format
mappings, apply them, solve them from the six-pose procedure, and detect
the magnetometer's mapping relative to the accelerometer from a log. The
algorithms are the C core's (``c/include/ecompass/hal.h``).

A mapping is written as three signed channel names, entry i naming the
sensor channel that gives product axis i: ``["+y", "-x", "+z"]`` means
product x = +sensor y, product y = -sensor x, product z = +sensor z.

Example
-------
>>> import ecompass.hal as hal
>>> hal.is_proper(["+y", "-x", "+z"]), hal.is_proper(["+y", "+x", "+z"])
(True, False)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypeGuard

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass import _core
from ecompass._arrays import as_float32, real_array
from ecompass.calibration import CalibrationLike
from ecompass.errors import InputError
from ecompass.frames import frame_code

if TYPE_CHECKING:
    from ecompass.calibration import Calibration
    from ecompass.magcal import CalibrationResult

AXES = "xyz"
POSES = _core.HAL_POSES
#: What each ec_hal_problem of the six-pose solve means.
_PROBLEMS = {
    _core.EC_HAL_PROBLEM_POSE_PAIR: "its reading does not agree with the opposite pose",
    _core.EC_HAL_PROBLEM_CHANNEL_TWICE: "it reads the same sensor channel as another axis's poses",
    _core.EC_HAL_PROBLEM_CHANGE_SIZE: (
        "the change between it and its opposite pose is far from the other axes'"
    ),
    _core.EC_HAL_PROBLEM_CROSS_TALK: "other channels change too much between opposite poses",
}
MapLike = str | Sequence[str]
#: (c0, c1, c2, s0, s1, s2): the sensor channel of each product axis, then its sign
HalMap = tuple[int, int, int, int, int, int]
#: detect(): a runner-up spread below this (deg, about 100 float32 roundings
#: of an angle) means the log cannot tell the mappings apart.
MIN_RUNNER_UP_DEG = 1e-3


def parse_map(value: MapLike, name: str = "mapping") -> HalMap:
    """The C core's 6-tuple (channels, signs) of a mapping like "+y,-x,+z"."""
    try:
        parts = value.replace(" ", "").split(",") if isinstance(value, str) else list(value)
    except TypeError:
        raise InputError(
            f"{name}: expected 3 signed channels like +y,-x,+z, got {value!r}"
        ) from None
    if len(parts) != 3:
        raise InputError(f"{name}: expected 3 signed channels like +y,-x,+z, got {value!r}")
    ch: list[int] = []
    sg: list[int] = []
    for p in parts:
        p = str(p).strip().lower()
        if len(p) == 1:
            p = "+" + p
        if len(p) != 2 or p[0] not in "+-" or p[1] not in AXES:
            raise InputError(f"{name}: {p!r} is not a signed channel (+x, -y, ...)")
        ch.append(AXES.index(p[1]))
        sg.append(1 if p[0] == "+" else -1)
    t = (ch[0], ch[1], ch[2], sg[0], sg[1], sg[2])
    if _core.hal_check(t).status:
        raise InputError(f"{name}: {value!r} uses a sensor channel twice")
    return t


def format_map(t: Sequence[int]) -> list[str]:
    """["+y", "-x", "+z"] from the 6-tuple."""
    return [("+" if t[3 + i] > 0 else "-") + AXES[t[i]] for i in range(3)]


def is_proper(mapping: MapLike) -> bool:
    """True for det +1 (a rotation); False for a mirror, almost always an error."""
    return bool(_core.hal_check(parse_map(mapping)).proper)


def apply(
    mapping: MapLike, data: ArrayLike, inverse: bool = False
) -> NDArray[np.int16] | NDArray[np.float32]:
    """Product-axis readings from (n, 3) sensor readings (int16 counts
    saturate: -(-32768) is 32767); ``inverse`` maps product to sensor."""
    t = parse_map(mapping)
    arr = real_array(data, "data", dtype=None)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InputError(f"data: expected shape (3,) or (n, 3), got {arr.shape}")
    a = (
        np.ascontiguousarray(arr.reshape(-1, 3))
        if arr.dtype == np.int16
        else as_float32(real_array(arr, "data").reshape(-1, 3))
    )
    out = np.empty_like(a)
    _core.hal_apply(t, bool(inverse), a, out)
    return out.reshape(arr.shape)


def proper_mappings() -> list[list[str]]:
    """All 24 proper mappings."""
    out = []
    for c in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
        for s in range(8):
            s0, s1, s2 = (-1 if (s >> i) & 1 else 1 for i in range(3))
            t = (*c, s0, s1, s2)
            if _core.hal_check(t).proper:
                out.append(format_map(t))
    return out


def _expected_signs(frame: str, hemisphere: str) -> tuple[float, float]:
    frame_code(frame)  # refuses an unknown frame
    frame = frame.lower()
    if hemisphere not in ("north", "south"):
        raise InputError(f"hemisphere: expected north or south, got {hemisphere!r}")
    # An axis pointing down reads +1 g in gravity-positive frames (NED, Win8),
    # -1 g in Android's acceleration-positive one; the field's vertical
    # component points down in the north, up in the south.
    return (-1.0 if frame == "android" else 1.0), (1.0 if hemisphere == "north" else -1.0)


def down_sign(frame: str) -> float:
    """The accelerometer's reading on an axis pointing down, in g: +1 in the
    gravity-positive frames (NED, Windows 8), -1 in Android's."""
    return _expected_signs(frame, "north")[0]


def solve(frame: str, poses: Mapping[str, ArrayLike], hemisphere: str = "north") -> dict[str, Any]:
    """Mappings of both sensors from the six poses.

    ``poses`` maps each of POSES to (accel_x, accel_y, accel_z, mag_x,
    mag_y, mag_z) in raw sensor channels (any consistent unit). Returns
    {"accel": [...], "mag": [...], "proper": {...}, "checks": {...}};
    raises InputError naming the pose that looks wrong.
    """
    acc_sign, mag_sign = _expected_signs(frame, hemisphere)
    missing = [p for p in POSES if p not in poses]
    if missing:
        raise InputError(f"missing pose {missing[0]!r} (need {', '.join(POSES)})")
    rows = [real_array(poses[p], f"pose {p!r}").reshape(-1) for p in POSES]
    for p, row in zip(POSES, rows, strict=True):
        if row.size != 6:
            raise InputError(f"pose {p!r}: expected 6 readings, got {row.size}")
    # The core reads float32: beyond its range counts as non-finite.
    r = as_float32(np.array(rows)).astype(np.float64)
    bad = [p for p, row in zip(POSES, r, strict=True) if not np.all(np.isfinite(row))]
    if bad:
        raise InputError(f"pose {bad[0]!r}: readings must be finite (and within float32 range)")
    for i in range(6):
        for j in range(i + 1, 6):
            if np.allclose(r[i], r[j], rtol=1e-3, atol=1e-9):
                raise InputError(f"poses {POSES[i]!r} and {POSES[j]!r} read the same")
    result: dict[str, Any] = {"accel": None, "mag": None, "proper": {}, "checks": {}}
    for sensor, cols, sign in (("accel", slice(0, 3), acc_sign), ("mag", slice(3, 6), mag_sign)):
        sol = _core.hal_solve(as_float32(r[:, cols]), sign, sensor == "mag")
        if sol.status:
            raise InputError(f"{sensor}: {_core.status_str(sol.status)}")
        # EC_OK: the core filled in every field (None comes with an error only)
        assert sol.bad_pose is not None and sol.problem is not None
        assert sol.change is not None and sol.worst_cross_ratio is not None
        if not sol.ok and sol.problem != _core.EC_HAL_PROBLEM_NONE:
            pose = (
                f"pose {POSES[sol.bad_pose]!r} looks"
                if 0 <= sol.bad_pose < len(POSES)
                else "the poses look"
            )
            why = _PROBLEMS.get(sol.problem, f"problem {sol.problem}")
            raise InputError(f"{sensor}: {pose} wrong: {why}")
        if not _valid_map(sol.map):
            raise InputError(f"{sensor}: no mapping could be solved from these readings")
        result[sensor] = format_map(sol.map)
        result["proper"][sensor] = bool(sol.proper)
        result["checks"][sensor] = {
            "change_down_minus_up": [float(c) for c in sol.change],
            "worst_cross_ratio": float(sol.worst_cross_ratio),
            "each_channel_once": True,
        }
    _refuse_swapped_labels(result)
    return result


def _flip(mapping: Sequence[str], i: int) -> list[str]:
    out = list(mapping)
    out[i] = ("-" if out[i][0] == "+" else "+") + out[i][1]
    return out


class SwappedLabels(InputError):
    """Mirrors that swapped down and up labels of one axis's poses explain:
    relabelling any one pair makes the mappings proper, and the six poses
    cannot tell which. ``candidates`` has one entry per pair, {"axis": "x",
    "accel": [...], "mag": [...]} (the mappings that relabelling gives);
    ``sensors`` names the sensors the relabelling changes; ``result`` is
    the solve as read."""

    def __init__(
        self,
        message: str,
        candidates: list[dict[str, Any]],
        sensors: Sequence[str],
        result: dict[str, Any],
    ):
        super().__init__(message)
        self.candidates, self.sensors, self.result = candidates, tuple(sensors), result


def swap_candidates(result: dict[str, Any], sensors: Sequence[str]) -> list[dict[str, Any]]:
    """For each axis, the mappings that relabelling its down and up poses
    gives: that axis's entry negated in each of ``sensors``."""
    out = []
    for i in range(3):
        c: dict[str, str | list[str]] = {"axis": AXES[i]}
        for sensor in ("accel", "mag"):
            c[sensor] = _flip(result[sensor], i) if sensor in sensors else list(result[sensor])
        out.append(c)
    return out


def relabelled(
    result: dict[str, Any], candidate: Mapping[str, Any], sensors: Sequence[str]
) -> dict[str, Any]:
    """The solve with one axis's down and up poses relabelled (``candidate``
    from swap_candidates): its mappings, and that axis's change negated."""
    i = AXES.index(candidate["axis"])
    out: dict[str, Any] = {
        "accel": list(candidate["accel"]),
        "mag": list(candidate["mag"]),
        "proper": {},
        "checks": {},
    }
    for sensor in ("accel", "mag"):
        out["proper"][sensor] = is_proper(out[sensor])
        checks = dict(result["checks"][sensor])
        if sensor in sensors:
            change = list(checks["change_down_minus_up"])
            change[i] = -change[i]
            checks["change_down_minus_up"] = change
        out["checks"][sensor] = checks
    out["relabelled"] = [f"{candidate['axis']}_down", f"{candidate['axis']}_up"]
    return out


def _candidate_text(candidates: list[dict[str, Any]], sensors: Sequence[str]) -> str:
    return "; ".join(
        f"relabelling {c['axis']}_down and {c['axis']}_up gives "
        + ", ".join(f"{s} {','.join(c[s])}" for s in sensors)
        for c in candidates
    )


def _swap_advice(sensors: Sequence[str]) -> str:
    """What to do: check the labels, or (when the accelerometer's mapping is
    among those in doubt) let the live session's tilted pose tell."""
    live = (
        ", or use hal solve --live, which asks for one more pose that tells them apart"
        if "accel" in sensors
        else ""
    )
    return (
        f"; the three differ by 180 deg turns: check which pair was swapped and solve again{live}"
    )


def _refuse_swapped_labels(result: dict[str, Any]) -> None:
    """Swapping the down and up labels of one axis's poses negates that
    axis's entry in the mapping of each sensor it affects: a mirror. Real
    sensors are right-handed, so a mirror points at the labels when (a) one
    sensor is a mirror and differs from the other only in one entry's sign,
    or (b) both are. Relabelling any one axis's pair then makes the
    mappings proper, and the three results differ by 180 deg turns: the six
    poses cannot tell them apart, so SwappedLabels names every candidate."""
    proper = result["proper"]
    if proper["accel"] and proper["mag"]:
        return
    if proper["accel"] != proper["mag"]:
        bad, good = ("accel", "mag") if not proper["accel"] else ("mag", "accel")
        for i in range(3):
            if _flip(result[bad], i) == result[good]:
                candidates = swap_candidates(result, [bad])
                raise SwappedLabels(
                    f"{bad}: its mapping {','.join(result[bad])} is a mirror that differs from "
                    f"the {good}'s only in the sign of {AXES[i]}: one axis's down and up poses "
                    f"look swapped in its readings, and the six poses cannot tell which: "
                    f"{_candidate_text(candidates, [bad])}{_swap_advice([bad])}",
                    candidates,
                    [bad],
                    result,
                )
        return  # a mirror on its own: flagged (exit 1)
    candidates = swap_candidates(result, ["accel", "mag"])
    raise SwappedLabels(
        f"both mappings are mirrors (accel {','.join(result['accel'])}, mag "
        f"{','.join(result['mag'])}): one axis's down and up poses look swapped, and the six "
        f"poses cannot tell which: {_candidate_text(candidates, ['accel', 'mag'])}"
        f"{_swap_advice(['accel', 'mag'])}",
        candidates,
        ["accel", "mag"],
        result,
    )


def negate_mapping(mapping: Sequence[str]) -> list[str]:
    return [("-" if m[0] == "+" else "+") + m[1] for m in mapping]


def _scaled(x: np.ndarray, target: float, centred: bool) -> np.ndarray:
    """``x`` scaled so that the median length (about the mean if
    ``centred``) is ``target``: detect() works in any unit."""
    finite = x[np.all(np.isfinite(x), axis=1)]
    if not finite.size:
        return x
    with np.errstate(all="ignore"):
        y = finite - finite.mean(axis=0) if centred else finite
        top = float(np.max(np.abs(y))) if y.size else 0.0
        if not (top > 0 and np.isfinite(top)):
            return x
        m = float(np.median(np.linalg.norm(y / top, axis=1))) * top
        return x * (target / m) if m > 0 and np.isfinite(target / m) else x


def _calibrate_for_detect(
    a: NDArray[np.float32], b: NDArray[np.float32]
) -> tuple[CalibrationResult, str]:
    """The accelerometer-aided calibration when it is accepted, else the
    magnetometer-only one (a wrong relative mapping makes the dip vary, so
    the aided fit is refused exactly then)."""
    from ecompass.magcal import calibrate

    try:
        cal = calibrate(b, accel=a)
        if cal.accepted:
            return cal, "aided"
    except InputError:  # no static samples, say: magnetometer-only
        pass
    return calibrate(b), "magnetometer-only"


def detect(
    accel: ArrayLike,
    mag_ut: ArrayLike,
    calibration: CalibrationLike = None,
    *,
    frame: str | None = None,
    hemisphere: str | None = None,
) -> dict[str, Any]:
    """The magnetometer's mapping relative to the accelerometer, from a
    free-motion log: the proper mapping under which the angle between gravity
    and the calibrated field is most nearly constant. Calibrates the
    magnetometer first (``ecompass.calibrate``) unless given one. Entry i of
    "mag" names the magnetometer channel that lines up with accelerometer
    axis i. "determined" is False when the runner-up is within 2x, or
    itself below MIN_RUNNER_UP_DEG, when the calibration was not accepted
    ("mag" None, the best guess in "candidate"), and when a spread or the
    margin is not finite. Non-finite rows (beyond float32's range
    included) are dropped and counted in "n_dropped".

    A mapping P and its negation -P (a mirror) give the same spread; only
    the sign of the dip tells them apart, which needs the frame's
    accelerometer convention and the hemisphere: with ``frame`` and
    ``hemisphere`` the one that gives the expected sign is reported and
    "proper" says whether it is a mirror; without them "proper" is None and
    "mirror_alternative" names -P.

    Units do not matter: without ``calibration`` both sensors are scaled
    first (|a| to about 1 g, |B - mean| to about 50 uT)."""
    from ecompass.calibration import as_calibration

    # float32 first (the core's precision): beyond its range is non-finite,
    # and non-finite rows are dropped, counted in n_dropped.
    a = as_float32(real_array(accel, "accel"))
    b = as_float32(real_array(mag_ut, "mag_ut"))
    if a.ndim != 2 or a.shape[1] != 3 or b.shape != a.shape:
        raise InputError(
            f"accel and mag must be (n, 3) arrays of one length, got {a.shape}, {b.shape}"
        )
    n_in = a.shape[0]
    keep = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
    a, b = a[keep], b[keep]
    signs = (
        None
        if frame is None and hemisphere is None
        else _expected_signs(frame or "", hemisphere or "")
    )
    kind = "given"
    cal: Calibration | None
    if calibration is not None:
        cal = as_calibration(calibration)
        assert cal is not None  # as_calibration gives None for None only
    else:
        a = as_float32(_scaled(a.astype(np.float64), 1.0, False))
        b = as_float32(_scaled(b.astype(np.float64), 50.0, True))
        cal, kind = _calibrate_for_detect(a, b)
    v, w = np.asarray(cal.hard_iron_ut, np.float64), np.asarray(cal.inv_soft_iron, np.float64)
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(w))):  # no answer, not bad input
        return _without_calibration(a, b, cal, kind, frame, hemisphere, int(n_in - a.shape[0]))
    # Only directions matter to the angle: unit rows keep the core's float32
    # products from overflowing; rows of zero length have no direction.
    au, bu = _unit_rows(a.astype(np.float64)), _unit_rows((b.astype(np.float64) - v) @ w.T)
    use = np.all(np.isfinite(au), axis=1) & np.all(np.isfinite(bu), axis=1)
    det = _core.hal_detect(as_float32(au[use]), as_float32(bu[use]))
    t, best, second = det.map, det.best_deg, det.second_deg
    accepted = getattr(cal, "accepted", None) is not False  # None: no verdict given
    counts = {
        "calibration_accepted": accepted,
        "calibration": kind,
        "n_used": int(use.sum()),
        "n_dropped": int(n_in - use.sum()),
    }
    if det.status == _core.EC_ERR_UNDETERMINED:  # a log that hardly turns: no answer, not an error
        return {
            "mag": None,
            "spread_deg": None,
            "runner_up_deg": None,
            "margin": None,
            "determined": False,
            "reason": _core.status_str(det.status),
            **counts,
        }
    if det.status:
        raise InputError(f"detect: {_core.status_str(det.status)} ({int(use.sum())} usable rows)")
    assert best is not None and second is not None  # EC_OK: the core filled them in
    if not (_valid_map(t) and np.isfinite(best) and np.isfinite(second)):
        raise InputError("detect: no mapping could be compared on these readings")
    # margin None when the best spread is exactly 0 (a ratio without a value;
    # JSON has no infinity). A runner-up within float32 rounding of zero (the
    # field never turns relative to gravity) cannot tell mappings apart.
    margin = float(second / best) if best > 0 else None
    proper: bool | None
    alternative: list[str] | None
    mapping, proper, alternative = format_map(t), True, None
    if signs is None:
        proper, alternative = None, negate_mapping(mapping)
    else:
        # The expected sign of a.B: + for gravity-positive frames in the north.
        dots = np.sum(au[use] * apply(mapping, bu[use]).astype(np.float64), axis=1)
        if np.median(dots) * signs[0] * signs[1] < 0:
            mapping, proper = negate_mapping(mapping), False
    reason = None
    if not accepted:
        reason = (
            "the calibration was not accepted ("
            + ", ".join(getattr(cal, "reasons", []) or ["?"])
            + "): the angle cannot be trusted"
        )
    elif margin is None and best == 0 and second < MIN_RUNNER_UP_DEG:
        reason = "every mapping fits: the field never turns relative to gravity"
    elif margin is not None and not np.isfinite(margin):
        reason = "the margin is not finite"
    elif margin is not None and margin < 2.0:
        reason = f"the runner-up is within 2x of the best (margin {margin:.2f})"
    elif second < MIN_RUNNER_UP_DEG:
        reason = "every mapping fits: the field never turns relative to gravity"
    determined = reason is None
    out = {
        "mag": mapping if accepted else None,
        "proper": proper,
        "spread_deg": float(best),
        "runner_up_deg": float(second),
        "margin": margin,
        "determined": determined,
        **counts,
    }
    if alternative is not None:
        out["mirror_alternative"] = alternative
    if proper is False and mapping == ["-x", "-y", "-z"]:
        out["note"] = (
            "every axis negated: more likely the log's accelerometer convention is not "
            "the frame's (gravity- vs acceleration-positive; see ecompass inspect)"
        )
    if not accepted:
        out["candidate"] = mapping
    if reason:
        out["reason"] = reason
    return out


def _without_calibration(
    a: NDArray[np.float32],
    b: NDArray[np.float32],
    cal: Calibration,
    kind: str,
    frame: str | None,
    hemisphere: str | None,
    n_dropped: int,
) -> dict[str, Any]:
    """No fit gave a calibration (too few field directions for any
    ellipsoid, or a constant magnetometer): not determined. The mapping the
    readings favour with none applied is given as the candidate: it is the
    answer when the magnetometer is calibrated already, which this log
    cannot show."""
    from ecompass.calibration import Calibration

    why = ", ".join(getattr(cal, "reasons", []) or ["no fit"])
    out: dict[str, Any] = {
        "mag": None,
        "spread_deg": None,
        "runner_up_deg": None,
        "margin": None,
        "determined": False,
        "calibration_accepted": False,
        "calibration": kind,
        "n_used": 0,
        "n_dropped": n_dropped,
    }
    try:
        raw = detect(
            a,
            b,
            Calibration(hard_iron_ut=np.zeros(3), inv_soft_iron=np.eye(3)),
            frame=frame,
            hemisphere=hemisphere,
        )
    except InputError:
        raw = {"determined": False}
    if raw.get("determined"):
        m = ",".join(raw["mag"])
        out.update(
            candidate=raw["mag"],
            uncalibrated={
                k: raw.get(k) for k in ("mag", "proper", "spread_deg", "runner_up_deg", "margin")
            },
        )
        out["reason"] = (
            f"no calibration fits these readings ({why}: too few field directions, "
            f"or a constant magnetometer); with none applied {m} fits best "
            + (f"(margin {raw['margin']:.1f}x)" if raw.get("margin") else "")
            + ", which holds if the magnetometer is calibrated already"
        )
    else:
        out["reason"] = (
            f"no calibration fits these readings ({why}: too few field directions, "
            "or a constant magnetometer), and with none applied no mapping stands "
            "out"
        )
    return out


def _unit_rows(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows scaled to unit length (NaN where the length is 0 or not finite)."""
    with np.errstate(all="ignore"):
        top = np.max(np.abs(x), axis=1, keepdims=True) if x.size else np.ones((0, 1))
        y = x / top  # first to at most 1, so the squares cannot overflow
        unit: NDArray[np.float64] = y / np.linalg.norm(y, axis=1, keepdims=True)
        return unit


def _valid_map(t: object) -> TypeGuard[HalMap]:
    """True for a 6-tuple the core filled in: channels 0..2 once each, signs +-1."""
    return (
        isinstance(t, tuple)
        and len(t) == 6
        and sorted(t[:3]) == [0, 1, 2]
        and all(s in (-1, 1) for s in t[3:])
    )


def to_c(name: str, mapping: MapLike) -> str:
    """C for a mapping: an ec_hal_map for ec_hal_apply_*, and the lines."""
    t = parse_map(mapping)
    m = format_map(t)
    lines = "\n".join(f" *   product {AXES[i]} = {m[i][0]}sensor {m[i][1]}" for i in range(3))
    return (
        f"/* {name}: product[i] = sign[i] * sensor[channel[i]]"
        f"{'' if _core.hal_check(t).proper else ' (IMPROPER: a mirror)'}\n{lines}\n */\n"
        f"static const ec_hal_map {name} = {{{{{t[0]}, {t[1]}, {t[2]}}}, "
        f"{{{t[3]}, {t[4]}, {t[5]}}}}};\n"
    )
