"""Reading sensor logs as boards and other tools write them.

The project's own schema (``accel_x_g``, ``mag_x_ut``, ...) is one style
among several; this module recognises the columns of a log by their names
(case-insensitive), takes units from the header when it states them, and
converts to g and uT. Nothing is guessed silently: a unit the header does
not state must be given (``accel_unit`` / ``mag_unit``), and what was
recognised is summed up in one line (``Log.summary``). The C core never
parses text; this is the Python layer's job. docs/logs.md lists the styles.

Recognised:

- column names ``accel_x_g``, ``Accelerometer X (g)``, ``ax``, ``acc_x``,
  ``accX``, ``AccX [mg]``, ``mag_x_ut``, ``Magnetometer X (uT)``, ``mx``,
  ``MagX_gauss`` ...: a sensor word (or its first letter) and an axis, then
  a unit in ``()``, ``[]`` or after ``_``; a time column ``time``, ``t``,
  ``timestamp`` with an optional unit;
- delimiters comma, semicolon, tab or runs of blanks (from the first line),
  RFC 4180 quoting (``"Time (s)","Acceleration x (m/s^2)"``: a quoted field
  may hold the delimiter, ``#`` or a doubled quote, not a line end),
  ``#`` comments, blank lines, empty fields (NaN: the row is counted);
- header-less files, with ``columns`` naming the columns by position;
- MotionCal's serial lines ``Raw:ax,ay,az,gx,gy,gz,mx,my,mz`` (int16
  counts) mixed with any other output, which is skipped and counted.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypedDict

import numpy as np
from numpy.typing import NDArray

from ecompass.csvio import ascii_number, check_unique_names
from ecompass.errors import InputError
from ecompass.fields import detect_delimiter, split_fields, strip_comment

SENSORS = ("accel", "mag")
AXES = "xyz"
STANDARD_GRAVITY = 9.80665  # m/s^2 per g
#: The simulator's and the project schema's counts scales.
COUNTS_PER_G, COUNTS_PER_UT = 4096.0, 10.0
#: MotionCal's scales of its ``Raw:`` lines (serialdata.c / imuread.h).
RAW_COUNTS_PER_G, RAW_COUNTS_PER_UT = 8192.0, 10.0
#: int16 limits: a counts reading there is saturated.
INT16_MIN, INT16_MAX = -32768, 32767

#: Units per sensor: name -> factor to g or uT (None: raw counts).
ACCEL_UNITS = {"g": 1.0, "m/s2": 1.0 / STANDARD_GRAVITY, "mg": 1e-3}
MAG_UNITS = {"ut": 1.0, "nt": 1e-3, "mgauss": 0.1, "gauss": 100.0}
_ALIASES = {
    "accel": {
        "g": "g",
        "gs": "g",
        "m/s2": "m/s2",
        "m/s/s": "m/s2",
        "ms-2": "m/s2",
        "mps2": "m/s2",
        "ms2": "m/s2",
        "mg": "mg",
        "millig": "mg",
    },
    "mag": {
        "ut": "ut",
        "microtesla": "ut",
        "nt": "nt",
        "nanotesla": "nt",
        "mg": "mgauss",
        "mgauss": "mgauss",
        "mga": "mgauss",
        "milligauss": "mgauss",
        "g": "gauss",
        "gauss": "gauss",
        "ga": "gauss",
    },
}
_COUNTS = {"counts", "count", "raw", "lsb", "adc"}
#: Time units, to seconds.
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "seconds": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}

_SENSOR_RE = {
    "accel": re.compile(r"^(accelerometer|acceleration|accel|acc|a)([xyz])$"),
    "mag": re.compile(r"^(magnetometer|magneticfield|magnetic|magn|mag|m)([xyz])$"),
}
_TIME_RE = re.compile(r"^(time|timestamp|t|ts|elapsed)$")
_UNIT_IN_BRACKETS = re.compile(r"^(.*?)\s*[\(\[]\s*([^\)\]]*?)\s*[\)\]]\s*$")
_NUMBER = re.compile(
    r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE
)
_LINE_END = re.compile(r"\r\n|\r|\n")
DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab", None: "whitespace"}


def unit_key(text: str) -> str:
    """A unit as written, folded: case, blanks, micro signs and squares."""
    t = text.strip().lower().replace(" ", "")
    for micro in ("\u00b5", "\u03bc"):  # the micro sign and the Greek mu
        t = t.replace(micro, "u")
    return t.replace("\u00b2", "2").replace("^2", "2").replace("**2", "2")


def parse_unit(sensor: str, text: str) -> str:
    """The canonical unit name ('g', 'ut', 'counts', ...) of ``text`` for
    ``sensor``, or InputError naming the units known."""
    key = unit_key(text)
    if key in _COUNTS:
        return "counts"
    canon = _ALIASES[sensor].get(key)
    if canon is None:
        known = "g, m/s2, mg, counts" if sensor == "accel" else "uT, nT, mGauss, gauss, counts"
        raise InputError(f"unknown {sensor} unit {text!r} (known: {known})")
    return canon


def _is_unit(text: str) -> bool:
    key = unit_key(text)
    return key in _COUNTS or any(key in a for a in _ALIASES.values()) or key in _TIME_UNITS


def recognise(name: str) -> tuple[str, str, str | None] | None:
    """(role, axis, unit as written) of a column name, role 'accel', 'mag'
    or 'time' (axis ''), or None for a column this module does not use."""
    text = name.strip()
    unit = None
    m = _UNIT_IN_BRACKETS.match(text)
    if m:
        text, unit = m.group(1), m.group(2)
    candidates = [(text, unit)]
    if unit is None and "_" in text:  # accel_x_g, magX_uT
        head, tail = text.rsplit("_", 1)
        if _is_unit(tail):
            candidates.insert(0, (head, tail))
    for base, u in candidates:
        compact = re.sub(r"[\s_\-.]", "", base.lower())
        for sensor, pattern in _SENSOR_RE.items():
            hit = pattern.match(compact)
            if hit:
                return sensor, hit.group(2), u
        if _TIME_RE.match(compact):
            return "time", "", u
    return None


#: What was read of one sensor: its columns, its unit (canonical, None when
#: unstated) and where the unit came from; "label" (the unit as shown) once
#: converted, "hal" (the mapping) once apply_hal mapped it.
_RecognisedKeys = TypedDict(
    "_RecognisedKeys", {"columns": list[str], "unit": str | None, "from": str}
)


class Recognised(_RecognisedKeys, total=False):
    label: str
    hal: list[str]


@dataclass
class Log:
    """A log read into arrays: ``accel`` in g and ``mag`` in uT ((n, 3)
    float64, NaN where a field was empty), or None when the log has no such
    columns, or their unit is unknown and ``allow_unknown_units`` was set
    (then ``raw`` holds the values as written)."""

    source: str
    n_rows: int
    accel: NDArray[np.float64] | None = None
    mag: NDArray[np.float64] | None = None
    raw: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    #: sensor -> {"columns": [...], "unit": "g", "from": "header"|"option"|...}
    recognised: dict[str, Recognised] = field(default_factory=dict)
    time_name: str | None = None
    time_text: list[str] | None = None
    time_s: NDArray[np.float64] | None = None
    saturated: NDArray[np.bool_] | None = None
    delimiter: str = "comma"
    header: bool = True
    raw_lines: bool = False
    n_empty: int = 0
    n_comments: int = 0
    n_skipped: int = 0
    n_malformed: int = 0
    lines: NDArray[np.int64] | None = None  # each row's line number in the file
    #: True when only the project's own column names were read
    plain_schema: bool = True

    def summary(self) -> str:
        """One line: what was recognised, in which unit, what was skipped."""
        parts = []
        if self.raw_lines:
            parts.append(
                f"{self.n_rows} Raw: lines, {self.n_skipped} other lines skipped"
                + (f", {self.n_malformed} malformed Raw: lines skipped" if self.n_malformed else "")
            )
        else:
            parts.append(
                f"{self.n_rows} rows, {self.delimiter}-delimited, "
                + ("header" if self.header else "no header")
            )
        for sensor in SENSORS:
            r = self.recognised.get(sensor)
            if r:
                mapped = f", mapped {','.join(r['hal'])}" if r.get("hal") else ""
                parts.append(
                    f"{sensor} {','.join(r['columns'])} in {r['label']} ({r['from']}){mapped}"
                )
        if self.time_name is not None:
            parts.append(f"time {self.time_name}")
        if self.n_empty:
            parts.append(f"{self.n_empty} row{'s' if self.n_empty != 1 else ''} with empty fields")
        if self.n_comments:
            parts.append(f"{self.n_comments} comment line{'s' if self.n_comments != 1 else ''}")
        return f"{self.source}: " + "; ".join(parts)


def parse_columns(text: str | None) -> dict[str, str]:
    """``--columns accel_x=AccX,mag_x=3,...`` as {role_axis: name or position}."""
    if not text:
        return {}
    keys = [f"{s}_{a}" for s in SENSORS for a in AXES] + ["time"]
    out: dict[str, str] = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        key, value = key.strip().lower(), value.strip()
        if not sep or not value:
            raise InputError(f"--columns: expected NAME=COLUMN, got {part.strip()!r}")
        if key not in keys:
            raise InputError(f"--columns: unknown name {key!r} (known: {', '.join(keys)})")
        if key in out:
            raise InputError(f"--columns: {key} given twice")
        out[key] = value
    return out


def _data_lines(text: str) -> tuple[list[tuple[int, str]], int]:
    """(line number, text) of the lines that are not blank or comments, and
    the number of comment lines."""
    out: list[tuple[int, str]] = []
    comments = 0
    # CR alone ends lines too: MotionCal's sketches print CR
    for number, line in enumerate(_LINE_END.split(text.lstrip("\ufeff")), start=1):
        body = strip_comment(line)
        if not body.strip():
            comments += line.lstrip().startswith("#")
            continue
        out.append((number, body))
    return out, comments


def read_log(
    source: str,
    text: str,
    *,
    need: Sequence[str] = ("accel", "mag"),
    optional: Sequence[str] = (),
    columns: Mapping[str, str] | None = None,
    accel_unit: str | None = None,
    mag_unit: str | None = None,
    counts_per_g: float | None = None,
    counts_per_ut: float | None = None,
    allow_unknown_units: bool = False,
) -> Log:
    """Read a log's accelerometer and magnetometer (and time) columns.

    ``need`` sensors must be present, ``optional`` ones are read when they
    are. Errors (InputError) name the file, the file's own line number and
    the column. ``allow_unknown_units``: a sensor whose unit is neither in
    the header nor given is returned in ``raw`` (inspect suggests one).
    """
    columns = dict(columns or {})
    units = {"accel": accel_unit, "mag": mag_unit}
    for sensor, u in units.items():
        if u is not None:
            units[sensor] = parse_unit(sensor, u)
    lines, comments = _data_lines(text)
    raw = any(body.lstrip().startswith("Raw:") for _, body in lines)
    if raw and not lines[0][1].lstrip().startswith("Raw:"):
        # the first line decides, as for a stream: a CSV header (or row) the
        # reader takes makes a CSV log, whose Raw: lines are rows of the wrong width
        try:
            read_log(
                source,
                lines[0][1],
                need=need,
                optional=optional,
                columns=columns,
                accel_unit=accel_unit,
                mag_unit=mag_unit,
                counts_per_g=counts_per_g,
                counts_per_ut=counts_per_ut,
                allow_unknown_units=allow_unknown_units,
            )
            raw = False
        except InputError:
            pass
    if raw:
        log = _read_raw_lines(source, lines, units, counts_per_g, counts_per_ut, columns)
        log.n_comments = comments
        return log
    if not lines:
        raise InputError(f"{source}: no data (empty, or only comments)")
    first_no, first = lines[0]
    delimiter = detect_delimiter(first)
    names = split_fields(first, delimiter, source, first_no)
    has_header = any(f and not _NUMBER.match(f) for f in names)
    width = len(names)
    if has_header:
        check_unique_names(source, names)
    body = lines[1:] if has_header else lines
    picked = _pick_columns(source, names if has_header else None, width, columns, need, optional)
    log = Log(
        source=source,
        n_rows=len(body),
        delimiter=DELIMITERS[delimiter],
        header=has_header,
        n_comments=comments,
    )
    log.plain_schema = (
        has_header
        and not columns
        and all(_is_schema_name(names[i]) for cols in picked.values() for i, _ in cols)
    )
    # Parse only the used columns, keeping the file's line numbers.
    used = sorted({i for cols in picked.values() for i, _ in cols})
    values = np.full((len(body), width), np.nan)
    time_text: list[str] = []
    time_index = picked["time"][0][0] if "time" in picked else None
    numbers = np.empty(len(body), dtype=np.int64)
    empty = np.zeros(len(body), dtype=bool)
    for r, (number, line) in enumerate(body):
        fields = split_fields(line, delimiter, source, number)
        numbers[r] = number
        plain = ascii_number(line)  # else each used cell is checked
        if len(fields) != width:
            hint = " (a decimal comma?)" if len(fields) > width and delimiter == "," else ""
            raise InputError(
                f"{source}: line {number}: {len(fields)} fields, the "
                f"{'header' if has_header else 'first line'} has {width}{hint}"
            )
        for i in used:
            f = fields[i]
            if i == time_index:
                time_text.append(f)
            if not f:
                empty[r] = True
                continue
            try:
                values[r, i] = float(f) if plain or ascii_number(f) else float("")
            except ValueError:
                label = f" ({names[i]!r})" if has_header else ""
                raise InputError(
                    f"{source}: line {number}, column {i + 1}{label}: not a number: {f!r}"
                ) from None
    log.lines = numbers
    log.n_empty = int(empty.sum())
    if has_header and "saturated" in names:  # the project schema's flag column
        k = names.index("saturated")
        flags = [split_fields(line, delimiter, source, number)[k] for number, line in body]
        try:
            log.saturated = np.array(
                [float((f or "0") if ascii_number(f) else "") != 0 for f in flags], dtype=bool
            )
        except ValueError:
            raise InputError(f"{source}: column {k + 1} ('saturated'): not a number") from None
    if time_index is not None:
        log.time_name = names[time_index] if has_header else "time"
        log.time_text = time_text
        t_unit = picked["time"][0][1]
        scale = _TIME_UNITS.get(unit_key(t_unit)) if t_unit else None
        log.time_s = values[:, time_index] * scale if scale else None
    for sensor in SENSORS:
        if sensor not in picked:
            continue
        idx = [i for i, _ in picked[sensor]]
        header_units = {u for _, u in picked[sensor]}
        _convert(
            log,
            source,
            sensor,
            values[:, idx],
            [names[i] if has_header else f"#{i + 1}" for i in idx],
            header_units,
            units[sensor],
            counts_per_g,
            counts_per_ut,
            allow_unknown_units,
            schema_counts=log.plain_schema,
        )
    return log


def _is_schema_name(name: str) -> bool:
    # hal detect's and hal solve's raw channels accel_x... are the schema too
    return bool(re.match(r"^(accel_[xyz](_g|_counts)?|mag_[xyz](_ut|_counts)?)$", name))


#: role -> [(column index, unit as written or None)]
_Picked = dict[str, list[tuple[int, str | None]]]


def _pick_columns(
    source: str,
    names: list[str] | None,
    width: int,
    columns: Mapping[str, str],
    need: Sequence[str],
    optional: Sequence[str],
) -> _Picked:
    """role -> [(index, unit as written or None)] for accel and mag (three
    each, x y z) and time (one)."""
    picked: _Picked = {}
    found: dict[tuple[str, str], list[tuple[int, str | None]]] = {}
    if names is not None:
        for i, name in enumerate(names):
            hit = recognise(name)
            if hit:
                found.setdefault((hit[0], hit[1]), []).append((i, hit[2]))
    explicit: dict[str, int] = {}
    for key, value in columns.items():
        explicit[key] = _column_index(source, names, width, key, value)
    roles = list(need) + [s for s in optional if s not in need]
    for sensor in roles:
        cols: list[tuple[int, str | None]] = []
        for axis in AXES:
            key = f"{sensor}_{axis}"
            if key in explicit:
                i = explicit[key]
                hit = recognise(names[i]) if names else None
                cols.append((i, hit[2] if hit else None))
                continue
            cands = found.get((sensor, axis), [])
            if len(cands) > 1:  # the schema's floats and counts side by side: the floats
                phys = [c for c in cands if c[1] is None or unit_key(c[1]) not in _COUNTS]
                if len(phys) == 1:
                    cands = phys
            if len(cands) > 1:
                assert names is not None  # found holds header columns only
                listed = " and ".join(f"{names[i]!r} (column {i + 1})" for i, _ in cands)
                raise InputError(
                    f"{source}: ambiguous columns for {key}: {listed}; choose one "
                    f"with --columns {key}=NAME"
                )
            if cands:
                cols.append(cands[0])
        if len(cols) == 3:
            picked[sensor] = cols
        elif sensor in need:
            if names is None:
                raise InputError(
                    f"{source}: no header line: name the columns by position, "
                    f"e.g. --columns {sensor}_x=1,{sensor}_y=2,{sensor}_z=3"
                )
            have = _listed(names)
            unit = "g" if sensor == "accel" else "ut"
            raise InputError(
                f"{source}: missing columns {sensor}_x_{unit},{sensor}_y_{unit},"
                f"{sensor}_z_{unit}: no {sensor} x, y, z recognised among {have} "
                f"(name them with --columns {sensor}_x=NAME,...)"
            )
    if "time" in explicit:
        i = explicit["time"]
        hit = recognise(names[i]) if names else None
        picked["time"] = [(i, hit[2] if hit else None)]
    elif ("time", "") in found:
        cands = found[("time", "")]
        if len(cands) > 1:
            assert names is not None  # found holds header columns only
            listed = " and ".join(f"{names[i]!r} (column {i + 1})" for i, _ in cands)
            raise InputError(
                f"{source}: ambiguous columns for time: {listed}; choose one with "
                "--columns time=NAME"
            )
        picked["time"] = cands
    seen: dict[int, str] = {}
    for role, cols in picked.items():
        for k, (i, _) in enumerate(cols):
            key = role if role == "time" else f"{role}_{AXES[k]}"
            if i in seen:
                raise InputError(f"{source}: column {i + 1} is used for both {seen[i]} and {key}")
            seen[i] = key
    return picked


#: Column names a message lists before it says how many more there are.
LISTED_NAMES = 20


def _listed(names: Sequence[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:LISTED_NAMES])
    more = len(names) - LISTED_NAMES
    return shown + (f" and {more} more" if more > 0 else "")


def _column_index(
    source: str, names: Sequence[str] | None, width: int, key: str, value: str
) -> int:
    if names is not None:
        folded = [n.strip().lower() for n in names]
        if value.strip().lower() in folded:
            return folded.index(value.strip().lower())
    if value.isascii() and value.isdigit():
        i = int(value)
        if 1 <= i <= width:
            return i - 1
        raise InputError(f"--columns: {key}={value}: {source} has {width} columns")
    if names is None:
        raise InputError(
            f"--columns: {key}={value}: {source} has no header line: name its "
            "columns by position (1, 2, ...)"
        )
    raise InputError(
        f"--columns: {key}={value}: {source} has no column {value!r} (columns: {_listed(names)})"
    )


def _label(sensor: str, unit: str, scale: float | None) -> str:
    if unit == "counts":
        return f"counts, {scale:g} per {'g' if sensor == 'accel' else 'uT'}"
    shown = {"ut": "uT", "nt": "nT", "mgauss": "mGauss"}.get(unit, unit)
    return shown


def _convert(
    log: Log,
    source: str,
    sensor: str,
    values: NDArray[np.float64],
    col_names: list[str],
    header_units: set[str | None],
    option_unit: str | None,
    counts_per_g: float | None,
    counts_per_ut: float | None,
    allow_unknown: bool,
    schema_counts: bool = False,
) -> None:
    stated: set[str] = set()
    for u in header_units:
        if u is None:
            continue
        try:
            stated.add(parse_unit(sensor, u))
        except InputError as exc:
            raise InputError(f"{source}: columns {','.join(col_names)}: {exc}") from None
    if len(stated) > 1 or (stated and None in header_units):
        raise InputError(f"{source}: columns {','.join(col_names)} state different units")
    header_unit = stated.pop() if stated else None
    option = "--accel-unit" if sensor == "accel" else "--mag-unit"
    if header_unit and option_unit and header_unit != option_unit:
        raise InputError(
            f"{option} {option_unit}: the header of {source} says "
            f"{header_unit} ({','.join(col_names)})"
        )
    unit = header_unit or option_unit
    origin = "header" if header_unit else option
    rec: Recognised = {"columns": col_names, "unit": unit, "from": origin}
    log.recognised[sensor] = rec
    if unit is None:
        if allow_unknown:
            rec.update({"label": "an unstated unit", "unit": None, "from": f"say it with {option}"})
            log.raw[sensor] = values
            return
        known = "g, m/s2, mg or counts" if sensor == "accel" else "uT, nT, mGauss, gauss or counts"
        raise InputError(
            f"{source}: the header does not state the unit of "
            f"{','.join(col_names)}: give {option} ({known})"
        )
    scale: float | None
    if unit == "counts":
        default = COUNTS_PER_G if sensor == "accel" else COUNTS_PER_UT
        given = counts_per_g if sensor == "accel" else counts_per_ut
        scale = given if given is not None else default
        if given is None:
            rec["from"] += (
                f", {default:g} per {'g' if sensor == 'accel' else 'uT'} by default: "
                f"--counts-per-{'g' if sensor == 'accel' else 'ut'}"
            )
        lo_hi = (values <= INT16_MIN) | (values >= INT16_MAX)
        sat = np.any(lo_hi, axis=1)
        log.saturated = sat if log.saturated is None else (log.saturated | sat)
        with np.errstate(over="ignore"):  # a tiny scale: inf, treated as non-finite
            out = values / scale
    else:
        scale = None
        factor = (ACCEL_UNITS if sensor == "accel" else MAG_UNITS)[unit]
        out = values * factor
    rec["label"] = _label(sensor, unit, scale)
    setattr(log, sensor, out)


#: ``heading``'s status of a row the log flags saturated (the schema's
#: ``saturated`` column, counts at the int16 limits): a clipped reading gives
#: a wrong heading, so the row gets NaN outputs, as every row not ``ok``.
SATURATED = "saturated"


def unsaturated_mag(mag: np.ndarray, saturated: np.ndarray | None) -> np.ndarray:
    """The magnetometer rows to solve: NaN where the row is saturated (the
    eCompass then gives NaN outputs there)."""
    if saturated is None or not saturated.any():
        return mag
    out = np.array(mag, dtype=np.float64)
    out[saturated] = np.nan
    return out


def heading_status(names: np.ndarray, saturated: np.ndarray | None) -> np.ndarray:
    """The status words of ``heading``'s rows: the eCompass's (``names``),
    ``saturated`` where the log flags the row."""
    if saturated is None or not saturated.any():
        return names
    return np.where(saturated, SATURATED, names).astype(object)


def parse_raw_line(line: str) -> list[int] | None:
    """The nine int16 counts of one ``Raw:`` line, or None when it is cut
    or garbled (streaming sources call this per line)."""
    if not ascii_number(line):
        return None
    try:
        vals = [int(f) for f in line[4:].split(",")]
    except ValueError:
        return None
    return vals if len(vals) == 9 else None


def raw_scales(counts_per_g: float | None, counts_per_ut: float | None) -> tuple[float, float]:
    """The counts per g and per uT of Raw: lines: the given ones or MotionCal's."""
    return (
        counts_per_g if counts_per_g is not None else RAW_COUNTS_PER_G,
        counts_per_ut if counts_per_ut is not None else RAW_COUNTS_PER_UT,
    )


def raw_counts(
    data: NDArray[np.float64], counts_per_g: float, counts_per_ut: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """(accel g, mag uT, saturated) of (n, 9) Raw: counts (ax..az, gx..gz,
    mx..mz); a row with a count at an int16 limit is saturated."""
    saturated = np.any((data <= INT16_MIN) | (data >= INT16_MAX), axis=1)
    with np.errstate(over="ignore"):
        return data[:, 0:3] / counts_per_g, data[:, 6:9] / counts_per_ut, saturated


def _read_raw_lines(
    source: str,
    lines: list[tuple[int, str]],
    units: Mapping[str, str | None],
    counts_per_g: float | None,
    counts_per_ut: float | None,
    columns: Mapping[str, str],
) -> Log:
    """MotionCal's ``Raw:`` lines: nine int16 counts, accel, gyro, mag."""
    if columns:
        raise InputError(
            f"--columns: {source} holds Raw: lines, whose fields are fixed "
            "(ax,ay,az,gx,gy,gz,mx,my,mz)"
        )
    for sensor, unit in units.items():
        if unit not in (None, "counts"):
            option = "--accel-unit" if sensor == "accel" else "--mag-unit"
            raise InputError(f"{option} {unit}: {source} holds Raw: lines, which are counts")
    rows: list[list[int]] = []
    numbers: list[int] = []
    skipped = malformed = 0
    for number, body in lines:
        line = body.strip()
        if not line.startswith("Raw:"):
            skipped += 1
            continue
        vals = parse_raw_line(line)
        if vals is None:  # a line cut off by the serial port, or noise: skipped, counted
            malformed += 1
            continue
        rows.append(vals)
        numbers.append(number)
    data = np.array(rows, dtype=np.float64).reshape(-1, 9)
    log = Log(
        source=source,
        n_rows=len(rows),
        raw_lines=True,
        delimiter="comma",
        n_skipped=skipped,
        n_malformed=malformed,
        lines=np.array(numbers, np.int64),
        plain_schema=False,
    )
    g, u = raw_scales(counts_per_g, counts_per_ut)
    log.accel, log.mag, log.saturated = raw_counts(data, g, u)
    fields = "MotionCal's default" if counts_per_g is None else "--counts-per-g"
    log.recognised["accel"] = {
        "columns": ["Raw:ax", "ay", "az"],
        "unit": "counts",
        "label": f"counts, {g:g} per g",
        "from": fields,
    }
    fields = "MotionCal's default" if counts_per_ut is None else "--counts-per-ut"
    log.recognised["mag"] = {
        "columns": ["Raw:mx", "my", "mz"],
        "unit": "counts",
        "label": f"counts, {u:g} per uT",
        "from": fields,
    }
    return log


def resolve_hal(
    accel_hal: HalSpec | None, mag_hal: HalSpec | None, hal_path: str | None
) -> tuple[HalSpec | None, HalSpec | None]:
    """The (accel, mag) mappings of --accel-hal/--mag-hal, or of --hal's
    JSON file (hal solve's output); giving both kinds is refused."""
    if hal_path is None:
        return accel_hal, mag_hal
    if accel_hal is not None or mag_hal is not None:
        raise InputError("--hal: give it, or --accel-hal/--mag-hal, not both")
    return load_hal(hal_path)


#: A HAL mapping as --accel-hal/--mag-hal give it ("+y,-x,+z") or as a list of
#: its three entries (hal solve's JSON); ecompass.hal.parse_map reads both.
HalSpec = str | Sequence[str]


@dataclass(frozen=True)
class ReadOptions:
    """How a command reads its log: the options a user gives beside the
    file (--columns, --accel-unit, --mag-unit, --counts-per-g,
    --counts-per-ut) and the HAL mappings applied after reading
    (--accel-hal, --mag-hal or --hal). ``read`` passes the reader's part to
    ``read_log``; the mappings are for ``apply_hal`` (or ``LineParser``)."""

    columns: Mapping[str, str] = field(default_factory=dict)
    accel_unit: str | None = None
    mag_unit: str | None = None
    counts_per_g: float | None = None
    counts_per_ut: float | None = None
    accel_hal: HalSpec | None = None
    mag_hal: HalSpec | None = None

    def read(
        self,
        source: str,
        text: str,
        *,
        need: Sequence[str] = ("accel", "mag"),
        optional: Sequence[str] = (),
        allow_unknown_units: bool = False,
    ) -> Log:
        """``read_log`` of ``text`` with these options (the HAL not applied)."""
        return read_log(
            source,
            text,
            need=need,
            optional=optional,
            columns=self.columns,
            accel_unit=self.accel_unit,
            mag_unit=self.mag_unit,
            counts_per_g=self.counts_per_g,
            counts_per_ut=self.counts_per_ut,
            allow_unknown_units=allow_unknown_units,
        )


def command_options(args: Any) -> ReadOptions:
    """A command's log options (an argparse namespace with columns,
    accel_unit, mag_unit, counts_per_g, counts_per_ut, accel_hal, mag_hal
    and hal) as the reader takes them."""
    accel_hal, mag_hal = resolve_hal(args.accel_hal, args.mag_hal, args.hal)
    return ReadOptions(
        columns=parse_columns(args.columns),
        accel_unit=args.accel_unit,
        mag_unit=args.mag_unit,
        counts_per_g=args.counts_per_g,
        counts_per_ut=args.counts_per_ut,
        accel_hal=accel_hal,
        mag_hal=mag_hal,
    )


def load_hal(path: str) -> tuple[list[str], list[str]]:
    """(accel, mag) mappings from ``hal solve``'s JSON output; a bad file is
    one InputError naming it (and the mapping at fault)."""
    from ecompass import hal
    from ecompass.calibration import read_json_object

    doc = read_json_object(path)
    if not all(isinstance(doc.get(k), list) for k in SENSORS):
        raise InputError(
            f'{path}: expected the JSON of \'ecompass hal solve\' (with "accel" and "mag" mappings)'
        )
    for k in SENSORS:  # here, or apply_hal would name --accel-hal/--mag-hal
        hal.parse_map(doc[k], f"{path}: {k!r}")
    return doc["accel"], doc["mag"]


def apply_hal(log: Log, accel_hal: HalSpec | None = None, mag_hal: HalSpec | None = None) -> None:
    """Map the log's sensor channels onto product axes (in C: ecompass.hal.apply),
    before anything else reads them."""
    from ecompass import hal

    for sensor, mapping, option in (
        ("accel", accel_hal, "--accel-hal"),
        ("mag", mag_hal, "--mag-hal"),
    ):
        if mapping is None:
            continue
        parsed = hal.parse_map(mapping, option)  # names the option in a message
        for store in (log.__dict__, log.raw):
            data = store.get(sensor)
            if data is not None:
                store[sensor] = hal.apply(mapping, data).astype(np.float64)
        if sensor in log.recognised:
            log.recognised[sensor]["hal"] = hal.format_map(parsed)
        log.plain_schema = False


__all__ = [
    "Log",
    "read_log",
    "parse_columns",
    "parse_unit",
    "recognise",
    "COUNTS_PER_G",
    "COUNTS_PER_UT",
    "RAW_COUNTS_PER_G",
    "RAW_COUNTS_PER_UT",
    "apply_hal",
    "load_hal",
]
