"""Streaming sources: a file, ``-`` (stdin) or a serial port, read as the
lines arrive and parsed with the log reader's rules (docs/logs.md).

``open_source`` gives a ``Source`` whose ``chunks(timeout_s)`` yields bytes
as they come; ``LineParser.feed`` turns them into samples, keeping a partial
last line until it completes. The first lines decide the format: a ``Raw:``
line means MotionCal's serial lines (other output skipped and counted), a
line whose names ``logs`` recognises is a CSV header. From a serial port
lines that do not parse are skipped and counted, never a crash (a port cuts
lines); ``strict`` (a file or a pipe) refuses what the whole-file reader
refuses, with its message. A line is at most MAX_LINE_BYTES.
"""

from __future__ import annotations

import errno
import os
import re
import select
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ecompass import logs
from ecompass.csvio import not_text_message, size_text
from ecompass.errors import InputError, install_hint
from ecompass.fields import strip_comment

_LINE_END = re.compile(rb"\r\n|\r|\n")
#: Lines read without recognising a format before giving up (wrong baud).
MAX_UNDECIDED_LINES = 200
#: The longest line a stream may send (a log's line is far shorter): data
#: without line ends (binary, a wrong --baud) is refused here instead of
#: being kept without bound.
MAX_LINE_BYTES = 1 << 20

#: The longest a streaming read waits before Python runs again (the serial
#: port's own read timeout is the same): the bound on how late a signal
#: taken by another thread is acted on.
WAIT_SLICE_S = 0.05
LIVE_EXTRA = install_hint("live")


def require(module: str) -> ModuleType:
    """Import an optional dependency of the live commands, or one line
    naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(f"the live commands need {module!r}: {LIVE_EXTRA}") from None


@dataclass
class Sample:
    """One parsed row: accel in g (None when the log has none), mag in uT,
    the time as written (None without a time column), the line number."""

    accel: NDArray[np.float64] | None
    mag: NDArray[np.float64] | None
    time_text: str | None
    line: int
    #: flagged by the log (NaN mag then: the engines drop it)
    saturated: bool = False


class SerialPort(Protocol):
    """What a Source uses of a serial port (pyserial's Serial)."""

    @property
    def in_waiting(self) -> int: ...
    def read(self, size: int = ..., /) -> bytes: ...
    def write(self, data: bytes, /) -> int | None: ...
    def flush(self) -> None: ...
    def close(self) -> None: ...


class Source:
    """Bytes from a file descriptor (a file or stdin) or a serial port."""

    def __init__(
        self,
        name: str,
        fd: int | None = None,
        port: SerialPort | None = None,
        close_fd: bool = False,
    ):
        self.name, self.fd, self.port, self._close_fd = name, fd, port, close_fd

    def write(self, data: bytes) -> None:
        if self.port is None:
            raise InputError(f"{self.name}: not a serial port: nothing can be sent to it")
        try:
            self.port.write(data)
            self.port.flush()
        except Exception as exc:  # pyserial's SerialException, OSError
            raise InputError(f"{self.name}: write failed ({_first_line(exc)})") from None

    def chunks(self, timeout_s: float | None = None) -> Iterator[bytes]:
        """Bytes as they arrive; b"" when ``timeout_s`` passed without any;
        ends at end of input (or the port closing: ``self.closed_by_peer``).

        No wait lasts longer than WAIT_SLICE_S: a signal (Ctrl-C) taken by
        another thread (NumPy's, OpenBLAS's) does not interrupt the main
        thread's wait, and Python runs its handler only when the main thread
        runs Python again."""
        self.closed_by_peer = False
        while True:
            if self.port is not None:
                data = self._read_port(self.port, timeout_s)
                if data is None:
                    return
                yield data
                continue
            assert self.fd is not None  # without a port, a Source reads a descriptor
            if not self._wait_readable(self.fd, timeout_s):
                yield b""
                continue
            try:
                data = os.read(self.fd, 65536)
            except OSError:  # a pty whose other end closed: EIO
                self.closed_by_peer = True
                return
            if not data:
                return
            yield data

    def _wait_readable(self, fd: int, timeout_s: float | None) -> bool:
        """True once the descriptor is readable; False after ``timeout_s``
        (None: only True), waiting in slices of at most WAIT_SLICE_S."""
        import time

        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            left = (
                WAIT_SLICE_S
                if deadline is None
                else min(WAIT_SLICE_S, max(0.0, deadline - time.monotonic()))
            )
            ready, _, _ = select.select([fd], [], [], left)
            if ready:
                return True
            if deadline is not None and time.monotonic() >= deadline:
                return False

    def _read_port(self, port: SerialPort, timeout_s: float | None) -> bytes | None:
        import time

        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            try:
                waiting = port.in_waiting
                data = port.read(max(1, waiting))
            except Exception:  # the board unplugged: pyserial raises on read
                self.closed_by_peer = True
                return None
            if data:
                return data
            if deadline is not None and time.monotonic() >= deadline:
                return b""

    def close(self) -> None:
        if self.port is not None:
            try:
                self.port.close()
            except Exception:
                pass
        elif self._close_fd and self.fd is not None:
            os.close(self.fd)


def _first_line(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def open_source(path: str | None, serial_port: str | None = None, baud: int = 115200) -> Source:
    """The source of a streaming command: ``--serial PORT`` (pyserial, the
    port opened exclusively: a busy port is refused), ``-`` or a file."""
    if serial_port is not None:
        serial = require("serial")
        try:
            port = serial.Serial(serial_port, baudrate=baud, timeout=WAIT_SLICE_S, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            text = _first_line(exc)
            # pyserial's exclusive open: flock refused, or the kernel's EBUSY
            busy = "exclusively lock" in text or getattr(exc, "errno", None) == errno.EBUSY
            what = "busy (another program has it open)" if busy else f"cannot be opened ({text})"
            raise InputError(f"--serial {serial_port}: {what}") from None
        return Source(serial_port, port=port)
    if path is None:
        raise InputError("give an input file, '-' or --serial PORT")
    if path == "-":
        return Source("<stdin>", fd=0)
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    return Source(path, fd=fd, close_fd=True)


class LineParser:
    """Samples from lines as they arrive, in any style the log reader
    knows; counters of what was skipped."""

    def __init__(
        self,
        source: str,
        *,
        need: Sequence[str] = ("accel", "mag"),
        optional: Sequence[str] = (),
        columns: Mapping[str, str] | None = None,
        accel_unit: str | None = None,
        mag_unit: str | None = None,
        counts_per_g: float | None = None,
        counts_per_ut: float | None = None,
        accel_hal: logs.HalSpec | None = None,
        mag_hal: logs.HalSpec | None = None,
        options: logs.ReadOptions | None = None,
        on_line: Callable[[str], bool] | None = None,
        strict: bool = False,
    ):
        """``options`` (a command's, logs.command_options) or the reader's
        keywords one by one; not both."""
        self.source = source
        #: a bad CSV row is an error naming its line (as for a whole file), not skipped
        self.strict = strict
        # sees every complete text line (the Cal1:/Cal2: echo); True: it took the line
        self.on_line = on_line
        if options is None:
            options = logs.ReadOptions(
                columns=columns or {},
                accel_unit=accel_unit,
                mag_unit=mag_unit,
                counts_per_g=counts_per_g,
                counts_per_ut=counts_per_ut,
                accel_hal=accel_hal,
                mag_hal=mag_hal,
            )
        elif (columns, accel_unit, mag_unit, counts_per_g, counts_per_ut, accel_hal, mag_hal) != (
            None,
        ) * 7:
            raise TypeError("LineParser: give options or the reader's keywords, not both")
        self.options = options
        self.need, self.optional = need, optional
        self.hal = (options.accel_hal, options.mag_hal)
        self.mode: str | None = None  # "raw" or "csv" once decided
        self.header: str | None = None
        self.header_line: int | None = None
        self._deferred: InputError | None = None  # a strict error after a chunk's good rows
        self.time_name: str | None = None
        self._raw_checked = False  # the options, checked once by the log reader
        self._partial: list[bytes] = []  # the pieces of an unfinished last line
        self._partial_len = 0
        self._first_error: InputError | None = None  # strict: why the first line failed
        self._cr_end = False  # the data so far ended with CR: a LF next is its CRLF's
        # CSV rows (line number, text) of the chunk being fed
        self._pending: list[tuple[int, str]] | None = None
        self.line_no = 0
        self.n_rows = self.n_skipped = self.n_malformed = 0
        self._undecided = 0

    def feed(self, data: bytes) -> list[Sample]:
        """Samples of the complete lines in ``data`` (with what was kept)."""
        self._raise_deferred()
        if not data:
            return []
        if self._cr_end and data.startswith(b"\n"):
            data = data[1:]  # the second half of a CRLF cut between two chunks: no line
        self._cr_end = data.endswith(b"\r")
        # only the new bytes are searched for line ends: a long line arriving
        # in many chunks costs its length once
        parts = _LINE_END.split(data)
        tail = parts.pop()
        if parts and self._partial:
            parts[0] = b"".join(self._partial) + parts[0]
            self._partial, self._partial_len = [], 0
        if tail:
            self._partial.append(tail)
            self._partial_len += len(tail)
        out: list[Sample] = []
        self._pending = []
        for raw in parts:
            self.line_no += 1
            try:
                if len(raw) > MAX_LINE_BYTES:
                    raise InputError(self._too_long(self.line_no))
                s = self._line(raw)
            except InputError as exc:  # the rows before it still go out
                self._deferred = exc
                break
            if s is not None:
                out.append(s)
        else:
            if self._partial_len > MAX_LINE_BYTES:
                self._deferred = InputError(self._too_long(self.line_no + 1))
        pending, self._pending = self._pending, None
        if pending:
            out.extend(self._parse_many(pending))  # a bad row there is earlier: its error wins
        return out

    def _too_long(self, line: int) -> str:
        return (
            f"{self.source}: line {line}: longer than {size_text(MAX_LINE_BYTES)}: not a "
            "log line (binary data, or a wrong --baud)"
        )

    def _raise_deferred(self) -> None:
        if self._deferred is not None:
            exc, self._deferred = self._deferred, None
            raise exc

    def _parse_many(self, pending: Sequence[tuple[int, str]]) -> list[Sample]:
        """The rows of one chunk read together (one Log, not one a line: a
        pipe delivers thousands at once); for CSV, any error: line by line,
        so a bad line is skipped and counted alone."""
        if self.mode == "raw":
            return self._parse_raw(pending)
        text = "\n".join(
            ([self.header] if self.header is not None else []) + [body for _, body in pending]
        )
        try:
            log = self._read(text)
        except InputError:
            log = None
        if log is None or log.n_rows != len(pending):
            out: list[Sample] = []
            saved = self.line_no
            for number, body in pending:
                self.line_no = number
                try:
                    s = self._parse(body)
                except InputError as exc:  # strict: the rows before it still go out
                    self._deferred = exc
                    break
                if s is not None:
                    out.append(s)
            self.line_no = saved
            return out
        return self._samples(log, [number for number, _ in pending])

    def finish(self) -> list[Sample]:
        """At end of input: the partial last line, if it completes a row."""
        self._raise_deferred()
        if not self._partial:
            return []
        rest, self._partial, self._partial_len = b"".join(self._partial), [], 0
        self._pending = None
        self.line_no += 1
        s = self._line(rest)
        return [s] if s is not None else []

    def _line(self, raw: bytes) -> Sample | None:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            text = None
        if text is None or "\x00" in text:
            if self.strict:  # as a whole file is refused
                raise InputError(not_text_message(self.source, self.line_no, text is not None))
            self._bad("not text")
            return None
        if self.on_line is not None and self.on_line(text.strip()):
            return None  # taken by the caller
        # a byte-order mark only at the very start, as a file's is
        body = strip_comment(text.lstrip("\ufeff") if self.line_no == 1 else text)
        if not body.strip():
            return None
        if self.mode is None:
            return self._decide(body)
        if self.mode == "raw" and not body.strip().startswith("Raw:"):
            self.n_skipped += 1
            return None
        if self._pending is not None:
            self._pending.append((self.line_no, body))  # read with the chunk's other rows
            return None
        return self._parse(body)

    def _bad(self, why: str) -> None:
        if self.mode is None:
            self._undecided += 1
            self._check_undecided()
        else:
            self.n_malformed += 1

    def _check_undecided(self) -> None:
        if self._undecided >= MAX_UNDECIDED_LINES:
            raise self._first_error or InputError(self.unknown_format_message())

    def unknown_format_message(self) -> str:
        return (
            f"{self.source}: unknown line format: no Raw: line and no recognised header in "
            f"the first {self._undecided} lines (a wrong --baud gives garbage; "
            "docs/logs.md lists the styles)"
        )

    @property
    def decided(self) -> bool:
        return self.mode is not None

    def check_decided(self, source_name: str) -> None:
        """At the end of input: InputError when no line was ever understood
        (no data at all, or an unknown line format)."""
        if not self.decided:
            if self._first_error is not None:
                raise self._first_error
            raise InputError(
                f"{source_name}: no data (empty, or only comments)"
                if not self._undecided
                else self.unknown_format_message()
            )

    def _decide(self, body: str) -> Sample | None:
        if body.strip().startswith("Raw:"):
            self.mode = "raw"  # as in a file: other output before a Raw: line is skipped
            self._first_error = None
            return self._parse(body)
        if self._first_error is not None:  # strict: only a Raw: line can still decide
            self._undecided += 1
            self.n_skipped += 1
            self._check_undecided()
            return None
        try:
            log = self._read(body)
        except InputError as exc:
            if self.strict:  # a file's first line is its header: this is the file's error
                self._first_error = self._with_line_numbers(body, exc)
            # a --columns stream without header can still fail on this line
            self._undecided += 1
            self.n_skipped += 1
            self._check_undecided()
            return None
        self.mode = "csv"
        if log.header:
            self.header, self.header_line = body, self.line_no
            self.time_name = log.time_name
            return None
        return self._sample(log, 0)

    def _read(self, text: str) -> logs.Log:
        """The log reader on ``text`` with this parser's options."""
        return self.options.read(self.source, text, need=self.need, optional=self.optional)

    def _with_line_numbers(self, body: str, exc: InputError) -> InputError:
        """The log reader's error for ``body`` with the stream's own line number."""
        try:
            self._read("\n" * (self.line_no - 1) + body)
        except InputError as numbered:
            return numbered
        return exc

    def _parse(self, body: str) -> Sample | None:
        if self.mode == "raw":
            got = self._parse_raw([(self.line_no, body)])
            return got[0] if got else None
        text = body if self.header is None else self.header + "\n" + body
        try:
            log = self._read(text)
        except InputError:
            if self.strict:  # again with the stream's own line numbers, for the message
                h = self.header_line or 0
                padded = (
                    "\n" * (h - 1) + self.header + "\n" * (self.line_no - h)
                    if self.header is not None
                    else "\n" * (self.line_no - 1)
                ) + body
                self._read(padded)
                raise
            self.n_malformed += 1
            return None
        if log.n_rows != 1:  # a cut Raw: line: read_log skipped it
            self.n_malformed += 1
            return None
        return self._sample(log, 0)

    def _parse_raw(self, pending: Sequence[tuple[int, str]]) -> list[Sample]:
        """Raw: lines (line number, text), each parsed by the log reader's
        own line parser (a cut or garbled one skipped and counted), their
        counts scaled in one block: one Log for them all, not one a line."""
        rows: list[list[int]] = []
        numbers: list[int] = []
        for number, body in pending:
            vals = logs.parse_raw_line(body.strip())
            if vals is None:
                self.n_malformed += 1
                continue
            if not self._raw_checked:
                self._read(body)  # checks the options once
                self._raw_checked = True
            rows.append(vals)
            numbers.append(number)
        if not rows:
            return []
        g, u = logs.raw_scales(self.options.counts_per_g, self.options.counts_per_ut)
        accel, mag, saturated = logs.raw_counts(np.array(rows, dtype=np.float64), g, u)
        log = logs.Log(
            source=self.source,
            n_rows=len(rows),
            accel=accel,
            mag=mag,
            saturated=saturated,
            raw_lines=True,
        )
        return self._samples(log, numbers)

    def _samples(self, log: logs.Log, numbers: Sequence[int]) -> list[Sample]:
        """The samples of a Log of several lines, with their line numbers."""
        out: list[Sample] = []
        for i, number in enumerate(numbers):
            s = self._sample(log, i, hal=i == 0)
            s.line = number
            out.append(s)
        return out

    def _sample(self, log: logs.Log, i: int, hal: bool = True) -> Sample:
        if hal:  # once per Log: it maps every row
            logs.apply_hal(log, *self.hal)
        self.n_rows += 1
        saturated = log.saturated is not None and bool(log.saturated[i])
        mag: NDArray[np.float64] | None
        if saturated:
            mag = np.full(3, np.nan)  # dropped by the engines as non-finite
        else:
            mag = None if log.mag is None else log.mag[i]
        return Sample(
            accel=None if log.accel is None else log.accel[i],
            mag=mag,
            time_text=None if log.time_text is None else log.time_text[i],
            line=self.line_no,
            saturated=saturated,
        )

    def counts(self) -> str:
        parts = [f"{self.n_rows} rows"]
        if self.n_skipped:
            parts.append(f"{self.n_skipped} other lines skipped")
        if self.n_malformed:
            parts.append(f"{self.n_malformed} malformed lines skipped")
        return ", ".join(parts)
