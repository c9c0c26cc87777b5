"""The project's one CSV schema: reading and atomic writing.

Every command reads and writes these snake_case columns with a unit suffix.
Writers never leave a half-written file: they write a temporary file in the
destination folder and rename it into place.
"""
from __future__ import annotations

import io
import os
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Callable, Iterable, Mapping, Optional, Sequence, TextIO, Union

import numpy as np

from ecompass.errors import InputError

#: Columns written by ``ecompass simulate``, in order.
SIM_COLUMNS = (
    "roll_deg", "pitch_deg", "yaw_deg", "heading_deg",
    "accel_x_g", "accel_y_g", "accel_z_g",
    "mag_x_ut", "mag_y_ut", "mag_z_ut",
    "accel_x_counts", "accel_y_counts", "accel_z_counts",
    "mag_x_counts", "mag_y_counts", "mag_z_counts",
    "saturated",
)

#: printf format of a float32 value that reads back to the same float32.
FLOAT32_FMT = "%.9g"

PathLike = Union[str, os.PathLike]
Progress = Optional[Callable[[int, int], None]]

_CHUNK_ROWS = 1 << 15


def _format_rows(columns: Sequence[np.ndarray], fmt: str) -> str:
    rows = zip(*(c.tolist() for c in columns))
    return "".join([fmt % row + "\n" for row in rows])


def write_csv(dest: Union[PathLike, TextIO, None], header: Sequence[str],
              columns: Sequence[np.ndarray], formats: Sequence[str],
              progress: Progress = None) -> None:
    """Write equal-length 1-D arrays as CSV with a header line.

    ``dest`` is a path (written atomically), an open text stream, or None for
    standard output. ``progress(done_rows, total_rows)`` is called per chunk.
    """
    if not (len(header) == len(columns) == len(formats)):
        raise ValueError("header, columns and formats must have equal lengths")
    n = len(columns[0]) if columns else 0
    fmt = ",".join(formats)

    def emit(out: TextIO) -> None:
        out.write(",".join(header) + "\n")
        for start in range(0, n, _CHUNK_ROWS):
            stop = min(n, start + _CHUNK_ROWS)
            out.write(_format_rows([c[start:stop] for c in columns], fmt))
            if progress:
                progress(stop, n)

    if dest is None:
        emit(sys.stdout)
        sys.stdout.flush()
    elif hasattr(dest, "write"):
        emit(dest)  # type: ignore[arg-type]
    else:
        atomic_write(Path(dest), emit)


def atomic_write(path: Path, emit: Callable[[TextIO], None]) -> None:
    """Run ``emit`` on a temporary file beside ``path``, then rename it over
    ``path``; on any error the temporary file is removed and ``path`` is
    left as it was."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", newline="") as out:
            emit(out)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def read_header(path: PathLike, text: str) -> list:
    first = text.split("\n", 1)[0].lstrip("\ufeff").strip()
    if not first:
        raise InputError(f"{path}: empty file (expected a CSV header line)")
    return [name.strip() for name in first.split(",")]


def read_text(path: PathLike) -> str:
    """The whole text of a file, or of standard input for '-'."""
    try:
        return sys.stdin.read() if str(path) == "-" else Path(path).read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None


def read_columns(path: PathLike, required: Iterable[str],
                 optional: Iterable[str] = (), text: Optional[str] = None
                 ) -> Mapping[str, np.ndarray]:
    """Read named numeric columns of a CSV file with a header line.

    Returns float64 arrays keyed by name for every required column and every
    optional one that is present. A missing required column, a malformed
    number or a short line raises InputError naming the file and the place.
    ``path`` may be '-' for standard input; ``text``, when given, is the
    file's content already read (``path`` then only names it in messages).
    """
    required = list(required)
    if text is None:
        text = read_text(path)
    header = read_header(path, text)
    index = {name: i for i, name in enumerate(header)}
    missing = [name for name in required if name not in index]
    if missing:
        raise InputError(f"{path}: missing column {missing[0]!r}"
                         + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""))
    names = required + [name for name in optional if name in index]
    if not names:
        return {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data"
            data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1,
                              usecols=[index[name] for name in names],
                              dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise InputError(f"{path}: {exc}".replace("row ", "data row ")) from None
    return {name: data[:, k] for k, name in enumerate(names)}
