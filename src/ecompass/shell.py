"""A user's command run through the shell (validate's --ecompass-cmd,
--calibration-cmd, --target-cmd and the emulated target): bounded in time
and in the output kept, and every failure an AlgorithmError of one line
naming what ran.

The command runs in a process group of its own (a new session on POSIX),
and the whole group is killed when it times out, floods its output or
finishes: nothing it started outlives the run.
"""

from __future__ import annotations

import io
import os
import signal
import subprocess
import threading
import time
from collections.abc import Mapping
from typing import IO, cast

from ecompass.errors import AlgorithmError

#: Largest stdout kept from one run, bytes: 64 MiB is 300 bytes per row of
#: the largest eCompass scenario (10^5 samples and 10^5 degenerate rows);
#: more is a runaway (``yes``), which would otherwise fill the memory.
MAX_OUTPUT_BYTES = 64 * 2**20
#: The end of stderr kept, bytes: only its last line is reported.
STDERR_TAIL_BYTES = 64 * 2**10
#: After the kill, how long the pipes may stay open (held by a process that
#: left the group) before the run is given up on, s.
_GRACE_S = 5.0
_CHUNK = 1 << 16
#: The shell's statuses for a command it could not run: not executable, not found.
CANNOT_RUN = (126, 127)


class CommandFailed(AlgorithmError):
    """The command exited with a nonzero ``status``."""

    def __init__(self, message: str, status: int):
        super().__init__(message)
        self.status = status


def _kill_group(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL the command's process group (the command alone elsewhere)."""
    try:
        if os.name == "posix":
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.kill()
    except (ProcessLookupError, PermissionError):  # the group is gone already
        pass


class _Reader(threading.Thread):
    """Reads a pipe to its end: the first ``limit`` bytes (``overflow`` set
    and the group killed past them), or with ``tail`` only the last ones."""

    def __init__(
        self, pipe: io.BufferedReader, limit: int, tail: bool, proc: subprocess.Popen[bytes]
    ):
        super().__init__(daemon=True)
        self.pipe, self.limit, self.tail, self.proc = pipe, limit, tail, proc
        self.data = bytearray()
        self.overflow = False

    def run(self) -> None:
        try:
            while True:
                chunk = self.pipe.read1(_CHUNK)
                if not chunk:
                    return
                self.data += chunk
                if len(self.data) > self.limit:
                    if self.tail:
                        del self.data[: len(self.data) - self.limit]
                    else:
                        self.overflow = True
                        _kill_group(self.proc)
                        return
        except (OSError, ValueError):  # the pipe closed under us
            return


def _feed(pipe: IO[bytes], data: bytes) -> None:
    try:
        pipe.write(data)
    except (BrokenPipeError, OSError, ValueError):  # the command does not read it all
        pass
    finally:
        try:
            pipe.close()
        except OSError:
            pass


def run_checked(
    cmd: str,
    what: str,
    timeout_s: float,
    env: Mapping[str, str] | None = None,
    stdin: bytes = b"",
    max_output_bytes: int = MAX_OUTPUT_BYTES,
) -> bytes:
    """The stdout of ``cmd``; AlgorithmError when it times out, prints more
    than ``max_output_bytes`` or exits nonzero (with the last line of its
    stderr, else of its stdout)."""
    try:
        proc = subprocess.Popen(
            cmd,
            shell=True,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=dict(os.environ, **(env or {})),
            start_new_session=os.name == "posix",
        )
    except OSError as exc:
        raise AlgorithmError(f"{what} could not start ({exc}): {cmd}") from None
    # The three are PIPE with the default buffering, so Popen opened each as a
    # buffered binary file (the readers need read1, which IO[bytes] lacks).
    stdout_pipe = cast(io.BufferedReader, proc.stdout)
    stderr_pipe = cast(io.BufferedReader, proc.stderr)
    stdin_pipe = cast(io.BufferedWriter, proc.stdin)
    out = _Reader(stdout_pipe, max_output_bytes, False, proc)
    err = _Reader(stderr_pipe, STDERR_TAIL_BYTES, True, proc)
    feeder = threading.Thread(target=_feed, args=(stdin_pipe, stdin), daemon=True)
    for t in (out, err, feeder):
        t.start()
    deadline = time.monotonic() + timeout_s
    try:
        for t in (out, err):  # both pipes at their end (or stdout over its cap)
            t.join(max(0.0, deadline - time.monotonic()))
        timed_out = out.is_alive() or err.is_alive()
        if not timed_out and not out.overflow:
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:  # pipes closed, process still running
                timed_out = True
    finally:
        _kill_group(proc)  # whatever it started and left running
        for t in (out, err, feeder):
            t.join(_GRACE_S)
        pipes: tuple[tuple[threading.Thread, IO[bytes]], ...] = (
            (out, stdout_pipe),
            (err, stderr_pipe),
            (feeder, stdin_pipe),
        )
        for t, pipe in pipes:
            if not t.is_alive():  # else still held by a process that left the group
                pipe.close()
        try:
            proc.wait(_GRACE_S)
        except subprocess.TimeoutExpired:  # unkillable (uninterruptible I/O): leave it
            pass
    if out.overflow:
        raise AlgorithmError(
            f"malformed output: {what} printed more than {max_output_bytes / 2**20:g} MiB: {cmd}"
        )
    if timed_out:
        raise AlgorithmError(f"{what} timed out after {timeout_s:g} s: {cmd}")
    if proc.returncode != 0:
        lines = [bytes(b).decode("utf-8", errors="replace") for b in (err.data, out.data)]
        tail = (lines[0].strip().splitlines() or lines[1].strip().splitlines() or ["(no output)"])[
            -1
        ]
        raise CommandFailed(f"{what} exited with status {proc.returncode}: {tail}", proc.returncode)
    return bytes(out.data)
