"""The ``heading`` command, its options beside its run (the whole file at
once, or as the input arrives through ecompass.live_heading)."""

from __future__ import annotations

import argparse
import os
import sys
from typing import TYPE_CHECKING

from ecompass import cli_sensors
from ecompass.cli_common import (
    EXIT_FAIL,
    EXIT_OK,
    command,
    counts_options,
    io_options,
    log_options,
    read_log,
)
from ecompass.cli_types import number
from ecompass.compass import STATUS_NAMES, attitude
from ecompass.csvio import FLOAT32_FMT, csv_field, write_csv
from ecompass.errors import InputError
from ecompass.progress import Progress

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands


def add_heading(sub: Subcommands) -> None:
    """The ``heading`` command."""
    hd = command(
        sub,
        "heading",
        "tilt-compensated eCompass: orientation and heading per row",
        "Solve the tilt-compensated eCompass for every row of a CSV in the "
        "project's schema: roll, pitch, yaw and heading in the frame's ranges, "
        "inclination and field strength, with a status per row (ok, free_fall, "
        "no_field, field_parallel, nonfinite, saturated: flagged by the log; NaN "
        "outputs when not ok). Reads "
        "accel_*_g and mag_*_ut, or the *_counts columns when the float ones "
        "are absent.",
        [
            "ecompass simulate --frame ned --n 100 | ecompass heading --frame ned -",
            "ecompass heading --frame win8 --calibration cal.json --declination-deg 15.2 "
            "log.csv -o headings.csv",
        ],
    )
    hd.add_argument(
        "--calibration", metavar="CAL.json", help="hard_iron_ut and inv_soft_iron to apply first"
    )
    hd.add_argument(
        "--declination-deg",
        type=number(-180.0, 180.0),
        metavar="D",
        help="magnetic declination, deg in [-180, 180], east positive: adds true_heading_deg",
    )
    hd.add_argument(
        "--accel-calibration",
        metavar="ACC.json",
        help="accelerometer offset and gain to apply first (calibrate --sensor accel)",
    )
    hd.add_argument(
        "--force",
        action="store_true",
        help='apply a calibration whose JSON says "accepted": false; the rows it '
        "solves say unaccepted_calibration instead of ok",
    )
    cli_sensors.add_location_options(hd, "the declination (true_heading_deg)")
    counts_options(hd, "; used only for counts", log=True)
    log_options(hd)
    hd.add_argument(
        "--follow",
        action="store_true",
        help="write each row as its input row arrives, flushed (default for a pipe or --serial)",
    )
    io_options(hd, "IN.csv", "OUT.csv", stream=True)
    hd.set_defaults(run=_run_heading)


def _streaming(args: argparse.Namespace) -> bool:
    """Read as the input arrives: --follow, --serial, or stdin on a pipe."""
    if args.input is None and args.serial is None:
        raise InputError("give an input file, '-' or --serial PORT")
    if args.input is not None and args.serial is not None:
        raise InputError(f"--serial {args.serial}: give it or an input file, not both")
    if args.serial is not None or args.follow:
        return True
    import stat

    return args.input == "-" and stat.S_ISFIFO(os.fstat(0).st_mode)


#: heading's status for a row solved with a calibration that was not accepted
UNACCEPTED_STATUS = "unaccepted_calibration"


def _heading_status_names(args: argparse.Namespace) -> list[str] | None:
    """Load heading's calibrations into args and check their verdicts: the
    status names to write, or None (one line said why) when a calibration
    that was not accepted is given without --force."""
    from ecompass.accelcal import as_accel_calibration
    from ecompass.calibration import as_calibration

    args.calibration = as_calibration(args.calibration, "--calibration")
    args.accel_calibration = as_accel_calibration(args.accel_calibration, "--accel-calibration")
    refused = [
        (opt, cal)
        for opt, cal in (
            ("--calibration", args.calibration),
            ("--accel-calibration", args.accel_calibration),
        )
        if cal is not None and cal.accepted is False
    ]
    if not refused:
        return list(STATUS_NAMES)
    if not args.force:
        print(
            f"ecompass: {refused[0][0]}: the calibration was not accepted (its JSON says "
            "why); --force applies it, its rows marked unaccepted_calibration",
            file=sys.stderr,
        )
        return None
    return [UNACCEPTED_STATUS if n == "ok" else n for n in STATUS_NAMES]


def _run_heading(args: argparse.Namespace) -> int:
    import numpy as np

    declination_deg = cli_sensors.declination(args)  # typed, or from --location/--date
    status_names = _heading_status_names(args)
    if status_names is None:
        return EXIT_FAIL
    if _streaming(args):
        if args.output not in (None, "-"):
            raise InputError("-o: a streamed heading goes to standard output (or a pipe)")
        from ecompass.live_heading import stream_heading

        return stream_heading(args, declination_deg, status_names)
    from ecompass import logs

    log = read_log(args, ("accel", "mag"))
    # needed, units known: the reader refuses a log without either
    assert log.accel is not None and log.mag is not None
    att = attitude(
        args.frame,
        log.accel,
        logs.unsaturated_mag(log.mag, log.saturated),
        calibration=args.calibration,
        declination_deg=declination_deg,
        accel_calibration=args.accel_calibration,
    )
    names = ["roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "inclination_deg", "field_ut"]
    columns = [getattr(att, n) for n in names]
    formats = [FLOAT32_FMT] * len(names)
    if att.true_heading_deg is not None:
        names.append("true_heading_deg")
        columns.append(att.true_heading_deg)
        formats.append(FLOAT32_FMT)
    names.append("status")
    columns.append(
        logs.heading_status(np.asarray(status_names, dtype=object)[att.status], log.saturated)
    )
    formats.append("%s")
    if log.time_text is not None:  # passes through as written
        assert log.time_name is not None  # read with the text
        names.insert(0, csv_field(log.time_name))
        columns.insert(0, np.asarray(log.time_text, dtype=object))
        formats.insert(0, "%s")
    write_csv(
        args.output,
        names,
        columns,
        formats,
        Progress("write") if args.output not in (None, "-") else None,
    )
    return EXIT_OK
