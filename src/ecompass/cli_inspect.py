"""The ``inspect`` command, its options beside its run."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ecompass import cli_sensors
from ecompass.cli_common import (
    EXIT_FAIL,
    EXIT_OK,
    command,
    counts_options,
    emit,
    frame_hemisphere,
    io_options,
    log_options,
    read_log,
)
from ecompass.cli_types import number
from ecompass.errors import InputError

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands


def add_inspect(sub: Subcommands) -> None:
    """The ``inspect`` command."""
    ins = command(
        sub,
        "inspect",
        "a first look at a log: columns, units, coverage, frame, HAL",
        "Read a log as every command reads it (docs/logs.md) and report: rows and dropped "
        "rows, the sample rate, saturation, the columns and units recognised, the static "
        "fraction, the coverage of field directions, the |B| and static dip spreads, "
        "whether the magnetometer looks calibrated already, the accelerometer/magnetometer "
        "axis agreement (hal detect), and with --frame and --hemisphere (or "
        "--inclination-deg) whether the accelerometer's sign convention agrees with that "
        "frame, and the remap if not. Exit 0 when the log is usable as it is, 1 when a "
        "check failed (named), 2 for bad input.",
        [
            "ecompass inspect --accel-unit g --mag-unit gauss log.csv",
            "ecompass inspect --frame ned --hemisphere north --json log.csv",
            "ecompass inspect --frame ned --location 52.2,0.12 --date 2026-06-01 log.csv",
        ],
        frame=False,
    )
    frame_hemisphere(ins)
    ins.add_argument(
        "--inclination-deg",
        type=number(-90.0, 90.0),
        metavar="D",
        help="the local inclination (its sign gives the hemisphere)",
    )
    cli_sensors.add_location_options(
        ins,
        "the field and inclination the log should show "
        "(the expected_field check; replaces "
        "--inclination-deg)",
    )
    ins.add_argument("--json", action="store_true", help="print JSON instead of text")
    counts_options(ins, "; used only for counts", log=True)
    log_options(ins)
    io_options(ins, "LOG", "OUT")
    ins.set_defaults(run=_run_inspect)


def _run_inspect(args: argparse.Namespace) -> int:
    from ecompass.inspect import inspect, to_text

    expected = cli_sensors.reference_field(args, "--inclination-deg", "inclination_deg")
    if expected is not None:
        args.inclination_deg = expected.inclination_deg
    if (
        args.hemisphere is not None
        and args.inclination_deg is not None
        and (args.inclination_deg < 0) != (args.hemisphere == "south")
    ):
        raise InputError(
            f"--inclination-deg {args.inclination_deg:g} and --hemisphere "
            f"{args.hemisphere} disagree"
        )
    hemisphere = args.hemisphere
    if hemisphere is None and args.inclination_deg is not None and args.inclination_deg != 0:
        hemisphere = "south" if args.inclination_deg < 0 else "north"
    log = read_log(args, ("mag",), ("accel",), allow_unknown_units=True)
    given = [
        (o, getattr(args, o[2:].replace("-", "_")))
        for o in (
            "--columns",
            "--accel-unit",
            "--mag-unit",
            "--counts-per-g",
            "--counts-per-ut",
            "--location",
            "--date",
        )
    ]
    report = inspect(
        log,
        frame=args.frame,
        hemisphere=hemisphere,
        command_input=args.input,
        read_options="".join(
            f" {o} {v:g}" if isinstance(v, float) else f" {o} {v}"
            for o, v in given
            if v is not None
        ),
        expected=expected,
    )
    if args.json:
        import json

        out = json.dumps(report, indent=2, allow_nan=False) + "\n"
    else:  # the report quotes the file and column names
        from ecompass.text import printable_lines

        out = printable_lines(to_text(report))
    emit(args, out)
    return EXIT_OK if report["usable"] else EXIT_FAIL
