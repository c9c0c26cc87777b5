"""The ``hal solve`` and ``hal detect`` commands, their options beside
their runs (the guided ``solve --live`` in ecompass.live_hal)."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from ecompass.cli_common import (
    EXIT_FAIL,
    EXIT_OK,
    Parser,
    command,
    counts_options,
    emit,
    frame_hemisphere,
    io_options,
    log_options,
    read_log,
    say,
)
from ecompass.cli_types import wait_seconds
from ecompass.csvio import read_text
from ecompass.errors import InputError
from ecompass.poses import read_poses

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands


def add_hal(sub: Subcommands) -> None:
    """The ``hal`` command and its actions ``solve`` and ``detect``."""
    hal_cmd = sub.add_parser(
        "hal",
        help="HAL axis mapping: solve it from six poses, or detect a mismatch",
        description="Map raw sensor channels onto the product's NED, Android or Windows 8 "
        "axes (note section 4). A mapping is three signed channels: entry i "
        "names the sensor channel that gives product axis i, e.g. +y,-x,+z.",
    )
    hal_sub = hal_cmd.add_subparsers(dest="hal_command", metavar="ACTION", parser_class=Parser)
    hal_sub.required = True
    solve = command(
        hal_sub,
        "solve",
        "mappings of both sensors from the six-pose procedure",
        "Solve both sensors' mappings from readings in six poses: x_down, x_up, y_down, "
        "y_up, z_down, z_up (one product axis straight down or up; for the magnetometer a "
        "pose and its opposite differ by a 180 deg turn about the horizontal north axis, "
        "note 4.2-4.3). Input columns: pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z in raw "
        "counts or any consistent unit (or the accel_*_g/mag_*_ut or *_counts of 'simulate "
        "--motion six-pose'); rows of one pose are averaged, rows with an empty pose skipped. "
        "Exit 0 when both mappings are proper, 1 when one is a mirror (flagged), 2 when a "
        "pose looks wrong (named) or one axis's poses look swapped (every candidate pair "
        "named: the six poses cannot tell which; --live asks for one more pose).",
        [
            "ecompass hal solve --frame ned poses.csv",
            "ecompass simulate --frame ned --motion six-pose --accel-hal +y,-x,+z -o six.csv && "
            "ecompass hal solve --frame ned six.csv",
            "ecompass hal solve --frame android --hemisphere south --format c poses.csv > hal.h",
        ],
    )
    solve.add_argument(
        "--hemisphere",
        choices=["north", "south"],
        default="north",
        help="where the poses were taken (the field points up in the south)",
    )
    solve.add_argument("--format", choices=["json", "c"], default="json")
    solve.add_argument(
        "--live",
        action="store_true",
        help="guided: record the six poses from a streaming source, one at a time (docs/live.md)",
    )
    solve.add_argument(
        "--timeout-s",
        type=wait_seconds,
        default=None,
        metavar="T",
        help="--live: each pose must be recorded within T s of "
        "its prompt (else exit 2, naming the pose and why)",
    )
    solve.add_argument(
        "--view",
        action="store_true",
        help="--live: show the poses in the browser, served on this machine "
        "only; the URL goes to stderr (needs the view extra; docs/live.md)",
    )
    counts_options(solve, "; --live only", log=True)
    io_options(solve, "POSES.csv", stream=True)
    solve.set_defaults(run=_run_hal_solve)
    detect = command(
        hal_sub,
        "detect",
        "the magnetometer's mapping relative to the accelerometer",
        "From a free-motion log, find the proper mapping of the magnetometer onto the "
        "accelerometer's axes under which the angle between gravity and the calibrated "
        "field is constant (it is the dip): the check for 'my heading is 180 deg off'. "
        "Columns accel_x,accel_y,accel_z,mag_x,mag_y,mag_z (raw), or the project's "
        "accel_*_g/mag_*_ut or *_counts. Exit 0 when determined (runner-up spread at "
        "least 2x the best), 1 otherwise.",
        [
            "ecompass hal detect log.csv",
            "ecompass hal detect --frame ned --hemisphere north log.csv   # names a mirror",
        ],
        frame=False,
    )
    detect.add_argument("--format", choices=["json", "c"], default="json")
    frame_hemisphere(detect)
    counts_options(detect, "; used only for counts", log=True)
    log_options(detect)
    io_options(detect, "LOG.csv")
    detect.set_defaults(run=_run_hal_detect)


def _run_hal_solve(args: argparse.Namespace) -> int:
    if args.view and not args.live:
        raise InputError("--view: needs --live")
    if args.live:
        from ecompass.live_hal import solve_live

        if args.input is None and args.serial is None:
            raise InputError("--live: give an input file, '-' or --serial PORT")
        return _emit_hal(args, solve_live(args))
    if args.input is None:
        raise InputError("give an input file ('-' = stdin)")
    source = "<stdin>" if args.input == "-" else args.input
    text = read_text(args.input)
    return _solve_hal(args, read_poses(source, text, ("accel", "mag"))[0])


def _solve_hal(args: argparse.Namespace, poses: Mapping[str, ArrayLike]) -> int:
    from ecompass import hal

    return _emit_hal(args, hal.solve(args.frame, poses, hemisphere=args.hemisphere))


def _emit_hal(args: argparse.Namespace, result: dict[str, Any]) -> int:
    import json

    from ecompass import hal

    if args.format == "c":
        out = hal.to_c("EC_ACCEL_HAL", result["accel"]) + hal.to_c("EC_MAG_HAL", result["mag"])
    else:
        out = json.dumps(result, indent=2) + "\n"
    emit(args, out)
    return EXIT_OK if all(result["proper"].values()) else EXIT_FAIL


def _run_hal_detect(args: argparse.Namespace) -> int:
    import json

    from ecompass import hal

    # Units do not matter to the detection (it scales both sensors itself).
    log = read_log(args, ("accel", "mag"), allow_unknown_units=True)
    accel = log.accel if log.accel is not None else log.raw["accel"]
    mag = log.mag if log.mag is not None else log.raw["mag"]
    if (args.frame is None) != (args.hemisphere is None):
        raise InputError("--frame and --hemisphere go together (they give the sign of the dip)")
    result = hal.detect(accel, mag, frame=args.frame, hemisphere=args.hemisphere)
    if result["mag"] is None and args.format == "c":  # nothing to write: no mapping was found
        say(args, f"ecompass: hal detect: undetermined: {result['reason']}")
        return EXIT_FAIL
    out = (
        hal.to_c("EC_MAG_TO_ACCEL_HAL", result["mag"])
        if args.format == "c"
        else json.dumps(result, indent=2, allow_nan=False) + "\n"
    )
    emit(args, out)
    return EXIT_OK if result["determined"] and result.get("proper") is not False else EXIT_FAIL
