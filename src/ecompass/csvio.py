"""The project's one CSV schema: reading and atomic writing.

Every command reads and writes these snake_case columns with a unit suffix.
Writers never leave a half-written file: they write a temporary file in the
destination folder and rename it into place.
"""

from __future__ import annotations

import codecs
import io
import os
import re
import secrets
import signal
import stat
import sys
import threading
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import IO, Any, TextIO, cast

import numpy as np
from numpy.typing import NDArray

from ecompass.errors import InputError
from ecompass.fields import split_fields

#: Columns written by ``ecompass simulate``, in order.
SIM_COLUMNS = (
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "heading_deg",
    "accel_x_g",
    "accel_y_g",
    "accel_z_g",
    "mag_x_ut",
    "mag_y_ut",
    "mag_z_ut",
    "accel_x_counts",
    "accel_y_counts",
    "accel_z_counts",
    "mag_x_counts",
    "mag_y_counts",
    "mag_z_counts",
    "saturated",
)

#: printf format of a float32 value that reads back to the same float32.
FLOAT32_FMT = "%.9g"

PathLike = str | os.PathLike[str]
Progress = Callable[[int, int], None] | None

_CHUNK_ROWS = 1 << 15


def _format_rows(columns: Sequence[np.ndarray], fmt: str) -> str:
    rows = zip(*(c.tolist() for c in columns), strict=True)
    return "".join([fmt % row + "\n" for row in rows])


def write_csv(
    dest: PathLike | TextIO | None,
    header: Sequence[str],
    columns: Sequence[np.ndarray],
    formats: Sequence[str],
    progress: Progress = None,
) -> None:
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

    if dest is None or str(dest) == "-":
        emit(sys.stdout)
        sys.stdout.flush()
    elif hasattr(dest, "write"):
        emit(cast(TextIO, dest))  # what has write() is the stream (hasattr narrows no union)
    else:
        write_output(dest, emit)


#: Signals whose default action ends the process (asynchronous ones: not the
#: faults SIGSEGV, SIGBUS, ...): one arriving while the temporary file is
#: being written would leave it behind, so each removes it first, then ends
#: the process as it would have. SIGINT raises KeyboardInterrupt (Python's
#: own handler), which the same cleanup sees; SIGPIPE and SIGXFSZ are
#: ignored by Python (a write then fails: exit 2).
_CLEANUP_SIGNALS = tuple(
    getattr(signal, name)
    for name in (
        "SIGTERM",
        "SIGHUP",
        "SIGQUIT",
        "SIGUSR1",
        "SIGUSR2",
        "SIGALRM",
        "SIGVTALRM",
        "SIGPROF",
        "SIGXCPU",
        "SIGIO",
        "SIGPWR",
    )
    if hasattr(signal, name)
)


class _Terminated(BaseException):
    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _tmp_name(path: Path) -> Path:
    """A fresh temporary name beside ``path`` (128 random bits: no other
    writer's name, so removing it can only remove ours)."""
    return path.parent / f".{path.name}.{secrets.token_hex(16)}.tmp"


#: An open descriptor by name: /dev/fd/N, /proc/self/fd/N, /proc/PID/fd/N
#: (and a task's). /dev/stdout and /dev/stderr link to /proc/self/fd/1 and 2.
_FD_NAME = re.compile(r"/(dev/fd|proc/(self|thread-self|[0-9]+)(/task/[0-9]+)?/fd)/[0-9]+")


def _direct_target(path: str) -> bool:
    """True when ``path`` names an open descriptor (_FD_NAME), or is a
    symlink to one: written directly even when it is a regular file (the
    shell's redirection must keep it). Any other /proc path (such as
    /proc/self/cwd/x, a regular file) is an ordinary path."""
    p = os.path.abspath(path)
    for _ in range(40):  # the kernel's own symlink limit
        if _FD_NAME.fullmatch(p):
            return True
        if not os.path.islink(p):
            return False
        p = os.path.normpath(os.path.join(os.path.dirname(p), os.readlink(p)))
    return False


def _writable(path: str) -> bool:
    """Whether the shell's ``>`` could open the existing file ``path``: its
    permission bits for this user (root passes them, as in the shell), a
    read-only file system, an immutable file."""
    if os.access in os.supports_effective_ids:
        return os.access(path, os.W_OK, effective_ids=True)
    return os.access(path, os.W_OK)


def check_output(dest: PathLike) -> None:
    """Refuse now what write_output would refuse when it writes, for a
    command that works a long time before (calibrate --live, validate
    --report): an empty name, a directory, a missing folder, a file or
    folder this user cannot write. A FIFO or a device is opened only when
    written (a FIFO would block here)."""
    path = os.fspath(dest)
    if not path:
        raise InputError("output: empty file name")
    try:
        if _direct_target(path):
            return
        try:
            st = os.stat(path)
        except FileNotFoundError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise InputError(f"{path}: is a directory")
        if st is not None and not stat.S_ISREG(st.st_mode):
            return
        if st is not None and not _writable(path):
            raise InputError(f"{path}: cannot write (Permission denied)")
        folder = os.path.dirname(os.path.realpath(path))
        if not os.path.isdir(folder):
            raise InputError(f"{path}: folder {folder} does not exist")
        if not _writable(folder) or not os.access(folder, os.X_OK):
            raise InputError(f"{path}: cannot write in {folder} (Permission denied)")
    except OSError as exc:
        raise InputError(f"{path}: cannot write ({exc.strerror or exc})") from None


def write_output(dest: PathLike, emit: Callable[[TextIO], object]) -> None:
    """Write ``emit``'s text to the path ``dest``, the rules of ``-o``:

    - a regular file (or a new name) is replaced atomically (a temporary file
      beside it, renamed over it); through a symlink, the file it points to
      is replaced and the link is kept;
    - anything else that exists (a FIFO, a device such as /dev/null, and
      /dev/stdout) is opened and written directly;
    - a directory is refused.

    Failures raise InputError naming the path.
    """
    path = os.fspath(dest)
    if not path:
        raise InputError("output: empty file name")
    try:
        if _direct_target(path):
            return _write_direct(path, emit)
        try:
            st = os.stat(path)  # follows symlinks
        except FileNotFoundError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise InputError(f"{path}: is a directory")
        if st is not None and stat.S_ISREG(st.st_mode) and not _writable(path):
            # replacing it would go around its permissions: refused as by the shell
            raise InputError(f"{path}: cannot write (Permission denied)")
        if st is None or stat.S_ISREG(st.st_mode):
            return atomic_write(
                Path(os.path.realpath(path)),
                emit,
                mode=None if st is None else stat.S_IMODE(st.st_mode),
                name=path,
            )
        return _write_direct(path, emit)
    except OSError as exc:
        raise InputError(f"{path}: cannot write ({exc.strerror or exc})") from None


def _write_direct(path: str, emit: Callable[[TextIO], object]) -> None:
    with open(path, "w", newline="") as out:
        emit(out)


def atomic_write(
    path: Path,
    emit: Callable[[TextIO], object],
    mode: int | None = None,
    name: str | None = None,
) -> None:
    """Run ``emit`` on a temporary file beside ``path``, then rename it over
    ``path``; on any error, and on a terminating signal (_CLEANUP_SIGNALS),
    the temporary file is removed and ``path`` is left as it was. The new
    file gets ``mode``, by default the usual 0666 less the umask. ``name``
    is the path as the user gave it, for messages.

    Python runs a signal's handler in the main thread at the next bytecode,
    whichever thread the kernel delivered the signal to, so no stretch of
    this function can be kept free of it: instead the temporary name is
    chosen before the file is created, and the cleanup removes that name
    wherever the handler ran (a name not yet created is not there to remove).
    """
    name = str(path) if name is None else name
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{name}: folder {folder} does not exist")
    previous = _install_cleanup_handlers()  # before the file exists: no gap for a signal
    tmp: Path | None = None
    try:
        try:
            fd = -1
            while fd < 0:
                tmp = _tmp_name(path)
                try:
                    fd = os.open(
                        tmp,
                        os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                        0o600,
                    )
                except FileExistsError:  # not ours (a 1 in 2**128 draw): another name
                    tmp = None
                except OSError as exc:
                    tmp = None
                    raise InputError(
                        f"{name}: cannot write in {folder} ({exc.strerror or exc})"
                    ) from None
            assert tmp is not None  # fd >= 0: the file of this name was created
            with os.fdopen(fd, "w", newline="") as out:
                emit(out)
            if mode is None:
                umask = os.umask(0)
                os.umask(umask)
                mode = 0o666 & ~umask  # created 0600; give the usual permissions
            os.chmod(tmp, mode)
            os.replace(tmp, path)
        except BaseException:
            _remove(tmp)
            raise
        finally:
            _restore_handlers(previous)
    except _Terminated as exc:  # the file is removed: now end as the signal would have
        signal.signal(exc.signum, signal.SIG_DFL)  # restored even if cut short in finally
        os.kill(os.getpid(), exc.signum)
        raise SystemExit(128 + exc.signum) from None
    except OSError as exc:
        raise InputError(f"{name}: cannot write ({exc.strerror or exc})") from None


def _remove(tmp: Path | None) -> None:
    """Remove the temporary file, if it was created (and not yet renamed)."""
    if tmp is None:
        return
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass


#: A signal's disposition, as signal.signal takes and returns it.
_Handler = Callable[[int, FrameType | None], Any] | int | None


def _install_cleanup_handlers() -> dict[int, _Handler]:
    """Make each of _CLEANUP_SIGNALS raise _Terminated, where it would
    otherwise end the process (its default action) and the main thread is
    ours. Only the first signal raises: a second one arriving during the
    cleanup must not cut it short (the first already ends the process)."""
    previous: dict[int, _Handler] = {}
    if threading.current_thread() is not threading.main_thread():
        return previous
    raised: list[int] = []

    def terminated(signum: int, frame: FrameType | None) -> None:
        if not raised:
            raised.append(signum)
            raise _Terminated(signum)

    for sig in _CLEANUP_SIGNALS:
        if signal.getsignal(sig) == signal.SIG_DFL:
            previous[sig] = signal.signal(sig, terminated)
    return previous


def _restore_handlers(previous: dict[int, _Handler]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def csv_field(text: str) -> str:
    """A cell as written to CSV: quoted (RFC 4180) when it holds a comma, a
    quote or a line end, as a name read from a quoted header may."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def ascii_number(text: str) -> bool:
    """False for text that float() and int() would read but is no ASCII
    decimal number: Python also takes '1_0' and other scripts' digits
    ('\u0661', '\uff14\uff10'); a file or an option means none of them."""
    return text.isascii() and "_" not in text


def read_header(path: PathLike, text: str) -> list[str]:
    first = text.split("\n", 1)[0].lstrip("\ufeff").strip()
    if not first:
        raise InputError(f"{path}: empty file (expected a CSV header line)")
    names = [name.strip() for name in _fields(path, 1, first)]
    check_unique_names(path, names)
    return names


def _fields(path: PathLike, number: int, line: str) -> list[str]:
    """The comma-separated fields of a line, RFC 4180 quoting read."""
    if '"' not in line:
        return line.split(",")
    return split_fields(line, ",", str(path), number)


def check_unique_names(path: PathLike, names: Sequence[str]) -> None:
    """Refuse a header naming a column twice: reading by name would silently
    take one of the two."""
    seen: dict[str, int] = {}
    for i, name in enumerate(names, start=1):
        if name and name in seen:
            raise InputError(
                f"{path}: column {name!r} appears twice (columns {seen[name]} and {i})"
            )
        seen[name] = i


def check_rows(path: PathLike, text: str, width: int) -> None:
    """Refuse a data line whose field count differs from the header's
    ``width``, naming the line: a decimal comma (1,5 for 1.5) would
    otherwise shift the columns after it. Blank and '#' comment lines are
    skipped, as the reader skips them."""
    lines = text.split("\n")
    counts = [line.count(",") for line in lines]
    for i in range(1, len(lines)):
        if counts[i] == width - 1:
            continue
        body = lines[i].split("#", 1)[0]
        got = len(_fields(path, i + 1, body)) if '"' in body else body.count(",") + 1
        if not body.strip() or got == width:
            continue
        hint = " (a decimal comma?)" if got > width else ""
        raise InputError(f"{path}: line {i + 1}: {got} fields, the header has {width}{hint}")


#: The most a whole-file read takes (a log, a calibration, a suite): about
#: 7 million rows of the schema, some 5 GB in memory once parsed. Streams
#: (``heading --follow``, a pipe, ``calibrate --live``) have no such bound.
MAX_INPUT_BYTES = 1 << 30
_READ_CHUNK = 1 << 20


def size_text(n_bytes: int) -> str:
    """A byte count for a message: '1 GiB', '1 MiB', '1000 bytes'."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n_bytes >= 1 << shift and n_bytes % (1 << shift) == 0:
            return f"{n_bytes >> shift} {unit}"
    return f"{n_bytes} bytes"


def line_of(text: str, pos: int) -> int:
    """The 1-based line of character ``pos`` (LF, CR LF or CR end a line)."""
    head = text[:pos]
    return 1 + head.count("\n") + head.count("\r") - head.count("\r\n")


def not_text_message(name: str, line: int, nul: bool) -> str:
    """The one message for input that is not UTF-8 text, naming its line
    (the whole-file reader and the streaming one say the same)."""
    what = "a NUL byte (binary data, not text)" if nul else "not UTF-8 text"
    return f"{name}: line {line}: {what}"


def read_text(path: PathLike) -> str:
    """The whole text of a file, or of standard input for '-': UTF-8,
    line ends as written read as LF. Refused in one line: a file larger than
    MAX_INPUT_BYTES, bytes that are not UTF-8, a NUL byte (naming the line;
    /dev/zero and /dev/urandom are refused in their first chunk)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"path: expected a file name, got {type(path).__name__}")
    name = "<stdin>" if str(path) == "-" else str(path)
    try:
        if str(path) == "-":
            if sys.stdin is None:
                raise InputError("<stdin>: standard input is closed")
            stream = getattr(sys.stdin, "buffer", None)
            if stream is None:  # a text stream standing in for stdin
                return _checked_text(name, sys.stdin.read())
            return _read_stream(name, stream, codecs.getincrementaldecoder("utf-8")())
        with open(path, "rb") as stream:
            return _read_stream(name, stream, codecs.getincrementaldecoder("utf-8")())
    except FileNotFoundError:
        raise InputError(f"{name}: no such file") from None
    except OSError as exc:
        raise InputError(f"{name}: cannot read ({exc.strerror or exc})") from None


def _read_stream(name: str, stream: IO[bytes], decoder: codecs.IncrementalDecoder) -> str:
    parts: list[str] = []
    total = 0
    while True:
        data = stream.read(_READ_CHUNK)
        total += len(data or b"")
        if total > MAX_INPUT_BYTES:
            raise InputError(
                f"{name}: larger than {size_text(MAX_INPUT_BYTES)}, the bound of a "
                "whole-file read (heading --follow streams a longer log)"
            )
        carried = decoder.getstate()[0]  # a multibyte character cut by the chunk
        try:
            piece = decoder.decode(data or b"", final=not data)
        except UnicodeDecodeError as exc:
            done = "".join(parts) + (carried + data)[: exc.start].decode("utf-8", "replace")
            raise InputError(not_text_message(name, line_of(done, len(done)), False)) from None
        if "\x00" in piece:
            done = "".join(parts) + piece
            raise InputError(not_text_message(name, line_of(done, done.index("\x00")), True))
        parts.append(piece)
        if not data:
            return _universal_newlines("".join(parts))


def _checked_text(name: str, text: str) -> str:
    if "\x00" in text:
        raise InputError(not_text_message(name, line_of(text, text.index("\x00")), True))
    return _universal_newlines(text)


def _universal_newlines(text: str) -> str:
    # as text-mode files read: CR LF and CR alone become LF
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def read_columns(
    path: PathLike,
    required: Iterable[str],
    optional: Iterable[str] = (),
    text: str | None = None,
) -> Mapping[str, NDArray[np.float64]]:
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
    check_rows(path, text, len(header))
    index = {name: i for i, name in enumerate(header)}
    missing = [name for name in required if name not in index]
    if missing:
        raise InputError(
            f"{path}: missing column {missing[0]!r}"
            + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else "")
        )
    names = required + [name for name in optional if name in index]
    if not names:
        return {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data"
            data = np.loadtxt(
                io.StringIO(text),
                delimiter=",",
                skiprows=1,
                usecols=[index[name] for name in names],
                dtype=np.float64,
                ndmin=2,
            )
    except ValueError as exc:
        raise InputError(f"{path}: {exc}".replace("row ", "data row ")) from None
    return {name: data[:, k] for k, name in enumerate(names)}
