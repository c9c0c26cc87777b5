"""Reading a six-pose file (``hal solve``, ``calibrate --sensor accel``):
a pose column and each sensor's x, y, z, averaged per pose."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

from ecompass.csvio import ascii_number, check_unique_names
from ecompass.errors import InputError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

#: How a six-pose file writes a sensor's channels (the order looked for).
PoseStyle = Literal["raw", "float", "counts"]
_STYLES: tuple[PoseStyle, PoseStyle, PoseStyle] = ("raw", "float", "counts")

#: A six-pose file's columns per sensor, in the order looked for: raw
#: channels (any consistent unit), the project's floats, its counts.
_POSE_COLUMNS = {
    "accel": ("accel_{}", "accel_{}_g", "accel_{}_counts"),
    "mag": ("mag_{}", "mag_{}_ut", "mag_{}_counts"),
}


def pose_header(source: str, text: str) -> tuple[int, list[str]]:
    """(line index, names) of a six-pose file's header: its first line that
    is neither blank nor a '#' comment (skipped as in any log)."""
    lines = text.lstrip("\ufeff").split("\n")
    for i, line in enumerate(lines):
        body = line.split("#", 1)[0].strip()
        if body:
            names = [_cell(name) for name in body.split(",")]
            check_unique_names(source, names)
            return i, names
    raise InputError(f"{source}: empty file (expected a CSV header line)")


def _cell(value: str) -> str:
    """A cell without surrounding whitespace and one pair of double quotes."""
    value = value.strip()
    return value[1:-1].strip() if len(value) >= 2 and value[0] == value[-1] == '"' else value


def read_poses(
    source: str, text: str, sensors: Sequence[str]
) -> tuple[dict[str, NDArray[np.float64]], dict[str, PoseStyle]]:
    """({pose: mean of its rows' channels of ``sensors``}, {sensor: the
    column style used, "raw" | "float" | "counts"}) of a six-pose file: a
    pose column and each sensor's x, y, z as raw channels (accel_x, mag_x),
    the project's floats (accel_x_g, mag_x_ut) or its counts, looked for in
    that order. Blank lines and '#' comments are skipped as in any log; a
    row with an empty pose (moving between poses, as simulate --motion
    six-pose writes) is skipped; an unknown pose or a non-numeric value is
    refused naming its line, a pose without rows naming the pose."""
    import numpy as np

    from ecompass.hal import POSES

    head, header = pose_header(source, text)
    if "pose" not in header:
        raise InputError(f"{source}: missing column 'pose'")
    columns: list[str] = []
    styles: dict[str, PoseStyle] = {}
    for sensor in sensors:
        for style, pattern in zip(_STYLES, _POSE_COLUMNS[sensor], strict=True):
            names = [pattern.format(a) for a in "xyz"]
            if all(n in header for n in names):
                columns += names
                styles[sensor] = style
                break
        else:
            raw = [_POSE_COLUMNS[sensor][0].format(a) for a in "xyz"]
            raise InputError(
                f"{source}: missing column {next(n for n in raw if n not in header)!r}"
            )
    index = {name: i for i, name in enumerate(header)}
    width, want = len(header), [index[c] for c in columns]
    rows: dict[str, list[list[float]]] = {}
    for i, line in enumerate(text.lstrip("\ufeff").split("\n")[head + 1 :], start=head + 2):
        body = line.split("#", 1)[0]
        if not body.strip():
            continue
        fields = body.split(",")
        if len(fields) != width:
            hint = " (a decimal comma?)" if len(fields) > width else ""
            raise InputError(
                f"{source}: line {i}: {len(fields)} fields, the header has {width}{hint}"
            )
        pose = _cell(fields[index["pose"]])
        if not pose:
            continue
        if pose not in POSES:
            shown = pose if len(pose) <= 40 else pose[:37] + "..."
            raise InputError(
                f"{source}: line {i}: unknown pose {shown!r} (expected {', '.join(POSES)})"
            )
        try:
            cells = [_cell(fields[k]) for k in want]
            rows.setdefault(pose, []).append(
                [float(c) if ascii_number(c) else float("") for c in cells]
            )
        except ValueError:
            raise InputError(f"{source}: line {i}: non-numeric value") from None
    absent = [p for p in POSES if p not in rows]
    if absent:
        raise InputError(f"{source}: missing pose {absent[0]!r} (need {', '.join(POSES)})")
    with np.errstate(
        over="ignore", invalid="ignore"
    ):  # inf: refused by the solvers, naming the pose
        return {p: np.mean(np.array(rows[p]), axis=0) for p in POSES}, styles
