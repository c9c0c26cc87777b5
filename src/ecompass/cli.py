"""The ``ecompass`` command line: parse, call the library, format.

This module holds main() and the top level of the parser; each command's
options and run are in its cli_<command> module (docs/maintainers.md). No
algorithm lives here. Exit status: 0 success, 1 a failed check, 2 bad
usage or input (one line on stderr naming the problem; no output file is
left behind, an existing one is left as it was), 130 interrupted (Ctrl-C),
70 an internal error (one line asking for a report: a bug, never a
traceback). A closed output pipe (``| head``) is quiet and keeps the
command's verdict as its exit status. Every numeric option is
range-checked here, before it reaches the C core.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence

from ecompass import (
    __version__,
    cli_calibrate,
    cli_hal,
    cli_heading,
    cli_inspect,
    cli_sensors,
    cli_simulate,
    cli_validate,
    cli_view,
)
from ecompass.cli_common import EXIT_OK, EXIT_USAGE, Parser, command, flush_notes, one_line
from ecompass.errors import InputError
from ecompass.stdout import quiet_stdout, write_stdout

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it
EXIT_INTERNAL = 70  # EX_SOFTWARE (sysexits.h): a bug, reported in one line

# Options whose value is a comma-separated list that may start with '-'.
_LIST_OPTIONS = (
    "--hard-iron-ut",
    "--soft-iron",
    "--accel-hal",
    "--mag-hal",
    *cli_sensors.LIST_OPTIONS,
)
_NUMBER_LIST = re.compile(r"^-?[0-9.xyzXYZ]")


def _join_negative_lists(argv: Sequence[str]) -> list[str]:
    """Let '--hard-iron-ut -1,2,3' mean '--hard-iron-ut=-1,2,3' (argparse
    would take '-1,2,3' for an option)."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg in _LIST_OPTIONS and i + 1 < len(argv) and _NUMBER_LIST.match(argv[i + 1]):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


def _build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="ecompass",
        description="Simulate, calibrate and validate tilt-compensated eCompasses "
        "in the NED, Android and Windows 8 frames.",
        epilog="Exit status: 0 ok, 1 a check failed, 2 bad usage or input.",
    )
    parser.add_argument("--version", action="version", version=f"ecompass {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True

    cli_simulate.add_simulate(sub)
    cli_sensors.add_presets_command(sub, command)
    cli_heading.add_heading(sub)
    cli_calibrate.add_calibrate(sub)
    cli_hal.add_hal(sub)
    cli_inspect.add_inspect(sub)
    cli_validate.add_validate(sub)
    cli_validate.add_export_vectors(sub)
    cli_view.add_view(sub)
    return parser


#: The longest error line: a message quoting input (a header of 10^6
#: names) stays readable; its start says what is wrong.
MAX_MESSAGE_CHARS = 2000


def _cap(line: str) -> str:
    if len(line) <= MAX_MESSAGE_CHARS:
        return line
    return f"{line[:MAX_MESSAGE_CHARS]}... ({len(line) - MAX_MESSAGE_CHARS} more characters)"


def _standard_streams() -> tuple[bool, bool]:
    """Start with descriptors 0, 1 and 2 open: a daemon or cron job may
    start with one closed, and a file opened later would take its number
    (diagnostics written into the output, or read as the input). A closed
    one becomes /dev/null, and sys.stdout/sys.stderr write to it (Python
    made them None: print(file=None) would write to stdout). Returns
    (stdin closed, stdout closed): main() refuses a command that reads or
    writes a closed one."""
    closed = []
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            closed.append(fd)
            null = os.open(os.devnull, os.O_RDONLY if fd == 0 else os.O_WRONLY)
            if null != fd:  # the lowest free number: fd itself, unless a lower one was taken
                os.dup2(null, fd)
                os.close(null)
    if sys.stdout is None:
        sys.stdout = open(1, "w", closefd=False)
    if sys.stderr is None:
        sys.stderr = open(2, "w", closefd=False)
    return 0 in closed or sys.stdin is None, 1 in closed


def _reads_stdin(args: argparse.Namespace) -> bool:
    return "-" in (getattr(args, "input", None), getattr(args, "angles", None))


def _writes_stdout(args: argparse.Namespace) -> bool:
    """Whether the command's result goes to standard output."""
    return getattr(args, "output", None) in (None, "-")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ecompass`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    stdin_closed, stdout_closed = _standard_streams()
    try:
        args = _build_parser().parse_args(_join_negative_lists(argv))
        if stdin_closed and _reads_stdin(args):
            raise InputError("<stdin>: standard input is closed")
        if stdout_closed and _writes_stdout(args):
            raise InputError("standard output is closed (give -o FILE)")
        status: int = args.run(args)  # each command's run returns its exit status
        flush_notes(args)
        write_stdout("")  # the last flush: a closed pipe seen now keeps the status
        return status
    except InputError as exc:
        print(_cap(one_line(f"ecompass: error: {exc}")), file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print("ecompass: error: not enough memory for this request", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # a stream piped into head: the reader has what it wanted
        quiet_stdout()
        return EXIT_OK
    except KeyboardInterrupt:
        print("ecompass: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # the last resort: a bug, never a traceback
        print(
            one_line(
                f"ecompass: internal error: {type(exc).__name__}: {exc} (a bug: "
                "please report it with the command line that caused it)"
            ),
            file=sys.stderr,
        )
        return EXIT_INTERNAL
