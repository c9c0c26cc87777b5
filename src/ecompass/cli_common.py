"""What the ``ecompass`` commands share (cli.py and the cli_<command>
modules): the parser class with one-line errors, the option groups several
commands take, reading a command's log, the stderr notes, and writing the
result. Parsing and formatting only: no math."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypeAlias

from ecompass.cli_types import integer, positive
from ecompass.csvio import read_text
from ecompass.errors import InputError, install_hint

# the scales of *_counts columns (the simulator's defaults), defined once in logs
from ecompass.logs import COUNTS_PER_G, COUNTS_PER_UT
from ecompass.stdout import write_stdout

if TYPE_CHECKING:
    from ecompass.logs import Log

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{message} (see '{self.prog} --help')")


#: The ecompass parser's subcommands, where each add_<command> adds its own
#: (argparse's action is generic to type checkers only: hence the string).
Subcommands: TypeAlias = "argparse._SubParsersAction[Parser]"


def counts_options(cmd: argparse.ArgumentParser, note: str = "", log: bool = False) -> None:
    """--counts-per-g/-ut; for a command reading logs (``log``) the default
    is left to the reader (MotionCal's 8192 counts/g for Raw: lines)."""
    raw = "; 8192 for Raw: lines" if log else ""
    cmd.add_argument(
        "--counts-per-g",
        type=positive,
        default=None if log else COUNTS_PER_G,
        metavar="C",
        help=f"accelerometer counts per g (default {COUNTS_PER_G:g}{raw}{note})",
    )
    cmd.add_argument(
        "--counts-per-ut",
        type=positive,
        default=None if log else COUNTS_PER_UT,
        metavar="C",
        help=f"magnetometer counts per uT (default {COUNTS_PER_UT:g}{note})",
    )


def log_options(cmd: argparse.ArgumentParser) -> None:
    """How a command reading sensor data reads any log (docs/logs.md)."""
    cmd.add_argument(
        "--columns",
        metavar="MAP",
        help="name the columns: accel_x=AccX,...,mag_z=Mz[,time=T]; by position "
        "(1, 2, ...) in a file without a header",
    )
    cmd.add_argument(
        "--accel-unit",
        metavar="U",
        help="accelerometer unit when the header states none: g, m/s2, mg, counts",
    )
    cmd.add_argument(
        "--mag-unit",
        metavar="U",
        help="magnetometer unit when the header states none: uT, nT, mGauss, gauss, counts",
    )
    cmd.add_argument(
        "--accel-hal",
        metavar="MAP",
        help="map the accelerometer's channels onto product axes first, e.g. "
        "+y,-x,+z (product axis i = MAP[i])",
    )
    cmd.add_argument("--mag-hal", metavar="MAP", help="the same for the magnetometer")
    cmd.add_argument(
        "--hal", metavar="HAL.json", help="both mappings from the output of 'ecompass hal solve'"
    )


def io_options(
    cmd: argparse.ArgumentParser,
    input_metavar: str | None,
    output_metavar: str = "OUT",
    stream: bool = False,
) -> None:
    """The positional input ('-' = stdin) and -o/--output of a command;
    ``stream``: also --serial PORT --baud N (docs/live.md), the input then optional."""
    if input_metavar:
        cmd.add_argument(
            "input",
            metavar=input_metavar,
            help="input CSV ('-' = stdin)",
            nargs="?" if stream else None,
        )
    if stream:
        cmd.add_argument(
            "--serial",
            metavar="PORT",
            help=f"read a serial port instead; needs pyserial: {install_hint('live')}",
        )
        cmd.add_argument(
            "--baud",
            type=integer(1, 10_000_000),
            default=115200,
            metavar="N",
            help="the serial port's baud rate (default 115200)",
        )
    cmd.add_argument(
        "-o", "--output", metavar=output_metavar, help="output file (default: standard output)"
    )


def command(
    sub: Subcommands,
    name: str,
    help: str,
    description: str,
    examples: Sequence[str],
    frame: bool = True,
) -> argparse.ArgumentParser:
    """A subcommand with examples in its --help and, usually, --frame."""
    cmd = sub.add_parser(
        name,
        help=help,
        description=description,
        epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    if frame:
        cmd.add_argument(
            "--frame",
            required=True,
            type=str.lower,
            choices=["ned", "android", "win8"],
            help="coordinate frame",
        )
    return cmd


def frame_hemisphere(cmd: argparse.ArgumentParser) -> None:
    cmd.add_argument(
        "--frame",
        type=str.lower,
        choices=["ned", "android", "win8"],
        help="the frame the log is meant for (its accelerometer convention)",
    )
    cmd.add_argument(
        "--hemisphere",
        choices=["north", "south"],
        help="where the log was recorded (the field points down in the north)",
    )


def read_log(
    args: argparse.Namespace,
    need: Sequence[str],
    optional: Sequence[str] = (),
    allow_unknown_units: bool = False,
    text: str | None = None,
) -> Log:
    """The input log read as docs/logs.md says, its HAL mappings applied;
    what was recognised is one stderr line unless it is the project's schema.
    ``text``: the input already read (standard input can be read only once)."""
    from ecompass import logs

    source = "<stdin>" if args.input == "-" else args.input
    if text is None:
        text = read_text(args.input)
    options = logs.command_options(args)
    log = options.read(
        source, text, need=need, optional=optional, allow_unknown_units=allow_unknown_units
    )
    logs.apply_hal(log, options.accel_hal, options.mag_hal)
    if not log.plain_schema and args.command != "inspect":
        note(args, one_line(f"ecompass: {log.summary()}"))
    return log


def note(args: argparse.Namespace, line: str) -> None:
    """A stderr line printed when the command goes on (before its next
    line, or at its end): a run refused later prints its error line alone."""
    args.notes = getattr(args, "notes", []) + [line]


def flush_notes(args: argparse.Namespace) -> None:
    for line in getattr(args, "notes", ()):
        print(line, file=sys.stderr)
    args.notes = []


def say(args: argparse.Namespace, line: str) -> None:
    """One stderr line, after the notes before it."""
    flush_notes(args)
    print(line, file=sys.stderr)


def emit(args: argparse.Namespace, text: str) -> None:
    if args.output is not None and args.output != "-":
        from ecompass.csvio import write_output

        write_output(args.output, lambda f: f.write(text))
    else:
        write_stdout(text)


def one_line(text: str) -> str:
    """A message as one line, safe on a terminal (a file or scenario name may
    hold a newline or an escape sequence): ecompass.text.printable."""
    from ecompass.text import printable

    return printable(text)
