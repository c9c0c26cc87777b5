"""A command's standard output: written and flushed at once, and a pipe
the reader closed (``| head``) taken as the reader's choice, not an error."""

from __future__ import annotations

import os
import sys


def write_stdout(text: str) -> bool:
    """Write and flush a command's output on standard output; False when the
    pipe was closed (``| head``). That is no error: the reader has what it
    wanted, and the command's own verdict stays its exit status."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        quiet_stdout()
        return False
    return True


def quiet_stdout() -> None:
    """After a closed pipe: point standard output at /dev/null, so that the
    final flush at exit cannot fail again (and print an 'Exception ignored')."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (e.g. under a test)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)
